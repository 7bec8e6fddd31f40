"""`mrabs simulate`: JSON keys and numbers, figures, bad input -> exit 2 with one line."""

from __future__ import annotations

import json
import math
import time

import pytest

from mrabs_ctrl import load_design, make_controller, simulate
from mrabs_ctrl.cli import main
from mrabs_ctrl.errors import DesignError

REQUIRED = (
    "stopping_distance",
    "stopping_time",
    "ideal_distance",
    "efficiency",
    "adhesion_utilisation",
    "slip_rms",
    "slip_iae",
    "peak_slip",
    "lock_time",
    "peak_current",
    "rms_current",
    "coil_energy",
    "rear_lift_time",
    "min_rear_load",
    "max_pitch",
    "pitch_over",
    "status",
    "efficiency_instant",
    "energy_closure_error",
)


def test_json_matches_the_library(capsys):
    code = main(
        [
            "simulate",
            "quarter_car",
            "--controller",
            "constant",
            "--road",
            "snow",
            "--speed",
            "15",
            "--json",
        ]
    )
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    for key in REQUIRED:
        assert key in out
    assert out["controller"] == "constant" and out["road"] == "snow" and out["speed"] == 15.0
    qc = load_design("quarter_car")
    ref = simulate(qc, make_controller("constant", qc, road="snow"), road="snow", speed=15.0)
    assert out["stopping_distance"] == pytest.approx(ref.metrics["stopping_distance"], rel=1e-12)
    assert out["min_rear_load"] is None  # NaN for the quarter car -> JSON null


@pytest.mark.slow  # six figures (~4 s); quick: test_cli_info's torque-curve figure
def test_table_and_figures(tmp_path, capsys):
    code = main(["simulate", "--road", "asphalt_wet", "--speed", "12", "--plot", str(tmp_path)])
    assert code == 0
    text = capsys.readouterr().out
    assert "stopping_distance" in text and "efficiency" in text
    for stem in ("slip", "torque", "current", "speed", "distance", "overview"):
        f = tmp_path / f"{stem}.png"
        assert f.stat().st_size > 5000
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_mu_jump_option(capsys):
    code = main(["simulate", "quarter_car", "--mu-jump", "snow@10", "--jump-by", "speed", "--json"])
    assert code == 0
    jumped = json.loads(capsys.readouterr().out)
    main(["simulate", "quarter_car", "--json"])
    plain = json.loads(capsys.readouterr().out)
    assert jumped["stopping_distance"] > plain["stopping_distance"]


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["simulate", "--road", "asfalt_dry"], "road"),
        (["simulate", "--speed", "-1"], "speed"),
        (["simulate", "--speed", "nan"], "speed"),
        (["simulate", "--controller", "pdi"], "did you mean 'pid'"),
        (["simulate", "no_such_design"], "no_such_design"),
        (["simulate", "--sample-time", "0.00105"], "sample_time"),
        (["simulate", "--mu-jump", "snow@x"], "the switch point 'x' is not a number"),
        (["simulate", "--speed", "fast"], "invalid float value"),  # argparse's own type error
        (["simulate", "--speed", "1e6"], "100 m/s"),
        (["simulate", "--plant-step", "1e-9"], "plant_step >= "),
        (["simulate", "--sample-time", "1e-7"], "must be >= plant_step"),
        (["simulate", "--sample-time", "1e-7", "--plant-step", "1e-7"], "limit of 5e+07 steps"),
    ],
)
def test_bad_input_exits_2_with_one_line(argv, needle, capsys, tmp_path):
    code = main([*argv, "--plot", str(tmp_path)])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert needle in err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_controller_design_file_runs(tmp_path, capsys):
    """`mrabs design --out F` then `mrabs simulate --controller F`: same stop as the library."""
    out = tmp_path / "pid.toml"
    assert (
        main(["design", "quarter_car", "--controller", "pid", "--road", "snow", "--out", str(out)])
        == 0
    )
    capsys.readouterr()
    assert (
        main(
            [
                "simulate",
                "quarter_car",
                "--controller",
                str(out),
                "--road",
                "snow",
                "--speed",
                "15",
                "--json",
            ]
        )
        == 0
    )
    got = json.loads(capsys.readouterr().out)
    qc = load_design("quarter_car")
    ref = simulate(qc, make_controller("pid", qc, road="snow"), road="snow", speed=15.0)
    assert got["controller"] == "pid"
    assert got["stopping_distance"] == pytest.approx(ref.metrics["stopping_distance"], rel=1e-9)
    # a file made for another design is refused with one line, exit 2
    assert main(["simulate", "motorcycle", "--controller", str(out)]) == 2
    assert "quarter_car" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("option", "value", "quantity", "limit"),
    [
        ("--speed", "1e6", "speed", "<= 100 m/s"),
        ("--plant-step", "1e-9", "plant_step", "5e+07 steps"),
        ("--sample-time", "1e-7", "sample_time", ">= plant_step"),
    ],
)
def test_runaway_requests_are_refused_before_any_work(option, value, quantity, limit, capsys):
    """A speed past the models, a plant step that would take 2e10 RK4 steps, a sample time
    below the plant step: exit 2 at once with one line naming the quantity, limit and fix."""
    t0 = time.perf_counter()
    assert main(["simulate", "quarter_car", option, value]) == 2
    assert time.perf_counter() - t0 < 10.0
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert f"scenario: {quantity} = " in err and limit in err
    assert "use " in err or "give " in err or "raise " in err  # the fix


# ------------------------------------------------------- the scenario's limits (library)


def test_work_and_memory_are_estimated_before_the_run():
    """Steps ``t_max / plant_step``; memory three copies of the record plus noise/delay line."""
    from mrabs_ctrl.scenario import make_scenario
    from mrabs_ctrl.scenario_checks import MAX_MEMORY, estimate_work

    qc, mc = load_design("quarter_car"), load_design("motorcycle")
    scen = make_scenario(qc)
    steps, samples, memory = estimate_work(qc, scen)
    assert steps == int(scen.t_max / 1e-4) + 1 and samples == int(scen.t_max / 1e-3) + 2
    assert memory == 3 * (samples + 2) * (9 + 8) * 8  # 9 body channels (v_est), 8 per wheel
    noisy = estimate_work(qc, make_scenario(qc, wheel_speed_noise=0.1))[2]
    assert noisy == memory + samples * 8
    hyd = estimate_work(qc, make_scenario(qc, brake="hydraulic"))[2]
    assert hyd == memory + (round(qc.brakes[0].hydraulic.delay / 1e-4) + 1) * 8
    # ice from 100 m/s recorded every 0.1 ms: 3.6 GB, refused; every 10th sample is fine
    big = dict(road="ice", speed=100.0, sample_time=1e-4)
    with pytest.raises(DesignError, match=r"sample_time = 0.0001 s records .* GiB memory limit"):
        make_scenario(mc, **big)
    assert estimate_work(mc, make_scenario(mc, **big, record_every=10))[2] < MAX_MEMORY


@pytest.mark.parametrize(
    ("kwargs", "text"),
    [
        ({"speed": 1e6}, "speed = 1000000.0 m/s is not allowed: must be <= 100 m/s"),
        ({"speed": True}, "true/false is not a number"),
        ({"plant_step": 1e-9}, "above the limit of 5e+07 steps: use plant_step >= "),
        # the fastest derived coil lag is 58 ms (motorcycle rear, L_inc at i_max)
        ({"plant_step": 0.1, "sample_time": 0.1}, "actuator time constant"),
        ({"sample_time": 1.0}, "must be <= 0.1 s"),
        ({"sample_time": 1e-7}, "must be >= plant_step = 0.0001 s"),
        ({"t_max": 1e9}, "RK4 steps over t_max = 1e+09 s"),
        ({"slip_ref": "x"}, "give one slip or 1"),
        ({"slip_ref": [0.1, 0.1, 0.1]}, "give one slip or 1"),
        ({"encoder_teeth": math.inf}, "whole number from 0 to 10000"),
        ({"encoder_teeth": 48.5}, "whole number"),
        ({"seed": -1}, "seed = -1 is not allowed"),
        ({"seed": math.nan}, "whole number >= 0"),
        ({"record_every": 1.5}, "whole number >= 1"),
        ({"v_eps": 5.0}, "must be <= 1 m/s"),
        ({"wheel_speed_noise": 1e300}, "must be <= 10000 rad/s"),
        ({"slip_ref_step": (1.0, 2.0)}, "in (-1, 1)"),
        ({"slip_ref_step": "ab"}, "give (time [s], size [-])"),
        ({"road_changes": "ab"}, "sequence of (switch point, road) pairs"),
        ({"road_changes": [(1.0, 5)]}, "give a road preset name"),
        ({"road": "foo"}, "scenario: unknown road 'foo'; choose one of the presets"),
        ({"change_by": ["x"]}, "choose one of position"),
        ({"brake": 3}, "choose 'mr' or 'hydraulic'"),
    ],
)
def test_every_scenario_option_is_checked(kwargs, text):
    from mrabs_ctrl.scenario import make_scenario

    with pytest.raises(DesignError) as info:
        make_scenario(load_design("quarter_car"), **kwargs)
    msg = str(info.value)
    assert text in msg and "\n" not in msg
    assert "road unknown road" not in msg


def test_scenario_needs_a_design():
    from mrabs_ctrl.scenario import make_scenario

    with pytest.raises(DesignError, match="give a Design"):
        make_scenario("quarter_car")  # type: ignore[arg-type]


def test_a_pitch_over_is_reported_with_its_reason(tmp_path, capsys):
    """A sport geometry (a = 0.55 m, h = 0.65 m) on dry asphalt with the driver's full demand
    and ``--pitch-protection off`` flips over: the table says ``pitch_over`` and why the
    efficiency is n/a; the JSON has ``status`` and a null efficiency. (With the protection,
    the default, it stops: tests/test_pitchguard.py.)"""
    from mrabs_ctrl.design.write import design_toml

    toml = design_toml(load_design("motorcycle"))
    toml = toml.replace("cg_to_front = 0.7 ", "cg_to_front = 0.55").replace(
        "cg_to_rear = 0.7 ", "cg_to_rear = 0.85"
    )
    toml = toml.replace("cg_height = 0.6 ", "cg_height = 0.65")
    path = tmp_path / "sport.toml"
    path.write_text(toml, encoding="utf-8")
    assert load_design(path).vehicle.geometry.cg_height == 0.65
    args = ["simulate", str(path), "--controller", "none", "--road", "asphalt_dry"]
    args += ["--pitch-protection", "off"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "pitch_over" in out and "note: pitch_over" in out
    assert main([*args, "--json"]) == 0
    js = json.loads(capsys.readouterr().out)
    assert js["status"] == "pitch_over" and js["pitch_over"] is True
    assert js["efficiency"] is None and js["stopped"] is False


def test_hydraulic_brake_gets_a_controller_designed_for_it(capsys):
    """``--brake hydraulic --controller smc`` designs the sliding-mode law for the hydraulic
    brake it drives (its inner loop follows the actuator's lag: the design procedure on that
    actuator, as ``compare_brakes`` does), not for the design file's MR brake: the JSON equals
    the library stop with the hydraulic-brake design, and differs from the MR-designed law on
    the same brake."""
    import dataclasses

    args = ["simulate", "quarter_car", "--controller", "smc", "--road", "asphalt_wet"]
    assert main([*args, "--brake", "hydraulic", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    qc = load_design("quarter_car")
    hyd = dataclasses.replace(qc, brake="hydraulic")
    ref = simulate(hyd, make_controller("smc", hyd, road="asphalt_wet"), road="asphalt_wet")
    assert out["stopping_distance"] == pytest.approx(ref.metrics["stopping_distance"], rel=1e-12)
    mr_designed = make_controller("smc", qc, road="asphalt_wet")
    other = simulate(qc, mr_designed, road="asphalt_wet", brake="hydraulic")
    assert other.metrics["stopping_distance"] != pytest.approx(out["stopping_distance"], rel=1e-9)
