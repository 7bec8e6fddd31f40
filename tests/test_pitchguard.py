"""Combined braking and pitch protection (docs/model.md#combined-braking-and-pitch-protection).

The sport geometry of tests/test_pitch.py (a = 0.55 m, h = 0.65 m: the rear lifts at
0.85 g, below the dry-asphalt peak 1.17) with the PID designed once for the shipped
motorcycle on its default road: without protection it pitches over, with it (the default)
the rear never lifts longer than 0.1 s, on both brakes and both sensings. The protected
stop is checked against bounds derived from the lift limit of the vehicle model
(:func:`mrabs_ctrl.vehicle.rear_lift_deceleration`), not from the guard's code; combined
braking's split against the closed-form static load transfer
(:func:`mrabs_ctrl.vehicle.loads`); the quarter car is unchanged by the option.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

from mrabs_ctrl import load_design, make_controller, simulate
from mrabs_ctrl.brake import mr_current_of_torque, mr_field_torque_kernel
from mrabs_ctrl.cli import main
from mrabs_ctrl.coil_drive import coil_step_response
from mrabs_ctrl.design import G
from mrabs_ctrl.errors import DesignError
from mrabs_ctrl.pitchguard import (
    G_UNLOADTIME,
    LIFT_FACTOR,
    N_GS,
    PITCH_RATE_TIME,
    UNLOAD_SLIP,
    guard_caps,
    overdrive_gain,
    pack_guard,
)
from mrabs_ctrl.scenario import make_scenario
from mrabs_ctrl.sensing_layout import N_EST
from mrabs_ctrl.vehicle import loads, pack_plant, rear_lift_deceleration
from mrabs_ctrl.vehicle.core import pitch_index, state_size
from test_pitch import MOTO, SPORT

SPEED = 100.0 / 3.6  # [m/s]
LIFT_BOUND = 0.1  # longest rear lift allowed with protection (issue 12) [s]
BRAKES = ("mr", "hydraulic")
SENSINGS = ("ideal", "realistic")


@pytest.fixture(scope="module")
def pid():
    """The PID designed once per brake for the shipped motorcycle on its default road (the
    sport geometry's own design point is beyond its front brake)."""
    return {
        b: make_controller("pid", dataclasses.replace(MOTO, brake=b), road=MOTO.default_road)
        for b in BRAKES
    }


def lift_limit(design, v: float) -> float:
    """Specific force at which the rear lifts at speed ``v`` [m/s^2] (level road)."""
    return rear_lift_deceleration(design, v) - G * math.sin(design.resistances.grade)


def shortest_protected_stop(design) -> float:
    """``int_0^v0 v dv / (k f_lift(v))`` [m]: no stop whose deceleration stays below
    ``k f_lift`` is shorter."""
    return quad(lambda v: v / (LIFT_FACTOR * lift_limit(design, v)), 0.0, SPEED)[0]


def time_to_budget(design, brake: str) -> float:
    """Driver's ramp plus the front actuator's time from rest to the budget torque
    ``R_f m k f_lift(v0)`` under a full command [s] (the ramp reaches full in 0.2 s)."""
    ramp = make_scenario(design).ramp_time
    plant = pack_plant(design, brake=brake)
    r_f = design.vehicle.wheels[0].radius
    t_b = r_f * design.vehicle.mass * LIFT_FACTOR * lift_limit(design, SPEED)
    wb = design.brakes[0]
    if brake == "hydraulic":
        h = wb.hydraulic
        p_full = float(mr_field_torque_kernel(plant.bp, 0, wb.mr.driver.i_max))
        p_full = min(p_full / h.torque_gain, h.p_max)  # the pressure of a full command
        return ramp + h.delay + h.lag * math.log(p_full / (p_full - t_b / h.torque_gain))
    i_b = float(mr_current_of_torque(plant.bp, 0, t_b))
    t, cur, _ = coil_step_response(wb, wb.mr.driver.i_max, 1.0, dt=1e-5)
    return ramp + float(t[np.argmax(cur >= i_b)])


@pytest.mark.parametrize("sensing", SENSINGS)
@pytest.mark.parametrize("brake", BRAKES)
def test_protection_keeps_the_sport_geometry_from_pitching_over(pid, brake, sensing):
    """Sport geometry, dry asphalt, 100 km/h, the PID: with ``pitch_protection="off"`` the
    run ends ``pitch_over``; with the default (on) it stops with the rear lifted at most
    0.1 s, the mean deceleration of every sample below the rear-lift limit of the vehicle
    model, and a distance between the shortest stop the protection's limit allows
    (``int v dv / (k f_lift(v))``) and that plus the distance covered at full speed until
    the front actuator can reach its budget (the driver's ramp plus the actuator's rise
    from rest under a full command): after that the front, below its tyre's peak on dry
    asphalt, holds the budget."""
    design = dataclasses.replace(SPORT, brake=brake)
    common = dict(road="asphalt_dry", speed=SPEED, sensing=sensing)
    off = simulate(design, pid[brake], pitch_protection="off", **common)
    assert off.status == "pitch_over"
    on = simulate(design, pid[brake], **common)
    m = on.metrics
    assert on.scenario.pitch_protection == "on" and on.scenario.combined_braking == "on"
    assert on.status == "stopped"
    assert m["rear_lift_time"] <= LIFT_BOUND
    assert m["front_cap_time"] > 0.0
    ts = on.scenario.sample_time
    decel = (on.v[:-1] - on.v[1:]) / ts
    limit = np.array([lift_limit(design, v) for v in on.v[1:]])
    assert np.all(decel < limit)
    s_min = shortest_protected_stop(design)
    s_max = s_min + SPEED * time_to_budget(design, brake)
    assert s_min <= m["stopping_distance"] <= s_max
    assert m["efficiency"] <= 1.0 + 1e-3


def test_the_shipped_motorcycle_no_longer_lifts_or_locks_its_rear(pid):
    """The shipped geometry on dry asphalt: unprotected, the PID rides on the front wheel
    (rear lifted, and the rear wheel locks while it is up); protected, no lift and no lock,
    at a distance no shorter than the protection's limit allows."""
    common = dict(road="asphalt_dry", speed=SPEED)
    off = simulate(MOTO, pid["mr"], pitch_protection="off", **common)
    on = simulate(MOTO, pid["mr"], **common)
    assert off.metrics["rear_lift_time"] > LIFT_BOUND
    assert off.metrics["per_wheel"]["rear"]["lock_time"] > 0.0
    assert on.metrics["rear_lift_time"] == 0.0
    assert on.metrics["per_wheel"]["rear"]["lock_time"] == 0.0
    assert on.metrics["stopping_distance"] >= shortest_protected_stop(MOTO)


def test_combined_braking_shares_the_demand_by_the_static_load_transfer():
    """Combined braking alone (protection off) with commands above every cap, at 60 % of
    the driver's demand: each wheel's command is its share ``F_d Fz_w / W`` of the demanded
    force, at most its own demand, with ``Fz`` the closed-form static load transfer at the
    sensed deceleration (:func:`mrabs_ctrl.vehicle.loads`, drag at the speed) and ``F_d =
    sum T_w(i_dem,w) / R_w`` through the brake's static torque-current map. The split
    binds (the rear gets less than its own demand once the load moves forward)."""
    ctrl = make_controller("constant", MOTO, current=20.0)
    res = simulate(
        MOTO,
        ctrl,
        road="asphalt_dry",
        speed=SPEED,
        demand=0.6,
        pitch_protection="off",
        combined_braking="on",
        t_max=1.5,
    )
    plant = pack_plant(MOTO)
    bp = plant.bp
    radius = np.array([w.radius for w in MOTO.vehicle.wheels])
    i_max = np.array([wb.mr.driver.i_max for wb in MOTO.brakes])
    ts = res.scenario.sample_time
    w_n = MOTO.vehicle.mass * G
    binds = 0
    for k in range(1, res.t.size):
        f = max((res.v[k - 1] - res.v[k]) / ts, 0.0)
        ld = loads(MOTO, f, speed=res.v[k])
        fz = np.clip([w_n - max(ld.rear, 0.0), max(ld.rear, 0.0)], 0.0, w_n)
        own = 0.6 * i_max * min(res.t[k] / res.scenario.ramp_time, 1.0)
        f_own = np.array([mr_field_torque_kernel(bp, w, own[w]) for w in range(2)]) / radius
        share = f_own.sum() * fz / w_n
        want = [
            mr_current_of_torque(bp, w, share[w] * radius[w]) if share[w] < f_own[w] else own[w]
            for w in range(2)
        ]
        np.testing.assert_allclose(res.i_cmd[k], want, rtol=1e-9, atol=1e-9)
        binds += share[1] < f_own[1]
    assert binds > res.t.size // 2


def test_the_quarter_car_is_unchanged_by_the_option(quarter_car):
    """One wheel has no load transfer and no pitch: every value of the options gives the
    stop of the default (bit for bit), and the protection never limits."""
    ctrl = make_controller("pid", quarter_car, road="asphalt_wet")
    common = dict(road="asphalt_wet", speed=SPEED)
    ref = simulate(quarter_car, ctrl, **common)
    assert ref.scenario.pitch_protection == "off" == ref.scenario.combined_braking
    for option in ("on", "off", None):
        res = simulate(
            quarter_car, ctrl, pitch_protection=option, combined_braking=option, **common
        )
        np.testing.assert_array_equal(res.s, ref.s)
        np.testing.assert_array_equal(res.i_cmd, ref.i_cmd)
        assert res.metrics["front_cap_time"] == 0.0 == res.metrics["rear_unload_time"]


def _caps(design, *, f=0.0, theta_dot=0.0, rear_slip=0.0, rate=False, v=SPEED):
    """The guard's caps for one sample of ideal sensing at specific force ``f``, both
    brakes off, the given pitch rate and rear-wheel slip."""
    plant = pack_plant(design)
    n = 2
    gp = pack_guard(
        plant.vp,
        plant.wp,
        plant.bp,
        protection=True,
        combined=False,
        pitch_rate_sensor=rate,
        abs_cutoff=2.0,
        sample_time=1e-3,
    )
    x = np.zeros(state_size(n))
    x[0] = v
    x[pitch_index(n) + 1] = theta_dot
    om = np.array([v / plant.wp[0, 0], (1.0 - rear_slip) * v / plant.wp[1, 0]])
    gs = np.zeros(N_GS)
    gs[0] = v + f * 1e-3  # the last sample's speed: the mean deceleration is f
    cap = np.zeros(n)
    demand = np.array([wb.mr.driver.i_max for wb in design.brakes])
    guard_caps(cap, demand, 1.0, gs, gp, x, om, v, np.zeros(N_EST), False,
               plant.vp, plant.wp, plant.bp, 1e-3, 5)  # fmt: skip
    return float(mr_field_torque_kernel(plant.bp, 0, cap[0])), gs


def test_the_rate_sensor_and_the_rear_wheel_lower_the_front_cap():
    """Below the limit the front cap is the present torque (0 here) plus ``K (m R_f + J_f /
    R_f) (k f_lift - f)``; a pitch-rate sensor reading a rising rear lowers ``f_lim`` by
    ``K_q theta_dot`` (``K_q = I_c / (m h tau_q)``, ``I_c = I_G + m (a^2 + h^2)``), a
    falling one (landing) changes nothing, nor does the rate without the sensor; a rear
    wheel slipping beyond the unloading slip lowers ``f_lim`` by ``(1 - k) f_lift`` and is
    counted."""
    design = SPORT
    plant = pack_plant(design)
    veh, geo = design.vehicle, design.vehicle.geometry
    gain = overdrive_gain(plant.vp, plant.wp, plant.bp, 1e-3)
    r_f, j_f = veh.wheels[0].radius, veh.wheels[0].inertia
    lever = gain * (veh.mass * r_f + j_f / r_f)  # torque per m/s^2 of f [N m s^2/m]
    f_lift = lift_limit(design, SPEED)
    f = LIFT_FACTOR * f_lift - 300.0 / lever  # a base cap of 300 N m
    base, _ = _caps(design, f=f)
    assert base == pytest.approx(300.0, rel=1e-6)
    k_q = (veh.pitch_inertia + veh.mass * (geo.cg_to_front**2 + geo.cg_height**2)) / (
        veh.mass * geo.cg_height * PITCH_RATE_TIME
    )
    rate = 100.0 / (lever * k_q)  # 100 N m off the cap
    assert _caps(design, f=f, theta_dot=rate)[0] == base
    assert _caps(design, f=f, theta_dot=rate, rate=True)[0] == pytest.approx(200.0, rel=1e-6)
    assert _caps(design, f=f, theta_dot=-rate, rate=True)[0] == base
    unloaded, gs = _caps(design, f=f, rear_slip=UNLOAD_SLIP + 0.1)
    want = max(300.0 - lever * (1.0 - LIFT_FACTOR) * f_lift, 0.0)
    assert unloaded == pytest.approx(want, abs=1e-6) and gs[G_UNLOADTIME] > 0.0
    assert _caps(design, f=f, rear_slip=UNLOAD_SLIP - 0.1)[1][G_UNLOADTIME] == 0.0


def test_the_rate_sensor_keeps_the_protection(pid):
    """With the optional pitch-rate sensor the protected sport stop still never lifts."""
    res = simulate(SPORT, pid["mr"], road="asphalt_dry", speed=SPEED, pitch_rate_sensor=True)
    assert res.status == "stopped" and res.metrics["rear_lift_time"] <= LIFT_BOUND


@pytest.mark.parametrize(
    ("field", "value"),
    [("pitch_protection", "yes"), ("combined_braking", 1), ("pitch_rate_sensor", "on")],
)
def test_bad_option_values_name_the_field(field, value):
    with pytest.raises(DesignError, match=field):
        make_scenario(MOTO, **{field: value})


def test_cli_pitch_protection(tmp_path, capsys):
    """``mrabs simulate`` protects a motorcycle by default and ``--pitch-protection off``
    gives back the unprotected stop; a bad value exits 2 with one line naming the field."""
    from mrabs_ctrl.design.write import design_toml

    path = tmp_path / "sport.toml"
    path.write_text(design_toml(SPORT), encoding="utf-8")
    assert load_design(path).vehicle.geometry == SPORT.vehicle.geometry
    args = ["simulate", str(path), "--controller", "none", "--road", "asphalt_dry", "--json"]
    assert main(args) == 0
    on = json.loads(capsys.readouterr().out)
    assert on["status"] == "stopped" and on["rear_lift_time"] <= LIFT_BOUND
    assert main([*args, "--pitch-protection", "off"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "pitch_over"
    assert main([*args, "--pitch-protection", "maybe"]) == 2
    err = capsys.readouterr().err.strip()
    assert "pitch_protection" in err and "'on' or 'off'" in err and "\n" not in err
