"""The crossover search of the slip controllers' designs.

The crossover is derived from the linear model (docs/model.md#linearised-wheel-slip-dynamics),
not tuned: the fastest ``w_c`` whose loops
meet the margin spec. :func:`search_crossover` takes the two predicates a design supplies
(``tunable``: the controller can place its crossover there; ``meets``: the loops meet the
spec) and finds the top of the tunable range by bisection, then steps down until the spec
holds and bisects that last step. Used by :func:`~mrabs_ctrl.controllers.pid.design_pid`
and :func:`~mrabs_ctrl.controllers.fuzzy.design_fuzzy`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

__all__ = ["SEARCH_RANGE", "SEARCH_STEP", "SEARCH_TOLERANCE", "search_crossover"]

SEARCH_STEP = 1.25
"""Step-down ratio of the crossover search below the top of its range [-]."""
SEARCH_TOLERANCE = 0.01
"""Relative width to which the search bisects the fastest feasible crossover [-]."""
SEARCH_RANGE = (0.1, 2000.0)
"""Crossovers the search considers [rad/s] (below the 1 ms hold's Nyquist band edge)."""


def search_crossover(
    tunable: Callable[[float], bool],
    meets: Callable[[float], bool],
    *,
    lo: float = SEARCH_RANGE[0],
    hi: float = SEARCH_RANGE[1],
    step: float = SEARCH_STEP,
    tol: float = SEARCH_TOLERANCE,
) -> tuple[float | None, float | None]:
    """The fastest crossover in ``[lo, hi]`` [rad/s] whose loops meet the margin spec.

    Parameters
    ----------
    tunable : callable
        ``tunable(w_c)``: the controller can place the crossover at ``w_c`` with its target
        phase margin at the design point (monotone: the plant's phase lag grows with ``w_c``).
    meets : callable
        ``meets(w_c)``: every loop meets PM / GM at the design point and over the grid.
    lo, hi : float
        Search range [rad/s].
    step, tol : float
        Step-down ratio and relative bisection width [-].

    Returns
    -------
    (w_c, top) : tuple of float or None
        ``w_c``: the fastest feasible crossover (None: none in range); ``top``: the fastest
        tunable crossover (None: not even ``lo`` is tunable).
    """
    if not tunable(lo):
        return None, None
    top = hi
    if not tunable(hi):
        a, b = lo, hi
        while b / a > 1.0 + tol:  # bisection in log w_c
            m = math.sqrt(a * b)
            a, b = (m, b) if tunable(m) else (a, m)
        top = a
    w, above = top, None
    while not meets(w):
        above, w = w, w / step
        if w < lo:
            return None, top
    if above is None:
        return w, top
    a, b = w, above  # a meets the spec, b does not
    while b / a > 1.0 + tol:
        m = math.sqrt(a * b)
        a, b = (m, b) if meets(m) else (a, m)
    return a, top
