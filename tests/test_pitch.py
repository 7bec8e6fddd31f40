"""Motorcycle pitch dynamics (issue 10): pitch-over, landing, efficiency <= 1, energy balance.

The plant's right-hand side is checked against Newton-Euler in tests/test_vehicle.py; here
the whole simulated stop: a sport geometry whose front brake can flip it (a/h = 0.85 below
the dry-asphalt peak 1.17), a geometry whose CG is too low to lift (a/h above every road's
peak), the plastic rear landing against its closed form, and the energy closure with the
pitch terms (docs/model.md#pitch).
"""

from __future__ import annotations

import dataclasses
import math

import numba as nb
import numpy as np
import pytest

from mrabs_ctrl import Design, load_design, simulate, simulate_batch
from mrabs_ctrl.compare import fast_actuator
from mrabs_ctrl.controllers.protocol import KERNEL_SIGNATURE, M_T, Controller
from mrabs_ctrl.design import G, check_design
from mrabs_ctrl.design import check as design_check
from mrabs_ctrl.errors import DesignError
from mrabs_ctrl.tyre import ROADS, burckhardt, get_road
from mrabs_ctrl.vehicle import core as vcore
from mrabs_ctrl.vehicle import loads, pack_plant, rear_lift_deceleration
from mrabs_ctrl.vehicle.core import body_energy, land, pitch_index

SPEED = 100.0 / 3.6  # [m/s]
ETA_TOL = 1e-3  # efficiency may pass 1 by the ideal's integration accuracy [-]
CLOSURE_TOL = 1e-6  # energy closure with the pitch terms [-]
PEAKED = tuple(r for r in ROADS if get_road(r).peak_slip < 1.0)


def with_geometry(design: Design, a: float, h: float, **extra: float) -> Design:
    """The design with the CG ``a`` behind the front axle and ``h`` high (same wheelbase)."""
    geo = design.vehicle.geometry
    assert geo is not None
    geo = dataclasses.replace(
        geo, cg_to_front=a, cg_to_rear=geo.wheelbase - a, cg_height=h, **extra
    )
    return check_design(
        dataclasses.replace(design, vehicle=dataclasses.replace(design.vehicle, geometry=geo))
    )


MOTO = load_design("motorcycle")
SPORT = with_geometry(MOTO, 0.55, 0.65)  # a / h = 0.846 < mu* of the dry roads
LOW = with_geometry(MOTO, 0.75, 0.55)  # a / h = 1.36 > every preset road's peak


def constant(front: float, rear: float) -> Controller:
    """A fixed coil-current command per wheel [A] (capped by the driver's ramped demand)."""
    from mrabs_ctrl.controllers.trivial import _constant_kernel

    g = np.array([[front], [rear]])
    return Controller("constant", g, np.zeros((2, 1)), _constant_kernel, {})


@nb.cfunc(KERNEL_SIGNATURE, cache=True)
def _pulse_kernel(g, s, m):
    return g[0] if m[M_T] < g[1] else g[2]


def pulse(front: float, until: float, then: float) -> Controller:
    """Front current ``front`` until ``until`` [s], then ``then`` [A]; rear off."""
    g = np.array([[front, until, then], [0.0, 0.0, 0.0]])
    return Controller("pulse", g, np.zeros((2, 1)), _pulse_kernel, {})


def test_sport_geometry_pitches_over_under_full_front_current() -> None:
    """Front-only braking at full current on dry asphalt: mu* = 1.17 > a/h, so the front
    tyre's force tips the body about the front contact until the CG passes over it. The run
    ends ``pitch_over``, which is not a stop (efficiency NaN, with the reason). The plant's
    own physics: the pitch protection (on by default) is off."""
    geo = SPORT.vehicle.geometry
    assert geo is not None
    th_po = math.atan2(geo.cg_to_front, geo.cg_height)
    assert geo.cg_to_front / geo.cg_height < get_road("asphalt_dry").peak_mu
    for design in (SPORT, fast_actuator(SPORT)):
        res = simulate(
            design, constant(20.0, 0.0), road="asphalt_dry", speed=SPEED, pitch_protection="off"
        )
        m = res.metrics
        assert res.status == "pitch_over" and m["status"] == "pitch_over"
        assert not res.stopped and m["pitch_over"]
        assert res.v[-1] > res.scenario.v_stop  # it flipped at speed
        assert m["max_pitch"] >= th_po
        assert math.isnan(m["efficiency"]) and math.isnan(m["adhesion_utilisation"])
        assert "pitch_over" in m["note"]
        assert m["rear_lift_time"] > 0.0 and m["min_rear_load"] < 0.0
        assert m["energy_closure_error"] <= CLOSURE_TOL
        # the pitch angle only grows once the rear is off (no landing on the way over)
        k = int(np.argmax(res.pitch > 0.0))
        assert np.all(np.diff(res.pitch[k:]) >= 0.0)


def test_no_run_lifts_when_a_over_h_exceeds_the_peak_friction() -> None:
    """a/h = 1.36 is above every preset road's peak plus rolling resistance: the ground
    forces' moment never beats the weight's, whatever the brakes do (pitch protection off:
    the plant's own physics)."""
    geo = LOW.vehicle.geometry
    assert geo is not None
    assert geo.cg_to_front / geo.cg_height > max(get_road(r).peak_mu for r in ROADS) + 0.05
    ctrls = [constant(20.0, 0.0), constant(20.0, 20.0), "none", "bang_bang", "rule_based"]
    scen = [
        dict(road=r, speed=SPEED, pitch_protection="off") for r in ("asphalt_dry", "concrete_dry")
    ]
    for c in ctrls:
        for res in simulate_batch(LOW, c, scen):
            m = res.metrics
            assert res.status == "stopped"
            assert m["rear_lift_time"] == 0.0 and m["max_pitch"] == 0.0
            assert not np.any(res.rear_lift) and m["min_rear_load"] > 0.0
            assert np.all(res.pitch == 0.0)


@pytest.mark.parametrize("road", PEAKED)
def test_efficiency_at_most_one_on_the_sport_geometry(road: str) -> None:
    """Whenever a stop of the sport geometry stops (no pitch-over) its efficiency is at most
    1: constant currents front-only and on both wheels, the driver alone, both baselines,
    and releases of the front brake that lift and land the rear (fast actuator). Pitch
    protection off, so that these runs lift (with it on, tests/test_pitchguard.py)."""
    runs = simulate_batch(
        SPORT,
        [constant(8.0, 0.0), constant(14.0, 6.0), constant(20.0, 20.0), "none", "bang_bang"],
        [dict(road=road, speed=SPEED, pitch_protection="off")] * 5,
    )
    runs += simulate_batch(
        fast_actuator(SPORT),
        [pulse(20.0, 0.25, 3.0), pulse(20.0, 0.3, 3.0), "rule_based"],
        [dict(road=road, speed=60.0 / 3.6, pitch_protection="off")] * 3,
    )
    stopped = 0
    for res in runs:
        m = res.metrics
        assert m["energy_closure_error"] <= CLOSURE_TOL
        if res.status == "stopped":
            stopped += 1
            assert m["efficiency"] <= 1.0 + ETA_TOL, (res.controller, m["efficiency"])
        else:
            assert res.status == "pitch_over" and math.isnan(m["efficiency"])
    assert stopped > 0


def test_lift_and_landing_close_the_energy_balance() -> None:
    """A front pulse on the fast sport bike lifts the rear and lands it: the landing loses
    energy (booked), and the closure including the pitch's kinetic and potential energy
    holds to 1e-6; leaving those terms out breaks it by orders of magnitude (pitch
    protection off: it would keep the rear down)."""
    design = fast_actuator(SPORT)
    res = simulate(
        design, pulse(20.0, 0.3, 3.0), road="asphalt_dry", speed=60.0 / 3.6, pitch_protection="off"
    )
    m = res.metrics
    assert res.status == "stopped"
    assert m["max_pitch"] > 0.05 and m["landing_energy"] > 0.0
    k_up = int(np.argmax(res.pitch > 0.0))
    k_down = k_up + int(np.argmax(res.pitch[k_up:] == 0.0))
    assert k_down > k_up  # it came down (and may lift again at walking pace)
    assert m["energy_closure_error"] <= CLOSURE_TOL
    # the same bookkeeping without the landing loss: the balance no longer closes
    ke0 = 0.5 * design.vehicle.mass * res.scenario.speed**2  # this stop's 60 km/h
    assert m["landing_energy"] / ke0 > 100 * CLOSURE_TOL


def test_landing_impact_closed_form() -> None:
    """At theta = 0 the plastic landing keeps the CG's horizontal momentum (contact speed
    v + h theta_dot) and loses 1/2 (I_G + m a^2) theta_dot^2; from a slightly negative
    angle (an RK4 step past the ground) the booked energy is the exact energy change."""
    pp = pack_plant(SPORT)
    n = 2
    ip = pitch_index(n)
    geo = SPORT.vehicle.geometry
    assert geo is not None
    m, a, h, i_g = SPORT.vehicle.mass, geo.cg_to_front, geo.cg_height, SPORT.vehicle.pitch_inertia
    x = np.zeros(vcore.state_size(n))
    x[0], x[ip], x[ip + 1], x[ip + 2] = 12.0, 0.0, -1.3, 5.0
    land(x, pp.vp, n)
    assert x[0] == pytest.approx(12.0 - h * 1.3, rel=1e-14)
    assert x[ip] == 0.0 and x[ip + 1] == 0.0
    assert x[ip + 2] - 5.0 == pytest.approx(0.5 * (i_g + m * a * a) * 1.3**2, rel=1e-12)
    # slightly below the ground
    y = np.zeros_like(x)
    y[0], y[ip], y[ip + 1] = 12.0, -2e-4, -1.3
    e0 = body_energy(pp.vp, y[0], y[ip], y[ip + 1])
    yr = a * math.sin(-2e-4) + h * math.cos(-2e-4)
    land(y, pp.vp, n)
    assert y[0] == pytest.approx(12.0 - yr * 1.3, rel=1e-14)
    assert y[ip + 2] == pytest.approx(e0 - 0.5 * m * y[0] ** 2, rel=1e-12)
    # the front impulse (m a b - I_G) |theta_dot| / L is not negative: the front stays down
    assert i_g <= m * a * geo.cg_to_rear


def test_engine_drag_brakes_the_rear_wheel_through_the_gear() -> None:
    """psi T_e acts on the rear wheel only with a gear engaged, and its work is a
    resistance: d omega_r/dt falls by psi T_e / J_eff and the resistance power rises by
    psi T_e omega_r."""
    rear = MOTO.vehicle.wheels[1]
    assert rear.engine_drag is not None and rear.engine_drag > 0.0
    geared = dataclasses.replace(rear, gear_ratio=9.0)
    no_drag = dataclasses.replace(geared, engine_drag=0.0)
    n = 2
    x = np.zeros(vcore.state_size(n))
    x[0], x[2], x[3] = 20.0, 20.0 * 0.95 / 0.30, 20.0 * 0.97 / 0.31
    out = []
    for wh in (geared, no_drag):
        d = check_design(
            dataclasses.replace(
                MOTO, vehicle=dataclasses.replace(MOTO.vehicle, wheels=(MOTO.vehicle.wheels[0], wh))
            )
        )
        pp = pack_plant(d, "asphalt_wet")
        dx = np.empty_like(x)
        aux = np.empty((n, vcore.N_AUX_PER_WHEEL))
        vcore.plant_rhs(x, np.zeros(n), pp.vp, pp.wp, pp.bp, pp.road.model, pp.road.params, dx, aux)
        out.append((dx.copy(), aux.copy()))
    (dg, ag), (d0, a0) = out
    t_wheel = 9.0 * rear.engine_drag
    j_eff = geared.effective_inertia
    assert dg[3] == pytest.approx(d0[3] - t_wheel / j_eff, rel=1e-12)
    assert dg[2] == d0[2]  # the front wheel does not feel it
    assert dg[2 + 2 * n + 2] == pytest.approx(d0[2 + 2 * n + 2] + t_wheel * x[3], rel=1e-12)
    assert dg[2 + 2 * n] == pytest.approx(d0[2 + 2 * n], rel=1e-12)  # brake power unchanged
    np.testing.assert_allclose(ag[:, vcore.AUX_TB], a0[:, vcore.AUX_TB], rtol=1e-14)


def test_drag_height_moves_load_in_the_balance() -> None:
    """Both wheels down, the moment about the CG: a Fzf - b Fzr = h Y_g + (h - h_a) F_a, with
    the drag F_a at the centre-of-pressure height h_a; so a drag above the CG (h_a = 0.9 m
    here) loads the rear."""
    veh, res = MOTO.vehicle, MOTO.resistances
    geo = veh.geometry
    assert geo is not None and veh.aero_height > geo.cg_height
    pp = pack_plant(MOTO, "asphalt_wet")
    n = 2
    rng = np.random.default_rng(3)
    for _ in range(50):
        v = rng.uniform(1.0, 40.0)
        x = np.zeros(vcore.state_size(n))
        x[0] = v
        x[2], x[3] = v * (1 - rng.uniform(0, 0.1)) / 0.30, v * (1 - rng.uniform(0, 0.1)) / 0.31
        dx = np.empty_like(x)
        aux = np.empty((n, vcore.N_AUX_PER_WHEEL))
        vcore.plant_rhs(x, np.zeros(n), pp.vp, pp.wp, pp.bp, pp.road.model, pp.road.params, dx, aux)
        assert aux[0, vcore.AUX_LIFT] == 0.0
        fzf, fzr = aux[0, vcore.AUX_FZ], aux[1, vcore.AUX_FZ]
        vk = 3.6 * v / 100.0
        f_r = res.rolling_f0 + res.rolling_fs * vk**2.5
        f_a = 0.5 * res.air_density * res.drag_area * v * v
        y_g = aux[0, vcore.AUX_FX] + aux[1, vcore.AUX_FX] + f_r * (fzf + fzr)
        lhs = geo.cg_to_front * fzf - geo.cg_to_rear * fzr
        rhs = geo.cg_height * y_g + (geo.cg_height - veh.aero_height) * f_a
        assert lhs == pytest.approx(rhs, rel=1e-10, abs=1e-8)
        assert fzf + fzr == pytest.approx(veh.mass * G, rel=1e-12)
        # the public load-transfer function gives the kernel's loads at its deceleration
        ld = loads(MOTO, -dx[0], speed=v)
        assert (ld.front, ld.rear) == pytest.approx((fzf, fzr), rel=1e-10, abs=1e-8)


def test_lift_deceleration_grows_with_the_drag_above_the_cg() -> None:
    """Rear load zero at ``d_lift(v) = (a W + h_a F_a(v)) / (m h)``: the kernel's lift flag
    flips there (front slip swept on a grippy road, rear free rolling, v = 35 m/s)."""
    grip = burckhardt("grip", 1.7, 23.99, 0.52)
    pp = pack_plant(MOTO, grip)
    v = 35.0
    d_lift = rear_lift_deceleration(MOTO, speed=v)
    assert d_lift > rear_lift_deceleration(MOTO)  # h_a = 0.9 m > h
    assert abs(loads(MOTO, d_lift, speed=v).rear) < 1e-9 * MOTO.vehicle.mass * G
    n = 2
    last_d, flipped = 0.0, False
    for slip in np.linspace(0.0, 0.2, 2001):
        x = np.zeros(vcore.state_size(n))
        x[0], x[2], x[3] = v, v * (1 - slip) / 0.30, v / 0.31
        dx = np.empty_like(x)
        aux = np.empty((n, vcore.N_AUX_PER_WHEEL))
        vcore.plant_rhs(x, np.zeros(n), pp.vp, pp.wp, pp.bp, pp.road.model, pp.road.params, dx, aux)
        if aux[0, vcore.AUX_LIFT] == 1.0:
            flipped = True
            break
        last_d = -dx[0]
    assert flipped and last_d <= d_lift * (1 + 1e-12)
    assert last_d > d_lift * (1 - 2e-3)  # the last grounded state is just below the limit


def test_ill_posed_pitch_inertia_is_refused() -> None:
    """Friction at a rigid contact: D = I_G + m x_b^2 - m mu x_b y_r must stay positive up
    to the pitch-over angle (Painleve); a too small I_G is refused with the value needed,
    and so is one above m a b (the landing would lift the front)."""
    assert design_check.PITCH_CONDITION == vcore.PITCH_CONDITION
    with pytest.raises(DesignError, match=r"vehicle\.geometry\.pitch_inertia.*at least"):
        with_geometry(MOTO, 0.70, 0.60, pitch_inertia=40.0)
    with pytest.raises(DesignError, match=r"vehicle\.geometry\.pitch_inertia.*m a b"):
        with_geometry(MOTO, 0.70, 0.60, pitch_inertia=130.0)
    # the shipped value: the default radius of gyration, 0.55 m
    assert MOTO.vehicle.pitch_inertia == pytest.approx(MOTO.vehicle.mass * 0.55**2, rel=1e-3)
