"""End-to-end closed-loop validation matrix (issues 5 and 10): every controller, both
vehicles, every preset road with a friction peak, from 50, 100 and 130 km/h.

Every stop runs with the simulator's defaults: slip reference 0.9 x the road's peak slip, true
slip measured (ideal sensors), the driver's demand ramping to full in 0.2 s, ABS handing back
to the driver below 2 m/s, MR brake. The designed controllers are built for the road they
stop on, ``make_controller(name, design, road=road)``, at their own design speed (100 km/h,
``controllers.defaults.DEFAULT_SPEED``; the gain schedule carries them down the speed range):
a design does not depend on the stop's initial speed, so one design per vehicle, kind and
road serves the three speeds. The baselines ignore the road.

The matrix is ``VEHICLES x ROADS x SPEEDS_KMH`` (``ROADS``: every ``tyre.ROADS`` preset whose
friction curve has a peak below full slip) for every registered ABS controller, checked
against ``ALL_CONTROLLERS``; the modules of the designed ones are imported at the top: a
missing one fails collection, it is never skipped. Each test item is one cell (vehicle,
controller, road, speed); one cell is left out, the quarter car's PID on the MATLAB table,
which its design procedure refuses (``NOT_DESIGNED``). The stops of a group of roads are
designed in the main thread and simulated, road by road, on a background
:func:`~mrabs_ctrl.simulate.simulate_batch` of two workers while the next road is designed
(the compiled core releases the GIL); stops, controllers and ceilings are cached per
module, so every cell is checked without re-simulating or re-designing. The quick suite
keeps the groups in ``QUICK``; the rest of the matrix runs in the full suite.

The bars (0.95 for the designed controllers, 0.85 for the baselines, no lock, settling
after a mu-jump) are checked against the physics of the derived MR coil, never against a
measured number: :func:`mrabs_ctrl.compare.ceiling_stop` on the coil's torque envelope at the
cell's speed bounds the efficiency any controller can reach with the design's actuator; where
it reaches a bar the controller must meet it, where it does not the test asserts the ceiling
is below the bar (no controller can reach it) and the controller must come within
``FEEDBACK_GAP`` of the ceiling, the cost of feedback ABS measured on a fast actuator of the
same torque (``test_fast_actuator_matrix``, at 100 km/h: the cells at 50 and 130 km/h and the
roads outside that set validate the constant, they did not choose it).

Reproduce the printed matrix (efficiency, ceiling, lock, and the fast oracle where it ran)
with ``pytest tests/test_closed_loop.py -s`` (the full matrix only in the full suite), or
print it with ``python examples/validation_table.py``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import pytest

# hard imports: a designed controller whose module is missing must fail, not skip
import mrabs_ctrl.controllers.fuzzy.design
import mrabs_ctrl.controllers.pid.design
import mrabs_ctrl.controllers.smc.design  # noqa: F401
from conftest import (
    ALL_CONTROLLERS,
    BASELINE_CONTROLLERS,
    DESIGNED_CONTROLLERS,
    REFERENCE_CONTROLLERS,
)
from mrabs_ctrl import Controller, Design, SimResult, load_design, make_controller, simulate_batch
from mrabs_ctrl.compare import (
    ActuatorCeiling,
    TorqueEnvelope,
    ceiling_stop,
    compare_brakes,
    fast_actuator,
    torque_envelope,
)
from mrabs_ctrl.design import G
from mrabs_ctrl.metrics import LOCK_SLIP
from mrabs_ctrl.tyre import ROADS as PRESETS
from mrabs_ctrl.tyre import get_road
from mrabs_ctrl.vehicle import rear_lift_deceleration

KMH = 1.0 / 3.6  # [m/s per km/h]
SPEED = 100.0 * KMH  # the mu-jump, instant-demand, fast-oracle and hydraulic stops [m/s]
SPEEDS_KMH = (50.0, 100.0, 130.0)  # initial speeds of the matrix [km/h]
VEHICLES = ("quarter_car", "motorcycle")
ROADS = tuple(r for r in PRESETS if get_road(r).peak_slip < 1.0)  # a friction peak to hold
MUST_SHOW = ("asphalt_wet", "cobblestone_wet", "snow")  # issue 10: the bars, no lock
DESIGNED = DESIGNED_CONTROLLERS
BASELINES = BASELINE_CONTROLLERS
MATRIX_CONTROLLERS = (*DESIGNED, *BASELINES, "none")  # "none": the reference to beat
# the quick suite's slice: the quarter car on dry asphalt (every bar out of reach with this
# coil: the FEEDBACK_GAP branch), wet asphalt and snow, and the motorcycle on dry asphalt
# (the no-lift limit caps the ideal); the full suite runs every road
QUICK = {"quarter_car": ("asphalt_dry", "asphalt_wet", "snow"), "motorcycle": ("asphalt_dry",)}
# the cells FEEDBACK_GAP is checked on (50 and 100 km/h, fast oracle): test_fast_actuator_matrix
FAST_MATRIX = {
    "motorcycle": ("asphalt_wet", "cobblestone_wet", "snow"),
    "quarter_car": ("asphalt_dry", "asphalt_wet", "snow"),
}
# A cell left out: the quarter car's PID on the MATLAB table. No crossover meets its margin
# spec there (PM >= 45 deg, GM >= 6 dB over the grid; the table's piecewise-linear curve gives
# PM 39 deg at 5 m/s, slip 0.06, at the fastest tunable crossover), so design_pid refuses it
# after a step-down search over the whole crossover range (~26 s; ~22 s more to build it with
# accept_margins=True): a fact of the design procedure, not of the closed loop, and too dear
# for this file's budget. examples/validation_table.py --accept-margins runs that cell.
NOT_DESIGNED = {("quarter_car", "pid", "matlab_abs_table")}
ETA_DESIGNED = 0.95  # efficiency the designed slip controllers must reach [-]
ETA_BASELINE = 0.85  # efficiency the baselines must reach [-]
ETA_TOL = 1e-3
"""A stop's efficiency may pass 1 by this much [-] (issue 10: the plant and the ideal share
one physics; the ideal's point-mass integration and the plant's differ to this order)."""
# Energy closure error (metrics: kinetic energy lost against brake + tyre-slip + resistance
# work, pitch kinetic and potential energy, rear landings; relative): RK4 at the 0.1 ms plant
# step closes to ~1e-8 on the derived coils' stops (the module prints the largest: MR and
# hydraulic brakes, rear lift and pitch, mu-jumps) and to under 1e-6 on the fast oracle's
# stiff coil (tau < 1 ms against the 0.1 ms step: 8.6e-7, motorcycle, bang-bang, wet
# asphalt); 1e-6 leaves no room for a missing or wrong energy term.
CLOSURE_TOL = 1e-6  # [-]
SLIP_BAND = 0.02  # mu-jump: slip error band [-]
SETTLE = 0.3  # mu-jump: time allowed to come back into the band with a fast actuator [s]
SETTLE_WINDOW = 0.5  # mu-jump: the band must then hold for this long [s]
JUMP_SPEED = 15.0  # mu-jump: the road changes when the speed falls below this [m/s]
WORKERS = 2

# --- the derived coil and its physical ceiling --------------------------------------------------
# The shipped MR brakes' coils follow from their magnetic circuits (docs/model.md#mr-brake,
# docs/model.md#magnetic-circuit): full-supply rise 200-290 ms with the solid steel's eddy
# secondary, and a field torque at i_max only 5-6 % above the dry-asphalt lock torque. No
# controller can brake better than its actuator lets it: mrabs_ctrl.compare.ceiling_stop on
# the torque envelope bounds the efficiency of ANY controller with the design's own coil (a
# point-mass stop whose wheel forces are min(mu* N, T(t)/r), T(t) the torque of the fastest
# command the driver's ramped demand allows). It is computed without the wheel dynamics, the
# controller or the sampled loop, so a stop above it is a bug in one of the two
# (tests/test_ceiling.py). The envelope depends on the initial speed only through the viscous
# torque c omega_0, so each cell gets the envelope and the ceiling of its own speed.
CEILING_TOL = 1e-3
"""A simulated efficiency may pass its actuator ceiling by this much [-]: the ceiling's own
numerics (RK4 in time at 1 ms, the resistances on the ceiling's speed, second order)."""
# Where the ceiling is below a bar, no controller can reach the bar with this actuator: the test
# asserts that (the physics limit, stated in the message) and asks the controller to come within
# FEEDBACK_GAP of the ceiling. The ceiling holds the tyre force at the friction peak as soon as
# the torque envelope allows; feedback ABS cannot: it spins the wheel down from the peak to
# 0.9 x the peak slip, cycles, and hands back to the driver below 2 m/s. What that costs was
# measured WITHOUT the slow coil, on the fast actuator of the same torque (oracle_design), whose
# ceiling is the demand-limited ideal itself: the designed controllers on the 3 cells where the
# gap applies at 100 km/h (quarter car dry and wet asphalt, motorcycle wet asphalt) lose
# 0.009-0.023 against it (worst: pid, quarter car, dry asphalt; 0.009-0.013 on the others);
# test_fast_actuator_matrix checks that set against this constant, and the derived-coil cells
# it is applied to (the other roads, 50 and 130 km/h) are a different set.
FEEDBACK_GAP = 0.03  # at 100 km/h [-]
# The feedback cost is a loss of about fixed duration (the spin-down to the reference slip and
# the first cycles), so its share of the stop scales as 1 / v0: gap(v0) = FEEDBACK_GAP * 100
# km/h / v0. Measured on the fast actuator against its own ceiling (the demand-limited ideal):
# 0.010-0.024 from 100 km/h, 0.020-0.044 from 50 km/h (pid and smc, both vehicles, wet and
# dry asphalt, cobblestone_dry, matlab_abs_table); test_fast_actuator_matrix checks the scaled
# gap from 50 and 100 km/h on the fast actuator, a different set from the derived-coil cells it
# is applied to.
# The bar a cell must meet is the lower of the bar and the ceiling minus that allowance: where
# the ceiling leaves less room above the bar than feedback ABS costs, no feedback controller
# can be asked for the bar (the cell reports it; the closing note of issue 10 lists them).
# The baselines' bar (0.85) allows them 0.10 more loss than the designed controllers' (0.95):
# they keep that allowance, gap(v0) + (ETA_DESIGNED - bar).
REAR_LOAD_FLOOR = 0.25
"""A motorcycle rear-wheel lock counts against a cell while the wheel carries at least this
share of its static load [-]. Below it the rear is nearly unloaded (the front takes the load
transfer on the dry roads, where mu* ~ a/h): a released coil whose field decays with the solid
steel's eddy lag (~0.34 s) plus the off-state drag then hold it locked. Keeping that wheel
turning is rear-lift protection (a pitch-aware front command), which no controller here has
yet (issue 12); such locks are printed with the cell."""


def feedback_gap(kmh: float) -> float:
    """The cost of feedback ABS at the initial speed ``kmh`` [-]: FEEDBACK_GAP from 100 km/h
    and above (the steady part, slip held at 0.9 x the peak, does not shrink with speed),
    scaled as 1 / v0 below."""
    return FEEDBACK_GAP * max(1.0, 100.0 / kmh)


def required(bar: float, top: float, kmh: float) -> float:
    """The efficiency a cell must reach: the bar, or the ceiling ``top`` less the allowance
    ``feedback_gap(kmh) + (ETA_DESIGNED - bar)`` where that is lower."""
    return min(bar, top - feedback_gap(kmh) - (ETA_DESIGNED - bar))


@functools.cache
def design(vehicle: str) -> Design:
    return load_design(vehicle)


_CACHE: dict[tuple, SimResult] = {}
CLOSURE: list[tuple[float, str]] = []  # every closure error checked in this module, and where
ROWS: dict[tuple[str, str, str, float], dict[str, float]] = {}  # the printed matrix


@pytest.fixture(scope="module", autouse=True)
def _report_closure():
    yield
    if CLOSURE:
        err, where = max(CLOSURE)
        print(f"\nenergy closure: max {err:.3g} over {len(CLOSURE)} stops ({where})")
    if ROWS:
        print(
            "\nvehicle     controller road              km/h  eta     eta_inst ceiling  "
            "fast eta  lock   lift"
        )
        for (v, n, r, kmh), row in sorted(ROWS.items()):
            print(
                f"{v:<11} {n:<10} {r:<17} {kmh:4.0f}  {row.get('eta', math.nan):.4f}  "
                f"{row.get('eta_instant', math.nan):.4f}   {ceiling(v, r, kmh).efficiency:.4f}   "
                f"{row.get('fast', math.nan):.4f}    {row.get('lock', math.nan):.3f}  "
                f"{row.get('lift', math.nan):.3f}"
            )


@functools.cache
def oracle_design(vehicle: str) -> Design:
    """Every coil replaced by a fast actuator of the same torque limit (tau < 1 ms)."""
    return fast_actuator(design(vehicle))


@functools.cache
def _envelope(vehicle: str, kmh: float, fast: bool, ramp_time: float) -> TorqueEnvelope:
    d = oracle_design(vehicle) if fast else design(vehicle)
    return torque_envelope(d, speed=kmh * KMH, ramp_time=ramp_time)


@functools.cache
def ceiling(
    vehicle: str, road: str, kmh: float = 100.0, fast: bool = False, ramp_time: float = 0.2
) -> ActuatorCeiling:
    """The actuator ceiling of the derived coil (or of the fast oracle) from ``kmh``."""
    d = oracle_design(vehicle) if fast else design(vehicle)
    return ceiling_stop(d, road, kmh * KMH, _envelope(vehicle, kmh, fast, ramp_time))


@functools.cache
def controller(
    vehicle: str, name: str, road: str, oracle: bool = False, brake: str = "mr"
) -> Controller:
    """One controller per vehicle, kind, design road and brake (controllers are immutable).

    Each brake gets the same design procedure on its own actuator: a stop on the hydraulic
    brake runs the controller designed for the hydraulic brake."""
    d = oracle_design(vehicle) if oracle else design(vehicle)
    if brake != d.brake:
        d = dataclasses.replace(d, brake=brake)
    return make_controller(name, d, road=road)


def test_the_matrix_covers_every_registered_controller_and_road() -> None:
    assert set(ALL_CONTROLLERS) == {*DESIGNED, *BASELINES, *REFERENCE_CONTROLLERS}
    assert len(ALL_CONTROLLERS) == len(DESIGNED) + len(BASELINES) + len(REFERENCE_CONTROLLERS)
    # every preset but those without a peak (a curve rising to full slip: nothing to hold)
    assert {r for r in PRESETS if r not in ROADS} == {
        r for r in PRESETS if get_road(r).peak_slip >= 1.0
    }
    assert set(MUST_SHOW) <= set(ROADS) and set(FAST_MATRIX["quarter_car"]) <= set(ROADS)
    for vehicle, roads in QUICK.items():
        assert vehicle in VEHICLES and set(roads) <= set(ROADS)
    # the one cell left out (NOT_DESIGNED): a designed kind on a matrix road
    assert all(v in VEHICLES and n in DESIGNED and r in ROADS for v, n, r in NOT_DESIGNED)
    assert len(cell_params(DESIGNED)) == len(VEHICLES) * len(ROADS) * len(SPEEDS_KMH) * len(
        DESIGNED
    ) - len(NOT_DESIGNED) * len(SPEEDS_KMH)


# --- the stops ---------------------------------------------------------------------------------
def _key(vehicle: str, name: str, road: str, scen: dict[str, Any]) -> tuple:
    return (vehicle, name, road, tuple(sorted((k, repr(v)) for k, v in scen.items())))


UNPROTECTED = {"pitch_protection": "off"}
"""The matrix measures the slip controllers against the actuator ceiling, a point-mass stop
that brakes up to the full rear-lift limit; the motorcycle's pitch protection (on by default,
docs/model.md#combined-braking-and-pitch-protection) deliberately keeps 5 % below that limit,
so the matrix runs without it (the protected stops: tests/test_pitchguard.py and
:func:`test_motorcycle_dry_asphalt_rear_lift`)."""


def stops(
    vehicle: str, name: str, roads: tuple[str, ...], speed: float = SPEED, **scen: Any
) -> list[SimResult]:
    """One stop per road from ``speed`` [m/s], controller built for that road; cached
    (pitch protection off unless ``scen`` says otherwise: :data:`UNPROTECTED`)."""
    d = design(vehicle)
    scen = dict(UNPROTECTED, **scen, speed=speed)
    todo = [r for r in roads if _key(vehicle, name, r, scen) not in _CACHE]
    if todo:
        ctrls = [controller(vehicle, name, r, brake=scen.get("brake", "mr")) for r in todo]
        runs = simulate_batch(d, ctrls, [dict(scen, road=r) for r in todo], workers=WORKERS)
        for road, res in zip(todo, runs, strict=True):
            _CACHE[_key(vehicle, name, road, scen)] = res
    return [_CACHE[_key(vehicle, name, r, scen)] for r in roads]


def road_group(vehicle: str, road: str) -> tuple[str, ...]:
    """The roads whose cells are computed together with ``road``'s (quick or full)."""
    quick = QUICK.get(vehicle, ())
    return quick if road in quick else tuple(r for r in ROADS if r not in quick)


@functools.cache
def _matrix_group(vehicle: str, roads: tuple[str, ...]) -> None:
    """Design every matrix controller on each road (main thread: the designs hold the GIL)
    while the previous road's stops, every controller from every speed, run on a background
    two-worker batch; the results go into the stop cache (:func:`stops`' keys)."""
    d = design(vehicle)
    pending = []
    with ThreadPoolExecutor(1) as pool:
        for road in roads:
            names = [n for n in MATRIX_CONTROLLERS if (vehicle, n, road) not in NOT_DESIGNED]
            cells = [(n, kmh) for n in names for kmh in SPEEDS_KMH]
            ctrls = {n: controller(vehicle, n, road) for n in names}
            scens = [dict(UNPROTECTED, road=road, speed=kmh * KMH) for _, kmh in cells]
            job = pool.submit(
                simulate_batch, d, [ctrls[n] for n, _ in cells], scens, workers=WORKERS
            )
            pending.append((road, cells, job))
        for road, cells, job in pending:
            for (n, kmh), res in zip(cells, job.result(), strict=True):
                _CACHE[_key(vehicle, n, road, dict(UNPROTECTED, speed=kmh * KMH))] = res


def cell(vehicle: str, name: str, road: str, kmh: float) -> SimResult:
    """The matrix stop of ``name`` on ``road`` from ``kmh`` (its group computed once)."""
    if name in MATRIX_CONTROLLERS and kmh in SPEEDS_KMH and road in ROADS:
        _matrix_group(vehicle, road_group(vehicle, road))
    return stops(vehicle, name, (road,), kmh * KMH)[0]


ORACLE_STEP = 5e-5
"""Plant step of the fast oracle's stops [s]: its coil lag (< 0.5 ms) is a few default steps,
and RK4 at 0.1 ms closes the energy balance there to only ~2e-6 (halving the step divides the
error by 16: integration, not a missing term); at 0.05 ms it closes to ~1e-7."""


def oracle_stop(vehicle: str, name: str, road: str, kmh: float = 100.0) -> SimResult:
    """The same controller kind and design procedure on the fast oracle (cached)."""
    key = ("oracle", vehicle, name, road, kmh)
    if key not in _CACHE:
        d = oracle_design(vehicle)
        ctl = controller(vehicle, name, road, True)
        scen = dict(UNPROTECTED, road=road, speed=kmh * KMH, plant_step=ORACLE_STEP)
        _CACHE[key] = simulate_batch(d, ctl, [scen], workers=1)[0]
    return _CACHE[key]


def report(res: SimResult, road: str, extra: str = "") -> None:
    m = res.metrics
    print(
        f"\n{res.design:<11} {res.controller:<10} {road:<16} {res.scenario.speed / KMH:4.0f} "
        f"km/h eta = {m['efficiency']:.4f}  d = {m['stopping_distance']:7.2f} m (ideal "
        f"{m['ideal_distance']:6.2f})  lock = {m['lock_time']:.3f} s  slip RMS = "
        f"{m['slip_rms']:.4f}{extra}"
    )


# --- invariants -----------------------------------------------------------------------------
def check_invariants(res: SimResult) -> None:
    """What every stop must satisfy, whatever the controller: a stop (not a pitch-over),
    efficiency at most 1, wheels never turning backwards, energy closure."""
    m = res.metrics
    where = f"{res.design} {res.controller} on {res.scenario.roads[0].name}"
    assert res.status != "pitch_over" and not m["pitch_over"], (
        f"{where}: the motorcycle pitched over (max pitch {m['max_pitch']:.3f} rad)"
    )
    assert res.stopped and res.status == "stopped", f"{where}: {res.status}"
    assert math.isfinite(m["efficiency"])
    # one physics for plant and ideal (the pitch dynamics once the rear lifts): on every stop
    assert m["efficiency"] <= 1.0 + ETA_TOL, f"{where}: efficiency {m['efficiency']} > 1"
    assert np.all(res.omega >= 0.0), f"{where}: a wheel turned backwards"
    CLOSURE.append((m["energy_closure_error"], f"{where} from {res.scenario.speed / KMH:.0f} km/h"))
    assert m["energy_closure_error"] <= CLOSURE_TOL, (
        f"{where}: energy closure error {m['energy_closure_error']:.4g}"
    )


def check_current(res: SimResult) -> None:
    """Coil current and its command stay within [0, I_max] on every wheel (MR brake)."""
    d = design(res.design)
    for w, wb in enumerate(d.brakes):
        i_max = wb.mr.driver.i_max
        assert res.i[:, w].min() >= -1e-9 and res.i[:, w].max() <= i_max * (1 + 1e-9)
        assert res.i_cmd[:, w].min() >= 0.0 and res.i_cmd[:, w].max() <= i_max


def _locked(res: SimResult, w: int, floor: float) -> np.ndarray:
    """Samples with wheel ``w`` locked (slip > LOCK_SLIP) while ABS was active and the wheel
    carried at least ``floor`` times its static load (a lifted rear wheel carries none)."""
    locked = (res.slip[:, w] > LOCK_SLIP) & np.asarray(res.abs_active, dtype=bool)
    if w == 1:  # the motorcycle's rear
        locked &= ~np.asarray(res.rear_lift, dtype=bool)
        locked &= res.Fz[:, w] >= floor * res.Fz[0, w]
    return locked


def ground_lock_time(res: SimResult, floor: float = 0.0) -> dict[str, float]:
    """Time [s] each wheel spent locked while ABS was active and the wheel was on the ground
    (the motorcycle's rear: with at least ``floor`` of its static load). A lifted rear wheel
    carries no load: its slip says nothing about a skid (the metrics' ``lock_time`` counts
    it); it counts again from its landing on."""
    dt = res.scenario.sample_time * res.scenario.record_every
    return {
        name: float(np.count_nonzero(_locked(res, w, floor)) * dt)
        for w, name in enumerate(res.wheel_names)
    }


def who_locks(res: SimResult, lock: dict[str, float]) -> str:
    """Who is responsible for a lock: the controller, or the coil's lag it does not handle.

    Where the controller commanded 0 A over every locked sample it had released all it could
    when the wheel locked, and the coil's field (falling at its eddy-limited rate) held more
    torque than the wheel's load could take: the lag, which a controller that anticipates it
    avoids (bang-bang's lead, tests/test_baselines.py). Otherwise the same design procedure
    on the fast actuator of the same torque tells (a design per road: it costs seconds)."""
    wheels = [w for w, name in enumerate(res.wheel_names) if lock[name] > 0.0]
    parts = []
    released = True
    for w in wheels:
        locked = _locked(res, w, 0.0)
        cmd, fz = res.i_cmd[locked, w], res.Fz[locked, w]
        released &= bool(np.all(cmd <= 0.0))
        parts.append(
            f"{res.wheel_names[w]} {lock[res.wheel_names[w]]:.3f} s at {fz.min():.0f}-"
            f"{fz.max():.0f} N (static {res.Fz[0, w]:.0f} N), command up to {cmd.max():.2f} A"
        )
    text = "; ".join(parts)
    if released:
        return (
            f"{text}: released to 0 A throughout, the coil's field decays too slowly for the "
            "load left on the wheel (the coil's lag, which this controller does not anticipate)"
        )
    vehicle, road, kmh = res.design, res.scenario.roads[0].name, res.scenario.speed / KMH
    fast = ground_lock_time(oracle_stop(vehicle, res.controller, road, kmh))
    who = (
        "it locks there too: the controller's"
        if any(t > 0.0 for t in fast.values())
        else "it does not lock there: the coil's lag, which this controller does not handle"
    )
    return f"{text}; the same design on the fast actuator of the same torque locks {fast} s ({who})"


def record(vehicle: str, name: str, road: str, kmh: float, res: SimResult) -> None:
    """Print a derived-coil cell with its ceiling and keep it for the module's matrix."""
    report(res, road, f"  ceiling = {ceiling(vehicle, road, kmh).efficiency:.4f}")
    m = res.metrics
    ROWS.setdefault((vehicle, name, road, kmh), {}).update(
        eta=m["efficiency"],
        eta_instant=m["efficiency_instant"],
        lock=m["lock_time"],
        lift=m["rear_lift_time"],
    )


# --- one cell of the matrix ---------------------------------------------------------------------
def check_cell(vehicle: str, name: str, road: str, kmh: float, bar: float) -> None:
    """Everything a matrix cell (derived coil, 0.2 s ramp) must satisfy.

    Invariants and current limits; the efficiency at most the actuator ceiling of the cell's
    speed and road (no controller beats the physics; stops whose rear lifts keep eta <= 1,
    the ceiling's point mass does not pitch); shorter than no ABS (every matrix road has a
    friction peak); no wheel locked on the ground once ABS engages (on the roads outside
    ``MUST_SHOW``, a motorcycle rear wheel under ``REAR_LOAD_FLOOR`` of its static load is
    reported, not failed: rear-lift protection); and the bar, or where the ceiling leaves
    less room above it than feedback ABS costs, the ceiling less that cost: :func:`required`
    (allowance ``feedback_gap(kmh) + ETA_DESIGNED - bar``: 0.03-0.06 for the designed
    controllers, 0.13-0.16 for the baselines, whose bar is 0.10 lower).
    """
    res = cell(vehicle, name, road, kmh)
    ref = cell(vehicle, "none", road, kmh)
    record(vehicle, name, road, kmh, res)
    at = f"{vehicle} {name} on {road} from {kmh:.0f} km/h"
    m = res.metrics
    eta, top = m["efficiency"], ceiling(vehicle, road, kmh).efficiency
    check_invariants(res)
    check_current(res)
    if m["rear_lift_time"] == 0.0:
        # the ceiling's point mass does not pitch: once the rear lifts, the front load passes
        # the weight while the CG rises (docs/model.md#pitch) and the quasi-static no-lift
        # cap bounds the ceiling, not the plant; those stops keep eta <= 1 (invariants)
        assert eta <= top + CEILING_TOL, f"{at}: {eta:.4f} above the ceiling {top:.4f}"
    assert m["stopping_distance"] < ref.metrics["stopping_distance"], f"{at}: no better than no ABS"
    floor = REAR_LOAD_FLOOR if road not in MUST_SHOW else 0.0  # issue 10: no lock at all there
    lock = ground_lock_time(res, floor)
    if any(t > 0.0 for t in lock.values()):
        pytest.fail(f"{at} locks a wheel on the ground: {who_locks(res, lock)}")
    light = ground_lock_time(res)
    if any(t > 0.0 for t in light.values()):
        print(f"\n  {at}: nearly unloaded rear wheel locks ({who_locks(res, light)})")
    # where the ceiling leaves less room above the bar than feedback ABS costs (or none), no
    # feedback controller can be held to the bar: the ceiling less that cost instead
    need = required(bar, top, kmh)
    assert eta >= need, (
        f"{at}: {eta:.4f} < {need:.4f}, the lower of the bar {bar} and the actuator ceiling "
        f"{top:.4f} less the feedback allowance {feedback_gap(kmh) + ETA_DESIGNED - bar:.3f}"
    )


def _mark(vehicle: str, road: str) -> list:
    return [] if road in QUICK.get(vehicle, ()) else [pytest.mark.slow]


def road_params() -> list:
    """(vehicle, road, km/h) cells; outside ``QUICK`` in the full suite only."""
    return [
        pytest.param(v, r, kmh, id=f"{v}-{r}-{kmh:.0f}", marks=_mark(v, r))
        for v in VEHICLES
        for r in ROADS
        for kmh in SPEEDS_KMH
    ]


RULE_BASED_FAILS = (
    "rule_based, measured: on the motorcycle it locks the heavily loaded front wheel (1.6-2.1 kN) "
    "for 0.09-0.19 s on dry asphalt and dry concrete from every speed, and falls below its "
    "allowance on dry cobblestone from 130 km/h and below no ABS on the dry Magic Formula road "
    "from 50 km/h: its thresholds were chosen at 100 km/h on the old matrix's roads (the lesson "
    "'never tune on the cells you validate'); re-tuning it on a tuning set is issue 13"
)
KNOWN_FAILURES = {
    ("motorcycle", "rule_based", road, kmh): RULE_BASED_FAILS
    for road, kmh in (
        *(("asphalt_dry", k) for k in SPEEDS_KMH),
        *(("concrete_dry", k) for k in SPEEDS_KMH),
        ("cobblestone_dry", 130.0),
        ("magic_formula_dry", 50.0),
    )
}
"""Cells a controller fails, measured and explained: strict xfails, so a cell that starts to
pass fails the suite until it is taken off this list."""


def _known(v: str, n: str, r: str, kmh: float) -> list:
    reason = KNOWN_FAILURES.get((v, n, r, kmh))
    return [pytest.mark.xfail(strict=True, reason=reason)] if reason else []


def cell_params(names: tuple[str, ...]) -> list:
    """(vehicle, controller, road, km/h) cells; outside ``QUICK`` in the full suite only."""
    return [
        pytest.param(
            v, n, r, kmh, id=f"{v}-{n}-{r}-{kmh:.0f}", marks=_mark(v, r) + _known(v, n, r, kmh)
        )
        for v in VEHICLES
        for r in ROADS
        for kmh in SPEEDS_KMH
        for n in names
        if (v, n, r) not in NOT_DESIGNED
    ]


# --- the matrix -------------------------------------------------------------------------------
@pytest.mark.parametrize("vehicle, name, road, kmh", cell_params(DESIGNED))
def test_designed_controller_cell(vehicle: str, name: str, road: str, kmh: float) -> None:
    """pid / smc / fuzzy on the derived coil: :func:`check_cell` with the bar 0.95.

    Issue 10 asks for eta >= 0.95 from 50, 100 and 130 km/h on wet asphalt, wet cobblestone
    and snow, both vehicles, without lock (``MUST_SHOW``). With the derived coils the bar is
    out of reach for any controller on wet asphalt from 50 and 100 km/h (ceilings, printed
    with the matrix: quarter car 0.878 and 0.935, motorcycle 0.897 and 0.949: the coil needs
    0.2-0.4 s to bring the torque to the friction peak, a larger share of a shorter stop);
    those cells come within the feedback allowance of the ceiling. Where the ceiling passes
    0.95 by less than what feedback ABS costs (0.010-0.024 from 100 km/h, 0.020-0.044 from
    50 km/h on the fast actuator), no feedback controller can be asked for the bar, and the
    cell asks for the ceiling less that cost instead (measured: quarter car, wet asphalt from
    130 km/h, ceiling 0.950, and wet cobblestone from 50 km/h, 0.951; motorcycle, wet
    cobblestone from 50 km/h, 0.963: eta 0.939-0.947 there). On the motorcycle's dry roads
    the no-lift limit caps the ideal (and the ceiling)."""
    check_cell(vehicle, name, road, kmh, ETA_DESIGNED)


@pytest.mark.parametrize("vehicle, name, road, kmh", cell_params(BASELINES))
def test_baseline_cell(vehicle: str, name: str, road: str, kmh: float) -> None:
    """bang_bang / rule_based on the derived coil: :func:`check_cell` with the bar 0.85."""
    check_cell(vehicle, name, road, kmh, ETA_BASELINE)


@pytest.mark.parametrize("vehicle, road, kmh", road_params())
def test_no_abs_reference_locks_and_obeys_invariants(vehicle: str, road: str, kmh: float) -> None:
    """The reference every ABS must beat: without ABS a wheel locks on every matrix road from
    every speed (the driver's full demand exceeds the lock torque on every road with a peak)."""
    res = cell(vehicle, "none", road, kmh)
    report(res, road)
    check_invariants(res)
    check_current(res)
    assert res.metrics["lock_time"] > 0.0


@pytest.mark.slow  # the fast-oracle designs (the PID's crossover search, ~10 s a vehicle)
@pytest.mark.parametrize(
    "vehicle, name",
    [pytest.param(v, n, id=f"{v}-{n}") for v in FAST_MATRIX for n in (*DESIGNED, *BASELINES)],
)
def test_fast_actuator_matrix(vehicle: str, name: str) -> None:
    """The measurement behind FEEDBACK_GAP: the ABS controllers, same design procedure, on
    the fast oracle (same torque limit, tau < 1 ms), from 50 and 100 km/h. Invariants, no
    lock, at most the fast actuator's own ceiling (the demand-limited ideal), and within the
    speed-scaled allowance of it (``feedback_gap(kmh) + ETA_DESIGNED - bar``): what feedback
    ABS itself costs when the actuator is not the limit, on the roads of ``FAST_MATRIX``."""
    for road in FAST_MATRIX[vehicle]:
        for kmh in (50.0, 100.0):
            res = oracle_stop(vehicle, name, road, kmh)
            top = ceiling(vehicle, road, kmh, fast=True).efficiency
            eta = res.metrics["efficiency"]
            ROWS.setdefault((vehicle, name, road, kmh), {}).update(fast=eta)
            report(res, road, f"  (fast oracle) ceiling = {top:.4f}")
            check_invariants(res)
            assert res.metrics["lock_time"] == 0.0, f"{name} on the fast actuator locks on {road}"
            assert eta <= top + CEILING_TOL
            bar = ETA_DESIGNED if name in DESIGNED else ETA_BASELINE
            allowance = feedback_gap(kmh) + (ETA_DESIGNED - bar)
            assert eta >= top - allowance, (
                f"{name} on {road} from {kmh:.0f} km/h: fast {eta:.4f}, ceiling {top:.4f}"
            )


@pytest.mark.parametrize("name", tuple(DESIGNED))
def test_designed_controllers_instant_demand(name: str) -> None:
    """Quarter car, dry asphalt, 100 km/h, instant demand (``ramp_time=0``, where the
    demand-limited ideal is the instant one): the shortfall from 0.95 is the coil's. The
    fast actuator's ceiling reaches the ideal (1 within its first millisecond), the derived
    coil's stays below 0.95 (the coil alone caps it). The controllers stay under that
    ceiling, within FEEDBACK_GAP of it, and do not lock."""
    vehicle, road = "quarter_car", "asphalt_dry"
    c = ceiling(vehicle, road, ramp_time=0.0)
    top = c.efficiency
    assert c.ideal_distance == pytest.approx(c.ideal_distance_instant, rel=1e-9)
    assert ceiling(vehicle, road, fast=True, ramp_time=0.0).efficiency >= 1.0 - CEILING_TOL
    assert top < ETA_DESIGNED
    (res,) = stops(vehicle, name, (road,), ramp_time=0.0)
    report(res, road, f"  (instant demand) ceiling = {top:.4f}")
    check_invariants(res)
    check_current(res)
    assert res.metrics["lock_time"] == 0.0
    eta = res.metrics["efficiency"]
    assert eta == pytest.approx(res.metrics["efficiency_instant"], rel=1e-9)
    assert eta <= top + CEILING_TOL, f"{name}: {eta:.4f} above the ceiling {top:.4f}"
    assert eta >= top - FEEDBACK_GAP, (
        f"{name}: {eta:.4f}, more than FEEDBACK_GAP = {FEEDBACK_GAP} below the instant-demand "
        f"ceiling {top:.4f}"
    )


def test_ramp_ceiling_on_dry_asphalt() -> None:
    """The ceiling against two stops that involve no feedback: a constant-current oracle (the
    equilibrium current of 0.9 x peak slip, the best fixed command) with the ramp and with an
    instant demand, and bang-bang (the full demand until the reference slip) on the quarter
    car on dry asphalt from 100 km/h. Each stays under its ceiling against both ideals, and
    the ceilings order as the physics: the slow coil costs (derived < fast), with and without
    the ramp; against the one instant ideal the ramp costs too (ramped < instant demand), and
    the fast actuator with the ramp is the demand-limited ideal itself."""
    from mrabs_ctrl.linear import linearize

    vehicle, road = "quarter_car", "asphalt_dry"
    d = design(vehicle)
    lam = 0.9 * get_road(road).peak_slip
    i_eq = linearize(d, speed=SPEED, slip=lam, road=road).operating_point.current
    oracle = make_controller("constant", d, current=i_eq)
    ramped, instant = simulate_batch(
        d,
        oracle,
        [
            dict(UNPROTECTED, road=road, speed=SPEED),
            dict(UNPROTECTED, road=road, speed=SPEED, ramp_time=0.0),
        ],
    )
    bang = cell(vehicle, "bang_bang", road, 100.0)
    c_ramp, c_inst = ceiling(vehicle, road), ceiling(vehicle, road, ramp_time=0.0)
    for res, what, c in ((ramped, "oracle, ramp", c_ramp), (instant, "oracle, instant", c_inst),
                         (bang, "", c_ramp)):  # fmt: skip
        report(res, road, f"  {what}  ceiling = {c.efficiency:.4f}")
        check_invariants(res)
        m = res.metrics
        assert m["efficiency"] <= c.efficiency + CEILING_TOL
        assert m["efficiency_instant"] <= c.efficiency_instant + CEILING_TOL
        assert m["ideal_distance"] == pytest.approx(c.ideal_distance, rel=1e-9)
    assert c_ramp.efficiency_instant < c_inst.efficiency_instant
    assert ceiling(vehicle, road, fast=True).efficiency >= 1.0 - CEILING_TOL
    for ramp in (0.0, 0.2):
        slow = ceiling(vehicle, road, ramp_time=ramp).efficiency
        assert slow < ceiling(vehicle, road, fast=True, ramp_time=ramp).efficiency


# --- motorcycle on dry asphalt: rear lift -------------------------------------------------------
@pytest.mark.parametrize(
    "name",
    [
        pytest.param(
            n,
            marks=[pytest.mark.xfail(strict=True, reason=RULE_BASED_FAILS)]
            if n == "rule_based"
            else [],
        )
        for n in ALL_CONTROLLERS
    ],
)
def test_motorcycle_dry_asphalt_rear_lift(name: str) -> None:
    """Motorcycle on dry asphalt from 100 km/h: the stop is limited by rear lift, not by
    friction.

    Peak friction 1.17 exceeds the lift deceleration g a/h = 1.167 g (a = 0.70 m, h = 0.60 m),
    so braking at the friction peak unloads the rear wheel; the ideal stop is capped at the
    lift deceleration. Asserted: the front wheel never locks under ABS (lock = crash); the
    rear is reported lifted exactly when the balance's rear load is negative; the designed
    controllers, braking at 0.9 x the peak slip where mu g > g a/h, lift it; without ABS the
    locked front slides at mu(1) = 0.76 g < g a/h and the rear never lifts after the lock;
    and the invariants. All that with the pitch protection off (:data:`UNPROTECTED`); with
    it, the default, the rear is up at most 0.1 s and the front still never locks.
    """
    res = cell("motorcycle", name, "asphalt_dry", 100.0)
    m = res.metrics
    pw = m["per_wheel"]
    report(
        res,
        "asphalt_dry",
        f"  min rear load = {m['min_rear_load']:.0f} N  lifted = {m['rear_lift_time']:.3f} s"
        f"  rear lock = {pw['rear']['lock_time']:.3f} s",
    )
    d = design("motorcycle")
    d_lift = rear_lift_deceleration(d)
    lifted = np.asarray(res.rear_lift, dtype=bool)
    assert (m["rear_lift_time"] > 0.0) == bool(lifted.any()) == (m["min_rear_load"] < 0.0)
    assert m["rear_lift_time"] <= m["stopping_time"]
    if name in DESIGNED:
        # braking the front at 0.9 x the peak slip asks for mu(0.9 lam*) g > g a / h: the rear
        # must lift (the lift-limited ideal is what the efficiency is measured against)
        assert float(get_road("asphalt_dry").mu(0.9 * get_road("asphalt_dry").peak_slip)) > (
            d_lift / G
        )
        assert m["rear_lift_time"] > 0.0
    if name == "none":
        locked = res.slip[:, 0] > 0.99
        assert locked.any() and not lifted[np.argmax(locked) + 5 :].any()
    else:
        assert pw["front"]["lock_time"] == 0.0, f"{name} locks the front wheel"
    check_invariants(res)
    # with the pitch protection (the default since issue 12) the same stop never lifts the
    # rear longer than 0.1 s, and the front still never locks under ABS
    on = stops("motorcycle", name, ("asphalt_dry",), pitch_protection="on")[0]
    assert on.metrics["rear_lift_time"] <= 0.1
    if name != "none":
        assert on.metrics["per_wheel"]["front"]["lock_time"] == 0.0
    check_invariants(on)
    check_current(res)


# --- mu-jumps -----------------------------------------------------------------------------------
JUMPS = [("asphalt_dry", "asphalt_wet"), ("asphalt_wet", "asphalt_dry")]
# From 100 and 130 km/h (the designs are the matrix's): the jump at 15 m/s leaves the ABS
# more than SETTLE + t_move + SETTLE_WINDOW before it hands back at 2 m/s. From 50 km/h
# (13.9 m/s) the stop starts below the jump speed, and a jump low enough to come later
# leaves too little of the stop to judge settling.
JUMP_KMH = (100.0, 130.0)


def jump_stop(name: str, start: str, after: str, kmh: float) -> SimResult:
    return stops(
        "quarter_car", name, (start,), kmh * KMH,
        road_changes=((JUMP_SPEED, after),), change_by="speed",
    )[0]  # fmt: skip


@functools.cache
def torque_move_time(start: str, after: str) -> float:
    """Fastest time [s] the quarter car's coil can move its field from the equilibrium
    current of ``start`` to that of ``after`` (0.9 x each road's peak slip, 15 m/s): full
    supply ``+V_s`` up or the bridge's ``-V_s`` down (coil current kept in ``[0, i_max]``, as
    the amplifier keeps it), from the python reference of the coil
    (:func:`mrabs_ctrl.magnetic.response.voltage_step`, not the simulator's kernel)."""
    from mrabs_ctrl.linear import linearize
    from mrabs_ctrl.magnetic.brake_model import brake_driver, coil_dynamics
    from mrabs_ctrl.magnetic.response import voltage_step

    d = design("quarter_car")
    mr = d.brakes[0].mr
    i_a, i_b = (
        linearize(
            d, speed=JUMP_SPEED, slip=0.9 * get_road(r).peak_slip, road=r
        ).operating_point.current
        for r in (start, after)
    )
    coil, drv = coil_dynamics(mr), brake_driver(mr)
    psi0 = float(np.interp(i_a, coil.tables.current, coil.tables.flux_linkage))
    volt = drv.supply_voltage if i_b > i_a else -drv.supply_voltage
    # the amplifier's current limits [0, i_max] (docs/model.md#coil-and-amplifier): down,
    # the coil current reaches 0 and the solid steel's eddy secondary sets the rest
    (t,) = voltage_step(coil, volt, psi0, (i_b,), limits=(0.0, drv.i_max))
    return t


def jump_params(names: tuple[str, ...]) -> list:
    return [
        pytest.param(n, a, b, kmh, id=f"{n}-{a}-to-{b}-{kmh:.0f}")
        for n in names
        for a, b in JUMPS
        for kmh in JUMP_KMH
    ]


@pytest.mark.parametrize("name, start, after, kmh", jump_params(DESIGNED))
def test_mu_jump_designed(name: str, start: str, after: str, kmh: float) -> None:
    """Quarter car, road switches when the speed falls below 15 m/s (the slip reference
    follows the new road's peak): no wheel lock, and the slip is back within +-0.02 of its
    reference within ``SETTLE + t_move`` of the jump, from then on in the band for 0.5 s.

    ``SETTLE`` (0.3 s) is the bar for an actuator that moves its torque at once. The derived
    coil first has to move its field from the old road's equilibrium current to the new one,
    which at full supply takes ``t_move`` (:func:`torque_move_time`: 0.06 s down from dry to
    wet asphalt with the bridge's reverse voltage until the coil current is 0, then the eddy
    decay; 0.19 s up from wet to dry, where the
    circuit saturates): no controller can settle before the torque has moved.
    """
    limit = SETTLE + torque_move_time(start, after)
    res = jump_stop(name, start, after, kmh)
    k = int(np.argmax(res.segment == 1))
    assert res.segment[k] == 1, "the road never changed"
    t_jump = res.t[k]
    e = np.abs(res.slip[:, 0] - res.slip_ref[:, 0])
    span = (res.t >= t_jump) & (res.t <= t_jump + limit + SETTLE_WINDOW) & res.abs_active
    out = np.nonzero(span & (e > SLIP_BAND))[0]
    settle = float(res.t[out[-1]] - t_jump) if out.size else 0.0  # last exit from the band
    report(
        res,
        f"{start}->{after}",
        f"  jump at {t_jump:.3f} s, back in band {settle:.3f} s (limit {limit:.3f} s)",
    )
    check_invariants(res)
    check_current(res)
    assert res.metrics["lock_time"] == 0.0, f"locks {res.metrics['lock_time']:.3f} s"
    assert res.t[span][-1] >= t_jump + limit + 0.9 * SETTLE_WINDOW, "ABS ended too soon"
    assert settle <= limit, (
        f"slip error still {e[out[-1]]:.4f} at {settle:.3f} s after the jump (limit "
        f"{limit:.3f} s = SETTLE + the coil's {limit - SETTLE:.3f} s to move the torque)"
    )


@pytest.mark.parametrize("name, start, after, kmh", jump_params(BASELINES))
def test_mu_jump_baselines(name: str, start: str, after: str, kmh: float) -> None:
    """The baselines cycle by design (no settling), but they must not lock either wheel
    across the jump and must still beat no ABS."""
    res = jump_stop(name, start, after, kmh)
    ref = jump_stop("none", start, after, kmh)
    report(res, f"{start}->{after}")
    check_invariants(res)
    check_current(res)
    assert res.metrics["lock_time"] == 0.0
    assert res.metrics["stopping_distance"] < ref.metrics["stopping_distance"]


# --- MR vs hydraulic -------------------------------------------------------------------------
@pytest.mark.parametrize(
    "vehicle", [pytest.param("motorcycle", marks=pytest.mark.slow), "quarter_car"]
)
def test_mr_vs_hydraulic_same_pid_design(vehicle: str) -> None:
    """The same PID design on both brakes (the derived coil; hydraulic 20 ms lag + 10 ms
    delay), wet asphalt, 100 km/h: both stop, the report shows distance, slip RMS and time to
    first slip peak for each, neither beats the ideal stop, and the MR stop stays under its
    actuator ceiling. The time to the first slip peak is NaN when the slip never overshoots
    (metrics), which the slow coil allows."""
    d = design(vehicle)
    pid = controller(vehicle, "pid", "asphalt_wet")
    cmp = compare_brakes(d, pid, road="asphalt_wet", speed=SPEED, workers=WORKERS)
    print(cmp.to_text())
    for run in cmp.runs:
        assert run.stopped
        check_invariants(run.result)
        for key in ("stopping_distance", "slip_rms"):
            assert math.isfinite(getattr(run, key)), f"{run.brake}: {key} is not finite"
        # NaN: the slip reaches its reference without a real overshoot (metrics), which the
        # derived coil allows (quarter car); the hydraulic brake overshoots
        t_peak = run.time_to_first_slip_peak
        assert math.isfinite(t_peak) or (run.brake == "mr" and math.isnan(t_peak)), run.brake
        assert 0.0 < run.efficiency <= 1.0 + ETA_TOL
    assert cmp.mr.efficiency <= ceiling(vehicle, "asphalt_wet").efficiency + CEILING_TOL
    check_current(cmp.mr.result)
    text = cmp.to_text()
    assert "mr" in text and "hydraulic" in text and "slip RMS" in text and "t_peak" in text


# --- extended: the same matrix on the hydraulic brake (recorded, slow) --------------------------
@pytest.mark.slow
@pytest.mark.parametrize(
    "vehicle, name",
    [pytest.param(v, n, id=f"{v}-{n}") for v in FAST_MATRIX for n in (*BASELINES, *DESIGNED)],
)
def test_hydraulic_brake_matrix_recorded(vehicle: str, name: str) -> None:
    """Every controller on the hydraulic brake (lag + transport delay), from 100 km/h:
    recorded for the MR-vs-hydraulic comparison; asserts the invariants and that ABS still
    beats no ABS. The PID, whose crossover search on the hydraulic plant costs 2-5 s a
    road, runs on wet asphalt only (the comparison's road)."""
    roads = ("asphalt_wet",) if name == "pid" else FAST_MATRIX[vehicle]
    runs = stops(vehicle, name, roads, brake="hydraulic")
    base = stops(vehicle, "none", roads, brake="hydraulic")
    for road, res in zip(roads, runs, strict=True):
        report(res, road, "  (hydraulic)")
    for res, ref in zip(runs, base, strict=True):
        check_invariants(res)
        assert res.metrics["stopping_distance"] < ref.metrics["stopping_distance"]
