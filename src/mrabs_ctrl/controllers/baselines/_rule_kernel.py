"""Compiled kernel of the rule-based ABS cycle: phases, gains and state layout.

:func:`~mrabs_ctrl.controllers.baselines.rule_based.rule_based_controller` fills the gains
(absolute units, from its actuator-relative options) and documents the state machine.
"""

from __future__ import annotations

import numba as nb

from ..protocol import (
    KERNEL_SIGNATURE,
    M_ACTIVE,
    M_DEMAND,
    M_DT,
    M_FIRST,
    M_OMEGA,
    M_RADIUS,
    M_WDECEL,
)

PHASES: dict[int, str] = {
    1: "build (driver demand)",
    2: "hold (-a exceeded, test the speed drop)",
    3: "release",
    4: "hold (after release, wait for reacceleration)",
    5: "reapply fast (+A exceeded)",
    6: "hold (+a < acceleration < +A)",
    7: "build slowly",
}
"""Phase numbers of the rule-based cycle (state ``[0]``) and their meaning."""

# gains layout
_RB_AM = 0  # -a: deceleration threshold [m/s^2] (positive number)
_RB_AP = 1  # +a: reacceleration threshold [m/s^2]
_RB_AB = 2  # +A: large reacceleration threshold [m/s^2]
_RB_DV = 3  # speed-drop threshold of phase 2 [m/s]
_RB_RREL = 4  # release rate [A/s]
_RB_RAPP = 5  # fast reapply rate [A/s]
_RB_RSLOW = 6  # slow build rate [A/s]
_RB_THOLD = 7  # longest hold in phase 4 without +a before releasing further [s]
_RB_TAU = 8  # deceleration filter time constant [s] (0: none)
_RB_STEP = 9  # phase-7 start, fraction between the lowest and the starting release command [-]
_RB_FLOOR = 10  # phase-3 release floor, fraction of the last release level [-]
_RB_DVREL = 11  # phase-2 speed-drop threshold relative to the wheel speed at -a [-]
_RB_VLOCK = 12  # wheel circumferential speed below which the wheel counts as locked [m/s]
_RB_TREC = 13  # phase 4: without +a for this long, the release has acted: rebuild [s]
_RB_TACT = 14  # time constant of the internal actuator model [s] (0: the command is the field)
_RB_BREL = 15  # phase-7 build rate relative to the memory i_lock [1/s] (0: absolute only)
_RB_LRATE = 16  # slip rate that flags divergence, -a_eff = a_ref + rate * omega R [1/s] (0: off)
_RB_TREF = 17  # filter time constant of the stable wheel's deceleration a_ref [s]
_RB_HOLD4 = 18  # phase 4 entry: command at least this fraction of the model field [-]
_RB_NG = 19
# state layout
_S_PHASE = 0  # phase number (PHASES)
_S_CMD = 1  # current command [A]
_S_TIMER = 2  # time in the phase [s]
_S_DROP = 3  # phase 2: integral of (decel - a) [m/s]
_S_DEC = 4  # filtered deceleration [m/s^2]
_S_ILOCK = 5  # modelled field (the held command) when the last release began [A]
_S_SEENAP = 6  # phase 4: +a seen (1.0) or not
_S_IMIN = 7  # lowest modelled field of the last release [A]
_S_VCROSS = 8  # wheel circumferential speed at the last -a crossing [m/s]
_S_IHAT = 9  # internal model of the actuator's field-equivalent current [A]
_S_MEM = 10  # 1.0 once a release has set the memory i_lock
_S_AREF = 11  # the stable wheel's filtered deceleration (the body's) [m/s^2]
_N_RB_STATE = 12


@nb.cfunc(KERNEL_SIGNATURE, cache=True)
def _rule_based_kernel(g, s, m):
    dem = m[M_DEMAND]
    dt = m[M_DT]
    if m[M_ACTIVE] < 0.5:
        s[_S_PHASE] = 1.0
        s[_S_CMD] = dem
        return dem
    raw = m[M_WDECEL]
    v_wheel = m[M_OMEGA] * m[M_RADIUS]  # wheel circumferential speed [m/s]
    if m[M_FIRST] > 0.5:
        s[_S_PHASE] = 1.0
        s[_S_CMD] = dem
        s[_S_TIMER] = 0.0
        s[_S_DROP] = 0.0
        s[_S_DEC] = raw
        s[_S_ILOCK] = dem
        s[_S_SEENAP] = 0.0
        s[_S_IMIN] = 0.0
        s[_S_VCROSS] = v_wheel
        s[_S_IHAT] = 0.0
        s[_S_MEM] = 0.0
        s[_S_AREF] = 0.0
    tau = g[_RB_TAU]
    if tau > 0.0:
        s[_S_DEC] += (raw - s[_S_DEC]) * dt / (tau + dt)
    else:
        s[_S_DEC] = raw
    dec = s[_S_DEC]  # wheel circumferential deceleration [m/s^2]; < 0: reacceleration
    phase = int(s[_S_PHASE] + 0.5)
    a_minus = g[_RB_AM]
    if g[_RB_LRATE] > 0.0:
        a_minus = min(a_minus, max(s[_S_AREF], 0.0) + g[_RB_LRATE] * v_wheel)
        if (phase == 1 or phase == 7) and dec <= a_minus:
            s[_S_AREF] += (dec - s[_S_AREF]) * dt / (g[_RB_TREF] + dt)
    a_plus = g[_RB_AP]
    a_big = g[_RB_AB]
    cmd = s[_S_CMD]
    s[_S_TIMER] += dt
    nxt = phase
    locked = v_wheel < g[_RB_VLOCK]
    if phase == 1:
        cmd = dem
        if dec > a_minus or locked:
            nxt = 2
    elif phase == 2:
        s[_S_DROP] += (dec - a_minus) * dt
        if locked or s[_S_DROP] > min(g[_RB_DV], g[_RB_DVREL] * s[_S_VCROSS]):
            s[_S_ILOCK] = cmd
            s[_S_MEM] = 1.0
            nxt = 3
        elif dec <= a_minus:
            nxt = 7 if s[_S_MEM] > 0.5 else 1  # false alarm; no memory yet: driver's build
    elif phase == 3:
        if locked:
            cmd = max(cmd - g[_RB_RREL] * dt, 0.0)
        else:
            cmd = max(cmd - g[_RB_RREL] * dt, min(cmd, g[_RB_FLOOR] * s[_S_ILOCK]))
            if dec <= a_minus:
                nxt = 4
    elif phase == 4:
        if locked:
            s[_S_ILOCK] = cmd
            nxt = 3
        elif -dec > a_big:
            nxt = 5
        elif -dec > a_plus:
            s[_S_SEENAP] = 1.0
        elif s[_S_SEENAP] > 0.5:
            nxt = 7  # reacceleration over: the wheel runs with the body again
        elif dec > a_minus:
            s[_S_ILOCK] = cmd
            nxt = 3
        elif s[_S_TIMER] > g[_RB_TREC] and dec > 0.0:
            nxt = 7  # no reacceleration, decelerating with the body: it was stable; rebuild
        elif s[_S_TIMER] > g[_RB_THOLD]:
            cmd = max(cmd - g[_RB_RREL] * dt, 0.0)  # low friction: release further until +a
    elif phase == 5:
        cmd += g[_RB_RAPP] * dt
        if -dec <= a_big:
            nxt = 6
    elif phase == 6:
        if -dec > a_big:
            nxt = 5
        elif -dec <= a_plus:
            nxt = 7
    else:  # phase 7
        if s[_S_MEM] > 0.5 and g[_RB_BREL] > 0.0 and cmd < s[_S_ILOCK]:
            cmd += min(g[_RB_RSLOW], g[_RB_BREL] * s[_S_ILOCK]) * dt
        else:
            cmd += g[_RB_RSLOW] * dt
        if dec > a_minus or locked:
            nxt = 2
    if nxt != phase:
        if (nxt == 2 or nxt == 6) and g[_RB_TACT] > 0.0:
            cmd = min(cmd, s[_S_IHAT])  # hold: the field where the actuator has it now
        if nxt == 3:
            s[_S_IMIN] = s[_S_IHAT] if g[_RB_TACT] > 0.0 else cmd
        if nxt == 4:
            cmd = max(cmd, g[_RB_HOLD4] * s[_S_IHAT])
        if nxt == 7 and (phase == 4 or phase == 6):
            i_min = s[_S_IMIN]
            cmd = max(cmd, i_min + g[_RB_STEP] * (s[_S_ILOCK] - i_min))
        if nxt == 2:
            s[_S_VCROSS] = v_wheel
        s[_S_TIMER] = 0.0
        s[_S_DROP] = 0.0
        s[_S_SEENAP] = 0.0
        s[_S_PHASE] = float(nxt)
    cmd = min(max(cmd, 0.0), dem)
    s[_S_CMD] = cmd
    t_act = g[_RB_TACT]
    if t_act > 0.0:
        s[_S_IHAT] += (cmd - s[_S_IHAT]) * dt / (t_act + dt)
    else:
        s[_S_IHAT] = cmd
    if s[_S_PHASE] > 2.5 and s[_S_PHASE] < 4.5:  # phases 3, 4: the field's lowest
        s[_S_IMIN] = min(s[_S_IMIN], s[_S_IHAT])
    return cmd
