"""Linearised wheel-slip models as python-control systems (SPEC §5).

Speed is frozen: ``v`` is a slowly varying parameter (Savaresi & Tanelli, *Active Braking
Control Systems Design for Vehicles*, 2010), and the state of wheel ``w`` is its slip
``lam = 1 - omega R / v`` and its actuator state (coil current ``i`` [A], or line pressure
``p`` [Pa] for the hydraulic brake). Both come from the one plant right-hand side
:func:`mrabs_ctrl.vehicle.core.plant_rhs`, evaluated at ``omega = (1 - lam) v / R``::

    dlam/dt = -(R / v) domega/dt + (1 - lam) (dv/dt) / v

For a single corner (quarter car) this is, with ``T_b = T_H(i) + c omega`` and body
deceleration ``d = (mu Fz + F_ext) / m`` (``F_ext``: rolling, aero and grade resistance)::

    dlam/dt = -(Fz / v) (R^2/J + (1-lam)/m) mu(lam) + (R / (J v)) T_H(i)
              + c (1 - lam) / J - (1 - lam) F_ext / (m v)

and its Jacobian about ``(lam0, i0)`` at ``v0`` (:func:`slip_dynamics_coefficients`)::

    a = -(Fz/v0) (R^2/J + (1-lam0)/m) mu'(lam0) + d0/v0 - c/J,       b = R / (J v0)

With ``d0 = mu(lam0) Fz / m`` (no resistances) and ``c = 0`` this is exactly SPEC §5's
``a = -(Fz/v0)((R^2/J + (1-lam0)/m) mu' - mu/m)``. The viscous (off-state) torque
``c omega = c (1-lam) v / R`` falls as the slip grows, so it adds ``-c/J`` to the pole
(stabilising, speed independent); the resistances add ``F_ext/(m v0)`` (they are included,
not excluded: ``F_ext`` depends on ``v`` only, which is frozen).

In series: the brake gain ``k = dT_b/di`` at the operating current and the actuator lag
``1/(tau s + 1)``, with the ``tau`` the nonlinear plant itself has
(:func:`mrabs_ctrl.brake.actuator_rate`): ``L/R_c`` for a current-commanded coil,
``L/(R_c + K)`` for a voltage-driven coil with inner current-loop gain ``K`` (unsaturated),
the pressure lag for the hydraulic brake. An optional input delay is a Padé approximation
(:func:`control.pade`). The linear model is in deviation variables about the operating point.

The quarter car uses the analytic Jacobian; the motorcycle (and ``method="numerical"``) uses
:func:`control.linearize` on :func:`frozen_speed_plant`, which includes the load-transfer
coupling. Its single-wheel channel holds the *other* wheel's slip at its own operating point
(``other_slip``, by default the same slip as the chosen wheel: ABS regulates both wheels to
similar targets, and it gives the deceleration, load transfer and rear-lift state of a real
ABS stop); :func:`linearize_mimo` gives both wheels.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import control
import numpy as np
from scipy.optimize import brentq

from .brake import (
    BP_BETA,
    BP_CVISC,
    BP_DRIVE,
    BP_HLAG,
    BP_HPERA,
    BP_IMAX,
    BP_K,
    BP_KH,
    BP_KLOOP,
    BP_KP,
    BP_L,
    BP_LAW,
    BP_PMAX,
    BP_RC,
    BP_TAUMAX,
    BP_TYPE,
    HYDRAULIC,
    mr_field_torque_kernel,
    pressure_command,
)
from .design.params import Design
from .tyre import Road
from .vehicle.core import (
    AUX_FX,
    AUX_FZ,
    AUX_LIFT,
    AUX_MU,
    N_AUX_PER_WHEEL,
    VP_M,
    WP_J,
    WP_R,
    plant_rhs,
    state_size,
)
from .vehicle.plant import DEFAULT_V_EPS, PlantParams, pack_plant

__all__ = [
    "InfeasibleOperatingPointError",
    "LinearSlipModel",
    "MimoSlipModel",
    "OperatingPoint",
    "OperatingPointError",
    "feasible_slips",
    "frozen_speed_plant",
    "linearize",
    "linearize_mimo",
    "slip_dynamics_coefficients",
    "slip_pole",
]

FD_STEP = 1e-6
"""Step of the central differences (two ``control.linearize`` calls, ``eps = +-FD_STEP``) in
the scaled states (slip [-], current [A], brake torque [N m] for the hydraulic pressure)."""
_FEASIBLE_GRID = np.unique(
    np.concatenate((np.geomspace(1e-4, 0.05, 60), np.linspace(0.05, 0.999, 381)))
)
"""Slip grid of the feasibility scan [-]: geometric below 0.05 (the viscous-drag limit is
small), spacing 0.0025 above."""


class OperatingPointError(ValueError):
    """The requested operating point does not exist (the message says why and what can)."""


class InfeasibleOperatingPointError(OperatingPointError):
    """A valid slip and speed that the brake cannot hold: it needs less torque than the
    off-state viscous drag, or more than the field torque at ``I_max`` (or ``p_max``)."""


@dataclass(frozen=True)
class OperatingPoint:
    """Equilibrium of one wheel at frozen speed: the slip held constant.

    Attributes
    ----------
    speed : float
        Body speed ``v0`` [m/s].
    slip : float
        Equilibrium slip ``lam0`` [-].
    brake_torque : float
        Total brake torque holding ``lam0``, ``T_b0 = R Fx + J (1 - lam0) d0 / R`` [N m]
        (field plus viscous part).
    field_torque : float
        Field (yield) part ``T_H(i0) = T_b0 - c omega0`` [N m].
    viscous_torque : float
        Viscous part ``c omega0`` [N m].
    current : float
        Coil current ``i0`` [A] giving ``T_H(i0)`` on the static torque–current curve (for
        the hydraulic brake: the current command whose pressure gives ``T_b0``).
    actuator_state : float
        Actuator state at equilibrium: ``i0`` [A] (MR) or line pressure ``p0`` [Pa].
    wheel_load : float
        Normal load ``Fz`` [N] (motorcycle: with load transfer).
    mu : float
        Friction coefficient ``mu(lam0)`` [-].
    mu_slope : float
        ``d mu / d lam`` at ``lam0`` [-].
    brake_gain : float
        ``dT_b / di`` at ``i0`` [N m/A].
    omega : float
        Wheel speed ``(1 - lam0) v0 / R`` [rad/s].
    deceleration : float
        Body deceleration ``d0 = -dv/dt`` [m/s^2].
    rear_lifted : bool
        The motorcycle's rear wheel is lifted at this point (``Fzr = 0``).
    """

    speed: float
    slip: float
    brake_torque: float
    field_torque: float
    viscous_torque: float
    current: float
    actuator_state: float
    wheel_load: float
    mu: float
    mu_slope: float
    brake_gain: float
    omega: float
    deceleration: float
    rear_lifted: bool


@dataclass(frozen=True, eq=False)
class LinearSlipModel:
    """Linearised slip dynamics of one wheel (deviation variables about the operating point).

    Attributes
    ----------
    design, wheel, road, brake : str
        Design name, wheel name, road name and active brake (``"mr"``/``"hydraulic"``).
    speed : float
        Frozen body speed [m/s].
    slip : float
        Equilibrium slip [-].
    operating_point : OperatingPoint
        The equilibrium.
    plant : control.StateSpace
        Input ``i_cmd`` [A]; states ``slip`` [-], ``i`` [A] (or ``p`` [Pa]) and
        ``delay_1..N`` (Padé); outputs ``slip`` [-] and ``wheel_decel`` ``-R domega/dt``
        [m/s^2].
    slip_pole : float
        ``a`` of SPEC §5 [1/s]: negative (stable) below the friction peak.
    slip_gain : float
        ``b = dlam_dot/dT_b = R / (J v0)`` [1/(N m s)] (numerical: from the Jacobian).
    time_constant : float
        Actuator lag ``tau`` [s].
    delay : float
        Input delay [s] approximated by the Padé states.
    delay_order : int
        Padé order (0: no delay states).
    method : str
        ``"analytic"`` or ``"numerical"`` (``control.linearize``).
    """

    design: str
    wheel: str
    road: str
    brake: str
    speed: float
    slip: float
    operating_point: OperatingPoint
    plant: control.StateSpace
    slip_pole: float
    slip_gain: float
    time_constant: float
    delay: float
    delay_order: int
    method: str
    _tf: control.TransferFunction = field(repr=False)

    @property
    def tf(self) -> control.TransferFunction:
        """Transfer function ``i_cmd -> slip`` [1/A]: the two-state slip-and-actuator part
        times the Padé factor (formed as a product, so no spurious conversion zeros)."""
        return self._tf

    @property
    def poles(self) -> np.ndarray:
        """Poles of :attr:`plant` [1/s], complex, shape (n_states,)."""
        return self.plant.poles()

    @property
    def dc_gain(self) -> float:
        """Static gain ``i_cmd -> slip`` [1/A] (``-b k / a`` without delay or lag effects)."""
        return float(np.real(control.dcgain(self._tf)))


@dataclass(frozen=True, eq=False)
class MimoSlipModel:
    """Linearised slip dynamics of all wheels (motorcycle: coupled by the load transfer).

    Attributes
    ----------
    design, road, brake : str
        Design, road and active brake names.
    wheels : tuple of str
        Wheel names, the order of the signals.
    speed : float
        Frozen body speed [m/s].
    slips : tuple of float
        Equilibrium slips per wheel [-].
    operating_points : tuple of OperatingPoint
        Per wheel.
    plant : control.StateSpace
        Inputs ``i_cmd_<w>``; states ``slip_<w>``, then ``i_<w>`` (or ``p_<w>``), then
        ``delay_<w>_1..N``; outputs ``slip_<w>``, then ``wheel_decel_<w>``.
    """

    design: str
    road: str
    brake: str
    wheels: tuple[str, ...]
    speed: float
    slips: tuple[float, ...]
    operating_points: tuple[OperatingPoint, ...]
    plant: control.StateSpace


# ------------------------------------------------------------------------------ evaluation


def _plant_params(
    design: Design, road: str | Road | None, brake: str | None, resistances: bool
) -> PlantParams:
    if not resistances:
        design = replace(
            design,
            resistances=replace(
                design.resistances, rolling_f0=0.0, rolling_fs=0.0, drag_area=0.0, grade=0.0
            ),
        )
    return pack_plant(design, road, brake=brake, v_eps=DEFAULT_V_EPS)


def _evaluate(
    pp: PlantParams, v: float, lam: np.ndarray, act: np.ndarray, u: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """``plant_rhs`` in slip coordinates at frozen speed ``v``.

    Returns ``(dlam/dt, dact/dt, wheel deceleration -R domega/dt, aux, body decel d)``.
    """
    n = pp.n_wheels
    radius = pp.wp[:, WP_R]
    x = np.zeros(state_size(n))
    x[0] = v
    x[2 : 2 + n] = (1.0 - lam) * v / radius
    x[2 + n : 2 + 2 * n] = act
    uu = np.array(
        [
            pressure_command(pp.bp, w, u[w]) if pp.bp[w, BP_TYPE] == HYDRAULIC else u[w]
            for w in range(n)
        ]
    )
    dx = np.empty_like(x)
    aux = np.empty((n, N_AUX_PER_WHEEL))
    plant_rhs(x, uu, pp.vp, pp.wp, pp.bp, pp.road.model, pp.road.params, dx, aux)
    domega = dx[2 : 2 + n]
    dlam = -radius / v * domega + (1.0 - lam) * dx[0] / v
    return dlam, dx[2 + n : 2 + 2 * n], -radius * domega, aux, -dx[0]


def _actuator_scale(pp: PlantParams) -> np.ndarray:
    """Per-wheel actuator scale: 1 [A] (MR); ``1/K_p`` (pressure as torque [N m])."""
    return np.array(
        [
            1.0 / pp.bp[w, BP_KP] if pp.bp[w, BP_TYPE] == HYDRAULIC else 1.0
            for w in range(pp.n_wheels)
        ]
    )


def _slip_nlsys(
    pp: PlantParams, speed: float, name: str, scale: np.ndarray | None = None
) -> control.NonlinearIOSystem:
    n = pp.n_wheels
    sc = np.ones(n) if scale is None else scale
    wn = pp.wheel_names
    act = "p" if pp.brake == "hydraulic" else "i"

    def updfcn(t: float, x: np.ndarray, u: np.ndarray, params: dict) -> np.ndarray:
        dlam, dact, _, _, _ = _evaluate(pp, speed, x[:n], x[n:] * sc, u)
        return np.concatenate((dlam, dact / sc))

    def outfcn(t: float, x: np.ndarray, u: np.ndarray, params: dict) -> np.ndarray:
        _, _, wdec, _, _ = _evaluate(pp, speed, x[:n], x[n:] * sc, u)
        return np.concatenate((x[:n], wdec))

    sys = control.nlsys(
        updfcn,
        outfcn,
        states=[f"slip_{w}" for w in wn] + [f"{act}_{w}" for w in wn],
        inputs=[f"i_cmd_{w}" for w in wn],
        outputs=[f"slip_{w}" for w in wn] + [f"wheel_decel_{w}" for w in wn],
        name=name,
    )
    sys.plant_params = pp  # type: ignore[attr-defined]
    return sys


def frozen_speed_plant(
    design: Design,
    *,
    speed: float,
    road: str | Road | None = None,
    brake: str | None = None,
    resistances: bool = True,
) -> control.NonlinearIOSystem:
    """The nonlinear slip dynamics at frozen speed, as a python-control ``nlsys``.

    Evaluates :func:`mrabs_ctrl.vehicle.core.plant_rhs` (no second copy of the equations):
    ``dlam/dt = -(R/v) domega/dt + (1 - lam) (dv/dt)/v`` at ``omega = (1 - lam) v / R``.

    Parameters
    ----------
    design : Design
        Vehicle and brakes.
    speed : float
        Frozen body speed ``v`` [m/s], above the slip floor ``v_eps``.
    road : str or Road, optional
        Friction curve (default: the design's).
    brake : {"mr", "hydraulic"}, optional
        Active brake (default: the design's).
    resistances : bool
        ``False`` removes rolling resistance, drag and grade.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``i_cmd_<w>`` [A]; states ``slip_<w>`` [-] then ``i_<w>`` [A] (or ``p_<w>``
        [Pa]); outputs ``slip_<w>`` [-] then ``wheel_decel_<w>`` [m/s^2]. Packed parameters
        in ``sys.plant_params``.
    """
    pp = _plant_params(design, road, brake, resistances)
    _check_speed(speed)
    return _slip_nlsys(pp, float(speed), f"{design.name}_frozen_speed")


# ------------------------------------------------------------------------------ equilibrium


def _finite(value: object, what: str, unit: str = "") -> float:
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        x = math.nan
    if not math.isfinite(x):
        raise OperatingPointError(f"{what} = {value!r}{unit} is not allowed: give a finite number")
    return x


def _check_speed(speed: float) -> None:
    speed = _finite(speed, "speed", " m/s")
    if speed <= DEFAULT_V_EPS:
        raise OperatingPointError(
            f"speed = {speed:g} m/s is not allowed: slip dynamics need a forward speed "
            f"> {DEFAULT_V_EPS:g} m/s (the slip denominator floor)"
        )


def _check_slip(slip: float, what: str = "slip") -> float:
    slip = _finite(slip, what)
    if not 0.0 < slip < 1.0:
        raise OperatingPointError(
            f"{what} = {slip:g} is not allowed: braking slip must be in (0, 1) "
            "(0 free rolling, 1 locked)"
        )
    return float(slip)


def _check_other_slip(other_slip: float | None) -> float | None:
    """The other wheel's slip: in [0, 1) (0: rolling without slip, a tiny holding torque)."""
    if other_slip is None:
        return None
    x = _finite(other_slip, "other_slip")
    if not 0.0 <= x < 1.0:
        raise OperatingPointError(f"other_slip = {x:g} is not allowed: give a slip in [0, 1)")
    return x


def _wheel_index(design: Design, wheel: str | None) -> int:
    return 0 if wheel is None else design.vehicle.wheel_index(wheel)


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


def _field_torque_slope(pp: PlantParams, w: int, current: float) -> float:
    """``dT_H/di`` of the MR field torque [N m/A] (analytic derivative of the yield law)."""
    bp = pp.bp
    hpa = bp[w, BP_HPERA]
    h = hpa * current
    if h <= 0.0:
        return 0.0
    if bp[w, BP_LAW] == 0:  # power law min(k H^beta, tau_max)
        k, beta = bp[w, BP_K], bp[w, BP_BETA]
        if k * h**beta >= bp[w, BP_TAUMAX]:
            return 0.0
        return float(bp[w, BP_KH] * k * beta * h ** (beta - 1.0) * hpa)
    th = math.tanh(bp[w, BP_BETA] * h)  # Carlson: K_sat tanh(c H)
    return float(bp[w, BP_KH] * bp[w, BP_K] * bp[w, BP_BETA] * hpa * (1.0 - th * th))


def _time_constant(pp: PlantParams, w: int) -> float:
    """Actuator lag [s]: ``L/R_c`` (current drive), ``L/(R_c + K)`` (voltage), hydraulic lag."""
    bp = pp.bp
    if bp[w, BP_TYPE] == HYDRAULIC:
        return float(bp[w, BP_HLAG])
    if bp[w, BP_DRIVE] == 0:
        return float(bp[w, BP_L] / bp[w, BP_RC])
    return float(bp[w, BP_L] / (bp[w, BP_RC] + bp[w, BP_KLOOP]))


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
        current = brentq(
            lambda i, bp=pp.bp, w=w, t=t_field: mr_field_torque_kernel(bp, w, i) - t,
            0.0,
            pp.bp[w, BP_IMAX],
            xtol=1e-13,
            rtol=1e-15,
        )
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
                actuator_state=float(t_field / bp[w, BP_KP] if hyd else current),
                wheel_load=float(req["fz"][w]),
                mu=float(req["mu"][w]),
                mu_slope=float(pp.road.mu_slope(lam[w], v)),
                brake_gain=_field_torque_slope(pp, w, float(current)),
                omega=float(req["omega"][w]),
                deceleration=float(req["d"][w]),
                rear_lifted=bool(req["lifted"][w]),
            )
        )
    # self-check: the slips are stationary at the operating currents
    act = np.array([op.actuator_state for op in ops])
    u = np.array([op.current for op in ops])
    dlam, dact, _, _, _ = _evaluate(pp, v, lam, act, u)
    if np.any(np.abs(dlam) > 1e-8 * (1.0 + np.abs(req["t_b"]) / v)) or np.any(
        np.abs(dact / _actuator_scale(pp)) > 1e-6
    ):  # pragma: no cover - a bug, not bad input
        raise RuntimeError(f"operating point is not an equilibrium: dlam/dt = {dlam}")
    return tuple(ops)


# ------------------------------------------------------------------------------ models


def slip_dynamics_coefficients(
    *,
    wheel_load: float,
    mass: float,
    radius: float,
    inertia: float,
    mu: float,
    mu_slope: float,
    speed: float,
    slip: float,
    deceleration: float | None = None,
    viscous_coefficient: float = 0.0,
) -> tuple[float, float]:
    """Analytic single-corner slip Jacobian ``(a, b)`` (SPEC §5, module docstring).

    ``a = -(Fz/v)(R^2/J + (1-lam)/m) mu' + d/v - c/J`` [1/s], ``b = R/(J v)`` [1/(N m s)].

    Parameters
    ----------
    wheel_load : float
        ``Fz`` [N].
    mass : float
        Mass decelerated by the tyre force, ``m`` [kg] (motorcycle: the whole vehicle).
    radius, inertia : float
        ``R`` [m], ``J`` [kg m^2].
    mu, mu_slope : float
        ``mu(lam0)``, ``mu'(lam0)`` [-].
    speed, slip : float
        ``v0`` [m/s], ``lam0`` [-].
    deceleration : float, optional
        Body deceleration ``d0`` [m/s^2]; default ``mu Fz / m`` (single corner, no
        resistances), which gives SPEC §5's ``+ mu Fz/(m v)`` term.
    viscous_coefficient : float
        Brake viscous torque per wheel speed ``c`` [N m s].

    Returns
    -------
    a : float
        Slip pole [1/s].
    b : float
        Slip gain per brake torque [1/(N m s)].
    """
    d0 = mu * wheel_load / mass if deceleration is None else deceleration
    a = (
        -(wheel_load / speed) * (radius**2 / inertia + (1.0 - slip) / mass) * mu_slope
        + d0 / speed
        - viscous_coefficient / inertia
    )
    return float(a), float(radius / (inertia * speed))


def _analytic_abcd(
    pp: PlantParams, w: int, op: OperatingPoint
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float, float]:
    radius, inertia = pp.wp[w, WP_R], pp.wp[w, WP_J]
    c = pp.bp[w, BP_CVISC]
    a, b = slip_dynamics_coefficients(
        wheel_load=op.wheel_load,
        mass=pp.vp[VP_M],
        radius=radius,
        inertia=inertia,
        mu=op.mu,
        mu_slope=op.mu_slope,
        speed=op.speed,
        slip=op.slip,
        deceleration=op.deceleration,
        viscous_coefficient=c,
    )
    tau = _time_constant(pp, w)
    if pp.bp[w, BP_TYPE] == HYDRAULIC:  # state p [Pa]: T_b = K_p p, p_cmd = T_H,MR(i)/K_p
        k_state, k_in = pp.bp[w, BP_KP], op.brake_gain / pp.bp[w, BP_KP]
    else:  # state i [A]: T_b = T_H(i) + c omega
        k_state, k_in = op.brake_gain, 1.0
    A = np.array([[a, b * k_state], [0.0, -1.0 / tau]])
    B = np.array([[0.0], [k_in / tau]])
    # wheel_decel = -R domega/dt = -R (R mu Fz - T_H - c (1-lam) v / R) / J
    C = np.array(
        [
            [1.0, 0.0],
            [-(radius**2 * op.wheel_load * op.mu_slope + c * op.speed) / inertia, 0.0],
        ]
    )
    C[1, 1] = radius * k_state / inertia
    return A, B, C, np.zeros((2, 1)), a, b


def _numerical_abcd(
    pp: PlantParams, speed: float, ops: Sequence[OperatingPoint]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Central-difference Jacobian from two ``control.linearize`` calls (``eps = +-h``)."""
    sc = _actuator_scale(pp)
    sys = _slip_nlsys(pp, speed, "slip_scaled", sc)
    x0 = np.concatenate(
        ([op.slip for op in ops], [op.actuator_state / s for op, s in zip(ops, sc, strict=True)])
    )
    u0 = np.array([op.current for op in ops])
    lp = control.linearize(sys, x0, u0, eps=FD_STEP)
    lm = control.linearize(sys, x0, u0, eps=-FD_STEP)
    A, B, C, D = (
        (np.asarray(p) + np.asarray(m)) / 2.0
        for p, m in zip((lp.A, lp.B, lp.C, lp.D), (lm.A, lm.B, lm.C, lm.D), strict=True)
    )
    n = pp.n_wheels
    s = np.concatenate((np.ones(n), sc))  # x = S z
    A = s[:, None] * A / s[None, :]
    B = s[:, None] * B
    C = C / s[None, :]
    # structural entries, exact by construction (the differences leave ~1e-12 noise):
    # the slip outputs are the slip states, and no output feeds through from the command
    C[:n] = np.hstack((np.eye(n), np.zeros((n, n))))
    D[:] = 0.0
    return A, B, C, D


def _check_delay(delay: float, delay_order: int) -> None:
    if not (math.isfinite(delay) and delay >= 0.0):
        raise OperatingPointError(f"delay = {delay!r} s is not allowed: give a finite value >= 0")
    if not (isinstance(delay_order, (int, np.integer)) and 0 <= delay_order <= 10):
        raise OperatingPointError(
            f"delay_order = {delay_order!r} is not allowed: give an integer 0..10"
        )
    if delay > 0.0 and delay_order == 0:
        raise OperatingPointError(
            f"delay = {delay:g} s needs a Padé order: give delay_order >= 1 (e.g. 2)"
        )


def _with_input_delay(
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    D: np.ndarray,
    delay: float,
    order: int,
    prefixes: Sequence[str],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """Put a Padé delay ``e^{-s delay}`` in front of every input."""
    if delay == 0.0 or order == 0:
        return A, B, C, D, []
    pd = control.tf2ss(*control.pade(delay, order))
    ad, bd, cd, dd = (np.asarray(m, dtype=float) for m in (pd.A, pd.B, pd.C, pd.D))
    # scale each state to its DC gain from the input (where nonzero): a state that settles
    # at the delayed command, in the command's unit, instead of canonical-form magnitudes
    g = -np.linalg.solve(ad, bd).ravel()
    s = np.where(np.abs(g) > 1e-12 * np.abs(g).max(), g, 1.0)
    ad, bd, cd = ad * s[None, :] / s[:, None], bd / s[:, None], cd * s[None, :]
    m = B.shape[1]
    Ad = np.kron(np.eye(m), ad)
    Bd = np.kron(np.eye(m), bd)
    Cd = np.kron(np.eye(m), cd)
    Dd = dd[0, 0] * np.eye(m)
    nx, nz = A.shape[0], Ad.shape[0]
    A2 = np.block([[A, B @ Cd], [np.zeros((nz, nx)), Ad]])
    B2 = np.vstack((B @ Dd, Bd))
    C2 = np.hstack((C, D @ Cd))
    D2 = D @ Dd
    names = [f"{p}_{k + 1}" for p in prefixes for k in range(order)]
    return A2, B2, C2, D2, names


def linearize(
    design: Design,
    wheel: str | None = None,
    *,
    speed: float,
    slip: float,
    road: str | Road | None = None,
    brake: str | None = None,
    delay: float = 0.0,
    delay_order: int = 0,
    resistances: bool = True,
    other_slip: float | None = None,
    method: str = "auto",
) -> LinearSlipModel:
    """Linearised slip dynamics of one wheel at frozen speed (SPEC §5).

    Parameters
    ----------
    design : Design
        Vehicle and brakes.
    wheel : str, optional
        Wheel name (default: the first, ``front`` or ``wheel``).
    speed : float
        Frozen body speed ``v0`` [m/s], > 0.1.
    slip : float
        Equilibrium slip ``lam0`` in (0, 1) [-].
    road : str or Road, optional
        Friction curve (default: the design's).
    brake : {"mr", "hydraulic"}, optional
        Active brake (default: the design's). The hydraulic transport delay is not added:
        pass it as ``delay``.
    delay : float
        Input (sampling/transport) delay [s], Padé-approximated.
    delay_order : int
        Padé order (>= 1 when ``delay > 0``).
    resistances : bool
        ``False`` removes rolling resistance, drag and grade.
    other_slip : float, optional
        Motorcycle: slip at which the other wheel is held (default: ``slip``).
    method : {"auto", "analytic", "numerical"}
        ``auto``: analytic for a single corner, numerical (``control.linearize`` on
        :func:`frozen_speed_plant`) for the motorcycle.

    Returns
    -------
    LinearSlipModel

    Raises
    ------
    OperatingPointError
        Slip outside (0, 1), speed <= 0.1 m/s, non-finite input, or a slip the brake cannot
        hold (needs less than the viscous drag or more than ``T_H(I_max)``); the message
        gives the slips that can be held.
    ValueError
        Unknown wheel, road, brake or method.
    """
    if method not in ("auto", "analytic", "numerical"):
        raise ValueError(f"unknown method {method!r}: choose 'auto', 'analytic' or 'numerical'")
    w = _wheel_index(design, wheel)
    pp = _plant_params(design, road, brake, resistances)
    _check_speed(speed)
    lam0 = _check_slip(slip)
    other_slip = _check_other_slip(other_slip)
    _check_delay(delay, delay_order)
    v = float(speed)
    lam = _slips_of(pp, w, lam0, other_slip)
    ops = _operating_points(pp, v, lam, w, other_slip)
    op = ops[w]
    n = pp.n_wheels
    if method == "auto":
        method = "analytic" if n == 1 else "numerical"
    if method == "analytic":
        if n != 1:
            raise ValueError(
                "method='analytic' needs a single corner (quarter car): the motorcycle's "
                "load transfer couples the wheels; use method='numerical'"
            )
        A, B, C, D, a, b = _analytic_abcd(pp, w, op)
    else:
        Af, Bf, Cf, Df = _numerical_abcd(pp, v, ops)
        idx = [w, n + w]
        A, B = Af[np.ix_(idx, idx)], Bf[np.ix_(idx, [w])]
        C, D = Cf[np.ix_(idx, idx)], Df[np.ix_(idx, [w])]
        a = float(A[0, 0])
        k_state = pp.bp[w, BP_KP] if pp.bp[w, BP_TYPE] == HYDRAULIC else op.brake_gain
        b = float(A[0, 1] / k_state) if k_state != 0.0 else math.nan
    act = "p" if pp.brake == "hydraulic" else "i"
    wname = pp.wheel_names[w]
    tf = control.tf(control.ss(A, B, C[:1], D[:1]))
    if delay > 0.0 and delay_order > 0:
        tf = tf * control.tf(*control.pade(delay, delay_order))
    tf = control.tf(
        tf.num, tf.den, inputs=["i_cmd"], outputs=["slip"], name=f"{design.name}_{wname}_slip_tf"
    )
    A, B, C, D, dnames = _with_input_delay(A, B, C, D, delay, delay_order, ["delay"])
    plant = control.ss(
        A,
        B,
        C,
        D,
        inputs=["i_cmd"],
        states=["slip", act, *dnames],
        outputs=["slip", "wheel_decel"],
        name=f"{design.name}_{wname}_slip",
    )
    return LinearSlipModel(
        design=design.name,
        wheel=wname,
        road=pp.road.name,
        brake=pp.brake,
        speed=v,
        slip=lam0,
        operating_point=op,
        plant=plant,
        slip_pole=float(a),
        slip_gain=float(b),
        time_constant=_time_constant(pp, w),
        delay=float(delay) if delay_order else 0.0,
        delay_order=int(delay_order) if delay > 0.0 else 0,
        method=method,
        _tf=tf,
    )


def linearize_mimo(
    design: Design,
    *,
    speed: float,
    slips: float | Sequence[float],
    road: str | Road | None = None,
    brake: str | None = None,
    delay: float = 0.0,
    delay_order: int = 0,
    resistances: bool = True,
) -> MimoSlipModel:
    """Linearised slip dynamics of all wheels (numerical, ``control.linearize``).

    Parameters
    ----------
    design : Design
        Vehicle and brakes.
    speed : float
        Frozen speed [m/s].
    slips : float or sequence of float
        Equilibrium slip of every wheel (one number: the same for all) [-].
    road, brake, delay, delay_order, resistances
        As for :func:`linearize` (the delay is put on every input).

    Returns
    -------
    MimoSlipModel
    """
    pp = _plant_params(design, road, brake, resistances)
    n = pp.n_wheels
    _check_speed(speed)
    lam_list = [slips] * n if np.isscalar(slips) else list(slips)  # type: ignore[list-item]
    if len(lam_list) != n:
        raise OperatingPointError(
            f"slips = {slips!r}: give one slip or {n} ({', '.join(pp.wheel_names)})"
        )
    lam = np.array(
        [_check_slip(s, f"slip of {nm}") for s, nm in zip(lam_list, pp.wheel_names, strict=True)]
    )
    _check_delay(delay, delay_order)
    v = float(speed)
    ops = _operating_points(pp, v, lam, 0, float(lam[1]) if n > 1 else None)
    A, B, C, D = _numerical_abcd(pp, v, ops)
    wn = pp.wheel_names
    A, B, C, D, dnames = _with_input_delay(
        A, B, C, D, delay, delay_order, [f"delay_{x}" for x in wn]
    )
    act = "p" if pp.brake == "hydraulic" else "i"
    plant = control.ss(
        A,
        B,
        C,
        D,
        inputs=[f"i_cmd_{x}" for x in wn],
        states=[f"slip_{x}" for x in wn] + [f"{act}_{x}" for x in wn] + dnames,
        outputs=[f"slip_{x}" for x in wn] + [f"wheel_decel_{x}" for x in wn],
        name=f"{design.name}_slip_mimo",
    )
    return MimoSlipModel(
        design=design.name,
        road=pp.road.name,
        brake=pp.brake,
        wheels=wn,
        speed=v,
        slips=tuple(float(x) for x in lam),
        operating_points=ops,
        plant=plant,
    )


def slip_pole(
    design: Design,
    wheel: str | None = None,
    *,
    speed: float,
    slip: float,
    road: str | Road | None = None,
    brake: str | None = None,
    resistances: bool = True,
    other_slip: float | None = None,
) -> float:
    """The slip pole ``a = d(dlam/dt)/dlam`` [1/s] alone, whether or not the brake can hold it.

    Unlike :func:`linearize` this needs no operating current (the brake torque enters
    ``dlam/dt`` additively, so ``a`` does not depend on it): used for pole maps. Analytic
    for a single corner (equal to :attr:`LinearSlipModel.slip_pole`); for the motorcycle a
    central difference of :func:`frozen_speed_plant`'s slip rate, other wheels held.
    """
    w = _wheel_index(design, wheel)
    pp = _plant_params(design, road, brake, resistances)
    _check_speed(speed)
    lam = _slips_of(pp, w, _check_slip(slip), _check_other_slip(other_slip))
    return _slip_pole_pp(pp, w, float(speed), lam)


def _slip_pole_pp(pp: PlantParams, w: int, v: float, lam: np.ndarray) -> float:
    """Analytic for a single corner, central difference of ``plant_rhs`` for the motorcycle."""
    n = pp.n_wheels
    if n == 1:
        req = _required(pp, v, lam)
        return slip_dynamics_coefficients(
            wheel_load=float(req["fz"][0]),
            mass=pp.vp[VP_M],
            radius=pp.wp[0, WP_R],
            inertia=pp.wp[0, WP_J],
            mu=float(req["mu"][0]),
            mu_slope=float(pp.road.mu_slope(lam[0], v)),
            speed=v,
            slip=float(lam[0]),
            deceleration=float(req["d"][0]),
            viscous_coefficient=pp.bp[0, BP_CVISC],
        )[0]
    zero = np.zeros(n)
    e = np.zeros(n)
    e[w] = FD_STEP
    fp = _evaluate(pp, v, lam + e, zero, zero)[0][w]
    fm = _evaluate(pp, v, lam - e, zero, zero)[0][w]
    return float((fp - fm) / (2.0 * FD_STEP))
