"""A production-style (Bosch) ABS cycle on wheel speed and wheel deceleration only.

Pressure build / hold / release / reapply driven *only* by the wheel speed and the wheel's
circumferential deceleration, with the three thresholds ``-a``, ``+a`` and ``+A`` of production
ABS (Bosch, *Automotive Handbook*, chapter "Antilock braking system", control cycle on high
and low friction). It never reads the slip, the body speed or the slip reference.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ...design.params import Design, G
from ...errors import InputError
from ..actuator import actuator_time
from ..protocol import (
    KERNEL_SIGNATURE,
    M_ACTIVE,
    M_DEMAND,
    M_DT,
    M_FIRST,
    M_OMEGA,
    M_RADIUS,
    M_WDECEL,
    Controller,
)

__all__ = [
    "ACTUATOR_TIME_FLOOR",
    "BUILD_RATE",
    "HOLD_TIME",
    "PHASES",
    "REAPPLY_RATE",
    "REAPPLY_STEP",
    "RECOVER_TIME",
    "RELEASE_FLOOR",
    "RELEASE_RATE",
    "rule_based_controller",
]

# Actuator-relative constants: rates in i_max per actuator time constant tau_a (actuator_time:
# the coil's small-signal lag on its driver, or the hydraulic lag + delay), times in tau_a,
# so the same cycle runs on a 20 ms or a 0.16 s actuator. Tuned (stop on every road, no lock
# on dry roads, fewest locks elsewhere) on a set disjoint from the validation matrix of
# tests/test_closed_loop.py (100 km/h; quarter car asphalt_dry / asphalt_wet / snow,
# motorcycle asphalt_wet / cobblestone_wet / snow): quarter car concrete_dry,
# cobblestone_dry, cobblestone_wet, magic_formula_dry at 100 km/h, asphalt_dry at 80,
# asphalt_wet at 60, snow at 80; motorcycle asphalt_dry, concrete_dry, cobblestone_dry at 100,
# asphalt_wet at 60, snow at 80, cobblestone_wet at 80; MR brake, checked on the hydraulic.
RELEASE_RATE = 10.0
"""Release ramp [i_max / tau_a]: a step for the actuator. (0.67, the old 200 A/s on a 6 A,
20 ms coil, lets the slow coil's current rise ~0.1 s into the release: locks at 60 km/h.)"""
ACTUATOR_TIME_FLOOR = 0.02
"""Shortest actuator time constant the cycle scales with [s]: below it the wheel, not the
actuator, sets how fast the cycle may go (the slip pole, ~10-50 1/s at ABS speeds; the
1 ms control sample), so a faster actuator runs the cycle of a 20 ms one."""
REAPPLY_RATE = 0.3
"""Fast reapply ramp (phase 5) [i_max / tau_a]."""
BUILD_RATE = 0.1
"""Slow build ramp (phase 7) [i_max / tau_a] (the old 0.03: quarter-car dry-road efficiency
0.60-0.65 on the tuning set, 0.1: 0.71-0.81; 0.2 locks more on snow)."""
HOLD_TIME = 0.8
"""Longest phase-4 hold without +a before releasing further [tau_a] (the old 16 ms)."""
RECOVER_TIME = 2.0
"""Longest phase-4 wait for +a before rebuilding [tau_a]. A slow actuator's release can
bring a wheel that was still stable (a ``-a`` crossing during a fast build on a dry road)
back without the reacceleration +a that ends phase 4; without this bound the cycle waited
there at zero command and the vehicle did not stop (quarter car, dry asphalt: efficiency
0.085). 1 tau_a recovers faster on dry roads but rebuilds before a wheel on snow has
reaccelerated (more locks), 3 the reverse."""
REAPPLY_STEP = 0.6
"""Phase-7 start between the lowest and the starting command of the last release [-]."""
RELEASE_FLOOR = 0.0
"""Phase-3 release floor, fraction of the command at the release start [-]: none. A slow
actuator's current lags the command, so any floor holds the torque up while the wheel
diverges (0.2, the old value, and 0.1 lock more often on the tuning set)."""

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
_RB_NG = 14
# state layout
_S_PHASE = 0  # phase number (PHASES)
_S_CMD = 1  # current command [A]
_S_TIMER = 2  # time in the phase [s]
_S_DROP = 3  # phase 2: integral of (decel - a) [m/s]
_S_DEC = 4  # filtered deceleration [m/s^2]
_S_ILOCK = 5  # command when the last release began [A]
_S_SEENAP = 6  # phase 4: +a seen (1.0) or not
_S_IMIN = 7  # lowest command of the last release [A]
_S_VCROSS = 8  # wheel circumferential speed at the last -a crossing [m/s]
_N_RB_STATE = 9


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
    tau = g[_RB_TAU]
    if tau > 0.0:
        s[_S_DEC] += (raw - s[_S_DEC]) * dt / (tau + dt)
    else:
        s[_S_DEC] = raw
    dec = s[_S_DEC]  # wheel circumferential deceleration [m/s^2]; < 0: reacceleration
    a_minus = g[_RB_AM]
    a_plus = g[_RB_AP]
    a_big = g[_RB_AB]
    phase = int(s[_S_PHASE] + 0.5)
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
            nxt = 3
        elif dec <= a_minus:
            nxt = 7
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
        elif s[_S_TIMER] > g[_RB_TREC]:
            nxt = 7  # no reacceleration, no divergence: the wheel was stable; rebuild
        elif s[_S_TIMER] > g[_RB_THOLD]:
            cmd = max(cmd - g[_RB_RREL] * dt, 0.0)  # low friction: release further until +a
            s[_S_IMIN] = min(s[_S_IMIN], cmd)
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
        cmd += g[_RB_RSLOW] * dt
        if dec > a_minus or locked:
            nxt = 2
    if nxt != phase:
        if nxt == 4:
            s[_S_IMIN] = cmd
        if nxt == 7 and (phase == 4 or phase == 6):
            i_min = min(s[_S_IMIN], cmd)
            cmd = max(cmd, i_min + g[_RB_STEP] * (s[_S_ILOCK] - i_min))
        if nxt == 2:
            s[_S_VCROSS] = v_wheel
        s[_S_TIMER] = 0.0
        s[_S_DROP] = 0.0
        s[_S_SEENAP] = 0.0
        s[_S_PHASE] = float(nxt)
    cmd = min(max(cmd, 0.0), dem)
    s[_S_CMD] = cmd
    return cmd


def rule_based_controller(
    design: Design,
    *,
    road: object = None,
    a_minus: float = 1.4 * G,
    a_plus: float = 0.8 * G,
    a_big: float = 4.5 * G,
    speed_drop: float = 0.5,
    release_rate: float = RELEASE_RATE,
    reapply_rate: float = REAPPLY_RATE,
    build_rate: float = BUILD_RATE,
    hold_time: float = HOLD_TIME,
    decel_filter: float = 0.0,
    reapply_step: float = REAPPLY_STEP,
    release_floor: float = RELEASE_FLOOR,
    speed_drop_fraction: float = 0.03,
    lock_speed: float = 1.0,
    recover_time: float = RECOVER_TIME,
) -> Controller:
    """Production-style ABS cycle on wheel speed and wheel deceleration only.

    The logic sees the wheel's circumferential deceleration ``d = -d(omega R)/dt``
    (``M_WDECEL``, a backward difference of the measured wheel speed; ``d < 0`` is
    reacceleration), the measured wheel speed (``M_OMEGA``, ``M_RADIUS``), the driver's
    demand and the sample time. It keeps its own command and
    never reads the slip, the body speed or the slip reference (``M_SLIP``, ``M_V``,
    ``M_SLIP_REF``): a production ABS has none of them. The measured coil current is not read
    either, because with the hydraulic brake that slot holds the line pressure [Pa].

    State machine (phase numbers as in the Bosch control cycle, :data:`PHASES`; ``a`` =
    ``a_minus``, ``+a`` = ``a_plus``, ``A`` = ``a_big``)::

        phase | command                   | leaves when                        | to
        ------+---------------------------+------------------------------------+----
          1   | driver demand (build)     | d > a (-a exceeded), or locked     | 2
          2   | hold                      | int (d - a) dt > dv_rel, or locked | 3
              |                           | d <= a         (false alarm)       | 7
          3   | release at release_rate,  | d <= a and not locked              | 4
              | not below release_floor * |                                    |
              | (command at release start;|                                    |
              | no floor while locked)    |                                    |
          4   | hold; after hold_time     | locked                             | 3
              | without +a: release on at | -d > A         (high friction)     | 5
              | release_rate              | -d fell below +a after exceeding it| 7
              |                           | d > a          (still diverging)   | 3
              |                           | recover_time without +a (stable)   | 7
          5   | reapply at reapply_rate   | -d <= A                            | 6
          6   | hold                      | -d > A                             | 5
              |                           | -d <= +a                           | 7
          7   | build at build_rate       | d > a, or locked                   | 2

    with ``dv_rel = min(speed_drop, speed_drop_fraction * v_w0)``, ``v_w0`` the wheel's
    circumferential speed ``omega R`` at the ``-a`` crossing, and *locked* meaning
    ``omega R < lock_speed``: a wheel that has stopped turning shows no deceleration at all
    (``d = 0``), so the deceleration alone would take it for a stable one.

    On entering phase 7 from 4 or 6 the command jumps to at least
    ``i_min + reapply_step * (i_lock - i_min)`` (``i_lock``: command when the last release
    began, ``i_min``: lowest command of that release), the pressure memory of production
    logics. The command is kept in ``[0, demand]`` (anti-windup); the cycle restarts in
    phase 1 when ABS engages (``M_FIRST``) and returns the demand while ABS is inactive.

    Phase 2 stands in for the Bosch slip threshold (which needs a vehicle-speed estimate):
    the release starts once the wheel has fallen ``dv_rel`` behind a line through its speed
    at the ``-a`` crossing with slope ``-a``, i.e. once it has clearly decelerated faster
    than the vehicle can. The relative part (3 % of the wheel speed, like a slip threshold)
    takes over below about 17 m/s, where the slip dynamics are fast (their pole scales with
    ``1/v``) and a fixed 0.5 m/s would let the wheel lock. A ``-a`` crossing
    caused by a fast build (slip still rising on the stable side of the friction peak) ends
    in phase 7 instead.

    Rates and times are actuator-relative (``tau_a``:
    :func:`~mrabs_ctrl.controllers.actuator.actuator_time`, the coil's small-signal lag
    on its driver or the hydraulic lag plus delay, not below
    :data:`ACTUATOR_TIME_FLOOR`): a rate ``r`` ramps the command at ``r i_max / tau_a``
    [A/s], a time ``t`` lasts ``t tau_a`` [s]. The same cycle then runs on any brake; the
    actuator's lag, not the tyre, sets how soon a release or a build takes effect. The
    module constants (:data:`RELEASE_RATE` ... :data:`RECOVER_TIME`) record the set they
    were tuned on, which excludes the validation matrix of ``tests/test_closed_loop.py``.

    Threshold choice (one set for both vehicles; the deceleration thresholds are the
    earlier version's, chosen on the 20 ms coil):

    - ``-a = 1.4 g``: must exceed the largest body deceleration of a stable stop, ``mu* g``
      = 1.17 g on dry asphalt (the motorcycle is also lift-capped at ``g a/h`` = 1.17 g),
      else the logic releases a stable wheel. Past the friction peak the brake-torque excess
      decelerates the wheel at 3-7 g (up to 19 g at the motorcycle front on dry asphalt), so
      the threshold is crossed within milliseconds on every road. Lower values (1.2 g) cut
      the build short on dry asphalt; higher ones (2 g) detect late on wet roads.
    - ``+a = 0.8 g``: a wheel that reaccelerates faster than this is recovering from a slip
      excursion; once the reacceleration falls back below ``+a`` it runs with the body again
      and the command is rebuilt.
    - ``+A = 4.5 g``: after a release the wheel reaccelerates at up to 2.5-4 g on snow and
      3.5-5 g on wet cobblestone but 9-30 g on asphalt (measured), so ``+A`` flags high
      friction, where the command is reapplied fast.
    - ``speed_drop`` 0.5 m/s, ``speed_drop_fraction`` 0.03, ``lock_speed`` 1 m/s (half the
      2 m/s ABS cut-off), ``reapply_step`` 0.6.
    - Rates and times: :data:`RELEASE_RATE` (a step for the actuator), :data:`REAPPLY_RATE`,
      :data:`BUILD_RATE`, :data:`HOLD_TIME`, :data:`RECOVER_TIME`, :data:`RELEASE_FLOOR`
      (their docstrings give the reasons and the tuning set).

    Parameters
    ----------
    design : Design
        Sets the number of wheels.
    road : object
        Ignored: the logic does not know the road (registry signature).
    a_minus : float
        ``-a``, deceleration threshold, given as a positive number [m/s^2].
    a_plus : float
        ``+a``, reacceleration threshold [m/s^2].
    a_big : float
        ``+A``, large reacceleration threshold, ``> a_plus`` [m/s^2].
    speed_drop : float
        Phase-2 release threshold on the wheel's speed lag behind the ``-a`` line [m/s]
        (absolute part of ``dv_rel``).
    release_rate : float
        Command ramp while releasing [i_max / tau_a].
    reapply_rate : float
        Command ramp while reacceleration exceeds ``+A`` [i_max / tau_a].
    build_rate : float
        Slow command ramp of phase 7 [i_max / tau_a].
    hold_time : float
        Longest hold in phase 4 without reaching ``+a`` before releasing further [tau_a].
    decel_filter : float
        Time constant of a first-order filter on the measured deceleration [s] (0: none;
        use a few ms with an encoder).
    reapply_step : float
        Phase-7 start level between the lowest and the starting command of the last
        release, in ``[0, 1]`` [-].
    release_floor : float
        Phase-3 release stops at this fraction of the command at the release start, in
        ``[0, 1)`` [-] (phase 4 releases further if the wheel does not reaccelerate).
    speed_drop_fraction : float
        Relative phase-2 threshold, a fraction of the wheel speed at the ``-a`` crossing
        [-].
    lock_speed : float
        Wheel circumferential speed ``omega R`` below which the wheel counts as locked
        [m/s]; keep it below the ABS cut-off speed.
    recover_time : float
        Longest phase-4 wait for ``+a`` before rebuilding (phase 7) [tau_a]; longer than
        ``hold_time`` (else phase 4 never releases further).

    Returns
    -------
    Controller
        Name ``"rule_based"``; gains ``(n_wheels, 14)`` in absolute units ([A/s], [s]),
        ``info["actuator_time"]`` the ``tau_a`` per wheel [s]; state ``(n_wheels, 9)`` =
        ``[phase, command, timer, speed drop, filtered decel, i_lock, +a seen, i_min,
        v_w0]``.

    Raises
    ------
    ValueError
        A non-finite or non-positive threshold or rate, ``a_big <= a_plus``, a negative hold
        time or filter constant, ``reapply_step`` outside ``[0, 1]`` or ``release_floor``
        outside ``[0, 1)``.
    """
    vals = {
        "a_minus": a_minus,
        "a_plus": a_plus,
        "a_big": a_big,
        "speed_drop": speed_drop,
        "release_rate": release_rate,
        "reapply_rate": reapply_rate,
        "build_rate": build_rate,
        "speed_drop_fraction": speed_drop_fraction,
        "lock_speed": lock_speed,
        "recover_time": recover_time,
    }
    for key, val in vals.items():
        x = float(val)
        if not (math.isfinite(x) and x > 0.0):
            raise InputError(f"rule_based: {key} = {val!r} must be a finite number > 0")
    if float(a_big) <= float(a_plus):
        raise InputError(
            f"rule_based: a_big = {a_big!r} m/s^2 must exceed a_plus = {a_plus!r} m/s^2 "
            "(+A is the large reacceleration threshold)"
        )
    for key, val in (
        ("hold_time", hold_time),
        ("decel_filter", decel_filter),
    ):
        x = float(val)
        if not (math.isfinite(x) and x >= 0.0):
            raise InputError(f"rule_based: {key} = {val!r} must be a finite number >= 0 [s]")
    step = float(reapply_step)
    if not (math.isfinite(step) and 0.0 <= step <= 1.0):
        raise InputError(f"rule_based: reapply_step = {reapply_step!r} must be in [0, 1]")
    floor = float(release_floor)
    if not (math.isfinite(floor) and 0.0 <= floor < 1.0):
        raise InputError(f"rule_based: release_floor = {release_floor!r} must be in [0, 1)")
    row = np.zeros(_RB_NG)
    row[_RB_AM] = a_minus
    row[_RB_AP] = a_plus
    row[_RB_AB] = a_big
    row[_RB_DV] = speed_drop
    row[_RB_RREL] = release_rate
    row[_RB_RAPP] = reapply_rate
    row[_RB_RSLOW] = build_rate
    row[_RB_THOLD] = hold_time
    row[_RB_TAU] = decel_filter
    row[_RB_STEP] = step
    row[_RB_FLOOR] = floor
    row[_RB_DVREL] = speed_drop_fraction
    row[_RB_VLOCK] = lock_speed
    n = design.vehicle.n_wheels
    rows = np.tile(row, (n, 1))
    taus = []
    for w in range(n):
        i_max = design.brakes[w].mr.driver.i_max
        tau = max(actuator_time(design, w), ACTUATOR_TIME_FLOOR)
        taus.append(tau)
        rows[w, _RB_RREL] = release_rate * i_max / tau
        rows[w, _RB_RAPP] = reapply_rate * i_max / tau
        rows[w, _RB_RSLOW] = build_rate * i_max / tau
        rows[w, _RB_THOLD] = hold_time * tau
        rows[w, _RB_TREC] = recover_time * tau
    state = np.zeros((n, _N_RB_STATE))
    state[:, _S_PHASE] = 1.0
    info = {key: float(val) for key, val in vals.items()}
    info.update(
        hold_time=float(hold_time),
        decel_filter=float(decel_filter),
        reapply_step=step,
        release_floor=floor,
        actuator_time=tuple(taus),
    )
    return Controller("rule_based", rows, state, _rule_based_kernel, info)
