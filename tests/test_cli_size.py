"""``mrabs size``: the written design meets its target (checked on the loaded file), the
objective moves the right way, infeasible targets exit 2 and write nothing."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from mrabs_ctrl import brake
from mrabs_ctrl.cli import main
from mrabs_ctrl.design import G, load_design
from mrabs_ctrl.magnetic.sizing import rise_time_estimate
from mrabs_ctrl.magnetic.summary import brake_mass
from mrabs_ctrl.tyre import ROADS
from mrabs_ctrl.vehicle import loads, rear_lift_deceleration

BUDGET = ["--maxiter", "4", "--popsize", "5"]  # ~100 candidates, well under a second
ENVELOPE = ["--max-outer-radius", "0.16", "--supply-voltage", "48"]


def run_size(capsys: pytest.CaptureFixture[str], *argv: str) -> dict[str, Any]:
    rc = main(["size", *argv, *BUDGET, "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    return json.loads(out)


def front_lock_torque() -> float:
    """``R mu* Fz`` of the motorcycle front wheel at the lift-limited dry-asphalt stop."""
    d = load_design("motorcycle")
    mu = ROADS["asphalt_dry"].peak_mu
    fz = loads(d, min(G * mu, rear_lift_deceleration(d))).front
    return d.vehicle.wheels[0].radius * mu * fz


@pytest.fixture(scope="module")
def sized(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    import contextlib
    import io

    out = {}
    for objective in ("rise_time", "mass"):
        path = tmp_path_factory.mktemp(objective) / "bike.toml"
        with contextlib.redirect_stdout(io.StringIO()):
            rc = main(["size", "motorcycle", "-o", str(path), "--minimise", objective,
                       *ENVELOPE, *BUDGET])  # fmt: skip
        assert rc == 0
        out[objective] = path
    return out


def test_written_design_locks_the_wheel(sized: dict[str, Path]) -> None:
    t_lock = front_lock_torque()
    base = load_design("motorcycle")
    for path in sized.values():
        d = load_design(path)  # the file loads (the loader checks winding, supply, circuit)
        mr = d.brakes[0].mr
        t_h = float(brake.field_torque(mr, mr.driver.i_max))
        assert t_h / t_lock >= 1.05  # the default target: lock margin 1.05
        assert t_h / t_lock < 1.05 * 1.02  # and not wildly above (turns = ceil(MMF / i_max))
        m = mr.magnetic
        assert m.housing_inner_radius + m.housing_thickness <= 0.16  # the envelope
        assert mr.driver.supply_voltage == 48.0
        assert d.brakes[1] == base.brakes[1]  # the other wheel is untouched
        assert d.vehicle == base.vehicle and d.resistances == base.resistances


def test_objective_moves_the_right_way(sized: dict[str, Path]) -> None:
    fast = load_design(sized["rise_time"]).brakes[0].mr
    light = load_design(sized["mass"]).brakes[0].mr
    assert rise_time_estimate(fast) <= rise_time_estimate(light)
    assert brake_mass(light).total <= brake_mass(fast).total


def test_torque_target_and_mass_limit(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "q.toml"
    s = run_size(capsys, "quarter_car", "-o", str(path), "--torque", "1200", "--max-mass", "40",
                 "--minimise", "mass")  # fmt: skip
    mr = load_design(path).brakes[0].mr
    assert float(brake.field_torque(mr, mr.driver.i_max)) >= 1200.0
    assert brake_mass(mr).total <= 40.0
    assert s["brake_mass"] == pytest.approx(brake_mass(mr).total, rel=1e-12)
    assert s["turns"] == mr.coil.turns and s["faces"] == mr.faces


def test_drag_limit(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "d.toml"
    s = run_size(capsys, "motorcycle", "-o", str(path), "--max-drag", "20", *ENVELOPE)
    d = load_design(path)
    mr, radius = d.brakes[0].mr, d.vehicle.wheels[0].radius
    omega = (100 / 3.6) / radius
    drag = math.pi * mr.faces * mr.viscosity * (mr.r_outer**4 - mr.r_inner**4) / (2 * mr.gap)
    assert drag * omega <= 20.0
    assert s["drag_torque_100kmh"] == pytest.approx(drag * omega, rel=1e-12)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--torque", "5000"], "--torque 5000"),
        (["--lock-margin", "8"], "--lock-margin 8"),
        (["--max-mass", "1"], "--max-mass 1"),
        (["--supply-voltage", "0.05"], "--supply-voltage 0.05"),
        (["--max-drag", "0.5"], "--max-drag 0.5"),
    ],
)
def test_infeasible_exits_2_and_writes_nothing(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, argv: list[str], needle: str
) -> None:
    rc = main(["size", "motorcycle", "-o", str(tmp_path / "x.toml"), *argv, *BUDGET])
    out, err = capsys.readouterr()
    assert rc == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mrabs size: error: "), err
    assert needle in lines[0] and ("raise" in lines[0] or "lower" in lines[0])
    assert list(tmp_path.iterdir()) == []


def test_existing_output_is_kept(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "x.toml"
    path.write_text("keep")
    assert main(["size", "motorcycle", "-o", str(path), *BUDGET]) == 2
    assert "overwrite" in capsys.readouterr().err
    assert path.read_text() == "keep"
