"""Fuzzy-logic (Mamdani) slip controller, compiled to a 2-D lookup surface.

The rule base (:mod:`~mrabs_ctrl.controllers.fuzzy.rules`) is a classic
two-input Mamdani system built with scikit-fuzzy (:mod:`skfuzzy.control`): normalised slip
error ``e`` and its rate ``de`` in, normalised current increment ``du`` out, seven triangular
terms each (NB NM NS ZE PS PM PB), min for AND, max aggregation and centroid
defuzzification. A two-input Mamdani system is exactly a static map ``du = F(e, de)``, so it
is evaluated once with scikit-fuzzy's own ``ControlSystemSimulation.compute()`` on a grid
(:func:`compile_surface`) and interpolated bilinearly in the compiled loop
(:func:`surface_lookup`, :func:`fuzzy_kernel`) — about a microsecond instead of milliseconds
per evaluation.

The control law per wheel and control sample (sample time ``dt``) is incremental ::

    e      = slip_ref - slip                      (positive: slip too low -> brake harder)
    de     = (e - e_prev) / dt
    u_norm = F(Ke * e, Kde * de)                  in [-1, 1]
    i_d    = clip(i_d_prev + Ku * u_norm * dt, 0, demand)
    i      = clip(i_d + T_a(i_d) * Ku * u_norm, 0, demand)

so the fuzzy surface sets the *rate* of a lag-free current ``i_d``, and the command leads it
by the actuator's lag: ``i = (1 + T_a s) i_d`` for small signals cancels the coil's
``1 / (T_a s + 1)`` (docs/model.md#magnetic-circuit), read at ``i_d`` from a table of the
coil's lag over the current (its incremental inductance falls as the circuit saturates). The
lead is bounded by ``T_a Ku`` (``|F| <= 1``). Optionally the rate is scheduled with the body
speed, ``Ku(v) = Ku clip(v, 1, 60 m/s) / v_ref`` (the slip plant's gain falls like ``1/v``),
and the controller engages only once the slip reaches ``engage x slip_ref`` (until then the
driver's demand passes through). This integral-like action gives zero steady-state slip
error, and because the stored current is clipped to the actuator range the state never
winds up.

Modules, each importing only those above it: :mod:`~.rules` (scikit-fuzzy) <-
:mod:`~.surface` <- :mod:`~.kernel` and :mod:`~.cache` (the on-disk surface cache) <-
:mod:`~.actuator` (the coil's lag and slew bandwidth) <- :mod:`~.record`
(:class:`FuzzyDesign`, its design-file schema and controller) <-
:mod:`~.design` (:func:`design_fuzzy`, tuned on the linear slip model).
"""

from __future__ import annotations

from .actuator import SWING_FRACTION, lead_table, lead_time, slew_bandwidth
from .cache import load_surface
from .design import INTEGRAL_RATIO, design_fuzzy, fuzzy_slip_controller, surface_slopes
from .kernel import N_HEADER, N_LEAD, fuzzy_controller, fuzzy_kernel
from .record import DEFAULT_ENGAGE, FuzzyDesign, fuzzy_from_design
from .rules import (
    N_UNIVERSE,
    RULE_TABLE,
    TERMS,
    UNIVERSE,
    build_fuzzy_system,
    evaluate_skfuzzy,
    rule_table_from_rows,
    rule_table_to_rows,
)
from .surface import DEFAULT_N_GRID, FuzzySurface, compile_surface, surface_lookup

__all__ = [
    "DEFAULT_ENGAGE",
    "DEFAULT_N_GRID",
    "INTEGRAL_RATIO",
    "N_HEADER",
    "N_LEAD",
    "N_UNIVERSE",
    "RULE_TABLE",
    "SWING_FRACTION",
    "TERMS",
    "UNIVERSE",
    "FuzzyDesign",
    "FuzzySurface",
    "build_fuzzy_system",
    "compile_surface",
    "design_fuzzy",
    "evaluate_skfuzzy",
    "fuzzy_controller",
    "fuzzy_from_design",
    "fuzzy_kernel",
    "fuzzy_slip_controller",
    "lead_table",
    "lead_time",
    "load_surface",
    "rule_table_from_rows",
    "rule_table_to_rows",
    "slew_bandwidth",
    "surface_lookup",
    "surface_slopes",
]
