"""The sliding-mode slip-control kernel: gains and state layout, the torque law, the kernel.

The law, the surface and the reaching condition are derived in
:mod:`mrabs_ctrl.controllers.smc`; :class:`~mrabs_ctrl.controllers.smc.record.SMCDesign`
fills the gains row.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ...tyre import mu_kernel
from ..protocol import (
    KERNEL_SIGNATURE,
    M_ACTIVE,
    M_CURRENT,
    M_DEMAND,
    M_DT,
    M_FIRST,
    M_SLIP,
    M_SLIP_REF,
    M_UMAX,
    M_V,
    N_MEAS,
)
from ..torque_map import N_BP, inverse_torque_kernel, torque_kernel

__all__ = [
    "G_BP",
    "N_GAINS",
    "N_ROADP",
    "N_STATE",
    "S_I",
    "S_LAMLAST",
    "S_RATE",
    "S_STARTED",
    "S_TLAST",
    "V_FLOOR",
    "smc_kernel",
    "smc_torque",
]

V_FLOOR = 1.0
"""Speed floor of the law's ``v`` terms [m/s] (ABS hands back at 2 m/s anyway)."""
N_ROADP = 48
"""Slots for the nominal road's parameters in the gains row (a 21-point table needs 43)."""

# --- gains row ---------------------------------------------------------------------------------
G_LAMI = 0  # integral weight lam_i [1/s]
G_WB = 1  # boundary-layer bandwidth w_b [1/s]: Phi = K / w_b
G_K = 2  # switching gain K [N m]
G_FZ = 3  # nominal wheel load Fz_hat [N]
G_R = 4  # rolling radius R [m]
G_J = 5  # effective spin inertia J [kg m^2]
G_G = 6  # gravity [m/s^2] (d_hat = g mu_hat)
G_ENGAGE = 7  # engagement threshold, fraction of lam_ref [-]
G_VFLOOR = 8  # speed floor [m/s]
G_RMODEL = 9  # nominal road model code
G_KC = 10  # inner current-loop gain K_c [-]: i_cmd = i* + K_c (i* - i)
G_KD = 11  # slip-rate gain k_d [-]: the law's k_d (J v / R) de/dt
G_WF = 12  # slip-rate filter bandwidth w_f [1/s]
N_HEAD = 13
G_RP = N_HEAD  # nominal road parameters (N_ROADP slots)
G_BP = G_RP + N_ROADP  # packed MR brake row (N_BP)
N_GAINS = G_BP + N_BP
# --- state row ---------------------------------------------------------------------------------
S_I = 0  # integral state I [N m s] (its torque w_b I is the integral compensation)
S_STARTED = 1  # 1.0 once engaged
S_TLAST = 2  # last torque command [N m]
S_RATE = 3  # filtered slip-error rate de/dt = -dlam/dt [1/s]
S_LAMLAST = 4  # last measured slip [-] (the difference's other end)
N_STATE = 5


@nb.njit(cache=True, error_model="numpy")
def smc_torque(
    gains: np.ndarray, lam: float, e: float, integ: float, v: float, rate: float
) -> float:
    """Unclipped torque command ``T_cmd`` [N m] of the law (module docstring).

    Parameters
    ----------
    gains : ndarray, shape (N_GAINS,)
        One wheel's gains row.
    lam : float
        Measured slip [-].
    e : float
        Slip error ``lam_ref - lam`` [-].
    integ : float
        Integral state ``I`` [N m s] (``S = c e + I``).
    v : float
        Body-speed signal [m/s].
    rate : float
        Filtered slip-error rate ``de/dt`` [1/s] (of the measured slip only: a step of the
        reference is not differentiated).
    """
    vv = max(v, gains[G_VFLOOR])
    rr = gains[G_R]
    jj = gains[G_J]
    fz = gains[G_FZ]
    # equivalent control at the reference slip lam_ref = lam + e (module docstring)
    lam_r = min(max(lam + e, 0.0), 1.0)
    mu = mu_kernel(int(gains[G_RMODEL]), gains[G_RP:G_BP], lam_r, vv)
    t_eq = rr * fz * mu + (jj / rr) * (1.0 - lam_r) * gains[G_G] * mu
    c = jj * vv / rr
    wb = gains[G_WB]
    phi = gains[G_K] / wb
    sat = min(max(c * e / phi, -1.0), 1.0)
    return t_eq + c * gains[G_LAMI] * e + wb * integ + gains[G_K] * sat + gains[G_KD] * c * rate


@nb.cfunc(KERNEL_SIGNATURE, cache=True, error_model="numpy")
def smc_kernel(g, s, m):  # type: ignore[no-untyped-def]
    """Sliding-mode slip control, one wheel, one control sample (numba cfunc).

    ``g``: gains row (``G_*`` layout); ``s``: ``[I, started, T_last, de/dt, lam_last]``.
    Returns the coil-current command [A] in ``[0, min(demand, I_max)]``.

    The slip-error rate is the backward difference of the measured slip through the
    first-order filter ``de/dt / (s / w_f + 1)``, discretised by backward Euler:
    ``r_k = r_{k-1} + a (-(lam_k - lam_{k-1}) / dt - r_{k-1})``, ``a = w_f dt / (1 + w_f dt)``;
    it runs from the first sample of ABS (reset on ``M_FIRST``) and restarts at zero on
    engagement (bumpless: the first command is then the measured current).
    """
    gains = nb.carray(g, (N_GAINS,))
    st = nb.carray(s, (N_STATE,))
    meas = nb.carray(m, (N_MEAS,))
    bp = gains[G_BP:].reshape((1, N_BP))
    demand = meas[M_DEMAND]
    if meas[M_ACTIVE] == 0.0:
        st[S_STARTED] = 0.0
        return demand
    upper = min(max(demand, 0.0), meas[M_UMAX])
    t_up = torque_kernel(bp, upper)
    lam = meas[M_SLIP]
    e = meas[M_SLIP_REF] - lam
    v = meas[M_V]
    dt = meas[M_DT]
    if not e == e or not dt > 0.0:  # NaN slip: hold the last command
        return inverse_torque_kernel(bp, min(max(st[S_TLAST], 0.0), t_up))
    if meas[M_FIRST] == 1.0:
        st[S_STARTED] = 0.0
        st[S_LAMLAST] = lam
    if st[S_STARTED] == 0.0:
        st[S_LAMLAST] = lam
        if lam < gains[G_ENGAGE] * meas[M_SLIP_REF]:
            return demand  # not engaged yet: the driver brakes
        # bumpless: choose I so that T_cmd equals the torque of the measured current
        st[S_RATE] = 0.0
        t0 = torque_kernel(bp, min(max(meas[M_CURRENT], 0.0), upper))
        st[S_I] = (t0 - smc_torque(gains, lam, e, 0.0, v, 0.0)) / gains[G_WB]
        st[S_STARTED] = 1.0
        engaging = 1.0
    else:
        engaging = 0.0
        a_f = gains[G_WF] * dt / (1.0 + gains[G_WF] * dt)
        st[S_RATE] += a_f * ((st[S_LAMLAST] - lam) / dt - st[S_RATE])
        st[S_LAMLAST] = lam
    vv = max(v, gains[G_VFLOOR])
    i_new = st[S_I] + (1.0 - engaging) * (gains[G_J] / gains[G_R]) * gains[G_LAMI] * vv * e * dt
    t_raw = smc_torque(gains, lam, e, i_new, v, st[S_RATE])
    t_sat = min(max(t_raw, 0.0), t_up)
    i_star = inverse_torque_kernel(bp, t_sat)
    i_cmd = i_star + gains[G_KC] * (i_star - meas[M_CURRENT])
    # conditional integration (no windup): I holds while the torque command is clipped to
    # [0, T_H(demand)] or the current command to [0, min(demand, I_max)] in the direction
    # the error pushes -- the actuator is at its limit and more integral only winds up
    if (e > 0.0 and (t_raw > t_up or i_cmd > upper)) or (e < 0.0 and (t_raw < 0.0 or i_cmd < 0.0)):
        i_new = st[S_I]
    st[S_I] = i_new
    st[S_TLAST] = t_sat
    return min(max(i_cmd, 0.0), upper)
