"""Side-by-side comparisons: MR brake against hydraulic brake, and controller tables.

:func:`compare_brakes` (:mod:`.brakes`) drives both brake models of a design with the
*same* controller design, so the two stops differ only in the actuator dynamics;
:func:`compare_controllers` (:mod:`.controllers`) runs several registered controllers over
several roads and returns a :class:`ControllerTable`; :func:`actuator_sweep`
(:mod:`.actuator`) sweeps one MR-brake quantity against the hydraulic reference;
:func:`actuator_ceiling` (:mod:`.ceiling`) bounds the efficiency any controller reaches with
a design's MR actuator.

Both hand all their stops to the one batch entry point,
:func:`mrabs_ctrl.simulate.simulate_batch`, which runs them on its thread pool (the compiled
simulator core releases the GIL, so the stops share the machine's cores).
"""

from .actuator import ActuatorSweep, actuator_sweep
from .brakes import BrakeComparison, BrakeRun, compare_brakes
from .ceiling import (
    ActuatorCeiling,
    TorqueEnvelope,
    actuator_ceiling,
    ceiling_stop,
    fast_actuator,
    torque_envelope,
)
from .controllers import ControllerRow, ControllerTable, compare_controllers

__all__ = [
    "ActuatorCeiling",
    "ActuatorSweep",
    "BrakeComparison",
    "BrakeRun",
    "ControllerRow",
    "ControllerTable",
    "TorqueEnvelope",
    "actuator_ceiling",
    "actuator_sweep",
    "ceiling_stop",
    "compare_brakes",
    "compare_controllers",
    "fast_actuator",
    "torque_envelope",
]
