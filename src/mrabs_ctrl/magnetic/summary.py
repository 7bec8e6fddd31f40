"""One brake's derived numbers: field, torque, inductance, response (keys as ``mrabs info``).

:func:`brake_summary` runs the circuit, the tables and the coil transients once and returns
a frozen :class:`BrakeSummary` whose field names are the report keys of the brake
(docs/model.md#magnetic-circuit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..design.params import MRBrake
from ..yield_law import field_volume
from .circuit import MagneticCircuit, flux_path, solve_flux
from .response import CoilDynamics, Driver, eddy_conductance, fall_time, rise_time, time_constant
from .tables import FluxTables, flux_tables

__all__ = ["STEEL_DENSITY", "BrakeSummary", "brake_summary"]

STEEL_DENSITY = 7870.0
"""Low-carbon steel density [kg/m^3] (ASM Handbook Vol. 1, 1990: 7.87 g/cm^3)."""


@dataclass(frozen=True)
class BrakeSummary:
    """Derived numbers of one MR brake at ``i_max`` (SI units)."""

    faces: int  # N [-]
    gap: float  # h [m]
    r_inner: float  # r_i [m]
    r_outer: float  # r_o [m]
    turns: int  # n_c [-]
    i_max: float  # [A]
    supply_voltage: float  # V_s [V]
    field_H_bound: float  # n_c i_max / (N h), the ideal-steel, no-leakage field [A/m]
    field_H_max: float  # H in the fluid at i_max [A/m]
    field_B_max: float  # B in the fluid at i_max [T]
    steel_B_max: float  # largest B in the steel at i_max [T]
    leakage_factor: float  # Phi_leak / Phi_gap at i_max [-]
    field_torque_max: float  # T_H at i_max [N m]
    flux_linkage_max: float  # psi(i_max) [Wb]
    inductance: float  # secant psi / i at i_max [H]
    inductance_incremental: float  # d psi / d i at i_max / 2 [H]
    coil_resistance: float  # R_c [Ohm]
    time_constant: float  # L / R_c (secant) [s]
    time_constant_63: float  # 63.2 % time at the constant voltage R_c i_max [s]
    rise_time: float  # 10-90 % of i_max at full supply [s]
    fall_time: float  # i_max to 10 % with the bridge's -V_s [s]
    fall_time_unipolar: float  # i_max to 10 % through the freewheel diode [s]
    coil_power_max: float  # R_c i_max^2 [W]
    stored_energy: float  # field energy at i_max [J]
    eddy_time_constant: float  # G_e dPhi/dF at i_max / 2 (0 when eddy currents are off) [s]
    steel_mass: float  # steel in the flux path [kg]
    fluid_volume: float  # fluid in the gaps [m^3]


def brake_summary(
    c: MagneticCircuit,
    mr: MRBrake,
    turns: int,
    resistance: float,
    i_max: float,
    supply_voltage: float,
    *,
    eddy: bool = False,
    loop_gain: float = 8.0,
    n: int = 201,
) -> tuple[BrakeSummary, FluxTables]:
    """Run the circuit and the coil transients of one brake.

    Parameters
    ----------
    c : MagneticCircuit
        Its ``faces, gap, r_inner, r_outer`` must equal ``mr``'s.
    mr : MRBrake
        The brake (its yield-stress law and torque geometry are used; its ``coil`` is not).
    turns, resistance, i_max, supply_voltage
        ``n_c`` [-], ``R_c`` [Ohm], current limit [A], ``V_s`` [V].
    eddy : bool
        Include the solid steel's eddy secondary (:func:`eddy_conductance`).
    """
    geo = (mr.faces, mr.gap, mr.r_inner, mr.r_outer)
    if geo != (c.faces, c.gap, c.r_inner, c.r_outer):
        raise ValueError(
            f"the circuit's faces/gap/radii {(c.faces, c.gap, c.r_inner, c.r_outer)} "
            f"differ from the brake's {geo}"
        )
    tab = flux_tables(c, turns, i_max, n=n, mr=mr)
    g_e = eddy_conductance(c) if eddy else 0.0
    coil = CoilDynamics(tab, resistance, g_e)
    bridge = Driver(supply_voltage, True, i_max, loop_gain)
    uni = Driver(supply_voltage, False, i_max, loop_gain)
    top = solve_flux(c, turns * i_max)
    k = n // 2
    dphi_df = (tab.flux_linkage[k + 1] - tab.flux_linkage[k - 1]) / (
        turns**2 * (tab.current[k + 1] - tab.current[k - 1])
    )
    path = flux_path(c)
    summary = BrakeSummary(
        faces=c.faces,
        gap=c.gap,
        r_inner=c.r_inner,
        r_outer=c.r_outer,
        turns=turns,
        i_max=i_max,
        supply_voltage=supply_voltage,
        field_H_bound=turns * i_max / (c.faces * c.gap),
        field_H_max=float(top.h_fluid),
        field_B_max=float(top.b_fluid),
        steel_B_max=float(abs(top.b_steel).max()) if top.b_steel.size else 0.0,
        leakage_factor=float((top.phi - top.phi_gap) / top.phi_gap),
        field_torque_max=float(field_volume(mr) * tab.yield_stress[-1]),
        flux_linkage_max=float(tab.flux_linkage[-1]),
        inductance=tab.inductance,
        inductance_incremental=tab.inductance_incremental,
        coil_resistance=resistance,
        time_constant=tab.inductance / resistance,
        time_constant_63=time_constant(coil),
        rise_time=rise_time(coil, bridge),
        fall_time=fall_time(coil, bridge),
        fall_time_unipolar=fall_time(coil, uni),
        coil_power_max=resistance * i_max**2,
        stored_energy=tab.energy,
        eddy_time_constant=g_e * dphi_df,
        steel_mass=STEEL_DENSITY * path.steel_volume,
        fluid_volume=c.fluid_volume,
    )
    if not math.isfinite(summary.rise_time):
        raise ValueError("the coil never reaches 90 % of i_max at full supply")
    return summary, tab
