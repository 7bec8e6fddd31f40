"""The MR coil on its amplifier: the compiled actuator rate, terminal voltage, step response
and the small-signal views of the packed tables (docs/model.md#coil-and-amplifier).

Coil (bridge / unipolar drivers), state the flux linkage ``psi``::

    d psi/dt = V - R_c i,   i = (i_s(psi) + k V) / (1 + k R_c),   k = G_e / n_c^2,
    V = sat(R_c i_cmd + K (i_cmd - i)),   0 <= i <= i_max,

with ``G_e`` the eddy secondary of the solid steel (:mod:`mrabs_ctrl.magnetic.response`, its
python reference :func:`~mrabs_ctrl.magnetic.response.limited_rate`). The ``ideal_current``
driver is a first-order current lag ``tau_e = L_inc(i_max/2) / R_c`` with the current as state;
the hydraulic brake's pressure is a first-order lag. The packed rows are
:func:`mrabs_ctrl.brake.pack_brake`'s.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .brake import (
    _DRIVES,
    BP_DI,
    BP_DPSI,
    BP_DRIVE,
    BP_HLAG,
    BP_I_OF_PSI,
    BP_IMAX,
    BP_KEDDY,
    BP_KLOOP,
    BP_LINC,
    BP_NTAB,
    BP_PSI_OF_I,
    BP_RC,
    BP_T_OF_I,
    BP_TAUE,
    BP_TYPE,
    BP_VFREE,
    BP_VMAX,
    DRIVE_BRIDGE,
    DRIVE_IDEAL,
    HYDRAULIC,
    MAX_STEPS,
    _lookup,
    _number,
    actuator_state,
    field_current_kernel,
    pack_brake,
)
from .design.params import WheelBrake
from .errors import DesignError
from .magnetic.brake_model import loop_lag, segment_slope

__all__ = [
    "actuator_lag",
    "actuator_rate",
    "coil_step_response",
    "coil_voltage",
    "field_torque_slope",
    "incremental_inductance",
    "state_to_current_slope",
]


@nb.njit(cache=True, inline="always", error_model="numpy")
def _coil_rate(bp: np.ndarray, w: int, psi: float, u: float) -> tuple[float, float]:
    """``(d psi/dt, V)`` of the coil on its driver (module docstring; the python reference
    is :func:`mrabs_ctrl.magnetic.response.limited_rate`)."""
    r = bp[w, BP_RC]
    kl = bp[w, BP_KLOOP]
    k = bp[w, BP_KEDDY]
    i_max = bp[w, BP_IMAX]
    vs = bp[w, BP_VMAX]
    i_s = _lookup(bp, w, BP_I_OF_PSI, psi, bp[w, BP_DPSI])
    i_c = min(max(u, 0.0), i_max)
    # the loop V = R i_c + K (i_c - i) with i(psi, V) solved in closed form, then saturated
    i = (i_s + k * (r + kl) * i_c) / (1.0 + k * (r + kl))
    volt = r * i_c + kl * (i_c - i)
    lo = -vs if bp[w, BP_DRIVE] == DRIVE_BRIDGE else -bp[w, BP_VFREE]
    volt = min(max(volt, lo), vs)
    i = (i_s + k * volt) / (1.0 + k * r)
    if 0.0 <= i <= i_max:
        return volt - r * i, volt
    if k == 0.0:  # i = i_s: the amplifier holds the flux where V pushes past a limit
        d = volt - r * i
        if (i > i_max and d > 0.0) or (i < 0.0 and d < 0.0):
            return 0.0, r * i
        return d, volt
    i = min(max(i, 0.0), i_max)  # held at the limit: the flux moves by the eddy secondary
    d = (i - i_s) / k
    return d, d + r * i


@nb.njit(cache=True, inline="always", error_model="numpy")
def actuator_rate(bp: np.ndarray, w: int, a: float, u: float) -> float:
    """Time derivative of the actuator state.

    Parameters
    ----------
    bp : ndarray, shape (n, N_BP)
        Packed brakes.
    w : int
        Wheel.
    a : float
        Flux linkage [Wb] (MR, bridge / unipolar), coil current [A] (MR,
        ``ideal_current``) or pressure [Pa] (hydraulic).
    u : float
        MR: current command [A], saturated to ``[0, I_max]`` here. Hydraulic: the (already
        delayed) pressure command [Pa].

    Returns
    -------
    float
        ``da/dt``: MR bridge / unipolar ``d psi/dt = V - R_c i`` (module docstring);
        ``ideal_current`` ``(sat(u) - i) / tau_e``; hydraulic ``(u - p) / tau``.
    """
    if bp[w, BP_TYPE] == HYDRAULIC:
        return (u - a) / bp[w, BP_HLAG]
    if bp[w, BP_DRIVE] == DRIVE_IDEAL:
        return (min(max(u, 0.0), bp[w, BP_IMAX]) - a) / bp[w, BP_TAUE]
    return _coil_rate(bp, w, a, u)[0]


@nb.njit(cache=True, error_model="numpy")
def coil_voltage(bp: np.ndarray, w: int, a: float, u: float) -> float:
    """Coil terminal voltage [V] (0 for the hydraulic brake; ``L_inc di/dt + R_c i`` for
    the ``ideal_current`` lag)."""
    if bp[w, BP_TYPE] == HYDRAULIC:
        return 0.0
    if bp[w, BP_DRIVE] == DRIVE_IDEAL:
        return bp[w, BP_LINC] * actuator_rate(bp, w, a, u) + bp[w, BP_RC] * a
    return _coil_rate(bp, w, a, u)[1]


@nb.njit(cache=True, error_model="numpy")
def _coil_rk4(bp: np.ndarray, u: np.ndarray, dt: float, a0: float) -> np.ndarray:
    out = np.empty(u.size + 1)
    a = a0
    out[0] = a
    for k in range(u.size):
        k1 = actuator_rate(bp, 0, a, u[k])
        k2 = actuator_rate(bp, 0, a + 0.5 * dt * k1, u[k])
        k3 = actuator_rate(bp, 0, a + 0.5 * dt * k2, u[k])
        k4 = actuator_rate(bp, 0, a + dt * k3, u[k])
        a += dt * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
        out[k + 1] = a
    return out


def coil_step_response(
    wb: WheelBrake,
    command: float,
    duration: float,
    dt: float = 1e-5,
    *,
    initial: float = 0.0,
    drive: str | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coil after a step of the current command, integrated with the compiled core's
    :func:`actuator_rate` by RK4.

    Parameters
    ----------
    wb : WheelBrake
        The wheel's brakes (the MR coil is used).
    command : float
        Current command [A] from t = 0 (saturated to ``[0, I_max]``).
    duration : float
        Time span [s].
    dt : float
        Integration step [s].
    initial : float
        Steady coil current before the step [A] (the state starts at its ``psi``).
    drive : {"bridge", "unipolar", "ideal_current"}, optional
        Override the driver's kind.

    Returns
    -------
    t : ndarray, shape (n,)
        Time [s].
    current : ndarray, shape (n,)
        Field-equivalent coil current ``i_s(psi)`` [A] (the current the field follows).
    voltage : ndarray, shape (n,)
        Terminal voltage [V].
    """
    bp = pack_brake(wb, "mr")[None, :]
    if drive is not None:
        if not isinstance(drive, str) or drive not in _DRIVES:
            raise DesignError(
                "coil_step_response",
                "",
                f"unknown drive {drive!r}: choose one of {', '.join(map(repr, _DRIVES))}",
            )
        bp[0, BP_DRIVE] = _DRIVES[drive]
    command = _number("coil_step_response", "command", command, "A")
    initial = _number("coil_step_response", "initial", initial, "A")
    duration = _number("coil_step_response", "duration", duration, "s", positive=True)
    dt = _number("coil_step_response", "dt", dt, "s", positive=True)
    steps = duration / dt
    if steps > MAX_STEPS:
        raise DesignError(
            "coil_step_response",
            "dt",
            f"= {dt:g} s needs {steps:.3g} steps over duration = {duration:g} s, above the "
            f"limit of {MAX_STEPS:.0e}: use dt >= {duration / MAX_STEPS:.3g} s",
        )
    n = max(int(round(steps)), 1)
    u = np.full(n, float(command))
    a0 = actuator_state(bp, 0, min(max(initial, 0.0), bp[0, BP_IMAX]))
    a = _coil_rk4(bp, u, dt, a0)
    t = np.arange(n + 1) * dt
    cur = np.array([field_current_kernel(bp, 0, x) for x in a])
    volt = np.array([coil_voltage(bp, 0, x, command) for x in a])
    return t, cur, volt


# --- Python views of the packed tables (linear models) ------------------------------------


def _table(bp: np.ndarray, w: int, base: int) -> np.ndarray:
    return np.asarray(bp[w, base : base + int(bp[w, BP_NTAB])])


def field_torque_slope(bp: np.ndarray, w: int, current: float) -> float:
    """``dT_H/di`` [N m/A] at coil current ``current`` [A]: the slope of the packed torque
    table's segment (the derivative of :func:`mr_field_torque_kernel`)."""
    if current > bp[w, BP_IMAX]:
        return 0.0
    return segment_slope(_table(bp, w, BP_T_OF_I), bp[w, BP_DI], max(current, 0.0))


def incremental_inductance(bp: np.ndarray, w: int, current: float) -> float:
    """``d psi/d i`` [H] at coil current ``current`` [A] from the packed ``psi(i)`` table."""
    return segment_slope(_table(bp, w, BP_PSI_OF_I), bp[w, BP_DI], max(current, 0.0))


def state_to_current_slope(bp: np.ndarray, w: int, a: float) -> float:
    """``d i / d a`` [A per state unit]: ``d i_s/d psi`` (MR, bridge / unipolar, the slope
    of the packed ``i_s(psi)`` table at ``psi = a``), else 1."""
    if bp[w, BP_TYPE] == HYDRAULIC or bp[w, BP_DRIVE] == DRIVE_IDEAL:
        return 1.0
    return segment_slope(_table(bp, w, BP_I_OF_PSI), bp[w, BP_DPSI], max(a, 0.0))


def actuator_lag(bp: np.ndarray, w: int, current: float, state: float | None = None) -> float:
    """Small-signal actuator lag [s] at coil current ``current`` [A].

    Hydraulic: its pressure lag. MR: :func:`mrabs_ctrl.magnetic.brake_model.loop_lag` with
    the incremental inductance ``L_inc = 1 / (d i_s/d psi)`` of the compiled core's own
    ``i_s(psi)`` table at the flux linkage ``state`` [Wb] (default ``psi(current)``), so the
    lag is the exact Jacobian of :func:`actuator_rate` (``ideal_current``:
    ``L_inc(i_max/2)/R_c``).
    """
    if bp[w, BP_TYPE] == HYDRAULIC:
        return float(bp[w, BP_HLAG])
    if bp[w, BP_DRIVE] == DRIVE_IDEAL:
        return float(bp[w, BP_TAUE])
    if state is None:
        i = min(max(current, 0.0), bp[w, BP_IMAX] * (1.0 - 1e-12))
        state = float(actuator_state(bp, w, i))
    l_inc = 1.0 / state_to_current_slope(bp, w, state)
    return loop_lag(l_inc, bp[w, BP_RC], bp[w, BP_KEDDY], bp[w, BP_KLOOP], False)
