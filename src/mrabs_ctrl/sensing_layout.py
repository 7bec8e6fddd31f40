"""Defaults and packed layouts of the realistic sensing (docs/model.md#sensing-and-timing).

The scenario's sensor options and the estimator's constants travel to the compiled kernels
of :mod:`mrabs_ctrl.sensing` as one float vector ``sp`` (``S_*`` slots, built by
:func:`pack_sensing`); the encoder state ``enc[w, E_*]`` and the estimator state
``est[X_*]`` are arrays of the compiled loop. Every default states its unit and source.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .design.params import G

__all__ = [
    "ACCEL_BIAS",
    "ACCEL_NOISE",
    "BIAS_MAX",
    "BIAS_PRIOR",
    "DECEL_MAX",
    "DECEL_MIN",
    "EDGE_JITTER",
    "ENC_RING",
    "N_ENC",
    "N_EST",
    "N_SP",
    "SENSING_MODES",
    "SPEED_WINDOW",
    "pack_sensing",
]

SENSING_MODES = {"ideal": 0, "realistic": 1}
"""``sensing`` scenario values and their codes."""

# --- defaults (docs/model.md#sensing-and-timing) ---------------------------------------------
EDGE_JITTER = 0.002
"""Standard deviation of a tooth edge's angle, as a fraction of the tooth pitch [-]
(estimate: tone-ring pitch error and sensor switching jitter of active wheel-speed sensors,
a few tenths of a percent of the period; 0.2 % gives a 0.3 % period-to-period speed error)."""
SPEED_WINDOW = 2e-3
"""Time window of the wheel-speed fit [s]: a quadratic through the edges of the most whole
tooth periods inside the last ``SPEED_WINDOW``, at least two (Merry et al. 2010). On a
48-tooth ring two periods exceed 2 ms at any speed below 140 km/h, so the fit is the
quadratic through the last three edges; a 6 ms window (up to 4 periods) lagged the ABS
cycles (100 km/h, 96 stops: 10 % more locked time, mu-jump RMS 0.29-0.30 against 0.25-0.27)."""
ENC_RING = 8
"""Edge times kept per wheel [-] (the window holds at most ``ENC_RING - 1`` periods)."""
ACCEL_BIAS = 0.05
"""Residual accelerometer offset after the ECU's offset learning [m/s^2] (estimate: ~5 mg;
the raw zero-g offset of automotive MEMS accelerometers, tens of mg, is learnt against the
wheel speeds while cruising; the residual is what this stop cannot see)."""
ACCEL_NOISE = 0.05
"""Accelerometer white noise per 1 ms sample, standard deviation [m/s^2] (estimate: a noise
density of ~200 ug/sqrt(Hz) over a 500 Hz bandwidth)."""
DECEL_MAX = 1.5 * G
"""Largest deceleration the estimator believes [m/s^2]: 1.5 g, above the highest preset
friction peak (1.17, dry asphalt) with margin; an accelerometer reading above it is clipped."""
DECEL_MIN = -0.3 * G
"""Smallest deceleration the estimator believes [m/s^2]: a braking vehicle does not speed
up by more than 0.3 g (a 17 deg downhill)."""
WHEEL_SIGMA_REL = 0.003
"""Relative standard deviation of the fastest-wheel speed as a measurement of the body speed
[-] (the period jitter of :data:`EDGE_JITTER` over one pitch, ``sqrt(2)`` x 0.2 %)."""
WHEEL_SIGMA_ABS = 0.02
"""Absolute floor of that standard deviation [m/s] (tooth quantisation at walking speed)."""
GATE_SIGMAS = 2.0
"""The fastest wheel corrects the estimate only while it is less than this many of its
standard deviations below it [-]: a slower wheel is slipping (a braked tyre slips ~1 % per
0.3 g of deceleration) and is only a lower bound of the speed; fed to the filter, its slip
would be learnt as accelerometer bias."""
SLIP_GATE = 0.01
"""... and only while it is less than this slip below it [-] (plus the gate's noise)."""
BIAS_PRIOR = ACCEL_BIAS
"""Prior standard deviation of the accelerometer bias [m/s^2]: the expected residual offset
(the filter does not know the actual one)."""
BIAS_MAX = 4.0 * ACCEL_BIAS
"""Largest accelerometer bias the estimator may learn [m/s^2] (four times the expected
residual offset)."""
BIAS_WALK = 1e-5
"""Random-walk intensity of the bias state [(m/s^2)^2 / s] (a bias that drifts by ~0.003
m/s^2 in a second)."""
SPEED_SIGMA0 = 0.01
"""Initial standard deviation of the speed estimate [m/s] (estimate: the filter has tracked
the freely rolling wheels while cruising, ``sqrt(T s_a s_w)`` ~ 0.01 m/s in steady state)."""
RELEASE_CURRENT = 0.02
"""A wheel's brake counts as released below this fraction of ``I_max`` of its measured
(field-equivalent) current [-]: its tyre then carries no brake force and rolls freely."""
RELEASE_SETTLE = 0.1
"""Time after a release before the wheel counts as rolling freely [s]: a lightly loaded
motorcycle rear wheel takes ~30 ms to spin up once its brake pressure has decayed
(measured); at 50 ms its reading was still 1-2 % slow and dragged the estimate down."""
RISE_WINDOW = 0.02
"""A released wheel counts as rolling freely only once its reading has stopped rising: it
fell over the last check interval of this length [s] (a free wheel slows with the vehicle; a
wheel still spinning up from a lock on snow, 1-2 % slow, rises by ~0.1 m/s in 20 ms, more
than the reading's jitter)."""
LOWER_BOUND_SIGMAS = 3.0
"""The estimate stays above the fastest wheel minus this many of its standard deviations."""
FREE_GATE_SIGMAS = 4.0
"""A freely rolling wheel corrects the estimate both ways unless it is this many standard
deviations away [-] (an outlier gate only: a drift of twice the expected bias stays inside)."""
FREE_SLIP = 0.01
"""Standard deviation of a freely rolling wheel's slip [-]: it is not exactly 0 (a free wheel
decelerating with the vehicle needs a tyre force ``J d / R``, a slip of about -1 % on a
lightly loaded rear wheel, and the last of its spin-up); it adds ``FREE_SLIP v`` to the
wheel's standard deviation as a measurement of the speed."""
PROBE_SLIP = 0.01
"""The estimator asks for a probe (one wheel's brake released until it rolls freely) once
its speed standard deviation exceeds this fraction of the speed [-]: a 1 % slip
uncertainty, a tenth of a typical slip reference (choice; under continuous slip control no
wheel rolls freely, so the accelerometer bias integrates unobserved)."""
PROBE_GAP = 0.5
"""Least time between the end of a probe and the start of the next [s] (choice: bounds the
braking given away to a few percent)."""
PROBE_MAX = 0.3
"""Longest probe [s]: a wheel not rolling freely by then is given back to its controller."""
PROBE_HOLD = 0.02
"""Time a probed wheel corrects the estimate as a freely rolling wheel before its brake
is given back [s]: twenty samples learn about 85 % of a bias drift seen after 3 s (5: 55 %;
measured with :func:`mrabs_ctrl.sensing.estimator_update`)."""

# --- packed sensing vector (sp) ----------------------------------------------------------------
S_MODE = 0  # 0 ideal, 1 realistic
S_SEED = 1  # seed of the generator
S_JITTER = 2  # edge angle jitter, std [fraction of a pitch]
S_WINDOW = 3  # speed window [s]
S_ABIAS = 4  # accelerometer bias [m/s^2]
S_ANOISE = 5  # accelerometer noise std per sample [m/s^2]
S_G = 6  # gravity [m/s^2]
S_GRADE = 7  # road grade angle, uphill positive [rad]
S_DMAX = 8  # deceleration bounds [m/s^2]
S_DMIN = 9
S_BMAX = 10  # bias bound [m/s^2]
S_WREL = 11  # wheel measurement std: relative [-] and floor [m/s]
S_WABS = 12
S_GATE = 13  # gate [wheel sigmas]
S_QB = 14  # bias random walk [(m/s^2)^2/s]
S_PV0 = 15  # initial speed std [m/s]
S_LB = 16  # lower-bound sigmas [-]
S_BPRIOR = 17  # bias prior std [m/s^2]
S_SGATE = 18  # slip gate [-]
S_REL = 19  # release current fraction [-]
S_SETTLE = 20  # release settling time [s]
S_PSLIP = 21  # probe trigger: speed std over speed [-]
S_PGAP = 22  # least time between probes [s]
S_PMAX = 23  # longest probe [s]
S_PHOLD = 24  # free-rolling time of a probe [s]
S_FGATE = 25  # gate of a freely rolling wheel [sigmas]
S_FSLIP = 26  # slip std of a freely rolling wheel [-]
S_RISEW = 27  # check interval of a released wheel's spin-up [s]
S_PDEC = 28  # probe only below this sensed deceleration [m/s^2] (0: never)
S_TEETH = 29  # teeth of wheel 0; wheel w at S_TEETH + w
N_SP = S_TEETH  # length without the per-wheel teeth

# --- encoder state enc[w, :] ------------------------------------------------------------------
E_ANGLE = 0  # ring angle [teeth]
E_COUNT = 1  # index of the last edge
E_NEXT = 2  # angle of the next edge [teeth]
E_FREE = 3  # time the wheel's brake has been released [s] (0: applied)
E_VCHK = 4  # wheel speed reading at the last check [m/s]
E_TCHK = 5  # time since that check [s]
E_RISE = 6  # change of the reading over the last check interval [m/s]
E_TIMES = 7  # ring of the last ENC_RING edge times [s], edge k at E_TIMES + k % ENC_RING
N_ENC = E_TIMES + ENC_RING

# --- estimator state est[:] ---------------------------------------------------------------------
X_V = 0  # speed estimate [m/s]
X_B = 1  # accelerometer bias estimate [m/s^2]
X_P00 = 2  # covariance of (v, b) [m^2/s^2], [m^2/s^3], [m^2/s^4]
X_P01 = 3
X_P11 = 4
X_VPREV = 5  # true speed at the previous sample (the accelerometer's mean over the sample)
X_DMEAS = 6  # last accelerometer reading, deceleration positive [m/s^2]
X_VW = 7  # last fastest-wheel speed [m/s]
X_PW = 8  # wheel being probed (-1: none)
X_PT = 9  # time in the probe [s]
X_PFREE = 10  # time the probed wheel has rolled freely in the probe [s]
X_PGAP = 11  # time since the last probe ended [s]
N_EST = 12

_STREAM_ACCEL = 1 << 20  # stream of the accelerometer noise (wheels use streams 0..)
_TWO_PI = 2.0 * math.pi
_FAR_PAST = -1e9  # edge time of a wheel that has not turned [s]


def pack_sensing(
    mode: str,
    teeth: tuple[int, ...],
    *,
    seed: int,
    jitter: float,
    accel_bias: float,
    accel_noise: float,
    g: float,
    grade: float,
    probe_decel: float = 0.0,
) -> np.ndarray:
    """The packed sensing vector ``sp`` read by the kernels (``S_*`` layout).

    Parameters
    ----------
    mode : str
        ``"ideal"`` or ``"realistic"`` (:data:`SENSING_MODES`).
    teeth : tuple of int
        Teeth per wheel [-].
    seed : int
        Seed of the edge jitter and accelerometer noise.
    jitter : float
        Edge angle jitter, standard deviation as a fraction of the pitch [-].
    accel_bias, accel_noise : float
        Accelerometer bias and noise standard deviation per sample [m/s^2].
    g : float
        Gravity [m/s^2].
    grade : float
        Road grade angle, uphill positive [rad].
    probe_decel : float
        A probe may start only while the sensed deceleration (less the bias estimate) is
        below this [m/s^2]; 0 (the default) never probes. The simulator gives a motorcycle
        half its rear-lift deceleration ``g a / h``: the probed rear then keeps at least half
        its static load, so it rolls at the vehicle's speed (a nearly unloaded rear, released,
        spins up to a reading faster than the vehicle).
    """
    sp = np.zeros(N_SP + len(teeth))
    sp[S_MODE] = SENSING_MODES[mode]
    sp[S_SEED] = seed
    sp[S_JITTER] = jitter
    sp[S_WINDOW] = SPEED_WINDOW
    sp[S_ABIAS] = accel_bias
    sp[S_ANOISE] = accel_noise
    sp[S_G] = g
    sp[S_GRADE] = grade
    sp[S_DMAX] = DECEL_MAX
    sp[S_DMIN] = DECEL_MIN
    sp[S_PDEC] = probe_decel
    sp[S_WREL] = WHEEL_SIGMA_REL
    sp[S_WABS] = WHEEL_SIGMA_ABS
    sp[S_GATE] = GATE_SIGMAS
    sp[S_BPRIOR] = BIAS_PRIOR
    sp[S_BMAX] = BIAS_MAX
    sp[S_SGATE] = SLIP_GATE
    sp[S_REL] = RELEASE_CURRENT
    sp[S_SETTLE] = RELEASE_SETTLE
    sp[S_QB] = BIAS_WALK
    sp[S_PV0] = SPEED_SIGMA0
    sp[S_LB] = LOWER_BOUND_SIGMAS
    sp[S_PSLIP] = PROBE_SLIP
    sp[S_PGAP] = PROBE_GAP
    sp[S_PMAX] = PROBE_MAX
    sp[S_PHOLD] = PROBE_HOLD
    sp[S_FGATE] = FREE_GATE_SIGMAS
    sp[S_FSLIP] = FREE_SLIP
    sp[S_RISEW] = RISE_WINDOW
    sp[S_TEETH:] = teeth
    return sp


def probe_deceleration(design: Any, g: float) -> float:
    """Deceleration below which the speed estimator may probe a wheel [m/s^2]: half a
    motorcycle's rear-lift deceleration ``g a / h`` (the probed rear keeps at least half its
    static load, docs/model.md#sensing-and-timing); 0 for the quarter car (no wheel to spare).

    Parameters
    ----------
    design : Design
        The vehicle (its geometry and wheels).
    g : float
        Gravity [m/s^2].
    """
    geo = design.vehicle.geometry
    if len(design.vehicle.wheels) < 2 or geo.cg_height <= 0.0:
        return 0.0
    return 0.5 * g * geo.cg_to_front / geo.cg_height
