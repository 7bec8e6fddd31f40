"""Designs: frozen parameter dataclasses and their TOML loading and validation.

>>> from mrabs_ctrl.design import load_design
>>> design = load_design("motorcycle")
>>> design.vehicle.wheel_names
('front', 'rear')
"""

from mrabs_ctrl.design.load import (
    DesignError,
    check_design,
    design_from_dict,
    design_to_dict,
    load_design,
    packaged_designs,
)
from mrabs_ctrl.design.params import (
    CarlsonLaw,
    Coil,
    CoilDriver,
    CoilOverride,
    Design,
    G,
    Geometry,
    HydraulicBrake,
    MagneticPath,
    MRBrake,
    PowerLaw,
    Resistances,
    Vehicle,
    Wheel,
    WheelBrake,
)

__all__ = [
    "CarlsonLaw",
    "Coil",
    "CoilDriver",
    "CoilOverride",
    "Design",
    "DesignError",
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
    "check_design",
    "design_from_dict",
    "design_to_dict",
    "load_design",
    "packaged_designs",
]
