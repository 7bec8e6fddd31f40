"""Property-based fuzzing: no input makes the toolbox raise anything but its own errors.

Design files (both shipped designs, mutated: keys deleted, renamed or added, wrong types,
NaN / inf, zero, negative, huge and tiny numbers, choices swapped) either load or raise a
:class:`~mrabs_ctrl.errors.MrabsError`; the ones that load run ``simulate`` with the ``pid``,
``smc`` and ``fuzzy`` controllers and raise nothing else either. Command lines of
``mrabs simulate``, ``linearize``, ``torque-curve`` and ``info`` with hostile numbers and
names exit 0 or 2, never with an exception, and an exit 2 prints exactly one line.

Hypothesis runs derandomised (the same examples on every run) with no deadline.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import io
import math
import re
import tomllib
from collections.abc import Callable
from importlib import resources
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import DESIGNED_CONTROLLERS
from mrabs_ctrl import simulate
from mrabs_ctrl.cli import main
from mrabs_ctrl.design import design_from_dict, design_to_dict
from mrabs_ctrl.design import params as P
from mrabs_ctrl.errors import MrabsError
from mrabs_ctrl.tyre import ROADS

NAMES = ("motorcycle", "quarter_car")
BASES: dict[str, dict[str, Any]] = {
    n: tomllib.loads((resources.files("mrabs_ctrl") / "data" / f"{n}.toml").read_text("utf-8"))
    for n in NAMES
}

LOADER_MUTANTS = 2600
"""Mutants per shipped design for the loader in the full suite (both designs: 5200)."""
LOADER_MUTANTS_QUICK = 200
"""The same, in the quick suite (``-m "not slow"``)."""
SIM_MUTANTS_QUICK = 1
"""Range-respecting mutants per design simulated with pid, smc and fuzzy in the quick suite."""
SIM_MUTANTS_SLOW = 8
"""The same, in the slow suite (each loadable mutant designs pid, smc and fuzzy, whose
crossover searches on the derived coil take a few seconds: 8 keeps the file near a minute)."""
CLI_RUNS = 150
"""Command lines per sub-command in the full suite."""
CLI_RUNS_QUICK = 30
"""The same, in the quick suite."""


def _settings(n: int) -> Callable[[Any], Any]:
    return settings(
        max_examples=n,
        derandomize=True,
        deadline=None,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


# --------------------------------------------------------------------------- mutants

NASTY: tuple[Any, ...] = (
    math.nan, math.inf, -math.inf, 0, 0.0, -0.0, -1, -1.0, -1e-9, 1e-300, 1e-12, 1e-6,
    1e6, 1e12, 1e30, 1e300, -1e300, 2**70, True, False, "x", "", "1.0", [], [1.0], {},
    {"a": 1.0},
)  # fmt: skip
"""Values that are not numbers, not finite, zero, negative, tiny or huge."""

VALID_CHOICES: dict[str, tuple[str, ...]] = {
    "brake": ("mr", "hydraulic"),
    "drive": ("current", "voltage"),
    "default_road": tuple(ROADS),
}
CHOICES: dict[str, tuple[str, ...]] = {
    "brake": ("mr", "hydraulic", "MR", "drum"),
    "drive": ("current", "voltage", "pwm"),
    "kind": ("motorcycle", "quarter_car", "car"),
    "law": ("carlson", "power", "bingham"),
    "default_road": (*ROADS, "moon_dust"),
    "name": ("x", ""),
}


def _fields_meta() -> dict[str, dict[str, Any]]:
    """Design-file key -> its field metadata (the keys are unique across the tables)."""
    out: dict[str, dict[str, Any]] = {}
    for cls in (P.Wheel, P.Geometry, P.Vehicle, P.Resistances, P.PowerLaw, P.CarlsonLaw,
                P.Coil, P.MRBrake, P.HydraulicBrake):  # fmt: skip
        for f in dataclasses.fields(cls):
            out[f.name] = dict(f.metadata)
    return out


META = _fields_meta()


def _tables(d: dict[str, Any], path: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    out = [path]
    for k, v in d.items():
        if isinstance(v, dict):
            out += _tables(v, (*path, k))
    return out


def _leaves(d: dict[str, Any], path: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    out = []
    for k, v in d.items():
        out.append((*path, k))
        if isinstance(v, dict):
            out += _leaves(v, (*path, k))
    return out


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _at(d: dict[str, Any], path: tuple[str, ...]) -> dict[str, Any]:
    for k in path:
        d = d[k]
    return d


def _edges(key: str, value: Any, inside: bool = False) -> list[Any]:
    """Boundary values of a numeric field: its bounds and its validity range, and (unless
    ``inside``) just beyond them."""
    meta = META.get(key, {})
    out: list[Any] = []
    for b in ("gt", "ge", "lt", "le"):
        if b in meta:
            near = [meta[b] * (1 + 1e-12) + 1e-300, meta[b] * (1 - 1e-12) - 1e-300]
            out += near if inside else [meta[b], *near]
    if "valid" in meta:
        lo, hi = meta["valid"]
        out += [lo, hi] if inside else [lo, hi, lo * 0.999, hi * 1.001]
    if inside:
        lo = max([meta.get("valid", (-math.inf,))[0], meta.get("gt", -math.inf),
                  meta.get("ge", -math.inf)])  # fmt: skip
        hi = min([meta.get("valid", (0, math.inf))[1], meta.get("lt", math.inf),
                  meta.get("le", math.inf)])  # fmt: skip
        out = [x for x in out if lo <= x <= hi and x != meta.get("gt") and x != meta.get("lt")]
    if isinstance(value, int) and not isinstance(value, bool):
        out = [round(x) for x in out if math.isfinite(x)]
    return out


@st.composite
def design_mutant(draw: st.DrawFn, name: str) -> dict[str, Any]:
    """Anything: 1-3 edits of any kind to a shipped design."""
    data = copy.deepcopy(BASES[name])
    for _ in range(draw(st.integers(1, 3))):
        leaves = _leaves(data)
        op = draw(st.sampled_from(("delete", "extra", "nasty", "float", "scale", "edge", "choice")))
        if op == "extra":
            table = _at(data, draw(st.sampled_from(_tables(data))))
            table[draw(st.sampled_from(("extra", "mass", "Radius", "law", "wheel")))] = 1.0
            continue
        if not leaves:
            break
        path = draw(st.sampled_from(leaves))
        parent, key = _at(data, path[:-1]), path[-1]
        value = parent[key]
        if op == "delete":
            del parent[key]
        elif op == "nasty":
            # a copy: a later edit of the same mutant may write into a nasty {} or [], which
            # must not change NASTY for the next test case (hypothesis replays the draws)
            parent[key] = copy.deepcopy(draw(st.sampled_from(NASTY)))
        elif op == "float":
            parent[key] = draw(st.floats(allow_nan=True, allow_infinity=True))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            if op == "scale":
                parent[key] = type(value)(value * 10.0 ** draw(st.integers(-15, 15)))
            elif _edges(key, value):
                parent[key] = draw(st.sampled_from(_edges(key, value)))
        elif isinstance(value, str) and key in CHOICES:
            parent[key] = draw(st.sampled_from(CHOICES[key]))
    return data


@st.composite
def loadable_mutant(draw: st.DrawFn, name: str) -> dict[str, Any]:
    """Mostly loadable: 1-4 numbers moved within (or to the edges of) their validity range,
    or a choice swapped (brake, drive, yield law, road)."""
    data = copy.deepcopy(BASES[name])

    def numeric() -> list[tuple[str, ...]]:
        return [p for p in _leaves(data) if _is_number(_at(data, p[:-1])[p[-1]])]

    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(("edge", "edge", "log", "log", "choice", "power")))
        if op == "choice":
            path = draw(st.sampled_from([p for p in _leaves(data) if p[-1] in VALID_CHOICES]))
            _at(data, path[:-1])[path[-1]] = draw(st.sampled_from(VALID_CHOICES[path[-1]]))
            continue
        if op == "power":
            wheel = draw(st.sampled_from(sorted(data["brakes"])))
            data["brakes"][wheel]["mr"]["yield_stress"] = {
                "law": "power",
                "k": draw(st.sampled_from((1e-6, 1e-3, 0.2, 1.1, 100.0, 1e6))),
                "beta": draw(st.sampled_from((0.5, 0.875, 1.0, 2.0, 3.0))),
                "tau_max": draw(st.sampled_from((100.0, 4e4, 1e5, 1e6))),
            }
            continue
        path = draw(st.sampled_from(numeric()))
        parent, key = _at(data, path[:-1]), path[-1]
        value = parent[key]
        if op == "edge" and _edges(key, value, inside=True):
            parent[key] = draw(st.sampled_from(_edges(key, value, inside=True)))
        else:
            new = value * 10.0 ** draw(st.floats(-2.0, 2.0))
            parent[key] = max(1, round(new)) if isinstance(value, int) else new
    return data


def _load(data: dict[str, Any]) -> P.Design | None:
    """The design, or ``None`` when the loader refuses it with a DesignError."""
    try:
        return design_from_dict(data, "fuzz")
    except MrabsError as exc:
        assert str(exc).startswith("fuzz:") and "\n" not in str(exc)
        return None


# --------------------------------------------------------------------------- design files


def _loader_mutants(name: str, n: int) -> None:
    """``n`` mutants: the loader returns a design (that round-trips) or a DesignError."""
    seen = {"all": 0, "loaded": 0}

    @_settings(n)
    @given(design_mutant(name))
    def check(data: dict[str, Any]) -> None:
        seen["all"] += 1
        design = _load(data)
        if design is not None:
            seen["loaded"] += 1
            assert design_from_dict(design_to_dict(design), "fuzz") == design

    check()
    assert seen["all"] >= n * 0.95
    assert 0 < seen["loaded"] < seen["all"]


@pytest.mark.parametrize("name", NAMES)
def test_design_file_mutants_load_or_raise_design_errors_quick(name: str) -> None:
    """400 mutants (200 per design) in the quick suite."""
    _loader_mutants(name, LOADER_MUTANTS_QUICK)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_design_file_mutants_load_or_raise_design_errors(name: str) -> None:
    """5,200 mutants (2,600 per design): the full suite."""
    _loader_mutants(name, LOADER_MUTANTS)


def _simulate_mutants(name: str, n: int) -> dict[str, int]:
    seen = {"all": 0, "loaded": 0, "ran": 0}

    @_settings(n)
    @given(loadable_mutant(name))
    def check(data: dict[str, Any]) -> None:
        seen["all"] += 1
        design = _load(data)
        if design is None:
            return
        seen["loaded"] += 1
        for controller in DESIGNED_CONTROLLERS:
            try:
                simulate(design, controller)
                seen["ran"] += 1
            except MrabsError as exc:
                assert "\n" not in str(exc)

    check()
    return seen


# quick: the quarter car only (the motorcycle's mutant stops take ~2.4 s; both designs run
# 8 mutants each in the full suite)
@pytest.mark.parametrize(
    "name", [pytest.param(n, marks=[pytest.mark.slow] if n == "motorcycle" else []) for n in NAMES]
)
def test_loadable_mutants_simulate_or_raise_package_errors_quick(name: str) -> None:
    """A few loadable mutants through pid, smc and fuzzy: only the package's errors."""
    seen = _simulate_mutants(name, SIM_MUTANTS_QUICK)
    assert seen["loaded"] >= 1


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_loadable_mutants_simulate_or_raise_package_errors(name: str) -> None:
    """More loadable mutants (at the edges of every validity range) through the three."""
    seen = _simulate_mutants(name, SIM_MUTANTS_SLOW)
    assert seen["loaded"] >= SIM_MUTANTS_SLOW // 3


# (design, dotted key, value): mutants that loaded before and then crashed simulate(...)
CRASHED_BEFORE: list[tuple[str, str, Any]] = [
    ("quarter_car", "brakes.wheel.mr.coil.resistance", 1e-300),  # ZeroDivisionError, pid_design
    ("quarter_car", "brakes.wheel.mr.coil.inductance", 1e-300),  # LinAlgError (NaN), smc
    ("motorcycle", "brakes.front.mr.coil.inductance", 1e-300),  # ZeroDivisionError, pid_design
    ("motorcycle", "brakes.rear.mr.coil.alpha", 1e300),  # RuntimeError "not an equilibrium"
    ("motorcycle", "brakes.rear.mr.coil.alpha", 1e12),  # RuntimeError "not an equilibrium"
    ("motorcycle", "brakes.front.mr.coil.turns", 10**12),  # RuntimeError "not an equilibrium"
    ("motorcycle", "brakes.front.mr.coil.turns", 2**70),  # RuntimeError "not an equilibrium"
    ("motorcycle", "wheels.front.inertia", 1e-300),  # RuntimeError "not an equilibrium"
]


@pytest.mark.parametrize(("name", "key", "value"), CRASHED_BEFORE)
def test_mutants_that_crashed_simulate_are_refused_by_the_loader(
    name: str, key: str, value: Any
) -> None:
    data = copy.deepcopy(BASES[name])
    *parents, last = key.split(".")
    _at(data, tuple(parents))[last] = value
    with pytest.raises(MrabsError, match=rf"^fuzz: {re.escape(key.rsplit('.', 1)[0])}"):
        design_from_dict(data, "fuzz")


# --------------------------------------------------------------------------- command line

NUMBERS: tuple[str, ...] = (
    "nan", "inf", "-inf", "-1", "0", "-0.0", "1e-300", "1e-9", "1e-7", "1e-5", "1e-4",
    "0.001", "0.05", "0.1", "0.5", "1", "2", "5", "20", "27.8", "99.9", "100", "101", "1e6",
    "1e300", "2e308", "x", "", "1,5",
)  # fmt: skip
"""Option values: not numbers, not finite, negative, zero, tiny, plausible, huge."""
WORDS: tuple[str, ...] = ("foo", "", "asphalt_dyr", "front", "rear", "wheel", "middle")


def _value(kind: str) -> st.SearchStrategy[str]:
    plausible = {
        "road": st.sampled_from((*ROADS, *WORDS)),
        "wheel": st.sampled_from(WORDS),
        "controller": st.sampled_from(
            ("none", "constant", "bang_bang", "rule_based", "smc", "fuzzy", "pdi", "x.toml")
        ),
        "brake": st.sampled_from(("mr", "hydraulic", "drum")),
        "jump_by": st.sampled_from(("position", "time", "speed", "distance")),
        "mu_jump": st.builds(
            lambda r, at: f"{r}@{at}", st.sampled_from((*ROADS, "foo")), st.sampled_from(NUMBERS)
        )
        | st.sampled_from(("snow", "@3", "ice@", "snow@x@2")),
    }
    return plausible.get(kind, st.sampled_from(NUMBERS))


COMMANDS: dict[str, dict[str, str]] = {
    "simulate": {
        "--controller": "controller", "--road": "road", "--speed": "n", "--mu-jump": "mu_jump",
        "--jump-by": "jump_by", "--brake": "brake", "--slip-ref": "n", "--sample-time": "n",
        "--plant-step": "n", "--encoder-teeth": "n", "--noise": "n", "--seed": "n",
    },
    "linearize": {
        "--wheel": "wheel", "--speed": "n", "--slip": "n", "--road": "road", "--delay": "n",
        "--delay-order": "n",
    },
    "torque-curve": {"--wheel": "wheel", "--omega": "n", "--points": "n"},
    "info": {"--road": "road"},
}  # fmt: skip


@st.composite
def command_line(draw: st.DrawFn, command: str) -> list[str]:
    argv = [command, draw(st.sampled_from((*NAMES, *NAMES, *NAMES, "no_such_design")))]
    options = COMMANDS[command]
    for opt in draw(st.lists(st.sampled_from(sorted(options)), max_size=4, unique=True)):
        argv += [opt, draw(_value(options[opt]))]
    if command == "linearize":  # required options: mostly given, so the model is reached
        for opt, default in (("--speed", "20"), ("--slip", "0.1")):
            if opt not in argv and draw(st.integers(0, 4)):
                argv += [opt, default]
    if draw(st.booleans()):
        argv.append("--json")
    return argv


def _hostile_command_lines(command: str, n: int) -> None:
    codes = {0: 0, 2: 0}

    @_settings(n)
    @given(command_line(command))
    def check(argv: list[str]) -> None:
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv)
        assert code in (0, 2), (argv, code)
        codes[code] += 1
        if code == 2:
            lines = err.getvalue().strip().splitlines()
            assert len(lines) == 1, (argv, lines)
            assert lines[0].startswith("mrabs ") and ": error: " in lines[0]

    check()
    assert codes[0] > 0 and codes[2] > 0


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_hostile_command_lines_exit_0_or_2_with_one_line_quick(command: str) -> None:
    """``main(argv)`` returns 0 or 2 and never raises; exit 2 prints exactly one line."""
    _hostile_command_lines(command, CLI_RUNS_QUICK)


@pytest.mark.slow
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_hostile_command_lines_exit_0_or_2_with_one_line(command: str) -> None:
    """The same with 150 command lines per sub-command."""
    _hostile_command_lines(command, CLI_RUNS)
