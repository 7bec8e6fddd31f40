"""The MR-vs-hydraulic study (mrabs_ctrl.study): its scenario set, checks, rows, report.

One reduced run serves the module (:func:`small`: a designed controller, SMC, a fixed-rule
one, bang_bang, and no ABS on both brakes over a straight stop with the adhesion check, a
straight stop of the quick set, an R13-H mu-jump and an R78 transition, in both variants: 48
stops, 4 cheap designs (the realistic variant's, on the default road, are among the
oracle's), the actuator sweep). Its rows are checked cell by cell against
``mrabs simulate --json`` where the command expresses the cell, else against the library call
with the controller designed on the default road; the whole command on the default
controllers, its figures and the browser test are in tests/test_cli_compare.py.
"""

from __future__ import annotations

import dataclasses
import json
import math
import signal

import numpy as np
import pytest

from _html_refs import references
from mrabs_ctrl import simulate
from mrabs_ctrl.design.params import G
from mrabs_ctrl.errors import InputError
from mrabs_ctrl.study import (
    BRAKES,
    CHECKS,
    STUDY_CONTROLLERS,
    VARIANTS,
    StudyScenario,
    Variant,
    check_variants,
    run_study,
    study_scenarios,
    study_size,
)
from mrabs_ctrl.study import report as report_module
from mrabs_ctrl.study import run as run_module
from mrabs_ctrl.study.findings import (
    POINTS,
    best_per_scenario,
    failed_checks,
    findings,
    summary_table,
    summary_text,
    variant_contrast,
    variant_pairs,
)
from mrabs_ctrl.study.report import (
    MARKER,
    check_report_target,
    figure_captions,
    render_figures,
    results_csv,
    results_dict,
    write_report,
)
from mrabs_ctrl.study.scenarios import (
    ADHESION_MIN,
    EXTRA_SCENARIOS,
    JUMP_SPEED,
    R13H_JUMP,
    R78_LOW,
    jump_pair,
)
from mrabs_ctrl.tyre import ROADS, get_road
from test_cli_compare import (
    PNG_SIGNATURE,
    assert_row_agrees,
    library_cell,
    png_size,
    simulate_cell,
)

FEW = ("straight_50_snow", "straight_100_asphalt_dry", "r13h_high_low", "r78_high_low")
"""Scenarios of the reduced run: an adhesion-checked straight stop, a straight stop of the
quick set, a mu-jump and an R78 transition (two first roads: four SMC designs)."""
FEW_CONTROLLERS = ("smc", "bang_bang", "none")
"""A designed controller (its record designed in a worker process), a fixed-rule one and the
no-ABS reference."""
SMALL_VARIANTS = ("realistic", "oracle")
"""Variants of the reduced run: the headline and the ceiling (the ``fixed`` variant is
checked by its options here and end to end in tests/test_cli_compare.py)."""


@pytest.fixture(scope="module")
def small(motorcycle):
    """:data:`FEW_CONTROLLERS` on both brakes over :data:`FEW` in both variants, two jobs
    (48 stops); the actuator sweep on two of its supply voltages (its figure is rendered
    here; the sweep itself is tested in tests/test_actuator_sweep.py)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(run_module, "SWEEP_VALUES", run_module.SWEEP_VALUES[1::2])
        return run_study(
            motorcycle, controllers=FEW_CONTROLLERS, only=FEW, variants=SMALL_VARIANTS, jobs=2
        )


def test_the_set_covers_every_road_speed_and_check(motorcycle, quarter_car):
    mc = {s.name: s for s in study_scenarios(motorcycle)}
    qc = {s.name for s in study_scenarios(quarter_car)}
    for v in (50, 100, 130):
        for r in ROADS:
            assert f"straight_{v}_{r}" in mc and f"straight_{v}_{r}" in qc
    assert mc["straight_50_ice"].checks == ("adhesion",)
    assert mc["straight_100_ice"].checks == ()
    r78 = {"r78_high_mu", "r78_low_mu", "r78_high_low", "r78_low_high"}
    assert r78 <= set(mc) and not r78 & qc  # R78 is a motorcycle regulation
    assert {"r13h_high_low", "r13h_low_high"} <= qc
    assert len(mc) == 3 * len(ROADS) + 6 + len(EXTRA_SCENARIOS["motorcycle"])
    assert mc["pitch_off_100_asphalt_dry"].kwargs == {"pitch_protection": "off"}
    # the default run: every controller on both brakes over the whole set, one row each
    assert STUDY_CONTROLLERS == ("pid", "smc", "fuzzy", "bang_bang", "rule_based", "none")
    assert BRAKES == ("mr", "hydraulic")
    assert tuple(VARIANTS) == ("realistic", "fixed", "oracle")  # the headline first
    assert study_size(motorcycle) == 3 * 6 * 2 * len(mc)
    assert study_size(quarter_car) == 3 * 6 * 2 * len(qc)
    assert study_size(motorcycle, variants=("oracle",)) == 6 * 2 * len(mc)
    quick = study_scenarios(motorcycle, quick=True)
    assert [s.name for s in quick] == [
        "straight_100_asphalt_dry",
        "straight_100_asphalt_wet",
        "straight_100_snow",
    ]
    assert all(not s.checks for s in quick)
    assert study_size(motorcycle, quick=True) == 3 * 6 * 2 * 3


def test_the_variants_are_what_the_ecu_knows(motorcycle):
    """realistic: realistic sensing, designed once on the default road whatever road the stop
    starts on; oracle: ideal sensing, designed for the stop's first road. A variant's slip
    reference goes to the simulator only when it sets one; a scenario's own options win."""
    real, oracle = VARIANTS["realistic"], VARIANTS["oracle"]
    snow = {s.name: s for s in study_scenarios(motorcycle)}["straight_50_snow"]
    assert real.road_for(motorcycle, snow) == motorcycle.default_road != "snow"
    assert oracle.road_for(motorcycle, snow) == "snow"
    ref = {} if real.slip_ref is None else {"slip_ref": real.slip_ref}
    assert real.options() == {"sensing": "realistic", **ref}
    assert oracle.options() == {"sensing": "ideal"}
    # the fixed variant: the same ECU, with the reference of the road it is designed on
    # (0.9 of the closed-form Burckhardt peak ln(c1 c2 / c3) / c2 of dry asphalt)
    c1, c2, c3 = 1.2801, 23.99, 0.52
    peak = math.log(c1 * c2 / c3) / c2
    fix = VARIANTS["fixed"]
    assert fix.road_for(motorcycle, snow) == motorcycle.default_road == "asphalt_dry"
    opts = fix.options(motorcycle)
    assert opts == {"sensing": "realistic", "slip_ref": pytest.approx(0.9 * peak, rel=1e-3)}
    with pytest.raises(InputError, match="needs the design"):
        fix.options()
    fixed = Variant("fixed", sensing="ideal", slip_ref=0.08, design_road="start")
    assert fixed.options() == {"sensing": "ideal", "slip_ref": 0.08}
    s = StudyScenario("x", "snow", 20.0, kwargs={"sensing": "ideal", "demand": 0.5})
    assert s.options(real) == {
        "sensing": "ideal",
        **ref,
        "road": "snow",
        "speed": 20.0,
        "demand": 0.5,
    }
    assert check_variants(["oracle", "realistic"]) == ("oracle", "realistic")
    for bad in ([], ["oracle", "oracle"], ["psychic"]):
        with pytest.raises(InputError, match="variants"):
            check_variants(bad)
    with pytest.raises(InputError, match="design_road"):
        Variant("x", sensing="ideal", slip_ref=None, design_road="guess")


def test_mu_jumps_meet_the_regulations_friction_ratios(motorcycle):
    """R13-H: k_H >= 0.5 and k_H / k_L >= 2 with k the peak friction; R78 low <= 0.45."""
    high, low = R13H_JUMP
    assert get_road(high).peak_mu >= 0.5
    assert get_road(high).peak_mu >= 2 * get_road(low).peak_mu
    assert get_road(R78_LOW[0]).peak_mu <= 0.45
    with pytest.raises(InputError, match="k_H / k_L >= 2"):
        jump_pair("asphalt_dry", "asphalt_wet")  # 1.17 / 0.80 < 2
    s = {x.name: x for x in study_scenarios(motorcycle)}["r13h_high_low"]
    # ABS braking for 1 s at the first road's peak friction before the jump at 50 km/h
    assert s.speed == pytest.approx(50 / 3.6 + G * get_road(high).peak_mu * 1.0)
    opts = s.options()
    assert opts["road_changes"] == [(JUMP_SPEED, low)] and opts["change_by"] == "speed"


def test_checks_pass_on_their_rules(motorcycle, quarter_car):
    stopped = {"status": "stopped", "lock_time": 0.0, "adhesion_utilisation": 0.72}
    adh = CHECKS["adhesion"].passes
    assert ADHESION_MIN == {"quarter_car": 0.75, "motorcycle": 0.70}
    assert adh(stopped, motorcycle) and not adh(stopped, quarter_car)
    assert not adh(dict(stopped, adhesion_utilisation=math.nan), motorcycle)
    assert not adh(dict(stopped, status="pitch_over"), motorcycle)
    for name in ("mu_jump", "r78_stop", "r78_transition"):
        ok = CHECKS[name].passes
        assert ok(stopped, motorcycle)
        assert not ok(dict(stopped, lock_time=0.001), motorcycle)
        assert not ok(dict(stopped, status="timeout"), motorcycle)


def test_a_row_for_every_cell_in_order(small):
    """Variant-major, then controller, brake, scenario (the set's order); the same keys."""
    cells = [(r["variant"], r["controller"], r["brake"], r["scenario"]) for r in small.rows]
    assert cells == [
        (v, c, b, s) for v in SMALL_VARIANTS for c in FEW_CONTROLLERS for b in BRAKES for s in FEW
    ]
    assert len(small.rows) == len(SMALL_VARIANTS) * len(FEW_CONTROLLERS) * len(BRAKES) * len(FEW)
    assert len({tuple(r) for r in small.rows}) == 1


@pytest.mark.parametrize(
    "cell",
    [
        ("oracle", "smc", "mr", "straight_50_snow"),  # designed, MR, straight (adhesion)
        ("oracle", "smc", "hydraulic", "r13h_high_low"),  # designed, hydraulic, mu-jump
        ("oracle", "bang_bang", "mr", "r78_high_low"),  # fixed-rule, MR, R78 transition
        ("oracle", "bang_bang", "hydraulic", "straight_100_asphalt_dry"),
        ("oracle", "none", "hydraulic", "r78_high_low"),  # no ABS: wheels lock
        # realistic cells that start on the default road (the command designs on --road;
        # the realistic SMC rows are checked against the library call below)
        ("realistic", "bang_bang", "hydraulic", "r13h_high_low"),
        ("realistic", "bang_bang", "mr", "r78_high_low"),
    ],
)
def test_rows_agree_with_mrabs_simulate(small, motorcycle, cell, capsys):
    """A row is `mrabs simulate --json [--sensing realistic]` of that cell: the same numbers,
    the locked wheels of its per-wheel metrics, and its check column is the check's rule on
    those metrics."""
    v, *rest = cell
    row = results_dict(small)["rows"][small.rows.index(small.row(*rest, variant=v))]
    scen = {s.name: s for s in small.scenarios}[cell[3]]
    sim = simulate_cell(capsys, row, scen)
    assert_row_agrees(row, sim)
    for c in CHECKS:
        want = CHECKS[c].passes(sim, motorcycle) if c in scen.checks else None
        assert row[f"check_{c}"] is want, c


@pytest.mark.parametrize(
    "cell",
    [
        ("smc", "mr", "straight_50_snow"),  # designed on asphalt_dry, stops on snow
        ("smc", "hydraulic", "r13h_high_low"),  # designed and starting on asphalt_dry
        ("bang_bang", "hydraulic", "straight_50_snow"),
        ("none", "mr", "straight_50_snow"),
    ],
)
def test_realistic_rows_are_the_library_call_designed_on_the_default_road(small, motorcycle, cell):
    """A realistic row is ``simulate(d, make_controller(name, d, road=design.default_road),
    sensing="realistic", ...)`` (for a stop that starts off the default road `mrabs simulate`
    cannot express it: it designs on --road), and its check column is the rule on those
    metrics."""
    row = results_dict(small)["rows"][small.rows.index(small.row(*cell, variant="realistic"))]
    scen = {s.name: s for s in small.scenarios}[cell[2]]
    sim = library_cell(row, scen)
    assert_row_agrees(row, sim)
    assert row["speed_estimate_rms"] > 0.0  # the controller saw an estimate, not the truth
    for c in CHECKS:
        want = CHECKS[c].passes(sim, motorcycle) if c in scen.checks else None
        assert row[f"check_{c}"] is want, c


def test_the_variants_differ_only_in_what_the_controller_sees(small, motorcycle):
    """Without ABS no controller reads the sensors or the design: what makes a ``none`` stop
    of the realistic variant differ from the oracle's is only the motorcycle's pitch
    protection and combined braking, which act on the sensed deceleration. With them off the
    motion is the same in both variants (``lock_time`` is not compared: it counts while the
    ABS is engaged, which the ECU decides from its speed estimate). The oracle sees the true
    speed (zero estimate error), the realistic variant does not."""
    for b in BRAKES:
        d = dataclasses.replace(motorcycle, brake=b)
        scens = {s.name: s for s in study_scenarios(motorcycle)}
        for s in FEW:
            off = {}
            for variant in SMALL_VARIANTS:
                opts = {**scens[s].options(VARIANTS[variant], d), "pitch_protection": "off"}
                off[variant] = simulate(d, "none", brake=b, **opts).metrics
            for key in ("stopping_distance", "stopping_time", "efficiency", "peak_slip"):
                assert off["realistic"][key] == off["oracle"][key], (b, s, key)
            # the study's oracle row is the same stop with the default protection
            opts = scens[s].options(VARIANTS["oracle"], d)
            ref = simulate(d, "none", brake=b, **opts).metrics["stopping_distance"]
            assert small.row("none", b, s, "oracle")["stopping_distance"] == ref
    for r in small.rows:
        if r["variant"] == "oracle":
            assert r["speed_estimate_rms"] == 0.0
        else:
            assert r["speed_estimate_rms"] > 0.0


def test_side_by_side_is_computed_from_the_rows(small):
    """The cost of the headline against the oracle is the mean over the straight stops of
    the efficiency difference, in points; its sentence, its table line and the figure's
    pairs come from the same rows."""
    straight = [s for s in FEW if s.startswith("straight_")]
    pairs = variant_pairs(small, "oracle")
    assert len(pairs) == len(FEW_CONTROLLERS) * len(BRAKES) * len(straight)
    contrasts = {(x.controller, x.brake): x for x in variant_contrast(small)}
    assert len(contrasts) == len(FEW_CONTROLLERS) * len(BRAKES)
    for (c, b), x in contrasts.items():
        eff = [
            (
                small.row(c, b, s, "realistic")["efficiency"],
                small.row(c, b, s, "oracle")["efficiency"],
            )
            for s in straight
        ]
        assert x.n == len(straight)
        assert x.cost == pytest.approx(POINTS * sum(o - r for r, o in eff) / len(eff))
        assert x.mean_efficiency == pytest.approx(sum(r for r, _ in eff) / len(eff))
        for v, passed, run in (
            ("realistic", x.checks_passed, x.checks_run),
            ("oracle", x.checks_passed_reference, x.checks_run_reference),
        ):
            marks = [
                r[f"check_{k}"]
                for r in small.rows
                if (r["variant"], r["controller"], r["brake"]) == (v, c, b)
                for k in CHECKS
                if r[f"check_{k}"] is not None
            ]
            assert (passed, run) == (sum(marks), len(marks))
    sentences = findings(small)["realistic against oracle"]
    x = contrasts[("smc", "mr")]
    verb = "costs" if x.cost >= 0 else "gains"
    assert any(
        t.startswith(f"smc on the MR brake: the realistic variant {verb} {abs(x.cost):.1f} points")
        for t in sentences
    )
    table = summary_text(small).splitlines()
    line = next(t for t in table if t.startswith("smc         mr "))
    assert line.split()[-1] == f"{x.cost:.1f}"
    assert {(r.variant, r.controller, r.brake) for r in summary_table(small)} == {
        (v, c, b) for v in SMALL_VARIANTS for c in FEW_CONTROLLERS for b in BRAKES
    }


def test_rows_do_not_depend_on_the_jobs(small, motorcycle):
    """One job (designs on the calling thread, stops in turn) gives the numbers of two (designs
    in worker processes, stops on threads), in both variants, and the quick set's cell equals
    the full set's."""
    one = run_study(
        motorcycle,
        controllers=FEW_CONTROLLERS,
        quick=True,
        only=(FEW[1],),
        variants=SMALL_VARIANTS,
        jobs=1,
    )
    assert len(one.rows) == len(SMALL_VARIANTS) * len(FEW_CONTROLLERS) * len(BRAKES)
    for r in one.rows:
        other = small.row(r["controller"], r["brake"], r["scenario"], r["variant"])
        assert json.dumps(r, sort_keys=True) == json.dumps(other, sort_keys=True)


def test_scenario_and_variant_options_reach_the_simulator(motorcycle, monkeypatch):
    """A scenario's own ``kwargs`` (here half the driver's demand) and a variant's slip
    reference (here a fixed 0.05, in a variant added to the table) are passed to ``simulate``
    as they are: each row is the library call with them, and the stops differ from those
    without them."""
    fixed = Variant("fixed", sensing="ideal", slip_ref=0.05, design_road="start")
    monkeypatch.setitem(VARIANTS, "fixed", fixed)
    half = StudyScenario("half_demand", "asphalt_dry", 40 / 3.6, kwargs={"demand": 0.5})
    plain = StudyScenario("full_demand", "asphalt_dry", 40 / 3.6)
    st = run_study(  # quick: no actuator sweep
        motorcycle,
        quick=True,
        controllers=("bang_bang",),
        variants=("fixed",),
        scenarios=(half, plain),
    )
    data = results_dict(st)
    assert [s["kwargs"] for s in data["scenarios"]] == [{"demand": 0.5}, {}]
    assert data["variants"][0]["slip_ref"] == 0.05
    for row in data["rows"]:
        if row["brake"] == "mr":
            assert_row_agrees(
                row, library_cell(row, half if row["scenario"] == half.name else plain)
            )
    for b in BRAKES:
        assert (
            st.row("bang_bang", b, half.name)["stopping_distance"]
            > (st.row("bang_bang", b, plain.name)["stopping_distance"])
        )
    # one variant: no side-by-side (no cost column, no comparison section, no figure)
    assert "cost" not in summary_text(st).splitlines()[2]
    assert set(findings(st)) == {
        "best controller per scenario",
        "MR against hydraulic",
        "failed checks",
    }
    assert not any(k.startswith("variants_") for k in figure_captions(st))
    oracle_ref = library_cell(dict(data["rows"][1], variant="oracle"), plain)
    assert oracle_ref["slip_rms"] != pytest.approx(
        st.row("bang_bang", "mr", plain.name)["slip_rms"]
    )


def test_check_columns_follow_the_metrics(small):
    for r in small.rows:
        s = r["scenario"]
        no_lock = r["status"] == "stopped" and r["lock_time"] == 0.0
        eps_ok = (
            r["status"] == "stopped" and r["adhesion_utilisation"] >= ADHESION_MIN["motorcycle"]
        )
        assert r["check_adhesion"] is (None if s != "straight_50_snow" else eps_ok)
        assert r["check_mu_jump"] is (None if s != "r13h_high_low" else no_lock)
        assert r["check_r78_transition"] is (None if s != "r78_high_low" else no_lock)
        assert r["check_r78_stop"] is None
        assert (r["lock_time"] > 0) is bool(r["locked_wheels"])
    # without ABS the driver's full demand locks a wheel once the road turns to low friction
    for b in BRAKES:
        for v in SMALL_VARIANTS:
            assert small.row("none", b, "r78_high_low", v)["check_r78_transition"] is False
    fails = {(f.variant, f.controller, f.brake, f.scenario, f.check) for f in failed_checks(small)}
    for v in SMALL_VARIANTS:
        assert (v, "none", "mr", "r78_high_low", "r78_transition") in fails
    assert fails == {
        (r["variant"], r["controller"], r["brake"], r["scenario"], c)
        for r in small.rows
        for c in CHECKS
        if r[f"check_{c}"] is False
    }


def test_best_controller_is_the_highest_efficiency(small):
    for v in SMALL_VARIANTS:
        for b in best_per_scenario(small, v):
            effs = [
                r["efficiency"]
                for r in small.rows
                if r["scenario"] == b.scenario
                and r["brake"] == b.brake
                and r["status"] == "stopped"
                and r["variant"] == v
            ]
            assert b.efficiency == max(effs)
    text = findings(small)
    assert len(text["best controller per scenario"]) == 2 + 2 * len(FEW)  # + a tally per brake
    fails = failed_checks(small)
    listed = text["failed checks"]
    assert len(listed) == 1 + len(fails)
    for f in fails:
        assert any(
            t.startswith(
                f"{f.variant}: {f.controller}, {f.brake} brake, {f.scenario}: check "
                f"{f.check} failed"
            )
            for t in listed
        )


def test_report_is_complete_and_self_contained(small, tmp_path):
    """The figures of a study without the figure stop (the torque-current curve, the
    efficiency map, realistic against oracle, the actuator sweep of the full set) render as
    PNGs, one per caption;
    the folder holds them, the results and a page embedding all of them."""
    pngs = render_figures(small)  # in forked workers where the platform forks, as the command does
    assert (
        set(pngs)
        == set(figure_captions(small))
        == {
            "torque_current",
            "efficiency_heatmap",
            "variants_oracle",
            "actuator_sweep",
        }
    )
    for name, png in pngs.items():
        assert png.startswith(PNG_SIGNATURE) and min(png_size(png)) > 100, name
    out = write_report(
        small, tmp_path / "rep", summary={"name": "motorcycle", "mass": 250.0}, figures=pngs
    )
    assert {p.name: p.read_bytes() for p in (out / "figures").iterdir()} == {
        f"{k}.png": v for k, v in pngs.items()
    }
    data = json.loads((out / "results.json").read_text())
    assert len(data["rows"]) == len(small.rows)
    assert data == json.loads(json.dumps(results_dict(small)))
    assert (out / "results.csv").read_text() == results_csv(small)
    assert (out / MARKER).is_file()
    refs = references((out / "report.html").read_text())
    bad = [r for r in refs if not (r.startswith("data:") or r.startswith("#"))]
    assert not bad, f"report.html refers outside itself: {bad[:3]}"
    assert sum(r.startswith("data:image/png;base64,") for r in refs) == len(pngs)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"], "no temporary folder is left"


STUB = {"x": PNG_SIGNATURE + b"stub"}
"""Figure bytes for the tests of the folder handling (no rendering)."""


def test_report_folder_is_replaced_only_when_it_is_a_report(small, tmp_path):
    other = tmp_path / "mine"
    other.mkdir()
    (other / "thesis.tex").write_text("keep me")
    with pytest.raises(InputError, match="not an mrabs report"):
        check_report_target(other)
    with pytest.raises(InputError, match="does not exist"):
        check_report_target(tmp_path / "no" / "such")
    first = write_report(small, tmp_path / "rep", figures=STUB)
    (first / "stale.txt").write_text("old")
    again = write_report(small, tmp_path / "rep", figures=STUB)
    assert again == first and not (again / "stale.txt").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine", "rep"]
    assert (other / "thesis.tex").read_text() == "keep me"


def _snapshot(folder):
    return {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_sigint_while_writing_leaves_no_half_report(small, tmp_path, monkeypatch):
    """A real SIGINT while the temporary folder is being filled (the page is rendered after
    the figures and results are in it): no report, no temporary folder; a previous report
    at the target is left as it was."""

    def interrupted(*args, **kwargs):
        signal.raise_signal(signal.SIGINT)  # Python's handler raises KeyboardInterrupt here
        raise AssertionError("SIGINT did not interrupt")  # pragma: no cover

    old = write_report(small, tmp_path / "old", figures=STUB)
    (old / "mine.txt").write_text("from the previous run")
    before = _snapshot(old)
    monkeypatch.setattr(report_module, "report_html", interrupted)
    for target in (tmp_path / "new", old):
        with pytest.raises(KeyboardInterrupt):
            write_report(small, target, figures=STUB)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old"], "no half report, no temp"
    assert _snapshot(old) == before


def test_bad_arguments_raise_the_packages_errors(motorcycle):
    with pytest.raises(InputError, match="jobs"):
        run_study(motorcycle, jobs=0)
    with pytest.raises(InputError, match="unknown controller"):
        run_study(motorcycle, controllers=("pid", "nope"))
    with pytest.raises(InputError, match="scenario"):
        run_study(motorcycle, only=("straight_77_mud",))
    with pytest.raises(InputError, match="variants"):
        run_study(motorcycle, variants=("realistic", "psychic"))


def test_torque_views_match_the_brake_models(small, motorcycle):
    """MR: field + viscous torque of the curve; hydraulic: the MR field torque, capped at
    K_p p_max (the command is read as the MR brake's static torque)."""
    for w, tv in enumerate(small.torque):
        hyd = motorcycle.brakes[w].hydraulic
        cap = hyd.torque_gain * hyd.p_max
        np.testing.assert_allclose(tv.hydraulic, np.minimum(tv.curve.field_torque, cap), rtol=1e-9)


def test_the_report_states_what_pitch_protection_costs(motorcycle):
    """The motorcycle's set carries dry asphalt from 100 km/h with pitch protection off beside
    the protected stop; the findings state the longer stop from those two rows, and the
    physics holds: with protection the rear stays down (at most 0.1 s up), without it the
    PID held at the friction peak lifts it, and the protected stop is the longer one."""
    st = run_study(
        motorcycle,
        controllers=("pid",),
        only=("straight_100_asphalt_dry", "pitch_off_100_asphalt_dry"),
        variants=("oracle",),
        jobs=1,
    )
    sentences = findings(st)["pitch protection"]
    assert len(sentences) == len(BRAKES)
    for b, text in zip(BRAKES, sentences, strict=True):
        on = st.row("pid", b, "straight_100_asphalt_dry")
        off = st.row("pid", b, "pitch_off_100_asphalt_dry")
        assert on["rear_lift_time"] <= 0.1 < off["rear_lift_time"]
        d_on, d_off = on["stopping_distance"], off["stopping_distance"]
        assert d_on > d_off
        assert text.startswith(f"pid, {b} brake, straight_100_asphalt_dry: with pitch")
        assert f"{d_on - d_off:.2f} m ({100 * (d_on / d_off - 1):.1f} %) longer" in text
