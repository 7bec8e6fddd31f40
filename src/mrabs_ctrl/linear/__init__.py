"""Linearised wheel-slip models as python-control systems
(docs/model.md#linearised-wheel-slip-dynamics).

Speed is frozen: ``v`` is a slowly varying parameter (Savaresi & Tanelli, *Active Braking
Control Systems Design for Vehicles*, 2010), and the state of wheel ``w`` is its slip
``lam = 1 - omega R / v`` and its actuator state (coil current ``i`` [A], or line pressure
``p`` [Pa] for the hydraulic brake). Both come from the one plant right-hand side
:func:`mrabs_ctrl.vehicle.core.plant_rhs`, evaluated at ``omega = (1 - lam) v / R``::

    dlam/dt = -(R / v) domega/dt + (1 - lam) (dv/dt) / v

For a single corner (quarter car) this is, with ``T_b = T_H(i) + c omega`` and body
deceleration ``d = (mu Fz + F_ext) / m`` (``F_ext``: rolling, aero and grade resistance)::

    dlam/dt = -(Fz / v) (R^2/J + (1-lam)/m) mu(lam) + (R / (J v)) T_H(i)
              + c (1 - lam) / J - (1 - lam) F_ext / (m v)

and its Jacobian about ``(lam0, i0)`` at ``v0`` (:func:`slip_dynamics_coefficients`)::

    a = -(Fz/v0) (R^2/J + (1-lam0)/m) mu'(lam0) + d0/v0 - c/J,       b = R / (J v0)

With ``d0 = mu(lam0) Fz / m`` (no resistances) and ``c = 0`` this is exactly the single-corner
model of docs/model.md#linearised-wheel-slip-dynamics,
``a = -(Fz/v0)((R^2/J + (1-lam0)/m) mu' - mu/m)``. The viscous (off-state) torque
``c omega = c (1-lam) v / R`` falls as the slip grows, so it adds ``-c/J`` to the pole
(stabilising, speed independent); the resistances add ``F_ext/(m v0)`` (they are included,
not excluded: ``F_ext`` depends on ``v`` only, which is frozen).

In series: the brake gain ``k = dT_b/di`` at the operating current and the actuator lag
``1/(tau s + 1)``, with the ``tau`` the nonlinear plant itself has
(:func:`mrabs_ctrl.coil_drive.actuator_rate`): ``L/R_c`` for a current-commanded coil,
``L/(R_c + K)`` for a voltage-driven coil with inner current-loop gain ``K`` (unsaturated),
the pressure lag for the hydraulic brake. An optional input delay is a Padé approximation
(:func:`control.pade`). The linear model is in deviation variables about the operating point.

The quarter car uses the analytic Jacobian; the motorcycle (and ``method="numerical"``) uses
:func:`control.linearize` on :func:`frozen_speed_plant`, which includes the load-transfer
coupling. Its single-wheel channel holds the *other* wheel's slip at its own operating point
(``other_slip``, by default the same slip as the chosen wheel: ABS regulates both wheels to
similar targets, and it gives the deceleration, load transfer and rear-lift state of a real
ABS stop); :func:`linearize_mimo` gives both wheels.
"""

from __future__ import annotations

from ..errors import InfeasibleOperatingPointError, OperatingPointError
from .build import linearize, linearize_mimo
from .frozen import FD_STEP as FD_STEP
from .frozen import frozen_speed_plant
from .model import LinearSlipModel, MimoSlipModel, OperatingPoint
from .operating_point import feasible_slips
from .pole import slip_dynamics_coefficients, slip_pole
from .wheel_plant import WheelPlant, wheel_plant

__all__ = [
    "InfeasibleOperatingPointError",
    "LinearSlipModel",
    "MimoSlipModel",
    "OperatingPoint",
    "OperatingPointError",
    "WheelPlant",
    "feasible_slips",
    "frozen_speed_plant",
    "linearize",
    "linearize_mimo",
    "slip_dynamics_coefficients",
    "slip_pole",
    "wheel_plant",
]
