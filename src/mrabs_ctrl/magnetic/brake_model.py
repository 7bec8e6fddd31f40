"""A design file's MR brake as a magnetic circuit, a winding and flux-linkage tables.

The bridge from the design's parameters (:class:`~mrabs_ctrl.design.params.MRBrake`, with
its ``magnetic``, ``coil``, ``driver`` and optional ``override`` tables) to the physics of
this package (docs/model.md#magnetic-circuit, docs/magnetic_circuit.md):

- :func:`brake_circuit`, :func:`brake_winding`: the :class:`MagneticCircuit` and the
  :class:`CoilWinding` (the coil window lies radially against the housing, as long as the
  disc pack);
- :func:`validate_brake`: the cross-checks of the loader (winding fits, flux-path areas
  positive, supply above ``R_c i_max``, fluid ``phi`` equal to the yield law's);
- :func:`coil_model`: the tables the compiled core interpolates, ``psi(i)`` and the fluid
  field on a uniform current grid, ``i_s(psi)`` and the field on a uniform flux-linkage
  grid, with the coil's resistance, eddy conductance and inductances (cached per brake).

The tables are built from the exact curve parametrised by the gap flux (``mmf(Phi_gap)``
and ``psi(Phi_gap)`` are explicit, :mod:`.circuit`) on :data:`N_FINE` points, then
interpolated onto the uniform grids: one root-finding (the top point) per brake.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..design.params import CarlsonLaw, MRBrake
from ..errors import DesignError
from .bh import STEEL_1010_FROHLICH, CarlsonFluid, TabulatedBH
from .circuit import (
    MagneticCircuit,
    coil_flux_of_gap_flux,
    flux_path,
    mmf_of_gap_flux,
    solve_flux,
    validate_circuit,
)
from .coil import CoilWinding, check_supply, validate_winding
from .response import CoilDynamics, Driver, eddy_conductance
from .tables import FluxTables

__all__ = [
    "N_FINE",
    "N_TABLE",
    "STEELS",
    "CoilModel",
    "brake_circuit",
    "brake_driver",
    "brake_winding",
    "coil_dynamics",
    "coil_model",
    "coil_time_constant",
    "field_at_max",
    "loop_lag",
    "segment_slope",
    "validate_brake",
]

N_TABLE = 129
"""Points of each packed table (uniform grid) [-]: the linear interpolation of the field
torque is within 2e-4 of the circuit's between grid points (tests/test_brake.py)."""
N_FINE = 4097
"""Gap-flux points of the exact curve the tables are interpolated from [-]."""

STEELS = {"1010": STEEL_1010_FROHLICH, "1010_femm": TabulatedBH.steel_1010(), "ideal": None}
"""Steel B-H curves by design-file name (:mod:`.bh`; ``"ideal"``: no reluctance)."""


def brake_circuit(mr: MRBrake) -> MagneticCircuit:
    """The brake's lumped magnetic circuit (fluid B-H: Carlson's fit at ``fluid_phi``)."""
    m = mr.magnetic
    return MagneticCircuit(
        faces=mr.faces,
        gap=mr.gap,
        r_inner=mr.r_inner,
        r_outer=mr.r_outer,
        disc_thickness=m.disc_thickness,
        plate_thickness=m.plate_thickness,
        housing_inner_radius=m.housing_inner_radius,
        housing_thickness=m.housing_thickness,
        fluid=CarlsonFluid(m.fluid_phi),
        steel=STEELS[m.steel],
        leakage_permeance=None if m.leakage == "window" else 0.0,
    )


def brake_winding(mr: MRBrake) -> CoilWinding:
    """The coil's winding: window from ``r_h - d_w`` to ``r_h``, axial length the pack's."""
    c, m = mr.coil, mr.magnetic
    return CoilWinding(
        turns=c.turns,
        wire_diameter=c.wire_diameter,
        insulated_diameter=c.insulated_diameter,
        window_inner_radius=m.housing_inner_radius - c.window_depth,
        window_depth=c.window_depth,
        window_length=mr.faces * mr.gap + (mr.faces - 1) * m.disc_thickness,
        fill=c.fill,
    )


def brake_driver(mr: MRBrake) -> Driver:
    """The amplifier as :class:`~mrabs_ctrl.magnetic.response.Driver` (``ideal_current``
    maps to a bridge; its lag is not a driver)."""
    d = mr.driver
    return Driver(d.supply_voltage, d.kind != "unipolar", d.i_max, d.loop_gain)


def validate_brake(mr: MRBrake, source: str, path: str) -> None:
    """Raise a one-line :class:`DesignError` (file, dotted key, fix) when the brake's
    circuit, winding or supply is inconsistent. ``path`` is ``brakes.<wheel>.mr``."""
    validate_circuit(brake_circuit(mr), source, f"{path}.magnetic")
    m, c = mr.magnetic, mr.coil
    room = m.housing_inner_radius - mr.r_outer
    if c.window_depth > room:
        raise DesignError(
            source,
            f"{path}.coil.window_depth",
            f"= {c.window_depth!r} m does not fit between the disc pack (r_outer = "
            f"{mr.r_outer!r} m) and the housing (housing_inner_radius = "
            f"{m.housing_inner_radius!r} m): give <= {room:.4g} m or a larger housing",
        )
    w = brake_winding(mr)
    validate_winding(w, source, f"{path}.coil")
    check_supply(w, mr.driver.i_max, mr.driver.supply_voltage, c.temperature, source,
                 f"{path}.driver")  # fmt: skip
    law = mr.yield_stress
    if isinstance(law, CarlsonLaw) and law.phi != m.fluid_phi:
        raise DesignError(
            source,
            f"{path}.magnetic.fluid_phi",
            f"= {m.fluid_phi!r} differs from the Carlson yield law's phi = {law.phi!r}: "
            "one fluid has one iron fraction; give the same value in both",
        )
    if mr.driver.kind != "ideal_current" and not mr.driver.loop_gain > 0.0:
        raise DesignError(
            source,
            f"{path}.driver.loop_gain",
            f"= {mr.driver.loop_gain!r} V/A is not allowed: must be > 0 V/A for a "
            f"{mr.driver.kind!r} driver (the inner current loop needs a gain)",
        )


@lru_cache(maxsize=512)
def field_at_max(mr: MRBrake) -> float:
    """Fluid field ``H_f`` [A/m] at ``i_max`` (one circuit solve, cached per brake; the
    override's ``alpha n_c i_max`` when ``alpha`` is pinned)."""
    n, i_max = mr.coil.turns, mr.driver.i_max
    if mr.override is not None and mr.override.alpha is not None:
        return mr.override.alpha * n * i_max
    return float(solve_flux(brake_circuit(mr), n * i_max).h_fluid)


@dataclass(frozen=True, eq=False)
class CoilModel:
    """A brake's coil on its circuit, as the compiled core uses it (SI units).

    The arrays have shape ``(N_TABLE,)``; ``current`` and ``psi_grid`` are uniform from 0.
    """

    turns: int  # n_c [-]
    i_max: float  # top of the current grid [A]
    resistance: float  # R_c at the coil's temperature [Ohm]
    eddy_conductance: float  # G_e of the solid steel (0: none) [S]
    current: np.ndarray  # uniform current grid [A]
    psi_of_i: np.ndarray  # psi(i) [Wb]
    h_of_i: np.ndarray  # fluid field along current [A/m]
    psi_grid: np.ndarray  # uniform flux-linkage grid [Wb]
    i_of_psi: np.ndarray  # field-equivalent current i_s(psi) [A]
    h_of_psi: np.ndarray  # fluid field along psi_grid [A/m]
    inductance: float  # secant psi(i_max) / i_max [H]
    inductance_incremental: float  # d psi / d i at i_max / 2 [H]
    overridden: tuple[str, ...]  # the override table's pinned keys ("inductance", "alpha")

    @property
    def time_constant(self) -> float:
        """``tau_e = L_inc(i_max / 2) / R_c`` [s] (the ``ideal_current`` driver's lag)."""
        return self.inductance_incremental / self.resistance

    @property
    def eddy_time_constant(self) -> float:
        """``tau_eddy = G_e L_inc / n_c^2`` [s] at ``i_max / 2``."""
        return self.eddy_conductance * self.inductance_incremental / self.turns**2

    def incremental_inductance(self, current: float) -> float:
        """``d psi / d i`` [H] at ``current`` [A]: the slope of the table segment holding
        it (the derivative of the interpolant the compiled core uses)."""
        return segment_slope(self.psi_of_i, self.current[1] - self.current[0], current)


def segment_slope(table: np.ndarray, dx: float, x: float) -> float:
    """Slope of the uniform-grid table (step ``dx`` from 0) on the segment holding ``x``
    (right-continuous; clamped to the first and last segments)."""
    k = min(max(int(x // dx) if x > 0 else 0, 0), table.size - 2)
    return float((table[k + 1] - table[k]) / dx)


def loop_lag(
    inductance: float, resistance: float, eddy: float, loop_gain: float, ideal: bool
) -> float:
    """Small-signal lag [s] of the field-equivalent current behind the command.

    ``ideal_current``: ``L_inc / R_c``. Current loop ``V = R_c i_c + K (i_c - i)`` with the
    eddy secondary ``k = G_e / n_c^2`` (``eddy``): linearising ``d psi/dt = V - R_c i``,
    ``i = (i_s + k V)/(1 + k R_c)`` gives ``L_inc di_s/dt = (R_c + K)(i_c - i_s) /
    (1 + k (R_c + K))``, i.e. ``tau = L_inc / (R_c + K) + k L_inc`` with DC gain 1 (the
    loop's feed-forward ``R_c i_c``).
    """
    if ideal:
        return inductance / resistance
    return inductance / (resistance + loop_gain) + eddy * inductance


def coil_time_constant(mr: MRBrake, current: float | None = None) -> float:
    """:func:`loop_lag` of the brake's coil on its driver at ``current`` [A] (default
    ``i_max / 2``; the ``ideal_current`` lag is fixed at ``L_inc(i_max/2) / R_c``)."""
    m = coil_model(mr)
    d = mr.driver
    if d.kind == "ideal_current":
        return m.time_constant
    i = 0.5 * m.i_max if current is None else current
    return loop_lag(m.incremental_inductance(i), m.resistance,
                    m.eddy_conductance / m.turns**2, d.loop_gain, False)  # fmt: skip


@lru_cache(maxsize=256)
def coil_model(mr: MRBrake) -> CoilModel:
    """Build (once per brake) the coil's tables, resistance and eddy conductance."""
    n, i_max = mr.coil.turns, mr.driver.i_max
    c = brake_circuit(mr)
    current = np.linspace(0.0, i_max, N_TABLE)
    ov = mr.override
    pinned = tuple(k for k in ("inductance", "alpha") if ov is not None and getattr(ov, k))
    path = flux_path(c)
    top = float(solve_flux(c, n * i_max).phi_gap)
    phi_g = np.linspace(0.0, top, N_FINE)
    i_f = mmf_of_gap_flux(c, phi_g, path) / n
    i_f[-1] = i_max
    psi_f = n * coil_flux_of_gap_flux(c, phi_g, path)
    h_f = c.fluid.h(phi_g / c.gap_area)
    if "inductance" in pinned:
        l_pin = float(ov.inductance)  # type: ignore[union-attr]
        psi_of_i = l_pin * current
        l_inc = l_pin
    else:
        psi_of_i = np.interp(current, i_f, psi_f)
        # d psi / d i at i_max / 2 on the exact curve (central difference on N_FINE points)
        k = int(np.searchsorted(i_f, 0.5 * i_max))
        k = min(max(k, 1), N_FINE - 2)
        l_inc = float((psi_f[k + 1] - psi_f[k - 1]) / (i_f[k + 1] - i_f[k - 1]))
    psi_grid = np.linspace(0.0, float(psi_of_i[-1]), N_TABLE)
    i_of_psi = np.interp(psi_grid, psi_of_i, current)
    i_of_psi[-1] = i_max
    if "alpha" in pinned:
        h_of_i = ov.alpha * n * current  # type: ignore[union-attr]
        h_of_psi = ov.alpha * n * i_of_psi  # type: ignore[union-attr]
    else:
        h_of_i = np.interp(current, i_f, h_f)
        h_of_psi = np.interp(i_of_psi, i_f, h_f)
    g_e = eddy_conductance(c) if mr.magnetic.eddy == "solid" else 0.0
    for a in (current, psi_of_i, h_of_i, psi_grid, i_of_psi, h_of_psi):
        a.setflags(write=False)
    return CoilModel(
        turns=n,
        i_max=i_max,
        resistance=brake_winding(mr).resistance(mr.coil.temperature),
        eddy_conductance=g_e,
        current=current,
        psi_of_i=psi_of_i,
        h_of_i=h_of_i,
        psi_grid=psi_grid,
        i_of_psi=i_of_psi,
        h_of_psi=h_of_psi,
        inductance=float(psi_of_i[-1]) / i_max,
        inductance_incremental=l_inc,
        overridden=pinned,
    )


def coil_dynamics(mr: MRBrake) -> CoilDynamics:
    """The python reference of the coil (:class:`~.response.CoilDynamics`) on the same
    tables as the compiled core, for :func:`~.response.rise_time` / ``fall_time``."""
    m = coil_model(mr)
    e = m.inductance * m.i_max**2  # placeholder scalars; only the tables are used
    tab = FluxTables(
        current=m.current, flux_linkage=m.psi_of_i, h_fluid=m.h_of_i, b_fluid=m.h_of_i * 0.0,
        psi_grid=m.psi_grid, current_of_psi=m.i_of_psi, h_fluid_of_psi=m.h_of_psi,
        yield_stress=None, yield_stress_of_psi=None, inductance=m.inductance,
        inductance_incremental=m.inductance_incremental, energy=e, coenergy=e, turns=m.turns,
    )  # fmt: skip
    return CoilDynamics(tab, m.resistance, m.eddy_conductance)
