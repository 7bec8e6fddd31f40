"""Stop scenarios: the validated inputs of one simulated stop (docs/model.md#signals-and-slip,
#tyre-road-friction, #sensing-and-timing).

:func:`make_scenario` checks every scenario option up front (each problem raises a
:class:`~mrabs_ctrl.DesignError` naming the option and what is allowed) and returns a frozen
:class:`Scenario`: initial speed, roads and their switch points, brake, step sizes, driver
demand, slip reference, sensor model and start state. :func:`mrabs_ctrl.simulate.simulate`
builds one from its keyword arguments.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .design.params import Design, G
from .errors import DesignError
from .pitchguard import GUARD_MODES
from .scenario_checks import (
    MAX_ACCEL_BIAS,
    MAX_ACCEL_NOISE,
    MAX_EDGE_JITTER,
    MAX_ENCODER_TEETH,
    MAX_NOISE,
    MAX_ROAD_CHANGES,
    MAX_SAMPLE_TIME,
    MAX_V_EPS,
    _actuator_time_constant,
    _bad,
    _check_work,
    _finite,
    _whole,
)
from .sensing_layout import ACCEL_BIAS, ACCEL_NOISE, EDGE_JITTER, SENSING_MODES
from .slipref_fit import REF_INITIAL, SLIP_REF_MODES
from .tyre import MAX_SPEED, ROADS, Road, get_road
from .vehicle.plant import DEFAULT_V_EPS

__all__ = [
    "CHANGE_MODES",
    "DEFAULT_SPEED",
    "Scenario",
    "make_scenario",
]

DEFAULT_SPEED = 100.0 / 3.6
"""Initial speed of a stop, 100 km/h [m/s]."""
CHANGE_MODES = {"position": 1, "time": 2, "speed": 3}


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
        Fixed slip reference per wheel; ``None``: set by ``slip_ref_mode``.
    slip_ref_fraction : float
        Fraction of the road's peak slip used as the reference [-].
    encoder_teeth : int
        Teeth of the wheel-speed encoder. Ideal sensing: 0 (the default) gives the true
        wheel speed, more the plain encoder of docs/model.md#sensing-and-timing; realistic
        sensing: 0 takes each wheel's ``encoder_teeth`` from the design, more overrides it.
    wheel_speed_noise : float
        Standard deviation of additive wheel-speed noise [rad/s], added to the controllers'
        wheel-speed input (either sensing; the realistic estimator reads the encoders).
    seed : int
        Seed of the noise generators (wheel-speed noise, edge jitter, accelerometer).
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
    sensing : str
        ``"ideal"``: the controllers see the true body speed (and the true, or
        ``encoder_teeth``-encoder, wheel speeds); ``"realistic"``: toothed-ring encoders, an
        accelerometer and a reference-speed estimate (:mod:`mrabs_ctrl.sensing`), from which
        slip, wheel deceleration and ABS engagement are computed.
    encoder_jitter : float
        Realistic sensing: edge angle jitter, standard deviation as a fraction of a tooth
        pitch [-].
    accel_bias : float
        Realistic sensing: accelerometer residual bias [m/s^2] (deceleration positive).
    accel_noise : float
        Realistic sensing: accelerometer noise per control sample, std [m/s^2].
    pitch_protection : str
        ``"on"``: the front brake's demand cap keeps the sensed deceleration below the
        rear-lift limit (:mod:`mrabs_ctrl.pitchguard`); ``"off"``: no limit. Resolved from
        ``None``: on for a motorcycle, off for the quarter car (where it changes nothing).
    combined_braking : str
        ``"on"``: the driver's demand is shared front/rear by the estimated load transfer
        (:mod:`mrabs_ctrl.pitchguard`); ``"off"``: each wheel gets its own demand. Resolved
        from ``None``: the same as ``pitch_protection``.
    pitch_rate_sensor : bool
        A pitch-rate sensor is fitted and feeds the pitch protection (default ``False``).
    slip_ref_mode : str
        ``"oracle"``: ``slip_ref_fraction`` of the true road's peak slip, jumping with the road
        (validation only: an ECU never knows the road); ``"adaptive"``: the online estimate of
        the friction curve's peak (:mod:`mrabs_ctrl.slipref`,
        docs/model.md#road-adaptive-slip-reference); ``"fixed"``: ``slip_ref``.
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
    sensing: str
    encoder_jitter: float
    accel_bias: float
    accel_noise: float
    pitch_protection: str = "off"
    combined_braking: str = "off"
    pitch_rate_sensor: bool = False
    slip_ref_mode: str = "oracle"

    def slip_references(self, n_wheels: int) -> np.ndarray:
        """Slip reference per road segment and wheel, shape (n_roads, n_wheels) (adaptive:
        the estimator's initial reference, which the simulator replaces by the estimate)."""
        if self.slip_ref_mode == "adaptive":
            return np.full((len(self.roads), n_wheels), REF_INITIAL)
        if self.slip_ref is not None:
            return np.tile(np.asarray(self.slip_ref, dtype=float), (len(self.roads), 1))
        peaks = np.array([r.peak_slip for r in self.roads])
        return np.repeat((self.slip_ref_fraction * peaks)[:, None], n_wheels, axis=1)


def _road(value: Any, field_name: str) -> Road:
    if not isinstance(value, (str, Road)):
        raise _bad(field_name, value, f"give a road preset name ({', '.join(ROADS)}) or a Road")
    return get_road(value, source="scenario")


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
    slip_ref: str | float | Sequence[float] | None = "oracle",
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
    sensing: str = "ideal",
    encoder_jitter: float = EDGE_JITTER,
    accel_bias: float = ACCEL_BIAS,
    accel_noise: float = ACCEL_NOISE,
    pitch_protection: str | None = None,
    combined_braking: str | None = None,
    pitch_rate_sensor: bool = False,
) -> Scenario:
    """Validate a scenario; every problem raises :class:`~mrabs_ctrl.DesignError` up front.

    Parameters are those of :class:`Scenario`; ``road`` defaults to the design's road,
    ``brake`` to the design's brake, ``pitch_protection`` to ``"on"`` for a motorcycle
    (``"off"`` for the quarter car), ``combined_braking`` to ``pitch_protection``,
    ``t_max`` to three times the locked-wheel stopping time on the slipperiest road plus
    10 s.

    Besides each value's type and range (``speed <=`` :data:`~mrabs_ctrl.tyre.MAX_SPEED`,
    ``plant_step`` at most :data:`MAX_SAMPLE_TIME` and the fastest actuator time constant,
    ``sample_time`` a whole multiple of it, ...), the work of the stop is bounded before it
    starts (:func:`estimate_work`): at most :data:`MAX_PLANT_STEPS` RK4 steps and
    :data:`MAX_MEMORY` bytes up to ``t_max``.

    Raises
    ------
    DesignError
        Naming ``"scenario"``, the option, its value, what is allowed and the fix.
    """
    if not isinstance(design, Design):
        raise DesignError(
            "scenario",
            "design",
            f"is a {type(design).__name__}: give a Design (mrabs_ctrl.load_design)",
        )
    v0 = _finite("speed", speed, lo=0.0, unit="m/s")
    if v0 > MAX_SPEED:
        raise _bad(
            "speed",
            v0,
            f"must be <= {MAX_SPEED:g} m/s ({MAX_SPEED * 3.6:g} km/h), the limit of the "
            "tyre and resistance models; give the speed in m/s (100 km/h = 27.8 m/s)",
            "m/s",
        )
    roads = [_road(design.default_road if road is None else road, "road")]
    at = []
    if isinstance(road_changes, (str, bytes)) or not isinstance(road_changes, Sequence):
        raise _bad("road_changes", road_changes, "give a sequence of (switch point, road) pairs")
    if len(road_changes) > MAX_ROAD_CHANGES:
        raise _bad(
            "road_changes",
            f"{len(road_changes)} changes",
            f"give at most {MAX_ROAD_CHANGES} road changes",
        )
    for item in road_changes:
        if isinstance(item, (str, bytes)) or not (isinstance(item, Sequence) and len(item) == 2):
            raise _bad("road_changes", item, "give (switch point, road) pairs")
        at.append(_finite("road_changes switch point", item[0], lo=0.0, lo_open=False))
        roads.append(_road(item[1], "road_changes"))
    if not isinstance(change_by, str) or change_by not in CHANGE_MODES:
        raise _bad("change_by", change_by, f"choose one of {', '.join(CHANGE_MODES)}")
    pairs = list(itertools.pairwise(at))
    if change_by == "speed" and any(b >= a for a, b in pairs):
        raise _bad("road_changes", at, "speed switch points must decrease")
    if change_by != "speed" and any(b <= a for a, b in pairs):
        raise _bad("road_changes", at, f"{change_by} switch points must increase")
    kind = design.brake if brake is None else brake
    if not isinstance(kind, str) or kind not in ("mr", "hydraulic"):
        raise _bad("brake", kind, "choose 'mr' or 'hydraulic'")
    slow = "ABS controllers sample every 1-10 ms"
    ts = _finite("sample_time", sample_time, lo=0.0, hi=MAX_SAMPLE_TIME, unit="s", why=slow)
    tau = _actuator_time_constant(design, kind)
    dt = _finite("plant_step", plant_step, lo=0.0, hi=MAX_SAMPLE_TIME, unit="s", why=slow)
    if dt > tau:
        raise _bad(
            "plant_step",
            dt,
            f"must be <= {tau:.3g} s, the fastest {kind} actuator time constant of this "
            "design (RK4 is unstable past 2.8 time constants): lower plant_step",
            "s",
        )
    if ts < dt * (1.0 - 1e-9):
        raise _bad(
            "sample_time",
            ts,
            f"must be >= plant_step = {dt:g} s (the controller runs every whole number of "
            "plant steps): raise sample_time or lower plant_step",
            "s",
        )
    ratio = ts / dt
    if abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise _bad(
            "sample_time",
            ts,
            f"must be a whole multiple of plant_step = {dt:g} s (ratio {ratio:.6g}): "
            f"e.g. sample_time = {max(round(ratio), 1) * dt:g} s",
            "s",
        )
    v_stop = _finite("v_stop", v_stop, lo=0.0, unit="m/s")
    if v_stop >= v0:
        raise _bad("v_stop", v_stop, f"must be below the initial speed {v0} m/s", "m/s")
    cut = _finite("abs_cutoff", abs_cutoff, lo=0.0, lo_open=False, unit="m/s")
    ramp = _finite("ramp_time", ramp_time, lo=0.0, lo_open=False, unit="s")
    dem = _finite("demand", demand, lo=0.0)
    if dem > 1.0:
        raise _bad("demand", dem, "is a fraction of I_max: must be in (0, 1]")
    n = design.vehicle.n_wheels
    ref: tuple[float, ...] | None = None
    ref_mode = "oracle" if slip_ref is None else slip_ref
    if not isinstance(ref_mode, str):
        ref_mode = "fixed"
        try:
            vals = np.broadcast_to(np.asarray(slip_ref, dtype=float), (n,))
        except (TypeError, ValueError):
            raise _bad(
                "slip_ref",
                slip_ref,
                f"choose {' or '.join(map(repr, SLIP_REF_MODES))}, or give one slip or {n} "
                "(one per wheel), each in (0, 1)",
            ) from None
        if not np.all((vals > 0) & (vals < 1)):
            raise _bad("slip_ref", slip_ref, "slip references must be in (0, 1)")
        ref = tuple(float(x) for x in vals)
    elif ref_mode not in SLIP_REF_MODES:
        raise _bad(
            "slip_ref",
            slip_ref,
            f"choose {' or '.join(map(repr, SLIP_REF_MODES))}, or give one slip or {n} "
            "(one per wheel), each in (0, 1)",
        )
    frac = _finite("slip_ref_fraction", slip_ref_fraction, lo=0.0)
    if frac > 1.5:
        raise _bad("slip_ref_fraction", frac, "must be in (0, 1.5]")
    teeth = _whole("encoder_teeth", encoder_teeth, 0, MAX_ENCODER_TEETH)
    noise = _finite(
        "wheel_speed_noise", wheel_speed_noise, lo=0.0, lo_open=False, hi=MAX_NOISE, unit="rad/s"
    )
    if not isinstance(sensing, str) or sensing not in SENSING_MODES:
        raise _bad("sensing", sensing, f"choose one of {', '.join(SENSING_MODES)}")
    jitter = _finite(
        "encoder_jitter",
        encoder_jitter,
        lo=0.0,
        lo_open=False,
        hi=MAX_EDGE_JITTER,
        why="a fraction of the tooth pitch; the default is 0.002",
    )
    a_bias = _finite("accel_bias", accel_bias, unit="m/s^2")
    if abs(a_bias) > MAX_ACCEL_BIAS:
        raise _bad("accel_bias", a_bias, f"must be within +-{MAX_ACCEL_BIAS:g} m/s^2", "m/s^2")
    a_noise = _finite(
        "accel_noise", accel_noise, lo=0.0, lo_open=False, hi=MAX_ACCEL_NOISE, unit="m/s^2"
    )
    guard = {}
    for name, value, default in (
        ("pitch_protection", pitch_protection, "on" if n > 1 else "off"),
        ("combined_braking", combined_braking, None),
    ):
        if value is None:
            value = default if default is not None else guard["pitch_protection"]
        if not isinstance(value, str) or value not in GUARD_MODES:
            raise _bad(name, value, "choose 'on' or 'off' (or None: on for a motorcycle)")
        guard[name] = value
    if not isinstance(pitch_rate_sensor, bool):
        raise _bad("pitch_rate_sensor", pitch_rate_sensor, "give True or False")
    rec = _whole("record_every", record_every, 1)
    the_seed = _whole("seed", seed, 0)
    v_eps = _finite("v_eps", v_eps, lo=0.0, hi=MAX_V_EPS, unit="m/s", why="the default is 0.1 m/s")
    lam0 = _finite("initial_slip", initial_slip, lo=0.0, lo_open=False)
    if lam0 > 1.0:
        raise _bad("initial_slip", lam0, "must be in [0, 1]")
    i0 = _finite("initial_current", initial_current, lo=0.0, lo_open=False)
    if i0 > 1.0:
        raise _bad("initial_current", i0, "is a fraction of full braking: must be in [0, 1]")
    step: tuple[float, float] | None = None
    if slip_ref_step is not None:
        if isinstance(slip_ref_step, (str, bytes)) or not (
            isinstance(slip_ref_step, Sequence) and len(slip_ref_step) == 2
        ):
            raise _bad("slip_ref_step", slip_ref_step, "give (time [s], size [-])")
        step = (
            _finite("slip_ref_step time", slip_ref_step[0], lo=0.0, lo_open=False),
            _finite("slip_ref_step size", slip_ref_step[1]),
        )
        if abs(step[1]) >= 1.0:
            raise _bad("slip_ref_step size", step[1], "a slip step must be in (-1, 1)")
    if t_max is None:
        mu_min = min(min(r.locked_mu, r.peak_mu) for r in roads)
        if not mu_min > 0:
            raise _bad("road", roads[0].name, "friction must be positive (or give t_max)")
        t_lim = 10.0 + 3.0 * v0 / (G * mu_min)
    else:
        t_lim = _finite("t_max", t_max, lo=0.0, unit="s")
    scen = Scenario(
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
        seed=the_seed,
        record_every=rec,
        resistances=bool(resistances),
        v_eps=v_eps,
        initial_slip=lam0,
        initial_current=i0,
        slip_ref_step=step,
        sensing=sensing,
        encoder_jitter=jitter,
        accel_bias=a_bias,
        accel_noise=a_noise,
        pitch_protection=guard["pitch_protection"],
        combined_braking=guard["combined_braking"],
        pitch_rate_sensor=pitch_rate_sensor,
        slip_ref_mode=ref_mode,
    )
    _check_work(design, scen)
    return scen
