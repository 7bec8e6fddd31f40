"""Sensor kernels of the realistic sensing: a counter-based generator, the toothed-ring
encoder and the accelerometer (docs/model.md#sensing-and-timing).

Random numbers come from a counter-based generator (:func:`hash_normal`): the draw of edge
``k`` of wheel ``w`` depends only on ``(seed, w, k)``, so a run is reproducible whatever the
thread or the order of the calls. numba kernels, callable from Python; the per-edge and
once-per-stop ones (:func:`hash_normal`, :func:`encoder_init`, :func:`encoder_step`) are
compiled once as functions, not inlined into the loop (compile time).

References
----------
.. [1] G. Steele, D. Lea, C. Flood, *Fast splittable pseudorandom number generators*
   (SplitMix64), OOPSLA 2014.
.. [2] Robert Bosch GmbH, *Automotive Handbook*, chapter "Wheel-speed sensors".
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .sensing_layout import (
    _FAR_PAST,
    _STREAM_ACCEL,
    _TWO_PI,
    E_ANGLE,
    E_COUNT,
    E_NEXT,
    E_TIMES,
    ENC_RING,
    S_ABIAS,
    S_ANOISE,
    S_G,
    S_GRADE,
    S_JITTER,
    S_SEED,
    S_TEETH,
    S_WINDOW,
)

__all__ = [
    "accel_reading",
    "encoder_init",
    "encoder_period_speed",
    "encoder_speed",
    "encoder_step",
    "hash_normal",
]


# --- counter-based normal deviates ------------------------------------------------------------


@nb.njit(cache=True, inline="always")
def _mix(z):
    """SplitMix64 finaliser of a uint64 [3]."""
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@nb.njit(cache=True, inline="always")
def _uniform(seed, stream, index, half):
    """Uniform deviate in (0, 1] of ``(seed, stream, index, half)``."""
    z = np.uint64(seed) * np.uint64(0x9E3779B97F4A7C15)
    z = _mix(z ^ (np.uint64(stream) * np.uint64(0xD1B54A32D192ED03)))
    z = _mix(z ^ (np.uint64(2 * index + half) * np.uint64(0x9E3779B97F4A7C15)))
    return (float(z >> np.uint64(11)) + 1.0) * (1.0 / 9007199254740992.0)


@nb.njit(cache=True, error_model="numpy")
def hash_normal(seed, stream, index):
    """Standard normal deviate number ``index`` of ``stream`` under ``seed`` (Box-Muller on
    two SplitMix64 uniforms): a pure function of its arguments (all non-negative ints)."""
    u1 = _uniform(seed, stream, index, 0)
    u2 = _uniform(seed, stream, index, 1)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(_TWO_PI * u2)


# --- encoder --------------------------------------------------------------------------------------


@nb.njit(cache=True, inline="always", error_model="numpy")
def _edge_angle(sp, w, k):
    """Angle of edge ``k`` of wheel ``w`` [teeth]: ``k`` plus its jitter (within +-0.4)."""
    jit = sp[S_JITTER] * hash_normal(int(sp[S_SEED]), w, k)
    return k + min(max(jit, -0.4), 0.4)


@nb.njit(cache=True, error_model="numpy")
def encoder_init(enc, omega0, sp):
    """Start each wheel's encoder as if it had turned at ``omega0[w]`` [rad/s] for ever.

    The last edge is at ``t = 0``; the ring holds the ``ENC_RING - 1`` before it at the
    pitch period ``2 pi / (N_t omega0)`` (a wheel at rest: edges in the far past, speed 0).
    """
    for w in range(omega0.size):
        teeth = sp[S_TEETH + w]
        k_last = ENC_RING - 1
        enc[w, E_ANGLE] = k_last
        enc[w, E_COUNT] = k_last
        enc[w, E_NEXT] = _edge_angle(sp, w, k_last + 1)
        turning = omega0[w] > 0.0
        period = _TWO_PI / (teeth * omega0[w]) if turning else 1.0
        for j in range(ENC_RING):
            te = -j * period if turning else _FAR_PAST * (1.0 + j)
            enc[w, E_TIMES + (k_last - j) % ENC_RING] = te


@nb.njit(cache=True, error_model="numpy")
def encoder_step(enc, om0, x, t, dt, sp):
    """Advance each ring over the plant step that ended at ``t`` and time-stamp its edges.

    The ring angle grows by the trapezoidal integral of the wheel speed from ``om0[w]``
    (step start) to ``x[2 + w]`` (step end) [teeth]; an edge fires when the angle passes the
    edge's (jittered) angle, at the time interpolated linearly within the step.
    """
    for w in range(om0.size):
        teeth = sp[S_TEETH + w]
        a0 = enc[w, E_ANGLE]
        a1 = a0 + 0.5 * (om0[w] + x[2 + w]) * dt * teeth / _TWO_PI
        while a1 >= enc[w, E_NEXT]:
            te = t - dt + dt * (enc[w, E_NEXT] - a0) / (a1 - a0)
            k = int(enc[w, E_COUNT]) + 1
            enc[w, E_TIMES + k % ENC_RING] = te
            enc[w, E_COUNT] = k
            enc[w, E_NEXT] = _edge_angle(sp, w, k + 1)
        enc[w, E_ANGLE] = a1


@nb.njit(cache=True, inline="always", error_model="numpy")
def _edge_window(enc, w, sp):
    """The last edge of wheel ``w`` and the window behind it: its count ``k``, its time
    ``t_k`` [s] and ``m``, the most tooth periods inside the last ``S_WINDOW`` seconds (at
    least 2, at most ``ENC_RING - 1``)."""
    k = int(enc[w, E_COUNT])
    t_k = enc[w, E_TIMES + k % ENC_RING]
    m = 2
    while m < ENC_RING - 1 and t_k - enc[w, E_TIMES + (k - m - 1) % ENC_RING] <= sp[S_WINDOW]:
        m += 1
    return k, t_k, m


@nb.njit(cache=True, inline="always", error_model="numpy")
def encoder_speed(enc, w, t, sp):
    """Wheel speed of wheel ``w`` from its edge times at time ``t`` [rad/s].

    A least-squares quadratic through the last ``m + 1`` edges, ``phi(t_i) = i`` [teeth]
    (Merry, van de Molengraft, Steinbuch 2010: time-stamped encoder edges, a Taylor
    polynomial fitted over a window of edges and evaluated at the sample instant), with
    ``m`` the most tooth periods inside the last ``S_WINDOW`` seconds (at least 2, at most
    ``ENC_RING - 1``). The fitted slope is evaluated at ``t``, extrapolated past the last
    edge ``t_k`` by at most ``n_h`` mean periods ``h``: ``omega = (2 pi / N_t) phi'(t_k +
    min(t - t_k, n_h h))``, ``n_h = 2`` for a slowing wheel, 1 for one spinning up. A
    slowing wheel has turned less than one pitch since ``t_k``, so ``omega <= (2 pi / N_t)
    / (t - t_k)`` (an overdue edge lowers the reading), and ``omega >= 0``. Exact for a
    constant speed or deceleration without jitter.
    """
    pitch = _TWO_PI / sp[S_TEETH + w]
    k, t_k, m = _edge_window(enc, w, sp)
    h = (t_k - enc[w, E_TIMES + (k - m) % ENC_RING]) / m  # mean period [s]
    # normal equations of phi = c0 + c1 u + c2 u^2, u = (t_i - t_k) / h, phi_i = -i [teeth]
    s1 = s2 = s3 = s4 = 0.0
    y0 = y1 = y2 = 0.0
    for i in range(1, m + 1):
        u = (enc[w, E_TIMES + (k - i) % ENC_RING] - t_k) / h
        u2 = u * u
        s1 += u
        s2 += u2
        s3 += u2 * u
        s4 += u2 * u2
        y0 -= i
        y1 -= i * u
        y2 -= i * u2
    s0 = m + 1.0
    # Cramer's rule on [[s0, s1, s2], [s1, s2, s3], [s2, s3, s4]] c = y
    a11 = s2 * s4 - s3 * s3
    a12 = s1 * s4 - s2 * s3
    a13 = s1 * s3 - s2 * s2
    det = s0 * a11 - s1 * a12 + s2 * a13
    c1 = (s0 * (y1 * s4 - s3 * y2) - y0 * a12 + s2 * (s1 * y2 - y1 * s2)) / det
    c2 = (s0 * (s2 * y2 - y1 * s3) - s1 * (s1 * y2 - y1 * s2) + y0 * a13) / det
    since = t - t_k
    # extrapolate a slowing wheel up to two mean periods (the pitch bound below takes over),
    # a wheel spinning up by at most one (it stops at the vehicle's speed)
    om = (c1 + 2.0 * c2 * min(since / h, 2.0 if c2 < 0.0 else 1.0)) * pitch / h
    if since > 0.0:
        om = min(om, pitch / since)
    return max(om, 0.0)


@nb.njit(cache=True, inline="always", error_model="numpy")
def encoder_period_speed(enc, w, t, sp):
    """Mean speed of wheel ``w`` over the fit's window [rad/s]: ``m`` whole tooth periods
    over their duration (the ``m`` of :func:`encoder_speed`), at most one pitch over the
    time since the last edge. It never exceeds the fastest speed the wheel had in the
    window: the estimator's bound from the fastest wheel uses the lower of it and
    :func:`encoder_speed`, whose extrapolation can overshoot a wheel that stops spinning up.
    """
    pitch = _TWO_PI / sp[S_TEETH + w]
    k, t_k, m = _edge_window(enc, w, sp)
    om = m * pitch / (t_k - enc[w, E_TIMES + (k - m) % ENC_RING])
    since = t - t_k
    if since > 0.0:
        om = min(om, pitch / since)
    return om


# --- accelerometer ----------------------------------------------------------------------------


@nb.njit(cache=True, inline="always", error_model="numpy")
def accel_reading(decel, theta, sp, k):
    """Longitudinal accelerometer reading, deceleration positive [m/s^2].

    ``d_m = d cos(theta) + g sin(theta - beta) + b + sigma_a n_k``: a body-fixed forward axis
    pitched by ``theta`` (rear up, nose down, positive) on a road of grade ``beta`` (uphill
    positive) reads minus the specific force along it; ``d`` is the body's deceleration along
    the road, ``b`` the residual bias, ``n_k`` a seeded standard normal of sample ``k``.
    """
    noise = (
        sp[S_ANOISE] * hash_normal(int(sp[S_SEED]), _STREAM_ACCEL, k)
        if sp[S_ANOISE] != 0.0
        else 0.0
    )
    return decel * math.cos(theta) + sp[S_G] * math.sin(theta - sp[S_GRADE]) + sp[S_ABIAS] + noise
