"""Road-adaptive slip reference (docs/model.md#road-adaptive-slip-reference): the peak-slip
estimator against the closed-form Burckhardt peak, its friction estimate against the
plant's true friction, the closed loop against the oracle, the scenario field and the CLI."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mrabs_ctrl import load_design, make_controller, simulate
from mrabs_ctrl import slipref as sr
from mrabs_ctrl.cli import main
from mrabs_ctrl.errors import DesignError
from mrabs_ctrl.simulate import simulate_batch
from mrabs_ctrl.tyre import BURCKHARDT, ROADS

TS = 1e-3
BURCKHARDT_ROADS = [n for n, r in ROADS.items() if r.model == BURCKHARDT and n != "ice"]
PEAKED_ROADS = [n for n in ROADS if n != "ice"]


def _drive(roads, t_seg=1.0, change_dips=True):
    """Feed the estimator exact ``(s, mu(s))`` of each road in turn, swept as a closed loop
    would: an engagement ramp from 0 to the reference in force over 0.15 s, then ABS cycling
    of +-10 % at 8 Hz about the slip loop's response to the reference (a 30 ms lag); after a
    road change the closed loop's transient
    (slip overshooting by 80 % on a friction drop, dipping by 80 % on a rise, decaying in
    50 ms). Returns time, peak estimate and reference per sample."""
    srp = sr.pack_slipref("adaptive", TS)
    st = np.zeros((1, sr.N_SR))
    ref = np.zeros(1)
    sr.slipref_init(st, ref, srp)
    out = []
    n_seg = round(t_seg / TS)
    s_loop = 0.0  # the slip loop follows the reference with a 30 ms lag
    for j, rd in enumerate(roads):
        drop = j > 0 and rd.peak_mu < roads[j - 1].peak_mu
        for i in range(n_seg):
            t = i * TS
            r = st[0, sr.X_REF]
            s_loop += TS / 0.03 * (r - s_loop)
            cyc = 1.0 + 0.1 * math.sin(2 * math.pi * 8 * t)
            if j == 0:
                s = r * t / 0.15 if t < 0.15 else s_loop * cyc
            else:
                amp = 0.8 if drop else -0.8
                s = s_loop * (cyc + amp * math.exp(-t / 0.05))
            sr.observe(st[0], s, float(rd.mu(s)), srp)
            out.append((j * t_seg + t, st[0, sr.X_PEAK], sr.reference(st[0], TS, srp)))
    return np.array(out)


@pytest.mark.parametrize("name", BURCKHARDT_ROADS)
def test_peak_of_exact_burckhardt_data(name):
    """The bank recovers the closed-form peak ``ln(c1 c2 / c3) / c2`` within 5 %: the bank's
    c2 step is 10 % and the peak moves by less than that per step; the parabolic refinement
    between neighbours brings the error below half of it."""
    road = ROADS[name]
    out = _drive([road])
    assert out[-1, 1] == pytest.approx(road.peak_slip, rel=0.05)
    expected_ref = min(max(sr.REF_FRACTION * road.peak_slip, sr.REF_MIN), sr.REF_MAX)
    assert out[-1, 2] == pytest.approx(expected_ref, rel=0.05)


@pytest.mark.parametrize(("first", "second"), [("asphalt_dry", "snow"), ("snow", "asphalt_dry")])
def test_follows_a_road_change(first, second):
    """Both mu-jumps: after the change the peak estimate is within 15 % of the new road's
    within 0.5 s (the change test discards the old data after 15 ms; the new road's data must
    then reach the reference once more; a rise climbs by at most PEAK_REACH per sweep and the
    reference by REF_RISE_RATE)."""
    a, b = ROADS[first], ROADS[second]
    out = _drive([a, b])
    assert out[999, 1] == pytest.approx(a.peak_slip, rel=0.05)
    late = out[(out[:, 0] >= 1.5)]
    assert np.all(np.abs(late[:, 1] / b.peak_slip - 1.0) < 0.15)


def test_replay_reproduces_the_closed_loop_and_mu_hat_matches_the_plant():
    """The estimator reads only what the ECU has: replayed on the recorded signals it gives
    the recorded reference exactly. Its friction estimate, where the slip is steady, agrees
    with the plant's true friction (R_MU) within 5 % on both vehicles (ideal sensing: what
    is left is the static load-transfer and the neglected rolling resistance and drag,
    1-3 % of the load)."""
    for name in ("quarter_car", "motorcycle"):
        d = dataclasses.replace(load_design(name), brake="hydraulic")
        res = simulate(d, "pid", road="asphalt_dry", slip_ref="adaptive", t_max=2.0)
        est = sr.replay(d, res)
        np.testing.assert_array_equal(est["slip_ref"], res.slip_ref)
        steady = (res.t > 0.5) & (res.v > 5.0)
        for w in range(res.slip.shape[1]):
            ds = np.abs(np.gradient(res.slip[:, w], res.t))
            # a loaded wheel: the hard-braked motorcycle's rear wheel may lift (Fz = 0)
            ok = steady & (ds < 0.2) & (res.Fz[:, w] > 0.2 * res.Fz[0, w])
            if w == 0:
                assert ok.sum() > 100
            if ok.sum() < 100:
                continue
            rel = np.abs(est["mu"][ok, w] - res.mu[ok, w]) / res.mu[ok, w]
            assert np.median(rel) < 0.05, (name, w, np.median(rel))


def _lock_time_above(res, speed):
    """Longest time a wheel spends locked (slip > 0.9) with ABS active above ``speed`` [s]."""
    dt = res.scenario.sample_time * res.scenario.record_every
    locked = (res.slip > 0.9) & (res.abs_active & (res.v > speed))[:, None]
    return float(locked.sum(axis=0).max() * dt)


@pytest.mark.parametrize("vehicle", ["quarter_car", "motorcycle"])
def test_closed_loop_adaptive_against_oracle(vehicle):
    """Hydraulic brake, realistic sensing, PID designed once on the design's default road,
    100 km/h, every preset road with a friction peak: the adaptive reference's efficiency is
    within 0.08 of the oracle's on the same stop, and above 5 m/s it locks no wheel longer
    than the oracle does (plus two samples).

    Not ``lock_time == 0``: the oracle itself locks for up to 0.15 s on some roads under
    realistic sensing, in the last metres above the ABS cut-off (2-3 m/s, where the slip
    dynamics are fastest and the speed estimate has drifted; neither reference sees it).
    The efficiency margin covers where the estimate loses to the oracle: cobblestone_dry
    (peak 0.40, reached by climbing from the initial 0.14 in sweeps of at most PEAK_REACH)
    and the curves that are not Burckhardt curves (magic_formula_dry, matlab_abs_table: the
    bank extrapolates their peak from the rising side). The issue's bar (0.95 for the best
    of pid/smc/fuzzy) is measured in the report, not asserted here: PID alone, hydraulic,
    is 0.96-0.99 with the oracle on these roads.
    """
    d = dataclasses.replace(load_design(vehicle), brake="hydraulic")
    ctrl = make_controller("pid", d)
    scen = [
        dict(road=r, speed=100 / 3.6, sensing="realistic", slip_ref=m)
        for r in PEAKED_ROADS
        for m in ("oracle", "adaptive")
    ]
    res = simulate_batch(d, ctrl, scen, workers=2)
    for k, road in enumerate(PEAKED_ROADS):
        o, a = res[2 * k].metrics, res[2 * k + 1].metrics
        assert a["efficiency"] >= o["efficiency"] - 0.08, (road, o["efficiency"], a["efficiency"])
        lock_o, lock_a = (_lock_time_above(r, 5.0) for r in (res[2 * k], res[2 * k + 1]))
        assert lock_a <= lock_o + 0.002, (road, lock_o, lock_a)


def test_batch_equals_single_stops():
    d = load_design("quarter_car")
    kw = [
        dict(road="snow", speed=15.0, slip_ref="adaptive"),
        dict(road="asphalt_wet", speed=15.0, slip_ref="adaptive"),
    ]
    batch = simulate_batch(d, "pid", kw, workers=2)
    for b, k in zip(batch, kw, strict=True):
        one = simulate(d, "pid", **k)
        np.testing.assert_array_equal(b.slip_ref, one.slip_ref)
        assert b.metrics["stopping_distance"] == one.metrics["stopping_distance"]


def test_oracle_and_fixed_references_are_recorded():
    d = load_design("quarter_car")
    res = simulate(d, "pid", road="snow", speed=10.0)
    assert np.all(res.slip_ref == 0.9 * ROADS["snow"].peak_slip)
    res = simulate(d, "pid", road="snow", speed=10.0, slip_ref=0.07)
    assert np.all(res.slip_ref == 0.07)
    assert res.scenario.slip_ref_mode == "fixed"


@pytest.mark.parametrize("bad", ["auto", "", [0.1, 0.1, 0.1], 1.2, 0.0])
def test_bad_slip_ref_raises(bad):
    with pytest.raises(DesignError, match="slip_ref"):
        simulate(load_design("quarter_car"), "pid", slip_ref=bad)


def test_cli_adaptive(capsys):
    """``--slip-ref adaptive`` runs the estimator, names it in the table's header, and the
    JSON equals the library's stop of a PID designed for the default road (not ``--road``)."""
    base = ["simulate", "quarter_car", "--controller", "pid", "--road", "snow", "--speed", "10"]
    assert main([*base, "--slip-ref", "adaptive"]) == 0
    assert "adaptive slip reference" in capsys.readouterr().out.splitlines()[0]
    assert main([*base, "--slip-ref", "adaptive", "--json"]) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    qc = load_design("quarter_car")
    ref = simulate(qc, make_controller("pid", qc), road="snow", speed=10.0, slip_ref="adaptive")
    assert out["stopping_distance"] == ref.metrics["stopping_distance"]


def test_cli_bad_slip_ref_exits_2_with_one_line(capsys):
    code = main(["simulate", "quarter_car", "--slip-ref", "bogus"])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "slip_ref" in err and "adaptive" in err
