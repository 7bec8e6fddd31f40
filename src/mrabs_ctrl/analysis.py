"""Analysis of the linearised slip models: operating-point maps and loop analysis.

Operating-point maps (:func:`pole_map`, :func:`dc_gain_vs_speed`) sweep
:mod:`mrabs_ctrl.linear` over speed and slip. The loop helpers wrap python-control's own
functions (``frequency_response``, ``stability_margins``, ``step_response``,
``pole_zero_map``, ``nyquist_response``) and return frozen results that
:mod:`mrabs_ctrl.plots.linear` draws. Sign convention: negative feedback of the slip,
``e = lam_ref - lam``, ``i_cmd = C(s) e``, loop ``L = C P`` with ``P = i_cmd -> slip``.

>>> import control
>>> from mrabs_ctrl import load_design
>>> from mrabs_ctrl.linear import linearize
>>> from mrabs_ctrl.analysis import loop, margins
>>> model = linearize(load_design("quarter_car"), speed=20.0, slip=0.08)
>>> m = margins(loop(model, control.tf([20.0, 400.0], [1.0, 0.0])))  # PI
>>> bool(m.closed_loop_stable)
True
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
from scipy.optimize import brentq

from .brake import BP_IMAX, mr_field_torque_kernel
from .design.params import Design
from .linear import (
    InfeasibleOperatingPointError,
    LinearSlipModel,
    _check_other_slip,
    _check_slip,
    _check_speed,
    _max_field_torque,
    _plant_params,
    _required,
    _slip_pole_pp,
    _slips_of,
    _wheel_index,
    linearize,
)
from .tyre import Road

__all__ = [
    "BodeData",
    "Margins",
    "NyquistData",
    "PoleMap",
    "PolesZeros",
    "SpeedSweep",
    "StepData",
    "bode",
    "closed_loop",
    "dc_gain_vs_speed",
    "loop",
    "margins",
    "nyquist",
    "pole_map",
    "poles_zeros",
    "step",
]

LTI = control.StateSpace | control.TransferFunction


# ------------------------------------------------------------------------------ maps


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
        lies slightly below ``lam*``: SPEC §5's ``+mu Fz/(m v)`` term makes ``a = 0`` at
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
        raise ValueError(f"{what}: give at least one value")
    if np.any(np.diff(arr) <= 0):
        raise ValueError(f"{what} must increase strictly, got {arr.tolist()}")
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
            if feasible[i, j]:
                current[i, j] = brentq(
                    lambda x, t=t_field[w]: mr_field_torque_kernel(pp.bp, w, x) - t,
                    0.0,
                    pp.bp[w, BP_IMAX],
                    xtol=1e-12,
                )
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


# ------------------------------------------------------------------------------ loops


def _siso(sys: LinearSlipModel | LTI, output: int = 0, input: int = 0) -> LTI:
    """The SISO channel to analyse: a model's ``i_cmd -> slip`` or ``sys[output, input]``."""
    if isinstance(sys, LinearSlipModel):
        sys = sys.plant
    if not isinstance(sys, (control.StateSpace, control.TransferFunction)):
        raise TypeError(f"need a LinearSlipModel or an LTI system, got {type(sys).__name__}")
    if sys.issiso():
        return sys
    if not (0 <= output < sys.noutputs and 0 <= input < sys.ninputs):
        raise ValueError(
            f"output {output} / input {input} out of range: the system has "
            f"{sys.noutputs} outputs, {sys.ninputs} inputs"
        )
    return sys[output, input]


def loop(plant: LinearSlipModel | LTI, controller: LTI | float) -> LTI:
    """Open loop ``L = C P`` (``P``: the model's ``i_cmd -> slip``).

    Parameters
    ----------
    plant : LinearSlipModel or LTI
        Plant (a MIMO system: its first input and output).
    controller : LTI or float
        ``C(s)`` from slip error [-] to current command [A].

    Returns
    -------
    control.TransferFunction or control.StateSpace
    """
    p = _siso(plant)
    if isinstance(p, control.StateSpace):
        p = control.tf(p)
    L = controller * p
    L.name = f"L_{p.name}"
    return L


def closed_loop(plant: LinearSlipModel | LTI, controller: LTI | float) -> LTI:
    """Reference-to-slip closed loop ``T = L / (1 + L)``."""
    return control.feedback(loop(plant, controller), 1)


@dataclass(frozen=True)
class Margins:
    """Classical stability margins of a loop (``control.stability_margins``).

    Attributes
    ----------
    gm : float
        Gain margin, absolute [-] (inf: the phase never crosses -180°).
    gm_db : float
        Gain margin [dB].
    pm : float
        Phase margin [deg] (inf: the gain never crosses 1).
    sm : float
        Stability margin, the smallest distance of ``L(jw)`` to -1 [-].
    wcg : float
        Phase-crossover frequency, where ``gm`` is measured [rad/s] (MATLAB's ``Wcg``;
        python-control's ``wpc``). NaN when there is none.
    wcp : float
        Gain-crossover frequency, where ``pm`` is measured [rad/s] (MATLAB's ``Wcp``;
        python-control's ``wgc``).
    wms : float
        Frequency of ``sm`` [rad/s].
    open_loop_unstable : int
        Open-loop poles in the right half plane (past the friction peak: 1). With any, the
        classical margins alone do not decide stability: see ``closed_loop_stable``.
    closed_loop_stable : bool
        All poles of ``L / (1 + L)`` in the open left half plane.
    """

    gm: float
    gm_db: float
    pm: float
    sm: float
    wcg: float
    wcp: float
    wms: float
    open_loop_unstable: int
    closed_loop_stable: bool


def margins(loop_sys: LinearSlipModel | LTI) -> Margins:
    """Gain, phase and stability margins of an open loop (``control.stability_margins``).

    Parameters
    ----------
    loop_sys : LinearSlipModel or LTI
        Open loop ``L`` (a model: its ``i_cmd -> slip`` with ``C = 1``).

    Returns
    -------
    Margins
    """
    L = _siso(loop_sys)
    gm, pm, sm, wpc, wgc, wms = (float(x) for x in control.stability_margins(L))
    cl = control.feedback(L, 1).poles()
    return Margins(
        gm=gm,
        gm_db=20.0 * math.log10(gm) if gm > 0 and math.isfinite(gm) else math.inf,
        pm=pm,
        sm=sm,
        wcg=wpc,
        wcp=wgc,
        wms=wms,
        open_loop_unstable=int(np.sum(np.real(L.poles()) > 0.0)),
        closed_loop_stable=bool(np.all(np.real(cl) < 0.0)),
    )


@dataclass(frozen=True, eq=False)
class BodeData:
    """Frequency response of one channel (``control.frequency_response``).

    Attributes
    ----------
    omega : ndarray, shape (n,)
        Frequencies [rad/s].
    magnitude : ndarray, shape (n,)
        ``|G(jw)|`` [output unit / input unit].
    magnitude_db : ndarray, shape (n,)
        ``20 log10 |G|`` [dB].
    phase_deg : ndarray, shape (n,)
        Unwrapped phase [deg].
    name, input, output : str
        System and signal names.
    response : control.FrequencyResponseData
        python-control's result (for ``control.bode_plot``).
    """

    omega: np.ndarray
    magnitude: np.ndarray
    magnitude_db: np.ndarray
    phase_deg: np.ndarray
    name: str
    input: str
    output: str
    response: Any


def bode(
    sys: LinearSlipModel | LTI,
    omega: np.ndarray | None = None,
    *,
    output: int = 0,
    input: int = 0,
) -> BodeData:
    """Bode data of a SISO channel.

    Parameters
    ----------
    sys : LinearSlipModel or LTI
        System (a model: ``i_cmd -> slip``; MIMO: ``sys[output, input]``).
    omega : ndarray, optional
        Frequencies [rad/s] (default: python-control's range around the poles and zeros).
    output, input : int
        Channel of a MIMO system.

    Returns
    -------
    BodeData
    """
    g = _siso(sys, output, input)
    r = control.frequency_response(
        g, None if omega is None else np.atleast_1d(np.asarray(omega, dtype=float))
    )
    w = np.asarray(r.omega, dtype=float)
    mag = np.abs(np.asarray(r.complex).reshape(-1))
    ph = np.degrees(np.unwrap(np.angle(np.asarray(r.complex).reshape(-1))))
    with np.errstate(divide="ignore"):
        db = 20.0 * np.log10(mag)
    return BodeData(w, mag, db, ph, g.name, g.input_labels[0], g.output_labels[0], r)


@dataclass(frozen=True, eq=False)
class StepData:
    """Step response of one channel (``control.step_response`` + ``control.step_info``).

    Attributes
    ----------
    time : ndarray, shape (n,)
        [s].
    output : ndarray, shape (n,)
        Output deviation for a step of ``amplitude`` [output unit].
    amplitude : float
        Input step [input unit].
    info : dict
        ``control.step_info`` (rise time [s], settling time [s], overshoot [%], peak, ...);
        meaningless for an unstable system.
    stable : bool
        All poles in the open left half plane.
    name, input, output_name : str
        System and signal names.
    """

    time: np.ndarray
    output: np.ndarray
    amplitude: float
    info: dict
    stable: bool
    name: str
    input: str
    output_name: str


def step(
    sys: LinearSlipModel | LTI,
    T: float | np.ndarray | None = None,
    *,
    amplitude: float = 1.0,
    output: int = 0,
    input: int = 0,
) -> StepData:
    """Step response of a SISO channel.

    Parameters
    ----------
    sys : LinearSlipModel or LTI
        System (a model: ``i_cmd -> slip``).
    T : float or ndarray, optional
        Final time [s] or time vector (default: python-control's choice).
    amplitude : float
        Step size [input unit] (the response is linear in it).
    output, input : int
        Channel of a MIMO system.

    Returns
    -------
    StepData
    """
    g = _siso(sys, output, input)
    r = control.step_response(g, T)
    t = np.asarray(r.time, dtype=float)
    y = amplitude * np.asarray(r.outputs, dtype=float).reshape(-1)
    stable = bool(np.all(np.real(g.poles()) < 0.0))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        info = dict(control.step_info(y, t)) if stable else {}
    return StepData(
        t, y, float(amplitude), info, stable, g.name, g.input_labels[0], g.output_labels[0]
    )


@dataclass(frozen=True, eq=False)
class PolesZeros:
    """Poles and zeros (``control.pole_zero_map``).

    Attributes
    ----------
    poles, zeros : ndarray of complex
        [1/s].
    stable : bool
        All poles in the open left half plane.
    name : str
        System name.
    """

    poles: np.ndarray
    zeros: np.ndarray
    stable: bool
    name: str


def poles_zeros(sys: LinearSlipModel | LTI) -> PolesZeros:
    """Poles and zeros of a system (a model: of its ``i_cmd -> slip`` channel)."""
    g = _siso(sys)
    pz = control.pole_zero_map(g)
    poles = np.asarray(pz.poles, dtype=complex)
    return PolesZeros(
        poles, np.asarray(pz.zeros, dtype=complex), bool(np.all(poles.real < 0.0)), g.name
    )


@dataclass(frozen=True, eq=False)
class NyquistData:
    """Nyquist analysis of an open loop (``control.nyquist_response``).

    Attributes
    ----------
    encirclements : int
        Clockwise encirclements ``N`` of -1.
    open_loop_unstable : int
        Right-half-plane open-loop poles ``P``.
    closed_loop_unstable : int
        ``Z = N + P``: right-half-plane closed-loop poles (Nyquist criterion).
    response : control.NyquistResponseData
        python-control's result (for ``control.nyquist_plot``).
    name : str
        System name.
    """

    encirclements: int
    open_loop_unstable: int
    closed_loop_unstable: int
    response: Any
    name: str


def nyquist(loop_sys: LinearSlipModel | LTI, omega: np.ndarray | None = None) -> NyquistData:
    """Nyquist criterion of an open loop ``L`` (``control.nyquist_response``)."""
    L = _siso(loop_sys)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = control.nyquist_response(L, omega)
    p = int(np.sum(np.real(L.poles()) > 0.0))
    return NyquistData(int(r.count), p, int(r.count) + p, r, L.name)
