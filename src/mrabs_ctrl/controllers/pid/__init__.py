"""PID wheel-slip controller designed on the linear slip model.

Loop
----
Per wheel the controller computes a field-torque command from the slip error and turns it
into a coil-current command through the inverse static torque map
(:mod:`mrabs_ctrl.controllers.torque_map`)::

    e      = slip_ref - slip                        (e > 0: too little slip -> brake harder)
    T_cmd  = sigma(v) * (Kp e + Ki int e dt + Kd D[e])
    i_cmd  = T_H^{-1}(sat(T_cmd, 0, T_H(min(demand, I_max))))

with the derivative filtered, ``D(s) = s / (T_f s + 1)``, and the gain schedule
``sigma(v) = clip(v, v_lo, v_hi) / v_design`` on the body-speed signal ``M_V``: the slip
dynamics ``dlam/dt = a lam + b T_b`` have ``b = R / (J v)``
(``docs/model.md#linearised-wheel-slip-dynamics``), so scaling the gains with ``v`` keeps the
loop gain above the slip pole, and so the crossover, independent of speed. Working in torque
cancels the map's slope ``dT_H/di``, which varies with the operating current (road, wheel
load); small signal, ``d i_cmd = dT_cmd / (dT_H/di)``.

Discrete implementation at the sample time ``dt = M_DT`` (backward Euler)::

    Df[k] = (T_f Df[k-1] + e[k] - e[k-1]) / (T_f + dt)
    I[k]  = I[k-1] + sigma Ki e[k] dt
    T[k]  = sigma Kp e[k] + I[k] + sigma Kd Df[k],     T_sat[k] = sat(T[k], 0, T_H(demand))

Anti-windup (``T_t = 0``, the default): clamping — the integrator does not move on a sample
whose command is clipped in the direction the error pushes (conditional integration), so
it never winds up against ``[0, demand]`` and a derivative kick that saturates the output is
not stored in it; the integrator itself is kept in ``[0, T_H(demand)]``. ``T_t > 0`` selects
back-calculation instead, ``I[k] += min(dt / T_t, 1) (T_sat[k] - T[k])``.

When ABS activates (``M_FIRST``) the controller arms; the driver's demand passes through until
the slip first reaches ``engage x slip_ref``
(:data:`~mrabs_ctrl.controllers.defaults.DEFAULT_ENGAGE`, 0.8; 0: at once), and on that sample
the integrator is set so that the output is the measured coil current (``M_CURRENT``) with the
derivative state zero: bumpless engagement.

Modules, each importing only those above it: :mod:`~.kernel` (gains and state layout, the
compiled law) <- :mod:`~.record` (:class:`PIDDesign`, its design-file schema and its
controller) <- :mod:`~.design` (:func:`design_pid` on the linear slip model: a target
crossover with PM >= 45 deg and GM >= 6 dB, checked over a speed x slip grid).
"""

from __future__ import annotations

from ..defaults import (
    DEFAULT_ENGAGE,
    DEFAULT_SPEED,
    SAMPLE_TIME,
    SCHEDULE_SPEED_RANGE,
)
from .design import (
    DEFAULT_PHASE_MARGIN,
    DERIVATIVE_FILTER,
    GRID_FRACTIONS,
    GRID_SPEEDS,
    INTEGRAL_RATIO,
    SEARCH_STEP,
    SEARCH_TOLERANCE,
    design_pid,
    pid_controller,
    search_crossover,
)
from .kernel import pid_kernel
from .record import PIDDesign, pid_from_design, pid_tf

__all__ = [
    "DEFAULT_ENGAGE",
    "DEFAULT_PHASE_MARGIN",
    "DEFAULT_SPEED",
    "DERIVATIVE_FILTER",
    "GRID_FRACTIONS",
    "GRID_SPEEDS",
    "INTEGRAL_RATIO",
    "SAMPLE_TIME",
    "SCHEDULE_SPEED_RANGE",
    "SEARCH_STEP",
    "SEARCH_TOLERANCE",
    "PIDDesign",
    "design_pid",
    "pid_controller",
    "pid_from_design",
    "pid_kernel",
    "pid_tf",
    "search_crossover",
]
