"""The one sampled-data closed-loop simulator (SPEC §1, §6, §7).

The nonlinear plant (:mod:`mrabs_ctrl.vehicle.core`) is integrated with RK4 at a fixed
``plant_step`` (default 0.1 ms); the controller runs every ``sample_time`` (default 1 ms)
with zero-order hold. The coil (or hydraulic) dynamics and the amplifier limits are always
in the loop; the driver's demand ramps to full in ``ramp_time`` and bounds every command
(ABS can only reduce it); below ``abs_cutoff`` the driver's demand holds. A stop runs until
the body speed falls below ``v_stop`` and reports the full stopping distance.

:func:`simulate` runs one stop and returns a frozen :class:`SimResult`;
:func:`simulate_batch` runs many on all cores (the compiled core releases the GIL).
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from . import _simcore as core
from .brake import pressure_command
from .controllers.protocol import Controller
from .design.load import DesignError
from .design.params import Design, G
from .tyre import Road, get_road
from .vehicle.core import state_size
from .vehicle.plant import DEFAULT_V_EPS, PlantParams, pack_plant

__all__ = [
    "Scenario",
    "SimResult",
    "SimulationError",
    "make_scenario",
    "simulate",
    "simulate_batch",
]

DEFAULT_SPEED = 100.0 / 3.6
"""Initial speed of a stop, 100 km/h [m/s]."""
CHANGE_MODES = {"position": 1, "time": 2, "speed": 3}
_STATE_QUANTITY = ("body speed v", "distance s")


class SimulationError(RuntimeError):
    """The simulation produced a non-finite value (message: time and quantity)."""


@dataclass(frozen=True)
class Scenario:
    """A validated stop scenario (build it with :func:`make_scenario`).

    Attributes
    ----------
    speed : float
        Initial speed [m/s].
    roads : tuple of Road
        Road in force from the start, then after each change.
    change_at : tuple of float
        Switch points, one per change: position [m], time [s] or speed [m/s].
    change_by : str
        ``"position"``, ``"time"`` or ``"speed"`` (speed falling below the value).
    brake : str
        ``"mr"`` or ``"hydraulic"``.
    plant_step, sample_time : float
        RK4 step and controller sample time [s].
    t_max : float
        Time limit [s].
    v_stop : float
        The stop ends below this speed [m/s].
    abs_cutoff : float
        ABS hands back to the driver's demand below this speed [m/s].
    ramp_time : float
        Driver demand ramp to full [s] (0: a step).
    demand : float
        Driver's final demand as a fraction of each wheel's I_max [-].
    slip_ref : tuple of float or None
        Fixed slip reference per wheel; ``None``: ``slip_ref_fraction`` of the road's peak.
    slip_ref_fraction : float
        Fraction of the road's peak slip used as the reference [-].
    encoder_teeth : int
        Teeth of the wheel-speed encoder (0: ideal sensor).
    wheel_speed_noise : float
        Standard deviation of additive wheel-speed noise [rad/s].
    seed : int
        Seed of the noise generator.
    record_every : int
        Record one sample every so many control samples.
    resistances : bool
        ``False`` removes rolling resistance, aero drag and grade.
    v_eps : float
        Slip denominator floor [m/s].
    initial_slip : float
        Slip of every wheel at the start [-] (0: free rolling, 1: locked).
    initial_current : float
        Actuator state at the start as a fraction of full braking [-] (coil current
        ``fraction * I_max``; hydraulic pressure of the same static torque).
    slip_ref_step : (float, float) or None
        ``(time [s], size [-])``: a step added to the slip reference from that time on.
    """

    speed: float
    roads: tuple[Road, ...]
    change_at: tuple[float, ...]
    change_by: str
    brake: str
    plant_step: float
    sample_time: float
    t_max: float
    v_stop: float
    abs_cutoff: float
    ramp_time: float
    demand: float
    slip_ref: tuple[float, ...] | None
    slip_ref_fraction: float
    encoder_teeth: int
    wheel_speed_noise: float
    seed: int
    record_every: int
    resistances: bool
    v_eps: float
    initial_slip: float
    initial_current: float
    slip_ref_step: tuple[float, float] | None

    def slip_references(self, n_wheels: int) -> np.ndarray:
        """Slip reference per road segment and wheel, shape (n_roads, n_wheels)."""
        if self.slip_ref is not None:
            return np.tile(np.asarray(self.slip_ref, dtype=float), (len(self.roads), 1))
        peaks = np.array([r.peak_slip for r in self.roads])
        return np.repeat((self.slip_ref_fraction * peaks)[:, None], n_wheels, axis=1)


def _bad(field_name: str, value: Any, allowed: str) -> DesignError:
    return DesignError("scenario", field_name, f"= {value!r} is not allowed: {allowed}")


def _finite(name: str, value: Any, *, lo: float | None = None, lo_open: bool = True) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise _bad(name, value, "give a number") from None
    if not math.isfinite(x):
        raise _bad(name, value, "give a finite number")
    if lo is not None and (x <= lo if lo_open else x < lo):
        raise _bad(name, value, f"must be {'>' if lo_open else '>='} {lo}")
    return x


def make_scenario(
    design: Design,
    *,
    road: str | Road | None = None,
    speed: float = DEFAULT_SPEED,
    road_changes: Sequence[tuple[float, str | Road]] = (),
    change_by: str = "position",
    brake: str | None = None,
    plant_step: float = 1e-4,
    sample_time: float = 1e-3,
    t_max: float | None = None,
    v_stop: float = 0.1,
    abs_cutoff: float = 2.0,
    ramp_time: float = 0.2,
    demand: float = 1.0,
    slip_ref: float | Sequence[float] | None = None,
    slip_ref_fraction: float = 0.9,
    encoder_teeth: int = 0,
    wheel_speed_noise: float = 0.0,
    seed: int = 0,
    record_every: int = 1,
    resistances: bool = True,
    v_eps: float = DEFAULT_V_EPS,
    initial_slip: float = 0.0,
    initial_current: float = 0.0,
    slip_ref_step: tuple[float, float] | None = None,
) -> Scenario:
    """Validate a scenario; every problem raises :class:`~mrabs_ctrl.DesignError` up front.

    Parameters are those of :class:`Scenario`; ``road`` defaults to the design's road,
    ``brake`` to the design's brake, ``t_max`` to three times the locked-wheel stopping
    time on the slipperiest road plus 10 s.
    """
    v0 = _finite("speed", speed, lo=0.0)
    try:
        roads = [get_road(design.default_road if road is None else road)]
        at = []
        for item in road_changes:
            if not (isinstance(item, Sequence) and len(item) == 2):
                raise _bad("road_changes", item, "give (switch point, road) pairs")
            at.append(_finite("road_changes switch point", item[0], lo=0.0, lo_open=False))
            roads.append(get_road(item[1]))
    except ValueError as exc:
        if isinstance(exc, DesignError):
            raise
        raise DesignError("scenario", "road", str(exc)) from None
    if change_by not in CHANGE_MODES:
        raise _bad("change_by", change_by, f"choose one of {', '.join(CHANGE_MODES)}")
    pairs = list(itertools.pairwise(at))
    if change_by == "speed" and any(b >= a for a, b in pairs):
        raise _bad("road_changes", at, "speed switch points must decrease")
    if change_by != "speed" and any(b <= a for a, b in pairs):
        raise _bad("road_changes", at, f"{change_by} switch points must increase")
    kind = design.brake if brake is None else brake
    if kind not in ("mr", "hydraulic"):
        raise _bad("brake", kind, "choose 'mr' or 'hydraulic'")
    dt = _finite("plant_step", plant_step, lo=0.0)
    ts = _finite("sample_time", sample_time, lo=0.0)
    ratio = ts / dt
    if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
        raise _bad(
            "sample_time",
            ts,
            f"must be a whole multiple of plant_step = {dt} s (ratio {ratio:.6g})",
        )
    v_stop = _finite("v_stop", v_stop, lo=0.0)
    if v_stop >= v0:
        raise _bad("v_stop", v_stop, f"must be below the initial speed {v0} m/s")
    cut = _finite("abs_cutoff", abs_cutoff, lo=0.0, lo_open=False)
    ramp = _finite("ramp_time", ramp_time, lo=0.0, lo_open=False)
    dem = _finite("demand", demand, lo=0.0)
    if dem > 1.0:
        raise _bad("demand", dem, "is a fraction of I_max: must be in (0, 1]")
    n = design.vehicle.n_wheels
    ref: tuple[float, ...] | None = None
    if slip_ref is not None:
        vals = np.broadcast_to(np.asarray(slip_ref, dtype=float), (n,))
        if not np.all((vals > 0) & (vals < 1)):
            raise _bad("slip_ref", slip_ref, "slip references must be in (0, 1)")
        ref = tuple(float(x) for x in vals)
    frac = _finite("slip_ref_fraction", slip_ref_fraction, lo=0.0)
    if frac > 1.5:
        raise _bad("slip_ref_fraction", frac, "must be in (0, 1.5]")
    teeth = int(encoder_teeth)
    if teeth < 0 or teeth != encoder_teeth:
        raise _bad("encoder_teeth", encoder_teeth, "give a whole number >= 0")
    noise = _finite("wheel_speed_noise", wheel_speed_noise, lo=0.0, lo_open=False)
    rec = int(record_every)
    if rec < 1 or rec != record_every:
        raise _bad("record_every", record_every, "give a whole number >= 1")
    v_eps = _finite("v_eps", v_eps, lo=0.0)
    lam0 = _finite("initial_slip", initial_slip, lo=0.0, lo_open=False)
    if lam0 > 1.0:
        raise _bad("initial_slip", lam0, "must be in [0, 1]")
    i0 = _finite("initial_current", initial_current, lo=0.0, lo_open=False)
    if i0 > 1.0:
        raise _bad("initial_current", i0, "is a fraction of full braking: must be in [0, 1]")
    step: tuple[float, float] | None = None
    if slip_ref_step is not None:
        if not (isinstance(slip_ref_step, Sequence) and len(slip_ref_step) == 2):
            raise _bad("slip_ref_step", slip_ref_step, "give (time [s], size [-])")
        step = (
            _finite("slip_ref_step time", slip_ref_step[0], lo=0.0, lo_open=False),
            _finite("slip_ref_step size", slip_ref_step[1]),
        )
    if t_max is None:
        mu_min = min(min(r.locked_mu, r.peak_mu) for r in roads)
        if mu_min <= 0:
            raise _bad("road", roads[0].name, "friction must be positive")
        t_lim = 10.0 + 3.0 * v0 / (G * mu_min)
    else:
        t_lim = _finite("t_max", t_max, lo=0.0)
    return Scenario(
        speed=v0,
        roads=tuple(roads),
        change_at=tuple(at),
        change_by=change_by,
        brake=kind,
        plant_step=dt,
        sample_time=ts,
        t_max=t_lim,
        v_stop=v_stop,
        abs_cutoff=cut,
        ramp_time=ramp,
        demand=dem,
        slip_ref=ref,
        slip_ref_fraction=frac,
        encoder_teeth=teeth,
        wheel_speed_noise=noise,
        seed=int(seed),
        record_every=rec,
        resistances=bool(resistances),
        v_eps=v_eps,
        initial_slip=lam0,
        initial_current=i0,
        slip_ref_step=step,
    )


@dataclass(frozen=True, eq=False)
class SimResult:
    """One simulated stop.

    Time series are sampled at the control rate (every ``record_every`` samples); per-wheel
    arrays have shape (n_samples, n_wheels), wheels in ``wheel_names`` order.

    Attributes
    ----------
    t, v, s : ndarray, shape (n,)
        Time [s], body speed [m/s], distance [m].
    omega, omega_meas : ndarray, shape (n, n_wheels)
        True and measured wheel speed [rad/s].
    slip, slip_ref : ndarray, shape (n, n_wheels)
        Slip and its reference [-].
    i_cmd : ndarray, shape (n, n_wheels)
        Command after the demand cap [A].
    i : ndarray, shape (n, n_wheels)
        Actuator state: coil current [A] (MR) or line pressure [Pa] (hydraulic).
    T_b, Fz, mu : ndarray, shape (n, n_wheels)
        Brake torque [N m], normal load [N], friction coefficient [-].
    rear_lift : ndarray of bool, shape (n,)
        Rear wheel lifted (the balance gave a negative rear load).
    rear_load_balance : ndarray, shape (n,)
        Rear load from the quasi-static balance before lift handling [N] (NaN: quarter car).
    abs_active : ndarray of bool, shape (n,)
    segment : ndarray of int, shape (n,)
        Road segment in force.
    metrics : mapping
        See :func:`mrabs_ctrl.metrics.compute_metrics`.
    stopped : bool
        Reached ``v_stop`` within ``t_max``.
    final_state : ndarray
        Plant state at the end (layout of :mod:`mrabs_ctrl.vehicle.core`).
    controller, design : str
        Names.
    wheel_names : tuple of str
    wheel_radius : tuple of float
        Rolling radius per wheel [m].
    scenario : Scenario
    """

    t: np.ndarray
    v: np.ndarray
    s: np.ndarray
    omega: np.ndarray
    omega_meas: np.ndarray
    slip: np.ndarray
    slip_ref: np.ndarray
    i_cmd: np.ndarray
    i: np.ndarray
    T_b: np.ndarray
    Fz: np.ndarray
    mu: np.ndarray
    rear_lift: np.ndarray
    rear_load_balance: np.ndarray
    abs_active: np.ndarray
    segment: np.ndarray
    metrics: Mapping[str, Any]
    stopped: bool
    final_state: np.ndarray
    controller: str
    design: str
    wheel_names: tuple[str, ...]
    wheel_radius: tuple[float, ...]
    scenario: Scenario = field(repr=False)


def _resolve_controller(design: Design, controller: Controller | str) -> Controller:
    if isinstance(controller, Controller):
        if controller.n_wheels != design.vehicle.n_wheels:
            raise DesignError(
                "scenario",
                "controller",
                f"{controller.name!r} has {controller.n_wheels} wheel rows but design "
                f"{design.name!r} has {design.vehicle.n_wheels} wheels",
            )
        return controller
    from .controllers import make_controller

    return make_controller(str(controller), design)


@dataclass(frozen=True, eq=False)
class _Prepared:
    ctrl: Controller
    plant: PlantParams
    scen: Scenario
    seg_model: np.ndarray
    seg_p: np.ndarray
    seg_at: np.ndarray
    seg_ref: np.ndarray
    demand: np.ndarray
    x0: np.ndarray
    opts: np.ndarray
    noise: np.ndarray
    n_rec_max: int


def _prepare(design: Design, controller: Controller | str, scen: Scenario) -> _Prepared:
    ctrl = _resolve_controller(design, controller)
    plant = pack_plant(
        design, scen.roads[0], brake=scen.brake, v_eps=scen.v_eps, resistances=scen.resistances
    )
    n = plant.n_wheels
    n_p = max(r.params.size for r in scen.roads)
    seg_p = np.zeros((len(scen.roads), n_p))
    for k, r in enumerate(scen.roads):
        seg_p[k, : r.params.size] = r.params
    seg_model = np.array([r.model for r in scen.roads], dtype=np.int64)
    seg_at = np.array((0.0, *scen.change_at))
    seg_ref = np.ascontiguousarray(scen.slip_references(n))
    demand = np.array([scen.demand * wb.mr.coil.i_max for wb in design.brakes])
    x0 = np.zeros(state_size(n))
    x0[0] = scen.speed
    x0[2 : 2 + n] = (1.0 - scen.initial_slip) * scen.speed / plant.wp[:, 0]
    for w, wb in enumerate(design.brakes):
        i0 = scen.initial_current * wb.mr.coil.i_max
        x0[2 + n + w] = i0 if scen.brake == "mr" else pressure_command(plant.bp, w, i0)
    n_sub = int(round(scen.sample_time / scen.plant_step))
    opts = np.zeros(core.N_OPTS)
    opts[core.O_DT] = scen.plant_step
    opts[core.O_NSUB] = n_sub
    opts[core.O_TMAX] = scen.t_max
    opts[core.O_VSTOP] = scen.v_stop
    opts[core.O_VCUT] = scen.abs_cutoff
    opts[core.O_RAMP] = scen.ramp_time
    opts[core.O_TEETH] = scen.encoder_teeth
    opts[core.O_REC] = scen.record_every
    opts[core.O_SEGMODE] = CHANGE_MODES[scen.change_by] if scen.change_at else 0
    opts[core.O_REFSTEP_T] = math.inf if scen.slip_ref_step is None else scen.slip_ref_step[0]
    opts[core.O_REFSTEP] = 0.0 if scen.slip_ref_step is None else scen.slip_ref_step[1]
    n_samples = int(scen.t_max / scen.sample_time) + 2
    if scen.wheel_speed_noise > 0:
        opts[core.O_NOISE] = 1.0
        rng = np.random.default_rng(scen.seed)
        noise = rng.normal(0.0, scen.wheel_speed_noise, size=(n_samples, n))
    else:
        noise = np.zeros((1, n))
    n_rec_max = n_samples // scen.record_every + 2
    return _Prepared(
        ctrl, plant, scen, seg_model, seg_p, seg_at, seg_ref, demand, x0, opts, noise, n_rec_max
    )


def _run(p: _Prepared) -> tuple[np.ndarray, np.ndarray, int, int, int, float]:
    n = p.plant.n_wheels
    rec = np.empty((p.n_rec_max, core.R_BASE + core.R_PER_WHEEL * n))
    x = p.x0.copy()
    cstate = np.ascontiguousarray(p.ctrl.init())
    n_rec, status, bad, t_end = core.run_stop(
        p.ctrl.kernel,
        p.ctrl.gains,
        cstate,
        p.plant.vp,
        p.plant.wp,
        p.plant.bp,
        p.seg_model,
        p.seg_p,
        p.seg_at,
        p.seg_ref,
        p.demand,
        x,
        p.opts,
        p.noise,
        rec,
    )
    return rec, x, n_rec, status, bad, t_end


def _finish(design: Design, p: _Prepared, out: tuple) -> SimResult:
    from .metrics import compute_metrics

    rec, x, n_rec, status, bad, t_end = out
    n = p.plant.n_wheels
    names = p.plant.wheel_names
    if status == core.ST_NONFINITE:
        if bad <= -2:
            what = f"the {p.ctrl.name!r} controller's command for wheel {names[-2 - bad]!r}"
        elif bad < 2:
            what = _STATE_QUANTITY[bad]
        elif bad < 2 + n:
            what = f"wheel speed omega_{names[bad - 2]}"
        elif bad < 2 + 2 * n:
            what = f"actuator state of wheel {names[bad - 2 - n]}"
        else:
            what = "an energy integral"
        raise SimulationError(
            f"non-finite {what} at t = {t_end:.6f} s (design {design.name!r}, "
            f"controller {p.ctrl.name!r}); check the design values and the controller gains"
        )
    r = rec[:n_rec]

    def wheel(ch: int) -> np.ndarray:
        cols = [core.R_BASE + w * core.R_PER_WHEEL + ch for w in range(n)]
        return r[:, cols]

    seg = r[:, core.R_SEG].astype(np.int64)
    fzraw = r[:, core.R_FZRAW] if n > 1 else np.full(n_rec, np.nan)
    res = dict(
        t=r[:, core.R_T],
        v=r[:, core.R_V],
        s=r[:, core.R_S],
        omega=wheel(core.R_OMEGA),
        omega_meas=wheel(core.R_OMEGA_MEAS),
        slip=wheel(core.R_SLIP),
        slip_ref=p.seg_ref[seg]
        + np.where(r[:, core.R_T] >= p.opts[core.O_REFSTEP_T], p.opts[core.O_REFSTEP], 0.0)[
            :, None
        ],
        i_cmd=wheel(core.R_CMD),
        i=wheel(core.R_ACT),
        T_b=wheel(core.R_TB),
        Fz=wheel(core.R_FZ),
        mu=wheel(core.R_MU),
        rear_lift=r[:, core.R_LIFT] > 0.5,
        rear_load_balance=fzraw,
        abs_active=r[:, core.R_ACTIVE] > 0.5,
        segment=seg,
    )
    stopped = status == core.ST_STOPPED
    metrics = compute_metrics(
        res,
        final_state=x,
        t_end=t_end,
        stopped=stopped,
        plant=p.plant,
        scenario=p.scen,
        design=design,
    )
    for a in res.values():
        a.setflags(write=False)
    x.setflags(write=False)
    return SimResult(
        **res,
        metrics=MappingProxyType(metrics),
        stopped=stopped,
        final_state=x,
        controller=p.ctrl.name,
        design=design.name,
        wheel_names=names,
        wheel_radius=tuple(float(r) for r in p.plant.wp[:, 0]),
        scenario=p.scen,
    )


def simulate(design: Design, controller: Controller | str = "none", **scenario: Any) -> SimResult:
    """Simulate one stop in closed loop.

    Parameters
    ----------
    design : Design
        The vehicle and its brakes.
    controller : Controller or str
        A controller, or a registry name (``"none"``, ``"constant"``, ...) built with its
        default options for this design.
    **scenario
        Keyword arguments of :func:`make_scenario` (``road``, ``speed``, ``road_changes``,
        ``change_by``, ``brake``, ``plant_step``, ``sample_time``, ...).

    Returns
    -------
    SimResult

    Raises
    ------
    DesignError
        Invalid scenario, before any work.
    SimulationError
        A non-finite value arose in the state (names the time and the quantity).
    """
    scen = make_scenario(design, **scenario)
    p = _prepare(design, controller, scen)
    return _finish(design, p, _run(p))


def simulate_batch(
    design: Design,
    controller: Controller | str,
    scenarios: Sequence[Mapping[str, Any]],
    *,
    workers: int | None = None,
) -> list[SimResult]:
    """Simulate many stops across the machine's cores.

    Parameters
    ----------
    design : Design
    controller : Controller or str
        Shared by every stop (each stop starts from the controller's initial state).
    scenarios : sequence of mapping
        Keyword arguments of :func:`make_scenario`, one mapping per stop.
    workers : int, optional
        Threads (default: the number of cores). The compiled core releases the GIL.

    Returns
    -------
    list of SimResult
        In the order of ``scenarios``; equal to a loop of :func:`simulate`.
    """
    ctrl = _resolve_controller(design, controller)
    prepared = [_prepare(design, ctrl, make_scenario(design, **dict(s))) for s in scenarios]
    n_workers = workers or os.cpu_count() or 1

    def one(p: _Prepared) -> SimResult:
        return _finish(design, p, _run(p))

    if n_workers <= 1 or len(prepared) <= 1:
        return [one(p) for p in prepared]
    with ThreadPoolExecutor(n_workers) as pool:
        return list(pool.map(one, prepared))
