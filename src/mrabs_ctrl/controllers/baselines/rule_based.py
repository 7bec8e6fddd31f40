"""A production-style (Bosch) ABS cycle on wheel speed and wheel deceleration only.

Pressure build / hold / release / reapply driven *only* by the wheel speed and the wheel's
circumferential deceleration, with the three thresholds ``-a``, ``+a`` and ``+A`` of production
ABS (Bosch, *Automotive Handbook*, chapter "Antilock braking system", control cycle on high
and low friction). It never reads the slip, the body speed or the slip reference.
"""

from __future__ import annotations

import math

import numpy as np

from ...design.params import Design, G
from ...errors import InputError
from ..actuator import actuator_time
from ..protocol import Controller
from ._rule_kernel import (  # noqa: F401  (layout re-exported for the tests)
    _N_RB_STATE,
    _RB_AB,
    _RB_AM,
    _RB_AP,
    _RB_BREL,
    _RB_DV,
    _RB_DVREL,
    _RB_FLOOR,
    _RB_HOLD4,
    _RB_LRATE,
    _RB_NG,
    _RB_RAPP,
    _RB_RREL,
    _RB_RSLOW,
    _RB_STEP,
    _RB_TACT,
    _RB_TAU,
    _RB_THOLD,
    _RB_TREC,
    _RB_TREF,
    _RB_VLOCK,
    _S_AREF,
    _S_CMD,
    _S_DEC,
    _S_DROP,
    _S_IHAT,
    _S_ILOCK,
    _S_IMIN,
    _S_MEM,
    _S_PHASE,
    _S_SEENAP,
    _S_TIMER,
    _S_VCROSS,
    PHASES,
    _rule_based_kernel,
)

__all__ = [
    "ACTUATOR_MODEL",
    "ACTUATOR_TIME_FLOOR",
    "BUILD_MEMORY_RATE",
    "BUILD_RATE",
    "DIVERGENCE_SLIP",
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
# so the same cycle runs on a 20 ms or a 0.16 s actuator. Tuned (stop on every road, no lock,
# then the mean efficiency and the gap to the actuator ceiling) on a set disjoint from the
# validation matrix of tests/test_closed_loop.py (100 km/h; quarter car asphalt_dry /
# asphalt_wet / snow, motorcycle asphalt_wet / cobblestone_wet / snow; the dry<->wet asphalt
# mu-jumps): quarter car concrete_dry, cobblestone_dry, cobblestone_wet, magic_formula_dry
# at 100 km/h, asphalt_dry at 80, asphalt_wet at 60, snow at 80; motorcycle concrete_dry,
# cobblestone_dry at 100, asphalt_wet at 60, snow at 80, cobblestone_wet at 80; the quarter
# car's concrete_dry <-> cobblestone_wet jump at 15 m/s from 80 km/h; MR brake, checked on
# the hydraulic brake and a fast actuator (no lock) and with the MR-built cycle on the
# hydraulic brake (compare_brakes).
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
REAPPLY_STEP = 0.8
"""Phase-7 start between the lowest and the starting field of the last release [-] (0.6,
the old value, rebuilds from further down: mean gap to the ceiling on the tuning set 0.005
wider)."""
ACTUATOR_MODEL = 1.0
"""Time constant of the cycle's internal actuator model [tau_a]: a first-order lag of the
command, the field-equivalent current the actuator has reached (the pressure model of
production ABS, which measures no wheel pressure either). A hold freezes the command at
this estimate, the memories ``i_lock`` / ``i_min`` are taken from it: holding the
*command* of a slow coil lets its field rise on for ~tau_a, past the friction peak. 0.5
(faster than the coil) widens the mean gap to the ceiling on the tuning set by 0.008 and
locks the motorcycle on dry concrete; 2 (slower) by 0.002."""
DIVERGENCE_SLIP = 0.1
"""Slip a diverging wheel gains in one actuator time [-]: the deceleration threshold is
``min(-a, a_ref + (DIVERGENCE_SLIP / tau_a) omega R)``, ``a_ref`` the stable wheel's
filtered deceleration (the body's, filter tau_a). A wheel's deceleration exceeds the
body's by ``v dlambda/dt``, which at low speed stays below ``-a`` until the slip is deep;
the eddy-limited release (~0.4 s) then comes too late (motorcycle snow at 80 km/h: rear
lock at 3.3 m/s). Flags a slip rate of 0.1 per tau_a (0.6 1/s on the quarter car's coil);
0.05 releases too often (lowest tuning efficiency 0.60 against 0.78), 0.2 locks the
motorcycle on wet asphalt at 60 km/h."""
SPEED_DROP = 0.25
"""Phase-2 release threshold on the wheel's lag behind the ``-a`` line [m/s] (the old
0.5 m/s, chosen on the 20 ms coil). The slow coil's release acts ~tau_a after it starts, so
the confirmation must be shorter (0.5: the motorcycle front locks on dry concrete at the end
of the stop; 0.2 locks it again through over-frequent releases)."""
SPEED_DROP_FRACTION = 0.015
"""Relative phase-2 threshold, fraction of the wheel speed at the ``-a`` crossing [-] (the
old 0.03; halved with :data:`SPEED_DROP`)."""
RELEASE_HOLD = 0.5
"""On entering phase 4 (the wheel stopped diverging) the command is held at no less than
this fraction of the modelled field [-]. A release to zero on a slow coil keeps the field
falling for its eddy-limited ~0.4 s after the wheel has recovered (the slip falls far below
the peak); 0 (the old cycle) widens the mean gap to the ceiling on the tuning set by
0.011, 0.8 locks the motorcycle on snow."""
BUILD_MEMORY_RATE = 0.2
"""Phase-7 build ramp below the memory ``i_lock`` [i_lock / tau_a], so the build takes the
same time on snow (i_lock ~3 A) as on dry asphalt (~17 A); above ``i_lock`` (the friction
has risen, or the memory came from a false alarm) the absolute :data:`BUILD_RATE`."""
RELEASE_FLOOR = 0.0
"""Phase-3 release floor, fraction of the command at the release start [-]: none. A slow
actuator's current lags the command, so any floor holds the torque up while the wheel
diverges (0.2, the old value, and 0.1 lock more often on the tuning set)."""


def rule_based_controller(
    design: Design,
    *,
    road: object = None,
    a_minus: float = 1.4 * G,
    a_plus: float = 0.8 * G,
    a_big: float = 4.5 * G,
    speed_drop: float = SPEED_DROP,
    release_rate: float = RELEASE_RATE,
    reapply_rate: float = REAPPLY_RATE,
    build_rate: float = BUILD_RATE,
    hold_time: float = HOLD_TIME,
    decel_filter: float = 0.0,
    reapply_step: float = REAPPLY_STEP,
    release_floor: float = RELEASE_FLOOR,
    speed_drop_fraction: float = SPEED_DROP_FRACTION,
    lock_speed: float = 1.0,
    recover_time: float = RECOVER_TIME,
    build_memory_rate: float = BUILD_MEMORY_RATE,
    actuator_model: float = ACTUATOR_MODEL,
    divergence_slip: float = DIVERGENCE_SLIP,
    release_hold: float = RELEASE_HOLD,
) -> Controller:
    """Production-style ABS cycle on wheel speed and wheel deceleration only.

    The logic sees the wheel's circumferential deceleration ``d = -d(omega R)/dt``
    (``M_WDECEL``, a backward difference of the measured wheel speed; ``d < 0`` is
    reacceleration), the measured wheel speed (``M_OMEGA``, ``M_RADIUS``), the driver's
    demand and the sample time. It keeps its own command and a model of the actuator (a
    first-order lag ``actuator_model * tau_a`` of the command, ``i_hat``: what the field has
    reached) and never reads the slip, the body speed or the slip reference (``M_SLIP``,
    ``M_V``, ``M_SLIP_REF``): a production ABS has none of them. Nor does it read the
    measured current (``M_CURRENT``): like the pressure model of a hydraulic ABS, which
    measures no wheel pressure, the model stands in for it.

    State machine (phase numbers as in the Bosch control cycle, :data:`PHASES`; ``a`` =
    ``a_minus``, ``+a`` = ``a_plus``, ``A`` = ``a_big``)::

        phase | command                   | leaves when                        | to
        ------+---------------------------+------------------------------------+----
          1   | driver demand (build)     | d > a (-a exceeded), or locked     | 2
          2   | hold at i_hat             | int (d - a) dt > dv_rel, or locked | 3
              |                           | d <= a: false alarm (no release    | 7
              |                           | yet: back to the driver's build)   | (1)
          3   | release at release_rate,  | d <= a and not locked              | 4
              | not below release_floor * |                                    |
              | (command at release start;|                                    |
              | no floor while locked)    |                                    |
          4   | hold; after hold_time     | locked                             | 3
              | without +a: release on at | -d > A         (high friction)     | 5
              | release_rate              | -d fell below +a after exceeding it| 7
              |                           | d > a          (still diverging)   | 3
              |                           | recover_time without +a and d > 0  | 7
          5   | reapply at reapply_rate   | -d <= A                            | 6
          6   | hold at i_hat             | -d > A                             | 5
              |                           | -d <= +a                           | 7
          7   | build at build_rate (below| d > a, or locked                   | 2
              | i_lock after a release:   |                                    |
              | build_memory_rate i_lock) |                                    |

    with ``dv_rel = min(speed_drop, speed_drop_fraction * v_w0)``, ``v_w0`` the wheel's
    circumferential speed ``omega R`` at the ``-a`` crossing, and *locked* meaning
    ``omega R < lock_speed``: a wheel that has stopped turning shows no deceleration at all
    (``d = 0``), so the deceleration alone would take it for a stable one. The threshold
    ``a`` is ``min(a_minus, a_ref + (divergence_slip / tau_a) omega R)``, ``a_ref`` the
    wheel's deceleration filtered (time constant tau_a) while it builds stably (phases 1, 7):
    at low speed a diverging wheel decelerates only ``v dlambda/dt`` faster than the body,
    below ``a_minus`` until its slip is deep.

    On entering phase 4 the command is held at no less than ``release_hold * i_hat`` (a slow
    field would otherwise go on falling after the wheel has recovered). On entering phase 7
    from 4 or 6 the command jumps to at least ``i_min + reapply_step * (i_lock - i_min)``
    (``i_lock``: the modelled field when the last release began, ``i_min``: its lowest
    during that release), the pressure memory of production logics. The command is kept
    in ``[0, demand]`` (anti-windup); the cycle restarts in phase 1 when ABS engages
    (``M_FIRST``) and returns the demand while ABS is inactive.

    Phase 2 stands in for the Bosch slip threshold (which needs a vehicle-speed estimate):
    the release starts once the wheel has fallen ``dv_rel`` behind a line through its speed
    at the ``-a`` crossing with slope ``-a``, i.e. once it has clearly decelerated faster
    than the vehicle can. The relative part (1.5 % of the wheel speed, like a slip
    threshold) takes over below about 17 m/s, where the slip dynamics are fast (their pole
    scales with ``1/v``). A ``-a`` crossing caused by a fast build (slip still rising on the
    stable side of the friction peak) ends in phase 7 instead, or, before any release, in
    phase 1: with no memory of a lock level yet there is no reason to build slowly.

    Rates and times are actuator-relative (``tau_a``:
    :func:`~mrabs_ctrl.controllers.actuator.actuator_time`, the coil's small-signal lag
    on its driver or the hydraulic lag plus delay, not below
    :data:`ACTUATOR_TIME_FLOOR`): a rate ``r`` ramps the command at ``r i_max / tau_a``
    [A/s], a time ``t`` lasts ``t tau_a`` [s]. The same cycle then runs on any brake; the
    actuator's lag, not the tyre, sets how soon a release or a build takes effect. The
    module constants (:data:`RELEASE_RATE` ... :data:`BUILD_MEMORY_RATE`) record the set they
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
    - ``lock_speed`` 1 m/s (half the 2 m/s ABS cut-off).
    - :data:`SPEED_DROP`, :data:`SPEED_DROP_FRACTION`, :data:`REAPPLY_STEP`,
      :data:`DIVERGENCE_SLIP`, :data:`RELEASE_HOLD`, :data:`ACTUATOR_MODEL`, and the rates
      and times :data:`RELEASE_RATE` (a step for the actuator), :data:`REAPPLY_RATE`,
      :data:`BUILD_RATE`, :data:`BUILD_MEMORY_RATE`, :data:`HOLD_TIME`,
      :data:`RECOVER_TIME`, :data:`RELEASE_FLOOR` (their docstrings give the reasons and the
      tuning set).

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
    build_memory_rate : float
        Phase-7 ramp below the memory ``i_lock`` after a release [i_lock / tau_a], ``>= 0``
        (0: :data:`BUILD_RATE` throughout).
    actuator_model : float
        Time constant of the internal actuator model [tau_a, unfloored], ``>= 0`` (0: the
        model is the command, the cycle of an instant actuator).
    divergence_slip : float
        Slip per actuator time that lowers the deceleration threshold at low speed [-],
        ``>= 0`` (0: ``a_minus`` throughout).
    release_hold : float
        Phase-4 entry hold, fraction of the modelled field, in ``[0, 1]`` [-] (0: keep the
        released command).

    Returns
    -------
    Controller
        Name ``"rule_based"``; gains ``(n_wheels, 19)`` in absolute units ([A/s], [s]),
        ``info["actuator_time"]`` the ``tau_a`` per wheel [s]; state ``(n_wheels, 12)`` =
        ``[phase, command, timer, speed drop, filtered decel, i_lock, +a seen, i_min,
        v_w0, i_hat, memory set, a_ref]``.

    Raises
    ------
    ValueError
        A non-finite or non-positive threshold or rate, ``a_big <= a_plus``, a negative hold
        time, filter constant or model option, ``reapply_step`` or ``release_hold`` outside
        ``[0, 1]`` or ``release_floor`` outside ``[0, 1)``.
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
    extra = {
        "build_memory_rate": build_memory_rate,
        "actuator_model": actuator_model,
        "divergence_slip": divergence_slip,
    }
    for key, val in (("hold_time", hold_time), ("decel_filter", decel_filter), *extra.items()):
        x = float(val)
        if not (math.isfinite(x) and x >= 0.0):
            raise InputError(f"rule_based: {key} = {val!r} must be a finite number >= 0")
    for key, val in (("reapply_step", reapply_step), ("release_hold", release_hold)):
        x = float(val)
        if not (math.isfinite(x) and 0.0 <= x <= 1.0):
            raise InputError(f"rule_based: {key} = {val!r} must be in [0, 1]")
    step = float(reapply_step)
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
        rows[w, _RB_BREL] = build_memory_rate / tau
        rows[w, _RB_LRATE] = divergence_slip / tau
        rows[w, _RB_TREF] = tau
        rows[w, _RB_HOLD4] = release_hold
        rows[w, _RB_TACT] = actuator_model * actuator_time(design, w)
    state = np.zeros((n, _N_RB_STATE))
    state[:, _S_PHASE] = 1.0
    info = {key: float(val) for key, val in vals.items()}
    info.update(
        hold_time=float(hold_time),
        decel_filter=float(decel_filter),
        reapply_step=step,
        release_floor=floor,
        release_hold=float(release_hold),
        actuator_time=tuple(taus),
        **{key: float(val) for key, val in extra.items()},
    )
    return Controller("rule_based", rows, state, _rule_based_kernel, info)
