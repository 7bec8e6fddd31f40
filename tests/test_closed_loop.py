"""End-to-end closed-loop validation matrix (issue 5): every controller, both vehicles.

All stops start at 100 km/h (27.78 m/s) with the simulator's defaults: slip reference 0.9 x
the road's peak slip, true slip measured (ideal sensors), the driver's demand ramping to
full in 0.2 s, ABS handing back to the driver below 2 m/s, MR brake. The designed
controllers are built for the road they stop on, ``make_controller(name, design,
road=road)``; the baselines ignore the road.

Every registered controller is in the matrix (checked against ``ALL_CONTROLLERS``), and the
modules of the designed ones are imported at the top: a missing one fails collection, it is
never skipped. Stops run two at a time on a thread pool of
:func:`~mrabs_ctrl.simulate.simulate_batch` calls (the compiled core releases the GIL) and
are cached per module, and so are the controllers (one per vehicle, kind and road), so the
invariants are checked on every run without re-simulating or re-designing.

The bars (0.95 for the designed controllers, 0.85 for the baselines, no lock, settling
after a mu-jump) are checked against the physics of the derived MR coil, never against a
measured number: :func:`mrabs_ctrl.compare.actuator_ceiling` bounds the efficiency any
controller can reach with the design's actuator; where it reaches a bar the controller must
meet it, where it does not the test asserts the ceiling is below the bar (no controller can
reach it) and the controller must come within ``FEEDBACK_GAP`` of the ceiling, the cost of
feedback ABS measured on a fast actuator of the same torque (``test_fast_actuator_matrix``).

Reproduce the printed matrix (efficiency, ceiling, fast oracle, fast ceiling, lock) with
``pytest tests/test_closed_loop.py -s`` (the motorcycle rows only in the full suite).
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
from mrabs_ctrl.tyre import get_road
from mrabs_ctrl.vehicle import rear_lift_deceleration

SPEED = 100.0 / 3.6  # [m/s]
DESIGNED = DESIGNED_CONTROLLERS
BASELINES = BASELINE_CONTROLLERS
MATRIX = {
    "motorcycle": ("asphalt_wet", "cobblestone_wet", "snow"),
    "quarter_car": ("asphalt_dry", "asphalt_wet", "snow"),
}
ETA_DESIGNED = 0.95  # efficiency the designed slip controllers must reach [-]
ETA_BASELINE = 0.85  # efficiency the baselines must reach [-]
# Energy closure error (metrics: kinetic energy lost against brake + tyre-slip + resistance
# work, relative): RK4 at the 0.1 ms plant step closes to ~1e-8 on every stop of this file
# (measured max 9.3e-8 over its 90 stops: MR and hydraulic brakes, rear lift, mu-jumps);
# 1e-6 leaves room for platform round-off, none for a missing or wrong energy term.
CLOSURE_TOL = 1e-6  # [-]
SLIP_BAND = 0.02  # mu-jump: slip error band [-]
SETTLE = 0.3  # mu-jump: time allowed to come back into the band with a fast actuator [s]
SETTLE_WINDOW = 0.5  # mu-jump: the band must then hold for this long [s]
WORKERS = 2

# --- the derived coil and its physical ceiling --------------------------------------------------
# The shipped MR brakes' coils follow from their magnetic circuits (docs/model.md#mr-brake,
# docs/model.md#magnetic-circuit): full-supply rise 200-290 ms with the solid steel's eddy
# secondary, and a field torque at i_max only 5-6 % above the dry-asphalt lock torque. No
# controller can brake better than its actuator lets it: mrabs_ctrl.compare.actuator_ceiling
# bounds the efficiency of ANY controller with the design's own coil (a point-mass stop whose
# wheel forces are min(mu* N, T(t)/r), T(t) the torque of the fastest command the driver's
# ramped demand allows). It is computed without the wheel dynamics, the controller or the
# sampled loop, so a stop above it is a bug in one of the two (tests/test_ceiling.py).
CEILING_TOL = 1e-3
"""A simulated efficiency may pass its actuator ceiling by this much [-]: the ceiling's own
numerics (RK4 in time at 1 ms, the resistances on the ceiling's speed, second order)."""
# Where the ceiling is below a bar, no controller can reach the bar with this actuator: the test
# asserts that (the physics limit, stated in the message) and asks the controller to come within
# FEEDBACK_GAP of the ceiling. The ceiling holds the tyre force at the friction peak as soon as
# the torque envelope allows; feedback ABS cannot: it spins the wheel down from the peak to
# 0.9 x the peak slip, cycles, and hands back to the driver below 2 m/s. What that costs was
# measured WITHOUT the slow coil, on the fast actuator of the same torque (oracle_design): the
# designed controllers on the 3 cells where the gap applies (quarter car dry and wet asphalt,
# motorcycle wet asphalt) lose 0.009-0.027 against the fast actuator's own ceiling (worst:
# smc, quarter car, dry asphalt; 0.004-0.007 on the other 3 cells); test_fast_actuator_matrix
# checks that set against this constant, and the derived-coil cells it is applied to are a
# different set.
FEEDBACK_GAP = 0.03  # [-]
# The baselines' bar (0.85) allows them 0.10 more loss than the designed controllers' (0.95):
# below the ceiling they keep that allowance, FEEDBACK_GAP + (ETA_DESIGNED - bar).


@functools.cache
def design(vehicle: str) -> Design:
    return load_design(vehicle)


_CACHE: dict[tuple, SimResult] = {}
CLOSURE: list[float] = []  # every closure error checked in this module
ROWS: dict[tuple[str, str, str], dict[str, float]] = {}  # the printed matrix


@pytest.fixture(scope="module", autouse=True)
def _report_closure():
    yield
    if CLOSURE:
        print(f"\nenergy closure: max {max(CLOSURE):.3g} over {len(CLOSURE)} stops")
    if ROWS:
        print("\nvehicle     controller road              eta  ceiling  fast eta  fast ceil  lock")
        for (v, n, r), row in sorted(ROWS.items()):
            print(
                f"{v:<11} {n:<10} {r:<16} {row.get('eta', math.nan):.4f}  "
                f"{ceiling(v, r).efficiency:.4f}   {row.get('fast', math.nan):.4f}    "
                f"{ceiling(v, r, fast=True).efficiency:.4f}    {row.get('lock', math.nan):.3f}"
            )


@functools.cache
def oracle_design(vehicle: str) -> Design:
    """Every coil replaced by a fast actuator of the same torque limit (tau < 1 ms)."""
    return fast_actuator(design(vehicle))


@functools.cache
def _envelope(vehicle: str, fast: bool, ramp_time: float) -> TorqueEnvelope:
    d = oracle_design(vehicle) if fast else design(vehicle)
    return torque_envelope(d, speed=SPEED, ramp_time=ramp_time)


@functools.cache
def ceiling(vehicle: str, road: str, fast: bool = False, ramp_time: float = 0.2) -> ActuatorCeiling:
    """The actuator ceiling of the derived coil (or of the fast oracle), cached per module."""
    d = oracle_design(vehicle) if fast else design(vehicle)
    return ceiling_stop(d, road, SPEED, _envelope(vehicle, fast, ramp_time))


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


def oracle_stop(vehicle: str, name: str, road: str) -> SimResult:
    """The same controller kind and design procedure on the fast oracle (cached)."""
    key = ("oracle", vehicle, name, road)
    if key not in _CACHE:
        d = oracle_design(vehicle)
        ctl = controller(vehicle, name, road, True)
        _CACHE[key] = simulate_batch(d, ctl, [dict(road=road, speed=SPEED)], workers=1)[0]
    return _CACHE[key]


def test_the_matrix_covers_every_registered_controller() -> None:
    assert set(ALL_CONTROLLERS) == {*DESIGNED, *BASELINES, *REFERENCE_CONTROLLERS}
    assert len(ALL_CONTROLLERS) == len(DESIGNED) + len(BASELINES) + len(REFERENCE_CONTROLLERS)


def _key(vehicle: str, name: str, road: str, scen: dict[str, Any]) -> tuple:
    return (vehicle, name, road, tuple(sorted((k, repr(v)) for k, v in scen.items())))


def stops(vehicle: str, name: str, roads: tuple[str, ...], **scen: Any) -> list[SimResult]:
    """One stop per road, controller built for that road; cached; two threads."""
    d = design(vehicle)
    todo = [r for r in roads if _key(vehicle, name, r, scen) not in _CACHE]
    ctrls = {r: controller(vehicle, name, r, brake=scen.get("brake", "mr")) for r in todo}

    def run(road: str) -> SimResult:
        return simulate_batch(d, ctrls[road], [dict(scen, road=road, speed=SPEED)], workers=1)[0]

    with ThreadPoolExecutor(WORKERS) as pool:
        for road, res in zip(todo, pool.map(run, todo), strict=True):
            _CACHE[_key(vehicle, name, road, scen)] = res
    return [_CACHE[_key(vehicle, name, r, scen)] for r in roads]


def report(res: SimResult, road: str, extra: str = "") -> None:
    m = res.metrics
    print(
        f"\n{res.design:<11} {res.controller:<10} {road:<16} eta = {m['efficiency']:.4f}  "
        f"d = {m['stopping_distance']:7.2f} m (ideal {m['ideal_distance']:6.2f})  "
        f"lock = {m['lock_time']:.3f} s  slip RMS = {m['slip_rms']:.4f}{extra}"
    )


# --- invariants -----------------------------------------------------------------------------
def check_invariants(res: SimResult) -> None:
    """What every stop must satisfy, whatever the controller."""
    m = res.metrics
    assert res.stopped, f"{res.controller}: did not stop within t_max"
    assert math.isfinite(m["efficiency"])
    if m["rear_lift_time"] > 0.0:
        # the quasi-static pitch model leaves its range once the rear wheel lifts: the
        # efficiency may pass 1 there, but then the lift must be on record
        assert np.any(res.rear_lift) and m["min_rear_load"] < 0.0
    else:
        assert m["efficiency"] <= 1.0, f"{res.controller}: efficiency {m['efficiency']} > 1"
    assert np.all(res.omega >= 0.0), "a wheel turned backwards"
    CLOSURE.append(m["energy_closure_error"])
    assert m["energy_closure_error"] <= CLOSURE_TOL, (
        f"{res.controller} on {res.scenario.roads[0].name}: energy closure error "
        f"{m['energy_closure_error']:.4g}"
    )


def check_current(res: SimResult) -> None:
    """Coil current and its command stay within [0, I_max] on every wheel (MR brake)."""
    d = design(res.design)
    for w, wb in enumerate(d.brakes):
        i_max = wb.mr.driver.i_max
        assert res.i[:, w].min() >= -1e-9 and res.i[:, w].max() <= i_max * (1 + 1e-9)
        assert res.i_cmd[:, w].min() >= 0.0 and res.i_cmd[:, w].max() <= i_max


def has_friction_peak(road: str) -> bool:
    return get_road(road).peak_slip < 1.0


def matrix_params(names: tuple[str, ...], slow: tuple[str, ...] = ()) -> list:
    """(vehicle, controller) cases; the vehicles in ``slow`` run in the full suite only."""
    return [
        pytest.param(v, n, id=f"{v}-{n}", marks=[pytest.mark.slow] if v in slow else [])
        for v in MATRIX
        for n in names
    ]


def record(vehicle: str, name: str, road: str, res: SimResult) -> None:
    """Print a derived-coil cell with its ceiling and keep it for the module's matrix."""
    report(res, road, f"  ceiling = {ceiling(vehicle, road).efficiency:.4f}")
    m = res.metrics
    ROWS.setdefault((vehicle, name, road), {}).update(eta=m["efficiency"], lock=m["lock_time"])


# --- one cell of the matrix ---------------------------------------------------------------------
def check_cell(vehicle: str, name: str, road: str, res: SimResult, ref: SimResult, bar: float):
    """Everything a matrix cell (derived coil, 100 km/h, 0.2 s ramp) must satisfy.

    Invariants and current limits; the efficiency at most the actuator ceiling (no controller
    beats the physics); shorter than no ABS on a road with a friction peak; no lock once ABS
    engages; and the bar: met where the ceiling reaches it, else the ceiling is below it (no
    controller can reach the bar with this actuator) and the controller comes within
    ``FEEDBACK_GAP + (ETA_DESIGNED - bar)`` of the ceiling (0.03 for the designed
    controllers, 0.13 for the baselines, whose bar is 0.10 lower).
    """
    m = res.metrics
    eta, top = m["efficiency"], ceiling(vehicle, road).efficiency
    check_invariants(res)
    check_current(res)
    assert eta <= top + CEILING_TOL, f"{name} on {road}: {eta:.4f} above the ceiling {top:.4f}"
    if has_friction_peak(road):
        assert m["stopping_distance"] < ref.metrics["stopping_distance"]
    if m["lock_time"] > 0.0:  # who is responsible: the same design on the fast actuator
        fast = oracle_stop(vehicle, name, road).metrics["lock_time"]
        who = (
            "it locks there too: the controller's"
            if fast > 0.0
            else "it does not lock there: the coil's lag, which this controller does not handle"
        )
        pytest.fail(
            f"{name} on {road} locks a wheel {m['lock_time']:.3f} s; the same design on the "
            f"fast actuator of the same torque locks {fast:.3f} s ({who})"
        )
    if top >= bar:
        assert eta >= bar, f"{name} on {road}: {eta:.4f} < {bar} (the actuator allows {top:.4f})"
    else:
        # the physics limit: with this coil no controller can reach the bar here
        assert top < bar
        gap = FEEDBACK_GAP + (ETA_DESIGNED - bar)
        assert eta >= top - gap, (
            f"{name} on {road}: {eta:.4f}, more than {gap:.2f} (FEEDBACK_GAP + the bar's "
            f"allowance) below the actuator ceiling {top:.4f} (bar {bar} out of reach with "
            "this coil)"
        )


# --- the matrix -------------------------------------------------------------------------------
# the motorcycle rows design 3 roads x 2 wheels (~8 s): full suite; the quick suite keeps the
# quarter-car rows and the motorcycle's rear-lift stop with every controller
@pytest.mark.parametrize("vehicle, name", matrix_params(DESIGNED, slow=("motorcycle",)))
def test_designed_controller_matrix(vehicle: str, name: str) -> None:
    """pid / smc / fuzzy on the derived coil: :func:`check_cell` with the bar 0.95.

    Actuator ceilings at 100 km/h with the 0.2 s ramp (printed with the matrix): quarter car
    0.846 dry asphalt, 0.913 wet, 0.991 snow; motorcycle 0.936 wet asphalt, 0.981 wet
    cobblestone, 0.995 snow. On dry and wet asphalt the 0.95 bar is out of reach for any
    controller with these coils (the coil needs 0.2-0.4 s to bring the torque to the friction
    peak); there the cell must come within FEEDBACK_GAP of its ceiling.
    """
    roads = MATRIX[vehicle]
    runs = stops(vehicle, name, roads)
    base = stops(vehicle, "none", roads)
    for road, res in zip(roads, runs, strict=True):
        record(vehicle, name, road, res)
    for road, res, ref in zip(roads, runs, base, strict=True):
        check_cell(vehicle, name, road, res, ref, ETA_DESIGNED)


@pytest.mark.parametrize("vehicle, name", matrix_params(BASELINES, slow=("motorcycle",)))
def test_baseline_matrix(vehicle: str, name: str) -> None:
    """bang_bang / rule_based on the derived coil: :func:`check_cell` with the bar 0.85
    (out of reach only on the quarter car on dry asphalt, ceiling 0.846)."""
    roads = MATRIX[vehicle]
    runs = stops(vehicle, name, roads)
    base = stops(vehicle, "none", roads)
    for road, res in zip(roads, runs, strict=True):
        record(vehicle, name, road, res)
    for road, res, ref in zip(roads, runs, base, strict=True):
        check_cell(vehicle, name, road, res, ref, ETA_BASELINE)


@pytest.mark.slow  # the fast-oracle designs (the PID's crossover search, ~10 s a vehicle)
@pytest.mark.parametrize("vehicle, name", matrix_params((*DESIGNED, *BASELINES)))
def test_fast_actuator_matrix(vehicle: str, name: str) -> None:
    """The measurement behind FEEDBACK_GAP: the ABS controllers, same design procedure, on
    the fast oracle (same torque limit, tau < 1 ms). Invariants, no lock, at most the fast
    actuator's own ceiling, and the designed controllers within FEEDBACK_GAP of it: what
    feedback ABS itself costs when the actuator is not the limit. The designed controllers
    run where FEEDBACK_GAP is applied (the derived coil's ceiling below 0.95: both asphalt
    cells of the quarter car, wet asphalt on the motorcycle), the baselines everywhere."""
    for road in MATRIX[vehicle]:
        if name in DESIGNED and ceiling(vehicle, road).efficiency >= ETA_DESIGNED:
            continue
        res = oracle_stop(vehicle, name, road)
        top = ceiling(vehicle, road, fast=True).efficiency
        eta = res.metrics["efficiency"]
        ROWS.setdefault((vehicle, name, road), {}).update(fast=eta)
        report(res, road, f"  (fast oracle) ceiling = {top:.4f}")
        check_invariants(res)
        assert res.metrics["lock_time"] == 0.0, f"{name} on the fast actuator locks on {road}"
        assert eta <= top + CEILING_TOL
        bar = ETA_DESIGNED if name in DESIGNED else ETA_BASELINE
        gap = FEEDBACK_GAP + (ETA_DESIGNED - bar)
        assert eta >= top - gap, f"{name} on {road}: fast {eta:.4f}, ceiling {top:.4f}"


@pytest.mark.parametrize("name", tuple(DESIGNED))
def test_designed_controllers_instant_demand(name: str) -> None:
    """Quarter car, dry asphalt, instant demand (``ramp_time=0``): the shortfall from 0.95 is
    the ramp's and the coil's. The fast actuator's ceiling passes 0.95 without the ramp and
    falls below it with the ramp (the ramp alone caps it); the derived coil's ceiling stays
    below 0.95 even without the ramp (0.905: the coil alone caps it). The controllers stay
    under that ceiling, within FEEDBACK_GAP of it, and do not lock."""
    vehicle, road = "quarter_car", "asphalt_dry"
    top = ceiling(vehicle, road, ramp_time=0.0).efficiency
    assert ceiling(vehicle, road, fast=True, ramp_time=0.0).efficiency >= ETA_DESIGNED
    assert ceiling(vehicle, road, fast=True).efficiency < ETA_DESIGNED
    assert top < ETA_DESIGNED
    (res,) = stops(vehicle, name, (road,), ramp_time=0.0)
    report(res, road, f"  (instant demand) ceiling = {top:.4f}")
    check_invariants(res)
    check_current(res)
    assert res.metrics["lock_time"] == 0.0
    eta = res.metrics["efficiency"]
    assert eta <= top + CEILING_TOL, f"{name}: {eta:.4f} above the ceiling {top:.4f}"
    assert eta >= top - FEEDBACK_GAP, (
        f"{name}: {eta:.4f}, more than FEEDBACK_GAP = {FEEDBACK_GAP} below the instant-demand "
        f"ceiling {top:.4f}"
    )


def test_ramp_ceiling_on_dry_asphalt() -> None:
    """The ceiling against two stops that involve no feedback: a constant-current oracle (the
    equilibrium current of 0.9 x peak slip, the best fixed command) with the ramp and with an
    instant demand, and bang-bang (the full demand until the reference slip) on the quarter
    car on dry asphalt. Each stays under its ceiling, and the ceiling orders as the physics:
    the ramp costs (ramped < instant), the slow coil costs (derived < fast)."""
    from mrabs_ctrl.linear import linearize

    vehicle, road = "quarter_car", "asphalt_dry"
    d = design(vehicle)
    lam = 0.9 * get_road(road).peak_slip
    i_eq = linearize(d, speed=SPEED, slip=lam, road=road).operating_point.current
    oracle = make_controller("constant", d, current=i_eq)
    ramped = simulate_batch(d, oracle, [dict(road=road, speed=SPEED)])[0]
    instant = simulate_batch(d, oracle, [dict(road=road, speed=SPEED, ramp_time=0.0)])[0]
    (bang,) = stops(vehicle, "bang_bang", (road,))
    c_ramp, c_inst = ceiling(vehicle, road), ceiling(vehicle, road, ramp_time=0.0)
    for res, what, c in ((ramped, "oracle, ramp", c_ramp), (instant, "oracle, instant", c_inst),
                         (bang, "", c_ramp)):  # fmt: skip
        report(res, road, f"  {what}  ceiling = {c.efficiency:.4f}")
        check_invariants(res)
        assert res.metrics["efficiency"] <= c.efficiency + CEILING_TOL
    assert c_ramp.efficiency < c_inst.efficiency
    for ramp in (0.0, 0.2):
        slow = ceiling(vehicle, road, ramp_time=ramp).efficiency
        assert slow < ceiling(vehicle, road, fast=True, ramp_time=ramp).efficiency


def test_no_abs_reference_locks_and_obeys_invariants() -> None:
    """The reference every ABS must beat: without ABS the wheels lock on every road."""
    for vehicle, roads in MATRIX.items():
        for road, res in zip(roads, stops(vehicle, "none", roads), strict=True):
            report(res, road)
            check_invariants(res)
            check_current(res)
            assert res.metrics["lock_time"] > 0.0


# --- motorcycle on dry asphalt: rear lift -------------------------------------------------------
@pytest.mark.parametrize("name", ALL_CONTROLLERS)
def test_motorcycle_dry_asphalt_rear_lift(name: str) -> None:
    """Motorcycle on dry asphalt: the stop is limited by rear lift, not by friction.

    Peak friction 1.17 exceeds the lift deceleration g a/h = 1.167 g (a = 0.70 m, h = 0.60 m),
    so braking at the friction peak unloads the rear wheel; the ideal stop is capped at the
    lift deceleration. The quasi-static pitch model cannot follow a lifted wheel (it sets
    the rear load to zero and carries on), so efficiencies near or above 1 are outside its
    validity. Asserted: the front wheel never locks under ABS (lock = crash); the rear is
    reported lifted exactly when the balance's rear load is negative; the designed
    controllers, braking at 0.9 x the peak slip where mu g > g a/h, lift it; without ABS the
    locked front slides at mu(1) = 0.76 g < g a/h and the rear never lifts after the lock;
    and the invariants.
    """
    (res,) = stops("motorcycle", name, ("asphalt_dry",))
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
    check_current(res)


# --- mu-jumps -----------------------------------------------------------------------------------
JUMPS = [("asphalt_dry", "asphalt_wet"), ("asphalt_wet", "asphalt_dry")]


def jump_stop(name: str, start: str, after: str) -> SimResult:
    return stops("quarter_car", name, (start,), road_changes=((15.0, after),), change_by="speed")[0]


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
        linearize(d, speed=15.0, slip=0.9 * get_road(r).peak_slip, road=r).operating_point.current
        for r in (start, after)
    )
    coil, drv = coil_dynamics(mr), brake_driver(mr)
    psi0 = float(np.interp(i_a, coil.tables.current, coil.tables.flux_linkage))
    volt = drv.supply_voltage if i_b > i_a else -drv.supply_voltage
    # the amplifier's current limits [0, i_max] (docs/model.md#coil-and-amplifier): down,
    # the coil current reaches 0 and the solid steel's eddy secondary sets the rest
    (t,) = voltage_step(coil, volt, psi0, (i_b,), limits=(0.0, drv.i_max))
    return t


@pytest.mark.parametrize(
    "name, start, after",
    [pytest.param(n, a, b, id=f"{n}-{a}-to-{b}") for n in DESIGNED for a, b in JUMPS],
)
def test_mu_jump_designed(name: str, start: str, after: str) -> None:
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
    res = jump_stop(name, start, after)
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


@pytest.mark.parametrize(
    "name, start, after",
    [pytest.param(n, a, b, id=f"{n}-{a}-to-{b}") for n in BASELINES for a, b in JUMPS],
)
def test_mu_jump_baselines(name: str, start: str, after: str) -> None:
    """The baselines cycle by design (no settling), but they must not lock either wheel
    across the jump and must still beat no ABS."""
    res = jump_stop(name, start, after)
    ref = jump_stop("none", start, after)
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
    delay), wet asphalt: both stop, the report shows distance, slip RMS and time to first
    slip peak for each, neither beats the ideal stop, and the MR stop stays under its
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
        assert 0.0 < run.efficiency <= 1.0
    assert cmp.mr.efficiency <= ceiling(vehicle, "asphalt_wet").efficiency + CEILING_TOL
    check_current(cmp.mr.result)
    text = cmp.to_text()
    assert "mr" in text and "hydraulic" in text and "slip RMS" in text and "t_peak" in text


# --- extended: the same matrix on the hydraulic brake (recorded, slow) --------------------------
@pytest.mark.slow
@pytest.mark.parametrize("vehicle, name", matrix_params((*BASELINES, *DESIGNED)))
def test_hydraulic_brake_matrix_recorded(vehicle: str, name: str) -> None:
    """Every controller on the hydraulic brake (lag + transport delay): recorded for the
    MR-vs-hydraulic comparison; asserts the invariants and that ABS still beats no ABS."""
    roads = MATRIX[vehicle]
    runs = stops(vehicle, name, roads, brake="hydraulic")
    base = stops(vehicle, "none", roads, brake="hydraulic")
    for road, res in zip(roads, runs, strict=True):
        report(res, road, "  (hydraulic)")
    for res, ref in zip(runs, base, strict=True):
        check_invariants(res)
        assert res.metrics["stopping_distance"] < ref.metrics["stopping_distance"]
