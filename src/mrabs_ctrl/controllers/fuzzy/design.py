"""Design of the fuzzy slip controller: scaling gains from the linear slip model and its coil.

The fuzzy law (:mod:`mrabs_ctrl.controllers.fuzzy`) is incremental with a lead,
``di_d/dt = Ku F(Ke e, Kde de/dt)``, ``i = i_d + T_a di_d/dt``. About the origin the surface
is ``F ~ s_e e_n + s_de de_n`` (slopes ``s_e``, ``s_de`` of the compiled surface at 0), so
for small signals the controller is a PI law in current followed by the lead ::

    i = (1 + T_a s) (K_P + K_I / s) e,        K_I = Ku s_e Ke,   K_P = Ku s_de Kde

The linear model ``P(s)`` (command -> slip, docs/model.md#linearised-wheel-slip-dynamics)
carries the coil's lag ``1 / (T_a s + 1)`` (0.1-0.4 s on the derived coils, with the solid
steel's eddy secondary, docs/model.md#magnetic-circuit) and the ZOH's half-sample delay. The
tuning rule, per wheel, at the design point (speed ``v_d``, slip ``lam_d`` = 0.9 x the
road's peak slip):

1. ``T_a``: the linear model's actuator lag at the design point's equilibrium current
   (:func:`~.actuator.lead_time`): the lead's zero cancels the coil's pole, so the PI
   sees the slip dynamics and the delay only. The kernel follows the coil's lag over the
   current (:func:`~.actuator.lead_table`). Without the lead a PI-like law has no phase to
   spare on a slow coil (its crossover fell to 1.4-9 rad/s).
2. ``Ke = 1 / (1 - lam_d)``: the error universe [-1, 1] covers the whole slip range, so the
   normalised error reaches its edge only at a locked wheel (``e = lam_d - 1``) and the surface
   never saturates before the wheel does.
3. The small-signal PI is placed on ``(1 + T_a s) P(s)``: integral zero at
   ``w_c / alpha_f`` (``alpha_f`` = 2.5) and unit loop gain at ``w_c``::

       K_P = 1 / (|(1 + j w_c T_a) P(j w_c)| |1 + 1 / (j alpha_f)|),   K_I = K_P w_c / alpha_f

   Each wheel has its own crossover (:func:`~mrabs_ctrl.controllers.pid.search_crossover`):
   the fastest ``w_c`` up to the coil's slew bandwidth (:func:`~.actuator.slew_bandwidth`:
   the lead cancels the lag only while the supply voltage does not saturate) whose loop meets
   the floor :data:`PM_FLOOR` / :data:`GM_FLOOR_DB` at the design point. Where none meets
   the floor with ``alpha_f`` = 2.5, the integral zero moves further below crossover
   (:data:`INTEGRAL_RATIOS`, steps of 10^0.2) until one does (a PI's phase at crossover is
   ``-atan(1 / alpha_f)``); a wheel for which no ``alpha_f`` works raises
   :class:`~mrabs_ctrl.DesignError` naming it and the best margin found.
4. ``Ku = K_I / (s_e Ke)`` [A/s] and ``Kde = K_P / (Ku s_de)`` [s].

``Ku`` is scheduled with speed, ``Ku v / v_d`` (the plant gain falls like ``1/v``), as the
PID's gains are. The small-signal margins of ``L = (K_P + K_I/s)(1 + T_a s) P`` are reported.
The controller engages, as the PID does, when the slip first reaches ``engage x slip_ref``
— by default at 0.5, earlier than the PID's 0.8 (:data:`~.record.DEFAULT_ENGAGE`).

The surface comes from :func:`~mrabs_ctrl.controllers.fuzzy.cache.load_surface`: compiled by
scikit-fuzzy once per machine and cached on disk, so building the controller takes
milliseconds after the first time.
"""

from __future__ import annotations

from typing import Any

import control
import numpy as np

from ...analysis.loops import margins as loop_margins
from ...design.params import Design
from ...errors import DesignError
from ...linear.wheel_plant import wheel_plant
from ...tyre import Road, get_road
from ..defaults import DELAY_ORDER, SAMPLE_TIME
from ..pid.design import design_pid, search_crossover
from ..pid.search import SEARCH_RANGE
from ..protocol import Controller
from .actuator import lead_time, slew_bandwidth
from .cache import load_surface
from .record import DEFAULT_ENGAGE, FuzzyDesign, fuzzy_from_design
from .rules import RULE_TABLE, validate_table
from .surface import DEFAULT_N_GRID, FuzzySurface

__all__ = [
    "GM_FLOOR_DB",
    "INTEGRAL_RATIO",
    "INTEGRAL_RATIOS",
    "PM_FLOOR",
    "design_fuzzy",
    "fuzzy_slip_controller",
    "surface_slopes",
]

INTEGRAL_RATIO = 2.5
"""``alpha_f``: the small-signal PI's integral zero at ``w_c / alpha_f`` [-] (nominal)."""
INTEGRAL_RATIOS = tuple(round(INTEGRAL_RATIO * 10.0 ** (0.2 * k), 2) for k in range(6))
"""``alpha_f`` tried in turn per wheel, from :data:`INTEGRAL_RATIO` up (2.5 ... 25) [-]:
the first for which a crossover meets the margin floor is used."""
PM_FLOOR = 45.0
"""Phase margin the small-signal PI loop must reach at the design point [deg] (the PID's
spec: the fuzzy law's gains come from the same linear model)."""
GM_FLOOR_DB = 6.0
"""Gain margin the small-signal PI loop must reach at the design point [dB]."""


def surface_slopes(surface: FuzzySurface) -> tuple[float, float]:
    """Slopes ``(dF/de_n, dF/dde_n)`` of the surface at the origin (one grid step each way)."""
    he = float(surface.e_grid[1] - surface.e_grid[0])
    hd = float(surface.de_grid[1] - surface.de_grid[0])
    s_e = float(surface(he, 0.0) - surface(-he, 0.0)) / (2.0 * he)
    s_de = float(surface(0.0, hd) - surface(0.0, -hd)) / (2.0 * hd)
    if not (s_e > 0 and s_de > 0):
        raise DesignError(
            "fuzzy",
            "rule_table",
            f"the surface's slopes at the origin are ({s_e:.3g}, {s_de:.3g}); the tuning "
            "rule needs both > 0 (more error or error rate -> more current): fix the rule table",
        )
    return s_e, s_de


def design_fuzzy(
    design: Design,
    *,
    road: str | Road | None = None,
    speed: float | None = None,
    slip_ref: float | None = None,
    crossover: float | None = None,
    rule_table: Any = RULE_TABLE,
    n_grid: int = DEFAULT_N_GRID,
    engage: float = DEFAULT_ENGAGE,
    sample_time: float = SAMPLE_TIME,
    delay_order: int = DELAY_ORDER,
    surface: FuzzySurface | None = None,
) -> FuzzyDesign:
    """Tune ``Ke``, ``Kde``, ``Ku`` per wheel from the linear model (module docstring).

    Parameters
    ----------
    design : Design
    road, speed, slip_ref, crossover
        Design point and crossover, as for :func:`~mrabs_ctrl.controllers.pid.design_pid`.
    rule_table : array_like of int, shape (7, 7)
        Rule table.
    n_grid : int
        Surface grid points per axis.
    engage : float
        Engagement threshold (fraction of the slip reference) [-].
    sample_time : float
        Controller sample time [s] (delay ``dt/2`` in the linear model).
    delay_order : int
        Padé order.
    surface : FuzzySurface, optional
        A compiled surface of ``rule_table`` (default: :func:`load_surface`).

    Returns
    -------
    FuzzyDesign
    """
    table = validate_table(rule_table)
    if not (isinstance(engage, int | float) and 0.0 <= engage <= 1.0):
        raise DesignError("fuzzy", "engage", f"= {engage!r}: give a fraction in [0, 1]")
    surf = load_surface(table, n_grid) if surface is None else surface
    s_e, s_de = surface_slopes(surf)
    rd = get_road(design.default_road if road is None else road)
    # the PID's design point (speed, slip reference and their checks); its crossover
    # (PM_FLOOR, the point only) is a valid start, the PI's own is searched below
    pid = design_pid(
        design,
        road=rd,
        speed=speed,
        slip_ref=slip_ref,
        crossover=1.0 if crossover is None else crossover,
        sample_time=sample_time,
        delay_order=delay_order,
        accept_margins=True,
        grid_speeds=(),
        grid_fractions=(),
    )
    n = design.vehicle.n_wheels
    plants = [
        wheel_plant(design, w, speed=pid.speed, slip=pid.slip_ref[w], road=rd,
                    delay=0.5 * sample_time, delay_order=delay_order)
        for w in range(n)
    ]  # fmt: skip
    s = control.tf("s")

    leads = [lead_time(p) for p in plants]
    led = [(1.0 + leads[w] * s) * plants[w].tf for w in range(n)]  # (1 + T_a s) P(s)

    def pi_gains(w: int, wc: float, alpha: float) -> tuple[float, float]:
        mag = abs(complex(np.squeeze(led[w](1j * wc))))
        k_p = 1.0 / (mag * abs(1.0 + 1.0 / (1j * alpha)))
        return k_p, k_p * wc / alpha

    def pi_margins(w: int, wc: float, alpha: float) -> Any:
        k_p, k_i = pi_gains(w, wc, alpha)
        return loop_margins((k_p + k_i / s) * led[w])

    def wheel_crossover(w: int) -> tuple[float, float]:
        """(w_c, alpha_f) of wheel ``w``: the first ratio with a feasible crossover."""
        top = min(SEARCH_RANGE[1], slew_bandwidth(design, w, plants[w]))
        for alpha in INTEGRAL_RATIOS:
            wc, _ = search_crossover(
                lambda _w: True,
                lambda x, a=alpha: pi_margins(w, x, a).meets(PM_FLOOR, GM_FLOOR_DB),
                hi=top,
            )
            if wc is not None:
                return wc, alpha
        best = None  # for the message: the best phase margin over the range and the ratios
        for alpha in INTEGRAL_RATIOS:
            for x in np.geomspace(SEARCH_RANGE[0], SEARCH_RANGE[1], 60):
                mg = pi_margins(w, float(x), alpha)
                pm = mg.pm if mg.closed_loop_stable else -np.inf
                if best is None or pm > best[0]:
                    best = (pm, mg.gm_db, float(x), alpha)
        pm, gm, x, alpha = best  # type: ignore[misc]
        raise DesignError(
            "fuzzy", "crossover", f"no crossover gives the {design.vehicle.wheel_names[w]} "
            f"wheel's small-signal PI loop PM >= {PM_FLOOR:g} deg and GM >= {GM_FLOOR_DB:g} dB "
            f"at the design point ({rd.name}, {pid.speed:.4g} m/s, slip {pid.slip_ref[w]:.4g}) "
            f"with the integral zero at w_c / {INTEGRAL_RATIOS[0]:g} ... w_c / "
            f"{INTEGRAL_RATIOS[-1]:g}: the best is PM {pm:.1f} deg, GM {gm:.1f} dB (w_c "
            f"{x:.3g} rad/s, w_c / {alpha:g}); the plant's lag is too large for a PI-like law "
            "there: pass crossover= to force one or design on another road",
        )  # fmt: skip

    if crossover is None:
        chosen = [wheel_crossover(w) for w in range(n)]
    else:
        chosen = [(pid.crossover, INTEGRAL_RATIO)] * n
    out: dict[str, list[Any]] = {
        k: [] for k in ("wc", "alpha", "ke", "kde", "ku", "kp", "ki", "kb", "mg")
    }
    for w in range(n):
        lam = pid.slip_ref[w]
        pl = plants[w]
        wc, alpha = chosen[w]
        k_p, k_i = pi_gains(w, wc, alpha)
        ke = 1.0 / (1.0 - lam)
        ku = k_i / (s_e * ke)
        kde = k_p / (ku * s_de)
        for key, val in zip(
            out,
            (wc, alpha, ke, kde, ku, k_p, k_i, pl.brake_gain,
             loop_margins((k_p + k_i / s) * led[w])),
            strict=True,
        ):  # fmt: skip
            out[key].append(val)
    return FuzzyDesign(
        design_name=design.name,
        road=rd.name,
        wheel_names=design.vehicle.wheel_names,
        speed=pid.speed,
        slip_ref=pid.slip_ref,
        crossover=tuple(out["wc"]),
        integral_ratio=tuple(out["alpha"]),
        ke=tuple(out["ke"]),
        kde=tuple(out["kde"]),
        ku=tuple(out["ku"]),
        k_p=tuple(out["kp"]),
        k_i=tuple(out["ki"]),
        brake_gain=tuple(out["kb"]),
        current=tuple(p.current for p in plants),
        lead_time=tuple(leads),
        slopes=(s_e, s_de),
        rule_table=table,
        n_grid=int(n_grid),
        engage=float(engage),
        margins=tuple(out["mg"]),
    )


def fuzzy_slip_controller(
    design: Design,
    *,
    road: str | Road | None = None,
    **options: Any,
) -> Controller:
    """Fuzzy slip controller for ``design`` (registry factory ``"fuzzy"``).

    Parameters
    ----------
    design : Design
    road : str or Road, optional
        Design road (default: the design's).
    **options
        Keywords of :func:`design_fuzzy` (``speed``, ``slip_ref``, ``crossover``,
        ``rule_table``, ``engage``, ...). (The registry also accepts ``design_file=PATH``:
        :func:`mrabs_ctrl.controllers.make_controller`.)
    """
    return fuzzy_from_design(design, design_fuzzy(design, road=road, **options))
