"""`mrabs compare`: one row per cell agreeing with `mrabs simulate --json`, every figure a
whole PNG, a report.html that headless Chromium opens with nothing missing and nothing
fetched, no half report after SIGINT, bad input -> exit 2, one line.

One ``mrabs compare --quick`` run of the default command (module fixture ``quick``: every
controller, both brakes, the packaged motorcycle; its six PID designs and sixteen figures
are most of this file's time) serves the end-to-end tests, marked slow. The quick suite
keeps the same checks on the library's reduced run in tests/test_study.py (rows against
`mrabs simulate` for MR and hydraulic, straight, mu-jump and R78 cells, the figures of the
full set that the quick set lacks, the folder written atomically, determinism across jobs),
and here a real SIGINT in the middle of the command and the bad input.
"""

from __future__ import annotations

import base64
import contextlib
import dataclasses
import io
import json
import signal
import struct
import threading
import zlib
from pathlib import Path
from typing import Any

import pytest

from _browser import browser, load_page
from _html_refs import references
from mrabs_ctrl import load_design, make_controller, simulate
from mrabs_ctrl.cli import compare as compare_cli
from mrabs_ctrl.cli import main
from mrabs_ctrl.cli._common import to_jsonable
from mrabs_ctrl.study import BRAKES, STUDY_CONTROLLERS, VARIANTS, study_scenarios
from mrabs_ctrl.study.report import MARKER
from mrabs_ctrl.study.scenarios import StudyScenario

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGED = SRC / "mrabs_ctrl" / "data" / "motorcycle.toml"
CONTROLLERS = ("pid", "smc", "fuzzy", "bang_bang", "rule_based", "none")
FIGURES = (
    [f"controllers_{v}" for v in ("slip", "torque", "distance", "speed")]
    + [f"brakes_{v}" for v in ("slip", "torque", "distance", "speed")]
    + ["torque_current", "efficiency_heatmap", "variants_fixed", "variants_oracle"]
    + [f"bode_{c}_{b}" for c in ("pid", "smc", "fuzzy") for b in ("mr", "hydraulic")]
)
"""The figures of the quick set (no actuator sweep: tests/test_study.py renders that one)."""
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


# --------------------------------------------------------------------------- helpers


def png_size(data: bytes) -> tuple[int, int]:
    """Width and height [px] of a whole, uncorrupted PNG (ISO/IEC 15948): the signature,
    every chunk's CRC-32, IHDR first and IEND last, and the image data inflating to one
    filter byte and one row of pixels per line."""
    assert data[:8] == PNG_SIGNATURE, "no PNG signature"
    pos, kinds, idat, ihdr = 8, [], [], b""
    while pos < len(data):
        assert pos + 12 <= len(data), "PNG cut short"
        (n,) = struct.unpack(">I", data[pos : pos + 4])
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + n]
        crc = data[pos + 8 + n : pos + 12 + n]
        assert len(body) == n and crc == struct.pack(">I", zlib.crc32(kind + body)), kind
        kinds.append(kind)
        idat += [body] if kind == b"IDAT" else []
        ihdr = body if kind == b"IHDR" else ihdr
        pos += 12 + n
    assert kinds[0] == b"IHDR" and kinds[-1] == b"IEND" and idat, kinds
    width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", ihdr)
    channels = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[colour]
    assert interlace == 0, "interlaced PNG: the size check below assumes one pass"
    row = (width * channels * depth + 7) // 8
    assert len(zlib.decompress(b"".join(idat))) == height * (1 + row), "image data size"
    return width, height


def simulate_cell(capsys: Any, row: dict, scen: StudyScenario) -> dict:
    """`mrabs simulate motorcycle --json` of one study cell: the row's controller by name on
    the row's brake, its variant's sensing (and slip reference, when the variant sets one),
    the scenario's road, speed, road changes and extra options (``--name-with-dashes
    value``). `mrabs simulate` designs the controller on ``--road``, so it expresses only
    the cells whose variant designs on the road the stop starts on."""
    variant = VARIANTS[row["variant"]]
    assert variant.road_for(load_design("motorcycle"), scen) == scen.road, "not expressible"
    opts = scen.options(variant, load_design("motorcycle"))
    args = ["--controller", row["controller"], "--brake", row["brake"]]
    args += ["--road", opts.pop("road"), "--speed", repr(opts.pop("speed"))]
    for point, road in opts.pop("road_changes", ()):
        args += ["--mu-jump", f"{road}@{point!r}"]
    if "change_by" in opts:
        args += ["--jump-by", opts.pop("change_by")]
    for key, val in opts.items():
        args += [f"--{key.replace('_', '-')}", str(val)]
    capsys.readouterr()
    assert main(["simulate", "motorcycle", "--json", *args]) == 0
    return json.loads(capsys.readouterr().out)


def expected_cell(capsys: Any, row: dict, scen: StudyScenario) -> dict:
    """What a study row must equal: `mrabs simulate --json` where the command can express the
    cell (:func:`simulate_cell`), else the library call (:func:`library_cell`)."""
    variant = VARIANTS[row["variant"]]
    if variant.road_for(load_design("motorcycle"), scen) == scen.road:
        return simulate_cell(capsys, row, scen)
    return library_cell(row, scen)


def library_cell(row: dict, scen: StudyScenario) -> dict:
    """The library call a study row stands for, as `mrabs simulate --json` prints it:
    ``simulate(d, make_controller(name, d, road=R_design), brake=b, **scen.options(variant))``
    with ``d`` the packaged motorcycle with the row's brake and ``R_design`` the road the
    row's variant designs on (the default road in ``realistic``, the first road in
    ``oracle``)."""
    design = load_design("motorcycle")
    variant = VARIANTS[row["variant"]]
    d = dataclasses.replace(design, brake=row["brake"])
    ctrl = make_controller(row["controller"], d, road=variant.road_for(design, scen))
    res = simulate(d, ctrl, brake=row["brake"], **scen.options(variant, design))
    out = {
        **res.metrics,
        "controller": res.controller,
        "road": res.scenario.roads[0].name,
        "speed": scen.speed,
        "brake": res.scenario.brake,
    }
    return json.loads(json.dumps(to_jsonable(out), allow_nan=False))


def assert_row_agrees(row: dict, sim: dict) -> None:
    """Every number `mrabs simulate --json` prints is the row's (JSON on both sides: NaN is
    null); the row adds only its labels, and its locked wheels are those of the per-wheel
    metrics."""
    for key, val in sim.items():
        if key in ("per_wheel", "design"):
            continue
        assert row[key] == val, key
    extra = {k for k in row if not k.startswith("check_")} - set(sim)
    assert extra <= {"variant", "scenario", "road_after", "note", "locked_wheels"}, extra
    locked = [w for w, pw in sim["per_wheel"].items() if pw["lock_time"] > 0]
    assert row["locked_wheels"].split() == locked


def _children() -> set[str]:
    """Process ids of this process's children (every thread's)."""
    out: set[str] = set()
    for task in Path("/proc/self/task").iterdir():
        with contextlib.suppress(FileNotFoundError):  # a thread that has just ended
            out.update((task / "children").read_text().split())
    return out


# --------------------------------------------------------------------------- end to end


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """``mrabs compare --quick --json`` into a fresh folder: (folder, printed JSON)."""
    out = tmp_path_factory.mktemp("compare") / "rep"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["compare", "--quick", "--out", str(out), "--json"])
    assert code == 0
    return out, json.loads(buf.getvalue())


@pytest.mark.slow
def test_a_row_for_every_cell(quick):
    out, data = quick
    assert json.loads((out / "results.json").read_text()) == data
    assert STUDY_CONTROLLERS == CONTROLLERS and data["controllers"] == list(CONTROLLERS)
    scens = study_scenarios(load_design("motorcycle"), quick=True)
    assert [s["name"] for s in data["scenarios"]] == [s.name for s in scens]
    names = [v["name"] for v in data["variants"]]
    assert names == list(VARIANTS) == ["realistic", "fixed", "oracle"]
    cells = [(r["variant"], r["controller"], r["brake"], r["scenario"]) for r in data["rows"]]
    assert cells == [
        (v, c, b, s.name) for v in VARIANTS for c in CONTROLLERS for b in BRAKES for s in scens
    ]
    assert all(r["status"] == "stopped" for r in data["rows"])
    head = (out / "results.csv").read_text().splitlines()[0].split(",")
    assert head[:8] == [
        "variant",
        "controller",
        "brake",
        "scenario",
        "road",
        "road_after",
        "speed",
        "status",
    ]
    assert "per_wheel" not in head and "check_mu_jump" in head
    assert (out / MARKER).is_file()


@pytest.mark.slow
@pytest.mark.parametrize(
    "cell",
    [
        ("oracle", "fuzzy", "mr", "straight_100_asphalt_wet"),
        ("oracle", "smc", "hydraulic", "straight_100_snow"),
        ("oracle", "rule_based", "hydraulic", "straight_100_asphalt_dry"),
        ("oracle", "none", "mr", "straight_100_snow"),
        ("realistic", "fuzzy", "hydraulic", "straight_100_asphalt_dry"),  # the CLI's cell
        ("realistic", "rule_based", "mr", "straight_100_asphalt_wet"),  # the library's
        ("realistic", "smc", "mr", "straight_100_snow"),
    ],
)
def test_rows_agree_with_mrabs_simulate(quick, cell, capsys):
    """The command's own rows agree with `mrabs simulate --json [--sensing realistic]` where
    it expresses the cell, else with the library call designed on the default road (the
    reduced runs of tests/test_study.py add a mu-jump and an R78 transition). The PID cells
    are left out: it would repeat a ~2 s design; the PID record reaches its row the way the
    SMC's and the fuzzy's do."""
    rows = {(r["variant"], r["controller"], r["brake"], r["scenario"]): r for r in quick[1]["rows"]}
    scen = {s.name: s for s in study_scenarios(load_design("motorcycle"), quick=True)}
    assert_row_agrees(rows[cell], expected_cell(capsys, rows[cell], scen[cell[3]]))


@pytest.mark.slow
def test_every_figure_exists_and_is_a_png(quick):
    folder = quick[0] / "figures"
    assert sorted(p.name for p in folder.iterdir()) == sorted(f"{s}.png" for s in FIGURES)
    for stem in FIGURES:
        data = (folder / f"{stem}.png").read_bytes()
        width, height = png_size(data)
        assert width > 200 and height > 150 and len(data) > 5000, stem


@pytest.mark.slow
def test_report_html_is_self_contained(quick):
    page = (quick[0] / "report.html").read_text(encoding="utf-8")
    refs = references(page)
    bad = [r for r in refs if not (r.startswith("data:") or r.startswith("#"))]
    assert not bad
    embedded = sorted(base64.b64decode(r.split(",", 1)[1]) for r in refs if r.startswith("data:"))
    files = sorted((quick[0] / "figures" / f"{s}.png").read_bytes() for s in FIGURES)
    assert embedded == files, "the page embeds every figure file, as it is"
    for section in (
        "Design summary",
        "Findings",
        "Variants",
        "realistic against oracle",
        "Results",
        "Figures",
    ):
        assert f">{section}</h2>" in page


@pytest.mark.slow
@pytest.mark.skipif(browser() is None, reason="no chromium, chromium-browser or google-chrome")
def test_report_html_renders_in_a_browser(quick, tmp_path):
    """Headless Chromium opens the page under a policy that refuses every resource but
    ``data:`` images: every figure decodes, nothing fails, nothing is fetched, and the
    probe's control (an image it must see fail) shows that it sees failures."""
    v = load_page(browser(), quick[0] / "report.html", tmp_path)
    assert v["control_caught"], "the probe did not see its control image fail"
    assert v["images"] == v["decoded"] == len(FIGURES), v["broken"]
    assert v["failed"] == [] and v["blocked"] == [] and v["fetched"] == []


# --------------------------------------------------------------------------- interruption


@pytest.mark.skipif(
    not Path("/proc/thread-self/children").is_file(), reason="needs /proc to see the workers"
)
def test_sigint_midway_leaves_nothing(tmp_path, monkeypatch, capsys):
    """A real SIGINT to the command's main thread once the first stop is done (the design
    workers running): exit 130 with one line, no report folder, no temporary folder, and
    the design workers gone."""
    main_thread = threading.main_thread().ident
    sent = threading.Event()

    def update(self):  # the progress bar's tick, on a stop's thread
        if not sent.is_set():
            sent.set()
            signal.pthread_kill(main_thread, signal.SIGINT)

    monkeypatch.setattr(compare_cli._Progress, "update", update)
    before = _children()
    out = tmp_path / "rep"
    code = main(["compare", "--quick", "--out", str(out)])
    err = capsys.readouterr().err
    assert sent.is_set() and code == 130, err
    assert err.strip().splitlines() == ["mrabs compare: interrupted; no report written"]
    assert not out.exists()
    assert list(tmp_path.iterdir()) == [], "no temporary folder is left"
    assert _children() == before, "the design workers are stopped"


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "args, says",
    [
        (["no_such_design"], "no_such_design"),
        (["{tmp}/bad.toml"], "design.brake"),
        (["--jobs", "0"], "--jobs"),
        (["--jobs", "two"], "--jobs"),
        (["--variants", "realistic,psychic"], "psychic"),
        (["--variants", "oracle,oracle"], "--variants"),
        (["--variants", ","], "--variants"),
        (["--out", "{tmp}/file.txt/rep"], "does not exist"),
        (["--out", "{tmp}/mine"], "not an mrabs report"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, says, tmp_path, capsys):
    (tmp_path / "file.txt").write_text("x")
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep")
    text = PACKAGED.read_text(encoding="utf-8")
    assert 'brake = "mr"' in text
    (tmp_path / "bad.toml").write_text(text.replace('brake = "mr"', 'brake = "carbon"', 1))
    argv = ["compare", *(a.format(tmp=tmp_path) for a in args)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mrabs") and says in err[0]
    assert (tmp_path / "mine" / "notes.txt").read_text() == "keep"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml", "file.txt", "mine"]
