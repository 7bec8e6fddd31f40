"""What "good braking" means, as numbers (docs/model.md#metrics).

:func:`compute_metrics` turns the recorded series of one stop into a flat dict of scalars
(worst wheel for peaks and errors, sums for energies) plus ``per_wheel`` entries;
:func:`ideal_stop` is the physical ideal every efficiency is measured against (the
demand-limited one for ``efficiency``, the instant one for ``efficiency_instant``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _ideal
from ._segments import pack_roads
from .brake import BP_RC
from .vehicle.core import WP_J, WP_R, body_energy, pitch_index

if TYPE_CHECKING:
    from .design.params import Design
    from .scenario import Scenario
    from .vehicle.plant import PlantParams

__all__ = [
    "BAND_HIGH",
    "BAND_LOW",
    "K_BAND_HIGH",
    "K_BAND_LOW",
    "LOCK_SLIP",
    "SLIP_BAND",
    "IdealStop",
    "compute_metrics",
    "ideal_stop",
]

LOCK_SLIP = 0.9
"""Slip above which a wheel counts as locked [-] (docs/model.md#metrics)."""
SLIP_BAND = 0.02
"""Half-width of the slip-tracking band [-]."""
BAND_HIGH = 45.0 / 3.6
"""Upper speed of the simulated stop's adhesion-utilisation band, 45 km/h [m/s] (UN R13-H,
Annex 6, Appendix 2: ``z_AL = 0.849 / t(45 -> 15 km/h)``; docs/model.md#metrics)."""
BAND_LOW = 15.0 / 3.6
"""Lower speed of the simulated stop's adhesion-utilisation band, 15 km/h [m/s]."""
K_BAND_HIGH = 40.0 / 3.6
"""Upper speed of the peak-braking-rate band, 40 km/h [m/s] (UN R13-H, Annex 6,
Appendix 2: ``k = 0.566 / t(40 -> 20 km/h)``), timed on the instant ideal stop."""
K_BAND_LOW = 20.0 / 3.6
"""Lower speed of the peak-braking-rate band, 20 km/h [m/s]."""
Z_AL_RATE = 0.849
"""``(45 - 15) km/h / g`` [s] of UN R13-H's ``z_AL = 0.849 / t`` (t in s)."""
K_RATE = 0.566
"""``(40 - 20) km/h / g`` [s] of UN R13-H's ``k = 0.566 / t`` (t in s)."""
PEAK_DROP = 0.1
"""A slip maximum counts as a peak once the slip has fallen this fraction of its reference."""
IDEAL_STEP = 1e-3
"""RK4 time step of the ideal stops [s] (tests/test_ideal.py checks it against a 20x finer
step)."""
RAMP_SAMPLES = 1001
"""Samples of the demanded torque over the driver's ramp [-] (the torque-current curve is
nonlinear)."""
IDEAL_T_MAX = 600.0
"""An ideal stop longer than this is abandoned (distance NaN) [s]."""
_STOP_ONLY = ("efficiency", "efficiency_instant", "adhesion_utilisation")
"""Metrics that only a run that stopped defines (NaN after a pitch-over)."""


@dataclass(frozen=True)
class IdealStop:
    """An ideal stop (docs/model.md#metrics).

    Attributes
    ----------
    distance : float
        [m], from the initial speed to ``v_stop`` (NaN: no stop within ``IDEAL_T_MAX``).
    time : float
        [s].
    band_time : float
        Time from ``K_BAND_HIGH`` to ``K_BAND_LOW`` (40 to 20 km/h) [s] (0 if the stop
        starts below 20 km/h, NaN if it ends above 20 km/h).
    torque_limited_time : float
        How long the demanded torque capped at least one wheel's force below its friction
        limit [s] (0 for the instant ideal).
    """

    distance: float
    time: float
    band_time: float
    torque_limited_time: float


def ideal_stop(
    plant: PlantParams, scenario: Scenario, design: Design, *, instant: bool = False
) -> IdealStop:
    """Ideal stop: the best any ABS could do with the scenario's driver (``instant``: with an
    instant, unbounded demand).

    A point-mass stop in time (:func:`mrabs_ctrl._ideal.point_mass_stop`, RK4 at
    ``IDEAL_STEP``) with the plant's physics: each wheel's braking force is ``min(mu*(seg, v)
    N_w(Y), T_w(t) / r_w)`` with the quasi-static loads ``N_w`` of the ground force ``Y``, and
    the deceleration never passes the no-lift limit ``(a W + h_a F_a(v)) / (m h) + g
    sin(grade)`` (motorcycle); rolling resistance, aero drag and grade as the plant's, and the
    same road changes as the simulation.

    Demand-limited (default): ``T_w(t)`` is the static torque of the active brake at the
    driver's command ``max(demand i_max min(t / ramp_time, 1), initial_current i_max)``, plus
    the viscous torque at the initial wheel speed and the engine drag
    (:func:`mrabs_ctrl._ideal.demand_torque`): at each instant the smallest of the demanded
    torque, each wheel's peak friction and the no-lift limit. Instant: no torque bound, so
    ``d(v) = min(mu* g cos + F_res(v)/m + g sin, d_lift(v))``.

    Why a simulated stop cannot be shorter (efficiency <= 1): every command is capped by the
    ramped demand and the actuator (a scalar system from rest) stays below the static
    state of the largest command so far, so the brake torque is at most ``T_w(t)``; the wheel
    equation gives ``int r F_x = int T_b - J (omega_0 - omega) <= int T_b`` (the tyre impulse
    is at most the brake's), each tyre force is at most ``mu* N``, and the rear load cannot
    go negative while both wheels touch.
    """
    vp = plant.vp
    roads = pack_roads(scenario)
    n = plant.n_wheels
    if instant:
        tq, tq_step = _ideal.unbounded(n), 1.0
    else:
        tq, tq_step = _ideal.demand_torque(
            plant.bp,
            plant.wp,
            scenario.demand,
            scenario.initial_current,
            scenario.ramp_time,
            scenario.speed,
            RAMP_SAMPLES,
        )
    s, t, t_hi, t_lo, t_lim = _ideal.point_mass_stop(
        scenario.speed,
        scenario.v_stop,
        vp,
        plant.wp,
        roads.model,
        roads.params,
        roads.at,
        roads.mode,
        np.array([r.peak_mu for r in scenario.roads]),
        tq,
        tq_step,
        K_BAND_HIGH,
        K_BAND_LOW,
        IDEAL_STEP,
        IDEAL_T_MAX,
    )
    return IdealStop(float(s), float(t), float(t_lo - t_hi), float(t_lim))


def _crossing_time(t: np.ndarray, v: np.ndarray, level: float) -> float:
    """First time the (falling) speed crosses ``level``, linearly interpolated [s]."""
    below = np.nonzero(v <= level)[0]
    if below.size == 0:
        return math.nan
    k = int(below[0])
    if k == 0:
        return float(t[0])
    v0, v1 = v[k - 1], v[k]
    return float(t[k - 1] + (t[k] - t[k - 1]) * (v0 - level) / (v0 - v1))


def _first_rise_and_peak(t: np.ndarray, lam: np.ndarray, ref: np.ndarray) -> tuple[float, float]:
    """Slip rise time and time of the first slip peak of one wheel [s].

    Rise: first sample with ``slip >= 0.9 ref``. First peak: the first local maximum above
    half the reference after which the slip falls by at least ``PEAK_DROP * ref`` before it
    rises above that maximum again (a real overshoot, not a ripple); NaN when the slip
    approaches its reference without one.
    """
    hit = np.nonzero(lam >= 0.9 * ref)[0]
    t_rise = float(t[hit[0]]) if hit.size else math.nan
    above = np.nonzero(lam >= 0.5 * ref)[0]
    if not above.size:
        return t_rise, math.nan
    k = int(above[0])
    seg = lam[k:]
    running_max = np.maximum.accumulate(seg)
    fell = np.nonzero(running_max - seg >= PEAK_DROP * ref[k:])[0]
    if not fell.size:
        return t_rise, math.nan
    j = int(fell[0])
    return t_rise, float(t[k + int(np.argmax(seg[: j + 1]))])


def _rising_edges(flag: np.ndarray) -> int:
    f = flag.astype(np.int8)
    return int(np.count_nonzero(np.diff(f) == 1) + (1 if f.size and f[0] else 0))


def compute_metrics(
    res: dict[str, np.ndarray],
    *,
    final_state: np.ndarray,
    t_end: float,
    stopped: bool,
    plant: PlantParams,
    status: str | None = None,
    scenario: Scenario,
    design: Design,
    guard_times: tuple[float, float] = (0.0, 0.0),
) -> dict[str, Any]:
    """Metrics of one stop.

    ``guard_times``: the time the pitch protection held the front brake's demand cap below
    the driver's demand, and the time the rear wheel showed unloading [s]
    (:mod:`mrabs_ctrl.pitchguard`; counted by the simulator).

    Returns
    -------
    dict
        ``stopping_distance`` [m], ``stopping_time`` [s], ``ideal_distance`` [m] and
        ``ideal_time`` [s] of the demand-limited ideal (:func:`ideal_stop`),
        ``ideal_distance_instant`` [m] and ``ideal_time_instant`` [s] of the instant ideal,
        ``efficiency`` [-] (demand-limited ideal / actual distance), ``efficiency_instant``
        [-] (instant ideal / actual), ``adhesion_utilisation`` [-] (UN R13-H Annex 6 App. 2:
        epsilon = z_AL / k, ``z_AL = 0.849 / t(45→15 km/h)`` of this stop, ``k = 0.566 /
        t(40→20 km/h)`` of the instant ideal; NaN when the stop starts at or below 45 km/h
        or does not stop),
        ``slip_rms``, ``slip_iae`` [s], ``time_in_band`` [s], ``peak_slip`` [-] (ABS active),
        ``lock_time`` [s] (slip > 0.9 while ABS is active), ``lock_events``, ``abs_cycles``,
        ``peak_current`` [A], ``rms_current`` [A], ``coil_energy`` [J], ``current_tv`` [A]
        (total variation of the command: chatter), ``rear_lift_time`` [s],
        ``min_rear_load`` [N] (NaN for the quarter car), ``energy_closure_error`` [-],
        ``slip_rise_time`` [s] (first slip >= 0.9 of its reference),
        ``time_to_first_slip_peak`` [s] (first real overshoot peak, NaN if none),
        ``speed_estimate_rms`` [m/s] (RMS of the controllers' body-speed signal ``v_est``
        minus the true speed while ABS is active: 0 with ideal sensing, whose signal is the
        true speed; NaN when ABS was never active), ``front_cap_time`` [s] (time the pitch
        protection limited the front brake's demand cap; 0 when it is off),
        ``rear_unload_time`` [s] (time the protection saw the rear wheel unloading), and
        ``per_wheel`` → name → the per-wheel subset.
    """
    n = plant.n_wheels
    dt_rec = scenario.sample_time * scenario.record_every
    t = res["t"]
    active = res["abs_active"]
    err = res["slip"] - res["slip_ref"]
    ideal = ideal_stop(plant, scenario, design)
    instant = ideal_stop(plant, scenario, design, instant=True)
    dist = float(final_state[1])
    # adhesion utilisation (UN R13-H, Annex 6, App. 2): epsilon = z_AL / k with z_AL =
    # 0.849 / t(45 -> 15 km/h) of this stop, k = 0.566 / t(40 -> 20 km/h) of the instant ideal
    eps = math.nan
    if scenario.speed > BAND_HIGH and stopped:
        t_band = _crossing_time(t, res["v"], BAND_LOW) - _crossing_time(t, res["v"], BAND_HIGH)
        if t_band > 0 and instant.band_time > 0:
            eps = (Z_AL_RATE / t_band) / (K_RATE / instant.band_time)
    per_wheel: dict[str, dict[str, float]] = {}
    is_mr = scenario.brake == "mr"
    for w, name in enumerate(plant.wheel_names):
        e = err[active, w]
        lam = res["slip"][:, w]
        locked = (lam > LOCK_SLIP) & active
        cur = res["i"][:, w]
        cmd = res["i_cmd"][:, w]
        r_c = plant.bp[w, BP_RC]
        up = (lam[1:] > res["slip_ref"][1:, w]) & (lam[:-1] <= res["slip_ref"][:-1, w])
        up &= active[1:]
        ref_w = res["slip_ref"][:, w]
        t_rise, t_peak = _first_rise_and_peak(t, lam, ref_w)
        per_wheel[name] = {
            "slip_rms": float(np.sqrt(np.mean(e**2))) if e.size else math.nan,
            "slip_iae": float(np.sum(np.abs(e)) * dt_rec),
            "time_in_band": float(np.count_nonzero(np.abs(e) <= SLIP_BAND) * dt_rec),
            "peak_slip": float(np.max(lam[active])) if np.any(active) else math.nan,
            "lock_time": float(np.count_nonzero(locked) * dt_rec),
            "lock_events": _rising_edges(locked),
            "abs_cycles": int(np.count_nonzero(up)),
            "peak_current": float(np.max(cur)) if is_mr else float(np.max(cmd)),
            "rms_current": float(np.sqrt(np.mean(cur**2))) if is_mr else math.nan,
            "coil_energy": float(r_c * np.sum(cur**2) * dt_rec) if is_mr else 0.0,
            "current_tv": float(np.sum(np.abs(np.diff(cmd)))),
            "slip_rise_time": t_rise,
            "time_to_first_slip_peak": t_peak,
        }

    def worst(key: str, fn: Any = max) -> float:
        vals = [pw[key] for pw in per_wheel.values() if not math.isnan(pw[key])]
        return float(fn(vals)) if vals else math.nan

    # energy closure: kinetic + potential energy lost = brake + tyre + resistance dissipation
    # + rear-landing losses; the body's energy includes the pitch motion (docs/model.md#pitch)
    x0v = scenario.speed
    j = plant.wp[:, WP_J]
    radius = plant.wp[:, WP_R]
    xf = final_state
    ip = pitch_index(n)
    omega0 = (1.0 - scenario.initial_slip) * x0v / radius
    ke0 = body_energy(plant.vp, x0v, 0.0, 0.0) + float(np.sum(0.5 * j * omega0**2))
    ke1 = body_energy(plant.vp, xf[0], xf[ip], xf[ip + 1])
    ke1 += float(np.sum(0.5 * j * xf[2 : 2 + n] ** 2))
    diss = float(xf[2 + 2 * n] + xf[3 + 2 * n] + xf[4 + 2 * n] + xf[ip + 2])
    closure = abs((ke0 - ke1) - diss) / ke0
    lift = res["rear_lift"]
    pitch_over = status == "pitch_over"
    out: dict[str, Any] = {
        "stopped": bool(stopped),
        "stopping_distance": dist,
        "stopping_time": float(t_end),
        "ideal_distance": ideal.distance,
        "ideal_time": ideal.time,
        "ideal_distance_instant": instant.distance,
        "ideal_time_instant": instant.time,
        "efficiency": ideal.distance / dist if dist > 0 else math.nan,
        "efficiency_instant": instant.distance / dist if dist > 0 else math.nan,
        "adhesion_utilisation": float(eps),
        "slip_rms": worst("slip_rms"),
        "slip_iae": worst("slip_iae"),
        "time_in_band": worst("time_in_band", min),
        "peak_slip": worst("peak_slip"),
        "lock_time": worst("lock_time"),
        "lock_events": int(worst("lock_events")),
        "abs_cycles": int(worst("abs_cycles")),
        "peak_current": worst("peak_current"),
        "rms_current": worst("rms_current"),
        "coil_energy": float(sum(pw["coil_energy"] for pw in per_wheel.values())),
        "current_tv": worst("current_tv"),
        "slip_rise_time": worst("slip_rise_time"),
        "time_to_first_slip_peak": worst("time_to_first_slip_peak", min),
        "speed_estimate_rms": _speed_estimate_rms(res, active),
        "rear_lift_time": float(np.count_nonzero(lift) * dt_rec) if n > 1 else 0.0,
        "min_rear_load": float(np.min(res["rear_load_balance"])) if n > 1 else math.nan,
        "max_pitch": max(float(np.max(res["pitch"], initial=0.0)), float(xf[ip])),
        "pitch_over": pitch_over,
        "front_cap_time": float(guard_times[0]),
        "rear_unload_time": float(guard_times[1]),
        "landing_energy": float(xf[ip + 2]),
        "status": status if status is not None else ("stopped" if stopped else "timeout"),
        "energy_closure_error": float(closure),
        "per_wheel": per_wheel,
    }
    if pitch_over:
        _not_a_stop(out)
    return out


def _speed_estimate_rms(res: dict[str, np.ndarray], active: np.ndarray) -> float:
    """RMS of ``v_est - v`` over the ABS-active samples [m/s] (NaN: none;
    docs/model.md#sensing-and-timing)."""
    if not np.any(active):
        return math.nan
    err = res["v_est"][active] - res["v"][active]
    return float(np.sqrt(np.mean(err**2)))


def _not_a_stop(out: dict[str, Any]) -> None:
    """A run that pitched over is not a stop: its stop metrics are NaN and ``note`` says why
    (the distance and time reached stay, as ``stopping_distance`` / ``stopping_time``)."""
    for key in _STOP_ONLY:
        if key in out:
            out[key] = math.nan
    out["note"] = (
        "pitch_over: the CG passed over the front contact (theta >= atan(a/h)) before the "
        "stop; efficiency and adhesion utilisation are not defined"
    )
