"""The active actuator's time constant, read from a design, for actuator-relative laws.

A law whose rates or waits must suit any brake (the rule-based cycle) scales them with
:func:`actuator_time` instead of fixing them in A/s and seconds.
"""

from __future__ import annotations

from ..design.params import Design
from ..magnetic.brake_model import coil_time_constant

__all__ = ["actuator_time"]


def actuator_time(design: Design, wheel: int) -> float:
    """The active actuator's small-signal lag of ``wheel`` [s].

    MR: the coil on its driver at ``i_max / 2``
    (:func:`~mrabs_ctrl.magnetic.brake_model.coil_time_constant`: ``L_inc / (R_c + K)`` plus
    the solid steel's eddy secondary, or the ``ideal_current`` lag); hydraulic: its pressure
    lag plus its transport delay (docs/model.md#mr-brake).
    """
    wb = design.brakes[wheel]
    if design.brake == "hydraulic":
        return float(wb.hydraulic.lag + wb.hydraulic.delay)
    return float(coil_time_constant(wb.mr))
