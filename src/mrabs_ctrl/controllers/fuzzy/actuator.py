"""The actuator the fuzzy law drives: its lag (the command's lead) and its slew bandwidth.

The fuzzy command leads its integrated current by the actuator's lag ``T_a``
(:mod:`mrabs_ctrl.controllers.fuzzy`), so it needs ``T_a`` at the design point
(:func:`lead_time`, from the linear model), its dependence on the current
(:func:`lead_table`: the coil's incremental inductance falls as its circuit saturates) and
the fastest crossover the coil can follow at full supply (:func:`slew_bandwidth`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...design.params import Design
from ...magnetic.brake_model import coil_model, coil_time_constant
from .kernel import N_LEAD

__all__ = ["SWING_FRACTION", "lead_table", "lead_time", "slew_bandwidth"]

SWING_FRACTION = 1.0 / 3.0
"""Field swing the crossover must be able to follow at the supply voltage's rate bound, as
a fraction of the equilibrium current [-] (:func:`slew_bandwidth`). Chosen on a tuning set
of quarter-car mu-jumps that are not in the validation (cobblestone dry <-> wet at 20 m/s,
concrete dry -> snow at 20 m/s, Magic-Formula dry -> wet asphalt at 12 m/s, each designed
on its first road; settling into +-0.02 of the reference): on the upward cobblestone jump
and the Magic-Formula jump 1 settles in 0.40 / 0.28 s, 1/2 in 0.28 / 0.41 s, 1/3 in
0.23 / 0.15 s, 1/5 in 0.23 / 0.17 s; 1/100 (about the delay-limited crossover) rings
after the downward cobblestone jump (0.72 s at 1/3, 1.13 s at 1/100)."""


def lead_time(plant: Any) -> float:
    """The actuator lag ``T_a`` [s] the fuzzy command leads by, from the linear model.

    The lag of the coil on its driver at the operating point of ``plant`` (a
    :class:`~mrabs_ctrl.linear.wheel_plant.WheelPlant`): ``L_inc(i_0) / (R_c + K)`` plus the
    solid steel's eddy secondary (docs/model.md#magnetic-circuit), the pole ``-1 / T_a`` of
    the model's actuator state (docs/model.md#linearised-wheel-slip-dynamics). The
    incremental inductance, and with it ``T_a``, falls as the circuit saturates, so it is taken
    at the design point's equilibrium current, not at ``i_max / 2``.
    """
    return float(plant.model.time_constant)


def slew_bandwidth(design: Design, wheel: int, plant: Any) -> float:
    """The fastest crossover the coil can follow at full supply [rad/s].

    The lead ``(1 + T_a s)`` cancels the coil's lag only while the driver does not saturate.
    At full supply ``V_s`` the flux linkage moves at most at ``d psi/dt = V_s - R_c i_0``
    from the equilibrium current ``i_0``, so the field-equivalent current at most at
    ``r = (V_s - R_c i_0) / L_inc(i_0)`` [A/s] (``d psi = L_inc d i_s``,
    docs/model.md#magnetic-circuit). This is an upper bound: the solid steel's eddy
    secondary draws part of the coil current, and once the amplifier's current limit
    ``i_max`` binds the flux moves more slowly still
    (:func:`~mrabs_ctrl.magnetic.response.limited_rate`). A sinusoidal field swing of
    amplitude ``A`` at frequency ``w`` needs ``w A <= r``; with
    ``A = SWING_FRACTION i_0`` the crossover is capped at ``w_a = r / (SWING_FRACTION i_0)``
    (the optimism of the bound is in the choice of :data:`SWING_FRACTION`). An
    ``ideal_current`` driver has no supply limit: ``inf``.
    """
    mr = design.brakes[wheel].mr
    drv = mr.driver
    if drv.kind == "ideal_current":
        return math.inf
    m = coil_model(mr)
    i0 = max(float(plant.current), 1e-3 * drv.i_max)
    rate = (drv.supply_voltage - m.resistance * i0) / m.incremental_inductance(i0)
    return max(rate, 0.0) / (SWING_FRACTION * i0)


def lead_table(design: Design, wheel: int, current: float, lead: float) -> np.ndarray:
    """``T_a(i)`` at ``N_LEAD`` currents evenly spaced on ``[0, i_max]`` [s], shape (N_LEAD,).

    The coil's small-signal lag on its driver,
    :func:`~mrabs_ctrl.magnetic.brake_model.coil_time_constant` (``L_inc(i) / (R_c + K)``
    plus the eddy secondary's ``G_e L_inc(i) / n_c^2``), scaled so that it equals ``lead``
    at the design current ``current`` [A]: ``lead`` is the gain a design file carries (0:
    no lead), the table's shape is the coil's. An ``ideal_current`` driver's lag does not
    depend on the current: the table is constant.
    """
    mr = design.brakes[wheel].mr
    i_top = float(mr.driver.i_max)
    grid = np.linspace(0.0, i_top, N_LEAD)
    tau = np.array([coil_time_constant(mr, float(i)) for i in grid])
    at = float(np.interp(min(max(current, 0.0), i_top), grid, tau))
    return lead * tau / at if at > 0.0 else np.full(N_LEAD, float(lead))
