"""MR fluid yield-stress laws and the multi-disc torque geometry (docs/model.md#mr-brake).

Pure functions of the design's parameters, shared by the magnetic-circuit tables
(:mod:`mrabs_ctrl.magnetic`) and the brake packing (:mod:`mrabs_ctrl.brake`), so neither
imports the other's internals:

- power law ``tau_y = min(k H^beta, tau_max)``;
- Carlson's saturating law ``tau_y = 271.7 kPa phi^1.5239 tanh(6.33e-6 H)`` (J. D. Carlson,
  "MR fluids and devices in the real world", Int. J. Mod. Phys. B 19 (2005) 1463);
- the field-torque volume ``K_H = (2 pi N / 3)(r_o^3 - r_i^3)``, ``T_H = K_H tau_y``.
"""

from __future__ import annotations

import math

import numpy as np

from .design.params import CarlsonLaw, MRBrake, PowerLaw

__all__ = [
    "CARLSON_EXPONENT",
    "CARLSON_FIELD",
    "CARLSON_SCALE",
    "field_volume",
    "yield_stress_of_law",
]

CARLSON_SCALE = 271.7e3
"""Carlson law scale [Pa] (times ``phi**1.5239``)."""
CARLSON_EXPONENT = 1.5239
"""Carlson law iron-fraction exponent [-]."""
CARLSON_FIELD = 6.33e-6
"""Carlson law field coefficient [m/A]."""


def field_volume(mr: MRBrake) -> float:
    """Field-torque volume ``K_H = (2 pi N / 3)(r_o^3 - r_i^3)`` [m^3]: ``T_H = K_H tau_y``."""
    return 2.0 * math.pi * mr.faces / 3.0 * (mr.r_outer**3 - mr.r_inner**3)


def yield_stress_of_law(law: PowerLaw | CarlsonLaw, h_field: float | np.ndarray) -> np.ndarray:
    """Yield stress ``tau_y(H)`` [Pa] at field strength ``H`` [A/m] (vectorised; ``H <= 0``
    gives 0)."""
    h = np.maximum(np.asarray(h_field, dtype=np.float64), 0.0)
    if isinstance(law, PowerLaw):
        return np.minimum(law.k * h**law.beta, law.tau_max)
    if isinstance(law, CarlsonLaw):
        return CARLSON_SCALE * law.phi**CARLSON_EXPONENT * np.tanh(CARLSON_FIELD * h)
    raise TypeError(f"unknown yield-stress law {law!r}")  # pragma: no cover
