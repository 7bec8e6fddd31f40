"""Bang-bang slip controller (MATLAB's ABS example): full demand below the reference, else release.

The relay switches on the measured slip, optionally led by its rate over the actuator's time
(``lambda + t_lead d lambda/dt``), so that a slow actuator is switched before the slip it
would otherwise overshoot. It needs the slip, i.e. the body speed, which a production ABS
does not measure.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ...design.params import Design
from ...errors import InputError
from ..actuator import actuator_time
from ..protocol import (
    KERNEL_SIGNATURE,
    M_ACTIVE,
    M_DEMAND,
    M_DT,
    M_FIRST,
    M_SLIP,
    M_SLIP_REF,
    Controller,
)

__all__ = ["LEAD", "RATE_FILTER", "bang_bang_controller"]

LEAD = 1.0
"""Default lead time of the switching slip [tau_a]: one actuator time constant. A relay
driving a first-order lag ``tau_a`` keeps switching on the slip the actuator will reach
``tau_a`` later, ``lambda + tau_a d lambda/dt`` (first-order prediction through the lag);
the plain relay (``lead = 0``) switches only when the slip has already passed the reference
and the lagging torque carries it on, past the friction peak on a slow coil."""
RATE_FILTER = 0.1
"""Time constant of the first-order filter on the slip rate [tau_a]: the classical
derivative filter ``T_d / N`` with ``N = 10`` (K. J. Astrom, T. Hagglund, *Advanced PID
Control*, ISA 2006, sec. 3.3), so the lead-lag ``(1 + tau_a s)/(1 + 0.1 tau_a s)`` keeps its
phase lead around the actuator corner ``1/tau_a``. Checked on a tuning set disjoint from
the validation matrix (quarter car concrete_dry, cobblestone_dry, cobblestone_wet,
magic_formula_dry at 100 km/h, asphalt_dry 80, asphalt_wet 60, snow 80; motorcycle
concrete_dry, cobblestone_dry 100, asphalt_wet 60, snow 80, cobblestone_wet 80): no lock on
the MR coil (the plain relay locks 4 of the 5 motorcycle stops). A controller built on the
MR design and run on the hydraulic brake (``compare_brakes``) keeps the coil's lead, which
over-leads the 30 ms actuator: it releases early and stops longer (quarter car
concrete_dry 100 km/h: 50.9 m, plain relay 41.9 m, no ABS 55.5 m); a larger filter (0.3:
46.4 m) gives back the motorcycle lock on wet cobblestone at 1.0."""

_BB_HYST = 0  # gains: total hysteresis band width [-]
_BB_LOW = 1  # gains: release level as a fraction of the demand [-]
_BB_LEAD = 2  # gains: lead time of the switching slip [s]
_BB_TF = 3  # gains: slip-rate filter time constant [s]
_BB_NG = 4
_BB_ON = 0  # state: 1.0 while applying, 0.0 while releasing
_BB_PREV = 1  # state: slip at the previous sample [-] (NaN: none yet)
_BB_RATE = 2  # state: filtered slip rate [1/s]
_BB_NS = 3


@nb.cfunc(KERNEL_SIGNATURE, cache=True)
def _bang_bang_kernel(g, s, m):
    dem = m[M_DEMAND]
    lam = m[M_SLIP]
    if m[M_ACTIVE] < 0.5:
        s[_BB_ON] = 1.0
        s[_BB_PREV] = lam
        s[_BB_RATE] = 0.0
        return dem
    if m[M_FIRST] > 0.5:
        s[_BB_ON] = 1.0
        s[_BB_PREV] = lam
        s[_BB_RATE] = 0.0
    dt = m[M_DT]
    if dt > 0.0 and s[_BB_PREV] == s[_BB_PREV]:  # not NaN: a previous sample exists
        raw = (lam - s[_BB_PREV]) / dt
        s[_BB_RATE] += (raw - s[_BB_RATE]) * dt / (g[_BB_TF] + dt)
    s[_BB_PREV] = lam
    # > 0: the slip predicted one lead ahead is below the reference -> apply
    e = m[M_SLIP_REF] - (lam + g[_BB_LEAD] * s[_BB_RATE])
    half = 0.5 * g[_BB_HYST]
    if e > half:
        s[_BB_ON] = 1.0
    elif e < -half:
        s[_BB_ON] = 0.0
    if s[_BB_ON] > 0.5:
        return dem
    return g[_BB_LOW] * dem


def bang_bang_controller(
    design: Design,
    *,
    road: object = None,
    hysteresis: float = 0.0,
    release_level: float = 0.0,
    lead: float = LEAD,
    rate_filter: float = RATE_FILTER,
) -> Controller:
    """Bang-bang slip controller (MATLAB ABS example style), with an actuator-lag lead.

    Per wheel and control sample, with the switching slip ``lambda_s = lambda + t_lead
    d lambda/dt``, error ``e = slip_ref - lambda_s`` and band width ``h = hysteresis``::

        e >  h/2  ->  apply:   command = driver demand          (M_DEMAND)
        e < -h/2  ->  release: command = release_level * demand (0 by default)
        otherwise ->  keep the previous decision (relay with hysteresis)

    ``t_lead = lead * tau_a``, ``tau_a`` the actuator's small-signal lag read from the
    design (:func:`~mrabs_ctrl.controllers.actuator.actuator_time`: the coil on its driver,
    or the hydraulic lag plus delay); ``d lambda/dt`` is the backward difference of the
    measured slip through a first-order filter of time constant ``rate_filter * tau_a``.
    With ``lead = 0`` (or ``tau_a -> 0``, a fast actuator) and ``h = 0`` it is the MATLAB
    example's ``sign(slip_ref - slip)`` relay. The lead is an extension of that example: the
    torque follows the command ``tau_a`` late, so a relay on the present slip keeps applying
    for about ``tau_a`` after the slip has passed its reference and, on a slow coil, carries
    the wheel past the friction peak into lock. Switching on the slip predicted ``tau_a``
    ahead (a lead ``1 + tau_a s`` cancelling the lag ``1/(1 + tau_a s)``, the classical
    compensation of a relay loop) switches while the torque can still follow.

    The relay starts (and restarts when ABS engages, ``M_FIRST``) in the apply state with
    the slip rate reset to zero. The limit cycle it produces through the actuator lag
    (amplitude, frequency) is what a describing-function analysis of a relay with
    hysteresis predicts.

    Parameters
    ----------
    design : Design
        Sets the number of wheels and the actuator time ``tau_a`` of each.
    road : object
        Ignored (registry signature): the slip reference comes from the simulator.
    hysteresis : float
        Total width of the hysteresis band around the reference, ``>= 0`` [-] (slip).
    release_level : float
        Command while releasing as a fraction of the driver's demand, in ``[0, 1)`` [-].
    lead : float
        Lead time of the switching slip, ``>= 0`` [tau_a] (:data:`LEAD`; 0: the plain
        relay on the measured slip).
    rate_filter : float
        Time constant of the slip-rate filter, ``>= 0`` [tau_a] (:data:`RATE_FILTER`).

    Returns
    -------
    Controller
        Name ``"bang_bang"``; gains ``(n_wheels, 4)`` = ``[hysteresis, release_level,
        t_lead [s], filter [s]]``, ``info["actuator_time"]`` the ``tau_a`` per wheel [s];
        state ``(n_wheels, 3)`` = ``[applying, previous slip, filtered slip rate]``.

    Raises
    ------
    ValueError
        ``hysteresis`` negative or not below 1, ``release_level`` outside ``[0, 1)``,
        ``lead`` or ``rate_filter`` negative or not finite.
    """
    h = float(hysteresis)
    if not (math.isfinite(h) and 0.0 <= h < 1.0):
        raise InputError(
            f"bang_bang: hysteresis = {hysteresis!r} must be a slip band width in [0, 1)"
        )
    low = float(release_level)
    if not (math.isfinite(low) and 0.0 <= low < 1.0):
        raise InputError(
            f"bang_bang: release_level = {release_level!r} must be a fraction of the "
            "demand in [0, 1)"
        )
    for key, val in (("lead", lead), ("rate_filter", rate_filter)):
        x = float(val)
        if not (math.isfinite(x) and x >= 0.0):
            raise InputError(
                f"bang_bang: {key} = {val!r} must be a finite number >= 0 [actuator times]"
            )
    n = design.vehicle.n_wheels
    taus = tuple(float(actuator_time(design, w)) for w in range(n))
    gains = np.zeros((n, _BB_NG))
    gains[:, _BB_HYST] = h
    gains[:, _BB_LOW] = low
    gains[:, _BB_LEAD] = [float(lead) * t for t in taus]
    gains[:, _BB_TF] = [float(rate_filter) * t for t in taus]
    state = np.zeros((n, _BB_NS))
    state[:, _BB_ON] = 1.0
    state[:, _BB_PREV] = np.nan
    return Controller(
        "bang_bang",
        gains,
        state,
        _bang_bang_kernel,
        {
            "hysteresis": h,
            "release_level": low,
            "lead": float(lead),
            "rate_filter": float(rate_filter),
            "actuator_time": taus,
        },
    )
