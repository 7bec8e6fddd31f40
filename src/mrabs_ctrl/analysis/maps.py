"""Operating-point maps: the slip pole over speed and slip, the plant's gain against speed.

They sweep :mod:`mrabs_ctrl.linear` over an operating-point grid.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import brentq

from ..design.params import Design
from ..errors import InfeasibleOperatingPointError, InputError
from ..linear.build import linearize
from ..linear.checks import _check_other_slip, _check_slip, _check_speed, _wheel_index
from ..linear.frozen import _plant_params
from ..linear.operating_point import _max_field_torque, _required, _slips_of, _static_actuator
from ..linear.pole import _slip_pole_pp
from ..tyre import Road


@dataclass(frozen=True, eq=False)
class PoleMap:
    """Slip pole over an operating-point grid.

    Attributes
    ----------
    design, wheel, road : str
        Names.
    speeds : ndarray, shape (n_speed,)
        Frozen speeds [m/s].
    slips : ndarray, shape (n_slip,)
        Equilibrium slips [-].
    slip_pole : ndarray, shape (n_speed, n_slip)
        ``a`` [1/s].
    stable : ndarray of bool, shape (n_speed, n_slip)
        ``a < 0``.
    feasible : ndarray of bool, shape (n_speed, n_slip)
        The brake can hold the slip: viscous drag ``< T_b0`` and ``T_H(I_max) > T_H0``.
    current : ndarray, shape (n_speed, n_slip)
        Operating current [A] (NaN where not feasible).
    rear_lifted : ndarray of bool, shape (n_speed, n_slip)
        The motorcycle's rear wheel is lifted there (the pole jumps where this changes).
    peak_slip : float
        Friction peak ``lam*`` (``mu' = 0``) [-].
    boundary_slip : ndarray, shape (n_speed,)
        Slip where ``a`` crosses zero at each speed [-] (NaN: no crossing in the grid). It
        lies slightly below ``lam*``: the ``+mu Fz/(m v)`` term of
        docs/model.md#linearised-wheel-slip-dynamics makes ``a = 0`` at
        ``mu' = mu / (m R^2/J + 1 - lam)``; viscous drag (``-c/J``) moves it back up.
    """

    design: str
    wheel: str
    road: str
    speeds: np.ndarray
    slips: np.ndarray
    slip_pole: np.ndarray
    stable: np.ndarray
    feasible: np.ndarray
    current: np.ndarray
    rear_lifted: np.ndarray
    peak_slip: float
    boundary_slip: np.ndarray


def _grid(values: Sequence[float] | np.ndarray, what: str) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64).ravel()
    if arr.size == 0:
        raise InputError(f"{what}: give at least one value")
    if np.any(np.diff(arr) <= 0):
        raise InputError(f"{what} must increase strictly, got {arr.tolist()}")
    return arr


def pole_map(
    design: Design,
    wheel: str | None = None,
    *,
    road: str | Road | None = None,
    speeds: Sequence[float] | np.ndarray,
    slips: Sequence[float] | np.ndarray,
    brake: str | None = None,
    resistances: bool = True,
    other_slip: float | None = None,
) -> PoleMap:
    """Slip pole ``a(v, lam)`` and its stable/unstable boundary over a grid.

    Parameters
    ----------
    design : Design
        Vehicle and brakes.
    wheel : str, optional
        Wheel name (default: the first).
    road : str or Road, optional
        Friction curve (default: the design's).
    speeds : array_like, shape (n_speed,)
        Speeds [m/s], increasing, each > 0.1.
    slips : array_like, shape (n_slip,)
        Slips in (0, 1), increasing.
    brake, resistances, other_slip
        As for :func:`mrabs_ctrl.linear.linearize`.

    Returns
    -------
    PoleMap
    """
    w = _wheel_index(design, wheel)
    pp = _plant_params(design, road, brake, resistances)
    v_grid = _grid(speeds, "speeds")
    lam_grid = _grid(slips, "slips")
    for v in v_grid:
        _check_speed(float(v))
    for lam in lam_grid:
        _check_slip(float(lam))
    other_slip = _check_other_slip(other_slip)
    n_v, n_l = v_grid.size, lam_grid.size
    pole = np.empty((n_v, n_l))
    feasible = np.zeros((n_v, n_l), dtype=bool)
    current = np.full((n_v, n_l), np.nan)
    lifted = np.zeros((n_v, n_l), dtype=bool)
    t_max = [_max_field_torque(pp, k) for k in range(pp.n_wheels)]
    for i, v in enumerate(v_grid):
        for j, lam in enumerate(lam_grid):
            lams = _slips_of(pp, w, float(lam), other_slip)
            pole[i, j] = _slip_pole_pp(pp, w, float(v), lams)
            req = _required(pp, float(v), lams)
            t_field = req["t_field"]
            lifted[i, j] = bool(req["lifted"][w])
            feasible[i, j] = all(0.0 < t_field[k] < t_max[k] for k in range(pp.n_wheels))
            if feasible[i, j]:  # the operating point's own solve (linearize's current)
                current[i, j] = _static_actuator(pp, w, float(t_field[w]))[0]
    boundary = np.full(n_v, np.nan)
    for i, v in enumerate(v_grid):
        change = np.nonzero(np.diff(np.sign(pole[i])) > 0)[0]
        if change.size:
            k = int(change[0])
            boundary[i] = brentq(
                lambda x, v=float(v): _slip_pole_pp(pp, w, v, _slips_of(pp, w, x, other_slip)),
                lam_grid[k],
                lam_grid[k + 1],
                xtol=1e-12,
            )
    stable = pole < 0.0
    for arr in (v_grid, lam_grid, pole, stable, feasible, current, lifted, boundary):
        arr.setflags(write=False)
    return PoleMap(
        design=design.name,
        wheel=pp.wheel_names[w],
        road=pp.road.name,
        speeds=v_grid,
        slips=lam_grid,
        slip_pole=pole,
        stable=stable,
        feasible=feasible,
        current=current,
        rear_lifted=lifted,
        peak_slip=float(pp.road.peak_slip),
        boundary_slip=boundary,
    )


@dataclass(frozen=True, eq=False)
class SpeedSweep:
    """Static gain and bandwidth of ``i_cmd -> slip`` against speed at one slip.

    Attributes
    ----------
    design, wheel, road : str
        Names.
    slip : float
        Equilibrium slip [-].
    speeds : ndarray, shape (n,)
        Speeds [m/s].
    dc_gain : ndarray, shape (n,)
        ``control.dcgain`` [1/A] (negative past the peak: unstable pole).
    bandwidth : ndarray, shape (n,)
        ``control.bandwidth`` (-3 dB below the DC gain) [rad/s].
    slip_pole : ndarray, shape (n,)
        ``a`` [1/s].
    current : ndarray, shape (n,)
        Operating current [A].
    feasible : ndarray of bool, shape (n,)
        The operating point exists (else the other entries are NaN).
    """

    design: str
    wheel: str
    road: str
    slip: float
    speeds: np.ndarray
    dc_gain: np.ndarray
    bandwidth: np.ndarray
    slip_pole: np.ndarray
    current: np.ndarray
    feasible: np.ndarray


def dc_gain_vs_speed(
    design: Design,
    wheel: str | None = None,
    *,
    slip: float,
    speeds: Sequence[float] | np.ndarray,
    road: str | Road | None = None,
    brake: str | None = None,
    resistances: bool = True,
    other_slip: float | None = None,
) -> SpeedSweep:
    """DC gain and bandwidth of the linear slip plant against speed (python-control).

    Parameters
    ----------
    design : Design
        Vehicle and brakes.
    wheel : str, optional
        Wheel name (default: the first).
    slip : float
        Equilibrium slip [-].
    speeds : array_like, shape (n,)
        Speeds [m/s], increasing.
    road, brake, resistances, other_slip
        As for :func:`mrabs_ctrl.linear.linearize`.

    Returns
    -------
    SpeedSweep
        Points the brake cannot hold are NaN with ``feasible`` False.
    """
    v_grid = _grid(speeds, "speeds")
    out = np.full((4, v_grid.size), np.nan)
    ok = np.zeros(v_grid.size, dtype=bool)
    names = ("", "", "")
    for k, v in enumerate(v_grid):
        try:
            m = linearize(
                design,
                wheel,
                speed=float(v),
                slip=slip,
                road=road,
                brake=brake,
                resistances=resistances,
                other_slip=other_slip,
            )
        except InfeasibleOperatingPointError:
            continue
        ok[k] = True
        names = (m.design, m.wheel, m.road)
        tf = m.tf
        out[:, k] = (
            float(np.real(control.dcgain(tf))),
            float(control.bandwidth(tf)),
            m.slip_pole,
            m.operating_point.current,
        )
    if not ok.any():
        w = design.vehicle.wheel_names[_wheel_index(design, wheel)]
        names = (design.name, w, str(road if road is not None else design.default_road))
    for arr in (v_grid, out, ok):
        arr.setflags(write=False)
    return SpeedSweep(
        design=names[0],
        wheel=names[1],
        road=names[2],
        slip=float(slip),
        speeds=v_grid,
        dc_gain=out[0],
        bandwidth=out[1],
        slip_pole=out[2],
        current=out[3],
        feasible=ok,
    )
