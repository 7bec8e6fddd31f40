"""Sliding-mode wheel-slip controller with an integral sliding surface.

Model
-----
Single-corner slip dynamics with the brake torque ``T`` and the body deceleration
``d`` (``dv/dt = -d``)::

    dlam/dt = (R / (J v)) (T - T_tyre(lam)),     T_tyre(lam) = R Fz mu(lam) + (J/R)(1 - lam) d

Nominal model: the design road's ``mu_hat``, the wheel load ``Fz_hat`` of the design point
(motorcycle: with its load transfer, :func:`mrabs_ctrl.linear.linearize`), ``d_hat = g mu_hat``
(all wheels at the same slip) and the measured speed ``v`` (``M_V``).

Surface and law
---------------
With ``e = lam_ref - lam`` (``e > 0``: too little slip) and ``c = J v / R`` [N m s], the
sliding variable is ``sigma = c e`` [N m s] (the slip error in torque units, so that the
gains and the layer are speed independent in torque) and the law is the equivalent control
of the nominal model at the reference slip, an integral compensation, switching and a
slip-rate term::

    T_cmd = T_hat_tyre(lam_ref) + c lam_i e + w_b I + K sat(sigma / Phi) + k_d c de/dt,
    dI/dt = c lam_i e,       i* = T_H^{-1}(T_cmd)                            [N m]

(``I`` [N m s], ``k_d`` [-], ``de/dt`` [1/s] the filtered rate of the measured slip,
``-dlam/dt``). Inside the layer (``|sigma| < Phi = K / w_b``) this is the integral
sliding surface ``S = c e + I`` with ``T_cmd = T_hat_tyre + c lam_i e + w_b S + k_d c de/dt``;
the integral is kept out of the saturation so that it can take up a torque error larger
than ``K`` (a mu-jump outside the uncertainty box below), which a saturated ``S`` could not.
The slip-rate term acts inside and outside the layer: it backs the torque off while the
slip is still rising towards the reference (and adds torque while it falls), before the
error itself changes sign -- with the actuator's lag (below) the torque the law asks for
arrives late, and without it the slip overshoots after each release of the coil.

The equivalent control is evaluated at ``lam_ref``, not at the measured slip: a model
feedback ``R Fz_hat mu_hat'(lam)`` on the measured slip would cancel the tyre's own stiffness
with the *nominal* road's, and on another road (a mu-jump) leave an unstable slip pole of
``R^2 Fz |mu' - mu_hat'| / (J v)``, hundreds of 1/s at walking pace.

Switching gain and the reaching condition
-----------------------------------------
With ``|mu - mu_hat| <= delta mu_hat`` and ``|Fz - Fz_hat| <= delta Fz_hat`` (``delta`` =
``uncertainty``, default 0.3), ``|mu Fz - mu_hat Fz_hat| <= rho mu_hat Fz_hat``,
``rho = (1 + delta)^2 - 1`` (0.69 for 30 %), and likewise ``|d - d_hat| <= rho g mu_hat*``.
With ``dsigma/dt = T_tyre(lam) - T - (J/R) d e`` (``dv/dt = -d``) and ``c de/dt = T_tyre - T``
(the rate term read without filter or lag: ``T = T_cmd``), the law is implicit in ``T``;
solved, ``T = (T_0 + k_d T_tyre) / (1 + k_d)`` with ``T_0`` the law without its rate term,
so ``(1 + k_d) dsigma/dt = T_tyre - T_0 - (1 + k_d)(J/R) d e``: the rate term slows the
reaching by ``1 + k_d`` and leaves the ``(J/R) d e`` term whole. At the reference slip,
outside the boundary layer (``|sigma| >= Phi``, ``sat = sign``) and before the integral has
moved (``I = 0``)::

    (1 + k_d) sigma dsigma/dt
        = sigma (T_tyre - T_hat_tyre - (1 + k_d)(J/R) d e) - c^2 lam_i e^2 - K |sigma|
        <= |sigma| (rho mu_hat* (R Fz_hat + (J/R) g) + (1 + k_d)(1 + rho)(J/R) g mu_hat* |e|
                    - K)
        <= -(1 + k_d) eta |sigma|

so the reaching condition ``sigma dsigma/dt <= -eta |sigma|`` holds with ``|e| <= 1`` for ::

    K = rho mu_hat* R Fz_hat + (rho + (1 + k_d)(1 + rho)) (J/R) g mu_hat* + (1 + k_d) eta  [N m]

(``k_d = 0``: ``rho mu_hat* R Fz_hat + (1 + 2 rho)(J/R) g mu_hat* + eta``; ``mu_hat*`` the
nominal peak friction; ``eta`` [N m] default 50 N m). A torque error
``D`` beyond the box (a mu-jump) leaves ``|D - w_b I| > K - eta`` at first; ``I`` then moves
at ``w_b c lam_i |e|`` against it until the condition holds again (integral compensation of
the residual). Away from the reference the tyre adds ``R Fz mu'(lam) (lam - lam_ref)``,
which below the friction peak opposes the error: the tyre's own stability, left to the plant.
In slip units the gain ``K R / (J v)`` grows as ``1/v``, as the plant's gain does.

The actuator: relative degree two, the inner loop and the layer
---------------------------------------------------------------
The torque follows the command through the actuator's lag ``1 / (tau s + 1)``
(:func:`~mrabs_ctrl.controllers.actuator.actuator_time`: the MR coil on its driver with the
solid steel's eddy secondary, 0.1-0.2 s for the shipped coils, or the hydraulic lag plus
delay): from the command to ``sigma`` the relative degree is two, and an ideal sliding mode
would chatter at the lag's frequency; a layer slow against the raw lag (``w_b < 1/tau``,
5-10 rad/s) would leave the loop far slower than the wheel. The measured actuator state
(``M_CURRENT``, the coil's field-equivalent current) closes an inner loop
``i_cmd = i* + K_c (i* - i)`` that quickens the lag to ``tau_q = tau / (1 + K_c)``, with
``K_c`` derived from the slowest wheel's ``tau`` so that ``tau_q = 5 dt``
(:func:`~.design.current_gain_for`; ``K_c`` = 1 for an actuator already faster). The
boundary layer ``Phi = K / w_b`` is wide enough that the law inside it is linear. Inside
it, with the tyre's slope ``a`` (the open-loop slip pole's magnitude, ``R^2 Fz mu'(lam) /
(J v)`` plus the speed terms), ``c de/dt = -c a e - dT`` and ``tau_q dT/dt + dT = dT_cmd``,
``dT_cmd = c (k_d de/dt + (lam_i + w_b) e + w_b lam_i int e)``: the slip loop's poles are the
roots of ::

    tau_q s^3 + (1 + k_d + a tau_q) s^2 + (a + lam_i + w_b) s + w_b lam_i = 0.

Matching ``tau_q (s + p)^3`` (``a`` small against ``1/tau_q``): ``1 + k_d = 3 p tau_q``,
``lam_i + w_b = 3 p^2 tau_q``, ``w_b lam_i = p^3 tau_q``. Keeping the layer at half the
quickened corner, ``w_b = p = 1 / (2 tau_q)`` (100 rad/s at ``dt`` = 1 ms), gives
``lam_i = p / 2 = 1 / (4 tau_q)`` and ``k_d = 3/2 - 1 = 1/2``: the three poles together at
``-1 / (2 tau_q)``, no overshoot of the linear loop. The rate term is what the relative
degree two asks for: with the lag between command and torque, a surface in ``e`` alone
reacts to the slip only once the error has built up, one in ``e`` and ``de/dt`` before.
(Without it, ``k_d = 0``, the pair of the ``S`` loop had the damping ``1 / sqrt(2)`` at
best, with ``lam_i = w_b / 3``.) ``tau_q`` is the design's, from the coil's lag at
``i_max / 2``; at another operating current the lag differs (its incremental inductance)
and the poles move apart (tests/test_smc.py checks both). The rate ``de/dt`` is the backward
difference of the measured slip through a first-order filter of bandwidth ``w_f = 4 w_b``
(:data:`~.design.RATE_FILTER`): in the loop it is ``s / (s / w_f + 1)`` and the cubic
becomes the quartic ::

    (tau_q s^3 + (1 + a tau_q) s^2 + a s)(s / w_f + 1) + k_d s^2
        + (s / w_f + 1)((lam_i + w_b) s + w_b lam_i) = 0,

whose roots (``a = 0``) are ``(-0.63 +- 0.27j) w_b`` and ``(-2.37 +- 1.72j) w_b``: the filter
splits the triple pole (a triple root moves as the cube root of a perturbation) but keeps
the slow pair well damped. Inside the layer the law is a filtered PID on ``e``
(``K_P = c (lam_i + w_b)``, ``K_I = c w_b lam_i``, ``K_D = k_d c``) whose margins on the
linear slip model, with the current loop and the ZOH delay, are reported
(``SMCDesign.margins``); its slip-loop poles are those of ``1 + C(s) P_T(s)``
(tests/test_smc.py). The chatter of a simulated stop is ``SimResult.metrics["current_tv"]``,
the total variation of the command [A].

Discrete implementation (``dt = M_DT``): ``I`` integrates by backward Euler and freezes
(conditional integration: no windup) while the actuator is at a limit in the direction the
error pushes: the torque command clipped to ``[0, T_H(min(demand, I_max))]``, or the inner
loop's current command clipped to ``[0, min(demand, I_max)]`` (the coil moving as fast as its
supply allows; integrating the error of that wait only winds up). The controller engages, as
the PID does, when the slip first reaches ``engage x lam_ref`` (the driver brakes until then),
bumplessly: ``I`` is set so that the first command is the measured coil current, and the
rate filter starts at zero.

References
----------
.. [1] V. I. Utkin, J. Guldner, J. Shi, *Sliding Mode Control in Electro-Mechanical
   Systems*, 2nd ed., CRC Press 2009, ch. 3 (integral sliding mode).
.. [2] K. J. Astrom, B. Wittenmark, *Computer-Controlled Systems*, 3rd ed., Prentice Hall
   1997, ch. 7 (choice of the sampling interval).

Modules, each importing only those above it: :mod:`~.kernel` (gains and state layout, the
torque law :func:`smc_torque`, the compiled kernel) <- :mod:`~.record` (:class:`SMCDesign`,
its design-file schema, its gains rows, controller and in-layer loop) <- :mod:`~.design`
(:func:`switching_gain`, :func:`design_smc`).
"""

from __future__ import annotations

from ..defaults import DEFAULT_ENGAGE
from .design import (
    DEFAULT_CURRENT_GAIN,
    DEFAULT_ETA,
    DEFAULT_SLIP_RATE_GAIN,
    DEFAULT_UNCERTAINTY,
    QUICK_SAMPLES,
    RATE_FILTER,
    current_gain_for,
    design_smc,
    smc_controller,
    switching_gain,
)
from .kernel import G_BP, S_I, S_LAMLAST, S_RATE, S_STARTED, S_TLAST, smc_kernel, smc_torque
from .record import SMCDesign, smc_from_design

__all__ = [
    "DEFAULT_CURRENT_GAIN",
    "DEFAULT_ENGAGE",
    "DEFAULT_ETA",
    "DEFAULT_SLIP_RATE_GAIN",
    "DEFAULT_UNCERTAINTY",
    "G_BP",
    "QUICK_SAMPLES",
    "RATE_FILTER",
    "S_I",
    "S_LAMLAST",
    "S_RATE",
    "S_STARTED",
    "S_TLAST",
    "SMCDesign",
    "current_gain_for",
    "design_smc",
    "smc_controller",
    "smc_from_design",
    "smc_kernel",
    "smc_torque",
    "switching_gain",
]
