"""`mrabs actuator-sweep`: JSON equals the library call, a figure, bad input -> exit 2."""

from __future__ import annotations

import json

import pytest

from mrabs_ctrl import load_design
from mrabs_ctrl.cli import main
from mrabs_ctrl.cli._common import to_jsonable
from mrabs_ctrl.compare import actuator_sweep

BASE = ["actuator-sweep", "quarter_car", "--controllers", "bang_bang", "--speed", "15"]


def test_json_matches_the_library(capsys) -> None:
    code = main([*BASE, "--quantity", "faces", "--values", "8,12", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    ref = actuator_sweep(
        load_design("quarter_car"), "faces", [8, 12], controllers=("bang_bang",), speed=15.0
    )
    assert out == to_jsonable(ref.to_dict())
    assert out["road"] == "asphalt_wet" and out["values"] == [8.0, 12.0]


def test_table_and_figure(tmp_path, capsys) -> None:
    fig = tmp_path / "sweep.png"
    code = main([*BASE, "--quantity", "gap", "--values", "0.001", "--plot", str(fig)])
    assert code == 0
    text = capsys.readouterr().out
    assert "gap [m]" in text and "hydraulic reference" in text
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("quantity", "values", "words"),
    [
        ("gap", "", "comma-separated"),
        ("gap", "0.001,,0.002", "comma-separated"),
        ("gap", "nan", "finite"),
        ("gap", "abc", "not a number"),
        ("gap", "-0.001", "brakes.wheel.mr.gap"),
        ("faces", "0", "brakes.wheel.mr.faces"),
        ("faces", "2.5", "whole number"),
        ("supply_voltage", "5", "brakes.wheel.mr.driver.supply_voltage"),  # < R_c i_max = 8.8 V
        ("supply_voltage", "3,5", "below R_c i_max"),  # every value rejected: the first error
    ],
)
def test_bad_values_exit_2_with_one_line_and_no_figure(
    quantity, values, words, tmp_path, capsys
) -> None:
    fig = tmp_path / "f.png"
    code = main([*BASE, "--quantity", quantity, "--values", values, "--plot", str(fig)])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("mrabs actuator-sweep: error:")
    assert words in err
    assert not fig.exists()


def test_eddy_sweeps_match_the_library_and_a_rejected_value_is_reported(capsys) -> None:
    args = ["--quantity", "supply_voltage", "--values", "5,48", "--eddy", "none", "--json"]
    assert main([*BASE, *args]) == 0
    out = json.loads(capsys.readouterr().out)
    ref = actuator_sweep(
        load_design("quarter_car"),
        "supply_voltage",
        [5.0, 48.0],
        eddy="none",
        controllers=("bang_bang",),
        speed=15.0,
    )
    assert out == {"sweeps": [to_jsonable(ref.to_dict())]}
    assert "supply_voltage" in out["sweeps"][0]["rejected"][0]
    assert out["sweeps"][0]["rejected"][1] is None


def test_bad_eddy_exits_2_before_any_sweep(capsys) -> None:
    args = ["--quantity", "gap", "--values", "0.001", "--eddy", "none,laminated"]
    assert main([*BASE, *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "choose from solid, none" in err
    assert capsys.readouterr().out == ""


def test_unknown_quantity_is_a_usage_error(capsys) -> None:
    assert main([*BASE, "--quantity", "turns", "--values", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "supply_voltage" in err
