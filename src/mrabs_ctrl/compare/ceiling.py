"""The actuator ceiling: the braking efficiency no controller can pass with a given brake.

The ideal stop (:func:`mrabs_ctrl.metrics.ideal_stop`, docs/model.md#metrics) assumes the
tyre force sits at the friction peak from ``t = 0``. A real brake first has to build the
torque: the driver's demand ramps in ``ramp_time`` and ABS can only reduce it, and the coil
follows its command with its own dynamics. :func:`actuator_ceiling` bounds the efficiency
*any* controller reaches with the design's actual actuator by a point-mass stop in which
each wheel's braking force is::

    F_w(t) = min(mu*(road, v) N_w(Y),  T_w(t) / r_w)

with ``N_w(Y)`` the quasi-static loads of :mod:`mrabs_ctrl.vehicle` (the motorcycle's load
transfer from the ground force ``Y = sum F_w + F_res``), the vehicle's resistances and rear-lift
cap as in the ideal, and ``T_w(t)`` the torque envelope (:func:`torque_envelope`): the field
torque of the coil driven by the fastest command the driver allows, ``u(t) = demand i_max
min(t / ramp_time, 1)`` (the amplifier at full supply while its current loop saturates; at
its current limit the field of a solid-steel core then builds through the eddy secondary alone,
whatever the supply), through the compiled core's own coil kernel and torque tables, plus the
viscous torque at the initial wheel speed.

Why it is an upper bound (assumptions)
--------------------------------------
- Every admissible command is ``<= u(t)`` (the simulator caps it by the ramped demand) and the
  coil is a scalar system whose rate rises with its command, so its flux linkage and the
  (monotone) field torque stay below the envelope's (comparison principle).
- Wheel inertia is neglected, in the direction of the bound: ``J domega/dt = r F_x - T_b`` gives
  ``int_0^t r F_x = int_0^t T_b - J (omega_0 - omega(t)) <= int_0^t T_b`` since a braked wheel
  never spins faster than it started, so the tyre's impulse is at most the brake's; with
  ``F_x <= mu* N`` and a non-decreasing envelope the largest impulse is that of the pointwise
  ``min`` above (``T_b`` includes the viscous ``c omega <= c omega_0``).
- The resistances are evaluated at the ceiling's own speed, as in the ideal stop (a
  second-order difference, the aero drag between two close speeds). The motorcycle's friction
  limits move with the load transfer; the ceiling takes the loads of its own ground force
  (exact once both wheels are at the peak, where the sum is ``mu* m g``).
- Nothing of a controller's policy enters: no slip reference below the peak, no release, no
  hand-back to the driver at low speed. The ceiling says nothing about locking.

With an instant demand and a fast coil whose torque at ``i_max`` exceeds the lock torque the
envelope caps nothing and the ceiling is the ideal stop itself (efficiency 1).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..brake import BP_CVISC, actuator_state, field_torque_kernel, pack_brake
from ..coil_drive import actuator_rate
from ..design.check import check_design
from ..design.params import CoilOverride, Design
from ..errors import InputError
from ..metrics import IdealStop, ideal_stop
from ..scenario import make_scenario
from ..tyre import BURCKHARDT, Road, get_road
from ..vehicle.core import (
    VP_A,
    VP_B,
    VP_COS,
    VP_G,
    VP_H,
    VP_KIND,
    VP_L,
    VP_M,
    VP_SIN,
    resistance_force,
)
from ..vehicle.plant import pack_plant

__all__ = [
    "ActuatorCeiling",
    "TorqueEnvelope",
    "actuator_ceiling",
    "ceiling_stop",
    "fast_actuator",
    "torque_envelope",
]

FAST_INDUCTANCE = 2e-4
"""Pinned inductance of :func:`fast_actuator`'s coils [H]: ``tau_e < 1 ms`` on the shipped
coils (``R_c`` 0.4-0.8 Ohm)."""


def fast_actuator(design: Design, inductance: float = FAST_INDUCTANCE) -> Design:
    """The design with every MR coil replaced by a fast actuator of the same torque limit.

    The oracle of the closed-loop validation: the ``ideal_current`` driver (a first-order
    current lag), the inductance pinned to ``inductance`` [H] by ``[mr.override]`` and no
    eddy secondary; the field, torque tables and ``i_max`` are the design's own. A
    controller that misses a bar on the design but meets it here is limited by the coil's
    speed, not by its torque.
    """
    brakes = []
    for wb in design.brakes:
        mr = dataclasses.replace(
            wb.mr,
            driver=dataclasses.replace(wb.mr.driver, kind="ideal_current"),
            magnetic=dataclasses.replace(wb.mr.magnetic, eddy="none"),
            override=CoilOverride(inductance=inductance, alpha=None),
        )
        brakes.append(dataclasses.replace(wb, mr=mr))
    return check_design(dataclasses.replace(design, brakes=tuple(brakes)))


COIL_STEP = 1e-4
"""RK4 step of the envelope's coil transient [s]: the simulator's default plant step, which
integrates the same coil kernel (and the scenario keeps it at most the fastest actuator lag)."""
STOP_STEP = 1e-3
"""RK4 step of the point-mass stop [s]."""
SETTLED = 1e-3
"""The envelope ends once the torque is within this fraction of its steady value [-]."""
_MAX_ENVELOPE = 5.0  # longest coil transient followed [s]; the steady torque holds beyond


@dataclass(frozen=True)
class TorqueEnvelope:
    """The largest brake torque each wheel can have at time ``t``.

    Attributes
    ----------
    step : float
        Time step of the samples [s]: sample ``k`` is at ``t = k step``.
    torque : ndarray, shape (n, n_wheels)
        Brake torque bound [N m], non-decreasing in time, linear between samples; the last
        row holds beyond the last sample.
    """

    step: float
    torque: np.ndarray

    @property
    def t(self) -> np.ndarray:
        """Sample times [s], shape (n,)."""
        return np.arange(self.torque.shape[0]) * self.step

    def __call__(self, time: float) -> np.ndarray:
        """Torque bound of every wheel at ``time`` [s], shape (n_wheels,)."""
        u = max(time, 0.0) / self.step
        n = self.torque.shape[0]
        if u >= n - 1:
            return self.torque[-1]
        k = int(u)
        return self.torque[k] + (u - k) * (self.torque[k + 1] - self.torque[k])

    def time_to(self, torque: np.ndarray) -> np.ndarray:
        """First time each wheel's envelope reaches ``torque`` [N m] (inf: never), shape
        (n_wheels,)."""
        out = np.full(self.torque.shape[1], math.inf)
        for w, col in enumerate(self.torque.T):
            k = np.nonzero(col >= torque[w])[0]
            if k.size:
                out[w] = self.t[k[0]]
        return out


@dataclass(frozen=True)
class ActuatorCeiling:
    """The actuator-limited stop of :func:`ceiling_stop`.

    Attributes
    ----------
    efficiency : float
        ``ideal_distance / distance`` [-], comparable with the metrics' ``efficiency``.
    distance, time : float
        Distance [m] and time [s] from the initial speed to ``v_stop``.
    ideal_distance : float
        The metrics' ideal stop over the same speeds [m].
    torque_limited_time : float
        How long at least one wheel's force was capped by its torque envelope [s].
    envelope : TorqueEnvelope
        The torque bound used.
    """

    efficiency: float
    distance: float
    time: float
    ideal_distance: float
    torque_limited_time: float
    envelope: TorqueEnvelope


def _coil_envelope(row: np.ndarray, visc: float, i_dem: float, ramp_time: float) -> np.ndarray:
    """Field torque [N m] of one coil from rest under ``u(t) = i_dem min(t / ramp_time, 1)``
    (RK4 on the compiled :func:`actuator_rate`, step :data:`COIL_STEP`), plus ``visc``.

    It ends once the ramp is over and the torque is within :data:`SETTLED` of the steady
    torque at ``i_dem``, and its last sample is that steady torque: under a constant command
    the coil approaches its equilibrium from below (a scalar system cannot overtake it).
    """
    bp = row[None, :]
    top = field_torque_kernel(bp, 0, actuator_state(bp, 0, i_dem))
    h = COIL_STEP

    def u(t: float) -> float:
        return i_dem if ramp_time <= 0.0 else i_dem * min(t / ramp_time, 1.0)

    a = actuator_state(bp, 0, 0.0)
    tq = [field_torque_kernel(bp, 0, a)]
    t = 0.0
    while t < _MAX_ENVELOPE:
        u0, um, u1 = u(t), u(t + 0.5 * h), u(t + h)
        k1 = actuator_rate(bp, 0, a, u0)
        k2 = actuator_rate(bp, 0, a + 0.5 * h * k1, um)
        k3 = actuator_rate(bp, 0, a + 0.5 * h * k2, um)
        k4 = actuator_rate(bp, 0, a + h * k3, u1)
        a += h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
        t += h
        tq.append(field_torque_kernel(bp, 0, a))
        if t >= ramp_time and tq[-1] >= top * (1.0 - SETTLED):
            break
    out = np.maximum.accumulate(np.asarray(tq))
    out[-1] = max(out[-1], top)  # the steady torque holds beyond the transient
    return out + visc


def torque_envelope(
    design: Design, *, speed: float, ramp_time: float = 0.2, demand: float = 1.0
) -> TorqueEnvelope:
    """Brake-torque bound of every wheel from the fastest command the driver allows.

    Each MR coil (the design's own driver, supply and eddy secondary) is driven from rest by
    ``u(t) = demand i_max min(t / ramp_time, 1)``; the field torque is read through the
    packed tables the simulator uses, made non-decreasing (a running maximum) and raised by
    the viscous torque at the initial wheel speed ``c speed / r``.

    Parameters
    ----------
    design : Design
        Validated design (its MR brakes are used).
    speed : float
        Initial speed [m/s].
    ramp_time : float
        Driver demand ramp [s] (0: a step).
    demand : float
        Driver's final demand as a fraction of ``i_max`` [-].
    """
    if not (ramp_time >= 0.0 and math.isfinite(ramp_time)):
        raise InputError(f"ramp_time = {ramp_time} s: give a finite value >= 0")
    if not 0.0 < demand <= 1.0:
        raise InputError(f"demand = {demand}: give a fraction of i_max in (0, 1]")
    cols = []
    for wb, wheel in zip(design.brakes, design.vehicle.wheels, strict=True):
        row = pack_brake(wb, "mr")
        visc = row[BP_CVISC] * speed / wheel.radius  # c omega <= c omega_0
        cols.append(_coil_envelope(row, visc, demand * wb.mr.driver.i_max, ramp_time))
    n = max(c.size for c in cols)
    torque = np.column_stack([np.concatenate((c, np.full(n - c.size, c[-1]))) for c in cols])
    return TorqueEnvelope(COIL_STEP, torque)


def _load_balance(vp: np.ndarray, mu: float, cap: np.ndarray, f_res: float) -> tuple[float, bool]:
    """Ground force ``Y`` [N] solving ``Y = sum_w min(mu N_w(Y), cap_w) + F_res``, and whether
    a torque cap binds.

    Quarter car: ``N = m g cos``. Motorcycle: ``N_f = m g cos b/L + Y h/L``, ``N_r = m g cos
    a/L - Y h/L`` (``N_r < 0``: lifted, the front carries the weight), the plant's balance.
    The residual falls strictly with ``Y`` (slope ``<= mu h/L - 1 < 0``) and is piecewise
    linear, so the root is the candidate of one of its pieces with the smallest residual.
    """
    m, gc = vp[VP_M], vp[VP_G] * vp[VP_COS]
    if vp[VP_KIND] != 1.0:
        fric = mu * m * gc
        return min(fric, cap[0]) + f_res, bool(cap[0] < fric)
    k = vp[VP_H] / vp[VP_L]
    sf, sr = m * gc * vp[VP_B] / vp[VP_L], m * gc * vp[VP_A] / vp[VP_L]

    def pieces(y: float) -> tuple[float, float, float, float]:
        nf, nr = sf + k * y, sr - k * y
        if nr < 0.0:
            nf, nr = m * gc, 0.0
        return min(mu * nf, cap[0]), min(mu * nr, cap[1]), mu * nf, mu * nr

    cf, cr = cap[0], cap[1]
    candidates = (
        mu * m * gc + f_res,  # both at the friction peak
        cf + cr + f_res,  # both torque-limited
        (mu * sf + cr + f_res) / (1.0 - mu * k),  # front at friction, rear torque-limited
        (cf + mu * sr + f_res) / (1.0 + mu * k),  # front torque-limited, rear at friction
        min(mu * m * gc, cf) + f_res,  # rear lifted
    )
    best, best_r = 0.0, math.inf
    for y in candidates:
        ff, fr, _, _ = pieces(y)
        r = abs(ff + fr + f_res - y)
        if r < best_r:
            best, best_r = y, r
    _, _, pf, pr = pieces(best)
    return best, bool(cf < pf or (pr > 0.0 and cr < pr))


def ceiling_stop(
    design: Design,
    road: str | Road,
    speed: float,
    envelope: TorqueEnvelope,
    *,
    v_stop: float = 0.1,
    resistances: bool = True,
) -> ActuatorCeiling:
    """Point-mass stop with each wheel's force ``min(mu* N_w, T_w(t) / r_w)`` (module
    docstring) from ``speed`` to ``v_stop``.

    RK4 in time (step :data:`STOP_STEP`) while an envelope can still bind, i.e. until every
    wheel's torque bound exceeds ``r_w mu*`` times the largest load that wheel can carry
    (the motorcycle's front the whole weight, its rear its static load); from there on the
    stop is the ideal's, :func:`mrabs_ctrl.metrics.ideal_stop` from the speed reached.

    Parameters
    ----------
    design : Design
        Validated design.
    road : str or Road
        One road for the whole stop.
    speed, v_stop : float
        Initial and final speed [m/s].
    envelope : TorqueEnvelope
        Torque bound of each wheel (:func:`torque_envelope`).
    resistances : bool
        ``False``: no rolling resistance, aero drag or grade (as the scenario's flag).
    """
    rd = get_road(road, source="actuator_ceiling")
    plant = pack_plant(design, rd, resistances=resistances)

    def ideal_from(v: float) -> IdealStop:
        scen = make_scenario(design, road=rd, speed=v, v_stop=v_stop, resistances=resistances)
        return ideal_stop(plant, scen, design)

    vp = plant.vp
    m = vp[VP_M]
    gs = vp[VP_G] * vp[VP_SIN]
    if vp[VP_KIND] == 1.0 and vp[VP_H] > 0.0:  # rear lift, as metrics.ideal_stop
        lift = vp[VP_G] * (vp[VP_COS] * vp[VP_A] / vp[VP_H] + vp[VP_SIN])
        biggest = m * vp[VP_G] * vp[VP_COS] * np.array([1.0, vp[VP_A] / vp[VP_L]])
    else:
        lift = math.inf
        biggest = np.array([m * vp[VP_G] * vp[VP_COS]])
    radii = np.array([w.radius for w in design.vehicle.wheels])
    mu0 = rd.peak_mu  # mu*(v) = mu0 exp(-c4 v) <= mu0
    decay = rd.params[3] if rd.model == BURCKHARDT else 0.0
    caps = envelope.torque / radii
    free = np.nonzero(np.all(caps > mu0 * biggest, axis=1))[0]
    t_free = float(envelope.t[free[0]]) if free.size else math.inf

    def decel(t: float, v: float) -> tuple[float, bool]:
        y, lim = _load_balance(vp, mu0 * math.exp(-decay * v), envelope(t) / radii,
                               resistance_force(vp, v))  # fmt: skip
        return min(y / m + gs, lift), lim

    h = STOP_STEP
    t, v, s, t_lim = 0.0, float(speed), 0.0, 0.0
    while v > v_stop:
        if t >= t_free:
            tail = ideal_from(v)
            s += tail.distance
            t += tail.time
            break
        k1, lim = decel(t, v)
        k2 = decel(t + 0.5 * h, v - 0.5 * h * k1)[0]
        k3 = decel(t + 0.5 * h, v - 0.5 * h * k2)[0]
        k4 = decel(t + h, v - h * k3)[0]
        dv = -h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
        ds = h * (v - h * (k1 + k2 + k3) / 6.0)  # RK4 for ds/dt = v
        if v + dv <= v_stop:  # last step: linear in speed to v_stop
            f = (v - v_stop) / (-dv)
            s += f * ds
            t += f * h
            break
        t_lim += h if lim else 0.0
        v += dv
        s += ds
        t += h
    ideal = ideal_from(float(speed)).distance
    return ActuatorCeiling(ideal / s, s, t, ideal, t_lim, envelope)


def actuator_ceiling(
    design: Design,
    road: str | Road,
    speed: float,
    *,
    ramp_time: float = 0.2,
    demand: float = 1.0,
    v_stop: float = 0.1,
    resistances: bool = True,
) -> ActuatorCeiling:
    """Upper bound on the braking efficiency any controller reaches with the design's MR
    actuator (module docstring): :func:`ceiling_stop` on the :func:`torque_envelope` of the
    driver's ramped demand.

    Parameters
    ----------
    design : Design
        Validated design.
    road : str or Road
        Road of the stop.
    speed : float
        Initial speed [m/s].
    ramp_time, demand, v_stop, resistances
        As the scenario's (:func:`mrabs_ctrl.scenario.make_scenario`).

    Returns
    -------
    ActuatorCeiling
        Its ``efficiency`` compares with the metrics' ``efficiency`` of a simulated stop.

    References
    ----------
    .. [1] S. M. Savaresi, M. Tanelli, *Active Braking Control Systems Design for Vehicles*,
       Springer 2010, ch. 2 (the single-corner model and the braking-distance ideal).
    """
    env = torque_envelope(design, speed=speed, ramp_time=ramp_time, demand=demand)
    return ceiling_stop(design, road, speed, env, v_stop=v_stop, resistances=resistances)
