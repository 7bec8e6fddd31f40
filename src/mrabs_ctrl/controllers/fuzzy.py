"""Fuzzy-logic (Mamdani) slip controller, compiled to a 2-D lookup surface.

The rule base is a classic two-input Mamdani system built with scikit-fuzzy
(:mod:`skfuzzy.control`): normalised slip error ``e`` and its rate ``de`` in, normalised
current increment ``du`` out, seven triangular terms each (NB NM NS ZE PS PM PB), min for AND,
max aggregation and centroid defuzzification. A two-input Mamdani system is exactly a static
map ``du = F(e, de)``, so it is evaluated once with scikit-fuzzy's own
``ControlSystemSimulation.compute()`` on a grid (:func:`compile_surface`) and interpolated
bilinearly in the compiled loop (:func:`surface_lookup`, :func:`fuzzy_kernel`) — about a
microsecond instead of milliseconds per evaluation (SPEC §8).

The control law per wheel and control sample (sample time ``dt``) is incremental ::

    e      = slip_ref - slip                      (positive: slip too low -> brake harder)
    de     = (e - e_prev) / dt
    u_norm = F(Ke * e, Kde * de)                  in [-1, 1]
    i      = clip(i_prev + Ku * u_norm * dt, 0, demand)

so the fuzzy surface sets the *rate* of the coil-current command. This integral-like action
gives zero steady-state slip error, and because the stored command is clipped to the actuator
range the state never winds up.
"""

from __future__ import annotations

import functools
import time
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from mrabs_ctrl.controllers.protocol import (
    KERNEL_SIGNATURE,
    M_ACTIVE,
    M_CURRENT,
    M_DEMAND,
    M_DT,
    M_FIRST,
    M_SLIP,
    M_SLIP_REF,
    N_MEAS,
    Controller,
)

__all__ = [
    "DEFAULT_N_GRID",
    "N_HEADER",
    "RULE_TABLE",
    "TERMS",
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

TERMS: tuple[str, ...] = ("NB", "NM", "NS", "ZE", "PS", "PM", "PB")
"""Linguistic term names, index 0 (negative big) to 6 (positive big)."""

_N_TERMS = len(TERMS)
_CENTER = _N_TERMS // 2

RULE_TABLE: tuple[tuple[int, ...], ...] = tuple(
    tuple(min(max(i + j - _CENTER, 0), _N_TERMS - 1) for j in range(_N_TERMS))
    for i in range(_N_TERMS)
)
"""The classic 49-rule table (MacVicar-Whelan diagonal form), ``RULE_TABLE[i][j]``.

Row ``i`` is the term of ``e``, column ``j`` the term of ``de``, the entry the index into
:data:`TERMS` of the output ``du``: ``clip(i + j - 3, 0, 6)``. It is odd-symmetric,
``T[6-i][6-j] = 6 - T[i][j]``, so the surface satisfies ``F(-e, -de) = -F(e, de)``. As rows of a
TOML design file (:func:`rule_table_to_rows`)::

    "NB NB NB NB NM NS ZE"   # e = NB
    "NB NB NB NM NS ZE PS"
    "NB NB NM NS ZE PS PM"
    "NB NM NS ZE PS PM PB"   # e = ZE
    "NM NS ZE PS PM PB PB"
    "NS ZE PS PM PB PB PB"
    "ZE PS PM PB PB PB PB"   # e = PB
"""

UNIVERSE: tuple[float, float] = (-1.0, 1.0)
"""Universe of discourse of ``e``, ``de`` and ``du`` (normalised) [-]."""

N_UNIVERSE = 151
"""Points of scikit-fuzzy's discretised universes (step 1/75). ``N_UNIVERSE - 1`` is a multiple
of 6, so every triangle vertex (spacing 1/3) lies on the universe and the memberships are exact;
the output centroid is a sum with step 1/75 (301 points change the surface by < 1e-3 and cost
25 % more compile time)."""

DEFAULT_N_GRID = 97
"""Default surface grid points per axis (step 1/48 on [-1, 1], 16 cells per term spacing).

The min (AND) operator puts slope discontinuities of the surface along the diagonals of each
term cell; a bilinear patch cannot follow a diagonal kink, so the interpolation error falls only
like the grid step. Measured max deviation from scikit-fuzzy over 1,000 random points (four
seeds): 0.021 at 61, 0.017 at 73, 0.012 at 85, 0.009 at 97 points per axis; 97 keeps a 2x
margin below 1 % of the output range (0.02)."""

N_HEADER = 9
"""Length of the gains-row header ``[Ke, Kde, Ku, n_e, n_de, e_lo, e_hi, de_lo, de_hi]``."""

# state layout of one wheel row
_S_EPREV = 0  # slip error at the previous sample [-]
_S_IPREV = 1  # command at the previous sample [A]
_S_STARTED = 2  # 1.0 once initialised (bumpless), else 0.0
_N_STATE = 3


# --- rule table --------------------------------------------------------------------------------
def _validate_table(rule_table: Any) -> tuple[tuple[int, ...], ...]:
    """Return ``rule_table`` as a hashable 7x7 tuple of term indices, or raise ValueError."""
    try:
        arr = np.asarray(rule_table)
    except Exception as exc:  # ragged nested sequences
        raise ValueError(
            f"rule table must be a {_N_TERMS}x{_N_TERMS} array of term indices 0..6"
        ) from exc
    if arr.shape != (_N_TERMS, _N_TERMS):
        raise ValueError(
            f"rule table has shape {arr.shape}; give {_N_TERMS} rows (terms of e) of "
            f"{_N_TERMS} output-term indices (terms of de)"
        )
    if not np.issubdtype(arr.dtype, np.integer):
        if not np.issubdtype(arr.dtype, np.floating) or np.any(arr != np.round(arr)):
            raise ValueError("rule table entries must be integer term indices 0..6")
    bad = np.argwhere((arr < 0) | (arr > _N_TERMS - 1))
    if bad.size:
        i, j = bad[0]
        raise ValueError(
            f"rule table entry [{i}][{j}] = {arr[i, j]} is not a term index; use 0..6 "
            f"({' '.join(TERMS)})"
        )
    return tuple(tuple(int(v) for v in row) for row in arr)


def rule_table_to_rows(rule_table: Any = RULE_TABLE) -> list[str]:
    """Write a rule table as TOML-friendly rows of term names.

    Parameters
    ----------
    rule_table : array_like of int, shape (7, 7)
        Output-term indices; row = term of ``e``, column = term of ``de``.

    Returns
    -------
    rows : list of str, length 7
        One string per ``e`` term, e.g. ``"NB NB NB NB NM NS ZE"``.
    """
    table = _validate_table(rule_table)
    return [" ".join(TERMS[k] for k in row) for row in table]


def rule_table_from_rows(rows: Sequence[str]) -> tuple[tuple[int, ...], ...]:
    """Parse a rule table from rows of term names (the TOML design-file form).

    Parameters
    ----------
    rows : sequence of str, length 7
        Row ``i`` lists the output terms for ``e = TERMS[i]`` and ``de = NB ... PB``,
        separated by whitespace, e.g. ``"NB NB NB NM NS NS ZE"``. Case-insensitive.

    Returns
    -------
    rule_table : tuple of tuple of int, shape (7, 7)
        Output-term indices.

    Raises
    ------
    ValueError
        Naming the offending row (and term) if there are not 7 rows, a row does not have
        7 terms, or a term is not one of NB NM NS ZE PS PM PB.
    """
    if isinstance(rows, str) or not isinstance(rows, Sequence):
        raise ValueError(
            f"rule table must be a list of {_N_TERMS} strings (one per term of e), "
            f"got {type(rows).__name__}"
        )
    if len(rows) != _N_TERMS:
        raise ValueError(
            f"rule table has {len(rows)} rows; give {_N_TERMS}, one per term of e "
            f"({' '.join(TERMS)})"
        )
    table = []
    for i, row in enumerate(rows):
        where = f"rule table row {i} (e = {TERMS[i]})"
        if not isinstance(row, str):
            raise ValueError(f"{where} must be a string of {_N_TERMS} terms, got {row!r}")
        words = row.split()
        if len(words) != _N_TERMS:
            raise ValueError(
                f"{where} {row!r} has {len(words)} terms; give {_N_TERMS}, one per term of de"
            )
        indices = []
        for j, word in enumerate(words):
            name = word.upper()
            if name not in TERMS:
                raise ValueError(
                    f"{where}, column {j} (de = {TERMS[j]}): unknown term {word!r}; "
                    f"use one of {' '.join(TERMS)}"
                )
            indices.append(TERMS.index(name))
        table.append(tuple(indices))
    return tuple(table)


# --- scikit-fuzzy system -----------------------------------------------------------------------
@contextmanager
def _quiet_skfuzzy() -> Iterator[None]:
    """Silence, locally, the DeprecationWarning scikit-fuzzy 0.5 triggers under NumPy >= 2.4.

    skfuzzy passes three positional arguments to ``np.fmax``/``np.fmin``; only that warning,
    raised from skfuzzy's own modules, is ignored, and only inside this block.
    """
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=DeprecationWarning, module=r"skfuzzy(\.|$)")
        yield


def _variable(kind: str, label: str) -> Any:
    """A scikit-fuzzy Antecedent/Consequent on [-1, 1] with 7 uniform triangular terms."""
    import skfuzzy as fuzz
    from skfuzzy import control as ctrl

    universe = np.linspace(UNIVERSE[0], UNIVERSE[1], N_UNIVERSE)
    if kind == "antecedent":
        var = ctrl.Antecedent(universe, label)
    else:
        var = ctrl.Consequent(universe, label, defuzzify_method="centroid")
    centers = np.linspace(UNIVERSE[0], UNIVERSE[1], _N_TERMS)
    half = centers[1] - centers[0]
    for name, c in zip(TERMS, centers, strict=True):
        # outer terms are half-triangles at the universe edge (shoulder terms are not used:
        # the classic system is all-triangular)
        var[name] = fuzz.trimf(universe, [c - half, c, c + half])
    return var


def build_fuzzy_system(rule_table: Any = RULE_TABLE) -> Any:
    """Build the Mamdani slip-control rule base with scikit-fuzzy.

    Inputs ``e`` (normalised slip error, ``Ke * (slip_ref - slip)``) and ``de`` (normalised
    error rate, ``Kde * de/dt``) and output ``du`` (normalised current rate) all live on
    [-1, 1] with 7 triangular terms, centres ``-1, -2/3, ..., 1`` and half-width 1/3 (a
    partition of unity). Rule ``(i, j)``: IF e is TERMS[i] AND de is TERMS[j] THEN du is
    TERMS[rule_table[i][j]]. AND = min, implication = min (clipping), aggregation = max,
    defuzzification = centroid, :math:`du = \\int u\\,\\mu(u)\\,du / \\int \\mu(u)\\,du`
    (Mamdani & Assilian 1975; Lee 1990).

    Parameters
    ----------
    rule_table : array_like of int, shape (7, 7)
        Output-term indices, rows = terms of ``e``, columns = terms of ``de``.

    Returns
    -------
    system : skfuzzy.control.ControlSystem
        The rule base; evaluate it with ``skfuzzy.control.ControlSystemSimulation``.
    """
    table = _validate_table(rule_table)
    return _build_system_cached(table)


@functools.lru_cache(maxsize=8)
def _build_system_cached(table: tuple[tuple[int, ...], ...]) -> Any:
    from skfuzzy import control as ctrl

    with _quiet_skfuzzy():
        e = _variable("antecedent", "e")
        de = _variable("antecedent", "de")
        du = _variable("consequent", "du")
        rules = [
            ctrl.Rule(e[TERMS[i]] & de[TERMS[j]], du[TERMS[table[i][j]]])
            for i in range(_N_TERMS)
            for j in range(_N_TERMS)
        ]
        return ctrl.ControlSystem(rules)


def evaluate_skfuzzy(e: Any, de: Any, rule_table: Any = RULE_TABLE) -> np.ndarray:
    """Evaluate the rule base with scikit-fuzzy's own ``ControlSystemSimulation.compute()``.

    scikit-fuzzy 0.5 accepts arrays: all points go through one ``compute()`` call (about
    1 ms per point; a scalar call costs tens of ms). Inputs outside [-1, 1] are clipped
    (skfuzzy's ``clip_to_bounds``).

    Parameters
    ----------
    e, de : array_like, same shape
        Normalised error and error rate [-].
    rule_table : array_like of int, shape (7, 7)
        Rule table.

    Returns
    -------
    du : ndarray, same shape as ``e``
        Normalised output [-].
    """
    from skfuzzy import control as ctrl

    e_arr = np.asarray(e, dtype=np.float64)
    de_arr = np.asarray(de, dtype=np.float64)
    if e_arr.shape != de_arr.shape:
        raise ValueError(f"e has shape {e_arr.shape} but de has {de_arr.shape}; give equal shapes")
    system = build_fuzzy_system(rule_table)
    # a fresh simulation per call: skfuzzy resets (with a UserWarning) when a simulation
    # switches between array and scalar inputs
    sim = ctrl.ControlSystemSimulation(system, clip_to_bounds=True)
    with _quiet_skfuzzy():
        sim.input["e"] = np.ascontiguousarray(e_arr.ravel())
        sim.input["de"] = np.ascontiguousarray(de_arr.ravel())
        sim.compute()
    return np.asarray(sim.output["du"], dtype=np.float64).reshape(e_arr.shape)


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
    table = _validate_table(rule_table)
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

    ``g`` row: ``[Ke, Kde, Ku, n_e, n_de, e_lo, e_hi, de_lo, de_hi, values (n_e*n_de)...]``;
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
    if meas[M_FIRST] == 1.0 or st[_S_STARTED] == 0.0:
        # bumpless transfer: continue from the current the coil actually carries
        st[_S_IPREV] = min(max(meas[M_CURRENT], 0.0), upper)
        st[_S_EPREV] = e
        st[_S_STARTED] = 1.0
    dt = meas[M_DT]
    de = (e - st[_S_EPREV]) / dt if dt > 0.0 else 0.0
    u = surface_lookup(values, hdr[5], hdr[6], hdr[7], hdr[8], hdr[0] * e, hdr[1] * de)
    i_prev = st[_S_IPREV]
    if u == u and dt > 0.0:
        i_new = i_prev + hdr[2] * u * dt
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

    Returns
    -------
    controller : Controller
        Name ``"fuzzy"``, gains shape ``(n_wheels, 9 + n_e * n_de)``, state shape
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
        ]
    )
    gains = np.hstack([header, np.tile(surface.values.ravel(), (n_wheels, 1))])
    info = {
        "ke": ke_w.tolist(),  # [1/slip]
        "kde": kde_w.tolist(),  # [s/slip]
        "ku": ku_w.tolist(),  # [A/s]
        "grid": (n_e, n_de),
        "rule_table": rule_table_to_rows(surface.rule_table),
        "law": "incremental: i += ku * F(ke*e, kde*de) * dt, clipped to [0, demand]",
    }
    return Controller(
        name="fuzzy",
        gains=gains,
        initial_state=np.zeros((n_wheels, _N_STATE)),
        kernel=fuzzy_kernel,
        info=info,
    )
