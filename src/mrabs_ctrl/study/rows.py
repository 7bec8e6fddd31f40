"""The study's rows: one flat record per stop (identifiers, every metric, a pass/fail column
per check), the same keys in the same order for every row."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..design.params import Design
from ..simulate import SimResult
from .scenarios import CHECKS, StudyScenario

__all__ = ["ID_KEYS", "study_row", "uniform_rows"]

ID_KEYS = ("variant", "controller", "brake", "scenario", "road", "road_after", "speed", "status")
"""The identifying columns, first in every row."""


def _plain(x: Any) -> Any:
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x)
    return x


def study_row(
    design: Design,
    variant: str,
    name: str,
    brake: str,
    scen: StudyScenario,
    res: SimResult | str,
) -> dict[str, Any]:
    """One study row from a stop, or from a refusal / failure message (a str)."""
    row: dict[str, Any] = {
        "variant": variant,
        "controller": name,
        "brake": brake,
        "scenario": scen.name,
        "road": scen.road,
        "road_after": scen.road_after,
        "speed": float(scen.speed),
    }
    if isinstance(res, str):
        row["status"] = "refused"
        row["note"] = res
        metrics: Mapping[str, Any] = {}
    else:
        metrics = res.metrics
        row["status"] = res.status
        for k, v in metrics.items():
            if k not in ("per_wheel", "status", "note"):
                row[k] = _plain(v)
        row["note"] = metrics.get("note")
        row["locked_wheels"] = " ".join(
            w for w, pw in metrics["per_wheel"].items() if pw["lock_time"] > 0.0
        )
    for c in CHECKS:
        applies = c in scen.checks
        row[f"check_{c}"] = (
            (bool(CHECKS[c].passes(metrics, design)) if metrics else False) if applies else None
        )
    return row


def uniform_rows(rows: list[dict[str, Any]]) -> tuple[dict[str, Any], ...]:
    """Every row with the same keys in the same order (a refused cell's metrics NaN)."""
    keys: dict[str, None] = {}
    for r in rows:
        keys.update(dict.fromkeys(r))
    order = [k for k in ID_KEYS if k in keys]
    tail = ("note", "locked_wheels")
    order += [k for k in keys if k not in order and k not in tail and not k.startswith("check_")]
    order += [k for k in tail if k in keys] + [f"check_{c}" for c in CHECKS]
    return tuple({k: r.get(k, math.nan) for k in order} for r in rows)
