"""Benchmark ``mrabs compare``: the whole study, and what a user would run instead.

Prints, measured in this run (motorcycle, the packaged design):

- ``default_s`` / ``quick_s``: wall time of ``mrabs compare [--quick] --out DIR`` (both
  variants, realistic and oracle) in a fresh process with a warm JIT cache (import, designs,
  stops, figures, report) [s];
- ``default_oracle_s``: the same with ``--variants oracle`` (the study without the realistic
  variant, as it was before the variants) [s]; ``ratio_variants`` = ``default_s`` / that;
- ``default_cold_s`` / ``quick_cold_s``: the same with an empty JIT cache
  (``NUMBA_CACHE_DIR``: every kernel compiled) [s] (``--no-cold`` skips them);
- ``phases``: in-process wall times of one default run: ``import`` [s], ``designs`` (the
  last design record in hand), ``stops`` (the last stop done), ``sweep``, ``figures``,
  ``write`` [s], the number of stops and designs, and the mean time of one design per kind
  on the figure road and of one stop, each measured alone on one core;
- ``simulate_cli_loop_s``: the same stops as a loop of ``mrabs simulate --json``
  subprocesses (one per stop, each designing its controller as the command does),
  **measured on 6 stops** (every controller on the figure stop, MR brake) **and
  extrapolated** to the default set's 792 stops (396 per variant); ``ratio_cli_loop`` =
  that / ``default_s``;
- ``simulate_loop_s``: the same stops as a loop of single ``simulate()`` calls on one core
  in one process, each after ``make_controller`` for its cell (no design shared), **measured
  on the quick set (72 stops, both variants) and extrapolated** by the ratio of stop counts;
  ``ratio_simulate_loop`` = that / ``default_s``.

``load_average_1min`` is the machine's load at the start and the end: on a shared machine
the times scale with it (compare ratios measured in one run, not times across runs).

Run from the repository root: ``python benchmarks/bench_compare.py [--json] [--no-cold]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
try:
    import mrabs_ctrl  # noqa: F401
except ModuleNotFoundError:  # running from a checkout without installing
    sys.path.insert(0, str(SRC))

DESIGN = "motorcycle"


def _env(cache: str | None) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(SRC) + os.pathsep + env.get("PYTHONPATH", "")
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = cache
    return env


def _compare(quick: bool, cache: str | None = None, variants: str | None = None) -> float:
    """Wall time of one ``mrabs compare`` in a fresh interpreter [s]."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [
            sys.executable,
            "-m",
            "mrabs_ctrl.cli",
            "compare",
            DESIGN,
            "--out",
            str(Path(tmp) / "rep"),
        ] + (["--quick"] if quick else [])
        cmd += [] if variants is None else ["--variants", variants]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, env=_env(cache), capture_output=True)
        return time.perf_counter() - t0


def _import_time() -> float:
    """Wall time of a fresh interpreter importing the command and loading the design [s]."""
    code = "import mrabs_ctrl.cli.compare, mrabs_ctrl.study; mrabs_ctrl.load_design('motorcycle')"
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, env=_env(None))
    return time.perf_counter() - t0


def _phases() -> dict[str, float]:
    from mrabs_ctrl import load_design
    from mrabs_ctrl.study import VARIANTS, run_study
    from mrabs_ctrl.study.report import render_figures, write_report

    t_import = _import_time()
    design = load_design(DESIGN)
    study = run_study(design)
    t1 = time.perf_counter()
    figs = render_figures(study)
    t2 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        write_report(study, Path(tmp) / "rep", figures=figs)
    t3 = time.perf_counter()
    n_roads = len(
        {VARIANTS[v].road_for(design, s) for v in study.variants for s in study.scenarios}
    )
    out = {
        "import": t_import,
        **study.timings,
        "figures": t2 - t1,
        "write": t3 - t2,
        "stops_n": len(study.rows),
        "designs_n": 3 * 2 * n_roads,
    }
    out.update(_alone(design))
    return out


def _alone(design) -> dict[str, float]:
    """Mean time of one design per kind (figure road, both brakes) and of one stop."""
    from mrabs_ctrl import make_controller, simulate

    out = {}
    for kind in ("pid", "smc", "fuzzy"):
        t0 = time.perf_counter()
        for b in ("mr", "hydraulic"):
            make_controller(kind, dataclasses.replace(design, brake=b), road="asphalt_wet")
        out[f"design_{kind}_s"] = (time.perf_counter() - t0) / 2
    ctrl = make_controller("bang_bang", design, road="asphalt_wet")
    t0 = time.perf_counter()
    for road in ("asphalt_dry", "asphalt_wet", "snow", "ice"):
        simulate(design, ctrl, road=road, speed=100 / 3.6)
    out["stop_100kmh_mean_s"] = (time.perf_counter() - t0) / 4
    return out


def _cli_loop(n_total: int) -> float:
    """Mean ``mrabs simulate --json`` subprocess over 6 stops, times ``n_total`` [s]."""
    calls = []
    for c in ("pid", "smc", "fuzzy", "bang_bang", "rule_based", "none"):
        cmd = [
            sys.executable,
            "-m",
            "mrabs_ctrl.cli",
            "simulate",
            DESIGN,
            "--controller",
            c,
            "--road",
            "asphalt_wet",
            "--json",
        ]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, env=_env(None), capture_output=True)
        calls.append(time.perf_counter() - t0)
    return sum(calls) / len(calls) * n_total


def _simulate_loop(n_total: int) -> float:
    """The quick set as single ``simulate()`` calls on one core, scaled to ``n_total``."""
    from mrabs_ctrl import load_design, make_controller, simulate
    from mrabs_ctrl.study import STUDY_CONTROLLERS, VARIANTS, study_scenarios

    design = load_design(DESIGN)
    scens = study_scenarios(design, quick=True)
    t0 = time.perf_counter()
    n = 0
    for v in VARIANTS.values():
        for c in STUDY_CONTROLLERS:
            for b in ("mr", "hydraulic"):
                d = dataclasses.replace(design, brake=b)
                for s in scens:
                    ctrl = make_controller(c, d, road=v.road_for(design, s))
                    simulate(d, ctrl, brake=b, **s.options(v))
                    n += 1
    return (time.perf_counter() - t0) * n_total / n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print JSON only")
    ap.add_argument("--no-cold", action="store_true", help="skip the empty-JIT-cache runs")
    args = ap.parse_args()

    from mrabs_ctrl import load_design
    from mrabs_ctrl.study import study_size

    n_default = study_size(load_design(DESIGN))
    load_start = os.getloadavg()[0]
    _compare(True)  # warm the JIT and fuzzy-surface caches
    out: dict[str, object] = {
        "quick_s": _compare(True),
        "default_s": _compare(False),
        "default_oracle_s": _compare(False, variants="oracle"),
    }
    out["ratio_variants"] = out["default_s"] / out["default_oracle_s"]
    if not args.no_cold:
        with tempfile.TemporaryDirectory() as cache:
            out["quick_cold_s"] = _compare(True, cache)
        with tempfile.TemporaryDirectory() as cache:
            out["default_cold_s"] = _compare(False, cache)
    out["phases"] = _phases()
    out["simulate_cli_loop_s"] = _cli_loop(n_default)
    out["ratio_cli_loop"] = out["simulate_cli_loop_s"] / out["default_s"]
    out["simulate_loop_s"] = _simulate_loop(n_default)
    out["ratio_simulate_loop"] = out["simulate_loop_s"] / out["default_s"]
    out["stops"] = n_default
    out["cpu_count"] = os.cpu_count()
    out["load_average_1min"] = [load_start, os.getloadavg()[0]]  # other work on the machine
    if args.json:
        print(json.dumps(out, indent=2))
        return
    for k, v in out.items():
        print(f"{k:<24} {json.dumps(v) if isinstance(v, dict) else f'{v:.4g}'}")


if __name__ == "__main__":
    main()
