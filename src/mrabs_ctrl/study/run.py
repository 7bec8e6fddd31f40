"""Run the study: every controller on both brakes over the study's stops, in each variant.

A controller given by name is designed separately for each brake (the design with that
brake, as :func:`~mrabs_ctrl.compare.compare_brakes` does) and for the road its variant
designs on (:meth:`~.scenarios.Variant.road_for`): the design's ``default_road`` in the
``realistic`` variant (one design per controller and brake), the road each stop starts on in
the ``oracle`` variant. One design per (controller, brake, road) serves every stop of every
variant that designs on that road (the designs do not depend on the sensing). The fixed-rule
kinds are built with ``make_controller(name, design_with_brake, road=road)``; the designed
kinds (PID, SMC, fuzzy) from their design records (``design_pid(..., road=road)``, then
``record.controller(design_with_brake)``: what the registry's factory does, the same gains),
whose loops give the Bode figures. Each stop is then :func:`~mrabs_ctrl.simulate.simulate`
of that design with ``brake=`` and the variant's and the scenario's options
(:meth:`~.scenarios.StudyScenario.options`), so a row equals ``simulate(design_with_brake,
make_controller(name, design_with_brake, road=design_road), **options)``; where the design
road is the stop's first road (every ``oracle`` row, and the ``realistic`` rows that start on
the default road) that is ``mrabs simulate --json`` of the design file with that ``brake``,
``--sensing`` and road options.

The design records run in worker processes (:mod:`._workers`: python-control holds the GIL);
the stops run on a thread pool as soon as their controller exists (the compiled simulator
core releases the GIL), the fixed-rule controllers' stops first, so the stops overlap the
designs. Results are collected in a fixed order, so the numbers and the rows' order do not
depend on the number of jobs.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

from ..compare import ActuatorSweep, actuator_sweep
from ..controllers import CONTROLLERS, Controller, make_controller
from ..design.params import Design
from ..errors import InputError, MrabsError
from ..simulate import SimResult, simulate
from ..tyre import get_road
from ._workers import RECORD_DESIGNERS, build, design_pool, one_line, stop_workers, submit_design
from .rows import study_row, uniform_rows
from .scenarios import (
    FIGURE_ROAD,
    FIGURE_SPEED,
    VARIANTS,
    StudyScenario,
    Variant,
    check_variants,
    study_scenarios,
)
from .views import LoopView, TorqueView, bode_view, torque_views

__all__ = [
    "BRAKES",
    "FIGURE_CONTROLLER",
    "STUDY_CONTROLLERS",
    "SWEEP_CONTROLLERS",
    "SWEEP_VALUES",
    "LoopView",
    "Study",
    "TorqueView",
    "run_study",
    "study_size",
]

STUDY_CONTROLLERS: tuple[str, ...] = ("pid", "smc", "fuzzy", "bang_bang", "rule_based", "none")
"""Controllers of the study (every ABS of the registry and the no-ABS reference)."""
BRAKES: tuple[str, ...] = ("mr", "hydraulic")
"""Brake models, in the rows' order."""
FIGURE_CONTROLLER = "pid"
"""Controller of the MR-vs-hydraulic figures (the first study controller if absent)."""
SWEEP_VALUES: tuple[float, ...] = (24.0, 48.0, 96.0, 200.0)
"""Supply voltages of the study's actuator sweep [V] (docs/actuator_sweep.md's range)."""
SWEEP_CONTROLLERS: tuple[str, ...] = ("smc", "bang_bang")
"""Controllers of the actuator sweep (designed per swept value: the fast designs)."""


@dataclass(frozen=True)
class Study:
    """Everything the report shows.

    Attributes
    ----------
    design : str
    kind : str
        ``"motorcycle"`` or ``"quarter_car"``.
    default_road : str
        The design's ``default_road`` (where the ``realistic`` variant designs).
    quick : bool
    variants : tuple of str
        Keys of :data:`~.scenarios.VARIANTS`; the first is the headline.
    controllers, brakes : tuple of str
    scenarios : tuple of StudyScenario
    rows : tuple of dict
        Variant-major, then controller, then brake, then scenario. Keys: ``variant``,
        ``controller``, ``brake``, ``scenario``, ``road``, ``road_after``, ``speed`` [m/s],
        ``status``, every scalar metric of :func:`~mrabs_ctrl.metrics.compute_metrics`
        (``per_wheel`` dropped), ``note`` (None unless a metric is undefined or the
        controller refused), ``locked_wheels`` (names of the wheels with ``lock_time > 0``,
        space-separated), and ``check_<name>`` per :data:`~.scenarios.CHECKS` (None where it
        does not apply).
    traces : mapping
        ``(variant, controller, brake)`` -> SimResult of the figure stop.
    figure_scenario, figure_controller : str
    loops : tuple of LoopView
        The designed loops the headline variant runs on the figure stop.
    torque : tuple of TorqueView
    sweep : ActuatorSweep or None
        None under ``quick`` (or when the design rejects every swept value).
    variant_defs : mapping of str to Variant
        The definitions the variants ran with (default: looked up in
        :data:`~.scenarios.VARIANTS`).
    timings : mapping
        Wall times from the start [s]: ``designs`` (the last design record in hand),
        ``stops`` (the last stop done), ``sweep`` (its duration). Not part of the results.
    """

    design: str
    kind: str
    default_road: str
    quick: bool
    variants: tuple[str, ...]
    controllers: tuple[str, ...]
    brakes: tuple[str, ...]
    scenarios: tuple[StudyScenario, ...]
    rows: tuple[dict[str, Any], ...]
    traces: Mapping[tuple[str, str, str], SimResult] = field(repr=False)
    figure_scenario: str
    figure_controller: str
    loops: tuple[LoopView, ...] = field(repr=False)
    torque: tuple[TorqueView, ...] = field(repr=False)
    sweep: ActuatorSweep | None = field(repr=False)
    variant_defs: Mapping[str, Variant] = field(default_factory=dict, repr=False)
    timings: Mapping[str, float] = field(default_factory=dict, repr=False, compare=False)

    @property
    def headline(self) -> str:
        """The first variant: the one the report leads with."""
        return self.variants[0]

    def variant(self, name: str) -> Variant:
        """The definition of one of the study's variants (as it ran)."""
        return self.variant_defs[name] if name in self.variant_defs else VARIANTS[name]

    def row(
        self, controller: str, brake: str, scenario: str, variant: str | None = None
    ) -> dict[str, Any]:
        """The row of one cell (``variant``: default the headline); ``KeyError`` names the
        choices."""
        v = self.headline if variant is None else variant
        found = self._index.get((v, controller, brake, scenario))
        if found is not None:
            return found
        raise KeyError(
            f"no row ({v}, {controller}, {brake}, {scenario}): variants "
            f"{', '.join(self.variants)}; controllers {', '.join(self.controllers)}; "
            f"scenarios {', '.join(s.name for s in self.scenarios)}"
        )

    @functools.cached_property
    def _index(self) -> dict[tuple[str, str, str, str], dict[str, Any]]:
        return {(r["variant"], r["controller"], r["brake"], r["scenario"]): r for r in self.rows}

    def trace(self, controller: str, brake: str, variant: str | None = None) -> SimResult | None:
        """The figure stop of one controller on one brake (``variant``: default the headline),
        or None."""
        return self.traces.get((self.headline if variant is None else variant, controller, brake))


def _figure_scenario(scenarios: Sequence[StudyScenario]) -> StudyScenario | None:
    for s in scenarios:
        if s.road == FIGURE_ROAD and s.road_after is None and s.speed == FIGURE_SPEED:
            return s
    return None


def _select(
    scens: tuple[StudyScenario, ...], only: Sequence[str] | None
) -> tuple[StudyScenario, ...]:
    if only is None:
        return scens
    names = {s.name for s in scens}
    unknown = [n for n in only if n not in names]
    if unknown or not only:
        raise InputError(
            f"unknown or no scenario(s) {unknown}: choose from {', '.join(sorted(names))}"
        )
    return tuple(s for s in scens if s.name in set(only))


def study_size(
    design: Design,
    *,
    quick: bool = False,
    controllers: Sequence[str] = (),
    variants: Sequence[str] = (),
) -> int:
    """Number of stops :func:`run_study` runs (for a progress bar; ``()``: the defaults)."""
    n_c = len(controllers) or len(STUDY_CONTROLLERS)
    n_v = len(check_variants(variants)) if variants else len(VARIANTS)
    return n_v * n_c * len(BRAKES) * len(study_scenarios(design, quick=quick))


def _check_args(controllers: Sequence[str], jobs: int | None) -> tuple[str, ...]:
    names = tuple(str(c) for c in controllers)
    if not names or len(set(names)) != len(names):
        raise InputError(f"the study needs distinct controller names, got {names}")
    unknown = [n for n in names if n not in CONTROLLERS]
    if unknown:
        raise InputError(f"unknown controller(s) {unknown}: choose from {', '.join(CONTROLLERS)}")
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise InputError(f"jobs = {jobs!r}: give a whole number of threads >= 1")
    return names


def _sweep(design: Design, jobs: int | None) -> ActuatorSweep | None:
    try:
        return actuator_sweep(
            design,
            "supply_voltage",
            SWEEP_VALUES,
            controllers=SWEEP_CONTROLLERS,
            road=FIGURE_ROAD,
            speed=FIGURE_SPEED,
            workers=jobs,
        )
    except MrabsError:  # every swept value rejected by this design: no sweep figure
        return None


_DESIGN_COST = {"smc": 0, "fuzzy": 1, "pid": 2}
"""Order of the design records: the fast ones first, so their stops run while the PID's
(about 2 s each, its worst-case margin grid) are computed."""


def _design_order(
    cell: tuple[str, str, str], load: Mapping[str, int]
) -> tuple[int, bool, int, float]:
    """Fast designs first; per kind the hydraulic brake's first (its transport delay makes
    the PID's crossover search take about twice as long), then the roads with the most stops
    (``load``: the default road of the realistic variant carries all of its stops), then
    those with the longest stops (lowest peak friction), so the last design leaves the
    shortest work."""
    kind, brake, road = cell
    return _DESIGN_COST.get(kind, 3), brake != "hydraulic", -load[road], get_road(road).peak_mu


def run_study(
    design: Design,
    *,
    quick: bool = False,
    controllers: Sequence[str] = STUDY_CONTROLLERS,
    variants: Sequence[str] = tuple(VARIANTS),
    jobs: int | None = None,
    on_stop: Callable[[], None] | None = None,
    only: Sequence[str] | None = None,
    scenarios: Sequence[StudyScenario] | None = None,
) -> Study:
    """Run the study of ``design`` (module docstring).

    Parameters
    ----------
    design : Design
        Vehicle with both brake models per wheel.
    quick : bool
        The quick set of :func:`~.scenarios.study_scenarios` (unless ``scenarios`` is given)
        and no actuator sweep.
    controllers : sequence of str
        Registry names (default :data:`STUDY_CONTROLLERS`).
    variants : sequence of str
        Keys of :data:`~.scenarios.VARIANTS` (default: all, the headline first).
    jobs : int, optional
        Threads for the stops (default: the number of cores).
    on_stop : callable, optional
        Called once per finished stop (a progress bar's ``update``).
    only : sequence of str, optional
        Run only these scenarios of the set (by name; for tests and partial reruns). The
        figures' stop and the designed loops are there only when the figure stop is among
        them.
    scenarios : sequence of StudyScenario, optional
        Run these instead of :func:`~.scenarios.study_scenarios` (distinct names).

    Returns
    -------
    Study

    Raises
    ------
    InputError
        Unknown or repeated controller, variant or scenario names, ``jobs`` not a whole
        number >= 1.
    """
    t_start = time.perf_counter()
    names = _check_args(controllers, jobs)
    vdefs = [VARIANTS[v] for v in check_variants(variants)]
    n_jobs = max(1, jobs or os.cpu_count() or 1)
    if scenarios is None:
        base = study_scenarios(design, quick=quick)
    else:
        base = tuple(scenarios)
        if not base or len({s.name for s in base}) != len(base):
            raise InputError("the study needs scenarios with distinct names")
    scens = _select(base, only)
    fig = _figure_scenario(scens)
    fig_ctrl = FIGURE_CONTROLLER if FIGURE_CONTROLLER in names else names[0]
    fig_road = None if fig is None else vdefs[0].road_for(design, fig)
    # the road each variant designs each scenario's controllers on
    on_road = {(v.name, s.name): v.road_for(design, s) for v in vdefs for s in scens}
    load = {r: list(on_road.values()).count(r) for r in dict.fromkeys(on_road.values())}
    designs = {b: dataclasses.replace(design, brake=b) for b in BRAKES}
    cells = [(n, b, r) for n in names for b in BRAKES for r in load]
    loops: list[LoopView] = []
    futures: dict[tuple[str, str, str, str], Future] = {}

    def stop(v: Variant, name: str, brake: str, s: StudyScenario, ctrl: Controller | str) -> Any:
        d = designs[brake]
        if isinstance(ctrl, str):
            out: Any = (study_row(d, v.name, name, brake, s, ctrl), None)
        else:
            try:
                res = simulate(d, ctrl, brake=brake, **s.options(v, d))
                out = (study_row(d, v.name, name, brake, s, res), res if s is fig else None)
            except MrabsError as exc:
                out = (study_row(d, v.name, name, brake, s, f"stop failed: {one_line(exc)}"), None)
        if on_stop is not None:
            on_stop()
        return out

    def submit(cell: tuple[str, str, str], ctrl: Controller | str) -> None:
        for v in vdefs:
            for s in scens:
                if on_road[(v.name, s.name)] == cell[2]:
                    key = (v.name, cell[0], cell[1], s.name)
                    futures[key] = pool.submit(stop, v, cell[0], cell[1], s, ctrl)

    procs = design_pool(n_jobs, any(n in RECORD_DESIGNERS for n in names))
    threads: ThreadPoolExecutor | None = None
    try:
        # the design records first (a forked worker must start before any thread does) ...
        records = {
            c: submit_design(procs, c[0], designs[c[1]], c[2])
            for c in sorted(
                (c for c in cells if c[0] in RECORD_DESIGNERS),
                key=lambda c: _design_order(c, load),
            )
        }
        pool = threads = ThreadPoolExecutor(n_jobs)
        # ... then the fixed-rule controllers, whose stops keep the threads busy meanwhile
        for c in cells:
            if c[0] not in RECORD_DESIGNERS:
                submit(c, build(lambda c=c: make_controller(c[0], designs[c[1]], road=c[2]), c))
        for c, fut in records.items():
            rec = build(fut.result, c)
            if isinstance(rec, str):
                submit(c, rec)
                continue
            submit(c, rec.controller(designs[c[1]]))
            if c[2] == fig_road:
                loops.append(bode_view(c[0], c[1], designs[c[1]], rec))
        t_designs = time.perf_counter() - t_start
        t0 = time.perf_counter()
        sweep = None if quick else _sweep(design, jobs)
        t_sweep = time.perf_counter() - t0
        done = {k: f.result() for k, f in futures.items()}
        t_stops = time.perf_counter() - t_start
    except KeyboardInterrupt:
        # Ctrl-C: stop the design workers now instead of waiting for their running and
        # queued designs (seconds each); the threads' stops end within one stop
        if procs is not None:
            stop_workers(procs)
            procs = None
        raise
    finally:
        if threads is not None:
            threads.shutdown(wait=True, cancel_futures=True)
        if procs is not None:
            procs.shutdown(wait=True, cancel_futures=True)
    rows, traces = [], {}
    for v in vdefs:
        for name in names:
            for brake in BRAKES:
                for s in scens:
                    row, res = done[(v.name, name, brake, s.name)]
                    rows.append(row)
                    if res is not None:
                        traces[(v.name, name, brake)] = res
    return Study(
        design=design.name,
        kind=design.vehicle.kind,
        default_road=design.default_road,
        quick=quick,
        variants=tuple(v.name for v in vdefs),
        controllers=names,
        brakes=BRAKES,
        scenarios=scens,
        rows=uniform_rows(rows),
        traces=traces,
        figure_scenario="" if fig is None else fig.name,
        figure_controller=fig_ctrl,
        loops=tuple(
            sorted(loops, key=lambda v: (names.index(v.controller), BRAKES.index(v.brake)))
        ),
        torque=torque_views(design),
        sweep=sweep,
        variant_defs={v.name: v for v in vdefs},
        timings={"designs": t_designs, "stops": t_stops, "sweep": t_sweep},
    )
