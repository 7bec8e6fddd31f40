"""The study's headline variant against the others, computed from the rows (the
side-by-side of the report and the terminal, and the data of its figure).

- :func:`variant_pairs`: every straight stop of every controller and brake, the headline's
  efficiency and the reference variant's;
- :func:`variant_contrast`: per reference variant, controller and brake, what the headline
  costs in efficiency over the straight stops where both stopped (mean and largest, in
  points) and the checks passed in each.

The row helpers here (:func:`stopped`, :func:`rows_of`, :func:`straight_stops`) are shared
with :mod:`.findings`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .run import Study
from .scenarios import CHECKS

__all__ = [
    "POINTS",
    "Pair",
    "VariantContrast",
    "rows_of",
    "stopped",
    "straight_stops",
    "variant_contrast",
    "variant_pairs",
]

POINTS = 100.0
"""Efficiency points per unit of efficiency (a cost of 0.026 is 2.6 points)."""


def stopped(r: dict[str, Any]) -> bool:
    return r["status"] == "stopped" and math.isfinite(r["efficiency"])


def rows_of(study: Study, variant: str | None) -> list[dict[str, Any]]:
    """The rows of one variant (None: the headline)."""
    v = study.headline if variant is None else variant
    return [r for r in study.rows if r["variant"] == v]


def straight_stops(study: Study) -> list[str]:
    """Names of the straight stops (one road, no extra options), in the set's order."""
    return [
        s.name
        for s in study.scenarios
        if s.name.startswith("straight_") and s.road_after is None and not s.kwargs
    ]


@dataclass(frozen=True)
class Pair:
    """One straight stop of one controller on one brake in two variants."""

    controller: str
    brake: str
    scenario: str
    road: str
    speed: float  # initial speed [m/s]
    efficiency: float  # in the headline variant (NaN: it did not stop)
    efficiency_reference: float  # in the reference variant (NaN: it did not stop)


def variant_pairs(study: Study, reference: str) -> list[Pair]:
    """Every straight stop of every controller and brake: the headline variant's efficiency
    and ``reference``'s, controller-major, then brake, then the set's order."""
    out = []
    for c in study.controllers:
        for b in study.brakes:
            for s in straight_stops(study):
                a, r = study.row(c, b, s), study.row(c, b, s, reference)
                out.append(
                    Pair(
                        c,
                        b,
                        s,
                        a["road"],
                        a["speed"],
                        a["efficiency"] if stopped(a) else math.nan,
                        r["efficiency"] if stopped(r) else math.nan,
                    )
                )
    return out


@dataclass(frozen=True)
class VariantContrast:
    """The headline variant against a reference variant, one controller on one brake."""

    variant: str
    reference: str
    controller: str
    brake: str
    n: int  # straight stops where both stopped
    mean_efficiency: float  # over those stops, headline variant
    mean_efficiency_reference: float
    cost: float  # mean of reference minus headline efficiency [points] (> 0: it costs)
    largest_cost_scenario: str | None
    largest_cost: float  # [points]
    checks_passed: int
    checks_run: int
    checks_passed_reference: int
    checks_run_reference: int


def _checks(rows: list[dict[str, Any]]) -> tuple[int, int]:
    done = [r[f"check_{k}"] for r in rows for k in CHECKS if r[f"check_{k}"] is not None]
    return sum(1 for x in done if x), len(done)


def variant_contrast(study: Study) -> list[VariantContrast]:
    """Per other variant (reference), controller and brake: what the headline variant costs
    in efficiency over the straight stops where both stopped (mean and largest, in points),
    and the checks passed in each over the scenarios both ran."""
    out = []
    head = study.headline
    for ref in study.variants[1:]:
        pairs = variant_pairs(study, ref)
        for c in study.controllers:
            for b in study.brakes:
                ok = [
                    p
                    for p in pairs
                    if (p.controller, p.brake) == (c, b)
                    and math.isfinite(p.efficiency)
                    and math.isfinite(p.efficiency_reference)
                ]
                costs = [(POINTS * (p.efficiency_reference - p.efficiency), p.scenario) for p in ok]
                big = max(costs, key=lambda x: x[0]) if costs else (math.nan, None)
                mine = [r for r in rows_of(study, head) if (r["controller"], r["brake"]) == (c, b)]
                theirs = [r for r in rows_of(study, ref) if (r["controller"], r["brake"]) == (c, b)]
                n = len(ok)
                out.append(
                    VariantContrast(
                        head,
                        ref,
                        c,
                        b,
                        n,
                        sum(p.efficiency for p in ok) / n if n else math.nan,
                        sum(p.efficiency_reference for p in ok) / n if n else math.nan,
                        sum(x for x, _ in costs) / n if n else math.nan,
                        big[1],
                        big[0],
                        *_checks(mine),
                        *_checks(theirs),
                    )
                )
    return out
