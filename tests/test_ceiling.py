"""The actuator ceiling (mrabs_ctrl.compare.ceiling): the ideal stop as its fast limit, a
closed form with a linear torque ramp, its order in the actuator's speed, and the invariant
that no simulated stop passes it (two independent computations: the point-mass bound and
the closed loop with wheel dynamics, controller and sampled command)."""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math

import numpy as np
import pytest

from mrabs_ctrl import Design, load_design, make_controller, simulate_batch
from mrabs_ctrl.brake import field_torque, viscous_coefficient
from mrabs_ctrl.coil_drive import coil_step_response
from mrabs_ctrl.compare import (
    TorqueEnvelope,
    actuator_ceiling,
    ceiling_stop,
    fast_actuator,
    torque_envelope,
)
from mrabs_ctrl.design import G, check_design
from mrabs_ctrl.tyre import get_road

SPEED = 100.0 / 3.6  # [m/s]
CEILING_TOL = 1e-3  # a simulated efficiency may pass the ceiling by this (its numerics) [-]


@functools.cache
def design(vehicle: str) -> Design:
    return load_design(vehicle)


@functools.cache
def fast_design(vehicle: str) -> Design:
    """Every coil replaced by a fast actuator of the same torque limit (tau < 1 ms)."""
    return fast_actuator(design(vehicle))


@pytest.mark.parametrize("vehicle", ["quarter_car", "motorcycle"])
def test_fast_actuator_without_ramp_is_the_ideal(vehicle: str) -> None:
    """A coil of tau < 1 ms with an instant demand and torque above the lock torque caps
    nothing but its first millisecond: the ceiling is the metrics' ideal stop."""
    c = actuator_ceiling(fast_design(vehicle), "asphalt_wet", SPEED, ramp_time=0.0)
    assert abs(c.efficiency - 1.0) <= 1e-3
    assert c.torque_limited_time <= 2e-3


def test_linear_torque_ramp_closed_form() -> None:
    """Quarter car without resistances, torque bound ``T(t) = T_top min(t / t_r, 1)`` with
    ``T_top = 2 r mu* m g``: torque-limited deceleration ``T(t) / (m r)`` until ``t_1 = t_r /
    2``, then ``mu* g``. Closed form: ``v_1 = v_0 - c t_1^2 / 2``, ``s_1 = v_0 t_1 - c t_1^3 /
    6`` with ``c = T_top / (t_r m r)``, then ``(v_1^2 - v_stop^2) / (2 mu* g)``."""
    d = design("quarter_car")
    road = get_road("asphalt_wet")
    mu, m = road.peak_mu, d.vehicle.mass
    r = d.vehicle.wheels[0].radius
    t_r, step, v0, v_stop = 0.2, 1e-4, SPEED, 0.1
    t_top = 2.0 * r * mu * m * G
    t = np.arange(int(round(1.0 / step)) + 1) * step
    env = TorqueEnvelope(step, (t_top * np.minimum(t / t_r, 1.0))[:, None])
    c = ceiling_stop(d, road, v0, env, v_stop=v_stop, resistances=False)
    k = t_top / (t_r * m * r)
    t1 = 0.5 * t_r
    v1 = v0 - 0.5 * k * t1**2
    s = v0 * t1 - k * t1**3 / 6.0 + (v1**2 - v_stop**2) / (2.0 * mu * G)
    assert c.distance == pytest.approx(s, rel=1e-6)
    assert c.ideal_distance == pytest.approx((v0**2 - v_stop**2) / (2.0 * mu * G), rel=1e-5)
    assert c.efficiency == pytest.approx(c.ideal_distance / s, rel=1e-5)
    assert abs(c.torque_limited_time - t1) <= 1.5e-3  # one stop step


def test_envelope_of_a_step_is_the_coil_step_response() -> None:
    """With an instant demand the envelope is the field torque of the coil's full-supply
    step (:func:`mrabs_ctrl.coil_drive.coil_step_response`, its own RK4 step) plus the
    viscous torque at the initial wheel speed."""
    d = design("quarter_car")
    wb = d.brakes[0]
    env = torque_envelope(d, speed=SPEED, ramp_time=0.0)
    t, i_s, _ = coil_step_response(wb, wb.mr.driver.i_max, 0.4, dt=1e-4)
    visc = viscous_coefficient(wb.mr) * SPEED / d.vehicle.wheels[0].radius
    ref = np.maximum.accumulate(field_torque(wb.mr, i_s)) + visc
    top = float(field_torque(wb.mr, wb.mr.driver.i_max))
    got = np.array([env(x)[0] for x in t])
    assert np.max(np.abs(got - ref)) <= 2e-3 * top
    # the shipped coil is slow: its torque needs > 0.1 s to reach 90 % of the top
    assert env.time_to(np.array([0.9 * top]))[0] > 0.1


def test_a_slower_actuator_gives_a_lower_ceiling() -> None:
    """Quarter car, wet asphalt, instant demand: the fast coil > laminated steel (no eddy
    secondary) at 1.5 x the supply > laminated > the shipped solid steel; the 0.2 s ramp
    lowers the ceiling of both the fast and the shipped coil."""
    d = design("quarter_car")

    def variant(eddy: str, scale: float = 1.0) -> Design:
        wb = d.brakes[0]
        drv = dataclasses.replace(wb.mr.driver, supply_voltage=scale * wb.mr.driver.supply_voltage)
        mag = dataclasses.replace(wb.mr.magnetic, eddy=eddy)
        mr = dataclasses.replace(wb.mr, driver=drv, magnetic=mag)
        return check_design(dataclasses.replace(d, brakes=(dataclasses.replace(wb, mr=mr),)))

    def eta(des: Design, ramp: float = 0.0) -> float:
        return actuator_ceiling(des, "asphalt_wet", SPEED, ramp_time=ramp).efficiency

    assert d.brakes[0].mr.magnetic.eddy == "solid"
    fast = fast_design("quarter_car")
    order = [eta(fast), eta(variant("none", 1.5)), eta(variant("none")), eta(d)]
    assert all(a > b for a, b in itertools.pairwise(order)), order
    assert eta(fast, 0.2) < order[0]
    assert eta(d, 0.2) < order[-1]


def test_simulated_stops_stay_under_the_ceiling() -> None:
    """The invariant: seeded draws of demand ramp and final demand, four controllers (smc
    designed for the road, bang-bang, no ABS, a random constant current) on dry and wet
    asphalt, and the motorcycle on wet asphalt; every stop's efficiency is at most its
    ceiling + CEILING_TOL, and both use the same ideal stop."""
    rng = np.random.default_rng(20261215)
    cases = []
    d = design("quarter_car")
    i_max = d.brakes[0].mr.driver.i_max
    roads = ("asphalt_dry", "asphalt_wet")
    fixed = {
        r: [make_controller(n, d, road=r) for n in ("smc", "bang_bang", "none")] for r in roads
    }
    for _ in range(3):
        ramp, demand = float(rng.uniform(0.0, 0.3)), float(rng.uniform(0.7, 1.0))
        const = make_controller("constant", d, current=float(rng.uniform(0.3, 1.0)) * i_max)
        for road in roads:
            cases.append((d, road, ramp, demand, [*fixed[road], const]))
    moto = design("motorcycle")
    cases.append(
        (moto, "asphalt_wet", 0.2, 1.0, [make_controller(n, moto) for n in ("bang_bang", "none")])
    )
    worst = -math.inf
    for des, road, ramp, demand, ctrls in cases:
        c = actuator_ceiling(des, road, SPEED, ramp_time=ramp, demand=demand)
        scen = dict(road=road, speed=SPEED, ramp_time=ramp, demand=demand)
        for ctl in ctrls:
            (res,) = simulate_batch(des, ctl, [scen], workers=1)
            m = res.metrics
            assert res.stopped
            assert m["ideal_distance"] == pytest.approx(c.ideal_distance, rel=1e-12)
            worst = max(worst, m["efficiency"] - c.efficiency)
            assert m["efficiency"] <= c.efficiency + CEILING_TOL, (
                f"{des.vehicle.kind} {res.controller} on {road} (ramp {ramp:.3f} s, demand "
                f"{demand:.3f}): {m['efficiency']:.4f} above the ceiling {c.efficiency:.4f}"
            )
    print(f"\nlargest efficiency - ceiling over the sample: {worst:.4f}")
