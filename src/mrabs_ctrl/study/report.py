"""Write the study's report folder: results.json, results.csv, the figures, report.html.

Everything is written into a temporary folder next to the target (same file system) and
moved into place at the end with :func:`os.replace`, so an interrupted or failed run never
leaves a half report (the temporary folder is removed on any exception, ``KeyboardInterrupt``
included). An existing target is replaced only when it is a previous report (it holds the
marker file :data:`MARKER`): the old folder is first renamed aside, the new one renamed into
place, then the old one removed. Any other existing path is refused
(:func:`check_report_target`): the command never deletes a folder it did not write.
"""

from __future__ import annotations

import csv
import io
import json
import math
import multiprocessing
import os
import shutil
import tempfile
from collections.abc import Callable, Mapping
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from ..errors import InputError
from ._workers import ignore_sigint
from .page import report_html
from .run import Study
from .scenarios import CHECKS

__all__ = [
    "MARKER",
    "check_report_target",
    "figure_captions",
    "render_figures",
    "results_csv",
    "results_dict",
    "write_report",
]

MARKER = ".mrabs-report"
"""File inside every report folder: what :func:`write_report` may replace."""


def _jsonable(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def results_dict(study: Study) -> dict[str, Any]:
    """``results.json``: the variants, the set, the checks' rules and every row (strict JSON:
    NaN is null)."""
    return _jsonable(
        {
            "design": study.design,
            "kind": study.kind,
            "quick": study.quick,
            "default_road": study.default_road,
            "variants": [
                {
                    "name": v,
                    "sensing": study.variant(v).sensing,
                    "slip_ref": study.variant(v).slip_ref,
                    "design_road": study.variant(v).design_road,
                    "description": study.variant(v).describe(study.default_road),
                }
                for v in study.variants
            ],
            "controllers": list(study.controllers),
            "brakes": list(study.brakes),
            "scenarios": [
                {
                    "name": s.name,
                    "road": s.road,
                    "speed": s.speed,
                    "road_after": s.road_after,
                    "jump_speed": s.jump_speed,
                    "checks": list(s.checks),
                    "kwargs": dict(s.kwargs),
                }
                for s in study.scenarios
            ],
            "checks": {f"check_{c.name}": c.rule for c in CHECKS.values()},
            "rows": [dict(r) for r in study.rows],
        }
    )


def results_csv(study: Study) -> str:
    """``results.csv``: one line per row; NaN and None are empty fields."""
    buf = io.StringIO()
    keys = list(study.rows[0])
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(keys)
    for r in study.rows:
        w.writerow(
            [
                "" if v is None or (isinstance(v, float) and not math.isfinite(v)) else v
                for v in (r[k] for k in keys)
            ]
        )
    return buf.getvalue()


def figure_captions(study: Study) -> dict[str, str]:
    """What each figure shows, by file stem (the figures :func:`render_figures` makes)."""
    from ..plots.study import VIEWS

    out = {}
    for v in VIEWS if study.traces else ():
        out[f"controllers_{v}"] = (
            f"{v} against time, {study.figure_scenario} ({study.headline} variant): every "
            "controller, MR brake left, hydraulic right"
        )
    for v in VIEWS if study.traces else ():
        out[f"brakes_{v}"] = (
            f"{v} against time, {study.figure_scenario} ({study.headline} variant): "
            f"{study.figure_controller} on the MR and the hydraulic brake"
        )
    out["torque_current"] = "brake torque against command current, MR and hydraulic, per wheel"
    out["efficiency_heatmap"] = (
        f"braking efficiency per controller and scenario, per brake ({study.headline} variant)"
    )
    for ref in study.variants[1:]:
        out[f"variants_{ref}"] = (
            f"braking efficiency of every straight stop, {study.headline} variant against "
            f"{ref}, per brake and controller (on the diagonal: equal; open markers: the mean)"
        )
    for lv in study.loops:
        out[f"bode_{lv.controller}_{lv.brake}"] = (
            f"Bode plot of the designed {lv.controller} loop L = C P on the {lv.brake} brake "
            f"({lv.road}, {lv.speed * 3.6:.0f} km/h), margins of the first wheel marked"
        )
    if study.sweep is not None:
        out["actuator_sweep"] = (
            f"efficiency against the MR supply voltage, {study.sweep.road}"
            ", hydraulic reference dashed"
        )
    return out


def _makers(study: Study) -> dict[str, Callable[[], Any]]:
    """A figure factory per file stem."""
    import matplotlib

    matplotlib.use("Agg")
    from ..plots.actuator import actuator_sweep_figure
    from ..plots.linear import bode_figure
    from ..plots.study import (
        VIEWS,
        brakes_figure,
        controllers_figure,
        efficiency_heatmap_figure,
        torque_current_figure,
        variants_figure,
    )
    from .findings import variant_contrast, variant_pairs

    makers: dict[str, Callable[[], Any]] = {}
    if study.traces:
        for v in VIEWS:
            makers[f"controllers_{v}"] = lambda v=v: controllers_figure(study, v)
        for v in VIEWS:
            makers[f"brakes_{v}"] = lambda v=v: brakes_figure(study, v)
    makers["torque_current"] = lambda: torque_current_figure(study)
    makers["efficiency_heatmap"] = lambda: efficiency_heatmap_figure(study)
    for ref in study.variants[1:]:
        makers[f"variants_{ref}"] = lambda ref=ref: variants_figure(
            study, ref, variant_pairs(study, ref), variant_contrast(study)
        )
    for lv in study.loops:
        title = f"{lv.controller} loop, {study.design}, {lv.brake} brake, {lv.road}"
        makers[f"bode_{lv.controller}_{lv.brake}"] = lambda lv=lv, t=title: bode_figure(
            {f"L = C P [{w}]": b for w, b in lv.bode.items()}, lv.margins, title=t
        )
    if study.sweep is not None:
        makers["actuator_sweep"] = lambda: actuator_sweep_figure(study.sweep)
    return makers


def _png(fig: Any) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, metadata={"Software": None})
    return buf.getvalue()


_FORKED: Study | None = None
"""The study a forked figure worker renders from (set in the parent just before the fork)."""


def _render_one(name: str) -> bytes:  # pragma: no cover - runs in a forked worker
    if _FORKED is None:
        raise RuntimeError("figure worker started without a study")
    return _png(_makers(_FORKED)[name]())


def render_figures(
    study: Study, on_figure: Callable[[], None] | None = None, jobs: int | None = None
) -> dict[str, bytes]:
    """Every figure of the report as PNG bytes, by file stem (matplotlib, Agg).

    With ``jobs`` > 1 (default: the number of cores) and ``fork`` available, the figures
    render in forked worker processes (matplotlib holds the GIL); the bytes are the same.
    """
    global _FORKED
    makers = _makers(study)
    n = max(1, jobs or os.cpu_count() or 1)
    out: dict[str, bytes] = {}
    if n == 1 or len(makers) < 2 or "fork" not in multiprocessing.get_all_start_methods():
        for name, make in makers.items():
            out[name] = _png(make())
            if on_figure is not None:
                on_figure()
        return out
    _FORKED = study
    pool = ProcessPoolExecutor(
        n, mp_context=multiprocessing.get_context("fork"), initializer=ignore_sigint
    )
    try:
        futures = {name: pool.submit(_render_one, name) for name in makers}
        for name, fut in futures.items():
            out[name] = fut.result()
            if on_figure is not None:
                on_figure()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        _FORKED = None
    return out


def check_report_target(out: str | os.PathLike) -> Path:
    """``out`` as a Path if a report can be written there, before any work.

    Raises
    ------
    InputError
        Its parent folder does not exist or cannot be written; ``out`` exists and is not a
        previous report (no :data:`MARKER` inside).
    """
    target = Path(out)
    parent = target.absolute().parent
    if not parent.is_dir():
        raise InputError(f"--out {out}: folder {parent} does not exist (create it first)")
    if target.exists() and not (target.is_dir() and (target / MARKER).is_file()):
        what = "a folder that is not an mrabs report" if target.is_dir() else "a file"
        raise InputError(
            f"--out {out} exists and is {what}: choose a new folder (an existing report "
            "folder is replaced, anything else is left alone)"
        )
    try:  # a real probe: permissions, read-only file systems
        probe = tempfile.mkdtemp(prefix=f".{target.name}.probe-", dir=parent)
    except OSError as exc:
        raise InputError(f"--out {out}: cannot write in {parent} ({exc.strerror})") from None
    os.rmdir(probe)
    return target


def write_report(
    study: Study,
    out: str | os.PathLike,
    *,
    summary: Mapping[str, Any] | None = None,
    figures: Mapping[str, bytes] | None = None,
) -> Path:
    """Write the report folder ``out`` atomically (module docstring) and return its path.

    Parameters
    ----------
    study : Study
    out : path
        The report folder (created; a previous report there is replaced).
    summary : mapping, optional
        The design summary shown first (``mrabs info --json``'s dict).
    figures : mapping of str to bytes, optional
        PNG bytes by file stem (default: :func:`render_figures`).
    """
    target = check_report_target(out)
    pngs = render_figures(study) if figures is None else dict(figures)
    parent = target.absolute().parent
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=parent))
    try:
        (tmp / "figures").mkdir()
        for name, png in pngs.items():
            (tmp / "figures" / f"{name}.png").write_bytes(png)
        data = json.dumps(results_dict(study), indent=1, allow_nan=False)
        (tmp / "results.json").write_text(data + "\n", encoding="utf-8")
        (tmp / "results.csv").write_text(results_csv(study), encoding="utf-8")
        page = report_html(study, pngs, figure_captions(study), summary)
        (tmp / "report.html").write_text(page, encoding="utf-8")
        (tmp / MARKER).write_text("written by mrabs compare\n", encoding="utf-8")
        os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes 0700; give the usual folder mode
        if target.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=parent))
            os.replace(target, old / target.name)
            os.replace(tmp, target)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return target


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
