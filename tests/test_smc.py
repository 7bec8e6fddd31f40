"""Sliding-mode slip controller: switching gain, reaching law, chatter, kernel, closed loop."""

from __future__ import annotations

import functools
import itertools
import math

import control
import numpy as np
import pytest

from _margins import check_margins
from conftest import meas as _meas
from mrabs_ctrl import make_controller, simulate
from mrabs_ctrl.controllers import smc
from mrabs_ctrl.controllers.actuator import actuator_time
from mrabs_ctrl.controllers.defaults import SAMPLE_TIME
from mrabs_ctrl.controllers.smc.kernel import G_K, G_KD, G_LAMI, G_WB
from mrabs_ctrl.controllers.smc.record import gains_row, in_layer_controller
from mrabs_ctrl.controllers.torque_map import current_for_torque, field_torque_at
from mrabs_ctrl.design import G
from mrabs_ctrl.linear import linearize
from mrabs_ctrl.linear.wheel_plant import wheel_plant
from mrabs_ctrl.magnetic.brake_model import brake_driver, coil_dynamics, coil_time_constant
from mrabs_ctrl.magnetic.response import voltage_step
from mrabs_ctrl.tyre import burckhardt, get_road

DT = 1e-3


@pytest.fixture(scope="module")
def rec(qc):
    return smc.design_smc(qc)


@pytest.fixture(scope="module")
def ctl(qc, rec):
    return smc.smc_from_design(qc, rec)


meas = functools.partial(_meas, ref=0.15)


def _worst_reaching(qc, rec, gains, v, e_abs=None):
    """max of ``sigma dsigma/dt + eta |sigma|`` over the uncertainty box, outside the layer, at
    the reference slip, before the integral has moved (``I = 0``): <= 0 where the reaching
    condition ``sigma dsigma/dt <= -eta |sigma|`` holds.

    The box: mu in mu_hat (1 +- 0.3), Fz in Fz_hat (1 +- 0.3), the error on either side just
    outside the layer (``|sigma| = c |e| = 1.01 Phi``) and at ``|e| = 1``; the wheel written out
    from the quarter car's equations, ``dsigma/dt = T_tyre - T - (J/R) d e``, with the law's
    slip-rate term on the true rate ``c de/dt = T_tyre - T`` (solved for ``T``)."""
    lam_r = 0.9 * get_road("asphalt_dry").peak_slip
    mu_hat = float(get_road("asphalt_dry").mu(lam_r))
    wheel = qc.vehicle.wheels[0]
    r, j, m = wheel.radius, wheel.effective_inertia, qc.vehicle.mass
    c = j * v / r
    phi = gains[G_K] / gains[G_WB]
    sizes = (1.01 * phi / c, 1.0) if e_abs is None else (e_abs,)
    worst = -np.inf
    for f_mu, f_fz, e_size, side in itertools.product((0.7, 1.3), (0.7, 1.3), sizes, (-1, 1)):
        e = side * e_size
        assert c * abs(e) >= phi  # outside the layer
        t_0 = smc.smc_torque(gains, lam_r - e, e, 0.0, v, 0.0)
        mu, fz = f_mu * mu_hat, f_fz * rec.wheel_load[0]
        d = mu * fz / m  # the quarter car's true deceleration
        t_tyre = r * fz * mu + (j / r) * (1.0 - lam_r) * d
        # T = T_0 + k_d c de/dt with c de/dt = T_tyre - T (linear in the rate: T_0 + k_d x)
        k_rate = smc.smc_torque(gains, lam_r - e, e, 0.0, v, 1.0 / c) - t_0  # k_d [N m per N m]
        t_cmd = (t_0 + k_rate * t_tyre) / (1.0 + k_rate)
        sigma, s_dot = c * e, t_tyre - t_cmd - (j / r) * d * e
        worst = max(worst, sigma * s_dot + rec.eta * abs(sigma))
    return worst


@pytest.mark.parametrize("v", [5.0, 27.0])
def test_reaching_condition_holds_over_the_uncertainty_box(qc, ctl, rec, v):
    # outside the layer, at the reference slip: sigma dsigma/dt <= -eta |sigma| for every corner
    assert rec.wheel_load[0] == pytest.approx(qc.vehicle.mass * G, rel=1e-9)  # Fz = m g
    assert _worst_reaching(qc, rec, np.asarray(ctl.gains[0]), v) <= 0.0


def test_switching_gain_is_no_larger_than_the_box_needs(qc, ctl, rec):
    """The switching gain is the reaching condition's. The bound takes no credit for the
    law's ``c lam_i e`` term (it helps, ``-c^2 lam_i e^2``), so it is checked without it
    (``lam_i = 0``); just outside the layer (``|e|`` small) the bound's allowance for the
    ``(J/R) d e`` term, ``(1 + k_d)(1 + rho)(J/R) g mu_hat* (1 - |e|)``, is unused: 2 (1 + k_d)
    eta more than that taken off ``K`` and the condition fails on the box."""
    g = np.array(ctl.gains[0])
    assert g[G_K] == rec.switching_gain[0]
    assert g[G_KD] == rec.slip_rate_gain > 0.0
    kd1 = 1.0 + rec.slip_rate_gain
    g[G_LAMI] = 0.0
    wheel = qc.vehicle.wheels[0]
    allowance = kd1 * (1.0 + rec.rho) * (wheel.effective_inertia / wheel.radius) * G
    allowance *= get_road("asphalt_dry").peak_mu
    g[G_K] -= 2.0 * kd1 * rec.eta + allowance
    v = 27.0
    e_abs = 1.01 * (g[G_K] / g[G_WB]) * wheel.radius / (wheel.effective_inertia * v)
    assert _worst_reaching(qc, rec, g, v, e_abs) > 0.0


def test_in_layer_margins_are_the_margins_of_the_loop(qc, rec):
    """Inside the layer the law is linear: its recorded margins are where an independent root
    search finds the crossovers of the loop (tests/_margins.py), and they meet the spec."""
    ind = check_margins(rec.loop(qc), rec.margins[0])
    assert rec.margins[0].closed_loop_stable and ind.pm.min() >= 45.0
    assert 20.0 * np.log10(ind.gm.min()) >= 6.0


def test_boundary_layer_limits_chatter(qc, rec):
    """A layer 50x thinner than the designed one chatters: the total variation of the current
    command [A] grows by more than 10x (the inner current loop, ``K_c`` ~ 30 on this coil,
    amplifies every move of the torque command, so the designed layer's own TV is that of
    a few apply/release swings of the coil, at most 5 x 2 I_max)."""
    wide = simulate(qc, smc.smc_from_design(qc, rec), ramp_time=0.0).metrics
    thin_rec = smc.design_smc(qc, bandwidth=50.0 * rec.bandwidth[0], integral=rec.lam_i[0])
    thin = simulate(qc, smc.smc_from_design(qc, thin_rec), ramp_time=0.0).metrics
    i_max = qc.brakes[0].mr.driver.i_max
    assert wide["current_tv"] < 5.0 * 2.0 * i_max
    assert thin["current_tv"] > 10.0 * wide["current_tv"]


# --- the actuator ------------------------------------------------------------------------------
def test_current_gain_quickens_every_actuator_to_the_same_lag(qc, mc, rec):
    """``K_c`` brings the slowest wheel's actuator to ``tau_q = QUICK_SAMPLES dt``; the sampled
    inner loop's pole ``z = e^{-dt/tau} - (1 - e^{-dt/tau}) K_c`` stays real and inside the unit
    circle for the coil's lag over its whole current range (10 % to 100 % of I_max), and an
    actuator already faster than ``tau_q`` keeps the least gain."""
    dt = SAMPLE_TIME
    for d, r in ((qc, rec), (mc, smc.design_smc(mc, road="asphalt_wet"))):
        taus = [actuator_time(d, w) for w in range(d.vehicle.n_wheels)]
        assert max(taus) / (1.0 + r.current_gain) == pytest.approx(smc.QUICK_SAMPLES * dt)
        for w, wb in enumerate(d.brakes):
            for i in np.linspace(0.1, 1.0, 10) * wb.mr.driver.i_max:
                p = math.exp(-dt / coil_time_constant(wb.mr, i))
                z = p - (1.0 - p) * r.current_gain
                assert 0.0 < z < 1.0, (d.name, w, i, z)
            # the boundary layer sits at half the quickened corner (zeta = 1/sqrt 2)
            assert r.bandwidth[w] == pytest.approx((1.0 + r.current_gain) / (2.0 * taus[w]))
    assert smc.current_gain_for(0.1 * dt, dt) == smc.DEFAULT_CURRENT_GAIN


def _loop_poles(qc, rec, tau=None):
    """Slowest closed-loop poles of the in-layer law on the linear slip model (the inner
    current loop, the Padé ZOH delay), the coil's lag at the operating current or ``tau``
    [s]; and the model's ``a`` [1/s] and lag [s]."""
    pl = wheel_plant(
        qc, 0, speed=rec.speed, slip=rec.slip_ref[0], road=rec.road, delay=0.5 * SAMPLE_TIME
    )
    ss = pl.model.plant
    a_mat, b_mat = np.array(ss.A), np.array(ss.B)
    tau_m = -1.0 / a_mat[1, 1]  # state "i": tau di/dt = i_cmd(delayed) - i
    if tau is not None:
        a_mat[1, :] *= tau_m / tau
        b_mat[1, :] *= tau_m / tau
    c_i = np.zeros((1, a_mat.shape[0]))
    c_i[0, 1] = 1.0
    k_c = rec.current_gain
    inner = control.ss(a_mat - k_c * b_mat @ c_i, (1.0 + k_c) * b_mat, np.asarray(ss.C)[:1], 0.0)
    row = gains_row(qc, 0, get_road(rec.road), rec)
    c = in_layer_controller(row, rec.slip_ref[0], rec.speed)
    poles = control.poles(control.feedback(c * control.tf(inner) / pl.brake_gain, 1))
    return poles[np.argsort(np.abs(poles))], -a_mat[0, 0], tau_m if tau is None else tau


def test_in_layer_triple_pole(qc):
    """The design's ``k_d = 1/2``, ``w_b = 1/(2 tau_q)``, ``lam_i = 1/(4 tau_q)`` make the
    cubic ``tau_q s^3 + (1 + k_d) s^2 + (lam_i + w_b) s + w_b lam_i`` equal to
    ``tau_q (s + 1/(2 tau_q))^3``; and on the linear slip model with the design's lag (the
    coil row of the model set to ``actuator_time``), the ideal rate (``w_f`` = 1e7 1/s) and
    the ZOH delay, the three slowest poles are real, lie within a factor 2 of
    ``-1/(2 tau_q)`` (the tyre's ``a`` and the delay split a triple root as their cube
    root), and their geometric mean is ``1/(2 tau_q)`` within 10 % (the cubic's constant
    term ``w_b lam_i / tau_q = p^3`` does not depend on ``a``)."""
    rec = smc.design_smc(qc, rate_filter=1e7)
    tau = actuator_time(qc, 0)
    tau_q = tau / (1.0 + rec.current_gain)
    p = 1.0 / (2.0 * tau_q)
    wb, li, kd = rec.bandwidth[0], rec.lam_i[0], rec.slip_rate_gain
    np.testing.assert_allclose(
        [tau_q, 1.0 + kd, li + wb, wb * li], tau_q * np.poly([-p, -p, -p]), rtol=1e-12
    )
    poles, _, _ = _loop_poles(qc, rec, tau)
    slow = poles[:3]
    assert np.all(np.abs(slow.imag) < 1e-6 * np.abs(slow))
    assert np.all((-slow.real > 0.5 * p) & (-slow.real < 2.0 * p))
    assert np.prod(-slow.real) ** (1.0 / 3.0) == pytest.approx(p, rel=0.1)


def test_in_layer_poles_are_where_the_derivation_puts_them(qc, rec):
    """Closed-loop poles of the in-layer law on the linear slip model (coil lag at the
    operating current, the inner current loop, the slip-rate filter, the Padé ZOH delay)
    against the derivation's quartic ``(tau_q s^3 + (1 + a tau_q) s^2 + a s)(s/w_f + 1) +
    k_d s^2 + (s/w_f + 1)((lam_i + w_b) s + w_b lam_i)`` with ``a`` and ``tau_q`` read off
    the same model: the slow pair within 2 %, the fast pair within 20 % (the half-sample
    delay the quartic leaves out)."""
    poles, a, tau = _loop_poles(qc, rec)
    assert np.all(poles.real < 0.0)
    tau_q = tau / (1.0 + rec.current_gain)
    wb, li, kd, wf = rec.bandwidth[0], rec.lam_i[0], rec.slip_rate_gain, rec.rate_filter[0]
    assert li == pytest.approx(wb / 2.0) and wf == pytest.approx(smc.RATE_FILTER * wb)
    quartic = np.polyadd(
        np.polymul([1.0 / wf, 1.0], [tau_q, 1.0 + a * tau_q, a, 0.0]),
        np.polyadd(np.polymul([1.0 / wf, 1.0], [0.0, li + wb, wb * li]), [kd, 0.0, 0.0]),
    )
    roots = np.roots(quartic)
    roots = roots[np.argsort(np.abs(roots))]
    slow = poles[:4]  # the Padé poles are a decade faster
    for k in (0, 2):
        pc, pp = roots[k], slow[k]
        assert abs(pp - pc) <= (0.02 if k == 0 else 0.2) * abs(pc), (pp, pc)


def test_mu_jump_on_a_tuning_road_settles(qc):
    """Quarter car from 60 km/h on a wet concrete (0.7 x concrete_dry) that turns dry at
    10 m/s (a road of the tuning set, not of the validation): no lock, and the slip is back
    within +-0.02 of its reference within 0.3 s plus the coil's full-supply time to move the
    field to the new equilibrium (:func:`mrabs_ctrl.magnetic.response.voltage_step`), and
    stays there for 0.3 s."""
    dry = get_road("concrete_dry")
    wet = burckhardt("concrete_wet", *(dry.params[:3] * np.array([0.7, 1.0, 0.7])))
    ctl = smc.smc_controller(qc, road=wet)
    res = simulate(qc, ctl, road=wet, speed=60 / 3.6, road_changes=((10.0, dry),),
                   change_by="speed")  # fmt: skip
    assert res.metrics["lock_time"] == 0.0
    k = int(np.argmax(res.segment == 1))
    assert res.segment[k] == 1
    mr = qc.brakes[0].mr
    i_a, i_b = (
        linearize(qc, speed=10.0, slip=0.9 * r.peak_slip, road=r).operating_point.current
        for r in (wet, dry)
    )
    coil, drv = coil_dynamics(mr), brake_driver(mr)
    psi0 = float(np.interp(i_a, coil.tables.current, coil.tables.flux_linkage))
    limits = (-drv.i_max if drv.bridge else 0.0, drv.i_max)
    (t_move,) = voltage_step(coil, drv.supply_voltage, psi0, (i_b,), limits=limits)
    limit = 0.3 + t_move
    span = (res.t >= res.t[k]) & (res.t <= res.t[k] + limit + 0.3) & res.abs_active
    assert res.t[span][-1] >= res.t[k] + limit + 0.25, "ABS ended too soon"
    out = np.nonzero(span & (np.abs(res.slip[:, 0] - res.slip_ref[:, 0]) > 0.02))[0]
    settle = res.t[out[-1]] - res.t[k] if out.size else 0.0
    print(f"settle {settle:.3f} s, limit {limit:.3f} s (t_move {t_move:.3f} s)")
    assert settle <= limit


# --- kernel ------------------------------------------------------------------------------------
def test_bumpless_engagement(ctl):
    # 30 % of i_max (was 1.9 A of the 6 A coil): inside the boundary layer, where the
    # integrator can absorb the difference (measured: up to ~8 A at this slip)
    u, st = ctl.step(ctl.init() + 7.0, meas(0.13, current=6.0, first=1.0))
    assert u == pytest.approx(6.0, abs=1e-9)
    assert st[0, smc.S_STARTED] == 1.0


def test_slip_rate_filter_follows_a_slip_ramp_and_resets(ctl):
    """The rate state is the first-order filter ``w_f`` of the slip's backward difference:
    on a slip ramp ``lam = lam_0 + k h t`` it settles to ``de/dt = -k h`` (a ramp through
    ``1 / (s / w_f + 1)`` lags but keeps its slope), after the filter's ``n`` steps it has
    ``1 - (1 + w_f dt)^(-n)`` of it (backward Euler), and ``M_FIRST`` starts it at zero."""
    w_f = ctl.info["wheels"]["wheel"]["rate_filter"]
    _, st = ctl.step(ctl.init(), meas(0.14, first=1.0))
    assert st[0, smc.S_RATE] == 0.0
    rate, n = 0.5, 20  # slip rising at 0.5 1/s
    for k in range(1, n + 1):
        _, st = ctl.step(st, meas(0.14 + rate * k * DT, current=2.0))
    expected = -rate * (1.0 - (1.0 + w_f * DT) ** (-n))
    assert st[0, smc.S_RATE] == pytest.approx(expected, rel=1e-9)
    for k in range(n + 1, 20 * n):
        _, st = ctl.step(st, meas(0.14 + rate * k * DT, current=2.0))
    assert st[0, smc.S_RATE] == pytest.approx(-rate, rel=1e-6)
    _, st = ctl.step(st, meas(0.14, first=1.0))
    assert st[0, smc.S_RATE] == 0.0 and st[0, smc.S_LAMLAST] == 0.14


def test_inner_current_loop(ctl):
    bp_row = ctl.gains[0, smc.G_BP :]
    _, st = ctl.step(ctl.init(), meas(0.15, current=2.0, first=1.0))
    u, st = ctl.step(st, meas(0.15, current=1.98))
    i_star = current_for_torque(bp_row, st[0, smc.S_TLAST])
    k_c = ctl.info["current_gain"]
    assert u == pytest.approx(min(max(i_star + k_c * (i_star - 1.98), 0.0), 6.0), rel=1e-12)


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
