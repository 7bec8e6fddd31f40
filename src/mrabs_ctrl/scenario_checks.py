"""Checks of a stop scenario: option validation and the work and memory a stop needs.

:func:`estimate_work` bounds one stop's plant steps, control samples and memory before it
starts; :func:`~mrabs_ctrl.scenario.make_scenario` refuses a scenario past
:data:`MAX_PLANT_STEPS` or :data:`MAX_MEMORY` with a one-line
:class:`~mrabs_ctrl.DesignError` that names the quantity, the limit and the fix.
"""

from __future__ import annotations

import math
import numbers
from typing import TYPE_CHECKING, Any

from .design.params import Design
from .errors import DesignError
from .magnetic.brake_model import coil_time_constant

if TYPE_CHECKING:  # pragma: no cover - annotations only
    from .scenario import Scenario

__all__ = [
    "MAX_MEMORY",
    "MAX_PLANT_STEPS",
    "MAX_SAMPLE_TIME",
    "estimate_work",
]

MAX_PLANT_STEPS = 50_000_000
"""Most RK4 steps one stop may take up to ``t_max`` [-]: about a minute of computing on
one core (the motorcycle loop runs ~1e6 steps/s). The default stop on ice from 100 m/s
takes 6.2e6."""
MAX_MEMORY = 2 * 2**30
"""Most memory one stop's record and result may take, 2 GiB [bytes]
(:func:`estimate_work`)."""
RESULT_COPIES = 3
"""The record, the result's arrays and the metrics' temporaries: three copies [-]."""
MAX_SAMPLE_TIME = 0.1
"""Longest controller period (and plant step) [s]: ABS controllers sample every 1-10 ms;
one sample of 0.1 s is already a tenth of a stop from 100 km/h on dry asphalt."""
MAX_ENCODER_TEETH = 10_000
"""Most teeth of the wheel-speed encoder [-] (ABS tone rings have 40-100)."""
MAX_EDGE_JITTER = 0.2
"""Largest tooth-edge jitter, standard deviation as a fraction of the pitch [-] (edges are
kept in order by clipping each at +-0.4 pitch)."""
MAX_ACCEL_BIAS = 5.0
"""Largest accelerometer bias [m/s^2] (half a g: a sensor fault, not an offset)."""
MAX_ACCEL_NOISE = 10.0
"""Largest accelerometer noise standard deviation per sample [m/s^2]."""
MAX_NOISE = 1e4
"""Largest wheel-speed noise standard deviation [rad/s] (a wheel at 100 m/s on a 0.3 m
radius turns at 333 rad/s)."""
MAX_V_EPS = 1.0
"""Largest slip-denominator floor [m/s] (the default is 0.1 m/s)."""
MAX_ROAD_CHANGES = 1000
"""Most road changes in one stop [-]."""


def _bad(field_name: str, value: Any, allowed: str, unit: str = "") -> DesignError:
    shown = f"{value!r} {unit}" if unit and isinstance(value, float) else repr(value)
    return DesignError("scenario", field_name, f"= {shown} is not allowed: {allowed}")


def _finite(
    name: str,
    value: Any,
    *,
    lo: float | None = None,
    lo_open: bool = True,
    hi: float | None = None,
    unit: str = "",
    why: str = "",
) -> float:
    """``value`` as a finite float, above ``lo`` (and at most ``hi``), else a DesignError."""
    u = f" {unit}" if unit else ""
    if isinstance(value, bool):
        raise _bad(name, value, "give a number (true/false is not a number)")
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):
        raise _bad(name, value, "give a number") from None
    if not math.isfinite(x):
        raise _bad(name, value, "give a finite number")
    if lo is not None and (x <= lo if lo_open else x < lo):
        raise _bad(name, x, f"must be {'>' if lo_open else '>='} {lo:g}{u}", unit)
    if hi is not None and x > hi:
        raise _bad(name, x, f"must be <= {hi:g}{u}{f' ({why})' if why else ''}", unit)
    return x


def _whole(name: str, value: Any, lo: int, hi: int | None = None) -> int:
    """``value`` as an int in ``[lo, hi]`` (a float only when integral), else a DesignError."""
    span = f">= {lo}" if hi is None else f"from {lo} to {hi}"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise _bad(name, value, f"give a whole number {span}")
    if isinstance(value, numbers.Integral):
        n = int(value)
    elif math.isfinite(value) and float(value).is_integer():
        n = int(value)
    else:
        raise _bad(name, value, f"give a whole number {span}")
    if n < lo or (hi is not None and n > hi):
        raise _bad(name, value, f"give a whole number {span}")
    return n


def _actuator_time_constant(design: Design, kind: str) -> float:
    """Fastest actuator lag of the active brake over the wheels [s]."""
    taus = []
    for wb in design.brakes:
        if kind == "hydraulic":
            taus.append(wb.hydraulic.lag)
        else:
            # the coil's fastest small-signal lag: L_inc at i_max (the steel saturates)
            taus.append(coil_time_constant(wb.mr, wb.mr.driver.i_max))
    return min(taus)


def estimate_work(design: Design, scen: Scenario) -> tuple[int, int, int]:
    """Upper bounds of one stop's work and memory, known before it starts.

    A stop runs until the speed falls below ``v_stop`` or until ``t_max``, whichever comes
    first; the simulator allocates its record for ``t_max``. So the bounds are those of a
    stop that runs to ``t_max``.

    Returns
    -------
    plant_steps : int
        RK4 steps ``t_max / plant_step`` [-].
    samples : int
        Control samples ``t_max / sample_time + 2`` [-].
    memory : int
        Bytes: the record, ``samples / record_every`` rows of ``9 + 8 n_wheels`` float64
        channels, counted :data:`RESULT_COPIES` times (the result's arrays and the metrics'
        temporaries copy it); the noise table (``samples x n_wheels``, with noise) and the
        hydraulic delay line (``delay / plant_step`` per wheel).
    """
    n = design.vehicle.n_wheels
    steps = int(scen.t_max / scen.plant_step) + 1
    samples = int(scen.t_max / scen.sample_time) + 2
    rows = samples // scen.record_every + 2
    memory = RESULT_COPIES * rows * (9 + 8 * n) * 8
    if scen.wheel_speed_noise > 0:
        memory += samples * n * 8
    if scen.brake == "hydraulic":
        memory += sum(int(wb.hydraulic.delay / scen.plant_step) + 1 for wb in design.brakes) * 8
    return steps, samples, memory


def _check_work(design: Design, scen: Scenario) -> None:
    steps, samples, memory = estimate_work(design, scen)
    if steps > MAX_PLANT_STEPS:
        raise DesignError(
            "scenario",
            "plant_step",
            f"= {scen.plant_step:g} s needs {steps:.3g} RK4 steps over t_max = "
            f"{scen.t_max:.4g} s, above the limit of {MAX_PLANT_STEPS:.0e} steps: use "
            f"plant_step >= {scen.t_max / MAX_PLANT_STEPS:.3g} s or a shorter t_max",
        )
    if memory > MAX_MEMORY:
        over = memory / MAX_MEMORY  # the record scales with 1 / (sample_time * record_every)
        ts_min = scen.sample_time * over
        rec_min = math.ceil(scen.record_every * over)
        raise DesignError(
            "scenario",
            "sample_time",
            f"= {scen.sample_time:g} s records {samples:.3g} samples over t_max = "
            f"{scen.t_max:.4g} s, about {memory / 2**30:.3g} GiB, above the "
            f"{MAX_MEMORY / 2**30:g} GiB memory limit: use sample_time >= {ts_min:.3g} s, "
            f"record_every >= {rec_min} or a shorter t_max",
        )
