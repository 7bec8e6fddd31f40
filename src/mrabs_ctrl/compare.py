"""Side-by-side comparisons: MR brake against hydraulic brake, and controller tables.

:func:`compare_brakes` drives both brake models of a design with the *same* controller
design (the hydraulic brake reads each current command as the pressure that makes the MR
brake's static torque at that current, :func:`mrabs_ctrl.brake.pressure_command`), so the
two stops differ only in the actuator dynamics: the coil's first-order lag against the
hydraulic lag plus transport delay (SPEC §3; the source study compares MR-brake ABS with
hydraulic ABS).

:func:`compare_controllers` runs several registered controllers over several roads and
returns a :class:`ControllerTable` (efficiency, distance, slip RMS, lock time, ...).

Both run their stops through :func:`mrabs_ctrl.simulate.simulate_batch` on a thread pool:
the compiled simulator core releases the GIL, so the stops share the machine's cores.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .controllers import Controller, make_controller
from .design.params import Design
from .scenario import DEFAULT_SPEED
from .simulate import SimResult, simulate_batch
from .tyre import Road, get_road

__all__ = [
    "BrakeComparison",
    "BrakeRun",
    "ControllerRow",
    "ControllerTable",
    "compare_brakes",
    "compare_controllers",
]

_ACTUATOR_UNIT = {"mr": "A", "hydraulic": "Pa"}


def _finite_or_nan(x: Any) -> float:
    v = float(x)
    return v if math.isfinite(v) else math.nan


def _fmt(x: float, spec: str) -> str:
    return "n/a" if math.isnan(x) else format(x, spec)


def _road_name(road: str | Road | None, design: Design) -> str:
    return get_road(design.default_road if road is None else road).name


def _run_parallel(jobs: Sequence[Callable[[], SimResult]], workers: int | None) -> list[SimResult]:
    """Run zero-argument simulation jobs on a thread pool, in order."""
    n = workers or os.cpu_count() or 1
    if n <= 1 or len(jobs) <= 1:
        return [job() for job in jobs]
    with ThreadPoolExecutor(min(n, len(jobs))) as pool:
        return list(pool.map(lambda job: job(), jobs))


# --- MR vs hydraulic ---------------------------------------------------------------------------
@dataclass(frozen=True)
class BrakeRun:
    """One brake model's stop in a :class:`BrakeComparison`.

    Attributes
    ----------
    brake : str
        ``"mr"`` or ``"hydraulic"``.
    stopping_distance : float
        [m].
    stopping_time : float
        [s].
    efficiency : float
        Ideal over actual stopping distance [-] (SPEC §6).
    slip_rms : float
        RMS slip-tracking error while ABS is active, worst wheel [-].
    time_to_first_slip_peak : float
        Time of the first slip maximum after the slip first reaches its reference, earliest
        wheel [s] (NaN if the reference is never reached).
    lock_time : float
        Time with slip > 0.9 while ABS is active, worst wheel [s].
    peak_command : float
        Largest current command after the demand cap, worst wheel [A] (same units for both
        brakes: the controller's output).
    peak_actuator : float
        Largest actuator state, worst wheel: coil current [A] (MR) or line pressure [Pa]
        (hydraulic); unit in ``actuator_unit``.
    actuator_unit : str
        ``"A"`` or ``"Pa"``.
    peak_torque : float
        Largest brake torque, worst wheel [N m] (the common basis of the two brakes).
    rear_lift_time : float
        Time with the rear wheel lifted [s] (0 for a quarter car).
    stopped : bool
        Reached the end speed within the time limit.
    result : SimResult
        The full stop (not part of ``to_dict``).
    """

    brake: str
    stopping_distance: float
    stopping_time: float
    efficiency: float
    slip_rms: float
    time_to_first_slip_peak: float
    lock_time: float
    peak_command: float
    peak_actuator: float
    actuator_unit: str
    peak_torque: float
    rear_lift_time: float
    stopped: bool
    result: SimResult = field(repr=False, compare=False)

    @classmethod
    def from_result(cls, res: SimResult) -> BrakeRun:
        """Summarise a :class:`~mrabs_ctrl.simulate.SimResult`."""
        m = res.metrics
        brake = res.scenario.brake
        return cls(
            brake=brake,
            stopping_distance=_finite_or_nan(m["stopping_distance"]),
            stopping_time=_finite_or_nan(m["stopping_time"]),
            efficiency=_finite_or_nan(m["efficiency"]),
            slip_rms=_finite_or_nan(m["slip_rms"]),
            time_to_first_slip_peak=_finite_or_nan(m["time_to_first_slip_peak"]),
            lock_time=_finite_or_nan(m["lock_time"]),
            peak_command=float(np.max(res.i_cmd)),
            peak_actuator=float(np.max(res.i)),
            actuator_unit=_ACTUATOR_UNIT[brake],
            peak_torque=float(np.max(res.T_b)),
            rear_lift_time=_finite_or_nan(m["rear_lift_time"]),
            stopped=bool(res.stopped),
            result=res,
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain-value summary (no series)."""
        return {
            "brake": self.brake,
            "stopping_distance": self.stopping_distance,
            "stopping_time": self.stopping_time,
            "efficiency": self.efficiency,
            "slip_rms": self.slip_rms,
            "time_to_first_slip_peak": self.time_to_first_slip_peak,
            "lock_time": self.lock_time,
            "peak_command": self.peak_command,
            "peak_actuator": self.peak_actuator,
            "actuator_unit": self.actuator_unit,
            "peak_torque": self.peak_torque,
            "rear_lift_time": self.rear_lift_time,
            "stopped": self.stopped,
        }


@dataclass(frozen=True)
class BrakeComparison:
    """The same controller design on the MR and on the hydraulic brake.

    Attributes
    ----------
    design : str
        Design name.
    controller : str
        Controller name.
    road : str
        Road at the start of the stop.
    speed : float
        Initial speed [m/s].
    mr, hydraulic : BrakeRun
        The two stops.
    time_constants : dict
        Actuator time constants per wheel [s]: ``coil`` (L / R_c), ``hydraulic_lag``,
        ``hydraulic_delay``.
    """

    design: str
    controller: str
    road: str
    speed: float
    mr: BrakeRun
    hydraulic: BrakeRun
    time_constants: Mapping[str, tuple[float, ...]]

    @property
    def distance_difference(self) -> float:
        """Hydraulic minus MR stopping distance [m] (> 0: the MR brake stops shorter)."""
        return self.hydraulic.stopping_distance - self.mr.stopping_distance

    @property
    def runs(self) -> tuple[BrakeRun, BrakeRun]:
        """``(mr, hydraulic)``."""
        return (self.mr, self.hydraulic)

    def to_dict(self) -> dict[str, Any]:
        """Plain-value summary (JSON-serialisable)."""
        return {
            "design": self.design,
            "controller": self.controller,
            "road": self.road,
            "speed": self.speed,
            "time_constants": {k: list(v) for k, v in self.time_constants.items()},
            "mr": self.mr.to_dict(),
            "hydraulic": self.hydraulic.to_dict(),
            "distance_difference": self.distance_difference,
        }

    def to_text(self) -> str:
        """A small report table."""
        tc = self.time_constants
        lines = [
            f"MR vs hydraulic brake: {self.design}, controller {self.controller!r}, "
            f"road {self.road}, {self.speed:.2f} m/s ({self.speed * 3.6:.0f} km/h)",
            "actuators: coil tau_e = "
            + ", ".join(f"{x * 1e3:.0f}" for x in tc["coil"])
            + " ms; hydraulic lag = "
            + ", ".join(f"{x * 1e3:.0f}" for x in tc["hydraulic_lag"])
            + " ms + delay "
            + ", ".join(f"{x * 1e3:.0f}" for x in tc["hydraulic_delay"])
            + " ms",
            f"{'brake':<10} {'dist [m]':>9} {'eff [-]':>8} {'slip RMS':>9} "
            f"{'t_peak [s]':>10} {'lock [s]':>8} {'peak cmd [A]':>12} {'peak T_b [Nm]':>13} "
            f"{'peak act.':>14}",
        ]
        for r in self.runs:
            lines.append(
                f"{r.brake:<10} {_fmt(r.stopping_distance, '9.2f')} "
                f"{_fmt(r.efficiency, '8.4f')} {_fmt(r.slip_rms, '9.4f')} "
                f"{_fmt(r.time_to_first_slip_peak, '10.3f')} {_fmt(r.lock_time, '8.3f')} "
                f"{_fmt(r.peak_command, '12.2f')} {_fmt(r.peak_torque, '13.0f')} "
                f"{r.peak_actuator:11.4g} {r.actuator_unit:<2}"
            )
        lines.append(
            f"hydraulic - MR stopping distance: {_fmt(self.distance_difference, '+.2f')} m"
        )
        return "\n".join(lines)


def _build(
    design: Design, controller: Controller | str, road: str | Road | None, options: Mapping
) -> Controller:
    if isinstance(controller, Controller):
        if options:
            raise TypeError("controller options apply only to a controller given by name")
        return controller
    return make_controller(str(controller), design, road=road, **dict(options))


def compare_brakes(
    design: Design,
    controller: Controller | str,
    *,
    road: str | Road | None = None,
    speed: float = DEFAULT_SPEED,
    controller_options: Mapping[str, Any] | None = None,
    workers: int | None = None,
    **scenario: Any,
) -> BrakeComparison:
    """Stop with the MR brake and with the hydraulic brake under the same controller.

    Parameters
    ----------
    design : Design
        Vehicle with both brake models per wheel (the design's own ``brake`` choice is
        overridden in turn).
    controller : Controller or str
        A built controller, or a registry name built with
        ``make_controller(name, design, road=road, **controller_options)``.
    road : str or Road, optional
        Road at the start (default: the design's road).
    speed : float
        Initial speed [m/s].
    controller_options : mapping, optional
        Options for the factory when ``controller`` is a name.
    workers : int, optional
        Threads (default: the number of cores).
    **scenario
        Further keyword arguments of :func:`mrabs_ctrl.scenario.make_scenario` (not
        ``brake``).

    Returns
    -------
    BrakeComparison

    Raises
    ------
    TypeError
        ``brake`` given in ``scenario``, or options with a built controller.
    """
    if "brake" in scenario:
        raise TypeError("compare_brakes runs both brakes; do not pass brake=")
    ctrl = _build(design, controller, road, controller_options or {})
    base = dict(scenario, road=road, speed=speed)
    runs = simulate_batch(
        design, ctrl, [dict(base, brake="mr"), dict(base, brake="hydraulic")], workers=workers
    )
    tc = {
        "coil": tuple(wb.mr.coil.time_constant for wb in design.brakes),
        "hydraulic_lag": tuple(wb.hydraulic.lag for wb in design.brakes),
        "hydraulic_delay": tuple(wb.hydraulic.delay for wb in design.brakes),
    }
    return BrakeComparison(
        design=design.name,
        controller=ctrl.name,
        road=_road_name(road, design),
        speed=float(speed),
        mr=BrakeRun.from_result(runs[0]),
        hydraulic=BrakeRun.from_result(runs[1]),
        time_constants=tc,
    )


# --- controller table --------------------------------------------------------------------------
_ROW_KEYS = (
    "efficiency",
    "stopping_distance",
    "ideal_distance",
    "slip_rms",
    "lock_time",
    "peak_current",
    "abs_cycles",
    "time_to_first_slip_peak",
    "rear_lift_time",
    "min_rear_load",
    "energy_closure_error",
)


@dataclass(frozen=True)
class ControllerRow:
    """One controller on one road.

    Attributes
    ----------
    controller, road : str
    efficiency : float
        [-].
    stopping_distance, ideal_distance : float
        [m].
    slip_rms : float
        [-].
    lock_time : float
        [s].
    peak_current : float
        [A] (MR coil current; the command with the hydraulic brake).
    abs_cycles : int
    time_to_first_slip_peak : float
        [s].
    rear_lift_time : float
        [s].
    min_rear_load : float
        [N] (NaN for a quarter car).
    energy_closure_error : float
        [-].
    stopped : bool
    """

    controller: str
    road: str
    efficiency: float
    stopping_distance: float
    ideal_distance: float
    slip_rms: float
    lock_time: float
    peak_current: float
    abs_cycles: int
    time_to_first_slip_peak: float
    rear_lift_time: float
    min_rear_load: float
    energy_closure_error: float
    stopped: bool

    def to_dict(self) -> dict[str, Any]:
        """Plain values."""
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class ControllerTable:
    """Controllers × roads for one design, speed and brake.

    Attributes
    ----------
    design : str
    brake : str
    speed : float
        Initial speed [m/s].
    controllers, roads : tuple of str
        Row and column order.
    rows : tuple of ControllerRow
        Controller-major order (all roads of the first controller, then the next, ...).
    """

    design: str
    brake: str
    speed: float
    controllers: tuple[str, ...]
    roads: tuple[str, ...]
    rows: tuple[ControllerRow, ...]

    def get(self, controller: str, road: str) -> ControllerRow:
        """The row of ``controller`` on ``road``; ``KeyError`` names the choices."""
        for r in self.rows:
            if r.controller == controller and r.road == road:
                return r
        raise KeyError(
            f"no row for controller {controller!r} on road {road!r}: controllers "
            f"{', '.join(self.controllers)}; roads {', '.join(self.roads)}"
        )

    def matrix(self, key: str = "efficiency") -> np.ndarray:
        """One quantity as an array, shape (n_controllers, n_roads)."""
        if key not in _ROW_KEYS:
            raise KeyError(f"unknown quantity {key!r}: choose one of {', '.join(_ROW_KEYS)}")
        return np.array(
            [[float(getattr(self.get(c, r), key)) for r in self.roads] for c in self.controllers]
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain values (JSON-serialisable)."""
        return {
            "design": self.design,
            "brake": self.brake,
            "speed": self.speed,
            "controllers": list(self.controllers),
            "roads": list(self.roads),
            "rows": [r.to_dict() for r in self.rows],
        }

    def to_text(self, key: str = "efficiency", fmt: str = ".4f") -> str:
        """A text table of one quantity, controllers down, roads across."""
        vals = self.matrix(key)
        width = max(10, *(len(r) for r in self.roads))
        cw = max(10, *(len(c) for c in self.controllers))
        head = f"{key} — {self.design}, {self.brake} brake, {self.speed * 3.6:.0f} km/h"
        lines = [head, f"{'':<{cw}} " + " ".join(f"{r:>{width}}" for r in self.roads)]
        for c, row in zip(self.controllers, vals, strict=True):
            lines.append(f"{c:<{cw}} " + " ".join(f"{_fmt(x, fmt):>{width}}" for x in row))
        return "\n".join(lines)


def compare_controllers(
    design: Design,
    names: Sequence[str],
    *,
    roads: Sequence[str | Road],
    speed: float = DEFAULT_SPEED,
    brake: str | None = None,
    options: Mapping[str, Mapping[str, Any]] | None = None,
    workers: int | None = None,
    **scenario: Any,
) -> ControllerTable:
    """Run each named controller on each road and tabulate the metrics.

    Each controller is built per road with ``make_controller(name, design, road=road,
    **options.get(name, {}))`` (the designed controllers use the road's operating point;
    the baselines ignore it), then every stop runs in a thread pool.

    Parameters
    ----------
    design : Design
    names : sequence of str
        Registry names (``"none"``, ``"bang_bang"``, ``"rule_based"``, ``"pid"``, ...).
    roads : sequence of str or Road
        Road of each stop (one road per stop; use ``scenario`` for road changes).
    speed : float
        Initial speed [m/s].
    brake : str, optional
        ``"mr"`` or ``"hydraulic"`` (default: the design's).
    options : mapping of str to mapping, optional
        Factory options per controller name.
    workers : int, optional
        Threads (default: the number of cores).
    **scenario
        Further keyword arguments of :func:`mrabs_ctrl.scenario.make_scenario`.

    Returns
    -------
    ControllerTable

    Raises
    ------
    ValueError
        No names or no roads, or a name listed twice.
    """
    names = tuple(str(n) for n in names)
    if not names or not roads:
        raise ValueError("compare_controllers needs at least one controller name and one road")
    if len(set(names)) != len(names):
        raise ValueError(f"controller names must be distinct, got {names}")
    options = dict(options or {})
    unknown = set(options) - set(names)
    if unknown:
        raise ValueError(f"options given for controllers not in names: {sorted(unknown)}")
    kind = design.brake if brake is None else brake
    road_objs = [get_road(r) for r in roads]
    jobs: list[Callable[[], SimResult]] = []
    labels: list[tuple[str, str]] = []
    for name in names:
        for road in road_objs:
            ctrl = make_controller(name, design, road=road, **dict(options.get(name, {})))
            scen = dict(scenario, road=road, speed=speed, brake=kind)

            def job(ctrl: Controller = ctrl, scen: dict = scen) -> SimResult:
                return simulate_batch(design, ctrl, [scen], workers=1)[0]

            jobs.append(job)
            labels.append((name, road.name))
    results = _run_parallel(jobs, workers)
    rows = []
    for (name, road_name), res in zip(labels, results, strict=True):
        m = res.metrics
        rows.append(
            ControllerRow(
                controller=name,
                road=road_name,
                efficiency=_finite_or_nan(m["efficiency"]),
                stopping_distance=_finite_or_nan(m["stopping_distance"]),
                ideal_distance=_finite_or_nan(m["ideal_distance"]),
                slip_rms=_finite_or_nan(m["slip_rms"]),
                lock_time=_finite_or_nan(m["lock_time"]),
                peak_current=_finite_or_nan(m["peak_current"]),
                abs_cycles=int(m["abs_cycles"]),
                time_to_first_slip_peak=_finite_or_nan(m["time_to_first_slip_peak"]),
                rear_lift_time=_finite_or_nan(m["rear_lift_time"]),
                min_rear_load=_finite_or_nan(m["min_rear_load"]),
                energy_closure_error=_finite_or_nan(m["energy_closure_error"]),
                stopped=bool(res.stopped),
            )
        )
    return ControllerTable(
        design=design.name,
        brake=kind,
        speed=float(speed),
        controllers=names,
        roads=tuple(r.name for r in road_objs),
        rows=tuple(rows),
    )
