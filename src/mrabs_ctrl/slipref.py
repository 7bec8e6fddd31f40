"""Road-adaptive slip reference: an online estimate of the friction curve's peak slip
(docs/model.md#road-adaptive-slip-reference).

A real ECU never knows the road. With ``slip_ref="adaptive"`` the slip reference of the
controllers comes from what the ECU has at each control sample, per wheel:

* the slip ``s = (v - omega R) / max(v, v_eps)`` from its body-speed signal ``v`` (the
  reference-speed estimate under realistic sensing) and the sensed wheel speed ``omega``;
* the brake torque inferred from its own actuator: the MR brake's static field torque at the
  measured field-equivalent coil current plus its viscous torque ``c omega``, or the
  hydraulic brake's ``K_p p`` from a line-pressure sensor; plus the engine drag at the wheel
  (design data);
* design data: the wheel's spin inertia ``J`` and radius ``R``, the vehicle mass and
  geometry, with the deceleration ``d`` taken from the body-speed signal for the normal load
  ``Fz_hat = m g`` (quarter car) or ``m (g l_other +- d h) / L`` (motorcycle, static load
  transfer).

From the wheel equation ``J domega/dt = R Fx - T_b`` the ECU's friction estimate is
``mu_hat = (T_b_hat + J domega/dt) / (R Fz_hat)``; slip, torque, wheel acceleration and
deceleration pass through one first-order low-pass (:data:`FILTER_TIME`) so that the pairs
``(s_f, mu_f)`` stay aligned in time. The pairs are fitted, by exponentially weighted least
squares (forgetting time :data:`FORGET_TIME`), with a bank of Burckhardt curves
``mu = c1 (1 - exp(-c2 s)) - c3 s`` (Burckhardt; Kiencke & Nielsen, *Automotive Control
Systems*), one per fixed ``c2`` of :data:`C2_BANK`, each linear in ``(c1, c3)``; the model of
smallest weighted residual gives the peak ``s* = ln(c1 c2 / c3) / c2`` (no finite peak:
:data:`PEAK_NONE`), refined between the neighbouring ``c2`` by the parabola through their
residuals. The reference is :data:`REF_FRACTION` of ``s*``, clamped to
``[REF_MIN, REF_MAX]``, rising at most :data:`REF_RISE_RATE`; it starts at
:data:`REF_INITIAL` and holds its last value while the estimate is not trustworthy
(:func:`_trusted`). A friction change (the a-priori prediction error of the selected curve
above :data:`CHANGE_ERROR` for :data:`CHANGE_TIME`) discards the old data, so the estimate
follows a road change faster than the forgetting alone would.

This module makes the pairs from the ECU's signals (:func:`slipref_update`); the fit, the
defaults and the packed layouts are in :mod:`mrabs_ctrl.slipref_fit` (re-exported here).
The kernels are called by the compiled loop (:func:`mrabs_ctrl._simcore.run_stop`) once per
control sample before the controllers, and by :func:`replay` from Python on a recorded stop.
Nothing here validates its input: :func:`mrabs_ctrl.scenario.make_scenario` does.

References
----------
.. [1] U. Kiencke, L. Nielsen, *Automotive Control Systems*, Springer 2005, sec. 7.1
   (Burckhardt's friction curve).
.. [2] S. M. Savaresi, M. Tanelli, *Active Braking Control Systems Design for Vehicles*,
   Springer 2010, ch. 3 (the wheel equation, friction estimation for ABS).
.. [3] L. Ljung, *System Identification*, 2nd ed., Prentice Hall 1999, sec. 11.2 (recursive
   least squares with exponential forgetting).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .brake import BP_CVISC, BP_KP, BP_TYPE, HYDRAULIC, mr_field_torque_kernel
from .slipref_fit import (
    C2_BANK,
    CHANGE_ERROR,
    CHANGE_TIME,
    EXCITATION,
    FILTER_TIME,
    FIT_NOISE,
    FIT_QUALITY,
    FORGET_TIME,
    N_SR,
    N_SRP,
    P_TAUF,
    P_VMIN,
    PEAK_NONE,
    PEAK_REACH,
    REACHED,
    REF_FRACTION,
    REF_INITIAL,
    REF_MAX,
    REF_MIN,
    REF_RISE_RATE,
    SLIP_MAX_DATA,
    SLIP_REF_MODES,
    TRANSIENT,
    V_MIN,
    X_DECF,
    X_DOMF,
    X_FZ,
    X_INIT,
    X_MU,
    X_OMPREV,
    X_PEAK,
    X_REF,
    X_SF,
    X_TF,
    X_TRUST,
    X_VPREV,
    observe,
    pack_slipref,
    reference,
    slipref_init,
)
from .vehicle.core import VP_A, VP_B, VP_G, VP_H, VP_KIND, VP_L, VP_M, WP_J, WP_R, WP_TENG

__all__ = [
    "C2_BANK",
    "CHANGE_ERROR",
    "CHANGE_TIME",
    "EXCITATION",
    "FILTER_TIME",
    "FIT_NOISE",
    "FIT_QUALITY",
    "FORGET_TIME",
    "N_SR",
    "N_SRP",
    "PEAK_NONE",
    "PEAK_REACH",
    "REACHED",
    "REF_FRACTION",
    "REF_INITIAL",
    "REF_MAX",
    "REF_MIN",
    "REF_RISE_RATE",
    "SLIP_MAX_DATA",
    "SLIP_REF_MODES",
    "TRANSIENT",
    "V_MIN",
    "inferred_torque",
    "normal_load",
    "observe",
    "pack_slipref",
    "reference",
    "replay",
    "slipref_init",
    "slipref_update",
]


@nb.njit(cache=True, error_model="numpy")
def normal_load(vp, w, n, decel):
    """Estimated normal load of wheel ``w`` [N] from design data and the deceleration
    ``decel`` [m/s^2]: ``m g`` (quarter car); ``m (g b + d h) / L`` front,
    ``m (g a - d h) / L`` rear (motorcycle, static load transfer, kept in ``[0, m g]``)."""
    m = vp[VP_M]
    g = vp[VP_G]
    if vp[VP_KIND] == 0 or n == 1:
        return m * g
    shift = decel * vp[VP_H]
    if w == 0:
        fz = m * (g * vp[VP_B] + shift) / vp[VP_L]
    else:
        fz = m * (g * vp[VP_A] - shift) / vp[VP_L]
    return min(max(fz, 0.0), m * g)


@nb.njit(cache=True, error_model="numpy")
def inferred_torque(bp, wp, w, act, omega):
    """Brake torque the ECU infers for wheel ``w`` [N m]: the MR brake's static field torque
    at the measured field-equivalent current ``act`` [A] plus ``c omega``, or ``K_p act`` with
    ``act`` the measured line pressure [Pa]; plus the engine drag at the wheel."""
    if bp[w, BP_TYPE] == HYDRAULIC:
        tb = bp[w, BP_KP] * max(act, 0.0)
    else:
        tb = mr_field_torque_kernel(bp, w, act) + bp[w, BP_CVISC] * max(omega, 0.0)
    return tb + wp[w, WP_TENG]


@nb.njit(cache=True, error_model="numpy")
def slipref_update(st, ref, om_in, act, v_sig, active, vp, wp, bp, ts, v_eps, srp):
    """One control sample of every wheel's estimator; writes the references into ``ref``.

    Parameters
    ----------
    st : ndarray, shape (n, N_SR)
        Estimator state, updated in place.
    ref : ndarray, shape (n,)
        Slip reference per wheel [-] (output).
    om_in : ndarray, shape (n,)
        Sensed wheel speeds [rad/s].
    act : ndarray, shape (n,)
        Measured actuator: field-equivalent coil current [A] (MR) or pressure [Pa].
    v_sig : float
        Body-speed signal [m/s].
    active : bool
        ABS active (pairs are collected only then).
    vp, wp, bp : ndarray
        Packed design data (mass, geometry, wheel inertia and radius, brake model).
    ts : float
        Control sample time [s].
    v_eps : float
        Slip denominator floor [m/s].
    srp : ndarray, shape (N_SRP,)
    """
    n = st.shape[0]
    alpha = ts / (srp[P_TAUF] + ts)
    for w in range(n):
        sw = st[w]
        r_w = wp[w, WP_R]
        om = om_in[w]
        s = (v_sig - om * r_w) / max(v_sig, v_eps)
        tb = inferred_torque(bp, wp, w, act[w], om)
        if sw[X_INIT] == 0.0:
            sw[X_INIT] = 1.0
            sw[X_OMPREV] = om
            sw[X_VPREV] = v_sig
            sw[X_SF] = s
            sw[X_TF] = tb
            ref[w] = sw[X_REF]
            continue
        dom = (om - sw[X_OMPREV]) / ts
        dec = (sw[X_VPREV] - v_sig) / ts
        sw[X_OMPREV] = om
        sw[X_VPREV] = v_sig
        sw[X_SF] += alpha * (s - sw[X_SF])
        sw[X_TF] += alpha * (tb - sw[X_TF])
        sw[X_DOMF] += alpha * (dom - sw[X_DOMF])
        sw[X_DECF] += alpha * (dec - sw[X_DECF])
        fz = normal_load(vp, w, n, sw[X_DECF])
        sw[X_FZ] = fz
        sf = sw[X_SF]
        mu = (sw[X_TF] + wp[w, WP_J] * sw[X_DOMF]) / (r_w * max(fz, 1e-9))
        sw[X_MU] = mu
        steady = abs(s - sf) <= TRANSIENT
        if (
            active
            and v_sig > srp[P_VMIN]
            and sw[X_TF] > 0.0
            and 0.0 < sf < SLIP_MAX_DATA
            and steady
        ):
            observe(sw, sf, mu, srp)
        ref[w] = reference(sw, ts, srp)


@nb.njit(cache=True, error_model="numpy")
def _replay(om, act, v_sig, active, vp, wp, bp, ts, v_eps, srp, out):
    n = om.shape[1]
    st = np.zeros((n, N_SR))
    ref = np.zeros(n)
    slipref_init(st, ref, srp)
    for k in range(om.shape[0]):
        slipref_update(st, ref, om[k], act[k], v_sig[k], active[k], vp, wp, bp, ts, v_eps, srp)
        for w in range(n):
            out[k, w, 0] = st[w, X_SF]
            out[k, w, 1] = st[w, X_MU]
            out[k, w, 2] = st[w, X_PEAK]
            out[k, w, 3] = st[w, X_TRUST]
            out[k, w, 4] = ref[w]
            out[k, w, 5] = st[w, X_FZ]


def replay(design, result):  # type: ignore[no-untyped-def]
    """Run the estimator of ``slip_ref="adaptive"`` over a recorded stop.

    It reads only what the ECU had (the recorded body-speed signal, measured wheel speeds and
    actuator), so on a stop recorded at every control sample (``record_every=1``, no
    ``wheel_speed_noise``) it reproduces the estimator of the closed loop exactly.

    Parameters
    ----------
    design : Design
    result : SimResult

    Returns
    -------
    dict of ndarray, each shape (n_samples, n_wheels)
        ``slip`` (filtered) and ``mu`` (the estimate mu_hat) [-], ``peak`` (estimated peak
        slip) [-], ``trusted`` (bool), ``slip_ref`` [-] and ``Fz`` (estimated load) [N].
    """
    from .vehicle.plant import pack_plant

    scen = result.scenario
    plant = pack_plant(
        design, scen.roads[0], brake=scen.brake, v_eps=scen.v_eps, resistances=scen.resistances
    )
    ts = scen.sample_time * scen.record_every
    om = np.ascontiguousarray(result.omega_meas, dtype=float)
    out = np.zeros((om.shape[0], om.shape[1], 6))
    _replay(
        om,
        np.ascontiguousarray(result.i, dtype=float),
        np.ascontiguousarray(result.v_est, dtype=float),
        np.ascontiguousarray(result.abs_active),
        plant.vp,
        plant.wp,
        plant.bp,
        ts,
        scen.v_eps,
        pack_slipref("adaptive", ts),
        out,
    )
    keys = ("slip", "mu", "peak", "trusted", "slip_ref", "Fz")
    res = {k: out[:, :, j] for j, k in enumerate(keys)}
    res["trusted"] = res["trusted"] > 0.5
    return res
