"""Equilibria at frozen speed: the brake torque, current and gains that hold a slip.

``dlam/dt = 0`` fixes the brake torque; the MR field torque law gives the current. Slips the
brake cannot hold (less than the viscous drag, more than ``T_H(I_max)``) raise
:class:`~mrabs_ctrl.linear.model.InfeasibleOperatingPointError` naming the slips that can be
held (:func:`feasible_slips`).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from ..brake import (
    BP_CVISC,
    BP_DPSI,
    BP_DRIVE,
    BP_IMAX,
    BP_KP,
    BP_NTAB,
    BP_PMAX,
    BP_PSI_OF_I,
    BP_T_OF_PSI,
    BP_TYPE,
    DRIVE_IDEAL,
    HYDRAULIC,
    field_current_kernel,
    field_torque_kernel,
    mr_field_torque_kernel,
)
from ..coil_drive import actuator_lag, field_torque_slope, state_to_current_slope
from ..design.params import Design
from ..errors import InfeasibleOperatingPointError, OperatingPointError
from ..magnetic.brake_model import segment_slope
from ..tyre import Road
from ..vehicle.core import AUX_FX, AUX_FZ, AUX_LIFT, AUX_MU, WP_J, WP_R
from ..vehicle.plant import PlantParams
from .checks import _check_other_slip, _check_speed, _wheel_index
from .frozen import _actuator_scale, _evaluate, _plant_params
from .model import OperatingPoint

_FEASIBLE_GRID = np.unique(
    np.concatenate((np.geomspace(1e-4, 0.05, 60), np.linspace(0.05, 0.999, 381)))
)
"""Slip grid of the feasibility scan [-]: geometric below 0.05 (the viscous-drag limit is
small), spacing 0.0025 above."""


def _slips_of(pp: PlantParams, w: int, slip: float, other_slip: float | None) -> np.ndarray:
    lam = np.full(pp.n_wheels, slip)
    if other_slip is not None:
        for k in range(pp.n_wheels):
            if k != w:
                lam[k] = other_slip
    return lam


def _max_field_torque(pp: PlantParams, w: int) -> float:
    """Largest brake torque the actuator can make (field part) [N m]."""
    t_max = mr_field_torque_kernel(pp.bp, w, pp.bp[w, BP_IMAX])
    if pp.bp[w, BP_TYPE] == HYDRAULIC:
        t_max = min(t_max, pp.bp[w, BP_KP] * pp.bp[w, BP_PMAX])
    return float(t_max)


def _required(pp: PlantParams, v: float, lam: np.ndarray) -> dict[str, np.ndarray]:
    """Brake torques holding the slips ``lam`` (every wheel) at speed ``v``.

    ``dlam/dt = 0`` needs ``domega/dt = -(1 - lam) d / R``, so ``T_b = R Fx + J (1-lam) d / R``
    (``Fx`` and ``d`` do not depend on the brake torque while the wheels turn).
    """
    n = pp.n_wheels
    _, _, _, aux, d = _evaluate(pp, v, lam, np.zeros(n), np.zeros(n))
    radius, inertia = pp.wp[:, WP_R], pp.wp[:, WP_J]
    omega = (1.0 - lam) * v / radius
    t_b = radius * aux[:, AUX_FX] + inertia * (1.0 - lam) * d / radius
    t_visc = pp.bp[:, BP_CVISC] * omega
    return {
        "t_b": t_b,
        "t_visc": t_visc,
        "t_field": t_b - t_visc,
        "omega": omega,
        "fz": aux[:, AUX_FZ].copy(),
        "mu": aux[:, AUX_MU].copy(),
        "lifted": aux[:, AUX_LIFT] > 0.5,
        "d": np.full(n, d),
    }


def _static_actuator(pp: PlantParams, w: int, t_field: float) -> tuple[float, float, float]:
    """``(current [A], MR state, dT_H/di [N m/A])`` holding the field torque ``t_field``.

    With the flux linkage as state (bridge / unipolar drivers) the state is solved on the
    compiled core's own torque table ``T_H(psi)``, so the equilibrium is exact there; the
    current is ``i_s(psi)`` and the gain ``(dT_H/dpsi) / (di_s/dpsi)`` from the same tables.
    Otherwise the current is solved on ``T_H(i)`` and the gain is that table's slope.
    """
    bp = pp.bp
    if bp[w, BP_TYPE] != HYDRAULIC and bp[w, BP_DRIVE] != DRIVE_IDEAL:
        psi_max = float(bp[w, BP_PSI_OF_I + int(bp[w, BP_NTAB]) - 1])
        psi = brentq(
            lambda a: field_torque_kernel(bp, w, a) - t_field, 0.0, psi_max,
            xtol=1e-13 * psi_max, rtol=1e-15,
        )  # fmt: skip
        g_i = state_to_current_slope(bp, w, psi)
        g_t = segment_slope(
            np.asarray(bp[w, BP_T_OF_PSI : BP_T_OF_PSI + int(bp[w, BP_NTAB])]), bp[w, BP_DPSI], psi
        )
        return float(field_current_kernel(bp, w, psi)), float(psi), float(g_t / g_i)
    current = brentq(
        lambda i: mr_field_torque_kernel(bp, w, i) - t_field, 0.0, bp[w, BP_IMAX],
        xtol=1e-13, rtol=1e-15,
    )  # fmt: skip
    return float(current), float(current), _field_torque_slope(pp, w, float(current))


def _field_torque_slope(pp: PlantParams, w: int, current: float) -> float:
    """``dT_H/di`` of the MR field torque [N m/A] (slope of the packed torque table)."""
    return field_torque_slope(pp.bp, w, current)


def _time_constant(
    pp: PlantParams, w: int, current: float | None = None, state: float | None = None
) -> float:
    """Actuator lag [s] at coil current ``current`` [A] (default ``I_max / 2``) or at the
    actuator state ``state``: the coil's small-signal lag on its driver
    (:func:`mrabs_ctrl.coil_drive.actuator_lag`) or the hydraulic lag."""
    i = 0.5 * pp.bp[w, BP_IMAX] if current is None else current
    return actuator_lag(pp.bp, w, i, state)


def _intervals_text(pp: PlantParams, w: int, v: float, other_slip: float | None) -> str:
    found = _feasible_slips_pp(pp, w, v, other_slip)
    if not found:
        return "no slip in (0, 1) can be held at this speed"
    parts = [f"{a:.3g}–{b:.3g}" for a, b in found]
    return "slips this brake can hold here: about " + ", ".join(parts)


def _feasible_slips_pp(
    pp: PlantParams, w: int, v: float, other_slip: float | None = None
) -> list[tuple[float, float]]:
    """Intervals of slip (grid resolution) that wheel ``w`` can hold: packed-plant version."""
    grid = _FEASIBLE_GRID
    t_max = _max_field_torque(pp, w)
    ok = np.empty(grid.size, dtype=bool)
    for k, lam in enumerate(grid):
        req = _required(pp, v, _slips_of(pp, w, lam, other_slip))
        others = [j for j in range(pp.n_wheels) if j != w]
        ok[k] = 0.0 < req["t_field"][w] < t_max and all(
            0.0 < req["t_field"][j] < _max_field_torque(pp, j) for j in others
        )
    out: list[tuple[float, float]] = []
    k = 0
    while k < grid.size:
        if ok[k]:
            j = k
            while j + 1 < grid.size and ok[j + 1]:
                j += 1
            out.append((float(grid[k]), float(grid[j])))
            k = j + 1
        else:
            k += 1
    return out


def feasible_slips(
    design: Design,
    wheel: str | None = None,
    *,
    speed: float,
    road: str | Road | None = None,
    brake: str | None = None,
    resistances: bool = True,
    other_slip: float | None = None,
) -> list[tuple[float, float]]:
    """Slip intervals the brake can hold at ``speed`` (``0 < T_H(i0)`` at ``i0 <= I_max``).

    Parameters
    ----------
    design : Design
        Vehicle and brakes.
    wheel : str, optional
        Wheel name (default: the first).
    speed : float
        Frozen speed [m/s].
    road, brake, resistances, other_slip
        As for :func:`linearize`.

    Returns
    -------
    list of (float, float)
        ``(low, high)`` slip intervals [-] on :data:`_FEASIBLE_GRID` (both wheels of a
        motorcycle must be holdable).
    """
    pp = _plant_params(design, road, brake, resistances)
    _check_speed(speed)
    other_slip = _check_other_slip(other_slip)
    return _feasible_slips_pp(pp, _wheel_index(design, wheel), float(speed), other_slip)


def _operating_points(
    pp: PlantParams, v: float, lam: np.ndarray, w_main: int, other_slip: float | None
) -> tuple[OperatingPoint, ...]:
    req = _required(pp, v, lam)
    if not np.all(np.isfinite(req["t_b"])):
        raise OperatingPointError(
            f"the plant is not finite at speed {v:g} m/s and slips {lam.tolist()}"
        )
    ops = []
    for w in range(pp.n_wheels):
        name = pp.wheel_names[w]
        t_field, t_max = float(req["t_field"][w]), _max_field_torque(pp, w)
        where = f"{name} slip {lam[w]:g} at {v:g} m/s on {pp.road.name}"
        if t_field <= 0.0:
            raise InfeasibleOperatingPointError(
                f"{where} needs a brake torque {req['t_b'][w]:.4g} N m, below the off-state "
                f"viscous drag {req['t_visc'][w]:.4g} N m: the slip is too small; "
                + _intervals_text(pp, w_main, v, other_slip)
            )
        if t_field >= t_max:
            raise InfeasibleOperatingPointError(
                f"{where} needs a field torque {t_field:.4g} N m, at or above the brake's "
                f"maximum {t_max:.4g} N m (I_max = {pp.bp[w, BP_IMAX]:g} A"
                + (f", p_max = {pp.bp[w, BP_PMAX]:g} Pa" if pp.bp[w, BP_TYPE] == HYDRAULIC else "")
                + "); "
                + _intervals_text(pp, w_main, v, other_slip)
            )
        current, state, gain = _static_actuator(pp, w, t_field)
        bp = pp.bp
        hyd = bp[w, BP_TYPE] == HYDRAULIC
        ops.append(
            OperatingPoint(
                speed=v,
                slip=float(lam[w]),
                brake_torque=float(req["t_b"][w]),
                field_torque=t_field,
                viscous_torque=float(req["t_visc"][w]),
                current=float(current),
                actuator_state=float(t_field / bp[w, BP_KP] if hyd else state),
                wheel_load=float(req["fz"][w]),
                mu=float(req["mu"][w]),
                mu_slope=float(pp.road.mu_slope(lam[w], v)),
                brake_gain=gain,
                omega=float(req["omega"][w]),
                deceleration=float(req["d"][w]),
                rear_lifted=bool(req["lifted"][w]),
            )
        )
    # self-check: the slips are stationary at the operating currents
    act = np.array([op.actuator_state for op in ops])
    u = np.array([op.current for op in ops])
    dlam, dact, _, _, _ = _evaluate(pp, v, lam, act, u)
    if not (
        np.all(np.abs(dlam) <= 1e-8 * (1.0 + np.abs(req["t_b"]) / v))
        and np.all(np.abs(dact / _actuator_scale(pp)) <= 1e-6)
    ):  # the design's bounds (design/check.py) keep the torque curve invertible
        worst = int(np.argmax(np.abs(dlam)))
        raise OperatingPointError(
            f"no equilibrium at {v:g} m/s and slips {lam.tolist()} on {pp.road.name}: the "
            f"current that should hold it leaves dlam/dt = {dlam[worst]:.3g} 1/s on wheel "
            f"{pp.wheel_names[worst]} (the brake's torque curve is too steep or too flat to "
            "invert there); choose another slip or speed, or a smoother brake (lower "
            "alpha * turns)"
        )
    return tuple(ops)
