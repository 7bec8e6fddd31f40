"""Electrical dynamics of the brake coil with the flux linkage as state.

Coil (docs/model.md#magnetic-circuit)::

    d psi / dt = V - R_c i,        psi = n_c Phi(F),   F = n_c i_s(psi)

where ``i_s(psi)`` is the static inverse of the flux-linkage table. Solid steel adds eddy
currents: a lumped secondary of conductance ``G_e`` [S] linked by the flux carries
``i_e = G_e dPhi/dt`` and opposes the coil, ``n_c i = F + G_e dPhi/dt``. With
``dPhi/dt = (V - R_c i) / n_c`` the coil current is algebraic::

    i = (i_s(psi) + G_e V / n_c^2) / (1 + G_e R_c / n_c^2),

and the effective MMF ``F`` lags the coil's ``n_c i`` by ``tau_eddy = G_e dPhi/dF`` (a
first-order lag when the permeance is constant). ``G_e = 0`` gives ``i = i_s(psi)``.

The field (and the torque) follow ``i_s``, the *field-equivalent* current; the rise and fall
times below are measured on it.

Amplifier (:class:`Driver`): supply ``V_s``; an H-bridge applies ``[-V_s, V_s]``, a
unipolar stage ``[0, V_s]`` and freewheels through a diode (``V = -V_f`` while ``i > 0``);
an inner proportional current loop ``V = sat(R_c i_cmd + K (i_cmd - i))`` with the command
limited to ``[0, i_max]``; the coil current itself stays in ``[0, i_max]`` too (no
reverse-current demagnetising pulse is modelled).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import quad, solve_ivp
from scipy.interpolate import PchipInterpolator

from .circuit import (
    MagneticCircuit,
    coil_flux_of_gap_flux,
    field_energy,
    flux_path,
    mmf_of_gap_flux,
    solve_flux,
)
from .tables import FluxTables

__all__ = [
    "FREEWHEEL_VOLTAGE",
    "STEEL_RESISTIVITY",
    "CoilDynamics",
    "Driver",
    "EnergyCheck",
    "StepResponse",
    "eddy_conductance",
    "energy_check",
    "fall_time",
    "limited_rate",
    "rise_time",
    "step_response",
    "time_constant",
    "voltage_step",
]

FREEWHEEL_VOLTAGE = 0.7
"""Forward drop of a silicon freewheel diode [V] (a typical small-signal value; power
rectifiers give 0.8–1.1 V at their rated current)."""
STEEL_RESISTIVITY = 1.43e-7
"""Low-carbon (AISI 1010) steel resistivity at 20 °C [Ohm m] (ASM Handbook Vol. 1, 1990,
physical properties of carbon steels: about 0.14 µOhm m)."""


@dataclass(frozen=True)
class Driver:
    """Coil amplifier."""

    supply_voltage: float  # V_s [V]
    bridge: bool  # True: H-bridge [-V_s, V_s]; False: unipolar [0, V_s] + freewheel diode
    i_max: float  # current-command limit [A]
    loop_gain: float = 0.0  # inner proportional current loop K [V/A]
    freewheel_voltage: float = FREEWHEEL_VOLTAGE  # diode drop, unipolar only [V]

    def voltage(self, i_cmd: float, i: float, resistance: float) -> float:
        """Terminal voltage [V] the loop applies at command ``i_cmd`` and current ``i``."""
        i_cmd = min(max(i_cmd, 0.0), self.i_max)
        v = resistance * i_cmd + self.loop_gain * (i_cmd - i)
        lo = -self.supply_voltage if self.bridge else -self.freewheel_voltage
        return min(max(v, lo), self.supply_voltage)


@dataclass(frozen=True)
class CoilDynamics:
    """A coil on its circuit: the tables, its resistance and the eddy conductance."""

    tables: FluxTables  # psi(i), i(psi) of the coil
    resistance: float  # R_c [Ohm]
    eddy_conductance: float = 0.0  # G_e, lumped eddy secondary [S]; 0 = laminated/no eddy
    _i_of_psi: PchipInterpolator = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not (self.resistance > 0 and self.eddy_conductance >= 0):
            raise ValueError(
                f"R_c = {self.resistance} Ohm, G_e = {self.eddy_conductance} S: "
                "give R_c > 0 and G_e >= 0"
            )
        t = self.tables
        object.__setattr__(self, "_i_of_psi", PchipInterpolator(t.psi_grid, t.current_of_psi))

    def field_current(self, psi: float | np.ndarray) -> np.ndarray:
        """Field-equivalent current ``i_s(psi)`` [A] (monotone cubic through the table;
        its end pieces extrapolate)."""
        return self._i_of_psi(psi)

    def current(self, psi: float, volt: float) -> float:
        """Coil current [A] at flux linkage ``psi`` [Wb] and terminal voltage ``volt`` [V]."""
        k = self.eddy_conductance / self.tables.turns**2
        return float((self.field_current(psi) + k * volt) / (1.0 + k * self.resistance))


@dataclass(frozen=True)
class StepResponse:
    """A simulated coil transient."""

    t: np.ndarray  # time [s], shape (n,)
    psi: np.ndarray  # flux linkage [Wb]
    current: np.ndarray  # coil current [A]
    field_current: np.ndarray  # field-equivalent current i_s(psi) [A]
    voltage: np.ndarray  # terminal voltage [V]


def limited_rate(
    coil: CoilDynamics, volt: float, psi: float, i_lo: float, i_hi: float
) -> tuple[float, float, float]:
    """``(d psi/dt, i, V)`` at terminal voltage ``volt`` [V] with the amplifier's current
    limits ``i_lo <= i <= i_hi`` [A].

    Unlimited: ``i = (i_s + k V)/(1 + k R_c)``, ``k = G_e / n_c^2``, and
    ``d psi/dt = V - R_c i``. At a limit the amplifier holds the current there (its voltage
    follows), and the flux moves by the eddy secondary alone: ``d psi/dt = (i - i_s)/k``;
    without eddy currents (``k = 0``, ``i = i_s``) the flux then stops.
    """
    r = coil.resistance
    k = coil.eddy_conductance / coil.tables.turns**2
    i_s = float(coil.field_current(psi))
    i = (i_s + k * volt) / (1.0 + k * r)
    if i_lo <= i <= i_hi:
        return volt - r * i, i, volt
    if k == 0.0:  # i = i_s: hold the flux only where the voltage pushes past the limit
        d = volt - r * i
        if (i > i_hi and d > 0) or (i < i_lo and d < 0):
            return 0.0, i, r * i
        return d, i, volt
    i = min(max(i, i_lo), i_hi)
    d = (i - i_s) / k
    return d, i, d + r * i


def _loop_voltage(coil: CoilDynamics, drv: Driver, i_cmd: float, psi: float) -> tuple[float, ...]:
    """``(d psi/dt, i, V)`` of the closed current loop ``V = sat(R i_c + K (i_c - i))``
    (the algebraic loop through ``i(psi, V)`` solved in closed form, then saturated)."""
    r, kl = coil.resistance, drv.loop_gain
    k = coil.eddy_conductance / coil.tables.turns**2
    i_s = float(coil.field_current(psi))
    i_c = min(max(i_cmd, 0.0), drv.i_max)
    # unsaturated: i (1 + k r) = i_s + k (r i_c + K i_c - K i)
    i = (i_s + k * (r + kl) * i_c) / (1.0 + k * r + k * kl)
    v = drv.voltage(i_c, i, r)
    return limited_rate(coil, v, psi, *_limits(drv))


def _limits(drv: Driver) -> tuple[float, float]:
    """Current limits of the amplifier [A]: ``[0, i_max]`` for both stages. The current loop
    never commands a negative current (the MR torque follows ``|H|``, so a reverse current
    would brake again); once the coil current reaches 0 the flux decays by the eddy
    secondary alone. The compiled core keeps the same limits."""
    return 0.0, drv.i_max


def step_response(
    coil: CoilDynamics, drv: Driver, i_cmd: float, t_end: float, psi0: float = 0.0, n: int = 400
) -> StepResponse:
    """Closed current loop after a step of the command to ``i_cmd`` [A] at t = 0."""

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        return [_loop_voltage(coil, drv, i_cmd, y[0])[0]]

    t_eval = np.linspace(0.0, t_end, n)
    sol = solve_ivp(
        rhs, (0.0, t_end), [psi0], t_eval=t_eval, rtol=1e-10, atol=1e-12, max_step=t_end / 200
    )
    psi = sol.y[0]
    out = np.array([_loop_voltage(coil, drv, i_cmd, p) for p in psi])
    return StepResponse(sol.t, psi, out[:, 1], coil.field_current(psi), out[:, 2])


def voltage_step(
    coil: CoilDynamics,
    volt: float,
    psi0: float,
    targets: tuple[float, ...],
    t_max: float = 60.0,
    limits: tuple[float, float] = (-math.inf, math.inf),
) -> tuple[float, ...]:
    """Times [s] at which the field-equivalent current ``i_s`` crosses each target [A]
    under a constant terminal voltage ``volt`` [V] from ``psi(0) = psi0`` [Wb], with the
    amplifier's current ``limits`` [A] (:func:`limited_rate`). A target never reached
    gives ``inf``.
    """

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        return [limited_rate(coil, volt, y[0], *limits)[0]]

    events = []
    for target in targets:

        def ev(_t: float, y: np.ndarray, target: float = target) -> float:
            return float(coil.field_current(y[0])) - target

        events.append(ev)
    sol = solve_ivp(rhs, (0.0, t_max), [psi0], events=events, rtol=1e-11, atol=1e-13,
                    max_step=t_max / 1000)  # fmt: skip
    return tuple(float(te[0]) if te.size else math.inf for te in sol.t_events)


def rise_time(coil: CoilDynamics, drv: Driver) -> float:
    """10–90 % rise time [s] of ``i_s`` to ``i_max`` from rest at full supply ``V_s`` (the
    amplifier's current limit caps the coil current when eddy currents would exceed it)."""
    t10, t90 = voltage_step(coil, drv.supply_voltage, 0.0, (0.1 * drv.i_max, 0.9 * drv.i_max),
                            limits=_limits(drv))  # fmt: skip
    return t90 - t10


def fall_time(coil: CoilDynamics, drv: Driver) -> float:
    """Time [s] for ``i_s`` to fall from ``i_max`` (steady) to 10 % of it: reverse supply
    ``-V_s`` for the bridge, the freewheel diode ``-V_f`` for the unipolar stage."""
    psi0 = float(np.interp(drv.i_max, coil.tables.current, coil.tables.flux_linkage))
    volt = -drv.supply_voltage if drv.bridge else -drv.freewheel_voltage
    (t,) = voltage_step(coil, volt, psi0, (0.1 * drv.i_max,), limits=_limits(drv))
    return t


def time_constant(coil: CoilDynamics) -> float:
    """Effective time constant [s]: time for ``i_s`` to reach 63.2 % of ``i_max`` under the
    constant voltage ``R_c i_max`` (equals ``L / R_c`` exactly for a linear coil)."""
    i_max = float(coil.tables.current[-1])
    (t,) = voltage_step(coil, coil.resistance * i_max, 0.0, ((1.0 - math.exp(-1.0)) * i_max,))
    return t


def eddy_conductance(c: MagneticCircuit, resistivity: float = STEEL_RESISTIVITY) -> float:
    """Lumped eddy-secondary conductance ``G_e`` [S] of the solid steel (an estimate).

    Each azimuthal ring ``dr x dz`` of steel at radius ``r`` is a shorted turn of
    conductance ``sigma dr dz / (2 pi r)`` linking a fraction ``f`` of the flux; energy
    equivalence lumps it as ``f^2`` times that. Discs: ``f = (r^2 - r_i^2)/(r_o^2 - r_i^2)``
    across the annulus; side plates: ``f`` as the discs inside ``r_o`` and 1 outside, times
    1/3 for the linkage falling linearly through the plate's thickness; housing: 1/3 for
    the linkage falling across its wall. ``tau_eddy = G_e dPhi/dF`` then follows.
    """
    sig = 1.0 / resistivity
    ri, ro = c.r_inner, c.r_outer
    fr, _ = quad(lambda r: ((r * r - ri * ri) / (ro * ro - ri * ri)) ** 2 / r, ri, ro)
    g_discs = (c.faces - 1) * sig * c.disc_thickness * fr / (2.0 * math.pi)
    r_hm = c.housing_inner_radius + 0.5 * c.housing_thickness
    g_plates = 2.0 * sig * c.plate_thickness * (fr + math.log(r_hm / ro)) / (6.0 * math.pi)
    l_h = c.pack_length + c.plate_thickness
    g_housing = sig * l_h * c.housing_thickness / (2.0 * math.pi * r_hm) / 3.0
    return g_discs + g_plates + g_housing


@dataclass(frozen=True)
class EnergyCheck:
    """``∫ i d psi`` against the stored field energy at ``i_max``."""

    electrical: float  # ∫_0^{psi_max} i d psi = i_max psi_max - ∫ psi di [J]
    field: float  # ∫ H dB x volume over fluid, steel, + leakage P_l F^2/2 [J]
    quadrature_error: float = 0.0  # error estimate of the electrical integral [J]

    @property
    def relative_error(self) -> float:
        """``|electrical - field| / field`` [-]."""
        return abs(self.electrical - self.field) / self.field


def energy_check(c: MagneticCircuit, turns: int, i_max: float, n: int = 20001) -> EnergyCheck:
    """Energy closure of the circuit at ``i_max`` [A].

    ``∫ i d psi`` is integrated along the exact curve: ``Phi_gap`` on ``n`` uniform points
    gives ``i = mmf(Phi_gap) / n_c`` and ``psi = n_c Phi(Phi_gap)`` explicitly (no root
    finding), and the trapezoid rule on that curve is second-order accurate even across
    the kinks of a tabulated steel. The field side uses the materials' energy densities.
    """
    path = flux_path(c)
    top = solve_flux(c, np.array([turns * i_max]))
    phi_g = np.linspace(0.0, float(top.phi_gap[0]), n)
    i = mmf_of_gap_flux(c, phi_g, path) / turns
    psi = turns * coil_flux_of_gap_flux(c, phi_g, path)
    electrical = float(np.sum(0.5 * (i[1:] + i[:-1]) * np.diff(psi)))
    w = float(field_energy(c, top)[0])
    # error estimate: the same rule on every other point (Richardson: error ~ diff / 3)
    coarse = float(np.sum(0.5 * (i[2::2] + i[:-2:2]) * (psi[2::2] - psi[:-2:2])))
    return EnergyCheck(
        electrical=electrical, field=w, quadrature_error=abs(coarse - electrical) / 3
    )
