"""PID wheel-slip controller designed on the linear slip model (SPEC §5).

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
dynamics ``dlam/dt = a lam + b T_b`` have ``b = R / (J v)`` (SPEC §5), so scaling the gains
with ``v`` keeps the loop gain above the slip pole, and so the crossover, independent of
speed. Working in torque cancels the map's slope ``dT_H/di``, which varies with the operating
current (road, wheel load); small signal, ``d i_cmd = dT_cmd / (dT_H/di)``.

Discrete implementation at the sample time ``dt = M_DT`` (backward Euler)::

    I[k]  = I[k-1] + sigma Ki e[k] dt + min(dt / T_t, 1) (T_sat[k] - T[k])   (back-calculation)
    Df[k] = (T_f Df[k-1] + e[k] - e[k-1]) / (T_f + dt)
    T[k]  = sigma Kp e[k] + I[k-1] + sigma Ki e[k] dt + sigma Kd Df[k]

``T_t = 0`` (default) tracks in one sample: while the command is clipped to ``[0, demand]`` the
integrator holds exactly the value that puts the output on the limit (clamping). On the first
active sample (``M_FIRST``) the integrator is set so that the output is the measured coil
current (``M_CURRENT``): bumpless engagement.

Design (:func:`design_pid`)
---------------------------
At the design point (speed ``v_d``, slip reference ``lam_d`` = 0.9 x the road's peak slip)
each wheel's linear model ``P(s)`` (command -> slip, with the coil lag ``1/(tau_e s + 1)``
and the zero-order hold's half-sample delay ``e^{-s dt/2}`` as a Padé approximant;
:func:`mrabs_ctrl.linear.linearize`) gives the torque plant ``P_T = P / (dT_H/di)``. With the
crossover ``w_c`` chosen, the controller is

    C(s) = Kp (1 + 1 / (T_i s) + T_d s / (T_d s / N + 1)),    T_i = alpha / w_c

(integral zero ``alpha`` = 4 below crossover, filter ``N`` = 10), ``T_d`` solves
``arg C(j w_c) = -180 deg + PM_target - arg P_T(j w_c)`` (``T_d = 0``, a PI, when the plant
leaves enough phase) and ``Kp = 1 / |C'(j w_c) P_T(j w_c)|``. The margins of
``L = C P_T`` are python-control's (:func:`~mrabs_ctrl.controllers.loop_margins.loop_margins`),
and the same loop with the scheduled gains is checked over the grid speed 5–40 m/s x slip
reference 0.3–1.0 of the peak slip; a design below PM 45 deg / GM 6 dB anywhere raises
:class:`~mrabs_ctrl.DesignError` unless ``accept_margins=True``.

The default design speed is 100 km/h, the start of the reference stop, where the first slip
transient — the hardest moment of the stop — happens; the schedule carries the design down
the speed range and the grid check proves it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import control
import numba as nb
import numpy as np

from ..design.load import DesignError
from ..design.params import Design
from ..linear import OperatingPointError
from ..tyre import Road, get_road
from .loop_margins import GM_MIN_DB, PM_MIN, Margins, loop_margins, wheel_plant
from .protocol import (
    KERNEL_SIGNATURE,
    M_ACTIVE,
    M_CURRENT,
    M_DEMAND,
    M_DT,
    M_FIRST,
    M_SLIP,
    M_SLIP_REF,
    M_UMAX,
    M_V,
    N_MEAS,
    Controller,
)
from .torque_map import N_BP, brake_row, inverse_torque_kernel, torque_kernel

__all__ = [
    "DEFAULT_CROSSOVER",
    "DEFAULT_SPEED",
    "GRID_FRACTIONS",
    "GRID_SPEEDS",
    "PIDDesign",
    "design_pid",
    "pid_controller",
    "pid_from_design",
    "pid_kernel",
    "pid_tf",
]

DEFAULT_SPEED = 100.0 / 3.6
"""Design (and gain-schedule reference) speed, 100 km/h [m/s]."""
DEFAULT_CROSSOVER = 30.0
"""Default loop crossover [rad/s]: 0.6 / tau_e for the 20 ms coils of the shipped designs,
low enough that the coil lag costs < 31 deg of phase at crossover."""
DEFAULT_PHASE_MARGIN = 55.0
"""Phase margin the design aims for at the design point [deg] (spec minimum: 45 deg)."""
INTEGRAL_RATIO = 4.0
"""``alpha``: integral zero at ``w_c / alpha`` [-]."""
DERIVATIVE_FILTER = 10.0
"""``N``: derivative filter pole at ``N / T_d`` [-]."""
SAMPLE_TIME = 1e-3
"""Controller sample time the design assumes [s] (the simulator's default)."""
GRID_SPEEDS = tuple(float(v) for v in np.linspace(5.0, 40.0, 8))
"""Speeds of the margin grid [m/s]."""
GRID_FRACTIONS = tuple(float(f) for f in np.linspace(0.3, 1.0, 8))
"""Slip references of the margin grid, as fractions of the road's peak slip [-]."""
SCHEDULE_SPEED_RANGE = (1.0, 60.0)
"""Clip of the body speed in the gain schedule ``sigma(v)`` [m/s]."""

# --- gains row ---------------------------------------------------------------------------------
G_KP = 0  # proportional gain at v_design [N m per unit slip]
G_KI = 1  # integral gain [N m/s per unit slip]
G_KD = 2  # derivative gain [N m s per unit slip]
G_TF = 3  # derivative filter time constant [s]
G_TT = 4  # back-calculation tracking time [s] (<= dt: track in one sample)
G_VREF = 5  # schedule reference speed v_design [m/s] (0: no schedule)
G_VLO = 6  # schedule speed floor [m/s]
G_VHI = 7  # schedule speed ceiling [m/s]
G_ENGAGE = 8  # engagement threshold, fraction of the slip reference [-] (0: at once)
N_HEAD = 9
N_GAINS = N_HEAD + N_BP  # header + the wheel's packed MR brake row
# --- state row ---------------------------------------------------------------------------------
S_I = 0  # integrator [N m]
S_D = 1  # filtered error derivative [1/s]
S_EPREV = 2  # previous slip error [-]
S_STARTED = 3  # 1.0 once engaged (0: the driver's demand passes through)
S_TLAST = 4  # last torque command [N m] (held on a NaN measurement)
N_STATE = 5


@nb.cfunc(KERNEL_SIGNATURE, cache=True, error_model="numpy")
def pid_kernel(g, s, m):  # type: ignore[no-untyped-def]
    """PID slip control, one wheel, one control sample (numba cfunc; module docstring law).

    ``g``: ``[Kp, Ki, Kd, T_f, T_t, v_design, v_lo, v_hi, brake row (N_BP)]``;
    ``s``: ``[I, Df, e_prev, started, T_last]``. Returns the coil-current command [A] in
    ``[0, min(demand, I_max)]``.
    """
    gains = nb.carray(g, (N_GAINS,))
    st = nb.carray(s, (N_STATE,))
    meas = nb.carray(m, (N_MEAS,))
    bp = gains[N_HEAD:].reshape((1, N_BP))
    demand = meas[M_DEMAND]
    if meas[M_ACTIVE] == 0.0:
        st[S_STARTED] = 0.0
        return demand
    upper = min(max(demand, 0.0), meas[M_UMAX])
    t_up = torque_kernel(bp, upper)
    v_ref = gains[G_VREF]
    sigma = 1.0
    if v_ref > 0.0:
        sigma = min(max(meas[M_V], gains[G_VLO]), gains[G_VHI]) / v_ref
    kp = sigma * gains[G_KP]
    ki = sigma * gains[G_KI]
    kd = sigma * gains[G_KD]
    e = meas[M_SLIP_REF] - meas[M_SLIP]
    dt = meas[M_DT]
    if not e == e or not dt > 0.0:  # NaN slip: hold the last command, keep the state
        return inverse_torque_kernel(bp, min(max(st[S_TLAST], 0.0), t_up))
    if meas[M_FIRST] == 1.0:
        st[S_STARTED] = 0.0
    if st[S_STARTED] == 0.0:
        if meas[M_SLIP] < gains[G_ENGAGE] * meas[M_SLIP_REF]:
            return demand  # not engaged yet: the driver brakes
        # engage, bumpless: the output starts at the current the coil carries
        t0 = torque_kernel(bp, min(max(meas[M_CURRENT], 0.0), upper))
        st[S_I] = t0 - kp * e - ki * e * dt
        st[S_D] = 0.0
        st[S_EPREV] = e
        st[S_STARTED] = 1.0
    tf = gains[G_TF]
    df = (tf * st[S_D] + (e - st[S_EPREV])) / (tf + dt)
    integ = st[S_I] + ki * e * dt
    t_raw = kp * e + integ + kd * df
    t_sat = min(max(t_raw, 0.0), t_up)
    tt = gains[G_TT]
    track = 1.0 if tt <= dt else dt / tt
    st[S_I] = integ + track * (t_sat - t_raw)
    st[S_D] = df
    st[S_EPREV] = e
    st[S_TLAST] = t_sat
    return min(inverse_torque_kernel(bp, t_sat), upper)


def pid_tf(kp: float, ki: float, kd: float, tf: float) -> control.TransferFunction:
    """Continuous PID ``C(s) = Kp + Ki / s + Kd s / (T_f s + 1)`` (torque per unit slip).

    Parameters
    ----------
    kp : float
        [N m]. ki : float
        [N m/s]. kd : float
        [N m s]. tf : float
        Derivative filter time constant [s].
    """
    s = control.tf("s")
    c = kp + ki / s
    if kd != 0.0:
        c = c + kd * s / (tf * s + 1.0)
    return control.minreal(c, verbose=False) if kd == 0.0 else c


@dataclass(frozen=True)
class WorstCase:
    """Worst margins of one wheel over the (speed x slip-reference) grid.

    Attributes
    ----------
    phase_margin : float
        Smallest phase margin [deg], at ``pm_speed`` [m/s] and ``pm_slip`` [-].
    gain_margin_db : float
        Smallest gain margin [dB], at ``gm_speed`` and ``gm_slip``.
    stable : bool
        Every grid point's closed loop is stable.
    n_points : int
        Grid points checked.
    """

    phase_margin: float
    pm_speed: float
    pm_slip: float
    gain_margin_db: float
    gm_speed: float
    gm_slip: float
    stable: bool
    n_points: int
    n_skipped: int = 0

    def meets(self, pm_min: float = PM_MIN, gm_min_db: float = GM_MIN_DB) -> bool:
        """Every grid point stable with ``PM >= pm_min`` and ``GM >= gm_min_db``."""
        return self.stable and self.phase_margin >= pm_min and self.gain_margin_db >= gm_min_db

    def as_dict(self) -> dict[str, Any]:
        """Plain dict (JSON, design files)."""
        return {
            "phase_margin_deg": self.phase_margin,
            "pm_speed": self.pm_speed,
            "pm_slip": self.pm_slip,
            "gain_margin_db": self.gain_margin_db,
            "gm_speed": self.gm_speed,
            "gm_slip": self.gm_slip,
            "stable": self.stable,
            "n_points": self.n_points,
            "n_skipped": self.n_skipped,
        }


@dataclass(frozen=True)
class PIDDesign:
    """A PID design: per-wheel gains, the design point and the margins achieved.

    Per-wheel tuples are in ``wheel_names`` order. Gains act on the slip error (per unit
    slip) and produce a field-torque command; the current-equivalent proportional gain at the
    design point is ``kp / brake_gain`` [A].

    Attributes
    ----------
    design_name : str
    road : str
        Design road.
    wheel_names : tuple of str
    speed : float
        Design speed = schedule reference [m/s].
    slip_ref : tuple of float
        Design slip reference per wheel [-].
    crossover : float
        Target gain crossover [rad/s].
    sample_time : float
        Sample time the design assumes [s]; the loop delay is half of it (ZOH).
    delay_order : int
        Padé order of the delay.
    kp, ki, kd, tf, tt : tuple of float
        [N m], [N m/s], [N m s], [s], [s] per wheel.
    brake_gain : tuple of float
        ``dT_H/di`` at the design point [N m/A].
    current : tuple of float
        Operating coil current at the design point [A].
    margins : tuple of Margins
        At the design point.
    worst : tuple of WorstCase
        Over the grid.
    schedule_range : (float, float)
        Speed clip of the schedule [m/s].
    """

    design_name: str
    road: str
    wheel_names: tuple[str, ...]
    speed: float
    slip_ref: tuple[float, ...]
    crossover: float
    sample_time: float
    delay_order: int
    kp: tuple[float, ...]
    ki: tuple[float, ...]
    kd: tuple[float, ...]
    tf: tuple[float, ...]
    tt: tuple[float, ...]
    brake_gain: tuple[float, ...]
    current: tuple[float, ...]
    margins: tuple[Margins, ...]
    worst: tuple[WorstCase, ...]
    schedule_range: tuple[float, float] = SCHEDULE_SPEED_RANGE
    phase_margin_target: float = DEFAULT_PHASE_MARGIN
    engage: float = 0.0
    notes: tuple[str, ...] = field(default=())

    def controller_tf(self, wheel: int = 0, speed: float | None = None) -> Any:
        """``C(s)`` of ``wheel`` with the schedule at ``speed`` (default: design speed)."""
        sig = 1.0 if speed is None else _sigma(speed, self.speed, self.schedule_range)
        return pid_tf(
            sig * self.kp[wheel], sig * self.ki[wheel], sig * self.kd[wheel], self.tf[wheel]
        )

    def loop(self, design: Design, wheel: int = 0, *, speed: float | None = None,
             slip: float | None = None, road: Any = None) -> Any:
        """Loop transfer function ``C(s) P_T(s)`` at an operating point (default: design)."""
        v = self.speed if speed is None else float(speed)
        lam = self.slip_ref[wheel] if slip is None else float(slip)
        pl = wheel_plant(design, wheel, speed=v, slip=lam, road=road or self.road,
                         delay=0.5 * self.sample_time, delay_order=self.delay_order)
        return self.controller_tf(wheel, v) * pl.torque_tf

    def as_dict(self) -> dict[str, Any]:
        """Plain nested dict (JSON)."""
        return {
            "controller": "pid",
            "design": self.design_name,
            "road": self.road,
            "speed": self.speed,
            "crossover": self.crossover,
            "sample_time": self.sample_time,
            "phase_margin_target": self.phase_margin_target,
            "schedule_range": list(self.schedule_range),
            "wheels": {
                w: {
                    "slip_ref": self.slip_ref[k],
                    "kp": self.kp[k],
                    "ki": self.ki[k],
                    "kd": self.kd[k],
                    "tf": self.tf[k],
                    "tt": self.tt[k],
                    "brake_gain": self.brake_gain[k],
                    "current": self.current[k],
                    "kp_current": self.kp[k] / self.brake_gain[k],
                    "ki_current": self.ki[k] / self.brake_gain[k],
                    "margins": self.margins[k].as_dict(),
                    "worst": self.worst[k].as_dict(),
                }
                for k, w in enumerate(self.wheel_names)
            },
        }


def _sigma(v: float, v_ref: float, rng: tuple[float, float]) -> float:
    return min(max(float(v), rng[0]), rng[1]) / v_ref


def _road_name(road: Any) -> str:
    return get_road(road).name


def _positive(name: str, value: Any) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise DesignError("pid", name, f"= {value!r}: give a number") from None
    if not (math.isfinite(x) and x > 0):
        raise DesignError("pid", name, f"= {value!r}: give a finite number > 0")
    return x


def _tune_wheel(p_t: Any, wc: float, pm_target: float, alpha: float, n_filt: float
                ) -> tuple[float, float, float, float]:
    """Kp, Ki, Kd, T_f placing the crossover at ``wc`` with phase margin ``pm_target``."""
    from scipy.optimize import brentq

    pj = complex(np.squeeze(p_t(1j * wc)))
    ti = alpha / wc
    need = math.radians(-180.0 + pm_target) - math.atan2(pj.imag, pj.real)
    need = (need + math.pi) % (2.0 * math.pi) - math.pi  # wrap to (-pi, pi]

    def c_norm(td: float) -> complex:
        jw = 1j * wc
        d = jw * td / (jw * td / n_filt + 1.0) if td > 0 else 0.0
        return 1.0 + 1.0 / (jw * ti) + d

    def phase(td: float) -> float:
        c = c_norm(td)
        return math.atan2(c.imag, c.real)

    # the filtered derivative's lead rises with T_d, peaks, and falls back (the D term tends
    # to the real constant N): search the rising branch only
    from scipy.optimize import minimize_scalar

    best = minimize_scalar(lambda x: -phase(math.exp(x) / wc), bounds=(-12.0, 8.0),
                           method="bounded", options={"xatol": 1e-10})
    td_hi = math.exp(best.x) / wc
    if need <= phase(0.0):
        td = 0.0
    elif need >= phase(td_hi) - 1e-12:
        raise DesignError(
            "pid",
            "crossover",
            f"= {wc:g} rad/s needs {math.degrees(need):.1f} deg of controller phase, more "
            f"than the filtered PID gives ({math.degrees(phase(td_hi)):.1f} deg): lower the "
            f"crossover or the phase-margin target",
        )
    else:
        td = brentq(lambda x: phase(x) - need, 0.0, td_hi, xtol=1e-14 / wc)
    kp = 1.0 / abs(c_norm(td) * pj)
    ki = kp / ti
    kd = kp * td
    tf = td / n_filt
    return kp, ki, kd, tf


def _grid_worst(design: Design, wheel: int, rec_k: dict[str, float], *, road: Any,
                v_ref: float, sched: tuple[float, float], delay: float, order: int,
                speeds: Sequence[float], fractions: Sequence[float]) -> WorstCase:
    peak = get_road(road).peak_slip
    best_pm = (math.inf, math.nan, math.nan)
    best_gm = (math.inf, math.nan, math.nan)
    stable = True
    n = 0
    skipped = 0
    for v in speeds:
        sig = _sigma(v, v_ref, sched)
        c = pid_tf(sig * rec_k["kp"], sig * rec_k["ki"], sig * rec_k["kd"], rec_k["tf"])
        for f in fractions:
            lam = f * peak
            try:
                pl = wheel_plant(design, wheel, speed=v, slip=lam, road=road, delay=delay,
                                 delay_order=order)
            except OperatingPointError:
                skipped += 1  # the brake cannot hold this slip (e.g. a lifting rear wheel)
                continue
            mg = loop_margins(c * pl.torque_tf)
            n += 1
            stable &= mg.stable
            pm = mg.phase_margin if mg.stable else -math.inf
            if pm < best_pm[0]:
                best_pm = (pm, v, lam)
            if mg.gain_margin_db < best_gm[0]:
                best_gm = (mg.gain_margin_db, v, lam)
    return WorstCase(best_pm[0], best_pm[1], best_pm[2], best_gm[0], best_gm[1], best_gm[2],
                     stable, n, skipped)


def design_pid(
    design: Design,
    *,
    road: str | Road | None = None,
    speed: float | None = None,
    slip_ref: float | None = None,
    crossover: float | None = None,
    phase_margin: float = DEFAULT_PHASE_MARGIN,
    integral_ratio: float = INTEGRAL_RATIO,
    derivative_filter: float = DERIVATIVE_FILTER,
    sample_time: float = SAMPLE_TIME,
    delay_order: int = 2,
    tracking_time: float = 0.0,
    engage: float = 0.0,
    accept_margins: bool = False,
    grid_speeds: Sequence[float] = GRID_SPEEDS,
    grid_fractions: Sequence[float] = GRID_FRACTIONS,
) -> PIDDesign:
    """Design a per-wheel PID slip controller on the linear slip model (module docstring).

    Parameters
    ----------
    design : Design
        Vehicle and brakes.
    road : str or Road, optional
        Design road (default: the design's road).
    speed : float, optional
        Design speed and schedule reference [m/s] (default 100 km/h).
    slip_ref : float, optional
        Design slip reference [-] (default 0.9 x the road's peak slip).
    crossover : float, optional
        Target gain crossover [rad/s] (default :data:`DEFAULT_CROSSOVER`).
    phase_margin : float
        Phase margin aimed for at the design point [deg].
    integral_ratio : float
        ``alpha``: ``T_i = alpha / w_c`` [-].
    derivative_filter : float
        ``N``: ``T_f = T_d / N`` [-].
    sample_time : float
        Controller sample time [s]; the loop delay is the ZOH's ``dt/2``.
    delay_order : int
        Padé order of the delay.
    tracking_time : float
        Back-calculation time ``T_t`` [s] (0: track in one sample).
    accept_margins : bool
        Return a design below PM 45 deg / GM 6 dB (at the design point or on the grid)
        instead of raising.
    grid_speeds, grid_fractions : sequence of float
        Margin grid: speeds [m/s] and slip references as fractions of the peak slip [-].

    Returns
    -------
    PIDDesign

    Raises
    ------
    DesignError
        Bad options, or margins below the spec (message: worst wheel, point and margins)
        unless ``accept_margins``.
    """
    rd = get_road(design.default_road if road is None else road)
    v_d = DEFAULT_SPEED if speed is None else _positive("speed", speed)
    wc = DEFAULT_CROSSOVER if crossover is None else _positive("crossover", crossover)
    lam_d = 0.9 * rd.peak_slip if slip_ref is None else _positive("slip_ref", slip_ref)
    if not lam_d < 1.0:
        raise DesignError("pid", "slip_ref", f"= {lam_d!r}: give a slip in (0, 1)")
    pm_t = _positive("phase_margin", phase_margin)
    alpha = _positive("integral_ratio", integral_ratio)
    n_filt = _positive("derivative_filter", derivative_filter)
    dt = _positive("sample_time", sample_time)
    if tracking_time < 0 or not math.isfinite(tracking_time):
        raise DesignError("pid", "tracking_time", f"= {tracking_time!r}: give a time >= 0 s")
    delay = 0.5 * dt
    n = design.vehicle.n_wheels
    out: dict[str, list[Any]] = {k: [] for k in
                                 ("kp", "ki", "kd", "tf", "kb", "cur", "mg", "worst")}
    for w in range(n):
        pl = wheel_plant(design, w, speed=v_d, slip=lam_d, road=rd, delay=delay,
                         delay_order=delay_order)
        kp, ki, kd, tf = _tune_wheel(pl.torque_tf, wc, pm_t, alpha, n_filt)
        mg = loop_margins(pid_tf(kp, ki, kd, tf) * pl.torque_tf)
        worst = _grid_worst(design, w, {"kp": kp, "ki": ki, "kd": kd, "tf": tf}, road=rd,
                            v_ref=v_d, sched=SCHEDULE_SPEED_RANGE, delay=delay,
                            order=delay_order, speeds=grid_speeds, fractions=grid_fractions)
        for key, val in zip(out, (kp, ki, kd, tf, pl.brake_gain, pl.current, mg, worst),
                            strict=True):
            out[key].append(val)
    rec = PIDDesign(
        design_name=design.name,
        road=rd.name,
        wheel_names=design.vehicle.wheel_names,
        speed=v_d,
        slip_ref=(lam_d,) * n,
        crossover=wc,
        sample_time=dt,
        delay_order=int(delay_order),
        kp=tuple(out["kp"]),
        ki=tuple(out["ki"]),
        kd=tuple(out["kd"]),
        tf=tuple(out["tf"]),
        tt=(float(tracking_time),) * n,
        brake_gain=tuple(out["kb"]),
        current=tuple(out["cur"]),
        margins=tuple(out["mg"]),
        worst=tuple(out["worst"]),
        phase_margin_target=pm_t,
        engage=float(engage),
    )
    if not accept_margins:
        check_margins("pid", rec.wheel_names, rec.margins, rec.worst)
    return rec


def check_margins(kind: str, wheel_names: Sequence[str], margins: Sequence[Margins],
                  worst: Sequence[WorstCase]) -> None:
    """Raise :class:`DesignError` if a wheel misses PM 45 deg / GM 6 dB (point or grid)."""
    for name, mg, wc in zip(wheel_names, margins, worst, strict=True):
        if not mg.meets():
            raise DesignError(
                kind,
                f"margins.{name}",
                f"at the design point PM = {mg.phase_margin:.1f} deg, GM = "
                f"{mg.gain_margin_db:.1f} dB (stable: {mg.stable}) miss the spec PM >= "
                f"{PM_MIN:g} deg, GM >= {GM_MIN_DB:g} dB: lower the crossover, or pass "
                "accept_margins=True (--accept-margins) to keep it",
            )
        if not wc.meets():
            raise DesignError(
                kind,
                f"worst_margins.{name}",
                f"over the grid PM = {wc.phase_margin:.1f} deg (v = {wc.pm_speed:.1f} m/s, "
                f"slip {wc.pm_slip:.3f}), GM = {wc.gain_margin_db:.1f} dB (v = "
                f"{wc.gm_speed:.1f} m/s, slip {wc.gm_slip:.3f}) miss the spec PM >= "
                f"{PM_MIN:g} deg, GM >= {GM_MIN_DB:g} dB: lower the crossover, or pass "
                "accept_margins=True (--accept-margins) to keep it",
            )


def pid_from_design(design: Design, rec: PIDDesign) -> Controller:
    """Build the :class:`Controller` of a :class:`PIDDesign` for ``design``."""
    n = design.vehicle.n_wheels
    if len(rec.kp) != n:
        raise DesignError(
            "pid", "wheels", f"the PID design has {len(rec.kp)} wheels, design "
            f"{design.name!r} has {n}",
        )
    gains = np.zeros((n, N_GAINS))
    for w in range(n):
        gains[w, G_KP] = rec.kp[w]
        gains[w, G_KI] = rec.ki[w]
        gains[w, G_KD] = rec.kd[w]
        gains[w, G_TF] = rec.tf[w]
        gains[w, G_TT] = rec.tt[w]
        gains[w, G_VREF] = rec.speed
        gains[w, G_VLO], gains[w, G_VHI] = rec.schedule_range
        gains[w, G_ENGAGE] = rec.engage
        gains[w, N_HEAD:] = brake_row(design, w)
    info = rec.as_dict()
    info["record"] = rec
    return Controller("pid", gains, np.zeros((n, N_STATE)), pid_kernel, info)


def pid_controller(
    design: Design,
    *,
    road: str | Road | None = None,
    speed: float | None = None,
    slip_ref: float | None = None,
    crossover: float | None = None,
    accept_margins: bool = False,
    design_file: str | None = None,
    **options: Any,
) -> Controller:
    """PID slip controller for ``design`` (registry factory ``"pid"``).

    Parameters
    ----------
    design : Design
    road, speed, slip_ref, crossover, accept_margins
        See :func:`design_pid`.
    design_file : str or path, optional
        Load the gains from a controller design file instead of designing
        (:func:`mrabs_ctrl.controllers.design_file.load_controller_design`).
    **options
        Further keywords of :func:`design_pid`.

    Returns
    -------
    Controller
        Name ``"pid"``; ``info`` holds the design record (``info["record"]``), the gains,
        the margins at the design point and the worst case over the grid.
    """
    if design_file is not None:
        from .design_file import load_controller_design

        return load_controller_design(design_file, design=design, expect="pid")
    rec = design_pid(design, road=road, speed=speed, slip_ref=slip_ref, crossover=crossover,
                     accept_margins=accept_margins, **options)
    return pid_from_design(design, rec)
