"""Tests for :mod:`mrabs_ctrl.compare` (MR vs hydraulic, controller tables) and its figures.

Cheap controllers (``none``, ``bang_bang``, ``rule_based``) on the quarter car at 15 m/s
keep this file fast; the full matrix lives in ``test_closed_loop.py``.
"""

from __future__ import annotations

import dataclasses
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.figure import Figure

from mrabs_ctrl import make_controller, simulate
from mrabs_ctrl.compare import (
    BrakeComparison,
    ControllerTable,
    compare_brakes,
    compare_controllers,
)
from mrabs_ctrl.compare.brakes import first_slip_peak
from mrabs_ctrl.magnetic.brake_model import brake_driver, coil_dynamics, coil_time_constant
from mrabs_ctrl.magnetic.response import rise_time
from mrabs_ctrl.plots.compare import (
    brake_comparison_figure,
    efficiency_bars_figure,
    slip_traces_figure,
)

SPEED = 15.0  # [m/s]


@pytest.fixture(scope="module")
def bb_cmp(qc) -> BrakeComparison:
    """The plain relay (the MATLAB ABS example's, ``lead=0``: no actuator compensation) on
    both brakes: a probe of the actuators alone."""
    return compare_brakes(qc, "bang_bang", road="asphalt_wet", speed=SPEED, workers=2,
                          controller_options={"lead": 0.0})  # fmt: skip


@pytest.fixture(scope="module")
def table(qc) -> ControllerTable:
    return compare_controllers(
        qc, ["none", "bang_bang", "rule_based"], roads=["asphalt_wet", "snow"], speed=SPEED
    )


# --- compare_brakes ------------------------------------------------------------------------------
def test_brake_comparison_runs_both_brakes_with_one_controller(qc, bb_cmp) -> None:
    assert bb_cmp.mr.brake == "mr" and bb_cmp.hydraulic.brake == "hydraulic"
    assert bb_cmp.mr.result.scenario.brake == "mr"
    assert bb_cmp.hydraulic.result.scenario.brake == "hydraulic"
    assert bb_cmp.controller == "bang_bang" and bb_cmp.road == "asphalt_wet"
    assert bb_cmp.mr.actuator_unit == "A" and bb_cmp.hydraulic.actuator_unit == "Pa"
    for run in bb_cmp.runs:
        assert run.stopped
        assert 0.0 < run.efficiency <= 1.0
        for key in ("stopping_distance", "slip_rms", "time_to_first_slip_peak"):
            assert math.isfinite(getattr(run, key))
    # the hydraulic line pressure stays within p_max; the MR current within I_max
    assert bb_cmp.hydraulic.peak_actuator <= qc.brakes[0].hydraulic.p_max
    assert bb_cmp.mr.peak_actuator <= qc.brakes[0].mr.driver.i_max
    assert bb_cmp.distance_difference == pytest.approx(
        bb_cmp.hydraulic.stopping_distance - bb_cmp.mr.stopping_distance
    )
    assert bb_cmp.time_constants["coil"] == (coil_time_constant(qc.brakes[0].mr),)
    assert bb_cmp.time_constants["hydraulic_delay"] == (qc.brakes[0].hydraulic.delay,)


def _torque_half_time(run) -> float:
    """When the brake torque first reaches half its largest value before the first slip
    peak [s]: a measured rise time of the actuator in the closed loop."""
    res = run.result
    torque = res.T_b[:, 0]
    before = res.t <= run.time_to_first_slip_peak
    return float(res.t[np.argmax(torque >= 0.5 * torque[before].max())])


def test_the_slower_actuator_peaks_later(qc, bb_cmp) -> None:
    """The measured MR-vs-hydraulic result with the derived coil: MR-ABS has the slower
    actuator. The hydraulic brake (20 ms lag + 10 ms transport delay) builds the torque
    first; the coil (small-signal lag ~0.16 s, full-supply rise 10-90 % ~0.29 s from its
    magnetic circuit) later, so the relay loop's first slip peak comes later on the MR brake
    (measured 0.34 s against 0.18 s). Checked as orderings of independent measures: the
    coil's rise time from the magnetic circuit's own step response against the hydraulic
    lag + delay, the torque's half-rise time in each closed loop, and the first peaks."""
    mr, hy = bb_cmp.mr, bb_cmp.hydraulic
    tc = bb_cmp.time_constants
    hyd = tc["hydraulic_lag"][0] + tc["hydraulic_delay"][0]
    mrb = qc.brakes[0].mr
    assert rise_time(coil_dynamics(mrb), brake_driver(mrb)) > tc["coil"][0] > hyd
    assert _torque_half_time(mr) > _torque_half_time(hy)
    assert mr.time_to_first_slip_peak > hy.time_to_first_slip_peak
    # the relay overshoots on both brakes: both times are true overshoot peaks
    assert mr.first_peak_overshoot and hy.first_peak_overshoot
    for run in bb_cmp.runs:
        assert run.time_to_first_slip_peak == run.result.metrics["time_to_first_slip_peak"]


def _run(t, slips, refs, overshoot_times):
    """A stand-in for a SimResult with what first_slip_peak reads."""
    names = tuple(f"w{k}" for k in range(len(slips)))
    per_wheel = {
        n: {"time_to_first_slip_peak": x} for n, x in zip(names, overshoot_times, strict=True)
    }
    return SimpleNamespace(
        t=t,
        slip=np.column_stack(slips),
        slip_ref=np.column_stack(refs),
        wheel_names=names,
        metrics={"per_wheel": per_wheel},
    )


def test_first_slip_peak_without_overshoot_is_the_reach_time() -> None:
    """A slip that creeps up to its reference (no overshoot peak: the metrics' time is NaN)
    is caught when it reaches it: for lam = 1.01 ref (1 - exp(-t / T)) that is
    T ln(101); an overshooting wheel reports its peak; the earliest wheel wins; a slip
    that never reaches its reference gives NaN."""
    dt, T, ref = 1e-3, 0.1, 0.12
    t = np.arange(0.0, 2.0, dt)
    creep = 1.01 * ref * (1.0 - np.exp(-t / T))
    r = np.full_like(t, ref)
    t_reach = T * math.log(101.0)
    tp, over = first_slip_peak(_run(t, [creep], [r], [math.nan]))
    assert not over and t_reach <= tp < t_reach + dt
    # a second wheel overshooting before the first one arrives wins; after it, it does not
    for t_over, wins in ((0.3, True), (0.6, False)):
        tp, over = first_slip_peak(_run(t, [creep, creep], [r, r], [math.nan, t_over]))
        assert over is wins
        assert tp == t_over if wins else t_reach <= tp < t_reach + dt
    short = 0.9 * ref * (1.0 - np.exp(-t / T))  # settles below its reference
    tp, over = first_slip_peak(_run(t, [short], [r], [math.nan]))
    assert math.isnan(tp) and not over


def test_brake_comparison_equals_two_simulations(qc, bb_cmp) -> None:
    # the comparison designs the controller for each brake: on the hydraulic brake, for it
    c = make_controller("bang_bang", dataclasses.replace(qc, brake="hydraulic"), lead=0.0)
    res = simulate(qc, c, road="asphalt_wet", speed=SPEED, brake="hydraulic")
    assert bb_cmp.hydraulic.stopping_distance == res.metrics["stopping_distance"]
    assert bb_cmp.hydraulic.slip_rms == res.metrics["slip_rms"]


def test_brake_comparison_report_and_dict(bb_cmp) -> None:
    text = bb_cmp.to_text()
    for word in ("mr", "hydraulic", "dist [m]", "slip RMS", "t_peak", "20 ms", "10 ms"):
        assert word in text
    assert f"{bb_cmp.mr.stopping_distance:.2f}" in text
    d = json.loads(json.dumps(bb_cmp.to_dict()))
    assert d["mr"]["stopping_distance"] == pytest.approx(bb_cmp.mr.stopping_distance)
    assert d["hydraulic"]["actuator_unit"] == "Pa" and "result" not in d["hydraulic"]


def _lock_speeds(run) -> np.ndarray:
    """Body speeds [m/s] at the samples where a wheel is locked under ABS (slip > 0.9)."""
    res = run.result
    locked = np.any(res.slip > 0.9, axis=1) & res.abs_active
    return res.v[locked]


def test_compare_brakes_accepts_a_built_controller(qc) -> None:
    """A built controller runs on both brakes. The rule-based cycle on snow: the hydraulic
    brake (30 ms) never lets the wheel lock; the derived coil only at the end of the stop
    (below a quarter of the initial speed), where the slip dynamics, whose pole grows like
    1 / v, outrun the coil's release at the low currents snow needs (its lag there is
    0.3-0.4 s: the inner loop drives the field down with only K i)."""
    c = make_controller("rule_based", qc)
    cmp = compare_brakes(qc, c, road="snow", speed=SPEED)
    assert cmp.controller == "rule_based"
    assert cmp.hydraulic.lock_time == 0.0
    assert np.all(_lock_speeds(cmp.mr) < 0.25 * SPEED)
    assert cmp.mr.stopped and cmp.mr.efficiency > 0.0


def test_compare_brakes_rejects_brake_and_options_with_a_controller(qc) -> None:
    with pytest.raises(TypeError, match="brake"):
        compare_brakes(qc, "none", road="snow", speed=SPEED, brake="mr")
    c = make_controller("bang_bang", qc)
    with pytest.raises(TypeError, match="options"):
        compare_brakes(qc, c, speed=SPEED, controller_options={"hysteresis": 0.01})


# --- compare_controllers -----------------------------------------------------------------------
def test_controller_table_shape_and_lookup(table) -> None:
    assert table.controllers == ("none", "bang_bang", "rule_based")
    assert table.roads == ("asphalt_wet", "snow")
    assert len(table.rows) == 6
    eff = table.matrix()
    assert eff.shape == (3, 2)
    assert np.all((eff > 0) & (eff <= 1.0))
    row = table.get("rule_based", "snow")
    assert row.controller == "rule_based" and row.road == "snow"
    assert eff[2, 1] == row.efficiency
    with pytest.raises(KeyError, match="controllers none"):
        table.get("pid", "snow")
    with pytest.raises(KeyError, match="unknown quantity"):
        table.matrix("bogus")


def test_controller_table_physics(table) -> None:
    """Without ABS the wheel locks and the stop is longest; both baselines beat it. The
    baselines do not lock, except the rule-based cycle at the end of the stop on snow
    (derived coil: see test_compare_brakes_accepts_a_built_controller), and then for at
    most a tenth of the time the wheel stays locked without ABS."""
    lock = table.matrix("lock_time")
    dist = table.matrix("stopping_distance")
    assert np.all(lock[0] > 0.0) and np.all(lock[1] == 0.0) and lock[2, 0] == 0.0
    assert lock[2, 1] <= 0.1 * lock[0, 1]
    assert np.all(dist[1:] < dist[0])
    ideal = table.matrix("ideal_distance")
    np.testing.assert_allclose(ideal, np.broadcast_to(ideal[0], ideal.shape))  # per road
    # RK4 at the 0.1 ms plant step: measured max 4e-8 over these six stops
    assert np.all(table.matrix("energy_closure_error") <= 1e-6)


def test_controller_table_matches_a_direct_simulation(qc, table) -> None:
    res = simulate(qc, make_controller("rule_based", qc), road="snow", speed=SPEED)
    assert table.get("rule_based", "snow").stopping_distance == res.metrics["stopping_distance"]


def test_controller_table_text_and_dict(table) -> None:
    text = table.to_text()
    assert "efficiency" in text and "rule_based" in text and "snow" in text
    assert f"{table.get('bang_bang', 'snow').efficiency:.4f}" in text
    d = json.loads(json.dumps(table.to_dict()))
    assert d["controllers"] == list(table.controllers) and len(d["rows"]) == 6
    assert "lock_time" in table.to_text("lock_time", ".3f")


def test_compare_controllers_options_and_validation(qc) -> None:
    t = compare_controllers(
        qc,
        ["bang_bang"],
        roads=["asphalt_wet"],
        speed=SPEED,
        options={"bang_bang": {"hysteresis": 0.05}},
        brake="hydraulic",
    )
    assert t.brake == "hydraulic" and t.rows[0].stopped
    with pytest.raises(ValueError, match="at least one"):
        compare_controllers(qc, [], roads=["snow"])
    with pytest.raises(ValueError, match="distinct"):
        compare_controllers(qc, ["none", "none"], roads=["snow"])
    with pytest.raises(ValueError, match="not in names"):
        compare_controllers(qc, ["none"], roads=["snow"], options={"pid": {}})


# --- figures ------------------------------------------------------------------------------------
def test_figures_are_built_from_results(bb_cmp, table) -> None:
    fig = brake_comparison_figure(bb_cmp)
    assert isinstance(fig, Figure) and len(fig.axes) == 3
    slip_line = fig.axes[0].lines[0]
    np.testing.assert_array_equal(slip_line.get_ydata(), bb_cmp.mr.result.slip[:, 0])
    fig = efficiency_bars_figure(table)
    heights = [p.get_height() for p in fig.axes[0].patches]
    np.testing.assert_allclose(sorted(heights), sorted(table.matrix().ravel()))
    fig = slip_traces_figure([bb_cmp.mr.result, bb_cmp.hydraulic.result], wheel="wheel")
    assert len(fig.axes) == 2 and len(fig.axes[0].lines) == 4  # slip + reference each
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == ["bang_bang (mr)", "bang_bang (hydraulic)"]
    with pytest.raises(ValueError, match="at least one"):
        slip_traces_figure({})
