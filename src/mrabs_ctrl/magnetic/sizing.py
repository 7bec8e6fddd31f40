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

The MMF of step 2 is explicit: the yield law is inverted for the fluid field
``H_f = tau_y^-1(T / K_H)``, and the circuit gives ``n_c i = mmf(Phi_gap)`` at
``Phi_gap = A_gap B_f(H_f)`` (:func:`~.circuit.mmf_of_gap_flux`, no root finding).

:func:`size_brake` (``mrabs size``) searches the geometry of a design's brake with
``scipy.optimize.differential_evolution``: the face count ``N`` (an integer), the inner radius
and radial width of the fluid annulus and the coil window's depth; each candidate is sized by
:func:`size_for_torque` at the amplifier's ``i_max`` (turns and wire follow) and rounded as a
design file states it. It minimises the full-supply rise time (:func:`rise_time_estimate`) or
the brake's mass (:func:`~.summary.brake_mass`) under the envelope (outer radius, axial
width), mass and supply limits; infeasible candidates get a penalty above every feasible one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import differential_evolution

from ..brake import viscous_coefficient
from ..design.params import CarlsonLaw, Coil, CoilDriver, MRBrake, PowerLaw
from ..errors import InputError
from ..yield_law import (
    CARLSON_EXPONENT,
    CARLSON_FIELD,
    CARLSON_SCALE,
    field_volume,
    yield_stress_of_law,
)
from .brake_model import brake_circuit, brake_winding
from .circuit import MagneticCircuit, coil_flux_of_gap_flux, flux_path, mmf_of_gap_flux, solve_flux
from .coil import DEFAULT_FILL, CoilWinding
from .response import eddy_conductance
from .summary import brake_mass, full_supply_times

__all__ = [
    "ENAMEL_BUILD",
    "H_SIZING_MAX",
    "MINIMISE",
    "SizedBrake",
    "SizingError",
    "SizingResult",
    "rise_time_estimate",
    "size_brake",
    "size_for_torque",
]

ENAMEL_BUILD = 0.07e-3
"""Diametral increase of grade-2 enamel on a 0.5–2 mm copper wire [m] (IEC 60317-0-1)."""
H_SIZING_MAX = 2e6
"""Largest fluid field the sizing will ask for [A/m]: a torque that needs more is out of
reach of the geometry (MRF-132DG is saturated far below it)."""
MINIMISE = ("rise_time", "mass")
"""Objectives of :func:`size_brake`."""
WIRE_STEP = 1e-5
"""Bare wire diameters are rounded down to 0.01 mm [m]."""
STEEL_STEP = 1e-4
"""Plate and housing thicknesses are rounded up to 0.1 mm [m]."""
GEOMETRY_STEP = 5e-4
"""Radii and the window depth of a candidate are rounded to 0.5 mm [m]."""


class SizingError(InputError):
    """A sizing target or limit that no geometry meets; ``parameter`` names the argument of
    :func:`size_brake` to change (the command line's option of the same name)."""

    def __init__(self, parameter: str, value: object, problem: str) -> None:
        self.parameter = parameter
        self.value = value
        self.problem = problem
        super().__init__(f"{parameter} = {value}: {problem}")

    def __reduce__(self) -> tuple[type, tuple[str, object, str]]:
        return (type(self), (self.parameter, self.value, self.problem))


def _field_for_yield_stress(law: PowerLaw | CarlsonLaw, tau: float) -> float:
    """The fluid field [A/m] at which the yield law reaches ``tau`` [Pa] (``inf`` above its
    saturation)."""
    if isinstance(law, CarlsonLaw):
        ratio = tau / (CARLSON_SCALE * law.phi**CARLSON_EXPONENT)
        return math.atanh(ratio) / CARLSON_FIELD if ratio < 1.0 else math.inf
    if isinstance(law, PowerLaw):
        return (tau / law.k) ** (1.0 / law.beta) if tau < law.tau_max else math.inf
    raise TypeError(f"unknown yield-stress law {law!r}")  # pragma: no cover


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
    h_f = _field_for_yield_stress(mr.yield_stress, torque / k_h)
    if not h_f <= H_SIZING_MAX:
        raise ValueError(f"{torque} N m exceeds this geometry's saturated field torque")
    # steel sized at the gap flux of the target field (the same in any circuit)
    phi = c.gap_area * float(c.fluid.b(h_f))
    r_m = math.sqrt(0.5 * (mr.r_inner**2 + mr.r_outer**2))
    area = phi / b_steel
    t_p = area / (2.0 * math.pi * r_m)
    r_h = c.housing_inner_radius
    t_h = math.sqrt(r_h**2 + area / math.pi) - r_h
    c = replace(c, plate_thickness=t_p, housing_thickness=t_h)
    mmf = float(mmf_of_gap_flux(c, phi))
    turns = math.ceil(mmf / i_max)
    a_w = window_depth * c.pack_length
    d_ins = math.sqrt(4.0 * fill * a_w / (math.pi * turns)) * (1.0 - 1e-9)
    w = CoilWinding(turns=turns, wire_diameter=d_ins - enamel, insulated_diameter=d_ins,
                    window_inner_radius=mr.r_outer + clearance, window_depth=window_depth,
                    window_length=c.pack_length, fill=fill)  # fmt: skip
    return SizedBrake(c, w, mmf, i_max)


def rise_time_estimate(mr: MRBrake, n: int = 257) -> float:
    """Full-supply 10–90 % rise time [s] of a design's coil by quadrature (fast; for sizing).

    From rest at ``V_s``, without the current loop (the amplifier's current limit only),
    the flux linkage obeys :func:`~.response.limited_rate`: while the coil current
    ``i = (i_s + k V_s)/(1 + k R_c)`` (``k = G_e / n_c^2``) is below ``i_max``,
    ``d psi/dt = (V_s - R_c i_s)/(1 + k R_c)``; at the limit ``d psi/dt = (i_max - i_s)/k``.
    So ``t(i_s) = ∫ dpsi / (d psi/dt)`` along the static curve ``psi(i_s)``
    (:func:`~.summary.full_supply_times`) on ``n`` gap-flux points of the exact curve
    (:mod:`.circuit`; no override, no table). :func:`~.response.rise_time` is the reference.
    """
    c = brake_circuit(mr)
    n_c, i_max, v_s = mr.coil.turns, mr.driver.i_max, mr.driver.supply_voltage
    r = brake_winding(mr).resistance(mr.coil.temperature)
    k = (eddy_conductance(c) if mr.magnetic.eddy == "solid" else 0.0) / n_c**2
    path = flux_path(c)
    top = float(solve_flux(c, n_c * i_max).phi_gap)
    phi_g = np.linspace(0.0, top, n)
    i_s = mmf_of_gap_flux(c, phi_g, path) / n_c
    psi = n_c * coil_flux_of_gap_flux(c, phi_g, path)
    return full_supply_times(i_s, psi, r, k, v_s, i_max, mr.driver.kind != "unipolar")[0]


@dataclass(frozen=True)
class SizingResult:
    """The brake :func:`size_brake` found."""

    brake: MRBrake  # the sized brake, as a design file states it
    minimise: str  # the objective: "rise_time" or "mass"
    rise_time: float  # rise_time_estimate of the brake [s]
    mass: float  # brake_mass(...).total [kg]
    outer_radius: float  # r_h + t_h [m]
    width: float  # axial width l_pack + 2 t_p [m]
    evaluations: int  # candidates evaluated [-]


def _round(x: float, step: float, how: str = "nearest") -> float:
    f = {"nearest": round, "down": math.floor, "up": math.ceil}[how]
    return round(f(x / step) * step, 9)


def _candidate(base: MRBrake, torque: float, faces: int, r_inner: float, width: float,
               window: float, supply_voltage: float, i_max: float) -> MRBrake:  # fmt: skip
    """A brake of ``faces`` gaps on the annulus ``r_inner .. r_inner + width`` with a coil
    window ``window`` deep, sized for ``torque`` at ``i_max`` and rounded (ValueError when
    the torque is out of reach)."""
    m, co = base.magnetic, base.coil
    clearance = m.housing_inner_radius - co.window_depth - base.r_outer
    r_i = _round(r_inner, GEOMETRY_STEP)
    r_o = _round(r_inner + width, GEOMETRY_STEP)
    d_w = _round(window, GEOMETRY_STEP)
    mr = replace(base, faces=faces, r_inner=r_i, r_outer=r_o)
    sb = size_for_torque(mr, brake_circuit(base), torque, i_max, d_w,
                         disc_thickness=m.disc_thickness, clearance=clearance,
                         fill=co.fill)  # fmt: skip
    enamel = co.insulated_diameter - co.wire_diameter
    wire = _round(sb.winding.wire_diameter - 1e-9, WIRE_STEP, "down")  # fits after rounding
    c = sb.circuit
    mag = replace(m, plate_thickness=_round(c.plate_thickness, STEEL_STEP, "up"),
                  housing_inner_radius=round(c.housing_inner_radius, 9),
                  housing_thickness=_round(c.housing_thickness, STEEL_STEP, "up"))  # fmt: skip
    coil = Coil(turns=sb.winding.turns, wire_diameter=wire,
                insulated_diameter=round(wire + enamel, 9), window_depth=d_w, fill=co.fill,
                temperature=co.temperature)  # fmt: skip
    drv = CoilDriver(kind=base.driver.kind, supply_voltage=supply_voltage, i_max=i_max,
                     loop_gain=base.driver.loop_gain)  # fmt: skip
    return replace(mr, magnetic=mag, coil=coil, driver=drv, override=None)


def _violations(mr: MRBrake, max_outer_radius: float, max_width: float, max_mass: float,
                max_drag: float) -> dict[str, float]:  # fmt: skip
    """Relative excess of each limit (0 when met), keyed by the argument to change."""
    m = mr.magnetic
    outer = m.housing_inner_radius + m.housing_thickness
    width = mr.faces * mr.gap + (mr.faces - 1) * m.disc_thickness + 2.0 * m.plate_thickness
    v_rc = brake_winding(mr).resistance(mr.coil.temperature) * mr.driver.i_max
    return {
        "max_outer_radius": max(outer / max_outer_radius - 1.0, 0.0),
        "max_width": max(width / max_width - 1.0, 0.0),
        "max_mass": max(brake_mass(mr).total / max_mass - 1.0, 0.0),
        "supply_voltage": max(v_rc / mr.driver.supply_voltage - 1.0, 0.0),
        "max_drag_coefficient": max(viscous_coefficient(mr) / max_drag - 1.0, 0.0),
    }


_FIXES = {
    "max_outer_radius": "no brake that reaches the torque fits this outer radius (housing "
    "r_h + t_h); raise it, allow more faces (faces_max) or lower the torque",
    "max_width": "no brake that reaches the torque fits this axial width; raise it, allow "
    "fewer faces or a larger radius, or lower the torque",
    "max_mass": "every brake found that reaches the torque is heavier; raise it or lower the "
    "torque",
    "supply_voltage": "is below R_c i_max of every brake found; raise it or lower i_max",
    "max_drag_coefficient": "every brake found that reaches the torque drags more off-state "
    "(pi N mu_p (r_o^4 - r_i^4) / (2 h)); raise it or lower the torque",
}

PENALTY = 1e6
"""Objective of an infeasible candidate, plus its violations (above any feasible value)."""


def size_brake(
    base: MRBrake,
    torque: float,
    *,
    supply_voltage: float | None = None,
    i_max: float | None = None,
    max_outer_radius: float | None = None,
    max_width: float = math.inf,
    max_mass: float = math.inf,
    max_drag_coefficient: float = math.inf,
    min_inner_radius: float | None = None,
    faces_max: int = 16,
    minimise: str = "rise_time",
    maxiter: int = 20,
    popsize: int = 8,
    seed: int = 0,
) -> SizingResult:
    """Search the brake geometry for a field-torque target (``mrabs size``).

    Parameters
    ----------
    base : MRBrake
        Supplies the gap, fluid, yield law, steel, disc thickness, clearance, wire enamel,
        fill, coil temperature and driver kind and loop gain.
    torque : float
        Field torque to reach at ``i_max`` [N m].
    supply_voltage, i_max : float, optional
        ``V_s`` [V] and the current limit [A] (default: the base driver's).
    max_outer_radius : float, optional
        Envelope: housing outer radius ``r_h + t_h`` [m] (default: the base brake's).
    max_width, max_mass, max_drag_coefficient : float
        Envelope: axial width ``l_pack + 2 t_p`` [m]; brake mass [kg]; off-state viscous
        drag per wheel speed [N m s] (default: none).
    min_inner_radius : float, optional
        Smallest ``r_i`` (shaft and hub) [m] (default: the base brake's).
    faces_max : int
        Most fluid gaps ``N`` (searched from 2).
    minimise : {"rise_time", "mass"}
        :func:`rise_time_estimate` or the brake's mass.
    maxiter, popsize, seed
        Differential-evolution budget (generations, population per variable) and seed.

    Raises
    ------
    SizingError
        (an :class:`~mrabs_ctrl.errors.InputError`) naming the argument to change: the
        torque is out of reach in the envelope, or no candidate met a limit.
    """
    d, m = base.driver, base.magnetic
    v_s = d.supply_voltage if supply_voltage is None else float(supply_voltage)
    i_m = d.i_max if i_max is None else float(i_max)
    r_env = (m.housing_inner_radius + m.housing_thickness if max_outer_radius is None
             else float(max_outer_radius))  # fmt: skip
    r_min = base.r_inner if min_inner_radius is None else float(min_inner_radius)
    if minimise not in MINIMISE:
        raise SizingError("minimise", repr(minimise), f"choose one of {', '.join(MINIMISE)}")
    for name, v in (("torque", torque), ("supply_voltage", v_s), ("i_max", i_m),
                    ("max_outer_radius", r_env), ("min_inner_radius", r_min)):  # fmt: skip
        if not (math.isfinite(v) and v > 0):
            raise SizingError(name, v, "give a finite value > 0")
    if not (isinstance(faces_max, int) and faces_max >= 2):
        raise SizingError("faces_max", faces_max, "give a whole number >= 2")
    clearance = m.housing_inner_radius - base.coil.window_depth - base.r_outer
    w_lo, w_hi = 3e-3, 0.05
    room = r_env - clearance - w_lo - STEEL_STEP - r_min
    # torque bound: faces_max gaps on the largest annulus at the sizing's largest field
    k_max = 2.0 * math.pi * faces_max / 3.0 * ((r_min + room) ** 3 - r_min**3)
    t_max = k_max * float(yield_stress_of_law(base.yield_stress, H_SIZING_MAX)) if room > 0 else 0.0
    if not torque < t_max:
        raise SizingError(
            "torque",
            f"{torque:g} N m",
            f"is out of reach: {faces_max} faces from r_i = {r_min:g} m within the outer "
            f"radius {r_env:g} m give at most {t_max:.0f} N m; raise max_outer_radius or "
            "faces_max, or lower the torque",
        )
    bounds = [(2, faces_max), (r_min, r_min + room), (5e-3, room), (w_lo, w_hi)]
    n_eval = [0]
    least = dict.fromkeys(_FIXES, math.inf)

    def objective(x: np.ndarray) -> float:
        n_eval[0] += 1
        try:
            mr = _candidate(base, torque, int(round(x[0])), x[1], x[2], x[3], v_s, i_m)
        except ValueError:  # torque out of reach: worse than any limit missed
            return 1e3 * PENALTY
        viol = _violations(mr, r_env, max_width, max_mass, max_drag_coefficient)
        for key, v in viol.items():
            least[key] = min(least[key], v)
        if any(viol.values()):
            return PENALTY * (1.0 + min(sum(viol.values()), 100.0))
        return rise_time_estimate(mr) if minimise == "rise_time" else brake_mass(mr).total

    res = differential_evolution(objective, bounds, integrality=[True, False, False, False],
                                 maxiter=maxiter, popsize=popsize, rng=np.random.default_rng(seed),
                                 polish=False, tol=1e-6)  # fmt: skip
    x = res.x
    try:
        mr = _candidate(base, torque, int(round(x[0])), x[1], x[2], x[3], v_s, i_m)
    except ValueError:
        raise SizingError(
            "torque", f"{torque:g} N m", "no candidate reached it within the envelope; raise "
            "max_outer_radius or faces_max, lower the torque, or give a larger budget",
        ) from None  # fmt: skip
    viol = _violations(mr, r_env, max_width, max_mass, max_drag_coefficient)
    if any(viol.values()):
        # blame the limit that no candidate met (else the best candidate's worst)
        unmet = {k: v for k, v in least.items() if 0 < v < math.inf}
        blame = unmet or viol
        worst = max(blame, key=blame.__getitem__)
        value = {"max_outer_radius": r_env, "max_width": max_width, "max_mass": max_mass,
                 "supply_voltage": v_s,
                 "max_drag_coefficient": max_drag_coefficient}[worst]  # fmt: skip
        raise SizingError(worst, f"{value:g}", _FIXES[worst])
    mag = mr.magnetic
    return SizingResult(
        brake=mr,
        minimise=minimise,
        rise_time=rise_time_estimate(mr),
        mass=brake_mass(mr).total,
        outer_radius=mag.housing_inner_radius + mag.housing_thickness,
        width=mr.faces * mr.gap + (mr.faces - 1) * mag.disc_thickness + 2 * mag.plate_thickness,
        evaluations=n_eval[0],
    )
