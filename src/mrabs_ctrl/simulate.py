"""The one sampled-data closed-loop simulator.

The nonlinear plant (:mod:`mrabs_ctrl.vehicle.core`) is integrated with RK4 at a fixed
``plant_step`` (default 0.1 ms); the controller runs every ``sample_time`` (default 1 ms)
with zero-order hold; the coil (or hydraulic) dynamics and the amplifier limits are always
in the loop; the driver's demand ramps to full in ``ramp_time`` and bounds every command
(ABS only reduces it; below ``abs_cutoff`` it holds). A stop runs until the body speed falls
below ``v_stop`` (docs/model.md#numerics, #sensing-and-timing, #metrics). :func:`simulate`
runs one stop and returns a frozen :class:`SimResult`; :func:`simulate_batch` runs many on
all cores (the compiled core releases the GIL).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from . import _simcore as core
from . import _simsteps as steps
from ._segments import pack_roads
from .brake import actuator_state
from .controllers.protocol import Controller
from .design.params import Design
from .errors import DesignError, InputError, SimulationError
from .pitchguard import G_CAPTIME, G_UNLOADTIME, N_GS, guard_of
from .scenario import Scenario, make_scenario
from .sensing import pack_sensing
from .sensing_layout import probe_deceleration
from .slipref_fit import pack_slipref
from .vehicle.core import VP_G, VP_SIN, state_size
from .vehicle.plant import PlantParams, pack_plant

__all__ = [
    "STATUS_NAMES",
    "Scenario",
    "SimResult",
    "SimulationError",
    "make_scenario",
    "simulate",
    "simulate_batch",
]

_STATE_QUANTITY = ("body speed v", "distance s")
STATUS_NAMES = {
    core.ST_STOPPED: "stopped",
    core.ST_TIMEOUT: "timeout",
    core.ST_PITCHOVER: "pitch_over",
}
"""How a run ended: ``"stopped"`` (below ``v_stop``), ``"timeout"`` (``t_max`` reached) or
``"pitch_over"`` (the motorcycle's CG passed over the front contact: not a stop)."""


@dataclass(frozen=True, eq=False)
class SimResult:
    """One simulated stop.

    Time series are sampled at the control rate (every ``record_every`` samples); per-wheel
    arrays have shape (n_samples, n_wheels), wheels in ``wheel_names`` order.

    Attributes
    ----------
    t, v, s : ndarray, shape (n,)
        Time [s], body speed [m/s], distance [m].
    v_est : ndarray, shape (n,)
        Body-speed signal the controllers saw [m/s]: the reference-speed estimate with
        ``sensing="realistic"``, the true speed ``v`` with ``"ideal"``.
    omega, omega_meas : ndarray, shape (n, n_wheels)
        True and measured wheel speed [rad/s].
    slip, slip_ref : ndarray, shape (n, n_wheels)
        Slip and the reference the controllers saw [-] (``slip_ref="adaptive"``: the
        online estimate of :mod:`mrabs_ctrl.slipref`).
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
    pitch : ndarray, shape (n,)
        Pitch angle of the motorcycle body about the front contact, rear up positive [rad]
        (0 while both wheels touch, and for the quarter car; docs/model.md#pitch).
    abs_active : ndarray of bool, shape (n,)
    segment : ndarray of int, shape (n,)
        Road segment in force.
    metrics : mapping
        See :func:`mrabs_ctrl.metrics.compute_metrics`.
    stopped : bool
        Reached ``v_stop`` within ``t_max`` (``status == "stopped"``).
    status : str
        ``"stopped"``, ``"timeout"`` or ``"pitch_over"`` (:data:`STATUS_NAMES`).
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
    v_est: np.ndarray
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
    pitch: np.ndarray
    abs_active: np.ndarray
    segment: np.ndarray
    metrics: Mapping[str, Any]
    stopped: bool
    status: str
    final_state: np.ndarray
    controller: str
    design: str
    wheel_names: tuple[str, ...]
    wheel_radius: tuple[float, ...]
    scenario: Scenario = field(repr=False)

    @property
    def x(self) -> np.ndarray:
        """Distance travelled [m] (alias of ``s``)."""
        return self.s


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
    sp: np.ndarray
    gp: np.ndarray
    srp: np.ndarray
    n_rec_max: int


def _prepare(design: Design, controller: Controller | str, scen: Scenario) -> _Prepared:
    ctrl = _resolve_controller(design, controller)
    plant = pack_plant(
        design, scen.roads[0], brake=scen.brake, v_eps=scen.v_eps, resistances=scen.resistances
    )
    n = plant.n_wheels
    roads = pack_roads(scen)
    seg_ref = np.ascontiguousarray(scen.slip_references(n))
    demand = np.array([scen.demand * wb.mr.driver.i_max for wb in design.brakes])
    x0 = np.zeros(state_size(n))
    x0[0] = scen.speed
    x0[2 : 2 + n] = (1.0 - scen.initial_slip) * scen.speed / plant.wp[:, 0]
    for w, wb in enumerate(design.brakes):
        i0 = scen.initial_current * wb.mr.driver.i_max
        x0[2 + n + w] = actuator_state(plant.bp, w, i0)
    n_sub = int(round(scen.sample_time / scen.plant_step))
    opts = np.zeros(core.N_OPTS)
    opts[core.O_DT] = scen.plant_step
    opts[core.O_NSUB] = n_sub
    opts[core.O_TMAX] = scen.t_max
    opts[core.O_VSTOP] = scen.v_stop
    opts[core.O_VCUT] = scen.abs_cutoff
    opts[core.O_RAMP] = scen.ramp_time
    realistic = scen.sensing == "realistic"
    # the plain encoder of the ideal sensing; the realistic one has its own rings
    opts[core.O_TEETH] = 0 if realistic else scen.encoder_teeth
    opts[core.O_REC] = scen.record_every
    opts[core.O_SEGMODE] = roads.mode
    opts[core.O_SLOPE] = max(r.max_slope for r in scen.roads)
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
    teeth = tuple(scen.encoder_teeth or w.teeth for w in design.vehicle.wheels)
    g = float(plant.vp[VP_G])
    sp = pack_sensing(
        scen.sensing,
        teeth,
        seed=scen.seed,
        jitter=scen.encoder_jitter,
        accel_bias=scen.accel_bias,
        accel_noise=scen.accel_noise,
        g=g,
        grade=math.asin(float(plant.vp[VP_SIN])),
        probe_decel=probe_deceleration(design, g) * ctrl.info.get("abs", True),  # none: no ECU
    )
    gp = guard_of(plant.vp, plant.wp, plant.bp, scen)
    return _Prepared(
        ctrl,
        plant,
        scen,
        roads.model,
        roads.params,
        roads.at,
        seg_ref,
        demand,
        x0,
        opts,
        noise,
        sp,
        gp,
        pack_slipref(scen.slip_ref_mode, scen.sample_time),
        n_rec_max,
    )


def _run(p: _Prepared) -> tuple[np.ndarray, np.ndarray, int, int, int, float, np.ndarray]:
    n = p.plant.n_wheels
    rec = np.empty((p.n_rec_max, steps.R_BASE + steps.R_PER_WHEEL * n))
    x = p.x0.copy()
    cstate = np.ascontiguousarray(p.ctrl.init())
    gs = np.zeros(N_GS)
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
        p.sp,
        p.gp,
        gs,
        p.srp,
        rec,
    )
    return rec, x, n_rec, status, bad, t_end, gs


def _finish(design: Design, p: _Prepared, out: tuple) -> SimResult:
    from .metrics import compute_metrics

    rec, x, n_rec, status, bad, t_end, gs = out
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
        elif bad == 5 + 2 * n:
            what = "pitch angle theta"
        elif bad == 6 + 2 * n:
            raise SimulationError(
                f"non-finite pitch rate theta_dot at t = {t_end:.6f} s (design {design.name!r}): "
                "the pitch dynamics about the front contact are ill-posed on this road "
                "(friction beyond the design check's); raise vehicle.geometry.pitch_inertia"
            )
        else:
            what = "an energy integral"
        raise SimulationError(
            f"non-finite {what} at t = {t_end:.6f} s (design {design.name!r}, "
            f"controller {p.ctrl.name!r}); check the design values and the controller gains"
        )
    r = rec[:n_rec]

    def wheel(ch: int) -> np.ndarray:
        cols = [steps.R_BASE + w * steps.R_PER_WHEEL + ch for w in range(n)]
        return r[:, cols]

    seg = r[:, steps.R_SEG].astype(np.int64)
    fzraw = r[:, steps.R_FZRAW] if n > 1 else np.full(n_rec, np.nan)
    res = dict(
        t=r[:, steps.R_T],
        v=r[:, steps.R_V],
        v_est=r[:, steps.R_VEST],
        s=r[:, steps.R_S],
        omega=wheel(steps.R_OMEGA),
        omega_meas=wheel(steps.R_OMEGA_MEAS),
        slip=wheel(steps.R_SLIP),
        slip_ref=wheel(steps.R_SLIPREF),
        i_cmd=wheel(steps.R_CMD),
        i=wheel(steps.R_ACT),
        T_b=wheel(steps.R_TB),
        Fz=wheel(steps.R_FZ),
        mu=wheel(steps.R_MU),
        rear_lift=r[:, steps.R_LIFT] > 0.5,
        rear_load_balance=fzraw,
        pitch=r[:, steps.R_PITCH],
        abs_active=r[:, steps.R_ACTIVE] > 0.5,
        segment=seg,
    )
    stopped = status == core.ST_STOPPED
    status_name = STATUS_NAMES[status]
    metrics = compute_metrics(
        res,
        final_state=x,
        t_end=t_end,
        stopped=stopped,
        status=status_name,
        plant=p.plant,
        scenario=p.scen,
        design=design,
        guard_times=(float(gs[G_CAPTIME]), float(gs[G_UNLOADTIME])),
    )
    for a in res.values():
        a.setflags(write=False)
    x.setflags(write=False)
    return SimResult(
        **res,
        metrics=MappingProxyType(metrics),
        stopped=stopped,
        status=status_name,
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
    controller: Controller | str | Sequence[Controller | str],
    scenarios: Sequence[Mapping[str, Any]],
    *,
    workers: int | None = None,
) -> list[SimResult]:
    """Simulate many stops across the machine's cores.

    Parameters
    ----------
    design : Design
    controller : Controller or str, or a list or tuple of them
        One controller shared by every stop (each stop starts from the controller's initial
        state), or one per stop, in the order of ``scenarios``.
    scenarios : sequence of mapping
        Keyword arguments of :func:`make_scenario`, one mapping per stop.
    workers : int, optional
        Threads (default: the number of cores). The compiled core releases the GIL.

    Returns
    -------
    list of SimResult
        In the order of ``scenarios``; equal to a loop of :func:`simulate`.

    Raises
    ------
    InputError
        A list of controllers whose length differs from that of ``scenarios``.
    """
    if isinstance(controller, (list, tuple)):
        if len(controller) != len(scenarios):
            raise InputError(
                f"simulate_batch got {len(controller)} controllers for {len(scenarios)} "
                "scenarios: give one controller, or one per scenario"
            )
        ctrls = [_resolve_controller(design, c) for c in controller]
    else:
        ctrls = [_resolve_controller(design, controller)] * len(scenarios)
    prepared = [
        _prepare(design, c, make_scenario(design, **dict(s)))
        for c, s in zip(ctrls, scenarios, strict=True)
    ]
    n_workers = min(workers or os.cpu_count() or 1, len(prepared))

    def one(p: _Prepared) -> SimResult:
        return _finish(design, p, _run(p))

    if n_workers <= 1:
        return [one(p) for p in prepared]
    with ThreadPoolExecutor(n_workers) as pool:
        return list(pool.map(one, prepared))
