"""Frozen parameter dataclasses of a design (vehicle, resistances, brakes).

Every field carries its unit in the comment and in ``metadata["unit"]``; the loader
(:mod:`mrabs_ctrl.design.load`) checks each numeric field against ``metadata["gt"]`` /
``metadata["ge"]`` / ``metadata["le"]`` / ``metadata["lt"]`` bounds and the
``metadata["valid"]`` range, and rejects NaN and inf.
Cross-field rules (``r_inner < r_outer``, ``a + b = wheelbase``, ...) live in
:func:`mrabs_ctrl.design.check.check_design`.

Bounds are of two kinds: physical (a mass is positive, a gap is open) and validity ranges
(``metadata["valid"] = (low, high)``).
A number outside the range of any road vehicle or MR brake these models describe (a wheel
radius of 0.05-2 m, a wheel inertia of 0.01-100 kg m^2, a coil wire of 0.01-10 mm, ...) is
almost surely a slip of units, and it makes the numerics meaningless (a 1e-300 kg m^2 wheel
responds infinitely fast; a 1e300 1/m magnetic circuit turns the torque curve into a step
that no current can invert), so the loader rejects it with the range. The ranges are wide:
each holds every real design by one to three orders of magnitude.

There are no defaults: a design file states every number, with its source.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..errors import DesignError

__all__ = [
    "DEFAULT_ENCODER_TEETH",
    "DEFAULT_PITCH_GYRATION",
    "CarlsonLaw",
    "Coil",
    "CoilDriver",
    "CoilOverride",
    "Design",
    "G",
    "Geometry",
    "HydraulicBrake",
    "MRBrake",
    "MagneticPath",
    "PowerLaw",
    "Resistances",
    "Vehicle",
    "Wheel",
    "WheelBrake",
]

G: float = 9.80665
"""Standard gravity [m/s^2]."""

DEFAULT_PITCH_GYRATION: float = 0.55
"""Pitch radius of gyration of a motorcycle + rider about the CG when the design gives no
``pitch_inertia`` [m] (estimate, docs/model.md#pitch: ``I_G = m k^2``, 75.6 kg m^2 for
250 kg: a frame + engine of ~30-40 kg m^2, the wheels at +-L/2 ~15 kg m^2, the rider's own
~7 kg m^2 and offset from the combined CG ~12 kg m^2)."""


DEFAULT_ENCODER_TEETH: int = 48
"""Teeth of a wheel-speed tone ring when the design gives no ``encoder_teeth`` [-] (Bosch
Automotive Handbook, wheel-speed sensors: passenger-car and motorcycle ABS rings carry ~40-100
teeth; 48 is a common car ring; docs/model.md#sensing-and-timing)."""


def _f(unit: str, valid: tuple[float, float] | None = None, **bounds: float) -> Any:
    """Field with a unit, bounds and a validity range in its metadata (required: no default).

    ``bounds`` (``gt``, ``ge``, ``lt``, ``le``) are physical: a mass is positive. ``valid`` is
    ``(low, high)``, the closed range of the models: a number outside it is refused as out
    of the models' validity (almost surely a slip of units).
    """
    meta: dict[str, Any] = {"unit": unit, **bounds}
    if valid is not None:
        meta["valid"] = valid
    return field(metadata=meta)


@dataclass(frozen=True)
class Wheel:
    """One wheel with its spin inertia."""

    radius: float = _f("m", gt=0.0, valid=(0.05, 2.0))  # effective rolling radius R [m]
    # wheel (+ disc + tyre) spin inertia J [kg m^2]
    inertia: float = _f("kg m^2", gt=0.0, valid=(0.01, 100.0))
    engine_inertia: float = _f("kg m^2", ge=0.0, valid=(0.0, 10.0))  # at the crank I_e [kg m^2]
    # crank / wheel speed psi (0: clutch open) [-]
    gear_ratio: float = _f("-", ge=0.0, valid=(0.0, 50.0))
    # engine drag (motoring) torque at the crank T_e [N m]; optional, absent: 0 (no engine).
    # It brakes the wheel through the gear ratio, psi T_e, only with the gear engaged (psi > 0)
    engine_drag: float | None = field(
        default=None,
        metadata={"optional": True, "unit": "N m", "ge": 0.0, "valid": (0.0, 500.0)},
    )
    # teeth of the wheel-speed sensor's tone ring N_t [-]; optional, absent:
    # DEFAULT_ENCODER_TEETH (docs/model.md#sensing-and-timing)
    encoder_teeth: int | None = field(
        default=None,
        metadata={"optional": True, "unit": "-", "ge": 1, "valid": (4, 1000)},
    )

    @property
    def teeth(self) -> int:
        """Teeth of the tone ring ``N_t`` [-]: ``encoder_teeth``, else
        :data:`DEFAULT_ENCODER_TEETH` (docs/model.md#sensing-and-timing)."""
        return DEFAULT_ENCODER_TEETH if self.encoder_teeth is None else self.encoder_teeth

    @property
    def effective_inertia(self) -> float:
        """Spin inertia seen by the wheel, ``J + psi^2 * I_e`` [kg m^2]
        (docs/model.md#vehicle-models)."""
        return self.inertia + self.gear_ratio**2 * self.engine_inertia

    @property
    def engine_drag_torque(self) -> float:
        """Engine drag torque at the wheel, ``psi T_e`` [N m] (0 with the clutch open or no
        engine; docs/model.md#vehicle-models)."""
        return self.gear_ratio * (self.engine_drag or 0.0)


@dataclass(frozen=True)
class Geometry:
    """In-plane geometry of a two-wheeler (motorcycle only)."""

    wheelbase: float = _f("m", gt=0.0, valid=(0.3, 10.0))  # L [m]
    cg_to_front: float = _f("m", gt=0.0)  # a, CG to front axle (horizontal) [m]
    cg_to_rear: float = _f("m", gt=0.0)  # b, CG to rear axle (horizontal) [m]
    cg_height: float = _f("m", ge=0.0, valid=(0.0, 5.0))  # h, CG height above ground [m]
    # pitch inertia of the sprung body (bike + rider) about its CG, I_G [kg m^2]; optional,
    # absent: m k^2 with the radius of gyration DEFAULT_PITCH_GYRATION (docs/model.md#pitch)
    pitch_inertia: float | None = field(
        default=None,
        metadata={"optional": True, "unit": "kg m^2", "gt": 0.0, "valid": (0.1, 1e5)},
    )
    # height of the aerodynamic centre of pressure above ground h_a [m]; optional, absent:
    # the CG height (drag then adds no pitch moment about the CG; docs/model.md#pitch)
    aero_height: float | None = field(
        default=None,
        metadata={"optional": True, "unit": "m", "ge": 0.0, "valid": (0.0, 5.0)},
    )


@dataclass(frozen=True)
class Vehicle:
    """Vehicle body: kind, mass, geometry and wheels (front first)."""

    kind: str = field(metadata={"choices": ("motorcycle", "quarter_car")})
    # total mass m (quarter car: corner mass) [kg]
    mass: float = _f("kg", gt=0.0, valid=(10.0, 50_000.0))
    geometry: Geometry | None = field(metadata={"optional": True})  # motorcycle only
    wheel_names: tuple[str, ...] = field(metadata={"unit": "-"})  # ("front", "rear") | ("wheel",)
    wheels: tuple[Wheel, ...] = field(metadata={"unit": "-"})  # same order as wheel_names

    @property
    def pitch_inertia(self) -> float:
        """Pitch inertia of the body about its CG, ``I_G`` [kg m^2] (0 for the quarter car):
        the geometry's ``pitch_inertia``, else ``m k^2`` with :data:`DEFAULT_PITCH_GYRATION`."""
        if self.geometry is None:
            return 0.0
        if self.geometry.pitch_inertia is not None:
            return self.geometry.pitch_inertia
        return self.mass * DEFAULT_PITCH_GYRATION**2

    @property
    def aero_height(self) -> float:
        """Height of the aerodynamic centre of pressure, ``h_a`` [m]: the geometry's
        ``aero_height``, else the CG height (0 for the quarter car)."""
        if self.geometry is None:
            return 0.0
        geo = self.geometry
        return geo.cg_height if geo.aero_height is None else geo.aero_height

    @property
    def n_wheels(self) -> int:
        """Number of braked wheels (1 for the quarter car, 2 for the motorcycle)."""
        return len(self.wheels)

    def wheel_index(self, name: str) -> int:
        """Index of the wheel called ``name``.

        Raises
        ------
        DesignError
            (a ``ValueError``) when no wheel has that name; the message names the choices.
        """
        if not isinstance(name, str) or name not in self.wheel_names:
            raise DesignError(
                "vehicle",
                "",
                f"unknown wheel {name!r}: this vehicle has {', '.join(self.wheel_names)}",
            )
        return self.wheel_names.index(name)


@dataclass(frozen=True)
class Resistances:
    """Driving resistances (docs/model.md#vehicle-models)."""

    rolling_f0: float = _f("-", ge=0.0, lt=0.2)  # Wong f_0 [-]
    rolling_fs: float = _f("-", ge=0.0, lt=0.2)  # Wong speed term f_s, (V/100 km/h)^2.5 [-]
    air_density: float = _f("kg/m^3", ge=0.0, valid=(0.0, 2.0))  # rho [kg/m^3]
    drag_area: float = _f("m^2", ge=0.0, valid=(0.0, 20.0))  # Cd * A [m^2]
    grade: float = _f("rad", gt=-0.5, lt=0.5)  # road grade theta, + uphill [rad]


@dataclass(frozen=True)
class PowerLaw:
    """Yield stress ``tau_y = min(k * H**beta, tau_max)``."""

    k: float = _f("Pa (m/A)^beta", gt=0.0, valid=(1e-12, 1e6))  # coefficient [Pa (m/A)^beta]
    beta: float = _f("-", gt=0.0, le=3.0)  # exponent [-]
    tau_max: float = _f("Pa", gt=0.0, valid=(100.0, 1e6))  # saturation cap [Pa]


@dataclass(frozen=True)
class CarlsonLaw:
    """Yield stress ``tau_y = 271.7 kPa * phi**1.5239 * tanh(6.33e-6 * H)`` (Carlson)."""

    phi: float = _f("-", gt=0.0, lt=0.6)  # iron volume fraction [-]


@dataclass(frozen=True)
class MagneticPath:
    """Steel return path and materials of the brake's magnetic circuit ``[...mr.magnetic]``
    (docs/model.md#magnetic-circuit; topology in :mod:`mrabs_ctrl.magnetic.circuit`)."""

    # t_d, each of the N - 1 steel discs in the pack [m]
    disc_thickness: float = _f("m", ge=0.0, valid=(0.0, 0.05))
    # t_p, each side plate (radial return) [m]
    plate_thickness: float = _f("m", gt=0.0, valid=(1e-4, 0.2))
    # r_h, inner radius of the outer cylinder (top of the coil window) [m]
    housing_inner_radius: float = _f("m", gt=0.0, valid=(0.005, 2.0))
    # t_h, radial wall of the outer cylinder [m]
    housing_thickness: float = _f("m", gt=0.0, valid=(1e-4, 0.2))
    # steel B-H curve: "1010" (Frohlich fit), "1010_femm" (tabulated), "ideal" (no reluctance)
    steel: str = field(metadata={"choices": ("1010", "1010_femm", "ideal")})
    # iron volume fraction of the fluid's Carlson B-H curve [-] (= the yield law's phi)
    fluid_phi: float = _f("-", gt=0.0, lt=0.6)
    # leakage permeance in parallel with the pack: "window" (coil-window estimate), "none"
    leakage: str = field(metadata={"choices": ("window", "none")})
    # eddy secondary of the steel: "solid" (estimated from its conductivity), "none"
    eddy: str = field(metadata={"choices": ("solid", "none")})


@dataclass(frozen=True)
class Coil:
    """The coil's winding ``[...mr.coil]``: round enamelled copper wire in the coil window
    (radially against the housing, as long axially as the disc pack)."""

    turns: int = _f("-", gt=0, valid=(1, 100_000))  # n_c [-]
    wire_diameter: float = _f("m", gt=0.0, valid=(1e-5, 0.01))  # d, bare copper [m]
    # d_ins, over the enamel [m]
    insulated_diameter: float = _f("m", gt=0.0, valid=(1e-5, 0.012))
    window_depth: float = _f("m", gt=0.0, valid=(1e-4, 0.5))  # d_w, radial [m]
    fill: float = _f("-", gt=0.0, le=0.907)  # k_f on the insulated circle [-]
    temperature: float = _f("degC", valid=(-50.0, 250.0))  # for R_c(T) [degC]


@dataclass(frozen=True)
class CoilDriver:
    """The coil's amplifier ``[...mr.driver]``.

    ``kind``: ``"bridge"`` (H-bridge, ``[-V_s, V_s]``), ``"unipolar"`` (``[0, V_s]`` with a
    freewheel diode), both with an inner proportional current loop
    ``V = sat(R_c i_cmd + K (i_cmd - i))``; or ``"ideal_current"``, the named idealisation:
    a first-order current lag ``tau_e = L_inc(i_max / 2) / R_c`` derived from the circuit.
    """

    kind: str = field(metadata={"choices": ("bridge", "unipolar", "ideal_current")})
    supply_voltage: float = _f("V", gt=0.0, valid=(0.1, 10_000.0))  # V_s [V]
    i_max: float = _f("A", gt=0.0, valid=(0.01, 1000.0))  # amplifier current limit [A]
    loop_gain: float = _f("V/A", ge=0.0, valid=(0.0, 10_000.0))  # inner current loop K [V/A]


@dataclass(frozen=True)
class CoilOverride:
    """Optional ``[...mr.override]``: pin literature values instead of the circuit's.

    ``inductance``: a linear coil ``psi = L i``; ``alpha``: a linear field law
    ``H = alpha n_c i``. ``mrabs info`` flags an override.
    """

    inductance: float | None = _f("H", gt=0.0, valid=(1e-5, 10.0), optional=True)  # L [H]
    alpha: float | None = _f("1/m", gt=0.0, valid=(1.0, 1e5), optional=True)  # [1/m]


@dataclass(frozen=True)
class MRBrake:
    """Multi-disc Bingham-plastic MR brake (docs/model.md#mr-brake)."""

    faces: int = _f("-", gt=0, valid=(1, 100))  # N fluid-wetted faces [-]
    r_inner: float = _f("m", gt=0.0)  # r_i [m]
    r_outer: float = _f("m", gt=0.0)  # r_o [m]
    gap: float = _f("m", gt=0.0, valid=(1e-5, 1.0))  # <= 0.01: check_design  # fluid gap h [m]
    viscosity: float = _f("Pa s", ge=0.0, valid=(0.0, 100.0))  # plastic viscosity mu_p [Pa s]
    yield_stress: PowerLaw | CarlsonLaw = field(metadata={"unit": "-"})
    magnetic: MagneticPath = field(metadata={"unit": "-"})
    coil: Coil = field(metadata={"unit": "-"})
    driver: CoilDriver = field(metadata={"unit": "-"})
    override: CoilOverride | None = field(metadata={"unit": "-", "optional": True})


@dataclass(frozen=True)
class HydraulicBrake:
    """Hydraulic brake for comparison: ``T_b = K_p * p``, lag + delay (docs/model.md#mr-brake)."""

    torque_gain: float = _f("N m/Pa", gt=0.0, valid=(1e-9, 1.0))  # K_p [N m/Pa]
    p_max: float = _f("Pa", gt=0.0, valid=(1e4, 1e9))  # maximum line pressure [Pa]
    lag: float = _f("s", gt=0.0, valid=(1e-4, 10.0))  # first-order pressure lag tau [s]
    delay: float = _f("s", ge=0.0, valid=(0.0, 1.0))  # transport delay [s]


@dataclass(frozen=True)
class WheelBrake:
    """Both brake models of one wheel; the design's ``brake`` chooses the active one."""

    mr: MRBrake = field(metadata={"unit": "-"})
    hydraulic: HydraulicBrake = field(metadata={"unit": "-"})


@dataclass(frozen=True)
class Design:
    """A complete, validated design (load it with :func:`mrabs_ctrl.load_design`)."""

    name: str = field(metadata={"unit": "-"})
    source: str = field(metadata={"unit": "-"})  # file it was read from
    vehicle: Vehicle = field(metadata={"unit": "-"})
    resistances: Resistances = field(metadata={"unit": "-"})
    brakes: tuple[WheelBrake, ...] = field(metadata={"unit": "-"})  # one per wheel
    brake: str = field(metadata={"choices": ("mr", "hydraulic")})  # active brake model
    default_road: str = field(metadata={"unit": "-"})  # a road preset name
