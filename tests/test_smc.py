"""Sliding-mode slip controller: switching gain, reaching law, chatter, kernel, closed loop."""

from __future__ import annotations

import functools
import itertools

import numpy as np
import pytest

from _margins import check_margins
from conftest import meas as _meas
from mrabs_ctrl import make_controller, simulate
from mrabs_ctrl.controllers import smc
from mrabs_ctrl.controllers.smc.kernel import G_K
from mrabs_ctrl.controllers.torque_map import current_for_torque, field_torque_at
from mrabs_ctrl.design import G
from mrabs_ctrl.tyre import get_road

DT = 1e-3


@pytest.fixture(scope="module")
def rec(qc):
    return smc.design_smc(qc)


@pytest.fixture(scope="module")
def ctl(qc, rec):
    return smc.smc_from_design(qc, rec)


meas = functools.partial(_meas, ref=0.15)


def _worst_reaching(qc, rec, gains, v):
    """max of ``S dS/dt + eta |S|`` over the uncertainty box, outside the layer, at the
    reference slip: <= 0 where the reaching condition ``S dS/dt <= -eta |S|`` holds.

    The box: mu in mu_hat (1 +- 0.3), Fz in Fz_hat (1 +- 0.3), errors |e| <= 0.5, S on
    either side of the layer; the wheel written out from the quarter car's equations."""
    lam_r = 0.9 * get_road("asphalt_dry").peak_slip
    mu_hat = float(get_road("asphalt_dry").mu(lam_r))
    wheel = qc.vehicle.wheels[0]
    r, j, m = wheel.radius, wheel.effective_inertia, qc.vehicle.mass
    c = j * v / r
    phi = rec.boundary_layer[0]
    worst = -np.inf
    for f_mu, f_fz, e, side in itertools.product((0.7, 1.3), (0.7, 1.3), (-0.5, 0, 0.5), (-1, 1)):
        big_s = 2.0 * phi * side
        integ = big_s - c * e
        t_cmd = smc.smc_torque(gains, lam_r - e, e, integ, v)
        mu, fz = f_mu * mu_hat, f_fz * rec.wheel_load[0]
        d = mu * fz / m  # the quarter car's true deceleration
        t_tyre = r * fz * mu + (j / r) * (1.0 - lam_r) * d
        s_dot = t_tyre - t_cmd + c * rec.lam_i[0] * e - (j / r) * d * e
        worst = max(worst, big_s * s_dot + rec.eta * abs(big_s))
    return worst


@pytest.mark.parametrize("v", [5.0, 27.0])
def test_reaching_condition_holds_over_the_uncertainty_box(qc, ctl, rec, v):
    # outside the layer, at the reference slip: S dS/dt <= -eta |S| for every corner
    assert rec.wheel_load[0] == pytest.approx(qc.vehicle.mass * G, rel=1e-9)  # Fz = m g
    assert _worst_reaching(qc, rec, np.asarray(ctl.gains[0]), v) <= 0.0


def test_switching_gain_is_no_larger_than_the_box_needs(qc, ctl, rec):
    """The switching gain is the reaching condition's: 2 eta less and it fails on the box."""
    g = np.array(ctl.gains[0])
    assert g[G_K] == rec.switching_gain[0]
    g[G_K] -= 2.0 * rec.eta
    assert max(_worst_reaching(qc, rec, g, v) for v in (5.0, 27.0)) > 0.0


def test_in_layer_margins_are_the_margins_of_the_loop(qc, rec):
    """Inside the layer the law is linear: its recorded margins are where an independent root
    search finds the crossovers of the loop (tests/_margins.py), and they meet the spec."""
    ind = check_margins(rec.loop(qc), rec.margins[0])
    assert rec.margins[0].closed_loop_stable and ind.pm.min() >= 45.0
    assert 20.0 * np.log10(ind.gm.min()) >= 6.0


def test_boundary_layer_limits_chatter(qc, rec):
    wide = simulate(qc, smc.smc_from_design(qc, rec), ramp_time=0.0).metrics
    thin_rec = smc.design_smc(qc, bandwidth=5000.0, integral=rec.lam_i[0])
    thin = simulate(qc, smc.smc_from_design(qc, thin_rec), ramp_time=0.0).metrics
    # total variation of the command [A]: the default layer ~7 A over the stop (the
    # unavoidable apply and release), a layer 100x thinner chatters at the coil's rate
    assert wide["current_tv"] < 10.0
    assert thin["current_tv"] > 50.0 * wide["current_tv"]


# --- kernel ------------------------------------------------------------------------------------
def test_bumpless_engagement(ctl):
    # 30 % of i_max (was 1.9 A of the 6 A coil): inside the boundary layer, where the
    # integrator can absorb the difference (measured: up to ~8 A at this slip)
    u, st = ctl.step(ctl.init() + 7.0, meas(0.13, current=6.0, first=1.0))
    assert u == pytest.approx(6.0, abs=1e-9)
    assert st[0, smc.S_STARTED] == 1.0


def test_inner_current_loop(ctl):
    bp_row = ctl.gains[0, smc.G_BP :]
    _, st = ctl.step(ctl.init(), meas(0.15, current=2.0, first=1.0))
    u, st = ctl.step(st, meas(0.15, current=1.8))
    i_star = current_for_torque(bp_row, st[0, smc.S_TLAST])
    assert u == pytest.approx(i_star + 1.0 * (i_star - 1.8), rel=1e-12)


def test_conditional_integration_against_the_demand(ctl):
    _, st = ctl.step(ctl.init(), meas(0.15, current=1.0, first=1.0))
    i0 = st[0, smc.S_I]
    for _ in range(1000):  # too little slip, demand far below what the law wants
        u, st = ctl.step(st, meas(0.05, demand=0.5, current=0.5))
        assert 0.0 <= u <= 0.5
    assert abs(st[0, smc.S_I] - i0) <= 1e-6 * (1.0 + abs(i0))  # frozen: no windup
    assert field_torque_at(ctl.gains[0, smc.G_BP :], u) > 0.0


# --- closed loop -------------------------------------------------------------------------------
def test_quarter_car_stop_from_100_kmh(qc):
    ctl = make_controller("smc", qc, road="asphalt_dry")
    res = simulate(qc, ctl, road="asphalt_dry", ramp_time=0.0)
    m = res.metrics
    # the derived coil (lag ~0.16 s, 5 % torque above the lock torque at i_max) caps it:
    # measured 0.8905; the fast-actuator oracle and the bars are in test_closed_loop.py
    assert m["stopped"] and m["efficiency"] >= 0.8905 - 0.01
    assert m["lock_time"] == 0.0
    i_max = qc.brakes[0].mr.driver.i_max
    assert np.all((res.i_cmd >= 0.0) & (res.i_cmd <= i_max))
    assert np.isfinite(m["current_tv"]) and m["current_tv"] > 0.0
    ramped = simulate(qc, ctl, road="asphalt_dry").metrics  # default 0.2 s demand ramp
    # measured 0.8328 with the ramp (fast oracle 0.9175)
    assert ramped["efficiency"] >= 0.8328 - 0.01 and ramped["lock_time"] == 0.0
    assert ramped["efficiency"] <= m["efficiency"]  # the ramp only delays the brake
