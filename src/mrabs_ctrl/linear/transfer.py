"""Transfer functions without numerically infinite roots.

Converting a state-space model to a transfer function (``control.tf(ss)``) computes the
numerator coefficients in floating point. A coefficient that is zero in exact arithmetic
comes out as round-off (``1.8e-15 s + 5.9`` for the constant ``5.9`` of a two-state slip
plant), and a leading coefficient of that size puts a root near ``-5.9 / 1.8e-15 = -3e15``
rad/s: a zero that is not in the model, and that :func:`control.stability_margins` then
reports a phase crossover beside. :func:`clean_tf` removes such leading coefficients.

Criterion. With the system's frequency scale ``rho`` [rad/s] (the largest pole magnitude),
the polynomial ``p(s) = c_0 s^m + c_1 s^(m-1) + ... + c_m`` is written in ``sigma = s / rho``
with coefficients ``d_k = c_k rho^(m-k)``, in which every root of the model lies at
``|sigma|`` of order 1 or less. The leading coefficient is dropped while
``|d_0| <= INFINITE_ROOT_RTOL * max_k |d_k|``: by the Cauchy bound a polynomial whose
leading coefficient is that small has a root beyond ``|sigma| ~ 1 / INFINITE_ROOT_RTOL``, a
root more than a billion times faster than the fastest pole, which no physical slip model
here has and which is where round-off puts it.
"""

from __future__ import annotations

import control
import numpy as np

__all__ = ["INFINITE_ROOT_RTOL", "clean_tf", "trim_infinite_roots"]

INFINITE_ROOT_RTOL = 1e-9
"""Relative size [-] below which a scaled leading coefficient is round-off (module
docstring): a root beyond ``rho / INFINITE_ROOT_RTOL`` is numerically infinite. Round-off of
the state-space conversions here leaves 1e-16 to 1e-13; the genuine zeros of a slip model
(the Padé zeros mirror the Padé poles) lie within a few ``rho``."""


def trim_infinite_roots(
    coeffs: np.ndarray, scale: float, rtol: float = INFINITE_ROOT_RTOL
) -> np.ndarray:
    """Drop the leading coefficients of a polynomial that put a root at numerical infinity.

    Parameters
    ----------
    coeffs : ndarray, shape (m + 1,)
        Coefficients, highest power first (``numpy.roots`` order).
    scale : float
        Frequency scale ``rho`` of the system [rad/s], > 0.
    rtol : float
        Relative threshold on the scaled leading coefficient [-].

    Returns
    -------
    ndarray, shape (k + 1,), k <= m
        The coefficients from the first one that is not negligible (a zero polynomial stays
        ``[0.0]``).
    """
    c = np.atleast_1d(np.asarray(coeffs, dtype=float))
    m = c.size - 1
    d = np.abs(c) * float(scale) ** np.arange(m, -1, -1, dtype=float)
    top = d.max() if d.size else 0.0
    k = 0
    while k < m and d[k] <= rtol * top:
        k += 1
    return c[k:] if top > 0.0 else np.zeros(1)


def _scale(poles: np.ndarray) -> float:
    """Largest pole magnitude [rad/s]; 1 rad/s when every pole is at the origin (or none)."""
    r = float(np.max(np.abs(poles))) if np.size(poles) else 0.0
    return r if r > 0.0 and np.isfinite(r) else 1.0


def clean_tf(
    sys: control.StateSpace | control.TransferFunction, rtol: float = INFINITE_ROOT_RTOL
) -> control.TransferFunction:
    """A SISO system as a transfer function without numerically infinite zeros or poles.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        SISO, continuous.
    rtol : float
        :data:`INFINITE_ROOT_RTOL` (module docstring).

    Returns
    -------
    control.TransferFunction
        Same signal names and system name. From a state space, the scale ``rho`` is the
        largest eigenvalue magnitude of ``A`` (exact poles, free of the conversion), and the
        numerator and the denominator are both trimmed. From a transfer function, its own
        denominator's roots set ``rho`` and only the numerator is trimmed (a denominator
        cannot be judged by roots it defines itself).
    """
    if isinstance(sys, control.StateSpace):
        rho = _scale(np.linalg.eigvals(np.asarray(sys.A, dtype=float)))
        tf = control.tf(sys)
        trim_den = True
    else:
        tf = sys
        rho = _scale(np.roots(np.atleast_1d(np.squeeze(tf.den[0][0]))))
        trim_den = False
    num = trim_infinite_roots(np.atleast_1d(np.squeeze(tf.num[0][0])), rho, rtol)
    den = np.atleast_1d(np.squeeze(tf.den[0][0])).astype(float)
    if trim_den:
        den = trim_infinite_roots(den, rho, rtol)
    return control.tf(
        num,
        den,
        inputs=list(tf.input_labels),
        outputs=list(tf.output_labels),
        name=tf.name,
    )
