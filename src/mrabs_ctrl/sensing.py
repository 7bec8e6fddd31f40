"""Realistic sensing: toothed-ring encoders, a longitudinal accelerometer and a vehicle
reference-speed estimator (docs/model.md#sensing-and-timing).

With ``sensing="realistic"`` the ECU sees no true speed. Each wheel has a toothed ring of
``N_t`` teeth (``wheels.<w>.encoder_teeth`` of the design) read by an active sensor; the ECU
time-stamps the tooth edges and takes the speed from whole tooth periods. The body carries a
longitudinal accelerometer with a residual bias, white noise and the pitch coupling of a
body-fixed axis. A two-state Kalman filter (speed, accelerometer bias) fuses them: it
integrates the accelerometer, bounded by physical deceleration limits, and corrects with the
fastest wheel whenever that wheel is not slipping; it stays above the fastest wheel (no
wheel turns faster than the vehicle while it brakes). With every wheel slipping or locked it
integrates the accelerometer alone.

All functions are numba kernels (``inline="always"``) inlined into the compiled simulator
loop (:func:`mrabs_ctrl._simcore.run_stop`); they can also be called from Python (the tests
do). Random numbers come from a counter-based generator (:func:`hash_normal`): the draw of
edge ``k`` of wheel ``w`` depends only on ``(seed, w, k)``, so a run is reproducible whatever
the thread or the order of the calls. Nothing here validates its input:
:func:`mrabs_ctrl.scenario.make_scenario` does.

References
----------
.. [1] S. M. Savaresi, M. Tanelli, *Active Braking Control Systems Design for Vehicles*,
   Springer 2010 (wheel-speed measurement and vehicle-speed estimation for ABS).
.. [2] Robert Bosch GmbH, *Automotive Handbook*, chapters "Wheel-speed sensors" and
   "Antilock braking system" (tone rings, reference speed of production ABS).
.. [3] G. Steele, *Fast splittable pseudorandom number generators* (SplitMix64), OOPSLA 2014.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .brake import BP_IMAX, equivalent_current
from .vehicle.core import WP_R

__all__ = [
    "ACCEL_BIAS",
    "ACCEL_NOISE",
    "BIAS_MAX",
    "BIAS_PRIOR",
    "DECEL_MAX",
    "DECEL_MIN",
    "EDGE_JITTER",
    "ENC_RING",
    "N_EST",
    "N_SP",
    "SENSING_MODES",
    "SPEED_WINDOW",
    "accel_reading",
    "encoder_init",
    "encoder_speed",
    "encoder_step",
    "estimator_init",
    "estimator_update",
    "hash_normal",
    "pack_sensing",
    "sense",
]

SENSING_MODES = {"ideal": 0, "realistic": 1}
"""``sensing`` scenario values and their codes."""

# --- defaults (docs/model.md#sensing-and-timing) ---------------------------------------------
EDGE_JITTER = 0.002
"""Standard deviation of a tooth edge's angle, as a fraction of the tooth pitch [-]
(estimate: tone-ring pitch error and sensor switching jitter of active wheel-speed sensors,
a few tenths of a percent of the period; 0.2 % gives a 0.3 % period-to-period speed error)."""
SPEED_WINDOW = 2e-3
"""Time window of the wheel-speed measurement [s]: the speed is the number of whole tooth
periods in the last ``SPEED_WINDOW`` (at least one) over their duration (estimate; the
period-counting method of production ABS, Bosch Automotive Handbook)."""
ENC_RING = 8
"""Edge times kept per wheel [-] (the window holds at most ``ENC_RING - 1`` periods)."""
ACCEL_BIAS = 0.05
"""Residual accelerometer offset after the ECU's offset learning [m/s^2] (estimate: ~5 mg;
the raw zero-g offset of automotive MEMS accelerometers, tens of mg, is learnt against the
wheel speeds while cruising; the residual is what this stop cannot see)."""
ACCEL_NOISE = 0.05
"""Accelerometer white noise per 1 ms sample, standard deviation [m/s^2] (estimate: a noise
density of ~200 ug/sqrt(Hz) over a 500 Hz bandwidth)."""
DECEL_MAX = 1.5 * 9.80665
"""Largest deceleration the estimator believes [m/s^2]: 1.5 g, above the highest preset
friction peak (1.17, dry asphalt) with margin; an accelerometer reading above it is clipped."""
DECEL_MIN = -0.3 * 9.80665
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
RELEASE_SETTLE = 0.05
"""Time after a release before the wheel counts as rolling freely [s] (estimate: a wheel
spins back up from ABS slip in ~10-20 ms, ``J omega R / (R F_x)``)."""
LOWER_BOUND_SIGMAS = 3.0
"""The estimate stays above the fastest wheel minus this many of its standard deviations."""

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
S_TEETH = 21  # teeth of wheel 0; wheel w at S_TEETH + w
N_SP = S_TEETH  # length without the per-wheel teeth

# --- encoder state enc[w, :] ------------------------------------------------------------------
E_ANGLE = 0  # ring angle [teeth]
E_COUNT = 1  # index of the last edge
E_NEXT = 2  # angle of the next edge [teeth]
E_FREE = 3  # time the wheel's brake has been released [s] (0: applied)
E_TIMES = 4  # ring of the last ENC_RING edge times [s], edge k at E_TIMES + k % ENC_RING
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
N_EST = 8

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
    sp[S_TEETH:] = teeth
    return sp


# --- counter-based normal deviates ------------------------------------------------------------


@nb.njit(cache=True, inline="always")
def _mix(z):
    """SplitMix64 finaliser of a uint64 [3]."""
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@nb.njit(cache=True, inline="always")
def _uniform(seed, stream, index, half):
    """Uniform deviate in (0, 1] of ``(seed, stream, index, half)``."""
    z = np.uint64(seed) * np.uint64(0x9E3779B97F4A7C15)
    z = _mix(z ^ (np.uint64(stream) * np.uint64(0xD1B54A32D192ED03)))
    z = _mix(z ^ (np.uint64(2 * index + half) * np.uint64(0x9E3779B97F4A7C15)))
    return (float(z >> np.uint64(11)) + 1.0) * (1.0 / 9007199254740992.0)


@nb.njit(cache=True, inline="always", error_model="numpy")
def hash_normal(seed, stream, index):
    """Standard normal deviate number ``index`` of ``stream`` under ``seed`` (Box-Muller on
    two SplitMix64 uniforms): a pure function of its arguments (all non-negative ints)."""
    u1 = _uniform(seed, stream, index, 0)
    u2 = _uniform(seed, stream, index, 1)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(_TWO_PI * u2)


# --- encoder --------------------------------------------------------------------------------------


@nb.njit(cache=True, inline="always", error_model="numpy")
def _edge_angle(sp, w, k):
    """Angle of edge ``k`` of wheel ``w`` [teeth]: ``k`` plus its jitter (within +-0.4)."""
    jit = sp[S_JITTER] * hash_normal(int(sp[S_SEED]), w, k)
    return k + min(max(jit, -0.4), 0.4)


@nb.njit(cache=True, inline="always", error_model="numpy")
def encoder_init(enc, omega0, sp):
    """Start each wheel's encoder as if it had turned at ``omega0[w]`` [rad/s] for ever.

    The last edge is at ``t = 0``; the ring holds the ``ENC_RING - 1`` before it at the
    pitch period ``2 pi / (N_t omega0)`` (a wheel at rest: edges in the far past, speed 0).
    """
    for w in range(omega0.size):
        teeth = sp[S_TEETH + w]
        k_last = ENC_RING - 1
        enc[w, E_ANGLE] = k_last
        enc[w, E_COUNT] = k_last
        enc[w, E_NEXT] = _edge_angle(sp, w, k_last + 1)
        turning = omega0[w] > 0.0
        period = _TWO_PI / (teeth * omega0[w]) if turning else 1.0
        for j in range(ENC_RING):
            te = -j * period if turning else _FAR_PAST * (1.0 + j)
            enc[w, E_TIMES + (k_last - j) % ENC_RING] = te


@nb.njit(cache=True, inline="always", error_model="numpy")
def encoder_step(enc, om0, x, t, dt, sp):
    """Advance each ring over the plant step that ended at ``t`` and time-stamp its edges.

    The ring angle grows by the trapezoidal integral of the wheel speed from ``om0[w]``
    (step start) to ``x[2 + w]`` (step end) [teeth]; an edge fires when the angle passes the
    edge's (jittered) angle, at the time interpolated linearly within the step.
    """
    for w in range(om0.size):
        teeth = sp[S_TEETH + w]
        a0 = enc[w, E_ANGLE]
        a1 = a0 + 0.5 * (om0[w] + x[2 + w]) * dt * teeth / _TWO_PI
        while a1 >= enc[w, E_NEXT]:
            te = t - dt + dt * (enc[w, E_NEXT] - a0) / (a1 - a0)
            k = int(enc[w, E_COUNT]) + 1
            enc[w, E_TIMES + k % ENC_RING] = te
            enc[w, E_COUNT] = k
            enc[w, E_NEXT] = _edge_angle(sp, w, k + 1)
        enc[w, E_ANGLE] = a1


@nb.njit(cache=True, inline="always", error_model="numpy")
def encoder_speed(enc, w, t, sp):
    """Wheel speed of wheel ``w`` from its edge times at time ``t`` [rad/s].

    ``j`` whole tooth periods over their duration, ``omega = j (2 pi / N_t) / (t_k -
    t_{k-j})`` with ``j`` the most periods inside the last ``S_WINDOW`` seconds (at least 1,
    at most ``ENC_RING - 1``); if the next edge is overdue (``t - t_k`` longer than the mean
    period) the speed is at most one pitch over ``t - t_k``, so a stopping wheel reads a
    falling speed.
    """
    pitch = _TWO_PI / sp[S_TEETH + w]
    k = int(enc[w, E_COUNT])
    t_k = enc[w, E_TIMES + k % ENC_RING]
    j = 1
    while j < ENC_RING - 1 and t_k - enc[w, E_TIMES + (k - j - 1) % ENC_RING] <= sp[S_WINDOW]:
        j += 1
    span = t_k - enc[w, E_TIMES + (k - j) % ENC_RING]
    om = j * pitch / span
    since = t - t_k
    if since * j > span:
        om = min(om, pitch / since)
    return om


# --- accelerometer ----------------------------------------------------------------------------


@nb.njit(cache=True, inline="always", error_model="numpy")
def accel_reading(decel, theta, sp, k):
    """Longitudinal accelerometer reading, deceleration positive [m/s^2].

    ``d_m = d cos(theta) + g sin(theta - beta) + b + sigma_a n_k``: a body-fixed forward axis
    pitched by ``theta`` (rear up, nose down, positive) on a road of grade ``beta`` (uphill
    positive) reads minus the specific force along it; ``d`` is the body's deceleration along
    the road, ``b`` the residual bias, ``n_k`` a seeded standard normal of sample ``k``.
    """
    noise = (
        sp[S_ANOISE] * hash_normal(int(sp[S_SEED]), _STREAM_ACCEL, k)
        if sp[S_ANOISE] != 0.0
        else 0.0
    )
    return decel * math.cos(theta) + sp[S_G] * math.sin(theta - sp[S_GRADE]) + sp[S_ABIAS] + noise


# --- reference-speed estimator ------------------------------------------------------------------


@nb.njit(cache=True, inline="always", error_model="numpy")
def estimator_init(est, v_wheel, v_true, sp):
    """Start the estimator at the fastest wheel's speed ``v_wheel`` [m/s] (the wheels roll
    freely before the stop) with the standard deviation :data:`SPEED_SIGMA0`, the bias
    uncertainty :data:`BIAS_PRIOR`; ``v_true`` starts the accelerometer's mean."""
    est[X_V] = v_wheel
    est[X_B] = 0.0
    est[X_P00] = sp[S_PV0] * sp[S_PV0]
    est[X_P01] = 0.0
    est[X_P11] = sp[S_BPRIOR] * sp[S_BPRIOR]
    est[X_VPREV] = v_true
    est[X_DMEAS] = 0.0
    est[X_VW] = v_wheel


@nb.njit(cache=True, inline="always", error_model="numpy")
def estimator_update(est, d_meas, v_wheel, v_free, ts, sp):
    """One sample of the reference-speed filter; returns the speed estimate [m/s].

    A Kalman filter on the speed ``v`` and the accelerometer bias ``b`` (prior
    :data:`BIAS_PRIOR`, a random walk). A wheel slower than the estimate may be slipping,
    so it corrects ``v`` only and leaves ``b`` alone (a Schmidt-Kalman "consider" update:
    ``b`` enters the covariance but is not learnt from it), otherwise the slip of a braked
    tyre would be learnt as bias; a wheel faster than the estimate by more than the gate
    says the estimate is low, which slip cannot explain, and updates both. Predict
    ``v- = v - T clip(d_m - b, d_min, d_max)``,
    ``P- = F P F' + diag(T^2 s_a^2, q_b T)`` with ``F = [[1, T], [0, 1]]``. Correct with the
    fastest wheel ``v_w`` (standard deviation ``s = s_rel v + s_abs``) unless it is below the
    prediction by more than the gate ``min(k sqrt(P_vv + s^2), gate_slip v + k s)``: a
    slower wheel is slipping and carries no speed information. Finally ``v >= v_w - k_lb s``
    (no wheel is faster than the braking vehicle) and ``v >= 0``. With every wheel slipping
    or locked the estimate is the integrated accelerometer, its deceleration bounded by
    ``[d_min, d_max]``.
    """
    # predict
    b = est[X_B]
    dd = min(max(d_meas - b, sp[S_DMIN]), sp[S_DMAX])
    v = est[X_V] - ts * dd
    sa = sp[S_ANOISE]
    p00 = est[X_P00] + 2.0 * ts * est[X_P01] + ts * ts * (est[X_P11] + sa * sa)
    p01 = est[X_P01] + ts * est[X_P11]
    p11 = est[X_P11] + sp[S_QB] * ts
    # correct with the fastest wheel while it is not slipping
    vp = max(v, 0.0)
    sw = sp[S_WREL] * vp + sp[S_WABS]
    s = p00 + sw * sw
    gate = min(sp[S_GATE] * math.sqrt(s), sp[S_SGATE] * vp + sp[S_GATE] * sw)
    e = v_wheel - v
    if v_free >= 0.0:
        # a wheel rolling freely (its brake released, settled) measures the speed: the
        # full update, both ways, gated only against outliers
        e = v_free - v
        if abs(e) < sp[S_GATE] * math.sqrt(s):
            k0 = p00 / s
            v += k0 * e
            p00 *= 1.0 - k0
            p01 *= 1.0 - k0
    elif e > -gate:
        k0 = p00 / s
        v += k0 * e
        if e > sp[S_GATE] * math.sqrt(s):
            # a wheel clearly faster than the estimate: the estimate is low, which slip
            # cannot explain; learn the bias from it (the full update)
            k1 = p01 / s
            b = min(max(b + k1 * e, -sp[S_BMAX]), sp[S_BMAX])
            p11 -= k1 * p01
        p00 *= 1.0 - k0
        p01 *= 1.0 - k0
    v = max(v, v_wheel - sp[S_LB] * sw, 0.0)
    est[X_V] = v
    est[X_B] = b
    est[X_P00] = p00
    est[X_P01] = p01
    est[X_P11] = p11
    est[X_DMEAS] = d_meas
    est[X_VW] = v_wheel
    return v


@nb.njit(cache=True, inline="always", error_model="numpy")
def sense(enc, est, om_in, x, wp, bp, t, ts, k, ip, sp):
    """One control sample of the realistic sensing; returns the speed estimate [m/s].

    Writes the encoder speeds into ``om_in`` [rad/s]; the accelerometer reads the body's
    mean deceleration over the last sample, ``(v_{k-1} - v_k) / T`` (an integrate-and-dump
    anti-aliasing filter), with the pitch angle ``x[ip]``; the estimator fuses it with the
    fastest wheel ``max_w omega_w R_w`` and the fastest freely rolling one (brake current
    below :data:`RELEASE_CURRENT` of ``I_max`` for :data:`RELEASE_SETTLE`). At the first
    sample (``k == 0``) the estimate is its initial value.
    """
    n = om_in.size
    v_wheel = 0.0
    v_free = -1.0
    for w in range(n):
        om_in[w] = encoder_speed(enc, w, t, sp)
        v_wheel = max(v_wheel, om_in[w] * wp[w, WP_R])
        if equivalent_current(bp, w, x[2 + n + w]) < sp[S_REL] * bp[w, BP_IMAX]:
            enc[w, E_FREE] += ts
            if enc[w, E_FREE] > sp[S_SETTLE]:
                v_free = max(v_free, om_in[w] * wp[w, WP_R])
        else:
            enc[w, E_FREE] = 0.0
    if k == 0:
        est[X_VPREV] = x[0]
        return est[X_V]
    decel = (est[X_VPREV] - x[0]) / ts
    est[X_VPREV] = x[0]
    d_meas = accel_reading(decel, x[ip], sp, k)
    return estimator_update(est, d_meas, v_wheel, v_free, ts, sp)
