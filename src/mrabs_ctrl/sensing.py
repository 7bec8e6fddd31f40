"""Realistic sensing: toothed-ring encoders, a longitudinal accelerometer and a vehicle
reference-speed estimator (docs/model.md#sensing-and-timing).

With ``sensing="realistic"`` the ECU sees no true speed. Each wheel has a toothed ring of
``N_t`` teeth (``wheels.<w>.encoder_teeth`` of the design) read by an active sensor; the ECU
time-stamps the tooth edges and takes the speed from whole tooth periods. The body carries a
longitudinal accelerometer with a residual bias, white noise and the pitch coupling of a
body-fixed axis. A two-state Kalman filter (speed, accelerometer bias) fuses them: it
integrates the accelerometer, bounded by physical deceleration limits, and corrects with the
fastest wheel while that wheel is not slipping against the estimate and with any wheel whose
brake is released (speed and bias); it stays above the fastest wheel (no wheel turns faster
than the vehicle while it brakes). With every wheel slipping or locked it integrates the
accelerometer alone; when its own covariance says the speed is no longer known to 1 %, it
asks for a probe: one wheel's brake released until it rolls freely (:func:`probe_release`,
applied by the simulator after the controllers on a vehicle with a hydraulic rear brake).

All functions are numba kernels called by the compiled simulator loop
(:func:`mrabs_ctrl._simcore.run_stop`); they can also be called from Python (the tests do).
The once-per-stop and once-per-sample entries (:func:`estimator_init`, :func:`sense`) are
compiled as functions of their own rather than inlined: the loop's compile time grows with
what is inlined into it, and a call per control sample costs nothing measurable. This
module holds the estimator and the per-sample :func:`sense`; the sensors are in
:mod:`mrabs_ctrl.sensing_sensors`, the defaults and packed layouts in
:mod:`mrabs_ctrl.sensing_layout` (all re-exported here). Nothing here validates its input:
:func:`mrabs_ctrl.scenario.make_scenario` does.

References
----------
.. [1] S. M. Savaresi, M. Tanelli, *Active Braking Control Systems Design for Vehicles*,
   Springer 2010 (wheel-speed measurement and vehicle-speed estimation for ABS).
.. [2] Robert Bosch GmbH, *Automotive Handbook*, chapters "Wheel-speed sensors" and
   "Antilock braking system" (tone rings, reference speed of production ABS).
"""

from __future__ import annotations

import math

import numba as nb

from .brake import BP_IMAX, BP_TYPE, HYDRAULIC, equivalent_current
from .sensing_layout import (
    ACCEL_BIAS,
    ACCEL_NOISE,
    BIAS_MAX,
    BIAS_PRIOR,
    DECEL_MAX,
    DECEL_MIN,
    E_FREE,
    E_RISE,
    E_TCHK,
    E_VCHK,
    EDGE_JITTER,
    ENC_RING,
    N_ENC,
    N_EST,
    N_SP,
    S_ANOISE,
    S_BMAX,
    S_BPRIOR,
    S_DMAX,
    S_DMIN,
    S_FGATE,
    S_FSLIP,
    S_GATE,
    S_LB,
    S_MODE,
    S_PDEC,
    S_PGAP,
    S_PHOLD,
    S_PMAX,
    S_PSLIP,
    S_PV0,
    S_QB,
    S_REL,
    S_RISEW,
    S_SETTLE,
    S_SGATE,
    S_WABS,
    S_WREL,
    SENSING_MODES,
    SPEED_WINDOW,
    X_B,
    X_DMEAS,
    X_P00,
    X_P01,
    X_P11,
    X_PFREE,
    X_PGAP,
    X_PT,
    X_PW,
    X_V,
    X_VPREV,
    X_VW,
    pack_sensing,
)
from .sensing_sensors import (
    accel_reading,
    encoder_init,
    encoder_period_speed,
    encoder_speed,
    encoder_step,
    hash_normal,
)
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
    "N_ENC",
    "N_EST",
    "N_SP",
    "SENSING_MODES",
    "SPEED_WINDOW",
    "S_MODE",
    "accel_reading",
    "encoder_init",
    "encoder_period_speed",
    "encoder_speed",
    "encoder_step",
    "estimator_init",
    "estimator_update",
    "hash_normal",
    "pack_sensing",
    "probe_release",
    "sense",
]


# --- reference-speed estimator ------------------------------------------------------------------


@nb.njit(cache=True, error_model="numpy")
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
    est[X_PW] = -1.0
    est[X_PT] = 0.0
    est[X_PFREE] = 0.0
    est[X_PGAP] = sp[S_PGAP]


@nb.njit(cache=True, inline="always", error_model="numpy")
def estimator_update(est, d_meas, v_wheel, v_free, ts, sp, rising=False):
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
    slower wheel is slipping and carries no speed information, and so is one whose reading
    is ``rising`` (it spins back up towards the vehicle: a wheel rolling with a braking
    vehicle slows with it). A freely rolling wheel
    ``v_free >= 0`` (a released brake, settled) replaces that update with the full one of
    ``v`` and ``b``, its standard deviation ``s + s_free v`` (:data:`FREE_SLIP`), gated at
    :data:`FREE_GATE_SIGMAS`. Finally ``v >= v_w - k_lb s``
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
        # a wheel rolling freely (its brake released, settled) measures the speed to its
        # residual slip (FREE_SLIP): the full update of speed and bias, both ways, gated
        # only against outliers
        e = v_free - v
        sf = sw + sp[S_FSLIP] * vp
        s = p00 + sf * sf
        if abs(e) < sp[S_FGATE] * math.sqrt(s):
            k0 = p00 / s
            k1 = p01 / s
            v += k0 * e
            b = min(max(b + k1 * e, -sp[S_BMAX]), sp[S_BMAX])
            p11 -= k1 * p01
            p00 *= 1.0 - k0
            p01 *= 1.0 - k0
    elif e > -gate and (not rising or e > 0.0):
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


@nb.njit(cache=True, error_model="numpy")
def sense(enc, est, om_in, x, wp, bp, t, ts, k, ip, sp):
    """One control sample of the realistic sensing; returns the speed estimate [m/s].

    Writes the encoder speeds into ``om_in`` [rad/s]; the accelerometer reads the body's
    mean deceleration over the last sample, ``(v_{k-1} - v_k) / T`` (an integrate-and-dump
    anti-aliasing filter), with the pitch angle ``x[ip]``; the estimator fuses it with the
    fastest wheel ``max_w omega_w R_w`` and the fastest freely rolling one (brake current
    below :data:`RELEASE_CURRENT` of ``I_max`` for :data:`RELEASE_SETTLE`, its reading no
    longer rising: it fell over the last :data:`RISE_WINDOW`). At the first
    sample (``k == 0``) the estimate is its initial value.
    """
    n = om_in.size
    v_wheel = 0.0
    v_free = -1.0
    rising = False
    for w in range(n):
        om_in[w] = encoder_speed(enc, w, t, sp)
        v_w = min(om_in[w], encoder_period_speed(enc, w, t, sp)) * wp[w, WP_R]
        if v_w > v_wheel:
            v_wheel = v_w
            rising = enc[w, E_RISE] > 0.0
        enc[w, E_TCHK] += ts
        if enc[w, E_TCHK] >= sp[S_RISEW]:  # the reading's change over the last interval
            enc[w, E_RISE] = v_w - enc[w, E_VCHK]
            enc[w, E_VCHK] = v_w
            enc[w, E_TCHK] = 0.0
        if equivalent_current(bp, w, x[2 + n + w]) < sp[S_REL] * bp[w, BP_IMAX]:
            enc[w, E_FREE] += ts
            if enc[w, E_FREE] > sp[S_SETTLE] and enc[w, E_RISE] < 0.0:
                v_free = max(v_free, v_w)
        else:
            enc[w, E_FREE] = 0.0
    if k == 0:
        est[X_VPREV] = x[0]
        return est[X_V]
    decel = (est[X_VPREV] - x[0]) / ts
    est[X_VPREV] = x[0]
    d_meas = accel_reading(decel, x[ip], sp, k)
    v = estimator_update(est, d_meas, v_wheel, v_free, ts, sp, rising)
    _probe_step(est, enc, v, n, n > 1 and bp[n - 1, BP_TYPE] == HYDRAULIC, ts, sp)
    return v


@nb.njit(cache=True, inline="always", error_model="numpy")
def _probe_step(est, enc, v, n, can_probe, ts, sp):
    """Start, follow or end a probe (the supervisor of :func:`probe_release`).

    A probe starts when the speed's standard deviation exceeds :data:`PROBE_SLIP` of the
    speed, at least :data:`PROBE_GAP` after the last one, on the last wheel (a motorcycle's
    rear: the least brake force given away) if ``can_probe``: a vehicle of more than one
    wheel whose last brake is hydraulic. A single wheel has none to spare (probing the
    quarter car cost 3-3.5 % efficiency on dry roads, measured) and the derived MR coils
    take ~0.3 s to release and re-apply (probing the MR motorcycle's rear added locks). It
    starts only while the sensed deceleration is below ``sp[S_PDEC]`` (the probed wheel
    keeps its load; none: never). It ends once that wheel has rolled freely
    (:data:`RELEASE_CURRENT`, :data:`RELEASE_SETTLE`) for :data:`PROBE_HOLD`, correcting
    speed and bias, or after :data:`PROBE_MAX`.
    """
    pw = int(est[X_PW])
    if pw >= 0:
        est[X_PT] += ts
        if enc[pw, E_FREE] > sp[S_SETTLE] and enc[pw, E_RISE] < 0.0:
            est[X_PFREE] += ts
        if est[X_PFREE] >= sp[S_PHOLD] or est[X_PT] >= sp[S_PMAX]:
            est[X_PW] = -1.0
            est[X_PGAP] = 0.0
    else:
        est[X_PGAP] += ts
        loaded = est[X_DMEAS] - est[X_B] < sp[S_PDEC]  # the probed rear keeps its load
        if (
            can_probe
            and loaded
            and est[X_PGAP] >= sp[S_PGAP]
            and math.sqrt(est[X_P00]) > sp[S_PSLIP] * v
        ):
            est[X_PW] = n - 1.0
            est[X_PT] = 0.0
            est[X_PFREE] = 0.0


@nb.njit(cache=True, inline="always", error_model="numpy")
def probe_release(est, cmd):
    """Release the probed wheel: its held command ``cmd[w]`` becomes 0. Meant for the
    compiled loop, after the controllers while ABS is active (a probe starts only while the
    probed wheel keeps its load: a nearly unloaded motorcycle rear reads faster than the
    vehicle, docs/model.md#sensing-and-timing).

    Under continuous slip control no wheel rolls freely and the accelerometer bias
    integrates unobserved (docs/model.md#sensing-and-timing); a cycling ABS re-anchors its
    reference speed in the re-acceleration phase of every cycle, when the wheel runs up to
    the vehicle's speed (Bosch Automotive Handbook, "Antilock braking system"). The probe
    does that on demand: the estimator asks for it when its own covariance says the speed
    is no longer known to 1 % (:func:`_probe_step`).
    """
    pw = int(est[X_PW])
    if pw >= 0:
        cmd[pw] = 0.0
