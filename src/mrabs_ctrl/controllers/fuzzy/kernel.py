"""The incremental fuzzy slip-control kernel and the controller built around a surface.

The law is described in :mod:`mrabs_ctrl.controllers.fuzzy`; the surface comes from
:mod:`~mrabs_ctrl.controllers.fuzzy.surface`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numba
import numpy as np

from ...errors import InputError
from ..defaults import SCHEDULE_SPEED_RANGE
from ..protocol import (
    KERNEL_SIGNATURE,
    M_ACTIVE,
    M_CURRENT,
    M_DEMAND,
    M_DT,
    M_FIRST,
    M_SLIP,
    M_SLIP_REF,
    M_V,
    N_MEAS,
    Controller,
)
from .rules import rule_table_to_rows
from .surface import FuzzySurface, surface_lookup

__all__ = ["N_HEADER", "N_LEAD", "fuzzy_controller", "fuzzy_kernel"]

N_LEAD = 11
"""Points of the lead-time table ``T_a(i)``, evenly spaced on ``[0, i_top]`` [-]."""
N_HEADER = 12 + N_LEAD
"""Length of the gains-row header
``[Ke, Kde, Ku, n_e, n_de, e_lo, e_hi, de_lo, de_hi, v_ref, engage, i_top,
T_a(0) ... T_a(i_top)]``."""
_H_ITOP = 11

# state layout of one wheel row
_S_EPREV = 0  # slip error at the previous sample [-]
_S_IPREV = 1  # the integrated (lag-free) current i_d at the previous sample [A]
_S_STARTED = 2  # 1.0 once engaged (bumpless), else 0.0
_N_STATE = 3


@numba.cfunc(KERNEL_SIGNATURE, cache=True)
def fuzzy_kernel(g, s, m):  # type: ignore[no-untyped-def]
    """Incremental fuzzy slip control, one wheel, one control sample (numba cfunc).

    ``i_d = clip(i_d + Ku F dt, 0, demand)``, command ``clip(i_d + T_a(i_d) Ku F, 0, demand)``.
    ``g`` row: ``[Ke, Kde, Ku, n_e, n_de, e_lo, e_hi, de_lo, de_hi, v_ref, engage, i_top,
    T_a table (N_LEAD), values (n_e*n_de)...]``;
    ``s`` row: ``[e_prev, i_prev, started]``; ``m``: measurement vector (``M_*``).
    Returns the coil-current command [A] in ``[0, demand]``.
    """
    hdr = numba.carray(g, (N_HEADER,))
    n_e = int(hdr[3])
    n_de = int(hdr[4])
    gains = numba.carray(g, (N_HEADER + n_e * n_de,))
    values = gains[N_HEADER:].reshape((n_e, n_de))
    st = numba.carray(s, (_N_STATE,))
    meas = numba.carray(m, (N_MEAS,))

    demand = meas[M_DEMAND]
    upper = max(demand, 0.0)
    e = meas[M_SLIP_REF] - meas[M_SLIP]
    if meas[M_ACTIVE] == 0.0:
        # ABS off: pass the driver's demand through and track it, so the next engagement
        # (which initialises from the measured current anyway) starts from a sane state
        st[_S_IPREV] = upper
        st[_S_EPREV] = e
        st[_S_STARTED] = 0.0
        return demand
    if meas[M_FIRST] == 1.0:
        st[_S_STARTED] = 0.0
    if st[_S_STARTED] == 0.0:
        if meas[M_SLIP] < hdr[10] * meas[M_SLIP_REF]:
            st[_S_IPREV] = upper
            st[_S_EPREV] = e
            return demand  # not engaged yet: the driver brakes
        # bumpless transfer: continue from the current the coil actually carries
        st[_S_IPREV] = min(max(meas[M_CURRENT], 0.0), upper)
        st[_S_EPREV] = e
        st[_S_STARTED] = 1.0
    ku = hdr[2]
    if hdr[9] > 0.0:
        v = min(max(meas[M_V], SCHEDULE_SPEED_RANGE[0]), SCHEDULE_SPEED_RANGE[1])
        ku = ku * v / hdr[9]
    dt = meas[M_DT]
    de = (e - st[_S_EPREV]) / dt if dt > 0.0 else 0.0
    u = surface_lookup(values, hdr[5], hdr[6], hdr[7], hdr[8], hdr[0] * e, hdr[1] * de)
    i_prev = st[_S_IPREV]
    if not (u == u and dt > 0.0):  # NaN slip: hold the lag-free current, keep the state
        return min(max(i_prev, 0.0), upper)
    # the integrated current i_d stays in the actuator range (anti-windup); the lead
    # T_a di_d/dt = T_a Ku F on top of it, bounded by T_a Ku, cancels the actuator lag
    i_new = min(max(i_prev + ku * u * dt, 0.0), upper)
    st[_S_EPREV] = e
    st[_S_IPREV] = i_new
    # the actuator's lag at the current aimed at (linear in the table, held beyond it)
    x = i_new / hdr[_H_ITOP] * (N_LEAD - 1) if hdr[_H_ITOP] > 0.0 else 0.0
    k = min(int(x), N_LEAD - 2)
    f = min(x - k, 1.0)
    t_a = (1.0 - f) * hdr[12 + k] + f * hdr[13 + k]
    return min(max(i_new + t_a * ku * u, 0.0), upper)


def _per_wheel(name: str, value: float | Sequence[float], n_wheels: int) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(value, dtype=np.float64))
    if arr.ndim != 1 or arr.size not in (1, n_wheels):
        raise InputError(
            f"{name} must be a float or a sequence of {n_wheels} per-wheel values, "
            f"got shape {np.shape(value)}"
        )
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        raise InputError(f"{name} must be finite and > 0, got {value!r}")
    return np.broadcast_to(arr, (n_wheels,)).copy()


def _per_wheel_nonneg(name: str, value: float | Sequence[float], n_wheels: int) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(value, dtype=np.float64))
    if arr.ndim != 1 or arr.size not in (1, n_wheels):
        raise InputError(
            f"{name} must be a float or a sequence of {n_wheels} per-wheel values, "
            f"got shape {np.shape(value)}"
        )
    return np.broadcast_to(arr, (n_wheels,)).copy()


def fuzzy_controller(
    surface: FuzzySurface,
    ke: float | Sequence[float],
    kde: float | Sequence[float],
    ku: float | Sequence[float],
    n_wheels: int = 1,
    *,
    v_ref: float = 0.0,
    engage: float = 0.0,
    lead: float | Sequence[float] | np.ndarray = 0.0,
    lead_top: float | Sequence[float] = 1.0,
) -> Controller:
    """Fuzzy slip controller: scaling gains around a compiled Mamdani surface.

    The scaling gains map physical signals onto the normalised universe [-1, 1]:

    - ``ke`` [1/slip]: ``e_norm = ke * (slip_ref - slip)``; the error saturates at
      ``|slip_ref - slip| = 1/ke``.
    - ``kde`` [s/slip]: ``de_norm = kde * d(e)/dt``, slip-error rate in [1/s]; saturation at
      ``1/kde`` per second.
    - ``ku`` [A/s]: the command rate, ``di/dt = ku * F(e_norm, de_norm)``; ``ku`` is the
      fastest the command may ramp.

    The fuzzy surface sets the rate of a lag-free current ``i_d``,
    ``i_d[k] = clip(i_d[k-1] + ku * F * dt, 0, demand)`` (incremental, integral action,
    anti-windup by clipping the stored current), and the command leads it by the actuator's
    lag ``T_a``: ``i[k] = clip(i_d[k] + T_a * ku * F, 0, demand)``, i.e.
    ``i = (1 + T_a s) i_d`` for small signals, which cancels an actuator ``1 / (T_a s + 1)``
    (``lead = 0``: ``i = i_d``). ``T_a`` may depend on the current (a coil's incremental
    inductance falls as its circuit saturates): it is then a table over ``[0, lead_top]``
    read at ``i_d``. On the first active sample
    (``M_FIRST``) it starts from the measured coil current (bumpless) with zero error rate;
    while ABS is inactive it returns the driver's demand.

    Parameters
    ----------
    surface : FuzzySurface
        From :func:`compile_surface`.
    ke, kde, ku : float or sequence of float, length n_wheels
        Scaling gains (> 0), shared or per wheel.
    n_wheels : int
        Number of wheels (1 for a quarter car, 2 for a motorcycle).
    v_ref : float
        Reference speed of the ``Ku`` schedule ``Ku v / v_ref`` [m/s]; 0 (default): none.
    engage : float
        Engage once the slip reaches ``engage x slip_ref`` [-] (default 0: at once).
    lead : float, sequence of float (n_wheels) or array_like, shape (n_wheels, N_LEAD)
        ``T_a``, the actuator lag the command leads by [s] (>= 0; default 0: no lead):
        one per wheel, or per wheel a table at ``N_LEAD`` currents evenly spaced on
        ``[0, lead_top]``.
    lead_top : float or sequence of float, length n_wheels
        Current of the table's last point [A] (> 0).

    Returns
    -------
    controller : Controller
        Name ``"fuzzy"``, gains shape ``(n_wheels, N_HEADER + n_e * n_de)``, state shape
        ``(n_wheels, 3)`` = ``[e_prev, i_prev, started]``.
    """
    if not isinstance(surface, FuzzySurface):
        raise TypeError(
            f"surface must be a FuzzySurface (from compile_surface), got {type(surface).__name__}"
        )
    if isinstance(n_wheels, bool) or not isinstance(n_wheels, int | np.integer) or n_wheels < 1:
        raise InputError(f"n_wheels must be an integer >= 1, got {n_wheels!r}")
    n_wheels = int(n_wheels)
    ke_w = _per_wheel("ke", ke, n_wheels)
    kde_w = _per_wheel("kde", kde, n_wheels)
    ku_w = _per_wheel("ku", ku, n_wheels)
    for name, val in (("v_ref", v_ref), ("engage", engage)):
        if not (isinstance(val, int | float) and np.isfinite(val) and val >= 0):
            raise InputError(f"{name} must be finite and >= 0, got {val!r}")
    arr = np.asarray(lead, dtype=np.float64)
    if arr.ndim == 2:
        if arr.shape != (n_wheels, N_LEAD):
            raise InputError(
                f"a lead table must have shape ({n_wheels}, {N_LEAD}), got {arr.shape}"
            )
        lead_w = arr.copy()
    else:
        lead_w = np.repeat(_per_wheel_nonneg("lead", lead, n_wheels)[:, None], N_LEAD, axis=1)
    if not (np.all(np.isfinite(lead_w)) and np.all(lead_w >= 0.0)):
        raise InputError(f"lead must be finite and >= 0, got {lead!r}")
    top_w = _per_wheel("lead_top", lead_top, n_wheels)
    n_e, n_de = surface.shape
    header = np.column_stack(
        [
            ke_w,
            kde_w,
            ku_w,
            np.full(n_wheels, n_e),
            np.full(n_wheels, n_de),
            np.full(n_wheels, surface.e_grid[0]),
            np.full(n_wheels, surface.e_grid[-1]),
            np.full(n_wheels, surface.de_grid[0]),
            np.full(n_wheels, surface.de_grid[-1]),
            np.full(n_wheels, float(v_ref)),
            np.full(n_wheels, float(engage)),
            top_w,
            lead_w,
        ]
    )
    gains = np.hstack([header, np.tile(surface.values.ravel(), (n_wheels, 1))])
    info = {
        "ke": ke_w.tolist(),  # [1/slip]
        "kde": kde_w.tolist(),  # [s/slip]
        "ku": ku_w.tolist(),  # [A/s]
        "grid": (n_e, n_de),
        "rule_table": rule_table_to_rows(surface.rule_table),
        "v_ref": float(v_ref),  # [m/s], 0: no schedule
        "engage": float(engage),
        "lead": lead_w.tolist(),  # [s] at N_LEAD currents on [0, lead_top]
        "lead_top": top_w.tolist(),  # [A]
        "law": "incremental: i_d += ku * F(ke*e, kde*de) * dt, i = i_d + lead * ku * F, "
        "both clipped to [0, demand]",
    }
    return Controller(
        name="fuzzy",
        gains=gains,
        initial_state=np.zeros((n_wheels, _N_STATE)),
        kernel=fuzzy_kernel,
        info=info,
    )
