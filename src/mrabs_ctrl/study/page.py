"""The study's ``report.html``: one self-contained page (standard library only).

Figures are embedded as ``data:image/png;base64`` URIs and the style sheet is inline, so
the file references nothing outside itself but in-page anchors; every text is escaped with
:func:`html.escape`.
"""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Mapping, Sequence
from typing import Any

from .findings import POINTS, findings, summary_table, variant_contrast, variant_pairs
from .run import Study
from .scenarios import CHECKS, DESIGN_ROAD_REF, KMH

__all__ = ["TABLE_KEYS", "report_html"]

TABLE_KEYS: tuple[str, ...] = (
    "variant",
    "controller",
    "brake",
    "scenario",
    "status",
    "stopping_distance",
    "efficiency",
    "efficiency_instant",
    "adhesion_utilisation",
    "lock_time",
    "slip_rms",
    "peak_current",
    "max_pitch",
    "speed_estimate_rms",
)
"""Columns of the page's results table (every column is in results.csv / results.json)."""

_STYLE = """
body { font-family: sans-serif; margin: 2em auto; max-width: 78em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: right; }
th { background: #eee; } td.l, th.l { text-align: left; }
td.fail { background: #fbd; } td.pass { background: #dfd; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.85em; color: #555; }
"""


def _e(x: Any) -> str:
    return html.escape(str(x), quote=True)


def _cell(x: Any) -> str:
    if x is None:
        return '<td class="l"></td>'
    if isinstance(x, bool):
        return f'<td class="{"pass" if x else "fail"}">{"pass" if x else "FAIL"}</td>'
    if isinstance(x, float):
        return "<td>n/a</td>" if not math.isfinite(x) else f"<td>{x:.4g}</td>"
    if isinstance(x, int):
        return f"<td>{x}</td>"
    return f'<td class="l">{_e(x)}</td>'


def _table(head: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    out = ["<table>", "<tr>" + "".join(f'<th class="l">{_e(h)}</th>' for h in head) + "</tr>"]
    out += ["<tr>" + "".join(_cell(x) for x in r) + "</tr>" for r in rows]
    out.append("</table>")
    return "\n".join(out)


def _summary(s: Mapping[str, Any]) -> str:
    scalars = [(k, v) for k, v in s.items() if not isinstance(v, (Mapping, list))]
    parts = [_table(("quantity", "value (SI)"), scalars)]
    for key in ("surfaces", "wheels"):
        sub = s.get(key)
        if isinstance(sub, Mapping) and sub:
            cols = list(next(iter(sub.values())))
            parts.append(f"<h3>{_e(key)}</h3>")
            parts.append(
                _table(["name", *cols], [[n, *(v[c] for c in cols)] for n, v in sub.items()])
            )
    return "\n".join(parts)


def _figures(figures: Mapping[str, bytes], captions: Mapping[str, str]) -> str:
    out = []
    for name, png in figures.items():
        data = base64.b64encode(png).decode("ascii")
        out.append(
            f'<figure id="fig-{_e(name)}"><img alt="{_e(name)}" '
            f'src="data:image/png;base64,{data}"><figcaption>{_e(name)}.png: '
            f"{_e(captions.get(name, ''))}</figcaption></figure>"
        )
    return "\n".join(out)


def _variants(study: Study) -> str:
    rows = []
    for v in study.variants:
        d = study.variant(v)
        rows.append(
            (
                v + (" (headline)" if v == study.headline else ""),
                d.sensing,
                _reference_text(d.slip_ref),
                study.default_road if d.design_road == "default" else "each stop's first road",
                d.purpose,
            )
        )
    return _table(
        ("variant", "sensing", "slip reference", "controllers designed on", "what for"), rows
    )


def _side_by_side(study: Study, ref: str) -> str:
    """The headline against ``ref``: per controller and brake, then per road and speed."""
    head = study.headline
    per = [
        (
            x.controller,
            x.brake,
            x.mean_efficiency,
            x.mean_efficiency_reference,
            x.cost,
            x.largest_cost,
            x.largest_cost_scenario,
            f"{x.checks_passed}/{x.checks_run}" if x.checks_run else "",
            f"{x.checks_passed_reference}/{x.checks_run_reference}"
            if x.checks_run_reference
            else "",
        )
        for x in variant_contrast(study)
        if x.reference == ref
    ]
    top = _table(
        (
            "controller",
            "brake",
            f"mean eta {head}",
            f"mean eta {ref}",
            "cost [points]",
            "largest cost [points]",
            "on",
            f"checks {head}",
            f"checks {ref}",
        ),
        per,
    )
    pairs = variant_pairs(study, ref)
    speeds = list(dict.fromkeys(p.speed for p in pairs))
    grid: dict[tuple[str, str, str], dict[float, Any]] = {}
    for p in pairs:
        grid.setdefault((p.controller, p.brake, p.road), {})[p.speed] = p
    head_cols = ["controller", "brake", "road"]
    for v in speeds:
        kmh = f"{v / KMH:.0f} km/h"
        head_cols += [f"{kmh}: {head}", f"{kmh}: {ref}", f"{kmh}: cost [points]"]
    body = []
    for (c, b, road), by_speed in grid.items():
        line: list[Any] = [c, b, road]
        for v in speeds:
            p = by_speed.get(v)
            a, r = (math.nan, math.nan) if p is None else (p.efficiency, p.efficiency_reference)
            line += [a, r, POINTS * (r - a)]
        body.append(line)
    note = (
        "<p>eta: braking efficiency over the straight stops; cost: efficiency points the "
        f"{_e(head)} variant loses against {_e(ref)} (100 × (eta {_e(ref)} − eta "
        f"{_e(head)}); negative: it gains), the mean over the straight stops where both "
        "stopped; checks: regulation-style checks passed / run in each variant.</p>"
    )
    return note + top + f"<h3>Per road and speed</h3>\n{_table(head_cols, body)}"


def report_html(
    study: Study,
    figures: Mapping[str, bytes],
    captions: Mapping[str, str],
    summary: Mapping[str, Any] | None = None,
) -> str:
    """The whole page: design summary, findings, tables and the figures (PNG bytes by name)."""
    sections: list[tuple[str, str, str]] = []
    if summary is not None:
        sections.append(("design", "Design summary", _summary(summary)))
    found = findings(study)
    body = "\n".join(
        f"<h3>{_e(title)}</h3>\n<ul>\n" + "\n".join(f"<li>{_e(t)}</li>" for t in items) + "\n</ul>"
        for title, items in found.items()
    )
    sections.append(("findings", "Findings", body))
    sections.append(("variants", "Variants", _variants(study)))
    summ = [
        (
            r.variant,
            r.controller,
            r.brake,
            r.mean_efficiency,
            r.worst_efficiency,
            r.worst_scenario,
            f"{r.checks_passed}/{r.checks_run}" if r.checks_run else "",
        )
        for r in summary_table(study)
    ]
    sections.append(
        (
            "summary",
            "Summary",
            _table(
                (
                    "variant",
                    "controller",
                    "brake",
                    "mean eta (straight stops)",
                    "worst eta",
                    "worst on",
                    "checks",
                ),
                summ,
            ),
        )
    )
    for ref in study.variants[1:]:
        sections.append((f"vs-{ref}", f"{study.headline} against {ref}", _side_by_side(study, ref)))
    checks = [(f"check_{c.name}", c.rule) for c in CHECKS.values()]
    scen = [
        (
            s.name,
            s.road,
            s.road_after,
            s.speed * 3.6,
            None if s.jump_speed is None else s.jump_speed * 3.6,
            ", ".join(s.checks),
        )
        for s in study.scenarios
    ]
    sections.append(
        (
            "scenarios",
            "Scenarios and checks",
            _table(
                (
                    "scenario",
                    "road",
                    "road after the jump",
                    "speed [km/h]",
                    "jump at [km/h]",
                    "checks",
                ),
                scen,
            )
            + _table(("column", "passes when"), checks),
        )
    )
    keys = [k for k in TABLE_KEYS if k in study.rows[0]] + [f"check_{c}" for c in CHECKS]
    sections.append(
        ("results", "Results", _table(keys, [[r[k] for k in keys] for r in study.rows]))
    )
    sections.append(("figures", "Figures", _figures(figures, captions)))
    toc = " · ".join(f'<a href="#{a}">{_e(t)}</a>' for a, t, _ in sections)
    title = f"mrabs compare: {study.design}{' (quick)' if study.quick else ''}"
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{_e(title)}</title><style>{_STYLE}</style></head><body>",
        f"<h1>{_e(title)}</h1>",
        f"<p>{len(study.rows)} stops: {len(study.variants)} variants × "
        f"{len(study.controllers)} controllers × "
        f"{len(study.brakes)} brakes × {len(study.scenarios)} scenarios. Every number is in "
        "results.csv and results.json next to this file.</p>",
        f"<nav>{toc}</nav>",
    ]
    parts += [f'<h2 id="{a}">{_e(t)}</h2>\n{b}' for a, t, b in sections]
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def _reference_text(slip_ref: Any) -> str:
    """A variant's slip reference in words (the variants table)."""
    if slip_ref is None:
        return "oracle (0.9 of the true road's peak slip)"
    if slip_ref == DESIGN_ROAD_REF:
        return "fixed: 0.9 of the design road's peak slip"
    return str(slip_ref)
