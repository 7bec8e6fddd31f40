"""``mrabs compare``: the whole MR-vs-hydraulic ABS study as one reproducible report.

``mrabs compare [DESIGN] [--out DIR] [--quick] [--variants V1,V2] [--jobs N] [--json]`` runs
every controller on both brakes over the study's stops (:func:`mrabs_ctrl.study.run_study`:
straight stops from 50, 100 and 130 km/h on every road, the UN R13-H and, for a motorcycle,
R78 style checks; ``--quick``: 100 km/h on three roads, no checks) in each variant
(:data:`mrabs_ctrl.study.VARIANTS`; default ``realistic,oracle``: realistic sensing with the
controllers designed on the default road, the headline, side by side with ideal sensing and
controllers designed for the road), writes ``DIR`` (default
``./mrabs-report``: results.json, results.csv, figures/, report.html) atomically
(:func:`mrabs_ctrl.study.report.write_report`: a previous report there is replaced, any other
existing path refused) and prints a short table, or with ``--json`` the results as
results.json holds them. A progress bar (tqdm) goes to stderr when stderr is a terminal and
``--json`` is not given. Ctrl-C leaves no report and no temporary folder and exits 130.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ._common import add_design_argument, dump_json, load_design_arg

__all__ = ["register"]

DEFAULT_OUT = "mrabs-report"
"""Report folder of ``mrabs compare`` (relative to the working folder)."""


def _jobs(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--jobs {text!r} is not a whole number") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"--jobs {n}: give at least 1")
    return n


def _variants(text: str) -> tuple[str, ...]:
    from ..errors import InputError
    from ..study.scenarios import check_variants

    try:
        return check_variants([t.strip() for t in text.split(",") if t.strip()])
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def register(sub: Any) -> None:
    """Add ``compare`` to the ``mrabs`` sub-commands."""
    p = sub.add_parser(
        "compare",
        help="the MR-vs-hydraulic ABS study: every controller, both brakes, report folder",
        description=(
            "Run every controller (pid, smc, fuzzy, bang_bang, rule_based, none) on the MR and "
            "the hydraulic brake over straight stops from 50, 100 and 130 km/h on every road "
            "preset and the UN R13-H / R78 style checks, with realistic sensing and the "
            "controllers designed on the default road (the headline) beside ideal sensing "
            "and controllers designed for the road (the oracle); write results.json, "
            "results.csv, the figures and a self-contained report.html to --out, and print "
            "a short table."
        ),
    )
    add_design_argument(p)
    p.add_argument(
        "--out",
        default=DEFAULT_OUT,
        metavar="DIR",
        help=f"report folder (default: ./{DEFAULT_OUT}; a previous report is "
        "replaced, any other existing path refused)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="100 km/h on asphalt_dry, asphalt_wet and snow; no checks, no sweep",
    )
    p.add_argument(
        "--variants",
        type=_variants,
        default=None,
        metavar="V1,V2",
        help="study variants, the first the headline (default: realistic,oracle; "
        "realistic: realistic sensing, controllers designed once on the default road; "
        "oracle: ideal sensing, controllers designed for the road)",
    )
    p.add_argument(
        "--jobs",
        type=_jobs,
        default=None,
        metavar="N",
        help="worker processes for the designs and threads for the stops "
        "(default: the number of cores)",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help="print results.json to stdout instead of the table (no progress bar)",
    )
    p.set_defaults(func=_run)


class _Progress:
    """A tqdm bar on stderr, or nothing (``--json``, stderr not a terminal, tqdm missing)."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.bar = None
        if enabled and sys.stderr.isatty():
            try:
                from tqdm import tqdm
            except ImportError:  # a declared dependency; a broken install only loses the bar
                return
            self.bar = tqdm(
                total=total, unit="stop", desc="mrabs compare", file=sys.stderr, leave=False
            )

    def add(self, n: int) -> None:
        if self.bar is not None:
            self.bar.total += n
            self.bar.refresh()

    def update(self) -> None:
        if self.bar is not None:
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _run(args: argparse.Namespace) -> int:
    from ..study import VARIANTS, run_study, study_size
    from ..study.findings import summary_text
    from ..study.report import (
        check_report_target,
        figure_captions,
        render_figures,
        results_dict,
        write_report,
    )
    from ..summary import design_summary

    design = load_design_arg(args)
    check_report_target(args.out)  # bad --out fails before any work
    summary = design_summary(design)
    variants = args.variants or tuple(VARIANTS)
    bar = _Progress(study_size(design, quick=args.quick, variants=variants), not args.json)
    try:
        study = run_study(
            design, quick=args.quick, variants=variants, jobs=args.jobs, on_stop=bar.update
        )
        bar.add(len(figure_captions(study)))
        figures = render_figures(study, on_figure=bar.update, jobs=args.jobs)
        out = write_report(study, args.out, summary=summary, figures=figures)
    except KeyboardInterrupt:
        bar.close()
        print("mrabs compare: interrupted; no report written", file=sys.stderr)
        return 130
    bar.close()
    if args.json:
        dump_json(results_dict(study))
    else:
        print(summary_text(study))
        print(f"report written to {out}/ (report.html, results.csv, results.json, figures/)")
    return 0
