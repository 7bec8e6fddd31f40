"""Fuzzy-logic (Mamdani) slip controller, compiled to a 2-D lookup surface.

The rule base (:mod:`mrabs_ctrl.controllers.fuzzy_rules`, re-exported here) is a classic
two-input Mamdani system built with scikit-fuzzy (:mod:`skfuzzy.control`): normalised slip
error ``e`` and its rate ``de`` in, normalised current increment ``du`` out, seven triangular
terms each (NB NM NS ZE PS PM PB), min for AND, max aggregation and centroid
defuzzification. A two-input Mamdani system is exactly a static map ``du = F(e, de)``, so it
is evaluated once with scikit-fuzzy's own ``ControlSystemSimulation.compute()`` on a grid
(:func:`compile_surface`) and interpolated bilinearly in the compiled loop
(:func:`surface_lookup`, :func:`fuzzy_kernel`) — about a microsecond instead of milliseconds
per evaluation (SPEC §8).

The control law per wheel and control sample (sample time ``dt``) is incremental ::

    e      = slip_ref - slip                      (positive: slip too low -> brake harder)
    de     = (e - e_prev) / dt
    u_norm = F(Ke * e, Kde * de)                  in [-1, 1]
    i      = clip(i_prev + Ku * u_norm * dt, 0, demand)

so the fuzzy surface sets the *rate* of the coil-current command. Optionally the rate is
scheduled with the body speed, ``Ku(v) = Ku clip(v, 1, 60 m/s) / v_ref`` (the slip plant's
gain falls like ``1/v``), and the controller engages only once the slip reaches
``engage x slip_ref`` (until then the driver's demand passes through). This integral-like action
gives zero steady-state slip error, and because the stored command is clipped to the actuator
range the state never winds up.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from mrabs_ctrl.controllers.fuzzy_rules import (
    N_UNIVERSE,
    RULE_TABLE,
    TERMS,
    UNIVERSE,
    build_fuzzy_system,
    evaluate_skfuzzy,
    rule_table_from_rows,
    rule_table_to_rows,
    validate_table,
)
from mrabs_ctrl.controllers.protocol import (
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

__all__ = [
    "DEFAULT_N_GRID",
    "N_HEADER",
    "N_UNIVERSE",
    "RULE_TABLE",
    "TERMS",
    "UNIVERSE",
    "FuzzySurface",
    "build_fuzzy_system",
    "compile_surface",
    "evaluate_skfuzzy",
    "fuzzy_controller",
    "fuzzy_kernel",
    "rule_table_from_rows",
    "rule_table_to_rows",
    "surface_lookup",
]

DEFAULT_N_GRID = 97
"""Default surface grid points per axis (step 1/48 on [-1, 1], 16 cells per term spacing).

The min (AND) operator puts slope discontinuities of the surface along the diagonals of each
term cell; a bilinear patch cannot follow a diagonal kink, so the interpolation error falls only
like the grid step. Measured max deviation from scikit-fuzzy over 1,000 random points (four
seeds): 0.021 at 61, 0.017 at 73, 0.012 at 85, 0.009 at 97 points per axis; 97 keeps a 2x
margin below 1 % of the output range (0.02)."""

N_HEADER = 11
"""Length of the gains-row header
``[Ke, Kde, Ku, n_e, n_de, e_lo, e_hi, de_lo, de_hi, v_ref, engage]``."""

SCHEDULE_SPEED_RANGE = (1.0, 60.0)
"""Clip of the body speed in the ``Ku`` schedule [m/s]."""

# state layout of one wheel row
_S_EPREV = 0  # slip error at the previous sample [-]
_S_IPREV = 1  # command at the previous sample [A]
_S_STARTED = 2  # 1.0 once engaged (bumpless), else 0.0
_N_STATE = 3


# --- compiled surface --------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class FuzzySurface:
    """The Mamdani map ``du = F(e, de)`` sampled on a uniform grid.

    Parameters
    ----------
    e_grid : ndarray, shape (n_e,)
        Uniform grid of the normalised error [-].
    de_grid : ndarray, shape (n_de,)
        Uniform grid of the normalised error rate [-].
    values : ndarray, shape (n_e, n_de)
        ``values[i, j] = F(e_grid[i], de_grid[j])``, normalised output [-] (read-only).
    rule_table : tuple of tuple of int, shape (7, 7)
        The rule table it was compiled from.
    compile_time : float
        Wall time scikit-fuzzy took to evaluate the grid [s].
    """

    e_grid: np.ndarray
    de_grid: np.ndarray
    values: np.ndarray
    rule_table: tuple[tuple[int, ...], ...]
    compile_time: float

    def __post_init__(self) -> None:
        for name in ("e_grid", "de_grid", "values"):
            a = np.ascontiguousarray(getattr(self, name), dtype=np.float64)
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        if self.values.shape != (self.e_grid.size, self.de_grid.size):
            raise ValueError(
                f"surface values have shape {self.values.shape}, expected "
                f"({self.e_grid.size}, {self.de_grid.size}) from the grids"
            )
        for name in ("e_grid", "de_grid"):
            g = getattr(self, name)
            if g.size < 2 or not np.allclose(np.diff(g), (g[-1] - g[0]) / (g.size - 1)):
                raise ValueError(f"surface {name} must be uniform with at least 2 points")

    @property
    def shape(self) -> tuple[int, int]:
        """Grid size ``(n_e, n_de)``."""
        return (int(self.e_grid.size), int(self.de_grid.size))

    def __call__(self, e: Any, de: Any) -> np.ndarray:
        """Bilinear interpolation at ``(e, de)`` (arrays broadcast), inputs clipped."""
        e_b, de_b = np.broadcast_arrays(np.asarray(e, float), np.asarray(de, float))
        return _lookup_many(
            self.values,
            self.e_grid[0],
            self.e_grid[-1],
            self.de_grid[0],
            self.de_grid[-1],
            np.ascontiguousarray(e_b.ravel()),
            np.ascontiguousarray(de_b.ravel()),
        ).reshape(e_b.shape)


def compile_surface(rule_table: Any = RULE_TABLE, n_grid: int = DEFAULT_N_GRID) -> FuzzySurface:
    """Sample the Mamdani system on an ``n_grid`` x ``n_grid`` grid of [-1, 1]^2.

    The values come from scikit-fuzzy's ``ControlSystemSimulation.compute()`` itself
    (:func:`evaluate_skfuzzy`, array inputs). Surfaces are cached per (rule table, grid) in
    the process, so building many controllers compiles once.

    Accuracy: with the default 97 x 97 grid (step 1/48; grid lines on every term vertex)
    bilinear interpolation differs from scikit-fuzzy by at most ~0.009 — 0.45 % of the output
    range 2 — at 1,000 seeded random points (see :data:`DEFAULT_N_GRID`). Compilation costs
    about 0.5 ms per grid point in scikit-fuzzy, ~5 s for the default grid, once per process.

    Parameters
    ----------
    rule_table : array_like of int, shape (7, 7)
        Rule table (see :data:`RULE_TABLE`).
    n_grid : int
        Grid points per axis, >= 2. Choosing ``n_grid - 1`` a multiple of 6 puts grid lines
        on the term vertices.

    Returns
    -------
    surface : FuzzySurface
        Shared, read-only (cached) surface.
    """
    table = validate_table(rule_table)
    if isinstance(n_grid, bool) or not isinstance(n_grid, int | np.integer) or n_grid < 2:
        raise ValueError(f"n_grid must be an integer >= 2, got {n_grid!r}")
    return _compile_cached(table, int(n_grid))


@functools.lru_cache(maxsize=16)
def _compile_cached(table: tuple[tuple[int, ...], ...], n_grid: int) -> FuzzySurface:
    grid = np.linspace(UNIVERSE[0], UNIVERSE[1], n_grid)
    e_mesh, de_mesh = np.meshgrid(grid, grid, indexing="ij")
    t0 = time.perf_counter()
    values = evaluate_skfuzzy(e_mesh, de_mesh, table)
    elapsed = time.perf_counter() - t0
    return FuzzySurface(grid, grid.copy(), values, table, elapsed)


@numba.njit(cache=True)
def surface_lookup(
    values: np.ndarray,
    e_lo: float,
    e_hi: float,
    de_lo: float,
    de_hi: float,
    e: float,
    de: float,
) -> float:
    """Bilinear interpolation of a fuzzy surface on a uniform grid (compiled).

    Inputs are clipped to the universe ``[e_lo, e_hi] x [de_lo, de_hi]`` first: a fuzzy
    controller saturates its normalised inputs (beyond the outermost term vertex the
    memberships no longer change), so the edge values hold outside the grid. A NaN input
    gives NaN; the index is never out of bounds.

    Parameters
    ----------
    values : ndarray, shape (n_e, n_de)
        Surface samples on ``linspace(e_lo, e_hi, n_e) x linspace(de_lo, de_hi, n_de)``.
    e_lo, e_hi, de_lo, de_hi : float
        Grid bounds [-].
    e, de : float
        Query point [-].

    Returns
    -------
    u : float
        Interpolated value [-].
    """
    if not (e == e and de == de):
        return np.nan
    n_e, n_de = values.shape
    e = min(max(e, e_lo), e_hi)
    de = min(max(de, de_lo), de_hi)
    x = (e - e_lo) / (e_hi - e_lo) * (n_e - 1)
    y = (de - de_lo) / (de_hi - de_lo) * (n_de - 1)
    i = min(int(x), n_e - 2)
    j = min(int(y), n_de - 2)
    tx = x - i
    ty = y - j
    v00 = values[i, j]
    v01 = values[i, j + 1]
    v10 = values[i + 1, j]
    v11 = values[i + 1, j + 1]
    return (1.0 - tx) * ((1.0 - ty) * v00 + ty * v01) + tx * ((1.0 - ty) * v10 + ty * v11)


@numba.njit(cache=True)
def _lookup_many(
    values: np.ndarray,
    e_lo: float,
    e_hi: float,
    de_lo: float,
    de_hi: float,
    e: np.ndarray,
    de: np.ndarray,
) -> np.ndarray:
    out = np.empty(e.size)
    for k in range(e.size):
        out[k] = surface_lookup(values, e_lo, e_hi, de_lo, de_hi, e[k], de[k])
    return out


# --- kernel ------------------------------------------------------------------------------------
@numba.cfunc(KERNEL_SIGNATURE, cache=True)
def fuzzy_kernel(g, s, m):  # type: ignore[no-untyped-def]
    """Incremental fuzzy slip control, one wheel, one control sample (numba cfunc).

    ``g`` row: ``[Ke, Kde, Ku, n_e, n_de, e_lo, e_hi, de_lo, de_hi, v_ref, engage,
    values (n_e*n_de)...]``;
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
    if u == u and dt > 0.0:
        i_new = i_prev + ku * u * dt
    else:  # NaN slip: hold the command, do not corrupt the state
        i_new = i_prev
    i_new = min(max(i_new, 0.0), upper)
    if e == e:
        st[_S_EPREV] = e
    st[_S_IPREV] = i_new
    return i_new


def _per_wheel(name: str, value: float | Sequence[float], n_wheels: int) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(value, dtype=np.float64))
    if arr.ndim != 1 or arr.size not in (1, n_wheels):
        raise ValueError(
            f"{name} must be a float or a sequence of {n_wheels} per-wheel values, "
            f"got shape {np.shape(value)}"
        )
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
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
) -> Controller:
    """Fuzzy slip controller: scaling gains around a compiled Mamdani surface.

    The scaling gains map physical signals onto the normalised universe [-1, 1]:

    - ``ke`` [1/slip]: ``e_norm = ke * (slip_ref - slip)``; the error saturates at
      ``|slip_ref - slip| = 1/ke``.
    - ``kde`` [s/slip]: ``de_norm = kde * d(e)/dt``, slip-error rate in [1/s]; saturation at
      ``1/kde`` per second.
    - ``ku`` [A/s]: the command rate, ``di/dt = ku * F(e_norm, de_norm)``; ``ku`` is the
      fastest the command may ramp.

    The command is ``i[k] = clip(i[k-1] + ku * F * dt, 0, demand)`` (incremental, integral
    action, anti-windup by clipping the stored command). On the first active sample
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
        raise ValueError(f"n_wheels must be an integer >= 1, got {n_wheels!r}")
    n_wheels = int(n_wheels)
    ke_w = _per_wheel("ke", ke, n_wheels)
    kde_w = _per_wheel("kde", kde, n_wheels)
    ku_w = _per_wheel("ku", ku, n_wheels)
    for name, val in (("v_ref", v_ref), ("engage", engage)):
        if not (isinstance(val, int | float) and np.isfinite(val) and val >= 0):
            raise ValueError(f"{name} must be finite and >= 0, got {val!r}")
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
        "law": "incremental: i += ku * F(ke*e, kde*de) * dt, clipped to [0, demand]",
    }
    return Controller(
        name="fuzzy",
        gains=gains,
        initial_state=np.zeros((n_wheels, _N_STATE)),
        kernel=fuzzy_kernel,
        info=info,
    )
