"""The peak-slip fit of the road-adaptive slip reference: defaults, packed layouts and the
Burckhardt model bank (docs/model.md#road-adaptive-slip-reference).

:func:`observe` adds one ``(slip, mu)`` pair to a wheel's exponentially weighted sums and
refits the bank; :func:`reference` turns the peak estimate into the slip reference. The ECU
signals that make the pairs are in :mod:`mrabs_ctrl.slipref` (which re-exports this module's
public names). Nothing here validates its input.

References
----------
.. [1] U. Kiencke, L. Nielsen, *Automotive Control Systems*, Springer 2005, sec. 7.1
   (Burckhardt's friction curve).
.. [2] L. Ljung, *System Identification*, 2nd ed., Prentice Hall 1999, sec. 11.2 (least
   squares with exponential forgetting).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

__all__ = [
    "C2_BANK",
    "CHANGE_ERROR",
    "CHANGE_TIME",
    "EXCITATION",
    "FILTER_TIME",
    "FIT_NOISE",
    "FIT_QUALITY",
    "FORGET_TIME",
    "N_SR",
    "N_SRP",
    "PEAK_NONE",
    "PEAK_REACH",
    "REACHED",
    "REF_FRACTION",
    "REF_INITIAL",
    "REF_MAX",
    "REF_MIN",
    "REF_RISE_RATE",
    "SLIP_MAX_DATA",
    "SLIP_REF_MODES",
    "TRANSIENT",
    "V_MIN",
    "observe",
    "pack_slipref",
    "reference",
    "slipref_init",
]

SLIP_REF_MODES = ("oracle", "adaptive")
"""Named slip-reference modes (besides a fixed number): ``"oracle"`` is ``slip_ref_fraction``
of the true road's peak (validation only), ``"adaptive"`` the estimate of this module."""

# --- defaults (docs/model.md#road-adaptive-slip-reference) --------------------------------------
REF_FRACTION = 0.9
"""Reference as a fraction of the estimated peak slip [-], as the oracle's default."""
REF_INITIAL = 0.14
"""Reference until the first trustworthy estimate [-]: 0.9 of a middling preset peak (0.155;
the presets' peaks are 0.06-0.40, median 0.165). A low road's peak is then passed early in
the stop, where the estimate learns the falling side at once; a high one is climbed to.
Chosen on hydraulic PID stops under realistic sensing (quarter car and motorcycle;
cobblestone_dry 50/100 km/h, matlab_abs_table 50, magic_formula_dry 100, snow 50/100,
asphalt_wet 50, asphalt_dry 50/100): 0.10, 0.12, 0.14 tried, 0.14 best on the high-peak
roads at no cost on snow."""
REF_MIN = 0.03
"""Smallest reference [-]: half the lowest preset peak (snow, 0.06)."""
REF_MAX = 0.36
"""Largest reference [-]: 0.9 of the highest preset peak (cobblestone_dry, 0.40). A road with
no finite peak in the data (ice, friction still rising) gets this bound."""
PEAK_REACH = 2.0
"""Farthest extrapolation of the peak beyond the data [-]: at most this many times the largest
slip of the data (friction still rising there: the reference climbs in steps, each one
sweeping further); a curve falling over all the data puts the peak at most at their smallest
slip over this factor (the reference steps down likewise). 1.5 and 2.0 tried on the stops of
:data:`REF_INITIAL`: 2.0 climbs to cobblestone_dry's 0.40 in fewer sweeps."""
REACHED = 0.9
"""Fraction of the reference in force the data's largest slip must reach before their fit is
trusted [-] (the engagement sweep is complete)."""
TRANSIENT = 0.03
"""Largest gap between the raw and the filtered slip of a collected pair [-]: in a faster
transient (a friction jump, 10-15 /s) the filter's lag pairs a slip with another slip's
friction."""
REF_RISE_RATE = 2.0
"""Fastest rise of the reference [1/s] (0.1 in 50 ms): a new, higher estimate is approached
at the pace of the slip loop; a falling estimate takes effect at once (the safe side)."""
PEAK_NONE = 1.0
"""Peak slip of a fitted curve with no interior maximum (``c3 <= 0`` or ``c1 c2 <= c3``)."""
FILTER_TIME = 0.010
"""Time constant of the low-pass on slip, torque, wheel acceleration and deceleration [s]:
four samples, enough to bring the encoder's wheel-acceleration noise (a tooth-period
quantisation differentiated at 1 kHz) well below the friction levels, short against the
engagement transient (50-200 ms) that sweeps the curve."""
FORGET_TIME = 0.4
"""Forgetting time of the weighted least squares [s] (factor ``exp(-T / FORGET_TIME)``):
about one slip-reference adjustment cycle of the PID; data older than a few tenths of a
second no longer describe the road under the wheel."""
C2_BANK = np.geomspace(4.0, 400.0, 49)
"""Fixed ``c2`` of the model bank [-]: log-spaced 4..400 (ratio 1.10), spanning the presets'
6.5 (cobblestone_dry) to 306 (ice)."""
N_C2 = C2_BANK.size
V_MIN = 3.0
"""Lowest body-speed signal at which pairs are collected [m/s]: below, the slip of a few
encoder teeth' error is large (and the stop is almost over)."""
SLIP_MAX_DATA = 0.9
"""Largest filtered slip of a collected pair [-]: a (nearly) locked wheel's brake holds it at
the stick torque, not the yield torque the ECU infers."""
EXCITATION = 0.12
"""Smallest weighted slip spread of trustworthy data, ``std(s) / mean(s)`` [-]: a sweep of the
curve (a ramp from 0 has 0.58), not a hold at one slip (an ABS cycle of +-10 % has < 0.1),
which says nothing of the curvature. Chosen on the synthetic mu-jumps of the tests
(a rise sweeps 0.15)."""
MIN_WEIGHT = 0.03
"""Least data of a trustworthy estimate: the sum of the weights over this many seconds [s]."""
FIT_QUALITY = 0.10
"""Largest RMS residual of a trustworthy fit, as a fraction of the mean friction [-], beyond
:data:`FIT_NOISE`."""
FIT_NOISE = 0.02
"""Residual allowed for the noise of ``mu_hat`` [-]: its RMS under realistic sensing is
0.015-0.02 (the encoder's wheel acceleration through ``J / (R Fz)``, quarter car on snow)."""
CHANGE_ERROR = 0.25
"""A-priori prediction error of the selected curve, as a fraction of the prediction, that
signals a friction change [-] (dry asphalt to snow is -85 %, a wet patch -30 %)."""
CHANGE_TIME = 0.015
"""How long the prediction error must stay past :data:`CHANGE_ERROR` [s] before the old data
are discarded: longer than a slip-loop transient of one road, shorter than its reaction to a
new one."""
RIDGE = 1e-9
"""Ridge on the normal equations (per unit weight) [-]: keeps a fit of data at one slip
defined; far below any informative data's eigenvalues."""

# --- packed parameters sp ----------------------------------------------------------------------
P_MODE = 0  # 1.0: adaptive; else the reference is not estimated
P_FRAC = 1
P_INIT = 2
P_MIN = 3
P_MAX = 4
P_RISE = 5
P_TAUF = 6
P_LAM = 7  # forgetting factor per sample [-]
P_VMIN = 8
P_EXC = 9
P_WMIN = 10  # least sum of weights [-]
P_FIT = 11
P_CHERR = 12
P_CHN = 13  # samples of CHANGE_TIME [-]
P_NC2 = 14
P_C2 = 16  # the bank from here
N_SRP = P_C2 + N_C2

# --- state per wheel st[w] ----------------------------------------------------------------------
X_INIT = 0  # 1.0 once the first sample is seen
X_OMPREV = 1  # previous wheel speed [rad/s]
X_VPREV = 2  # previous body-speed signal [m/s]
X_SF = 3  # filtered slip [-]
X_TF = 4  # filtered brake torque [N m]
X_DOMF = 5  # filtered wheel acceleration [rad/s^2]
X_DECF = 6  # filtered body deceleration [m/s^2]
X_MU = 7  # last friction estimate mu_hat [-]
X_PEAK = 8  # last trustworthy peak slip estimate [-]
X_REF = 9  # reference [-]
X_TRUST = 10  # 1.0 while the estimate is trustworthy
X_BEST = 11  # selected model index
X_NCH = 12  # samples with the prediction error past the change threshold
X_FZ = 13  # estimated normal load [N]
X_C1 = 20  # last trustworthy fit: c1 [-]
X_C2 = 21  # c2 [-]
X_C3 = 22  # c3 [-]
X_SMIN = 23  # smallest slip of the data (relaxing to the latest with the forgetting) [-]
X_SMAX = 24  # largest slip of the data [-]
X_W = 25  # sum of weights
X_S1 = 26  # sum w s
X_S2 = 27  # sum w s^2
X_SY = 28  # sum w s y
X_YY = 29  # sum w y^2
X_Y1 = 30  # sum w y
X_BANK = 31  # per model: sum w e^2, sum w e s, sum w e y (e = 1 - exp(-c2 s))
N_SR = X_BANK + 3 * N_C2


def pack_slipref(mode: str, sample_time: float) -> np.ndarray:
    """Pack the estimator's parameters (the module's defaults), shape (N_SRP,).

    Parameters
    ----------
    mode : str
        ``"adaptive"`` runs the estimator; anything else packs an inactive vector.
    sample_time : float
        Control sample time [s].
    """
    p = np.zeros(N_SRP)
    p[P_MODE] = 1.0 if mode == "adaptive" else 0.0
    p[P_FRAC] = REF_FRACTION
    p[P_INIT] = REF_INITIAL
    p[P_MIN] = REF_MIN
    p[P_MAX] = REF_MAX
    p[P_RISE] = REF_RISE_RATE
    p[P_TAUF] = FILTER_TIME
    p[P_LAM] = math.exp(-sample_time / FORGET_TIME)
    p[P_VMIN] = V_MIN
    p[P_EXC] = EXCITATION
    p[P_WMIN] = MIN_WEIGHT / sample_time
    p[P_FIT] = FIT_QUALITY
    p[P_CHERR] = CHANGE_ERROR
    p[P_CHN] = max(round(CHANGE_TIME / sample_time), 1)
    p[P_NC2] = N_C2
    p[P_C2 : P_C2 + N_C2] = C2_BANK
    return p


@nb.njit(cache=True, error_model="numpy")
def slipref_init(st, ref, srp):
    """Start every wheel's estimator: no data, the reference at its initial value."""
    for w in range(st.shape[0]):
        for j in range(st.shape[1]):
            st[w, j] = 0.0
        st[w, X_REF] = srp[P_INIT]
        st[w, X_PEAK] = srp[P_INIT] / srp[P_FRAC]
        st[w, X_BEST] = -1.0
        ref[w] = srp[P_INIT]


@nb.njit(cache=True, inline="always", error_model="numpy")
def _forget(sw, lam):
    """Multiply every weighted sum of one wheel by ``lam``."""
    for j in range(X_W, N_SR):
        sw[j] *= lam


@nb.njit(cache=True, inline="always", error_model="numpy")
def _fit(sw, k, c2):
    """Weighted least-squares ``(c1, c3)`` of model ``k`` and its weighted residual."""
    b = X_BANK + 3 * k
    ridge = RIDGE * sw[X_W]
    a11 = sw[b] + ridge
    a12 = -sw[b + 1]
    a22 = sw[X_S2] + ridge
    b1 = sw[b + 2]
    b2 = -sw[X_SY]
    det = a11 * a22 - a12 * a12
    if not det > 0.0:
        return 0.0, 0.0, math.inf
    c1 = (a22 * b1 - a12 * b2) / det
    c3 = (a11 * b2 - a12 * b1) / det
    res = sw[X_YY] - 2.0 * (c1 * b1 + c3 * b2) + c1 * c1 * sw[b] + 2.0 * c1 * c3 * a12
    res += c3 * c3 * sw[X_S2]
    return c1, c3, max(res, 0.0)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _peak(c1, c2, c3):
    """Peak slip ``ln(c1 c2 / c3) / c2`` of a Burckhardt curve, :data:`PEAK_NONE` without one."""
    if c3 > 0.0 and c1 * c2 > c3:
        return min(math.log(c1 * c2 / c3) / c2, PEAK_NONE)
    return PEAK_NONE


@nb.njit(cache=True, error_model="numpy")
def _estimate(sw, srp):
    """The bank's fit of one wheel's data: ``(peak, best model, RMS residual / mean mu)``.

    The model of least residual among those with ``c1 > 0``; its peak is moved towards the
    neighbour's by the vertex of the parabola through the three residuals (at most half a
    bank step). ``best = -1``: no valid model.
    """
    nc = int(srp[P_NC2])
    best = -1
    r_best = math.inf
    for k in range(nc):
        c1, c3, r = _fit(sw, k, srp[P_C2 + k])
        if c1 > 0.0 and r < r_best:
            best = k
            r_best = r
    if best < 0:
        return PEAK_NONE, -1, math.inf
    c2 = srp[P_C2 + best]
    c1, c3, _ = _fit(sw, best, c2)
    peak = _peak(c1, c2, c3)
    if 0 < best < nc - 1:
        c1m, c3m, rm = _fit(sw, best - 1, srp[P_C2 + best - 1])
        c1p, c3p, rp = _fit(sw, best + 1, srp[P_C2 + best + 1])
        curv = rm - 2.0 * r_best + rp
        if curv > 0.0 and math.isfinite(curv):
            off = min(max(0.5 * (rm - rp) / curv, -0.5), 0.5)
            if off > 0.0:
                peak += off * (_peak(c1p, srp[P_C2 + best + 1], c3p) - peak)
            else:
                peak += -off * (_peak(c1m, srp[P_C2 + best - 1], c3m) - peak)
    mean_mu = abs(sw[X_Y1] / sw[X_W])
    quality = math.sqrt(r_best / sw[X_W]) / (mean_mu + FIT_NOISE / srp[P_FIT])
    return peak, best, quality


@nb.njit(cache=True, inline="always", error_model="numpy")
def _trusted(sw, quality, srp):
    """The data make a trustworthy estimate: enough of them (:data:`MIN_WEIGHT`), spread
    over the curve (:data:`EXCITATION`) and fitted well (:data:`FIT_QUALITY`)."""
    wsum = sw[X_W]
    if wsum < srp[P_WMIN]:
        return False
    mean = sw[X_S1] / wsum
    var = max(sw[X_S2] / wsum - mean * mean, 0.0)
    return mean > 0.0 and math.sqrt(var) >= srp[P_EXC] * mean and quality <= srp[P_FIT]


@nb.njit(cache=True, error_model="numpy")
def observe(sw, s, mu, srp):
    """Add one ``(slip, mu)`` pair to one wheel's estimator ``sw`` (a row of the state).

    First the friction-change test: while the estimate is trustworthy, a prediction error of
    the selected curve past :data:`CHANGE_ERROR` for :data:`CHANGE_TIME` discards the old
    data. Then the weighted sums are forgotten by ``lam`` and the pair added; the bank's fit
    (:func:`_estimate`) replaces the peak estimate when it is trustworthy (:func:`_trusted`).
    """
    if sw[X_BEST] >= 0.0:
        c2 = sw[X_C2]
        pred = sw[X_C1] * (1.0 - math.exp(-c2 * s)) - sw[X_C3] * s
        if abs(mu - pred) > srp[P_CHERR] * max(abs(pred), 0.05):
            sw[X_NCH] += 1.0
        else:
            sw[X_NCH] = 0.0
        if sw[X_NCH] >= srp[P_CHN]:
            _forget(sw, 0.0)  # discard the old road's data
            sw[X_TRUST] = 0.0
            sw[X_NCH] = 0.0
            sw[X_BEST] = -1.0
    lam = srp[P_LAM]
    if sw[X_W] == 0.0:
        sw[X_SMIN] = s
        sw[X_SMAX] = s
    sw[X_SMIN] = min(s, s + (sw[X_SMIN] - s) * lam)
    sw[X_SMAX] = max(s, s + (sw[X_SMAX] - s) * lam)
    _forget(sw, srp[P_LAM])
    sw[X_W] += 1.0
    sw[X_S1] += s
    sw[X_S2] += s * s
    sw[X_SY] += s * mu
    sw[X_YY] += mu * mu
    sw[X_Y1] += mu
    for k in range(int(srp[P_NC2])):
        e = 1.0 - math.exp(-srp[P_C2 + k] * s)
        b = X_BANK + 3 * k
        sw[b] += e * e
        sw[b + 1] += e * s
        sw[b + 2] += e * mu
    if sw[X_W] >= srp[P_WMIN] and sw[X_NCH] == 0.0:  # no estimate while a change is suspected
        peak, best, quality = _estimate(sw, srp)
        # a fit is trusted only once the data have reached the reference in force (the sweep
        # is complete) or lie all above it (a friction drop): before, the reference holds
        reached = sw[X_SMAX] >= REACHED * sw[X_REF] or sw[X_SMIN] >= sw[X_REF]
        if reached and _trusted(sw, quality, srp):
            c2 = srp[P_C2 + best]
            c1, c3, _ = _fit(sw, best, c2)
            # no extrapolation far beyond the data: rising over all of them, the peak is at
            # most PEAK_REACH times their largest slip; falling over all of them, at most their
            # smallest
            peak = min(peak, PEAK_REACH * sw[X_SMAX])
            if c1 * c2 * math.exp(-c2 * sw[X_SMIN]) - c3 < 0.0:
                peak = min(peak, sw[X_SMIN] / PEAK_REACH)
            sw[X_TRUST] = 1.0
            sw[X_PEAK] = peak
            sw[X_BEST] = best
            sw[X_C1] = c1
            sw[X_C2] = c2
            sw[X_C3] = c3
        else:
            sw[X_TRUST] = 0.0


@nb.njit(cache=True, error_model="numpy")
def reference(sw, ts, srp):
    """The slip reference of one wheel [-] from its peak estimate: ``frac * peak`` clamped to
    ``[REF_MIN, REF_MAX]``, rising at most ``REF_RISE_RATE * ts`` per sample."""
    target = min(max(srp[P_FRAC] * sw[X_PEAK], srp[P_MIN]), srp[P_MAX])
    r_now = sw[X_REF]
    if target > r_now:
        target = min(target, r_now + srp[P_RISE] * ts)
    sw[X_REF] = target
    return target
