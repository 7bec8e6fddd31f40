"""``mrabs actuator-sweep``: braking efficiency against one MR-brake quantity.

``mrabs actuator-sweep [DESIGN] --quantity supply_voltage|gap|faces --values V1,V2,...
[--eddy solid,none] [--controllers pid,smc,bang_bang] [--road R] [--speed V] [--wheel W]
[--json] [--plot F.png]`` runs :func:`mrabs_ctrl.compare.actuator_sweep` (once per
``--eddy`` model) and prints its table (or JSON: the sweep's dict, or with ``--eddy``
``{"sweeps": [...]}``), optionally saving
:func:`mrabs_ctrl.plots.actuator.actuator_sweep_figure`.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from ..errors import InputError
from ._common import add_design_argument, dump_json, load_design_arg, save_figure

__all__ = ["register"]


def _values(text: str) -> list[float]:
    """``"V1,V2,..."`` as finite numbers (the library checks each against the quantity)."""
    items = [t.strip() for t in text.split(",")]
    if not text.strip() or any(not t for t in items):
        raise InputError(f"--values {text!r}: give comma-separated numbers, e.g. 0.0008,0.001")
    out = []
    for t in items:
        try:
            x = float(t)
        except ValueError:
            raise InputError(f"--values: {t!r} is not a number") from None
        if not math.isfinite(x):
            raise InputError(f"--values: {t!r} is not a finite number")
        out.append(x)
    return out


def _names(text: str, option: str = "--controllers", example: str = "pid,bang_bang") -> list[str]:
    items = [t.strip() for t in text.split(",")]
    if any(not t for t in items):
        raise InputError(f"{option} {text!r}: give comma-separated names, e.g. {example}")
    return items


def register(sub: Any) -> None:
    """Add ``actuator-sweep`` to the ``mrabs`` sub-commands."""
    from ..compare.actuator import EDDY_MODELS, SWEEP_QUANTITIES

    p = sub.add_parser(
        "actuator-sweep",
        help="braking efficiency against an MR-brake quantity, hydraulic as reference",
        description=(
            "Set one quantity of the MR brake (every wheel, or --wheel) to each of --values, "
            "design each controller for the modified design, stop with the MR brake and "
            "report efficiency, stopping distance, the field torque at i_max and the coil's "
            "rise time; the same controllers on the hydraulic brake give the reference. "
            "Gap and faces re-wind the coil at the design's field; a value the design "
            "loader rejects (e.g. a supply below R_c i_max) is reported and skipped. "
            "SI units."
        ),
    )
    add_design_argument(p)
    p.add_argument("--quantity", required=True, choices=tuple(SWEEP_QUANTITIES))
    p.add_argument(
        "--values", required=True, help="comma-separated values in SI units (V, m or faces)"
    )
    p.add_argument(
        "--eddy",
        default=None,
        help=f"comma-separated eddy models of the steel, one sweep each ({', '.join(EDDY_MODELS)}"
        "; none = laminated/slotted steel; default: the design's)",
    )
    p.add_argument(
        "--controllers", default="pid,smc,bang_bang", help="comma-separated controller names"
    )
    p.add_argument("--road", default="asphalt_wet", help="road preset (default: asphalt_wet)")
    p.add_argument("--speed", type=float, default=100 / 3.6, help="initial speed [m/s]")
    p.add_argument("--wheel", default=None, help="modify only this wheel's MR brake")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="write the figure to FILE")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from ..compare import actuator_sweep
    from ..compare.actuator import with_eddy

    design = load_design_arg(args)
    values, names = _values(args.values), _names(args.controllers)
    eddies = [None] if args.eddy is None else _names(args.eddy, "--eddy", "solid,none")
    for e in eddies:  # every --eddy checked before the first sweep runs
        if e is not None:
            with_eddy(design, e, args.wheel)
    sweeps = [
        actuator_sweep(
            design,
            args.quantity,
            values,
            eddy=e,
            controllers=names,
            road=args.road,
            speed=args.speed,
            wheel=args.wheel,
        )
        for e in eddies
    ]
    if args.plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        from ..plots.actuator import actuator_sweep_figure

        save_figure(actuator_sweep_figure(sweeps), args.plot)
    if args.json:
        dump_json(
            sweeps[0].to_dict() if args.eddy is None else {"sweeps": [s.to_dict() for s in sweeps]}
        )
    else:
        print("\n\n".join(s.to_text() for s in sweeps))
        if args.plot is not None:
            print(f"figure written to {args.plot}")
    return 0
