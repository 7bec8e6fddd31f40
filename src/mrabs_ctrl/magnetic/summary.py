"""One brake's derived numbers: field, torque, inductance, response, mass (keys as ``mrabs info``).

- :func:`brake_summary` runs a stand-alone circuit, its tables and the coil transients once
  and returns a frozen :class:`BrakeSummary`;
- :func:`brake_report` does the same for a design file's brake
  (:class:`~mrabs_ctrl.design.params.MRBrake`, its override honoured) from the tables the
  compiled core uses (:mod:`.brake_model`), and adds the brake's mass and heat capacity;
- :func:`brake_mass`, :func:`heat_capacity`: the parts of the brake
  (docs/model.md#magnetic-circuit).

The field names are the report keys of ``mrabs info --json``. One definition per quantity:
``time_constant`` is ``L_inc(i_max/2) / R_c`` (the ``ideal_current`` driver's lag of the
compiled core, eddy currents excluded), ``time_constant_63`` the 63.2 % time under the
constant voltage ``R_c i_max`` (eddy currents included).

Masses and heat capacities (lumped, at 300 K): steel 7870 kg/m^3 (ASM Handbook Vol. 1,
1990), 434 J/(kg K) (AISI 1010); copper 385 J/(kg K); the MR fluid by the mixture rule of
its iron volume fraction ``phi`` on pure iron (7870 kg/m^3, 447 J/(kg K)) and a hydrocarbon
carrier taken as unused engine oil (884.1 kg/m^3, 1909 J/(kg K)): 3119 kg/m^3 at
``phi = 0.32``, inside the 2.95-3.15 g/cm^3 of the LORD MRF-132DG data sheet. Heat data:
F. P. Incropera, D. P. DeWitt, T. L. Bergman, A. S. Lavine, *Fundamentals of Heat and Mass
Transfer*, 6th ed., Wiley 2007, Tables A.1 and A.5.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..design.params import MRBrake
from ..yield_law import field_volume, yield_stress_of_law
from .brake_model import brake_circuit, brake_winding, coil_model
from .circuit import MagneticCircuit, flux_path, solve_flux
from .response import (
    FREEWHEEL_VOLTAGE,
    CoilDynamics,
    Driver,
    eddy_conductance,
    fall_time,
    rise_time,
    time_constant,
)
from .tables import FluxTables, flux_tables

__all__ = [
    "CARRIER_DENSITY",
    "CARRIER_SPECIFIC_HEAT",
    "COPPER_SPECIFIC_HEAT",
    "IRON_DENSITY",
    "IRON_SPECIFIC_HEAT",
    "STEEL_DENSITY",
    "STEEL_SPECIFIC_HEAT",
    "BrakeMass",
    "BrakeReport",
    "BrakeSummary",
    "brake_mass",
    "brake_report",
    "brake_summary",
    "fluid_density",
    "full_supply_times",
    "heat_capacity",
]

STEEL_DENSITY = 7870.0
"""Low-carbon steel density [kg/m^3] (ASM Handbook Vol. 1, 1990: 7.87 g/cm^3)."""
STEEL_SPECIFIC_HEAT = 434.0
"""AISI 1010 specific heat at 300 K [J/(kg K)] (Incropera et al. 2007, Table A.1)."""
COPPER_SPECIFIC_HEAT = 385.0
"""Pure copper specific heat at 300 K [J/(kg K)] (Incropera et al. 2007, Table A.1)."""
IRON_DENSITY = 7870.0
"""Pure iron density [kg/m^3] (Incropera et al. 2007, Table A.1): the fluid's particles."""
IRON_SPECIFIC_HEAT = 447.0
"""Pure iron specific heat at 300 K [J/(kg K)] (Incropera et al. 2007, Table A.1)."""
CARRIER_DENSITY = 884.1
"""Carrier oil density [kg/m^3]: unused engine oil at 300 K (Incropera et al. 2007, Table
A.5), standing in for MRF-132DG's hydrocarbon carrier (estimate)."""
CARRIER_SPECIFIC_HEAT = 1909.0
"""Carrier oil specific heat at 300 K [J/(kg K)] (Incropera et al. 2007, Table A.5)."""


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
    time_constant: float  # L_inc(i_max / 2) / R_c [s]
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
        time_constant=tab.inductance_incremental / resistance,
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


def fluid_density(phi: float) -> float:
    """MR fluid density ``phi rho_Fe + (1 - phi) rho_oil`` [kg/m^3] (mixture rule)."""
    return phi * IRON_DENSITY + (1.0 - phi) * CARRIER_DENSITY


def _fluid_specific_heat(phi: float) -> float:
    """MR fluid specific heat [J/(kg K)]: the mass-weighted mean of iron and carrier."""
    m_fe = phi * IRON_DENSITY
    m_oil = (1.0 - phi) * CARRIER_DENSITY
    return (m_fe * IRON_SPECIFIC_HEAT + m_oil * CARRIER_SPECIFIC_HEAT) / (m_fe + m_oil)


@dataclass(frozen=True)
class BrakeMass:
    """The parts of an MR brake [kg] (shaft, hub, bearings, seals and fasteners excluded)."""

    discs: float  # the N - 1 steel discs over the fluid annulus r_i .. r_o [kg]
    steel: float  # two side plates r_i .. r_h + t_h and the housing wall over the pack [kg]
    fluid: float  # the fluid in the N gaps [kg]
    copper: float  # the coil's copper [kg]

    @property
    def total(self) -> float:
        """``discs + steel + fluid + copper`` [kg]."""
        return self.discs + self.steel + self.fluid + self.copper


def brake_mass(mr: MRBrake) -> BrakeMass:
    """Mass of the brake's parts from its geometry (:class:`BrakeMass`).

    Discs ``(N - 1) t_d pi (r_o^2 - r_i^2) rho_s``; side plates ``2 t_p pi ((r_h + t_h)^2 -
    r_i^2) rho_s``; housing wall ``pi ((r_h + t_h)^2 - r_h^2) l_pack rho_s`` with ``l_pack =
    N h + (N - 1) t_d``; fluid ``N h pi (r_o^2 - r_i^2) rho_f``; copper from the winding
    (:attr:`~.coil.CoilWinding.copper_mass`). The plates cover the whole face, so the steel
    holds the flux path of :func:`~.circuit.flux_path` (which starts at the pack's
    area-median radius).
    """
    m = mr.magnetic
    c = brake_circuit(mr)
    r_out = m.housing_inner_radius + m.housing_thickness
    annulus = c.gap_area
    discs = (mr.faces - 1) * m.disc_thickness * annulus * STEEL_DENSITY
    plates = 2.0 * m.plate_thickness * math.pi * (r_out**2 - mr.r_inner**2)
    wall = math.pi * (r_out**2 - m.housing_inner_radius**2) * c.pack_length
    return BrakeMass(
        discs=discs,
        steel=(plates + wall) * STEEL_DENSITY,
        fluid=c.fluid_volume * fluid_density(m.fluid_phi),
        copper=brake_winding(mr).copper_mass,
    )


def heat_capacity(mr: MRBrake) -> float:
    """Lumped heat capacity ``sum m_k c_k`` of the brake's parts [J/K] (:func:`brake_mass`)."""
    p = brake_mass(mr)
    return (
        (p.discs + p.steel) * STEEL_SPECIFIC_HEAT
        + p.fluid * _fluid_specific_heat(mr.magnetic.fluid_phi)
        + p.copper * COPPER_SPECIFIC_HEAT
    )


@dataclass(frozen=True)
class BrakeReport:
    """A design file's MR brake at ``i_max`` (SI units; field names are report keys)."""

    faces: int  # N [-]
    gap: float  # h [m]
    r_inner: float  # r_i [m]
    r_outer: float  # r_o [m]
    turns: int  # n_c [-]
    i_max: float  # [A]
    supply_voltage: float  # V_s [V]
    driver: str  # the driver's kind: "bridge", "unipolar" or "ideal_current"
    field_torque_max: float  # T_H = K_H tau_y(H_f) at i_max [N m]
    field_H_max: float  # H_f in the fluid at i_max [A/m]
    field_B_max: float  # B_f(H_f) in the fluid at i_max [T]
    flux_linkage_max: float  # psi(i_max) [Wb]
    inductance: float  # secant psi(i_max) / i_max [H]
    inductance_incremental: float  # d psi / d i at i_max / 2 [H]
    coil_resistance: float  # R_c at the coil's temperature [Ohm]
    time_constant: float  # L_inc(i_max / 2) / R_c [s]
    eddy_time_constant: float  # G_e L_inc(i_max / 2) / n_c^2 (0: no eddy currents) [s]
    rise_time: float  # 10-90 % of i_max from rest at full supply V_s [s]
    fall_time: float  # i_max to 10 %: -V_s (bridge), freewheel diode (unipolar) [s]
    fall_time_demagnetising: float  # the bridge's fall if it drove the coil to -i_max [s]
    coil_power_max: float  # R_c i_max^2 [W]
    mass: BrakeMass  # parts [kg]
    heat_capacity: float  # sum m_k c_k [J/K]
    override: tuple[str, ...]  # keys the design's [mr.override] pins ("inductance", "alpha")
    override_inductance: float | None  # the pinned L [H]
    override_alpha: float | None  # the pinned alpha [1/m]


def full_supply_times(
    current: np.ndarray,
    psi: np.ndarray,
    resistance: float,
    k_eddy: float,
    supply_voltage: float,
    i_max: float,
    bridge: bool = True,
    n: int = 4097,
    demagnetise: bool = False,
) -> tuple[float, float]:
    """Full-supply rise and fall times [s] of a coil by quadrature along its static curve.

    The flux linkage obeys :func:`~.response.limited_rate` at a constant terminal voltage
    ``V`` with the amplifier's current limits ``[i_lo, i_max]``: while the coil current
    ``i = (i_s + k V)/(1 + k R_c)`` (``k = G_e / n_c^2``) lies within them,
    ``d psi/dt = (V - R_c i_s)/(1 + k R_c)``; at a limit ``i_l``, ``d psi/dt = (i_l - i_s)/k``.
    So ``t = ∫ d psi / (d psi/dt)`` along ``psi(i_s)`` (trapezoid rule on ``n`` points,
    ``psi`` linear between the given points, as the compiled core interpolates it).

    Rise: 10–90 % of ``i_max`` from rest at ``V = V_s``. Fall: ``i_max`` to 10 % at
    ``V = -V_s`` (bridge) or through the freewheel diode ``V = -V_f`` (unipolar), with the
    amplifier's ``i_lo = 0`` (the toolbox's amplifier and compiled core never drive the coil
    current negative); ``demagnetise=True`` lets the bridge drive it to ``i_lo = -i_max``
    (a demagnetising pulse, faster with eddy currents; not used by the simulator).
    :func:`~.response.rise_time` / :func:`~.response.fall_time`
    integrate the same equations with ``solve_ivp`` (the reference).

    Parameters
    ----------
    current, psi : ndarray, shape (m,)
        The static curve ``psi(i_s)`` [A], [Wb], increasing from 0 to at least ``i_max``.
    resistance, k_eddy, supply_voltage, i_max
        ``R_c`` [Ohm], ``G_e / n_c^2`` [S], ``V_s`` [V], current limit [A].
    """
    r, k = resistance, k_eddy
    i_s = np.linspace(0.0, i_max, n)
    ps = np.interp(i_s, current, psi)

    def slowness(volt: float, i_lo: float) -> np.ndarray:
        """``1 / |d psi/dt|`` [s/Wb] at each ``i_s`` (inf where the flux stops)."""
        i = (i_s + k * volt) / (1.0 + k * r)
        free = (volt - r * i_s) / (1.0 + k * r)
        with np.errstate(divide="ignore", invalid="ignore"):
            rate = np.where(
                i > i_max, (i_max - i_s) / k, np.where(i < i_lo, (i_lo - i_s) / k, free)
            )
            return 1.0 / np.abs(rate)

    def segments(slow: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore"):
            return 0.5 * (slow[1:] + slow[:-1]) * np.diff(ps)

    i_lo = -i_max if (bridge and demagnetise) else 0.0
    up = np.concatenate(([0.0], np.cumsum(segments(slowness(supply_voltage, i_lo)))))
    t10, t90 = np.interp([0.1 * i_max, 0.9 * i_max], i_s, up)
    volt = -supply_voltage if bridge else -FREEWHEEL_VOLTAGE
    # the fall runs down from psi(i_max): time to each i_s, accumulated from the top
    down = np.concatenate((np.cumsum(segments(slowness(volt, i_lo))[::-1])[::-1], [0.0]))
    fall = float(np.interp(0.1 * i_max, i_s, down))
    return float(t90 - t10), fall


@lru_cache(maxsize=64)
def brake_report(mr: MRBrake) -> BrakeReport:
    """Derived numbers of a design file's MR brake (:class:`BrakeReport`).

    Everything comes from the tables the compiled core uses
    (:func:`~.brake_model.coil_model`, so an ``[mr.override]`` that pins ``inductance`` or
    ``alpha`` is honoured and flagged), the coil transients from the python reference
    :func:`full_supply_times` on those tables and the brake's driver (``ideal_current`` is
    measured as a bridge: the physical coil at full supply; ``unipolar`` falls through its
    freewheel diode). Cached per brake.
    """
    cm = coil_model(mr)
    h_max = float(cm.h_of_i[-1])
    ov = mr.override
    k = cm.eddy_conductance / cm.turns**2
    args = (cm.current, cm.psi_of_i, cm.resistance, k, mr.driver.supply_voltage, cm.i_max,
            mr.driver.kind != "unipolar")  # fmt: skip
    tr, tf = full_supply_times(*args)
    tf_demag = full_supply_times(*args, demagnetise=True)[1]
    if not math.isfinite(tr):
        raise ValueError("the coil never reaches 90 % of i_max at full supply")
    return BrakeReport(
        faces=mr.faces,
        gap=mr.gap,
        r_inner=mr.r_inner,
        r_outer=mr.r_outer,
        turns=cm.turns,
        i_max=cm.i_max,
        supply_voltage=mr.driver.supply_voltage,
        driver=mr.driver.kind,
        field_torque_max=float(field_volume(mr) * yield_stress_of_law(mr.yield_stress, h_max)),
        field_H_max=h_max,
        field_B_max=float(brake_circuit(mr).fluid.b(h_max)),
        flux_linkage_max=float(cm.psi_of_i[-1]),
        inductance=cm.inductance,
        inductance_incremental=cm.inductance_incremental,
        coil_resistance=cm.resistance,
        time_constant=cm.time_constant,
        eddy_time_constant=cm.eddy_time_constant,
        rise_time=tr,
        fall_time=tf,
        fall_time_demagnetising=tf_demag,
        coil_power_max=cm.resistance * cm.i_max**2,
        mass=brake_mass(mr),
        heat_capacity=heat_capacity(mr),
        override=cm.overridden,
        override_inductance=None if ov is None else ov.inductance,
        override_alpha=None if ov is None else ov.alpha,
    )
