"""``mrabs design``: design a slip controller on the linear model and write its design file.

``mrabs design [DESIGN] --controller pid|smc|fuzzy [--road R] [--speed V] [--slip L]
[--crossover W] [--out FILE.toml] [--force] [--plot FILE.png] [--json] [--accept-margins]``

prints the design (per-wheel gains, the margins at the design point and, for the PID, the
worst case over the speed 5–40 m/s x slip 0.3–1.0 of the peak grid) and, with ``--out``,
writes the controller design file (:mod:`mrabs_ctrl.controllers.designfile`) atomically.
An existing ``--out`` file is never overwritten silently: pass ``--force``. All paths are
checked before the design runs, so bad input exits with status 2, one line on stderr, and
writes nothing. ``--plot`` draws the loop's Bode plot at the design point with its margins
marked (one curve per wheel, the first wheel's margins); for ``fuzzy`` it also writes the
control surface to ``FILE_surface.png`` (same suffix).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from ._common import add_design_argument, dump_json, load_design_arg, save_figure

__all__ = ["design_controller", "register"]

_PLOT_SUFFIXES = (".png", ".pdf", ".svg")


def _check_paths(args: argparse.Namespace) -> None:
    from ..errors import DesignError

    if args.out is not None:
        out = Path(args.out)
        if out.suffix.lower() != ".toml":
            raise DesignError(str(out), "", "--out must name a .toml file")
        if not out.parent.is_dir():
            raise DesignError(str(out), "", f"folder {out.parent} does not exist")
        if out.exists() and not args.force:
            raise DesignError(str(out), "", "exists: choose another file or pass --force")
    if args.plot is not None:
        plot = Path(args.plot)
        if plot.suffix.lower() not in _PLOT_SUFFIXES:
            raise DesignError(
                str(plot), "", f"--plot needs one of the suffixes {', '.join(_PLOT_SUFFIXES)}"
            )
        if not plot.parent.is_dir():
            raise DesignError(str(plot), "", f"folder {plot.parent} does not exist")


def design_controller(
    design: Any,
    kind: str,
    *,
    road: str | None = None,
    speed: float | None = None,
    slip: float | None = None,
    crossover: float | None = None,
    accept_margins: bool = False,
) -> Any:
    """Run the design routine of ``kind`` and return its record."""
    from ..errors import DesignError

    if kind == "pid":
        from ..controllers.pid.design import design_pid

        return design_pid(
            design,
            road=road,
            speed=speed,
            slip_ref=slip,
            crossover=crossover,
            accept_margins=accept_margins,
        )
    if kind == "smc":
        from ..controllers.smc.design import design_smc

        if crossover is not None:
            raise DesignError("smc", "crossover", "is not an SMC option (see --help)")
        return design_smc(design, road=road, speed=speed, slip_ref=slip)
    if kind == "fuzzy":
        from ..controllers.fuzzy.design import design_fuzzy

        return design_fuzzy(design, road=road, speed=speed, slip_ref=slip, crossover=crossover)
    raise DesignError("controller", "kind", f"{kind!r}: choose pid, smc or fuzzy")


def _fmt(x: float, spec: str = ".4g") -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def _text(rec: Any) -> str:
    d = rec.as_dict()
    kind = d["controller"]
    lines = [
        f"{kind} slip controller for {d['design']} on {d['road']}, designed at "
        f"{d['speed']:.4g} m/s ({3.6 * d['speed']:.1f} km/h)"
    ]
    if "crossover" in d:
        lines.append(f"  target crossover {d['crossover']:.4g} rad/s")
    if kind == "smc":
        lines.append(
            f"  uncertainty +-{100 * d['uncertainty']:.0f} % on mu and Fz (rho = {d['rho']:.3f}), "
            f"eta = {d['eta']:g} N m, inner current-loop gain {d['current_gain']:g}, "
            f"slip-rate gain {d['slip_rate_gain']:g}"
        )
    if kind == "fuzzy":
        lines.append("  rule table (rows e = NB..PB, columns de = NB..PB):")
        lines += [f"    {row}" for row in d["rule_table"]]
    keys = {
        "pid": [("kp", "N m"), ("ki", "N m/s"), ("kd", "N m s"), ("tf", "s")],
        "smc": [
            ("lam_i", "1/s"),
            ("bandwidth", "1/s"),
            ("wheel_load", "N"),
            ("switching_gain", "N m"),
            ("boundary_layer", "N m s"),
            ("rate_filter", "1/s"),
        ],
        "fuzzy": [
            ("crossover", "rad/s"),
            ("ke", "1/slip"),
            ("kde", "s/slip"),
            ("ku", "A/s"),
            ("k_p", "A"),
            ("k_i", "A/s"),
            ("lead_time", "s"),
        ],
    }[kind]
    for wname, wd in d["wheels"].items():
        gains = ", ".join(f"{k} = {_fmt(wd[k])} {u}" for k, u in keys)
        lines.append(f"  [{wname}] slip_ref {wd['slip_ref']:.4f}: {gains}")
        m = wd.get("margins")
        if m:
            lines.append(
                f"    margins at the design point: PM {_fmt(m['phase_margin_deg'], '.1f')} deg at "
                f"{_fmt(m['gain_crossover'])} rad/s, GM {_fmt(m['gain_margin_db'], '.1f')} dB, "
                f"closed loop {'stable' if m['stable'] else 'UNSTABLE'}"
            )
        w = wd.get("worst_margins")
        if w:
            lines.append(
                f"    worst over {w['n_points']} grid points (v 5-40 m/s x slip 0.3-1.0 peak): "
                f"PM {_fmt(w['phase_margin_deg'], '.1f')} deg (v {_fmt(w['pm_speed'], '.3g')} "
                f"m/s, slip {_fmt(w['pm_slip'], '.3f')}), GM {_fmt(w['gain_margin_db'], '.1f')} "
                f"dB (v {_fmt(w['gm_speed'], '.3g')} m/s, slip {_fmt(w['gm_slip'], '.3f')})"
                + (f", {w['n_skipped']} infeasible points skipped" if w["n_skipped"] else "")
            )
    return "\n".join(lines)


def _plot(design: Any, rec: Any, path: str) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    from ..analysis import bode, margins
    from ..plots.linear import bode_figure

    loops = {w: rec.loop(design, k) for k, w in enumerate(rec.wheel_names)}
    first = next(iter(loops.values()))
    data = {f"L = C P [{w}]": bode(L) for w, L in loops.items()}
    kind = rec.as_dict()["controller"]
    title = f"{kind} loop, {rec.design_name} on {rec.road} at {rec.speed:.4g} m/s"
    # the margins the record holds (and the design file reports), of the first wheel's loop
    marked = rec.margins[0] if rec.margins else margins(first)
    save_figure(bode_figure(data, marked, title=title), path)
    written = [path]
    if kind == "fuzzy":
        from ..controllers.fuzzy.cache import load_surface
        from ..plots.fuzzy import fuzzy_surface_figure

        p = Path(path)
        surf_path = str(p.with_name(f"{p.stem}_surface{p.suffix}"))
        surf = load_surface(rec.rule_table, rec.n_grid)
        save_figure(fuzzy_surface_figure(surf, title="fuzzy control surface"), surf_path)
        written.append(surf_path)
    return written


def _run(args: argparse.Namespace) -> int:
    from ..controllers.designfile import save_controller_design

    _check_paths(args)
    design = load_design_arg(args)
    rec = design_controller(
        design,
        args.controller,
        road=args.road,
        speed=args.speed,
        slip=args.slip,
        crossover=args.crossover,
        accept_margins=args.accept_margins,
    )
    ref = design.name if design.source.startswith("packaged:") else design.source
    written: list[str] = []
    if args.plot is not None:
        written += _plot(design, rec, args.plot)
    if args.out is not None:
        cmd = " ".join(["mrabs design", args.design, "--controller", args.controller])
        for flag, val in (
            ("--road", args.road),
            ("--speed", args.speed),
            ("--slip", args.slip),
            ("--crossover", args.crossover),
        ):
            if val is not None:
                cmd += f" {flag} {val}"
        save_controller_design(
            rec, args.out, overwrite=args.force, design_ref=ref, note=f"written by: {cmd}"
        )
        written.append(args.out)
    if args.json:
        out = rec.as_dict()
        out["written"] = written
        dump_json(out)
        return 0
    print(_text(rec))
    for path in written:
        print(f"wrote {path}")
    return 0


def register(subparsers: Any) -> None:
    """Add the ``design`` sub-command."""
    p = subparsers.add_parser(
        "design",
        help="design a PID, sliding-mode or fuzzy slip controller and write its design file",
        description="Design a slip controller on the linear slip model at a design point "
        "(default: 100 km/h, 0.9 x the road's peak slip, the design's road), print its gains "
        "and margins, and write the controller design file (TOML) with --out.",
    )
    add_design_argument(p)
    p.add_argument(
        "--controller", required=True, choices=("pid", "smc", "fuzzy"), help="controller kind"
    )
    p.add_argument("--road", metavar="NAME", help="design road (default: the design's)")
    p.add_argument("--speed", type=float, metavar="V", help="design speed [m/s] (100 km/h)")
    p.add_argument("--slip", type=float, metavar="L", help="design slip reference [-]")
    p.add_argument(
        "--crossover", type=float, metavar="W", help="target crossover [rad/s] (pid, fuzzy)"
    )
    p.add_argument("--out", metavar="FILE.toml", help="write the controller design file")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--plot", metavar="FILE.png", help="save the loop's Bode plot")
    p.add_argument("--json", action="store_true", help="print JSON (SI units)")
    p.add_argument(
        "--accept-margins",
        action="store_true",
        help="keep a PID below PM 45 deg / GM 6 dB instead of failing",
    )
    p.set_defaults(func=_run)
