"""Motorcycle combined braking and pitch protection: the per-wheel demand cap of the ECU
(docs/model.md#combined-braking-and-pitch-protection).

Once per control sample, before the slip controllers run, :func:`guard_caps` turns the
driver's ramped demand into the upper bound each wheel's command is clipped to. It reads
only what an ECU senses: the longitudinal specific force ``f`` (the bias-corrected
accelerometer of :mod:`mrabs_ctrl.sensing` with realistic sensing, the true mean body
deceleration less gravity along the road with ideal sensing), the brakes' own
field-equivalent currents, the wheel speeds, the body-speed signal and, when the scenario
fits one (``pitch_rate_sensor``), a pitch-rate sensor. Never the true loads or the pitch
angle.

*Combined braking.* The driver's demanded braking force ``F_d = sum_w T_w(i_dem,w) / R_w``
(``T_w`` the brake's static torque-current map, :func:`mrabs_ctrl.brake.mr_field_torque_kernel`,
``i_dem,w`` the ramped demand of wheel ``w``) is shared in proportion to the estimated
static loads (:func:`share_loads`; without drag ``Fz_f = m (g b + f h) / L``, ``Fz_r = m
(g a - f h) / L``): ``F_w = min(F_d Fz_w / W, T_w(i_dem,w) / R_w)``. A wheel never gets
more than its own ramped demand, so the driver's demand still bounds every command (and the
demand-limited ideal stays a bound on the distance, efficiency <= 1); combined braking
takes braking away from the wheel whose estimated load share is below its lever's share,
typically the unloading rear. Each share is turned back into a command current with the
inverse static map (:func:`mrabs_ctrl.brake.mr_current_of_torque`).

*Pitch protection.* The rear lifts once ``f`` reaches ``f_lift(v) = g cos(grade) a / h +
(h_a / h) F_a(v) / m`` (the drag at ``h_a`` delays it;
:func:`mrabs_ctrl.vehicle.rear_lift_deceleration`): the criterion is on the specific force
an accelerometer reads, whatever the grade. The
front brake's torque cap keeps ``f`` below ``f_lim = k f_lift(v^)`` at the ECU's speed::

    T_cap,f = T_f(i_f) + K (m R_f + J_f / R_f) (f_lim - f)

the present front field torque plus the torque that moves ``f`` to ``f_lim`` (the front
wheel's spin inertia decelerates with the body, hence ``J_f / R_f``; the brake's viscous
torque is in both terms and cancels). With ``K = 1`` it is the feed-forward budget ``R_f
(m f_lim - F_others)`` with the other forces measured as ``m f - F_f``; ``K > 1``
(:func:`overdrive_gain`) drives a slow coil to that budget without overshoot. ``f_lim`` is
lowered by ``K_q max(theta_dot, 0)`` with a pitch-rate sensor (:func:`pitch_rate_gain`),
and by a further ``(1 - k) f_lift`` while the rear wheel shows unloading (its ECU slip
beyond :data:`UNLOAD_SLIP` with ABS active).

The quarter car (one wheel) is never guarded: both functions are the identity there
(:func:`pack_guard` switches them off). All kernels are numba, cached on disk; they are
compiled as functions of their own (not inlined) so that the simulator loop's compile time
does not grow.

References
----------
.. [1] V. Cossalter, *Motorcycle Dynamics*, 2nd ed., 2006 (load transfer under braking,
   rear lift at ``a_x = g a / h``).
.. [2] Robert Bosch GmbH, *Automotive Handbook*, chapter "Antilock braking system"
   (motorcycle ABS, integral braking).
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np

from .brake import (
    BP_HDELAY,
    BP_TYPE,
    HYDRAULIC,
    equivalent_current,
    mr_current_of_torque,
    mr_field_torque_kernel,
)
from .coil_drive import actuator_lag
from .sensing_layout import X_B, X_DMEAS
from .vehicle.core import (
    VP_A,
    VP_AERO,
    VP_COS,
    VP_G,
    VP_H,
    VP_HA,
    VP_IG,
    VP_L,
    VP_M,
    VP_NW,
    VP_SIN,
    VP_VEPS,
    WP_J,
    WP_R,
    slip_kernel,
)

__all__ = [
    "GUARD_MODES",
    "G_CAPTIME",
    "G_UNLOADTIME",
    "LIFT_FACTOR",
    "N_GP",
    "N_GS",
    "PITCH_RATE_TIME",
    "UNLOAD_SLIP",
    "guard_caps",
    "guard_of",
    "overdrive_gain",
    "pack_guard",
    "pitch_rate_gain",
    "share_loads",
]

GUARD_MODES = ("on", "off")
"""Values of the scenario fields ``pitch_protection`` and ``combined_braking``."""
LIFT_FACTOR = 0.95
"""``k``: the protection keeps the sensed specific force below ``k f_lift(v)`` [-].

From the error budget of the sensed ``f`` (docs/model.md#combined-braking-and-pitch-protection):
the accelerometer bias the estimator may leave, at most its bound ``BIAS_MAX`` = 0.2 m/s^2
(:mod:`mrabs_ctrl.sensing_layout`), plus ``1 - cos(grade)`` <= 0.5 % of ``g a / h`` on a
10 % grade, is 0.24 m/s^2, i.e. 2.9 % of ``g a / h`` on a sport geometry (``a / h`` =
0.85) and 2.1 % on the shipped one. ``1 - k`` = 5 % covers it 1.7 times; the noise
(0.05 m/s^2 per sample) is averaged out by the actuators (tens of ms). Not tuned on a stop."""
PITCH_RATE_TIME = 0.1
"""``tau_q``: a pitch-rate sensor's term removes a rising pitch rate within this time [s],
the longest rear lift the protection accepts."""
UNLOAD_SLIP = 0.5
"""ECU slip of the rear wheel above which it is taken as unloaded (or locking) [-]: beyond
the friction peak of every preset road (0.06-0.40; ice has none), where a loaded rear
wheel under ABS never stays."""

# --- packed guard parameters --------------------------------------------------------------------
P_COMBINED = 0  # 1.0: combined braking
P_PROTECT = 1  # 1.0: pitch protection
P_RATE = 2  # 1.0: a pitch-rate sensor is fitted
P_LIFT = 3  # static lift limit g cos(grade) a / h [m/s^2]
P_KQ = 4  # pitch-rate gain I_c / (m h tau_q) [m/s]
P_AERO = 5  # drag's lift delay (h_a / h) 0.5 rho Cd A / m [1/m]
P_UNLOAD = 6  # unloading slip [-]
P_VCUT = 7  # ABS cut-off speed [m/s]
P_KOD = 8  # overdrive gain of the front cap K [-] (:func:`overdrive_gain`)
P_K = 9  # LIFT_FACTOR k [-]
N_GP = 10
# --- guard state --------------------------------------------------------------------------------
G_VPREV = 0  # body speed at the last sample (ideal sensing) [m/s]
G_F = 1  # last sensed specific force [m/s^2]
G_CAPTIME = 2  # time the protection held the front cap below the demand [s]
G_UNLOADTIME = 3  # time the rear wheel showed unloading [s]
N_GS = 4


@nb.njit(cache=True, error_model="numpy")
def share_loads(vp, f, v):
    """Estimated static loads ``(Fz_f, Fz_r)`` [N] at the specific force ``f`` [m/s^2] and
    the speed ``v`` [m/s].

    ``Fz_r = (a W - h m f + h_a F_a(v)) / L``, ``Fz_f = W - Fz_r`` with ``W = m g
    cos(grade)`` and the design's drag ``F_a = 0.5 rho Cd A v^2`` at ``h_a``
    (:func:`mrabs_ctrl.vehicle.loads`; without drag ``Fz_f = m (g b + f h) / L``, ``Fz_r =
    m (g a - f h) / L``), ``Fz_r`` clipped to ``[0, W]``.
    """
    m = vp[VP_M]
    w_n = m * vp[VP_G] * vp[VP_COS]
    f_a = vp[VP_AERO] * v * v
    raw = (vp[VP_A] * w_n - vp[VP_H] * m * f + vp[VP_HA] * f_a) / vp[VP_L]
    fzr = min(max(raw, 0.0), w_n)
    return w_n - fzr, fzr


@nb.njit(cache=True, error_model="numpy")
def guard_caps(cap, demand, frac, gs, gp, x, om_in, v_sig, est, realistic, vp, wp, bp, ts, k):
    """Per-wheel demand caps of one control sample into ``cap`` [A] (module docstring).

    Parameters
    ----------
    cap : ndarray, shape (n,)
        Output: the bound each controller's command is clipped to [A].
    demand : ndarray, shape (n,)
        Driver's final demand per wheel [A]; ``frac`` its ramp fraction [-].
    gs : ndarray, shape (N_GS,)
        Guard state, updated.
    gp : ndarray, shape (N_GP,)
        Packed options (:func:`pack_guard`).
    x : ndarray
        Plant state: read for the brakes' actuator states, the body speed under ideal
        sensing and the pitch rate when a pitch-rate sensor is fitted.
    om_in : ndarray, shape (n,)
        Sensed wheel speeds [rad/s]; ``v_sig`` the controllers' body-speed signal [m/s].
    est : ndarray
        Reference-speed estimator state (realistic sensing: its accelerometer reading and
        bias estimate).
    ts : float
        Sample time [s]; ``k`` the sample index.
    """
    n = cap.size
    for w in range(n):
        cap[w] = demand[w] * frac
    # sensed specific force: deceleration positive, gravity along the road removed
    if realistic:
        f = est[X_DMEAS] - est[X_B] if k > 0 else 0.0
    else:
        f = (gs[G_VPREV] - x[0]) / ts - vp[VP_G] * vp[VP_SIN] if k > 0 else 0.0
    gs[G_VPREV] = x[0]
    gs[G_F] = f
    if n < 2:
        return
    fzf, fzr = share_loads(vp, max(f, 0.0), v_sig)
    if gp[P_COMBINED] == 1.0:
        # the demanded force F_d shared by the estimated loads; no wheel beyond its own
        # ramped demand (the driver's demand bounds every command)
        r_f = wp[0, WP_R]
        r_r = wp[1, WP_R]
        own_f = mr_field_torque_kernel(bp, 0, cap[0]) / r_f
        own_r = mr_field_torque_kernel(bp, 1, cap[1]) / r_r
        f_d = own_f + own_r
        ff = f_d * fzf / (fzf + fzr)
        fr = f_d * fzr / (fzf + fzr)
        if ff < own_f:
            cap[0] = mr_current_of_torque(bp, 0, ff * r_f)
        if fr < own_r:
            cap[1] = mr_current_of_torque(bp, 1, fr * r_r)
    if gp[P_PROTECT] == 1.0:
        f_lift = gp[P_LIFT] + gp[P_AERO] * v_sig * v_sig  # at the estimated speed
        f_lim = gp[P_K] * f_lift
        if gp[P_RATE] == 1.0:
            f_lim -= gp[P_KQ] * max(x[6 + 2 * n], 0.0)  # pitch-rate sensor
        lam_r = slip_kernel(v_sig, om_in[1], wp[1, WP_R], vp[VP_VEPS])
        if v_sig > gp[P_VCUT] and lam_r > gp[P_UNLOAD]:
            f_lim -= (1.0 - gp[P_K]) * f_lift  # the rear wheel shows unloading
            gs[G_UNLOADTIME] += ts
        r_f = wp[0, WP_R]
        t_now = mr_field_torque_kernel(bp, 0, equivalent_current(bp, 0, x[2 + n]))
        t_cap = t_now + gp[P_KOD] * (vp[VP_M] * r_f + wp[0, WP_J] / r_f) * (f_lim - f)
        i_cap = mr_current_of_torque(bp, 0, t_cap)
        if i_cap < cap[0]:
            cap[0] = i_cap
            gs[G_CAPTIME] += ts


def pitch_rate_gain(vp: np.ndarray) -> float:
    """``K_q = I_c / (m h tau_q)`` [m/s] with ``I_c = I_G + m (a^2 + h^2)`` (the pitch
    inertia about the front contact): the deceleration deficit ``K_q theta_dot`` makes the
    gravity moment stop a pitch rate ``theta_dot`` within :data:`PITCH_RATE_TIME`."""
    m = float(vp[VP_M])
    a = float(vp[VP_A])
    h = float(vp[VP_H])
    i_c = float(vp[VP_IG]) + m * (a * a + h * h)
    return i_c / (m * h * PITCH_RATE_TIME) if h > 0.0 else 0.0


def overdrive_gain(vp: np.ndarray, wp: np.ndarray, bp: np.ndarray, sample_time: float) -> float:
    """Gain ``K`` of the front cap ``T_f + K (m R_f + J_f / R_f) (f_lim - f)`` [-].

    Around the present torque the cap closes a loop on the sensed ``f``: with the front
    actuator a lag ``tau_a`` (:func:`mrabs_ctrl.coil_drive.actuator_lag` at the current of
    the budget torque ``R_f m f_lim``) behind a dead time ``d`` (the hydraulic transport
    delay plus one sample: the accelerometer's mean over the last sample and the
    zero-order hold), the torque obeys ``T' = (K / tau_a) (T_b - T(t - d))``, which
    approaches the budget ``T_b`` without oscillating iff ``K d / tau_a <= 1 / e``
    (the real-root condition of ``x' = -c x(t - d)``). ``K = max(1, tau_a / (e d))``: a
    slow coil (``tau_a`` 0.1-0.3 s) is overdriven towards the budget and held there, a fast
    hydraulic actuator with its delay gets the feed-forward budget itself (``K = 1``).
    """
    r_f = float(wp[0, WP_R])
    f_lim = LIFT_FACTOR * float(vp[VP_G] * vp[VP_COS] * vp[VP_A] / vp[VP_H])
    i_b = float(mr_current_of_torque(bp, 0, r_f * float(vp[VP_M]) * f_lim))
    tau = actuator_lag(bp, 0, i_b)
    delay = sample_time + (float(bp[0, BP_HDELAY]) if bp[0, BP_TYPE] == HYDRAULIC else 0.0)
    return max(1.0, tau / (math.e * delay))


def pack_guard(
    vp: np.ndarray,
    wp: np.ndarray,
    bp: np.ndarray,
    *,
    protection: bool,
    combined: bool,
    pitch_rate_sensor: bool,
    abs_cutoff: float,
    sample_time: float,
) -> np.ndarray:
    """Packed guard options (``P_*`` layout) for the packed plant ``vp, wp, bp``.

    A vehicle of one wheel (the quarter car) or without CG height is never guarded.
    """
    gp = np.zeros(N_GP)
    two = int(vp[VP_NW]) > 1 and float(vp[VP_H]) > 0.0
    gp[P_COMBINED] = 1.0 if (combined and two) else 0.0
    gp[P_PROTECT] = 1.0 if (protection and two) else 0.0
    gp[P_RATE] = 1.0 if pitch_rate_sensor else 0.0
    if two:
        lift = float(vp[VP_G] * vp[VP_COS] * vp[VP_A] / vp[VP_H])
        gp[P_LIFT] = lift
        gp[P_AERO] = float(vp[VP_HA] / vp[VP_H] * vp[VP_AERO] / vp[VP_M])
        gp[P_K] = LIFT_FACTOR
        gp[P_KQ] = pitch_rate_gain(vp)
        gp[P_KOD] = overdrive_gain(vp, wp, bp, sample_time)
    gp[P_UNLOAD] = UNLOAD_SLIP
    gp[P_VCUT] = abs_cutoff
    return gp


def guard_of(vp: np.ndarray, wp: np.ndarray, bp: np.ndarray, scen: Any) -> np.ndarray:
    """:func:`pack_guard` with the options of a :class:`~mrabs_ctrl.scenario.Scenario`."""
    return pack_guard(
        vp,
        wp,
        bp,
        protection=scen.pitch_protection == "on",
        combined=scen.combined_braking == "on",
        pitch_rate_sensor=scen.pitch_rate_sensor,
        abs_cutoff=scen.abs_cutoff,
        sample_time=scen.sample_time,
    )
