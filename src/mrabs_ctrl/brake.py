"""MR brake (Bingham multi-disc torque, yield-stress laws, coil) and hydraulic brake.

docs/model.md#mr-brake. Field torque of ``N`` fluid-wetted faces between radii ``r_i`` and
``r_o``::

    T_H = (2 pi N / 3) * tau_y(H_f) * (r_o^3 - r_i^3),

with the fluid field ``H_f`` from the brake's magnetic circuit
(docs/model.md#magnetic-circuit, :mod:`mrabs_ctrl.magnetic`): tables ``psi(i)`` and
``H_f(i)`` on a uniform current grid, ``i_s(psi)`` and ``H_f(psi)`` on a uniform
flux-linkage grid, packed per brake and read by O(1) linear interpolation.

Coil (bridge / unipolar drivers), state the flux linkage ``psi``::

    d psi / dt = V - R_c i,   i = (i_s(psi) + k V) / (1 + k R_c),   k = G_e / n_c^2,
    V = sat(R_c i_cmd + K (i_cmd - i)),   0 <= i <= i_max,

with ``G_e`` the eddy secondary of the solid steel (:mod:`mrabs_ctrl.magnetic.response`).
The ``ideal_current`` driver is a first-order current lag ``tau_e = L_inc(i_max/2) / R_c``
with the current as state.

viscous (off-state) torque, linear in the wheel speed ``omega``::

    T_mu = (pi N mu_p / (2 h)) * (r_o^4 - r_i^4) * omega

Yield stress: power law ``min(k H^beta, tau_max)`` or Carlson's saturating law
``271.7 kPa * phi^1.5239 * tanh(6.33e-6 H)``.

The field torque is a yield (Coulomb-like) torque: it opposes rotation while the wheel
turns, and at standstill holds the wheel locked while the tyre torque stays below it (the
wheel equation in :mod:`mrabs_ctrl.vehicle` applies that rule). The hydraulic brake of the
comparison is a friction brake, ``T_b = K_p p``, with the same stick rule and no viscous
part.

Everything the compiled simulator needs is packed into one float vector per wheel
(:func:`pack_brake`, indices ``BP_*``) read by the ``numba`` kernels here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from .design.params import CarlsonLaw, HydraulicBrake, MRBrake, PowerLaw, WheelBrake
from .errors import DesignError
from .magnetic.brake_model import N_TABLE, coil_model
from .magnetic.response import FREEWHEEL_VOLTAGE
from .yield_law import (
    CARLSON_EXPONENT,
    CARLSON_FIELD,
    CARLSON_SCALE,
    field_volume,
    yield_stress_of_law,
)

__all__ = [
    "BP_CVISC",
    "BP_DI",
    "BP_DPSI",
    "BP_DRIVE",
    "BP_HDELAY",
    "BP_HLAG",
    "BP_IMAX",
    "BP_I_OF_PSI",
    "BP_KEDDY",
    "BP_KH",
    "BP_KLOOP",
    "BP_KP",
    "BP_LINC",
    "BP_PMAX",
    "BP_PSI_OF_I",
    "BP_RC",
    "BP_TAUE",
    "BP_TYPE",
    "BP_T_OF_I",
    "BP_T_OF_PSI",
    "BP_VMAX",
    "CARLSON_FIELD",
    "CARLSON_SCALE",
    "DRIVE_BRIDGE",
    "DRIVE_IDEAL",
    "DRIVE_UNIPOLAR",
    "N_BP",
    "TorqueCurve",
    "actuator_state",
    "equivalent_current",
    "field_current_kernel",
    "field_torque",
    "field_torque_kernel",
    "field_volume",
    "mr_current_of_torque",
    "pack_brake",
    "pressure_command",
    "torque_curve",
    "viscous_coefficient",
    "viscous_torque",
    "yield_stress",
]

# --- packed brake vector ----------------------------------------------------------------------
BP_TYPE = 0  # 0 MR, 1 hydraulic
BP_KH = 1  # (2 pi N / 3)(r_o^3 - r_i^3) [m^3]: T_H = BP_KH * tau_y
BP_CVISC = 2  # viscous coefficient [N m s]
BP_LAW = 3  # 0 power law, 1 Carlson
BP_K = 4  # power: k [Pa (m/A)^beta]; Carlson: saturation stress [Pa]
BP_BETA = 5  # power: beta [-]; Carlson: field coefficient [m/A]
BP_TAUMAX = 6  # power: cap [Pa]; Carlson: unused
BP_DPSI = 7  # flux-linkage grid step of the psi tables [Wb]
BP_RC = 8  # coil resistance at its temperature [ohm]
BP_TAUE = 9  # ideal_current driver's lag L_inc(i_max/2) / R_c [s]
BP_IMAX = 10  # current limit [A]
BP_VMAX = 11  # supply voltage V_s [V]
BP_DRIVE = 12  # DRIVE_IDEAL, DRIVE_BRIDGE or DRIVE_UNIPOLAR
BP_KLOOP = 13  # inner current-loop gain [V/A]
BP_KP = 14  # hydraulic torque gain [N m/Pa]
BP_PMAX = 15  # hydraulic pressure limit [Pa]
BP_HLAG = 16  # hydraulic lag [s]
BP_HDELAY = 17  # hydraulic transport delay [s]
BP_KEDDY = 18  # G_e / n_c^2, eddy secondary [S]
BP_VFREE = 19  # freewheel diode drop (unipolar) [V]
BP_DI = 20  # current grid step of the i tables [A]
BP_LINC = 21  # incremental inductance at i_max / 2 [H]
BP_NTAB = 22  # points per table [-]
N_BP_HEAD = 24
BP_PSI_OF_I = N_BP_HEAD  # psi(i) on the current grid [Wb]
BP_T_OF_I = BP_PSI_OF_I + N_TABLE  # field torque on the current grid [N m]
BP_I_OF_PSI = BP_T_OF_I + N_TABLE  # field-equivalent current i_s(psi) on the psi grid [A]
BP_T_OF_PSI = BP_I_OF_PSI + N_TABLE  # field torque on the psi grid [N m]
N_BP = BP_T_OF_PSI + N_TABLE

DRIVE_IDEAL = 0
DRIVE_BRIDGE = 1
DRIVE_UNIPOLAR = 2
_DRIVES = {"ideal_current": DRIVE_IDEAL, "bridge": DRIVE_BRIDGE, "unipolar": DRIVE_UNIPOLAR}

MR = 0
HYDRAULIC = 1

MAX_OMEGA = 1e4
"""Largest wheel speed of :func:`torque_curve` [rad/s]: 100 m/s on a 0.05 m wheel is
2000 rad/s."""
MAX_CURVE_POINTS = 100_000
"""Most current points of :func:`torque_curve` [-]."""
MAX_STEPS = 10_000_000
"""Most RK4 steps of :func:`coil_step_response` [-]."""


def viscous_coefficient(mr: MRBrake) -> float:
    """Viscous torque per wheel speed ``pi N mu_p (r_o^4 - r_i^4) / (2 h)`` [N m s]."""
    return math.pi * mr.faces * mr.viscosity * (mr.r_outer**4 - mr.r_inner**4) / (2.0 * mr.gap)


def pack_brake(wb: WheelBrake, kind: str = "mr") -> np.ndarray:
    """Pack one wheel's brake into the ``BP_*`` vector.

    Parameters
    ----------
    wb : WheelBrake
        Both brake models of the wheel.
    kind : {"mr", "hydraulic"}
        Which model is active. The coil and its tables are packed either way: the
        controllers' command is a coil-current command in ``[0, I_max]`` (see
        :func:`pressure_command`).
    """
    if not isinstance(kind, str) or kind not in ("mr", "hydraulic"):
        raise DesignError("brake", "", f"unknown brake {kind!r}: choose 'mr' or 'hydraulic'")
    mr, hy = wb.mr, wb.hydraulic
    cm = coil_model(mr)
    p = np.zeros(N_BP)
    p[BP_TYPE] = MR if kind == "mr" else HYDRAULIC
    k_h = field_volume(mr)
    p[BP_KH] = k_h
    p[BP_CVISC] = viscous_coefficient(mr) if kind == "mr" else 0.0
    law = mr.yield_stress
    if isinstance(law, PowerLaw):
        p[BP_LAW], p[BP_K], p[BP_BETA], p[BP_TAUMAX] = 0, law.k, law.beta, law.tau_max
    elif isinstance(law, CarlsonLaw):
        p[BP_LAW] = 1
        p[BP_K] = CARLSON_SCALE * law.phi**CARLSON_EXPONENT
        p[BP_BETA] = CARLSON_FIELD
    else:  # pragma: no cover - the loader admits only the two laws
        raise TypeError(f"unknown yield-stress law {law!r}")
    drv = mr.driver
    p[BP_RC] = cm.resistance
    p[BP_TAUE] = cm.time_constant
    p[BP_IMAX], p[BP_VMAX] = drv.i_max, drv.supply_voltage
    p[BP_DRIVE] = _DRIVES[drv.kind]
    p[BP_KLOOP] = drv.loop_gain
    p[BP_KP], p[BP_PMAX], p[BP_HLAG], p[BP_HDELAY] = hy.torque_gain, hy.p_max, hy.lag, hy.delay
    p[BP_KEDDY] = cm.eddy_conductance / cm.turns**2
    p[BP_VFREE] = FREEWHEEL_VOLTAGE
    p[BP_DI] = cm.current[1] - cm.current[0]
    p[BP_DPSI] = cm.psi_grid[1] - cm.psi_grid[0]
    p[BP_LINC] = cm.inductance_incremental
    p[BP_NTAB] = N_TABLE
    p[BP_PSI_OF_I : BP_PSI_OF_I + N_TABLE] = cm.psi_of_i
    p[BP_T_OF_I : BP_T_OF_I + N_TABLE] = k_h * yield_stress_of_law(law, cm.h_of_i)
    p[BP_I_OF_PSI : BP_I_OF_PSI + N_TABLE] = cm.i_of_psi
    p[BP_T_OF_PSI : BP_T_OF_PSI + N_TABLE] = k_h * yield_stress_of_law(law, cm.h_of_psi)
    return p


@nb.njit(cache=True, inline="always", error_model="numpy")
def _lookup(bp: np.ndarray, w: int, base: int, x: float, dx: float) -> float:
    """Linear interpolation of the table at ``bp[w, base:base + n]`` (uniform grid of step
    ``dx`` from 0) at ``x``; linear extrapolation past both ends (NaN-safe index)."""
    n = int(bp[w, BP_NTAB])
    u = x / dx
    if not u > 0.0:
        k = 0
    elif u >= n - 2:
        k = n - 2
    else:
        k = int(u)
    y0 = bp[w, base + k]
    return y0 + (u - k) * (bp[w, base + k + 1] - y0)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _lookup_clamped(bp: np.ndarray, w: int, base: int, x: float, dx: float) -> float:
    """:func:`_lookup` with ``x`` clamped to the grid (no extrapolation)."""
    top = (bp[w, BP_NTAB] - 1.0) * dx
    return _lookup(bp, w, base, min(max(x, 0.0), top), dx)


@nb.njit(cache=True, inline="always", error_model="numpy")
def yield_stress_kernel(bp: np.ndarray, w: int, h_field: float) -> float:
    """Yield stress ``tau_y(H)`` [Pa] of wheel ``w``'s brake (row of ``bp``) at field ``H`` [A/m].

    ``H <= 0`` gives 0. Carlson's ``tanh`` is evaluated as ``1 - 2 / (exp(2x) + 1)``
    (exact in floating point to a few ulp, three times cheaper than ``math.tanh``).
    """
    if h_field <= 0.0:
        return 0.0
    if bp[w, BP_LAW] == 0:
        return min(bp[w, BP_K] * h_field ** bp[w, BP_BETA], bp[w, BP_TAUMAX])
    return bp[w, BP_K] * (1.0 - 2.0 / (math.exp(2.0 * bp[w, BP_BETA] * h_field) + 1.0))


@nb.njit(cache=True, inline="always", error_model="numpy")
def mr_field_torque_kernel(bp: np.ndarray, w: int, current: float) -> float:
    """Static MR field torque ``T_H(i)`` [N m] at coil current ``i`` [A]: the table on the
    current grid (the field of the magnetic circuit at MMF ``n_c i``), clamped to
    ``[0, I_max]``."""
    return _lookup_clamped(bp, w, BP_T_OF_I, current, bp[w, BP_DI])


@nb.njit(cache=True, inline="always", error_model="numpy")
def field_current_kernel(bp: np.ndarray, w: int, a: float) -> float:
    """Field-equivalent coil current [A] of the MR actuator state ``a``: ``i_s(psi)``
    (bridge / unipolar, ``a = psi``) or ``a`` itself (``ideal_current``)."""
    if bp[w, BP_DRIVE] == DRIVE_IDEAL:
        return a
    return _lookup(bp, w, BP_I_OF_PSI, a, bp[w, BP_DPSI])


@nb.njit(cache=True, inline="always", error_model="numpy")
def field_torque_kernel(bp: np.ndarray, w: int, a: float) -> float:
    """Yield torque [N m] of the active brake at actuator state ``a``.

    ``a`` is the flux linkage [Wb] (MR, bridge / unipolar driver), the coil current [A]
    (MR, ``ideal_current``) or the line pressure [Pa] (hydraulic).
    """
    if bp[w, BP_TYPE] == MR:
        if bp[w, BP_DRIVE] == DRIVE_IDEAL:
            return mr_field_torque_kernel(bp, w, a)
        return _lookup_clamped(bp, w, BP_T_OF_PSI, a, bp[w, BP_DPSI])
    return bp[w, BP_KP] * max(a, 0.0)


@nb.njit(cache=True, error_model="numpy")
def pressure_command(bp: np.ndarray, w: int, i_cmd: float) -> float:
    """Hydraulic pressure command [Pa] for a controller's current command ``i_cmd`` [A].

    The controllers command a coil current; to drive the hydraulic brake with the same
    design, the command is read as the torque the MR brake would make statically at that
    current, ``p_cmd = T_H,MR(i_cmd) / K_p``, capped at ``p_max``. The comparison then
    differs only in the actuator dynamics (lag + delay against the coil).
    """
    i = min(max(i_cmd, 0.0), bp[w, BP_IMAX])
    return min(mr_field_torque_kernel(bp, w, i) / bp[w, BP_KP], bp[w, BP_PMAX])


@nb.njit(cache=True, error_model="numpy")
def mr_current_of_torque(bp: np.ndarray, w: int, torque: float) -> float:
    """Inverse of :func:`mr_field_torque_kernel` [A]: the smallest current of the table at
    which the static field torque reaches ``torque`` [N m] (``I_max`` above the table's
    top, 0 below 0). Bisection over the table's points, then linear within the segment."""
    base = BP_T_OF_I
    n = int(bp[w, BP_NTAB])
    if not torque > 0.0:
        return 0.0
    if torque >= bp[w, base + n - 1]:
        return bp[w, BP_IMAX]
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if bp[w, base + mid] < torque:
            lo = mid
        else:
            hi = mid
    t0 = bp[w, base + lo]
    dt = bp[w, base + hi] - t0
    f = (torque - t0) / dt if dt > 0.0 else 0.0
    return (lo + f) * bp[w, BP_DI]


@nb.njit(cache=True, error_model="numpy")
def equivalent_current(bp: np.ndarray, w: int, a: float) -> float:
    """Coil-current equivalent [A] of the actuator state ``a`` (the inverse of
    :func:`pressure_command` / :func:`actuator_state`).

    MR brake: the field-equivalent current ``i_s(psi)`` (``a`` itself for the
    ``ideal_current`` driver). Hydraulic brake: the current at which the MR brake's static
    field torque equals ``K_p p``, so a controller reading its measured current sees the
    same units on either brake (capped at ``I_max`` where the MR curve saturates below it).
    """
    if bp[w, BP_TYPE] == MR:
        return field_current_kernel(bp, w, a)
    return mr_current_of_torque(bp, w, bp[w, BP_KP] * max(a, 0.0))


@nb.njit(cache=True, error_model="numpy")
def actuator_state(bp: np.ndarray, w: int, current: float) -> float:
    """Steady actuator state at coil current ``current`` [A]: ``psi(i)`` (MR, bridge /
    unipolar), ``i`` (``ideal_current``), ``p_cmd(i)`` (hydraulic)."""
    if bp[w, BP_TYPE] == HYDRAULIC:
        return pressure_command(bp, w, current)
    if bp[w, BP_DRIVE] == DRIVE_IDEAL:
        return current
    return _lookup(bp, w, BP_PSI_OF_I, current, bp[w, BP_DI])


# --- Python API -----------------------------------------------------------------------------


def yield_stress(mr: MRBrake, h_field: float | np.ndarray) -> np.ndarray:
    """Yield stress ``tau_y(H)`` [Pa] for field strength ``H`` [A/m] (vectorised)."""
    return yield_stress_of_law(mr.yield_stress, h_field)


def field_torque(mr: MRBrake, current: float | np.ndarray) -> np.ndarray:
    """Static field (yield) torque ``T_H(i)`` [N m] at coil current ``i`` [A] (vectorised;
    the packed table of the compiled core, clamped to ``[0, I_max]``)."""
    bp = pack_brake(WheelBrake(mr, _DUMMY_HYDRAULIC), "mr")[None, :]
    i = np.asarray(current, dtype=np.float64)
    return np.vectorize(lambda x: mr_field_torque_kernel(bp, 0, x), otypes=[float])(i)


def viscous_torque(mr: MRBrake, omega: float | np.ndarray) -> np.ndarray:
    """Viscous torque ``T_mu = c * |omega|`` [N m] at wheel speed ``omega`` [rad/s]."""
    return viscous_coefficient(mr) * np.abs(np.asarray(omega, dtype=np.float64))


@dataclass(frozen=True)
class TorqueCurve:
    """Brake torque against coil current at one wheel speed.

    Attributes
    ----------
    current : ndarray, shape (n,)
        Coil current [A], 0 to I_max.
    field_torque, viscous_torque, torque : ndarray, shape (n,)
        Field part, viscous part and their sum [N m].
    omega : float
        Wheel speed [rad/s].
    """

    current: np.ndarray
    field_torque: np.ndarray
    viscous_torque: np.ndarray
    torque: np.ndarray
    omega: float


def torque_curve(mr: MRBrake, omega: float = 0.0, n: int = 61) -> TorqueCurve:
    """Torque–current curve ``T_b(i) = T_H(i) + T_mu(omega)`` from 0 to ``I_max``.

    Parameters
    ----------
    mr : MRBrake
        The brake.
    omega : float
        Wheel speed [rad/s] (sets the viscous part).
    n : int
        Number of current points.
    """
    omega = _number("torque_curve", "omega", omega, "rad/s")
    if not 0.0 <= omega <= MAX_OMEGA:
        raise DesignError(
            "torque_curve",
            "omega",
            f"= {omega!r} rad/s is not allowed: give a wheel speed from 0 to {MAX_OMEGA:g} rad/s",
        )
    if (
        isinstance(n, bool)
        or not isinstance(n, (int, np.integer))
        or not 2 <= n <= MAX_CURVE_POINTS
    ):
        raise DesignError(
            "torque_curve",
            "n",
            f"= {n!r} is not allowed: give a whole number of current points, at least 2 "
            f"and at most {MAX_CURVE_POINTS}",
        )
    i = np.linspace(0.0, mr.driver.i_max, n)
    th = field_torque(mr, i)
    tv = np.full(n, float(viscous_torque(mr, omega)))
    return TorqueCurve(i, th, tv, th + tv, float(omega))


def _number(source: str, name: str, value: object, unit: str, *, positive: bool = False) -> float:
    """``value`` as a finite float (``> 0`` with ``positive``), else a DesignError."""
    try:
        x = math.nan if isinstance(value, bool) else float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        x = math.nan
    if not math.isfinite(x) or (positive and x <= 0.0):
        need = "a finite number > 0" if positive else "a finite number"
        raise DesignError(source, name, f"= {value!r} {unit} is not allowed: give {need}")
    return x


_DUMMY_HYDRAULIC = HydraulicBrake(torque_gain=1.0, p_max=1.0, lag=1.0, delay=0.0)
