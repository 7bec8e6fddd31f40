"""What the study's numbers say, computed from its rows: every sentence of the report's
findings and the terminal's table come from here (nothing is written by hand).

- :func:`best_per_scenario`: per scenario and brake, the controller with the highest braking
  efficiency (ties: the shorter stop, then the study's controller order), in one variant
  (default: the headline);
- :func:`brake_contrast`: per controller, MR against hydraulic over the scenarios where both
  stopped, in one variant;
- :func:`variant_contrast` and :func:`variant_pairs` (:mod:`.side_by_side`, re-exported):
  per controller and brake, the headline variant against each other variant (``realistic``
  against ``oracle``): the efficiency it costs over the straight stops and the checks passed
  in each, and the same per straight stop;
- :func:`failed_checks`: every regulation-style check that failed, with the reason, in every
  variant;
- :func:`summary_table`: per variant, controller and brake, the mean and worst efficiency over
  the straight stops and the checks passed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .run import Study
from .scenarios import CHECKS
from .side_by_side import (
    POINTS,
    Pair,
    VariantContrast,
    rows_of,
    stopped,
    straight_stops,
    variant_contrast,
    variant_pairs,
)

__all__ = [
    "POINTS",
    "Best",
    "Contrast",
    "Failure",
    "Pair",
    "SummaryRow",
    "VariantContrast",
    "best_per_scenario",
    "brake_contrast",
    "failed_checks",
    "findings",
    "summary_table",
    "summary_text",
    "variant_contrast",
    "variant_pairs",
]


def _brake_name(brake: str) -> str:
    return "MR" if brake == "mr" else brake


@dataclass(frozen=True)
class Best:
    """The best controller of one scenario on one brake."""

    scenario: str
    brake: str
    controller: str
    efficiency: float
    stopping_distance: float
    runner_up: str | None
    runner_up_efficiency: float


def best_per_scenario(study: Study, variant: str | None = None) -> list[Best]:
    """Per scenario and brake, the stopped run with the highest efficiency in ``variant``
    (default: the headline)."""
    out = []
    order = {c: k for k, c in enumerate(study.controllers)}
    rows = rows_of(study, variant)
    for s in study.scenarios:
        for b in study.brakes:
            runs = [r for r in rows if r["scenario"] == s.name and r["brake"] == b]
            runs = sorted(
                (r for r in runs if stopped(r)),
                key=lambda r: (-r["efficiency"], r["stopping_distance"], order[r["controller"]]),
            )
            if not runs:
                continue
            first, second = runs[0], runs[1] if len(runs) > 1 else None
            out.append(
                Best(
                    s.name,
                    b,
                    first["controller"],
                    first["efficiency"],
                    first["stopping_distance"],
                    None if second is None else second["controller"],
                    math.nan if second is None else second["efficiency"],
                )
            )
    return out


@dataclass(frozen=True)
class Contrast:
    """MR against hydraulic for one controller over the scenarios where both stopped."""

    controller: str
    n: int
    mr_shorter: int
    hydraulic_shorter: int
    mean_efficiency_mr: float
    mean_efficiency_hydraulic: float
    largest_gap_scenario: str | None
    largest_gap: float  # hydraulic minus MR stopping distance [m] (> 0: MR shorter)


def brake_contrast(study: Study, variant: str | None = None) -> list[Contrast]:
    """Per controller: how often each brake stops shorter, the mean efficiencies, and the
    scenario of the largest stopping-distance difference, in ``variant`` (default: the
    headline)."""
    out = []
    for c in study.controllers:
        pairs = []
        for s in study.scenarios:
            mr = study.row(c, "mr", s.name, variant)
            hy = study.row(c, "hydraulic", s.name, variant)
            if stopped(mr) and stopped(hy):
                pairs.append((s.name, mr, hy))
        if not pairs:
            out.append(Contrast(c, 0, 0, 0, math.nan, math.nan, None, math.nan))
            continue
        gaps = [(h["stopping_distance"] - m["stopping_distance"], n) for n, m, h in pairs]
        gap, where = max(gaps, key=lambda g: abs(g[0]))
        out.append(
            Contrast(
                c,
                len(pairs),
                sum(1 for g, _ in gaps if g > 0),
                sum(1 for g, _ in gaps if g < 0),
                sum(m["efficiency"] for _, m, _ in pairs) / len(pairs),
                sum(h["efficiency"] for _, _, h in pairs) / len(pairs),
                where,
                gap,
            )
        )
    return out


@dataclass(frozen=True)
class Failure:
    """One failed check: the cell, the check and why."""

    variant: str
    controller: str
    brake: str
    scenario: str
    check: str
    reason: str


def _reason(r: dict[str, Any], check: str) -> str:
    if r["status"] != "stopped":
        return f"status {r['status']}" + (f" ({r['note']})" if r.get("note") else "")
    if check == "adhesion":
        return f"epsilon = {r['adhesion_utilisation']:.3f}"
    names = (r.get("locked_wheels") or "").split()
    if len(names) > 1:
        wheels = " and ".join(names) + " wheels"
    else:
        wheels = (names[0] if names else "a") + " wheel"
    lift = r.get("rear_lift_time", 0.0)
    lifted = f", rear wheel lifted for {lift:.3f} s" if lift and lift > 0 else ""
    return f"{wheels} locked for {r['lock_time']:.3f} s{lifted}"


def failed_checks(study: Study) -> list[Failure]:
    """Every check that failed, in every variant, in row order."""
    return [
        Failure(r["variant"], r["controller"], r["brake"], r["scenario"], c, _reason(r, c))
        for r in study.rows
        for c in CHECKS
        if r[f"check_{c}"] is False
    ]


@dataclass(frozen=True)
class SummaryRow:
    """One controller on one brake over the whole study, in one variant."""

    variant: str
    controller: str
    brake: str
    mean_efficiency: float
    worst_efficiency: float
    worst_scenario: str | None
    checks_passed: int
    checks_run: int


def summary_table(study: Study, variant: str | None = None) -> list[SummaryRow]:
    """Per controller and brake in ``variant`` (default: every variant, variant-major):
    efficiency over the straight stops, checks passed."""
    out = []
    straight = set(straight_stops(study))
    for v in study.variants if variant is None else (variant,):
        rows_v = rows_of(study, v)
        for c in study.controllers:
            for b in study.brakes:
                rows = [r for r in rows_v if r["controller"] == c and r["brake"] == b]
                eff = [
                    (r["efficiency"], r["scenario"])
                    for r in rows
                    if r["scenario"] in straight and stopped(r)
                ]
                checks = [
                    r[f"check_{k}"] for r in rows for k in CHECKS if r[f"check_{k}"] is not None
                ]
                worst = min(eff) if eff else (math.nan, None)
                out.append(
                    SummaryRow(
                        v,
                        c,
                        b,
                        sum(e for e, _ in eff) / len(eff) if eff else math.nan,
                        worst[0],
                        worst[1],
                        sum(1 for x in checks if x),
                        len(checks),
                    )
                )
    return out


def summary_text(study: Study) -> str:
    """The terminal's short table: the headline variant's mean and worst efficiency over the
    straight stops and its checks, then each other variant's mean efficiency and checks, and
    what the headline costs against it (points of efficiency)."""
    n_straight = len(straight_stops(study))
    head, others = study.headline, study.variants[1:]
    lines = [
        f"mrabs compare: {study.design}, {len(study.rows)} stops "
        f"({len(study.variants)} variant{'s' if len(study.variants) > 1 else ''} x "
        f"{len(study.controllers)} controllers x {len(study.brakes)} brakes x "
        f"{len(study.scenarios)} scenarios){' [quick]' if study.quick else ''}",
    ]
    head_cols = f"{'mean eta':>8} {'worst eta':>9}  {'worst on':<30} {'checks':>7}"
    other_cols = f"  {'mean eta':>8} {'checks':>7} {'cost':>5}"
    lines.append(
        f"{'':<22} {_rule(head, len(head_cols))}"
        + "".join(f"  {_rule(v, len(other_cols) - 2)}" for v in others)
    )
    lines.append(f"{'controller':<11} {'brake':<10} {head_cols}" + other_cols * len(others))
    by = {(r.variant, r.controller, r.brake): r for r in summary_table(study)}
    cost = {(x.reference, x.controller, x.brake): x.cost for x in variant_contrast(study)}
    for c in study.controllers:
        for b in study.brakes:
            r = by[(head, c, b)]
            line = (
                f"{c:<11} {b:<10} {_f(r.mean_efficiency, '8.3f')} "
                f"{_f(r.worst_efficiency, '9.3f')}  {r.worst_scenario or '-':<30} "
                f"{_checks_text(r):>7}"
            )
            for v in others:
                o = by[(v, c, b)]
                line += (
                    f"  {_f(o.mean_efficiency, '8.3f')} {_checks_text(o):>7} "
                    f"{_f(cost[(v, c, b)], '5.1f')}"
                )
            lines.append(line)
    lines.append(
        f"eta: braking efficiency (demand-limited ideal / actual distance) over the "
        f"{n_straight} straight stops; checks: regulation-style checks passed / run"
    )
    for v in study.variants:
        lines.append(f"{v}: {study.variant(v).describe(study.default_road)}")
    if others:
        lines.append(
            f"cost: efficiency points {head} loses against {' / '.join(others)}, the mean over "
            "the straight stops where both stopped (negative: it gains)"
        )
    return "\n".join(lines)


def _rule(label: str, width: int) -> str:
    """``label`` centred in a rule of dashes ``width`` characters wide."""
    return f" {label} ".center(width, "-")


def _checks_text(r: SummaryRow) -> str:
    return f"{r.checks_passed}/{r.checks_run}" if r.checks_run else "-"


def _f(x: float, spec: str) -> str:
    return f"{'n/a':>{spec.split('.')[0]}}" if not math.isfinite(x) else format(x, spec)


def _contrast_sentence(x: VariantContrast) -> str:
    what = f"{x.controller} on the {_brake_name(x.brake)} brake"
    if x.n == 0:
        return f"{what}: no straight stop where both {x.variant} and {x.reference} stopped."
    verb = "costs" if x.cost >= 0 else "gains"
    checks = (
        f"; checks passed: {x.checks_passed}/{x.checks_run} {x.variant}, "
        f"{x.checks_passed_reference}/{x.checks_run_reference} {x.reference}"
        if x.checks_run or x.checks_run_reference
        else ""
    )
    return (
        f"{what}: the {x.variant} variant {verb} {abs(x.cost):.1f} points of efficiency on "
        f"average against {x.reference} (mean eta {x.mean_efficiency:.3f} against "
        f"{x.mean_efficiency_reference:.3f} over {x.n} straight stops); the largest cost is "
        f"{x.largest_cost:.1f} points on {x.largest_cost_scenario}{checks}."
    )


def _cost_words(cost: float) -> str:
    return f"a {'cost' if cost >= 0 else 'gain'} of {abs(cost):.1f} points"


def _variant_findings(study: Study) -> list[str]:
    """The headline against each other variant: what each is, the range per brake over the
    controllers, then one sentence per controller and brake."""
    out = [
        f"{v} variant{' (the headline)' if v == study.headline else ''}: "
        f"{study.variant(v).describe(study.default_road)}."
        for v in study.variants
    ]
    contrasts = variant_contrast(study)
    for ref in study.variants[1:]:
        for b in study.brakes:
            xs = [
                x
                for x in contrasts
                if x.reference == ref and x.brake == b and x.n and x.controller != "none"
            ]
            if not xs:
                continue
            lo, hi = min(xs, key=lambda x: x.cost), max(xs, key=lambda x: x.cost)
            out.append(
                f"{_brake_name(b)} brake, every ABS controller: against {ref}, the "
                f"{study.headline} variant's mean efficiency over the straight stops ranges "
                f"from {_cost_words(lo.cost)} ({lo.controller}) to {_cost_words(hi.cost)} "
                f"({hi.controller})."
            )
        out += [_contrast_sentence(x) for x in contrasts if x.reference == ref]
    return out


def findings(study: Study) -> dict[str, list[str]]:
    """The report's findings as sentences, by section, each computed from the rows: the best
    controller per scenario and MR against hydraulic in the headline variant, the headline
    against the other variants, and every failed check of every variant."""
    head = study.headline
    bests = best_per_scenario(study)
    best = [
        f"{b.scenario}, {b.brake} brake: {b.controller} (eta = {b.efficiency:.4f}, "
        f"{b.stopping_distance:.2f} m)"
        + (
            f", ahead of {b.runner_up} (eta = {b.runner_up_efficiency:.4f})."
            if b.runner_up
            else "."
        )
        for b in bests
    ]
    for brake in study.brakes:
        wins = [b.controller for b in bests if b.brake == brake]
        counts = sorted(((wins.count(c), c) for c in dict.fromkeys(wins)), key=lambda x: -x[0])
        tally = ", ".join(f"{c} in {n}" for n, c in counts)
        best.insert(
            study.brakes.index(brake),
            f"{brake} brake, {head} variant: the best controller is {tally} of {len(wins)} "
            "scenarios.",
        )
    contrast = []
    for c in brake_contrast(study):
        if c.n == 0:
            contrast.append(f"{c.controller}: no scenario where both brakes stopped.")
            continue
        side = "MR" if c.largest_gap > 0 else "hydraulic"
        contrast.append(
            f"{c.controller} ({head}): the MR brake stops shorter in {c.mr_shorter} of {c.n} "
            f"scenarios, the hydraulic brake in {c.hydraulic_shorter}; mean efficiency MR "
            f"{c.mean_efficiency_mr:.3f} against hydraulic {c.mean_efficiency_hydraulic:.3f}; "
            f"the largest difference is on {c.largest_gap_scenario}, where the {side} brake "
            f"stops {abs(c.largest_gap):.2f} m shorter."
        )
    fails = failed_checks(study)
    failed = [
        f"{f.variant}: {f.controller}, {f.brake} brake, {f.scenario}: check {f.check} failed "
        f"({f.reason})."
        for f in fails
    ]
    tallies = []
    for v in study.variants:
        n_run = sum(1 for r in rows_of(study, v) for c in CHECKS if r[f"check_{c}"] is not None)
        n_fail = sum(1 for f in fails if f.variant == v)
        if n_run:
            tallies.append(f"{n_fail} of {n_run} regulation-style checks failed in {v}")
    if not tallies:
        failed = ["No regulation-style check was run (quick set)."]
    else:
        failed.insert(0, "; ".join(tallies) + (":" if fails else "."))
    out = {
        "best controller per scenario": best,
        "MR against hydraulic": contrast,
    }
    if len(study.variants) > 1:
        out[f"{head} against {', '.join(study.variants[1:])}"] = _variant_findings(study)
    protection = _protection_findings(study)
    if protection:
        out["pitch protection"] = protection
    out["failed checks"] = failed
    return out


def _protection_findings(study: Study) -> list[str]:
    """What pitch protection costs in the headline variant: every stop run with
    ``pitch_protection="off"`` against its twin (same road, speed and changes, the default
    protection), per controller and brake: the longer stop and the rear lift it prevents."""
    out = []
    for off in (s for s in study.scenarios if s.kwargs.get("pitch_protection") == "off"):
        same = (off.road, off.speed, off.road_after, off.jump_speed)
        twin = next(
            (
                t
                for t in study.scenarios
                if not t.kwargs and (t.road, t.speed, t.road_after, t.jump_speed) == same
            ),
            None,
        )
        if twin is None:
            continue
        for c in study.controllers:
            for b in study.brakes:
                r_on, r_off = study.row(c, b, twin.name), study.row(c, b, off.name)
                d_on, d_off = r_on.get("stopping_distance"), r_off.get("stopping_distance")
                if r_on["status"] != "stopped" or not d_on or not d_off:
                    continue
                lift_on, lift_off = r_on["rear_lift_time"], r_off["rear_lift_time"]
                head = f"{c}, {b} brake, {twin.name}: with pitch protection {d_on:.2f} m"
                if r_off["status"] != "stopped":
                    out.append(f"{head}; without it the run ends {r_off['status']}.")
                    continue
                out.append(
                    f"{head}, {d_on - d_off:.2f} m ({100 * (d_on / d_off - 1):.1f} %) longer "
                    f"than without it; the rear is up {lift_on:.2f} s against {lift_off:.2f} s."
                )
    return out
