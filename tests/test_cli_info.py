"""``mrabs info`` and ``mrabs torque-curve``: numbers equal library calls; bad input exits 2."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mrabs_ctrl import brake
from mrabs_ctrl.cli import main
from mrabs_ctrl.design import G, load_design
from mrabs_ctrl.magnetic.brake_model import brake_circuit
from mrabs_ctrl.tyre import ROADS
from mrabs_ctrl.vehicle import loads, rear_lift_deceleration, static_loads

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
DATA = Path(__file__).resolve().parents[1] / "src" / "mrabs_ctrl" / "data"


def run_json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict[str, Any]:
    rc = main([*argv, "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert err == ""
    return json.loads(out)


def run_bad(capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    """Run a command that must fail: exit 2, nothing on stdout, one line on stderr."""
    rc = main(list(argv))
    out, err = capsys.readouterr()
    assert rc == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert lines[0].startswith(f"mrabs {argv[0]}: error: ")
    return lines[0]


# ---------------------------------------------------------------------- info


def test_info_json_motorcycle(capsys: pytest.CaptureFixture[str]) -> None:
    design = load_design("motorcycle")
    s = run_json(capsys, "info", "motorcycle")
    mass = design.vehicle.mass
    assert s["mass"] == mass == 250.0
    assert s["rear_lift_deceleration"] == pytest.approx(rear_lift_deceleration(design), rel=1e-15)
    assert s["rear_lift_deceleration"] == pytest.approx(G * 0.70 / 0.60)
    assert set(s["surfaces"]) == set(ROADS)
    for name, road in ROADS.items():
        assert s["surfaces"][name]["peak_slip"] == road.peak_slip
        assert s["surfaces"][name]["peak_mu"] == road.peak_mu
    wheels = s["wheels"]
    assert list(wheels) == ["front", "rear"]
    static = [wheels[w]["static_load"] for w in wheels]
    np.testing.assert_allclose(static, static_loads(design), rtol=1e-15)
    assert sum(static) == pytest.approx(mass * G, rel=1e-12)
    mu_pk = ROADS["asphalt_dry"].peak_mu
    d_lock = min(G * mu_pk, rear_lift_deceleration(design))  # lift-limited: g a/h < g mu*
    assert s["lock_road"] == "asphalt_dry"
    assert s["lock_deceleration"] == pytest.approx(d_lock)
    lock_loads = {"front": loads(design, d_lock).front, "rear": loads(design, 0.0).rear}
    assert lock_loads["front"] == pytest.approx(mass * G)  # at g a/h the front carries all
    for w, wb, wh in zip(wheels, design.brakes, design.vehicle.wheels, strict=True):
        r = wheels[w]
        assert r["radius"] == wh.radius
        assert r["inertia"] == wh.inertia
        t_max = float(brake.field_torque(wb.mr, wb.mr.driver.i_max))
        assert r["max_brake_torque"] == pytest.approx(t_max, rel=1e-12)
        assert r["lock_load"] == pytest.approx(lock_loads[w], rel=1e-12)
        t_lock = wh.radius * mu_pk * lock_loads[w]
        assert r["lock_torque_at_peak"] == pytest.approx(t_lock, rel=1e-12)
        assert r["lock_margin"] == pytest.approx(t_max / t_lock, rel=1e-12)
    # the shipped numbers: 913 / 861 N m front, 470 / 445 N m rear (brakes sized for a
    # lock margin >= 1.05, docs/model.md#magnetic-circuit)
    assert wheels["front"]["max_brake_torque"] == pytest.approx(912.6, abs=0.1)
    assert wheels["front"]["lock_torque_at_peak"] == pytest.approx(860.5, abs=0.1)
    assert wheels["front"]["lock_margin"] >= 1.05  # the front brake can lock the wheel
    assert wheels["rear"]["lock_torque_at_peak"] == pytest.approx(444.6, abs=0.1)


def test_info_json_quarter_car(capsys: pytest.CaptureFixture[str]) -> None:
    design = load_design("quarter_car")
    s = run_json(capsys, "info", "quarter_car")
    assert s["rear_lift_deceleration"] is None  # inf -> null
    assert s["lock_deceleration"] is None
    (r,) = s["wheels"].values()
    assert r["static_load"] == pytest.approx(400.0 * G, rel=1e-15)
    mr = design.brakes[0].mr
    assert r["max_brake_torque"] == pytest.approx(float(brake.field_torque(mr, mr.driver.i_max)))
    assert r["lock_torque_at_peak"] == pytest.approx(0.31 * ROADS["asphalt_dry"].peak_mu * 400 * G)


def test_info_road_option_and_hydraulic(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    text = (DATA / "motorcycle.toml").read_text(encoding="utf-8")
    assert 'brake = "mr"' in text
    path = tmp_path / "hydraulic.toml"
    path.write_text(text.replace('brake = "mr"', 'brake = "hydraulic"', 1), encoding="utf-8")
    design = load_design(path)
    s = run_json(capsys, "info", str(path), "--road", "snow")
    assert s["brake"] == "hydraulic" and s["lock_road"] == "snow"
    snow = ROADS["snow"]
    assert s["lock_deceleration"] == pytest.approx(G * snow.peak_mu)  # below lift on snow
    for w, wb in zip(s["wheels"], design.brakes, strict=True):
        # the controllers' current command maps to pressure, capped at p_max
        t_h = float(brake.field_torque(wb.mr, wb.mr.driver.i_max))
        t_max = min(t_h, wb.hydraulic.torque_gain * wb.hydraulic.p_max)
        assert s["wheels"][w]["max_brake_torque"] == pytest.approx(t_max, rel=1e-12)
    front = load_design("motorcycle").vehicle.wheels[0]
    assert s["wheels"]["front"]["lock_torque_at_peak"] == pytest.approx(
        front.radius * snow.peak_mu * loads(design, G * snow.peak_mu).front
    )


def test_info_human_table(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["info"]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert "rear-lift deceleration   11.44 m/s^2 (1.167 g)" in out
    for unit in ("[m]", "[kg m^2]", "[N]", "[N m]", "[-]"):
        assert unit in out
    rows = {line.split()[0]: line.split() for line in out.splitlines() if line.strip()}
    assert rows["asphalt_dry"][1:4] == ["0.170", "1.170", "0.760"]
    assert rows["front"][-1] == "1.060"  # lock margin
    assert rows["rear"][-1] == "1.057"


# ---------------------------------------------------------------------- torque-curve


@pytest.mark.parametrize(("design", "wheel"), [("motorcycle", "rear"), ("quarter_car", "wheel")])
def test_torque_curve_json(capsys: pytest.CaptureFixture[str], design: str, wheel: str) -> None:
    d = load_design(design)
    mr = d.brakes[d.vehicle.wheel_index(wheel)].mr
    s = run_json(capsys, "torque-curve", design, "--wheel", wheel, "--omega", "80", "--points", "9")
    assert s["wheel"] == wheel and s["omega"] == 80.0
    ref = brake.torque_curve(mr, omega=80.0, n=9)
    np.testing.assert_allclose(s["current"], np.linspace(0.0, mr.driver.i_max, 9), rtol=1e-15)
    np.testing.assert_allclose(s["field_torque"], brake.field_torque(mr, ref.current), rtol=1e-15)
    np.testing.assert_allclose(s["viscous_torque"], brake.viscous_coefficient(mr) * 80.0)
    np.testing.assert_allclose(s["torque"], ref.torque, rtol=1e-15)


def test_torque_curve_defaults_and_table(capsys: pytest.CaptureFixture[str]) -> None:
    s = run_json(capsys, "torque-curve")
    # default: the front wheel at 100 km/h, so the off-state viscous drag shows
    omega = (100 / 3.6) / load_design("motorcycle").vehicle.wheels[0].radius
    assert s["wheel"] == "front" and s["omega"] == pytest.approx(omega) and len(s["current"]) == 61
    mr = load_design("motorcycle").brakes[0].mr
    assert s["viscous_torque"] == pytest.approx([brake.viscous_coefficient(mr) * omega] * 61)
    s0 = run_json(capsys, "torque-curve", "--omega", "0")
    assert s0["viscous_torque"] == [0.0] * 61
    assert main(["torque-curve", "--points", "3", "--omega", "100"]) == 0
    out, _ = capsys.readouterr()
    assert "[A]" in out and "[N m]" in out
    last = out.strip().splitlines()[-1].split()
    mr = load_design().brakes[0].mr
    assert float(last[0]) == mr.driver.i_max
    assert float(last[3]) == pytest.approx(
        float(brake.field_torque(mr, mr.driver.i_max)) + 100 * brake.viscous_coefficient(mr),
        abs=0.005,
    )


def test_torque_curve_plot(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    png = tmp_path / "curve.png"
    s = run_json(capsys, "torque-curve", "--plot", str(png), "--omega", "30")
    assert s["omega"] == 30.0
    data = png.read_bytes()
    assert len(data) > 5000 and data.startswith(PNG_MAGIC)
    assert [p.name for p in tmp_path.iterdir()] == ["curve.png"]  # no temporary left over


# ---------------------------------------------------------------------- bad input


@pytest.fixture
def bad_files(tmp_path: Path) -> dict[str, Path]:
    good = (DATA / "motorcycle.toml").read_text(encoding="utf-8")
    files = {
        "malformed": "[design]\nname = 'x\nbrake = \n",
        "nan": good.replace("mass = 250.0", "mass = nan", 1),
    }
    out = {}
    for name, text in files.items():
        out[name] = tmp_path / f"{name}.toml"
        out[name].write_text(text, encoding="utf-8")
    return out


@pytest.mark.parametrize("command", ["info", "torque-curve"])
def test_bad_designs_exit_2(
    capsys: pytest.CaptureFixture[str], bad_files: dict[str, Path], command: str
) -> None:
    msg = run_bad(capsys, command, "no_such_design")
    assert "no_such_design" in msg and "motorcycle" in msg
    msg = run_bad(capsys, command, "missing/dir/bike.toml")
    assert "missing/dir/bike.toml" in msg
    msg = run_bad(capsys, command, str(bad_files["malformed"]))
    assert "invalid TOML" in msg
    msg = run_bad(capsys, command, str(bad_files["nan"]))
    assert "vehicle.mass" in msg and "nan" in msg


def test_bad_info_options_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    msg = run_bad(capsys, "info", "--road", "asphalt_dyr")
    assert "did you mean 'asphalt_dry'" in msg


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--wheel", "middle"], "unknown wheel 'middle'"),
        (["quarter_car", "--wheel", "front"], "unknown wheel 'front'"),
        (["--omega", "-5"], "--omega -5.0"),
        (["--omega", "nan"], "--omega nan"),
        (["--omega", "inf"], "--omega inf"),
        (["--points", "1"], "--points 1"),
        (["--points", "1000000000"], "at most 100000"),
        (["--points", "2.5"], "invalid int value"),
        (["--omega", "1e300"], "from 0 to 10000 rad/s"),
    ],
)
def test_bad_torque_curve_options_exit_2_and_write_nothing(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, argv: list[str], needle: str
) -> None:
    png = tmp_path / "never.png"
    msg = run_bad(capsys, "torque-curve", *argv, "--plot", str(png))
    assert needle in msg
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("target", ["no_dir/out.png", "out.unknownformat"])
def test_bad_plot_path_exit_2(capsys: pytest.CaptureFixture[str], tmp_path: Path, target: str):
    msg = run_bad(capsys, "torque-curve", "--plot", str(tmp_path / target))
    assert "cannot" in msg
    assert list(tmp_path.iterdir()) == []


def test_console_script_exits_2_on_bad_design() -> None:
    exe = shutil.which("mrabs", path=str(Path(sys.executable).parent)) or shutil.which("mrabs")
    assert exe is not None, "the mrabs console script is not installed"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [exe, "info", "no_such_design.toml"],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("mrabs info: error: no_such_design.toml")


# ---------------------------------------------------------------------- info: MR brakes

DESIGNS = Path(__file__).resolve().parents[1] / "designs"
SHIPPED = sorted(p.stem for p in DESIGNS.glob("*.toml"))
BRAKE_KEYS = {
    "field_torque_max", "field_H_max", "field_B_max", "flux_linkage_max", "inductance",
    "inductance_incremental", "coil_resistance", "time_constant", "rise_time", "fall_time",
    "coil_power_max", "drag_torque_100kmh", "drag_power_100kmh", "brake_mass",
    "brake_mass_parts", "stop_temperature_rise", "faces", "gap", "r_inner", "r_outer", "turns",
    "i_max", "supply_voltage", "lock_margin", "lock_torque_at_peak", "override",
}  # fmt: skip
_INFO: dict[str, dict[str, Any]] = {}


def info_json(design: str) -> dict[str, Any]:
    """``mrabs info DESIGN --json``, run once per design."""
    if design not in _INFO:
        import contextlib
        import io

        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            assert main(["info", design, "--json"]) == 0
        _INFO[design] = json.loads(buf.getvalue())
    return _INFO[design]


def test_shipped_designs_are_the_packaged_ones() -> None:
    assert SHIPPED == ["motorcycle", "quarter_car"]
    for name in SHIPPED:
        assert (DESIGNS / f"{name}.toml").read_text() == (DATA / f"{name}.toml").read_text()


@pytest.mark.parametrize(
    ("design", "wheels"), [("motorcycle", ["front", "rear"]), ("quarter_car", ["wheel"])]
)
def test_mr_brake_keys_and_inputs(design: str, wheels: list[str]) -> None:
    s = info_json(design)
    d = load_design(design)
    assert list(s["mr_brakes"]) == wheels
    for w, name in enumerate(wheels):
        b = s["mr_brakes"][name]
        assert BRAKE_KEYS <= set(b), BRAKE_KEYS - set(b)
        assert set(b["brake_mass_parts"]) == {"discs", "steel", "fluid", "copper"}
        mr = d.brakes[w].mr
        inputs = (mr.faces, mr.gap, mr.r_inner, mr.r_outer, mr.coil.turns, mr.driver.i_max,
                  mr.driver.supply_voltage)  # fmt: skip
        keys = ("faces", "gap", "r_inner", "r_outer", "turns", "i_max", "supply_voltage")
        assert tuple(b[k] for k in keys) == inputs
        assert b["override"] == {"flag": False, "keys": [], "inductance": None, "alpha": None}


@pytest.mark.parametrize("design", ["motorcycle", "quarter_car"])
def test_mr_brake_numbers_against_independent_formulas(design: str) -> None:
    from mrabs_ctrl.magnetic.brake_model import brake_winding
    from mrabs_ctrl.magnetic.circuit import flux_path
    from mrabs_ctrl.magnetic.summary import STEEL_DENSITY

    s = info_json(design)
    d = load_design(design)
    mu_pk = ROADS["asphalt_dry"].peak_mu
    m = d.vehicle.mass
    v = 100 / 3.6
    for w, (name, b) in enumerate(s["mr_brakes"].items()):
        mr, wh = d.brakes[w].mr, d.vehicle.wheels[w]
        i_max = mr.driver.i_max
        # the packed table of the compiled core gives the same field torque
        assert b["field_torque_max"] == pytest.approx(float(brake.field_torque(mr, i_max)), 1e-9)
        assert b["field_torque_max"] == pytest.approx(s["wheels"][name]["max_brake_torque"])
        assert b["field_H_max"] <= mr.coil.turns * i_max / (mr.faces * mr.gap)  # series gaps
        assert 0.0 < b["field_B_max"] < 1.2  # MRF-132DG below its ~1.3 T saturation
        assert b["inductance"] == pytest.approx(b["flux_linkage_max"] / i_max, rel=1e-12)
        r_c = brake_winding(mr).resistance(mr.coil.temperature)
        assert b["coil_resistance"] == pytest.approx(r_c, rel=1e-12)
        assert b["time_constant"] == pytest.approx(b["inductance_incremental"] / r_c, rel=1e-12)
        assert b["coil_power_max"] == pytest.approx(r_c * i_max**2, rel=1e-12)
        assert b["coil_power_max"] <= mr.driver.supply_voltage * i_max  # the supply holds it
        omega = v / wh.radius
        drag = math.pi * mr.faces * mr.viscosity * (mr.r_outer**4 - mr.r_inner**4) / (2 * mr.gap)
        assert b["drag_torque_100kmh"] == pytest.approx(drag * omega, rel=1e-12)
        assert b["drag_power_100kmh"] == pytest.approx(b["drag_torque_100kmh"] * omega, 1e-12)
        parts = b["brake_mass_parts"]
        assert b["brake_mass"] == pytest.approx(sum(parts.values()), rel=1e-12)
        assert parts["copper"] == pytest.approx(brake_winding(mr).copper_mass, rel=1e-12)
        # the parts hold the whole flux path of the circuit (plus the plates inside r_m)
        steel_path = STEEL_DENSITY * flux_path(brake_circuit(mr)).steel_volume
        assert steel_path < parts["discs"] + parts["steel"] < 1.5 * steel_path
        # lock torque at the largest braking load, from the load-transfer formula
        if d.vehicle.geometry is None:
            fz, share = m * G, 1.0
        else:
            d_lock = min(G * mu_pk, rear_lift_deceleration(d))
            ld = {"front": loads(d, d_lock).front, "rear": loads(d, 0.0).rear}
            fz, share = ld[name], {"front": 1.0, "rear": 0.5}[name]  # lift-limited; a = b
        assert b["lock_torque_at_peak"] == pytest.approx(wh.radius * mu_pk * fz, rel=1e-12)
        assert b["lock_margin"] == pytest.approx(b["field_torque_max"] / (wh.radius * mu_pk * fz))
        assert b["lock_margin"] >= 1.05  # issue 9: every shipped brake locks its wheel
        assert b["stop_energy_share"] == pytest.approx(share, rel=1e-12)
        assert b["stop_temperature_rise"] * b["heat_capacity"] == pytest.approx(
            share * 0.5 * m * v**2, rel=1e-12
        )
    # the JSON is the library's
    from mrabs_ctrl.cli._common import to_jsonable
    from mrabs_ctrl.cli.info import mr_brake_info

    assert s["mr_brakes"] == to_jsonable(mr_brake_info(d))


def _step_times(mr: Any) -> tuple[float, float, float]:
    """Rise, fall and demagnetising fall of simulated full-supply steps of the python
    reference (magnetic.response), measured on the sampled field current.

    Rise (10-90 % from rest): ``step_response``, the closed current loop commanded to
    ``i_max`` with a loop gain so high that the amplifier stays at ``+V_s`` until the
    current is within 0.1 % of the command. Fall (``i_max`` to 10 %): the same loop
    commanded to 0, so the bridge applies ``-V_s`` until the coil current reaches 0 and then
    holds it there (the amplifier's current limits are ``[0, i_max]``) while the eddy
    currents decay. Demagnetising fall: ``-V_s`` held with the current allowed down to
    ``-i_max``, fixed-step RK4 of ``limited_rate``.
    """
    from mrabs_ctrl.magnetic.brake_model import brake_driver, coil_dynamics, coil_model
    from mrabs_ctrl.magnetic.response import Driver, limited_rate, step_response

    coil, drv0 = coil_dynamics(mr), brake_driver(mr)
    i_max, v_s = drv0.i_max, drv0.supply_voltage
    drv = Driver(v_s, drv0.bridge, i_max, loop_gain=2e3)
    up = step_response(coil, drv, i_max, t_end=1.5, n=3001)
    t10, t90 = np.interp([0.1 * i_max, 0.9 * i_max], up.field_current, up.t)
    psi_top = float(coil_model(mr).psi_of_i[-1])
    down = step_response(coil, drv, 0.0, t_end=2.0, psi0=psi_top, n=8001)
    k = int(np.argmax(down.field_current <= 0.1 * i_max))
    t_a, t_b = down.t[k - 1], down.t[k]
    i_a, i_b = down.field_current[k - 1], down.field_current[k]
    fall = t_a + (t_b - t_a) * (i_a - 0.1 * i_max) / (i_a - i_b)
    psi, dt, t = psi_top, 2e-4, 0.0
    f = lambda p: limited_rate(coil, -v_s, p, -i_max, i_max)[0]  # noqa: E731
    i_prev = float(coil.field_current(psi))
    while True:
        k1 = f(psi)
        k2 = f(psi + 0.5 * dt * k1)
        k3 = f(psi + 0.5 * dt * k2)
        k4 = f(psi + dt * k3)
        psi += dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6
        t += dt
        i_now = float(coil.field_current(psi))
        if i_now <= 0.1 * i_max:
            demag = t - dt * (0.1 * i_max - i_now) / (i_prev - i_now)
            break
        i_prev = i_now
    return float(t90 - t10), float(fall), float(demag)


@pytest.mark.parametrize(
    ("design", "w"), [("motorcycle", 0), ("motorcycle", 1), ("quarter_car", 0)]
)
def test_rise_and_fall_against_a_simulated_step(design: str, w: int) -> None:
    b = list(info_json(design)["mr_brakes"].values())[w]
    rise, fall, demag = _step_times(load_design(design).brakes[w].mr)
    assert b["rise_time"] == pytest.approx(rise, rel=0.05)
    assert b["fall_time"] == pytest.approx(fall, rel=0.05)
    assert b["fall_time_demagnetising"] == pytest.approx(demag, rel=0.05)
    # solid steel: the eddy secondary makes the release with the current held at 0 slower
    assert b["fall_time"] > b["fall_time_demagnetising"]


def test_override_is_flagged(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    text = (DATA / "quarter_car.toml").read_text(encoding="utf-8")
    pin = "[brakes.wheel.mr.override]\ninductance = 0.5\nalpha = 175.0\n\n"
    path = tmp_path / "pinned.toml"
    path.write_text(text.replace("[brakes.wheel.hydraulic]", pin + "[brakes.wheel.hydraulic]"))
    s = run_json(capsys, "info", str(path))
    (b,) = s["mr_brakes"].values()
    assert b["override"] == {"flag": True, "keys": ["inductance", "alpha"], "inductance": 0.5,
                             "alpha": 175.0}  # fmt: skip
    mr = load_design(path).brakes[0].mr
    assert b["inductance"] == pytest.approx(0.5) and b["inductance_incremental"] == 0.5
    assert b["field_H_max"] == pytest.approx(175.0 * mr.coil.turns * mr.driver.i_max)
    assert b["field_torque_max"] == pytest.approx(float(brake.field_torque(mr, mr.driver.i_max)))
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "OVERRIDE: [mr.override] pins inductance = 0.5, alpha = 175" in out


def test_mr_brake_human_table(capsys: pytest.CaptureFixture[str]) -> None:
    info_json("motorcycle")  # warm the cache
    assert main(["info", "motorcycle"]) == 0
    out = capsys.readouterr().out
    assert "MR brake, front wheel (bridge driver)" in out
    assert "MR brake, rear wheel (bridge driver)" in out
    assert "OVERRIDE" not in out
    for label, unit in (("rise time 10-90 % at V_s", "ms"), ("brake mass", "kg"),
                        ("drag power at 100 km/h", "W"), ("fluid H at i_max", "kA/m"),
                        ("one stop from 100 km/h", "K"), ("lock margin", "-")):  # fmt: skip
        assert any(line.strip().startswith(label) and line.endswith(unit)
                   for line in out.splitlines()), label  # fmt: skip
