"""Size a brake's coil and steel for a field-torque target (a seed for ``mrabs size``).

For a fluid geometry (faces, gap, radii) the sizing:

1. sizes the steel so that it carries the gap flux at the target field at no more than
   ``b_steel`` (side plates at the pack's area-median radius, housing wall);
2. finds the MMF ``n_c i`` at which ``T_H = (2 pi N / 3) tau_y(H_f) (r_o^3 - r_i^3)``
   reaches the target (``brentq`` on the circuit);
3. takes ``n_c = ceil(MMF / i_max)`` turns and the thickest enamelled wire that fits the
   coil window (radial depth ``d_w``, axial length = the disc pack's), which sets ``R_c``.

Grade-2 enamel adds about 0.07 mm to a 0.5–2 mm wire (IEC 60317-0-1, maximum overall
diameters); the default ``enamel`` is that.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from scipy.optimize import brentq

from ..design.params import MRBrake
from ..yield_law import field_volume, yield_stress_of_law
from .circuit import MagneticCircuit, solve_flux
from .coil import DEFAULT_FILL, CoilWinding

__all__ = ["ENAMEL_BUILD", "SizedBrake", "size_for_torque"]

ENAMEL_BUILD = 0.07e-3
"""Diametral increase of grade-2 enamel on a 0.5–2 mm copper wire [m] (IEC 60317-0-1)."""


@dataclass(frozen=True)
class SizedBrake:
    """A circuit and coil that reach a torque target."""

    circuit: MagneticCircuit
    winding: CoilWinding
    mmf: float  # n_c i at the target [A]
    i_max: float  # [A]


def size_for_torque(
    mr: MRBrake,
    template: MagneticCircuit,
    torque: float,
    i_max: float,
    window_depth: float,
    *,
    disc_thickness: float = 2e-3,
    b_steel: float = 1.5,
    clearance: float = 1e-3,
    fill: float = DEFAULT_FILL,
    enamel: float = ENAMEL_BUILD,
) -> SizedBrake:
    """Size steel and coil of brake ``mr`` (its fluid geometry and yield law) for ``torque``.

    Parameters
    ----------
    mr : MRBrake
        Fluid geometry and yield-stress law (its ``coil`` is ignored).
    template : MagneticCircuit
        Supplies the fluid and steel materials and the leakage setting; its geometry is
        replaced.
    torque : float
        Field-torque target at ``i_max`` [N m].
    i_max : float
        Amplifier current limit [A].
    window_depth : float
        Radial depth of the coil window [m].
    disc_thickness, b_steel, clearance, fill, enamel
        Disc thickness [m], steel flux density at the target [T], radial clearance between
        the pack and the window [m], fill factor [-], enamel build [m].
    """
    k_h = field_volume(mr)
    c = replace(template, faces=mr.faces, gap=mr.gap, r_inner=mr.r_inner, r_outer=mr.r_outer,
                disc_thickness=disc_thickness,
                housing_inner_radius=mr.r_outer + clearance + window_depth)  # fmt: skip

    def torque_at(mmf: float, circ: MagneticCircuit) -> float:
        h = solve_flux(circ, mmf).h_fluid
        return float(k_h * yield_stress_of_law(mr.yield_stress, h))

    # steel sized at the ideal-steel field of the target
    ideal = replace(c, steel=None, leakage_permeance=0.0)
    top = mr.faces * mr.gap * 2e6
    if torque_at(top, ideal) < torque:
        raise ValueError(f"{torque} N m exceeds this geometry's saturated field torque")
    f0 = brentq(lambda f: torque_at(f, ideal) - torque, 0.0, top, xtol=1e-6)
    phi = float(solve_flux(ideal, f0).phi_gap)
    r_m = math.sqrt(0.5 * (mr.r_inner**2 + mr.r_outer**2))
    area = phi / b_steel
    t_p = area / (2.0 * math.pi * r_m)
    r_h = c.housing_inner_radius
    t_h = math.sqrt(r_h**2 + area / math.pi) - r_h
    c = replace(c, plate_thickness=t_p, housing_thickness=t_h)
    mmf = brentq(lambda f: torque_at(f, c) - torque, f0, 20.0 * f0, xtol=1e-6)
    turns = math.ceil(mmf / i_max)
    a_w = window_depth * c.pack_length
    d_ins = math.sqrt(4.0 * fill * a_w / (math.pi * turns)) * (1.0 - 1e-9)
    w = CoilWinding(turns=turns, wire_diameter=d_ins - enamel, insulated_diameter=d_ins,
                    window_inner_radius=mr.r_outer + clearance, window_depth=window_depth,
                    window_length=c.pack_length, fill=fill)  # fmt: skip
    return SizedBrake(c, w, mmf, i_max)
