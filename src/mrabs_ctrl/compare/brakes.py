"""MR brake against hydraulic brake under the same controller design.

The hydraulic brake reads each current command as the pressure that makes the MR brake's
static torque at that current (:func:`mrabs_ctrl.brake.pressure_command`), so the two stops
differ only in the actuator dynamics: the coil's first-order lag against the hydraulic lag
plus transport delay (docs/model.md#mr-brake; the source study compares MR-brake ABS with
hydraulic ABS).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..controllers import Controller
from ..design.params import Design
from ..magnetic.brake_model import coil_time_constant
from ..scenario import DEFAULT_SPEED
from ..simulate import SimResult, simulate_batch
from ..tyre import Road
from ._common import build_controller, finite_or_nan, fmt_na

__all__ = ["BrakeComparison", "BrakeRun", "compare_brakes"]

_ACTUATOR_UNIT = {"mr": "A", "hydraulic": "Pa"}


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
        Ideal over actual stopping distance [-] (docs/model.md#metrics).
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
            stopping_distance=finite_or_nan(m["stopping_distance"]),
            stopping_time=finite_or_nan(m["stopping_time"]),
            efficiency=finite_or_nan(m["efficiency"]),
            slip_rms=finite_or_nan(m["slip_rms"]),
            time_to_first_slip_peak=finite_or_nan(m["time_to_first_slip_peak"]),
            lock_time=finite_or_nan(m["lock_time"]),
            peak_command=float(np.max(res.i_cmd)),
            peak_actuator=float(np.max(res.i)),
            actuator_unit=_ACTUATOR_UNIT[brake],
            peak_torque=float(np.max(res.T_b)),
            rear_lift_time=finite_or_nan(m["rear_lift_time"]),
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
                f"{r.brake:<10} {fmt_na(r.stopping_distance, '9.2f')} "
                f"{fmt_na(r.efficiency, '8.4f')} {fmt_na(r.slip_rms, '9.4f')} "
                f"{fmt_na(r.time_to_first_slip_peak, '10.3f')} {fmt_na(r.lock_time, '8.3f')} "
                f"{fmt_na(r.peak_command, '12.2f')} {fmt_na(r.peak_torque, '13.0f')} "
                f"{r.peak_actuator:11.4g} {r.actuator_unit:<2}"
            )
        lines.append(
            f"hydraulic - MR stopping distance: {fmt_na(self.distance_difference, '+.2f')} m"
        )
        return "\n".join(lines)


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
    ctrl = build_controller(design, controller, road, controller_options or {})
    base = dict(scenario, road=road, speed=speed)
    runs = simulate_batch(
        design, ctrl, [dict(base, brake="mr"), dict(base, brake="hydraulic")], workers=workers
    )
    tc = {
        "coil": tuple(coil_time_constant(wb.mr) for wb in design.brakes),
        "hydraulic_lag": tuple(wb.hydraulic.lag for wb in design.brakes),
        "hydraulic_delay": tuple(wb.hydraulic.delay for wb in design.brakes),
    }
    return BrakeComparison(
        design=design.name,
        controller=ctrl.name,
        road=runs[0].scenario.roads[0].name,
        speed=float(speed),
        mr=BrakeRun.from_result(runs[0]),
        hydraulic=BrakeRun.from_result(runs[1]),
        time_constants=tc,
    )
