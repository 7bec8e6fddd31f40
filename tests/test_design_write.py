"""Tests for :mod:`mrabs_ctrl.design.write`: the writer is the loader's exact inverse."""

from __future__ import annotations

import dataclasses
import re
import tomllib
from pathlib import Path

import pytest

from mrabs_ctrl.design import Design, PowerLaw, design_to_dict, load_design, packaged_designs
from mrabs_ctrl.design.params import CoilOverride
from mrabs_ctrl.design.write import design_toml, save_design
from mrabs_ctrl.errors import DesignError

NAMES = ("motorcycle", "quarter_car")

_NUMBER = re.compile(r"^\s*(\w+)\s*=\s*([-+]?(\d|inf|nan)[\w.+-]*)\s*(#.*)?$")


def _round_trip(design: Design, folder: Path) -> Design:
    path = save_design(design, folder / "written.toml")
    return load_design(path)


def _same(a: Design, b: Design) -> None:
    """Equal in every field but ``source`` (dataclass equality all the way down)."""
    for f in dataclasses.fields(Design):
        if f.name != "source":
            assert getattr(a, f.name) == getattr(b, f.name), f.name


def test_shipped_designs_are_the_ones_tested() -> None:
    assert set(NAMES) <= set(packaged_designs())


@pytest.mark.parametrize("name", NAMES)
def test_shipped_designs_round_trip(name: str, tmp_path: Path) -> None:
    d = load_design(name)
    back = _round_trip(d, tmp_path)
    _same(back, d)
    assert dataclasses.replace(back, source=d.source) == d
    # the file's tables are exactly the loader's inverse dict
    assert tomllib.loads(design_toml(d)) == design_to_dict(d)


@pytest.mark.parametrize("name", NAMES)
def test_every_number_has_a_unit_comment(name: str) -> None:
    lines = design_toml(load_design(name)).splitlines()
    numeric = [m for line in lines if (m := _NUMBER.match(line))]
    n_fields = sum(
        isinstance(v, int | float) and not isinstance(v, bool)
        for v in _leaves(design_to_dict(load_design(name)))
    )
    assert len(numeric) == n_fields >= 20  # every numeric field, each on its own line
    for m in numeric:
        comment = m.group(4) or ""
        assert re.match(r"# \[[^\]]+\]", comment), f"{name}: {m.group(1)} has no [unit]"
        assert "[?]" not in comment, f"{name}: {m.group(1)} has no unit in params.py"


def _leaves(table: dict) -> list:
    out = []
    for v in table.values():
        out += _leaves(v) if isinstance(v, dict) else [v]
    return out


def test_comments_carry_the_metadata() -> None:
    text = design_toml(load_design("motorcycle"))
    assert re.search(r"^gap = 0\.001 +# \[m\] > 0, valid 1e-05 to 1$", text, re.M)
    assert re.search(r'^brake = "mr" +# one of "mr", "hydraulic"$', text, re.M)
    assert re.search(r'^law = "carlson" +# one of "power", "carlson"$', text, re.M)
    assert "[vehicle.geometry]" in text
    assert "geometry" not in design_toml(load_design("quarter_car"))  # None: left out


def test_mutated_design_round_trips(tmp_path: Path) -> None:
    d = load_design("motorcycle")
    front, rear = d.brakes
    mr = dataclasses.replace(
        front.mr,
        gap=0.0013,
        faces=10,
        # the other member of the yield-stress union
        yield_stress=PowerLaw(k=(0.1 + 0.2) * 1e3, beta=1 / 3 + 0.2, tau_max=5.0e4),
        # every sub-table of the magnetic circuit, coil and driver, and the optional override
        magnetic=dataclasses.replace(front.mr.magnetic, eddy="none", steel="1010_femm"),
        coil=dataclasses.replace(front.mr.coil, turns=120, temperature=80.0 + 1 / 3),
        driver=dataclasses.replace(front.mr.driver, kind="unipolar", supply_voltage=60.0),
        override=CoilOverride(inductance=0.25 + 1e-13, alpha=None),
    )
    rear_hyd = dataclasses.replace(rear.hydraulic, torque_gain=1.234567890123e-5)
    mutated = dataclasses.replace(
        d,
        name='bike "B" \\ é\t2',  # quotes, backslash, non-ASCII, control character
        brake="hydraulic",
        vehicle=dataclasses.replace(d.vehicle, mass=250.0 + 1e-12),
        resistances=dataclasses.replace(d.resistances, grade=-1 / 7),
        brakes=(
            dataclasses.replace(front, mr=mr),
            dataclasses.replace(rear, hydraulic=rear_hyd),
        ),
    )
    back = _round_trip(mutated, tmp_path)
    _same(back, mutated)
    assert back != load_design("motorcycle")
    assert isinstance(back.brakes[0].mr.yield_stress, PowerLaw)
    assert back.brakes[0].mr.override == CoilOverride(inductance=0.25 + 1e-13, alpha=None)


@pytest.mark.parametrize(
    "x", [0.1 + 0.2, 1 / 3, 2.0 / 3.0 * 1e-3, 0.05000000000000001, 1e-4 + 1e-19, 0.1234567890123456]
)
def test_floats_round_trip_exactly(x: float, tmp_path: Path) -> None:
    d = load_design("quarter_car")
    wb = d.brakes[0]
    mr = dataclasses.replace(wb.mr, viscosity=x)
    hyd = dataclasses.replace(wb.hydraulic, p_max=1e7 * (1.0 + x))
    mutated = dataclasses.replace(d, brakes=(dataclasses.replace(wb, mr=mr, hydraulic=hyd),))
    back = _round_trip(mutated, tmp_path)
    assert back.brakes[0].mr.viscosity == x  # bit-exact, not approx
    assert back.brakes[0].hydraulic.p_max == 1e7 * (1.0 + x)


def test_refuses_to_overwrite_without_the_flag(tmp_path: Path) -> None:
    path = tmp_path / "d.toml"
    path.write_text("keep me\n", encoding="utf-8")
    with pytest.raises(DesignError, match=r"d\.toml.*overwrite=True"):
        save_design(load_design("quarter_car"), path)
    assert path.read_text(encoding="utf-8") == "keep me\n"
    save_design(load_design("quarter_car"), path, overwrite=True)
    _same(load_design(path), load_design("quarter_car"))


def test_missing_folder_raises_and_writes_nothing(tmp_path: Path) -> None:
    target = tmp_path / "no_such_dir" / "d.toml"
    with pytest.raises(DesignError, match=r"no_such_dir.*does not exist"):
        save_design(load_design("motorcycle"), target)
    assert list(tmp_path.iterdir()) == []


def test_invalid_design_is_not_written(tmp_path: Path) -> None:
    d = load_design("quarter_car")
    wb = d.brakes[0]
    bad = dataclasses.replace(
        d, brakes=(dataclasses.replace(wb, mr=dataclasses.replace(wb.mr, gap=-0.001)),)
    )
    with pytest.raises(DesignError, match=r"brakes\.wheel\.mr\.gap"):
        save_design(bad, tmp_path / "bad.toml")
    assert list(tmp_path.iterdir()) == []
