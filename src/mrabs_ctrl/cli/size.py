"""``mrabs size``: search an MR brake's geometry for a torque target and write a design file.

``mrabs size [DESIGN] -o OUT.toml [--wheel NAME] [--torque N_M | --lock-margin X]
[--road NAME] [--supply-voltage V] [--i-max A] [--max-outer-radius M] [--max-width M]
[--max-mass KG] [--max-drag N_M] [--min-inner-radius M] [--faces-max N] [--minimise rise_time|mass]
[--maxiter N] [--popsize N] [--seed N] [--name NAME] [--overwrite] [--json]``

The wheel's brake is replaced by :func:`mrabs_ctrl.magnetic.sizing.size_brake`'s result
(the rest of the design is kept) and written with :func:`mrabs_ctrl.design.write.save_design`
(checked, atomic). The default target is the lock margin 1.05 on dry asphalt: the field
torque at ``i_max`` is 1.05 times ``R mu* Fz`` at the wheel's largest braking load
(:func:`mrabs_ctrl.vehicle.plant.lock_loads`, docs/model.md#magnetic-circuit). A target
no geometry meets exits 2 with one line naming the option, and writes nothing.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import re
from typing import Any

from ..brake import viscous_coefficient
from ..design.params import WheelBrake
from ..design.write import save_design
from ..errors import InputError
from ..magnetic.sizing import MINIMISE, SizingError, size_brake
from ..tyre import get_road
from ..vehicle.plant import lock_loads
from ._common import add_design_argument, dump_json, load_design_arg
from .info import LOCK_ROAD, REPORT_SPEED

__all__ = ["DEFAULT_LOCK_MARGIN", "register", "size_design"]

DEFAULT_LOCK_MARGIN = 1.05
"""Default torque target: field torque at ``i_max`` over the dry-asphalt lock torque [-]
(issue 9's bar for the shipped brakes)."""

_OPTIONS = ("supply_voltage", "i_max", "max_outer_radius", "max_width", "max_mass",
            "min_inner_radius", "faces_max", "minimise")  # fmt: skip


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def size_design(args: argparse.Namespace) -> dict[str, Any]:
    """Size the brake, write the design file, and return what ``mrabs size`` prints."""
    design = load_design_arg(args)
    veh = design.vehicle
    wheel = args.wheel if args.wheel is not None else veh.wheel_names[0]
    w = veh.wheel_index(wheel)
    rd = get_road(args.road, source="lock-torque check")
    t_lock = veh.wheels[w].radius * rd.peak_mu * float(lock_loads(design, rd).loads[w])
    if args.torque is not None:
        torque, given = args.torque, ("torque", f"{args.torque:g}")
    else:
        margin = DEFAULT_LOCK_MARGIN if args.lock_margin is None else args.lock_margin
        if not (math.isfinite(margin) and margin > 0):
            raise InputError(f"--lock-margin {margin}: give a finite margin > 0")
        torque, given = margin * t_lock, ("lock_margin", f"{margin:g}")
    base = design.brakes[w].mr
    kw = {k: getattr(args, k) for k in _OPTIONS if getattr(args, k) is not None}
    omega = REPORT_SPEED / veh.wheels[w].radius
    if args.max_drag is not None:  # drag torque at 100 km/h -> N m s
        kw["max_drag_coefficient"] = args.max_drag / omega
    try:
        res = size_brake(base, torque, maxiter=args.maxiter, popsize=args.popsize,
                         seed=args.seed, **kw)  # fmt: skip
    except SizingError as exc:
        problem = exc.problem
        for name in _OPTIONS:
            problem = re.sub(rf"\b{name}\b", _flag(name), problem)
        if exc.parameter == "torque":
            what = f"{_flag(given[0])} {given[1]} (field torque {torque:.1f} N m)"
        elif exc.parameter == "max_drag_coefficient":
            what = f"--max-drag {args.max_drag:g} (N m at 100 km/h)"
        else:
            what = f"{_flag(exc.parameter)} {exc.value}"
        raise InputError(f"{what}: {problem}") from None
    brakes = list(design.brakes)
    brakes[w] = WheelBrake(mr=res.brake, hydraulic=brakes[w].hydraulic)
    sized = dataclasses.replace(
        design,
        name=args.name if args.name is not None else design.name,
        source=f"mrabs size of {design.source}, wheel {wheel}",
        brakes=tuple(brakes),
    )
    path = save_design(sized, args.output, overwrite=args.overwrite)
    mr, mag = res.brake, res.brake.magnetic
    return {
        "output": str(path),
        "wheel": wheel,
        "minimise": res.minimise,
        "torque_target": torque,
        "lock_torque_at_peak": t_lock,
        "lock_road": rd.name,
        "faces": mr.faces,
        "gap": mr.gap,
        "r_inner": mr.r_inner,
        "r_outer": mr.r_outer,
        "turns": mr.coil.turns,
        "wire_diameter": mr.coil.wire_diameter,
        "window_depth": mr.coil.window_depth,
        "plate_thickness": mag.plate_thickness,
        "housing_thickness": mag.housing_thickness,
        "outer_radius": res.outer_radius,
        "width": res.width,
        "i_max": mr.driver.i_max,
        "supply_voltage": mr.driver.supply_voltage,
        "rise_time_estimate": res.rise_time,
        "drag_torque_100kmh": viscous_coefficient(mr) * omega,
        "brake_mass": res.mass,
        "evaluations": res.evaluations,
    }


def _size(args: argparse.Namespace) -> int:
    out = size_design(args)
    if args.json:
        dump_json(out)
        return 0
    print(f"sized the {out['wheel']} MR brake for {out['torque_target']:.1f} N m "
          f"(lock torque {out['lock_torque_at_peak']:.1f} N m on {out['lock_road']}), "
          f"minimising {out['minimise']} ({out['evaluations']} candidates)")  # fmt: skip
    rows = (
        ("faces N", out["faces"], "-"),
        ("r_i .. r_o", f"{out['r_inner'] * 1e3:.1f} .. {out['r_outer'] * 1e3:.1f}", "mm"),
        ("turns n_c", out["turns"], "-"),
        ("wire (bare)", f"{out['wire_diameter'] * 1e3:.2f}", "mm"),
        ("coil window depth", f"{out['window_depth'] * 1e3:.1f}", "mm"),
        ("outer radius r_h + t_h", f"{out['outer_radius'] * 1e3:.1f}", "mm"),
        ("axial width", f"{out['width'] * 1e3:.1f}", "mm"),
        ("rise time 10-90 % at V_s", f"{out['rise_time_estimate'] * 1e3:.1f}", "ms"),
        ("brake mass", f"{out['brake_mass']:.2f}", "kg"),
        ("drag torque at 100 km/h", f"{out['drag_torque_100kmh']:.2f}", "N m"),
    )
    for label, value, unit in rows:
        print(f"  {label:<26}{value!s:>16} {unit}")
    print(f"design written to {out['output']} (mrabs info {out['output']} for the full report)")
    return 0


def _positive_float(text: str) -> float:
    x = float(text)
    if not (math.isfinite(x) and x > 0):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number > 0")
    return x


def register(subparsers: Any) -> None:
    """Add the ``size`` sub-command to ``mrabs``."""
    p = subparsers.add_parser(
        "size",
        help="size an MR brake's geometry for a torque target and write a design file",
        description="Search faces, annulus radii and coil window (turns and wire follow) of "
        "one wheel's MR brake for a field-torque target at i_max under supply, envelope and "
        "mass limits (scipy.optimize.differential_evolution), minimising the full-supply "
        "rise time or the mass, and write the design file (docs/model.md#magnetic-circuit).",
    )
    add_design_argument(p)
    p.add_argument("-o", "--output", required=True, metavar="OUT.toml", help="design file to write")
    p.add_argument("--overwrite", action="store_true", help="replace an existing output file")
    p.add_argument("--name", metavar="NAME", help="design name (default: the base design's)")
    p.add_argument("--wheel", metavar="NAME", help="wheel to size (default: the front/only one)")
    target = p.add_mutually_exclusive_group()
    target.add_argument("--torque", type=_positive_float, metavar="N_M",
                        help="field torque at i_max [N m]")  # fmt: skip
    target.add_argument("--lock-margin", type=float, metavar="X",
                        help="field torque / lock torque R mu* Fz (default "
                        f"{DEFAULT_LOCK_MARGIN})")  # fmt: skip
    p.add_argument("--road", default=LOCK_ROAD, metavar="NAME",
                   help=f"road of the lock torque (default: {LOCK_ROAD})")  # fmt: skip
    p.add_argument("--supply-voltage", type=_positive_float, metavar="V",
                   help="supply V_s [V] (default: the base driver's)")  # fmt: skip
    p.add_argument("--i-max", type=_positive_float, metavar="A",
                   help="amplifier current limit [A] (default: the base driver's)")  # fmt: skip
    p.add_argument("--max-outer-radius", type=_positive_float, metavar="M",
                   help="housing outer radius limit [m] (default: the base brake's)")  # fmt: skip
    p.add_argument("--max-width", type=_positive_float, metavar="M",
                   help="axial width limit, pack + 2 plates [m] (default: none)")  # fmt: skip
    p.add_argument("--max-mass", type=_positive_float, metavar="KG",
                   help="brake mass limit [kg] (default: none)")  # fmt: skip
    p.add_argument("--max-drag", type=_positive_float, metavar="N_M",
                   help="off-state drag torque limit at 100 km/h [N m] (default: none)",
                   )  # fmt: skip
    p.add_argument("--min-inner-radius", type=_positive_float, metavar="M",
                   help="smallest inner radius r_i [m] (default: the base brake's)")  # fmt: skip
    p.add_argument("--faces-max", type=int, metavar="N", help="most fluid gaps (default 16)")
    p.add_argument("--minimise", choices=MINIMISE, default="rise_time",
                   help="objective (default: rise_time)")  # fmt: skip
    p.add_argument("--maxiter", type=int, default=20, metavar="N",
                   help="differential-evolution generations (default 20)")  # fmt: skip
    p.add_argument("--popsize", type=int, default=8, metavar="N",
                   help="population per variable (default 8)")  # fmt: skip
    p.add_argument("--seed", type=int, default=0, metavar="N", help="random seed (default 0)")
    p.add_argument("--json", action="store_true", help="print JSON (SI units)")
    p.set_defaults(func=_size)
