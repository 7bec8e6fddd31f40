"""The sampled-data closed-loop simulator: physics limits, closure, convergence, cross-checks."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from mrabs_ctrl import ROADS, DesignError, SimulationError, load_design, make_controller
from mrabs_ctrl.design.params import G
from mrabs_ctrl.iosys import actuator_states, make_plant
from mrabs_ctrl.simulate import make_scenario, simulate, simulate_batch
from mrabs_ctrl.tyre import burckhardt

V0 = 100.0 / 3.6


def _locked_distance(road, v0=V0, v_stop=0.1):
    mu1 = ROADS[road].locked_mu
    return (v0**2 - v_stop**2) / (2.0 * G * mu1)


@pytest.mark.parametrize("which", ["quarter_car", "motorcycle"])
@pytest.mark.parametrize("road", ["asphalt_dry", "asphalt_wet", "snow", "cobblestone_dry"])
def test_locked_wheel_stop_closed_form(which, road):
    """A wheel locked from the start slides at mu(1): d = v0^2 / (2 g mu(1))."""
    design = load_design(which)
    res = simulate(
        design,
        "none",
        road=road,
        resistances=False,
        initial_slip=1.0,
        initial_current=1.0,
        ramp_time=0.0,
    )
    assert res.stopped
    assert res.metrics["stopping_distance"] == pytest.approx(_locked_distance(road), rel=5e-3)
    assert np.all(res.omega == 0.0)  # the yield torque holds the wheel
    assert res.metrics["lock_time"] > 0.9 * res.metrics["stopping_time"]


def test_no_abs_panic_stop_locks_the_wheel(qc):
    """Without ABS the driver's full demand locks the wheel within a fraction of a second."""
    res = simulate(qc, "none", road="asphalt_dry", resistances=False)
    k_lock = int(np.argmax(res.slip[:, 0] > 0.99))
    # measured 0.95 s: the 0.2 s demand ramp, the derived coil (tau_e 0.30 s, eddy
    # secondary) reaching the peak-friction torque 1423 N m at ~0.4 s, then the spin-down
    # under the 5 % torque excess of the lock margin (1498 N m at i_max)
    assert 0.4 < res.t[k_lock] < 1.2
    # it then slides: the distance lies between the locked and the ideal stop
    d = res.metrics["stopping_distance"]
    assert res.metrics["ideal_distance"] < d < _locked_distance("asphalt_dry")
    assert d == pytest.approx(_locked_distance("asphalt_dry"), rel=0.05)


@pytest.mark.parametrize("which", ["quarter_car", "motorcycle"])
@pytest.mark.parametrize(
    ("controller", "options"),
    [("none", {}), ("constant", {"current": 1.5}), ("constant", {"current": 4.0})],
)
def test_energy_closure(which, controller, options):
    """Kinetic energy lost = brake + tyre-slip dissipation + resistance work, to 1e-6: RK4
    at the 0.1 ms plant step closes these stops to 1.4e-8 at most (measured; locked wheels
    included), so a missing or wrong energy term cannot hide under the bound."""
    design = load_design(which)
    ctrl = make_controller(controller, design, **options)
    for road in ("asphalt_dry", "snow"):
        res = simulate(design, ctrl, road=road)
        assert res.stopped
        assert res.metrics["energy_closure_error"] <= 1e-6
        # the integrals are each non-negative where physics says so
        n = design.vehicle.n_wheels
        e_brake, e_tyre, e_res = res.final_state[2 + 2 * n : 5 + 2 * n]
        assert e_brake > 0 and e_tyre > 0 and e_res > 0


@pytest.mark.parametrize("which", ["quarter_car", "motorcycle"])
def test_invariants_on_every_preset_road(which):
    """Efficiency <= 1, current within [0, I_max], omega >= 0 and energy closure on every
    preset road."""
    design = load_design(which)
    i_max = np.array([wb.mr.driver.i_max for wb in design.brakes])
    scenarios = [{"road": r} for r in ROADS] + [
        {"road": r, "brake": "hydraulic"} for r in ("asphalt_dry", "snow")
    ]
    for ctrl in (make_controller("none", design), make_controller("constant", design)):
        for res in simulate_batch(design, ctrl, scenarios):
            m = res.metrics
            assert res.stopped
            if m["rear_lift_time"] == 0.0:
                assert m["efficiency"] <= 1.0
            assert np.all(res.omega >= 0.0)
            assert np.all(res.i_cmd >= 0.0) and np.all(res.i_cmd <= i_max + 1e-12)
            if res.scenario.brake == "mr":
                assert np.all(res.i >= -1e-12) and np.all(res.i <= i_max + 1e-9)
            # closure on every road, hydraulic included: measured max 1.7e-8
            assert m["energy_closure_error"] <= 1e-6


def _errors(qc, ctrl, common):
    steps = [4e-4, 2e-4, 1e-4]
    ref = simulate(qc, ctrl, plant_step=1.25e-5, t_max=0.3, **common).final_state
    err = []
    for h in steps:
        x = simulate(qc, ctrl, plant_step=h, t_max=0.3, **common).final_state
        err.append(np.abs(x[:4] - ref[:4]).max())
    return err


def test_convergence_and_order(qc):
    """Halving the plant step changes the distance by < 0.1 %; RK4 converges.

    On a smooth right-hand side (the hydraulic brake, a step command) the first halving
    shows order > 3 (measured 3.4; the next step is at the ~1e-9 floor of the fixed-time
    comparison). The MR brake's field torque and coil are piecewise-linear tables
    (docs/model.md#magnetic-circuit): the right-hand side is only Lipschitz, each table
    kink costs O(h^2) and the order drops (measured 1.0-2.0), but the errors stay below
    1e-8 at the default step 1e-4 s."""
    ctrl = make_controller("constant", qc, current=qc.brakes[0].mr.driver.i_max / 3.0)
    for brake in ("mr", "hydraulic"):
        common = dict(road="asphalt_wet", resistances=True, sample_time=1.6e-3, brake=brake)
        d1 = simulate(qc, ctrl, plant_step=1e-4, **common).metrics["stopping_distance"]
        d2 = simulate(qc, ctrl, plant_step=5e-5, **common).metrics["stopping_distance"]
        assert abs(d1 - d2) / d2 < 1e-3
        # state at a fixed time (smooth between samples: no lock, no stop event)
        err = _errors(qc, ctrl, dict(common, ramp_time=0.0))
        assert err[0] > err[1] > err[2] and err[2] < 1e-8, (brake, err)
        if brake == "hydraulic":
            assert math.log2(err[0] / err[1]) > 3.0, err


@pytest.mark.parametrize(
    ("which", "road", "fraction"),
    [
        ("quarter_car", "asphalt_dry", 0.5),
        # python-control's solve_ivp over a 2-wheel stop takes ~5 s: the full suite only
        pytest.param("motorcycle", "asphalt_wet", 1.0 / 3.0, marks=pytest.mark.slow),
    ],
)
def test_agrees_with_python_control(which, road, fraction):
    """Same plant (make_plant, flux-linkage coil state) and constant command through
    input_output_response: the field-equivalent current agrees with the simulator's to
    1e-6 A until the ABS cut-off, the stopping distance within 0.5 % (below the cut-off
    the simulator passes the full demand, the open loop here keeps the command).

    From 15 m/s (python-control's solve_ivp costs ~1 s per second of stop)."""
    v0 = 15.0
    design = load_design(which)
    current = fraction * design.brakes[0].mr.driver.i_max
    res = simulate(
        design,
        make_controller("constant", design, current=current),
        speed=v0,
        road=road,
        ramp_time=0.0,
        resistances=False,
    )
    sys = make_plant(design, road, resistances=False)
    n = design.vehicle.n_wheels
    radius = np.array([w.radius for w in design.vehicle.wheels])
    x0 = np.zeros(sys.nstates)
    x0[0] = v0
    x0[2 : 2 + n] = v0 / radius
    x0[2 + n : 2 + 2 * n] = actuator_states(sys.plant_params, 0.0)
    assert sys.state_labels[2 + n].startswith("psi_")
    t_end = res.metrics["stopping_time"] + 0.2
    t = np.linspace(0.0, t_end, int(t_end / 1e-3) + 1)
    u = np.full((n, t.size), current)
    out = control.input_output_response(
        sys,
        t,
        u,
        x0,
        solve_ivp_method="RK45",
        solve_ivp_kwargs={"max_step": 1e-3, "rtol": 1e-8, "atol": 1e-9},
    )
    v, s = out.states[0], out.states[1]
    for w, name in enumerate(design.vehicle.wheel_names):
        i_ct = np.interp(res.t, t, out.outputs[sys.find_output(f"i_{name}")])
        early = res.abs_active & (res.t < t_end - 0.2)
        np.testing.assert_allclose(res.i[early, w], i_ct[early], atol=1e-6 * current + 1e-4)
    k = int(np.argmax(v < res.scenario.v_stop))
    assert k > 0
    s_stop = s[k - 1] + (s[k] - s[k - 1]) * (v[k - 1] - 0.1) / (v[k - 1] - v[k])
    assert res.metrics["stopping_distance"] == pytest.approx(s_stop, rel=5e-3)


def test_determinism_and_batch(mc):
    """Same seed -> bit-identical; a batch equals a loop of single stops."""
    kw = dict(road="asphalt_wet", encoder_teeth=48, wheel_speed_noise=0.5, seed=7)
    ctrl = make_controller("constant", mc, current=2.5)
    a = simulate(mc, ctrl, **kw)
    b = simulate(mc, ctrl, **kw)
    np.testing.assert_array_equal(a.omega_meas, b.omega_meas)
    np.testing.assert_array_equal(a.final_state, b.final_state)
    c = simulate(mc, ctrl, **{**kw, "seed": 8})
    assert not np.array_equal(a.omega_meas, c.omega_meas)
    scen = [dict(kw, speed=v) for v in (15.0, 20.0, 25.0)]
    batch = simulate_batch(mc, ctrl, scen)
    for s, r in zip(scen, batch, strict=True):
        single = simulate(mc, ctrl, **s)
        np.testing.assert_array_equal(single.final_state, r.final_state)
        np.testing.assert_array_equal(single.slip, r.slip)
        assert single.metrics["stopping_distance"] == r.metrics["stopping_distance"]


def test_batch_with_one_controller_per_stop(qc):
    """Per-stop controllers and brakes: the batch equals a loop of single stops."""
    ctrls = [
        make_controller("constant", qc, current=1.5),
        "bang_bang",
        make_controller("constant", qc, current=3.0),
    ]
    scen = [
        dict(road="asphalt_dry", speed=15.0),
        dict(road="snow", speed=12.0, brake="hydraulic"),
        dict(road="asphalt_wet", speed=18.0),
    ]
    batch = simulate_batch(qc, ctrls, scen, workers=2)
    assert [r.controller for r in batch] == ["constant", "bang_bang", "constant"]
    assert [r.scenario.brake for r in batch] == ["mr", "hydraulic", "mr"]
    for c, s, r in zip(ctrls, scen, batch, strict=True):
        single = simulate(qc, c, **s)
        np.testing.assert_array_equal(single.final_state, r.final_state)
        np.testing.assert_array_equal(single.i_cmd, r.i_cmd)
    # the two current levels really reached the plant
    assert batch[0].metrics["peak_current"] < batch[2].metrics["peak_current"]
    with pytest.raises(ValueError, match="2 controllers for 3 scenarios"):
        simulate_batch(qc, ctrls[:2], scen)


def test_encoder_measurement_tracks_wheel_speed(qc):
    """A 48-tooth encoder measured by edge period follows the true speed (rolling wheel)."""
    res = simulate(qc, make_controller("constant", qc, current=0.5), encoder_teeth=48)
    k = (res.t > 0.1) & (res.v > 5.0)
    err = np.abs(res.omega_meas[k, 0] - res.omega[k, 0]) / res.omega[k, 0]
    assert err.max() < 0.02


def test_road_changes_switch_where_asked(qc):
    ctrl = make_controller("constant", qc, current=1.0)
    for by, at in (("position", 20.0), ("time", 1.0), ("speed", 15.0)):
        res = simulate(qc, ctrl, road_changes=[(at, "snow")], change_by=by)
        k = int(np.argmax(res.segment == 1))
        assert k > 0
        quantity = {"position": res.s, "time": res.t, "speed": res.v}[by]
        if by == "speed":
            assert quantity[k] <= at < quantity[k - 1] + 1e-9
        else:
            assert quantity[k - 1] < at <= quantity[k] + 1e-9
        # the slip reference follows the new road's peak
        assert res.slip_ref[k, 0] == pytest.approx(0.9 * ROADS["snow"].peak_slip)


def test_hydraulic_transport_delay(qc):
    """With the hydraulic brake the torque stays ~0 until the transport delay has passed."""
    res = simulate(qc, "none", brake="hydraulic", ramp_time=0.0)
    delay = qc.brakes[0].hydraulic.delay
    early = res.t < delay - 1e-9
    assert np.all(res.T_b[early, 0] < 1e-6 * res.T_b.max())
    assert res.T_b[res.t > delay + 0.05, 0].max() > 100.0


def test_controller_without_abs_below_cutoff(qc):
    """Below the ABS cut-off the driver's demand holds (the command equals the demand)."""
    res = simulate(qc, make_controller("constant", qc, current=6.0))
    below = ~res.abs_active
    assert below.any()
    i_max = qc.brakes[0].mr.driver.i_max
    np.testing.assert_allclose(res.i_cmd[below, 0], i_max)


def test_nonfinite_state_raises_with_time_and_quantity(qc):
    absurd = burckhardt("absurd", 1e300, 1.0, 0.0)
    with pytest.raises(SimulationError, match=r"non-finite .* at t = "):
        simulate(qc, "none", road=absurd)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"speed": -3.0}, "speed"),
        ({"speed": math.nan}, "speed"),
        ({"road": "asphalt_dyr"}, "road"),
        ({"sample_time": 1.05e-3}, "sample_time"),
        ({"plant_step": 0.0}, "plant_step"),
        ({"brake": "drum"}, "brake"),
        ({"road_changes": [(5.0, "ice"), (2.0, "snow")]}, "road_changes"),
        ({"change_by": "distance", "road_changes": [(5.0, "ice")]}, "change_by"),
        ({"slip_ref": 1.2}, "slip_ref"),
        ({"demand": 1.5}, "demand"),
    ],
)
def test_invalid_scenario_is_rejected_before_work(qc, kwargs, field):
    with pytest.raises(DesignError) as info:
        make_scenario(qc, **kwargs)
    assert field in str(info.value)
    with pytest.raises(DesignError):
        simulate(qc, "none", **kwargs)


def test_unknown_controller_name(qc):
    with pytest.raises(DesignError, match="did you mean 'none'"):
        simulate(qc, "nnoe")


def test_result_is_frozen(qc):
    res = simulate(qc, "none", speed=10.0)
    with pytest.raises(ValueError):
        res.v[0] = 1.0
    with pytest.raises(TypeError):
        res.metrics["efficiency"] = 2.0  # type: ignore[index]
