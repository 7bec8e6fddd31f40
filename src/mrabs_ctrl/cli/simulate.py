"""``mrabs simulate``: one closed-loop stop, metrics as a table or JSON, optional figures."""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

from ..errors import DesignError
from ._common import add_design_argument, dump_json, load_design_arg, save_figure

__all__ = ["register"]

_UNITS = {
    "stopping_distance": "m",
    "stopping_time": "s",
    "ideal_distance": "m",
    "ideal_time": "s",
    "ideal_distance_instant": "m",
    "ideal_time_instant": "s",
    "efficiency": "-",
    "efficiency_instant": "-",
    "adhesion_utilisation": "-",
    "slip_rms": "-",
    "slip_iae": "s",
    "time_in_band": "s",
    "peak_slip": "-",
    "lock_time": "s",
    "lock_events": "",
    "abs_cycles": "",
    "peak_current": "A",
    "rms_current": "A",
    "coil_energy": "J",
    "current_tv": "A",
    "time_to_first_slip_peak": "s",
    "rear_lift_time": "s",
    "min_rear_load": "N",
    "max_pitch": "rad",
    "landing_energy": "J",
    "energy_closure_error": "-",
    "speed_estimate_rms": "m/s",
    "front_cap_time": "s",
    "rear_unload_time": "s",
}


def _mu_jump(text: str) -> tuple[float, str]:
    road, sep, at = text.rpartition("@")
    if not sep or not road:
        raise argparse.ArgumentTypeError(
            f"--mu-jump {text!r}: write ROAD@POINT, e.g. asphalt_wet@15 (see --jump-by)"
        )
    try:
        return float(at), road
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--mu-jump {text!r}: the switch point {at!r} is not a number"
        ) from None


def _slip_ref(text: str) -> str | float:
    """``--slip-ref``: ``oracle``, ``adaptive`` or a number (anything else is passed on for
    :func:`~mrabs_ctrl.scenario.make_scenario` to reject with the allowed values)."""
    try:
        return float(text)
    except ValueError:
        return text


def register(sub: Any) -> None:
    """Add ``simulate`` to the ``mrabs`` sub-commands."""
    p = sub.add_parser(
        "simulate",
        help="simulate one stop in closed loop and report the metrics",
        description=(
            "Simulate one stop of DESIGN from --speed to standstill with the coil dynamics and "
            "saturation in the loop (RK4 plant, sampled controller, zero-order hold). "
            "All units SI (speeds in m/s)."
        ),
    )
    add_design_argument(p)
    p.add_argument(
        "--controller",
        default="none",
        help="controller name (none, constant, pid, smc, fuzzy, bang_bang, rule_based) or a "
        "controller design file (TOML) written by `mrabs design` (default: none)",
    )
    p.add_argument("--road", default=None, help="road preset (default: the design's road)")
    p.add_argument("--speed", type=float, default=100 / 3.6, help="initial speed [m/s]")
    p.add_argument(
        "--mu-jump",
        type=_mu_jump,
        action="append",
        default=[],
        metavar="ROAD@POINT",
        help="switch to ROAD at POINT (repeatable); POINT is a position [m], time [s] or "
        "speed [m/s] according to --jump-by",
    )
    p.add_argument(
        "--jump-by",
        choices=("position", "time", "speed"),
        default="position",
        help="what --mu-jump points mean (default: position)",
    )
    p.add_argument(
        "--brake",
        choices=("mr", "hydraulic"),
        default=None,
        help="brake model (default: the design's)",
    )
    p.add_argument(
        "--slip-ref",
        type=_slip_ref,
        default="oracle",
        metavar="oracle|adaptive|NUMBER",
        help="slip reference of the controllers: oracle (the default, validation only: 0.9 of "
        "the true road's peak slip, jumping with the road), adaptive (an online estimate of "
        "the friction curve's peak) or a fixed slip [-]; with adaptive or a number a "
        "controller given by name is designed for the design's default road, not --road",
    )
    p.add_argument("--sample-time", type=float, default=1e-3, help="controller period [s]")
    p.add_argument("--plant-step", type=float, default=1e-4, help="RK4 step [s]")
    p.add_argument(
        "--encoder-teeth",
        type=int,
        default=0,
        help="wheel-speed encoder teeth (0: the true wheel speed with ideal sensing, the "
        "design's encoder_teeth with realistic sensing)",
    )
    p.add_argument(
        "--noise", type=float, default=0.0, help="wheel-speed noise standard deviation [rad/s]"
    )
    p.add_argument(
        "--sensing",
        choices=("ideal", "realistic"),
        default="ideal",
        help="what the controllers see: the true body speed (ideal, the default) or "
        "toothed-ring encoders, an accelerometer and a reference-speed estimate (realistic)",
    )
    p.add_argument(
        "--pitch-protection",
        default=None,
        metavar="on|off",
        help="motorcycle: limit the front brake so the sensed deceleration stays below the "
        "rear-lift limit (default: on for a motorcycle, off for the quarter car)",
    )
    p.add_argument(
        "--combined-braking",
        default=None,
        metavar="on|off",
        help="motorcycle: share the driver's demand front/rear by the estimated load "
        "transfer (default: as --pitch-protection)",
    )
    p.add_argument("--seed", type=int, default=0, help="noise, jitter and accelerometer seed")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument(
        "--plot",
        metavar="DIR",
        default=None,
        help="write figures (slip, torque, current, speed, distance, overview) to DIR",
    )
    p.set_defaults(func=_run)


def _controller(design: Any, spec: str, road: str | None) -> Any:
    from ..controllers import make_controller

    if spec.endswith(".toml"):
        path = Path(spec)
        if not path.is_file():
            raise DesignError(spec, "", "controller design file does not exist")
        from ..controllers.designfile import load_controller_design

        return load_controller_design(path, design)
    return make_controller(spec, design, road=road or design.default_road)


def _table(metrics: dict[str, Any], header: str) -> str:
    lines = [header, "-" * len(header)]
    for key, unit in _UNITS.items():
        val = metrics.get(key)
        if val is None:
            continue
        if isinstance(val, float) and math.isnan(val):
            text = "n/a"
        elif isinstance(val, int):
            text = f"{val:d}"
        else:
            text = f"{val:.4g}"
        lines.append(f"{key:<26s} {text:>12s} {unit}")
    lines.append(f"{'status':<26s} {metrics['status']:>12s}")
    if "note" in metrics:  # why a metric is not defined (a pitch-over is not a stop)
        lines.append(f"note: {metrics['note']}")
    return "\n".join(lines)


def _run(args: argparse.Namespace) -> int:
    from ..scenario import make_scenario
    from ..simulate import simulate

    design = load_design_arg(args)
    if args.plot is not None and not Path(args.plot).is_dir():
        raise DesignError(args.plot, "", "--plot folder does not exist (create it first)")
    scenario = dict(
        road=args.road,
        speed=args.speed,
        road_changes=args.mu_jump,
        change_by=args.jump_by,
        brake=args.brake,
        slip_ref=args.slip_ref,
        sample_time=args.sample_time,
        plant_step=args.plant_step,
        encoder_teeth=args.encoder_teeth,
        wheel_speed_noise=args.noise,
        seed=args.seed,
        sensing=args.sensing,
        pitch_protection=args.pitch_protection,
        combined_braking=args.combined_braking,
    )
    make_scenario(design, **scenario)  # every option checked before the controller's design
    # a controller given by name is designed for the brake it drives (as compare_brakes does)
    target = design if args.brake in (None, design.brake) else replace(design, brake=args.brake)
    # without the oracle the controller must not know the road: designed for the default one
    design_road = args.road if args.slip_ref == "oracle" else None
    ctrl = _controller(target, args.controller, design_road)
    res = simulate(design, ctrl, **scenario)
    metrics = dict(res.metrics)
    road = res.scenario.roads[0].name
    if args.plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        from ..plots.sim import stop_figures

        for stem, fig in stop_figures(res).items():
            save_figure(fig, Path(args.plot) / f"{stem}.png")
    if args.json:
        dump_json(
            {
                **metrics,
                "controller": res.controller,
                "road": road,
                "speed": args.speed,
                "brake": res.scenario.brake,
                "design": design.name,
            }
        )
    else:
        header = (
            f"{design.name} · controller {res.controller} · {res.scenario.brake} brake · "
            f"{road} · {args.speed:.2f} m/s · {res.scenario.sensing} sensing · "
            f"{res.scenario.slip_ref_mode} slip reference"
        )
        print(_table(metrics, header))
        for name, pw in metrics["per_wheel"].items():
            print(
                f"  {name:<8s} slip_rms {pw['slip_rms']:.4f}  peak_slip {pw['peak_slip']:.3f}  "
                f"lock_time {pw['lock_time']:.3f} s  peak_current {pw['peak_current']:.3g}"
            )
        if args.plot is not None:
            print(f"figures written to {args.plot}")
    return 0
