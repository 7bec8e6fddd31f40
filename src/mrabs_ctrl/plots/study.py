"""Figures of the MR-vs-hydraulic study (:func:`mrabs_ctrl.study.run_study`). Figures only:
every number comes from the :class:`~mrabs_ctrl.study.Study`.

The time series of the source study's views (slip, brake torque, stopping distance, vehicle
and wheel speed) come as an overlay of the controllers, one panel per brake
(:func:`controllers_figure`), and as MR against hydraulic for one controller
(:func:`brakes_figure`); with the torque-current curves (:func:`torque_current_figure`),
the efficiency heat map (:func:`efficiency_heatmap_figure`) and the headline variant's
efficiency against another variant's per straight stop (:func:`variants_figure`). The time
series and the heat map show the headline variant (``study.variants[0]``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..simulate import SimResult
    from ..study import Study
    from ..study.findings import Pair, VariantContrast

__all__ = [
    "VIEWS",
    "brakes_figure",
    "controllers_figure",
    "efficiency_heatmap_figure",
    "efficiency_matrix",
    "torque_current_figure",
    "variants_figure",
]

VIEWS: dict[str, str] = {
    "slip": "slip λ [-]",
    "torque": "brake torque $T_b$ [N m]",
    "distance": "distance travelled $s$ [m]",
    "speed": "speed [m/s] (solid: vehicle $v$, dashed: wheel $ωR$)",
}
"""The time-series views by key, with their y label."""


def _draw(ax: Axes, view: str, res: SimResult, colour: str, label: str, wheel: int) -> None:
    if view == "slip":
        ax.plot(res.t, res.slip[:, wheel], color=colour, lw=1.0, label=label)
        ax.plot(res.t, res.slip_ref[:, wheel], color=colour, lw=0.6, ls=":")
    elif view == "torque":
        ax.plot(res.t, res.T_b[:, wheel], color=colour, lw=1.0, label=label)
    elif view == "distance":
        ax.plot(res.t, res.s, color=colour, lw=1.0, label=label)
    elif view == "speed":
        ax.plot(res.t, res.v, color=colour, lw=1.0, label=label)
        r = res.wheel_radius[wheel]
        ax.plot(res.t, res.omega[:, wheel] * r, color=colour, lw=0.8, ls="--")
    else:
        raise KeyError(f"unknown view {view!r}: choose one of {', '.join(VIEWS)}")


def _label(res: SimResult) -> str:
    m = res.metrics
    return f"{res.controller}: {m['stopping_distance']:.1f} m, η = {m['efficiency']:.3f}"


_LEGEND_LOC = {
    "slip": "center right",
    "torque": "upper right",
    "distance": "lower right",
    "speed": "upper right",
}
"""Legend corner per view: where its curves leave room (slip settles low, torque and
speeds fall towards the end, distance climbs to the top right)."""


def _finish(ax: Axes, view: str, wheel_name: str) -> None:
    ax.set_xlabel("time $t$ [s]")
    ax.set_ylabel(VIEWS[view] + (f" ({wheel_name})" if view in ("slip", "torque") else ""))
    if view == "slip":
        ax.set_ylim(-0.02, 1.02)
    ax.grid(True, alpha=0.3)
    # a fixed corner per view: "best" scans every vertex of every line (seconds per figure)
    ax.legend(fontsize="x-small", loc=_LEGEND_LOC[view])


def controllers_figure(study: Study, view: str, *, wheel: int = 0) -> Figure:
    """One view of the figure stop, every controller overlaid, one panel per brake.

    Slip references dotted; wheel speed dashed. ``wheel``: index of the wheel shown for
    slip, torque and wheel speed (0: the front or only wheel).
    """
    if view not in VIEWS:
        raise KeyError(f"unknown view {view!r}: choose one of {', '.join(VIEWS)}")
    fig = Figure(figsize=(11.0, 4.2), layout="constrained")
    axes = fig.subplots(1, len(study.brakes), sharey=True, squeeze=False)[0]
    name = "wheel"
    for ax, brake in zip(axes, study.brakes, strict=True):
        for k, c in enumerate(study.controllers):
            res = study.trace(c, brake)
            if res is not None:
                name = res.wheel_names[wheel]
                _draw(ax, view, res, f"C{k}", _label(res), wheel)
        ax.set_title(f"{brake} brake", fontsize=10)
        _finish(ax, view, name)
    fig.suptitle(
        f"{study.design}: {study.figure_scenario}, every controller ({study.headline})",
        fontsize=11,
    )
    return fig


def brakes_figure(study: Study, view: str, *, wheel: int = 0) -> Figure:
    """One view of the figure stop: the figure controller on the MR and the hydraulic brake."""
    if view not in VIEWS:
        raise KeyError(f"unknown view {view!r}: choose one of {', '.join(VIEWS)}")
    fig = Figure(figsize=(7.2, 4.2), layout="constrained")
    ax = fig.add_subplot()
    name = "wheel"
    for k, brake in enumerate(study.brakes):
        res = study.trace(study.figure_controller, brake)
        if res is not None:
            name = res.wheel_names[wheel]
            _draw(ax, view, res, f"C{k}", f"{brake} brake, " + _label(res), wheel)
    _finish(ax, view, name)
    ax.set_title(
        f"{study.design}: {study.figure_scenario}, {study.figure_controller}, MR vs hydraulic "
        f"({study.headline})",
        fontsize=10,
    )
    return fig


def torque_current_figure(study: Study) -> Figure:
    """Brake torque against the command current per wheel: the MR brake (total, at the figure
    stop's initial wheel speed) and the hydraulic brake's static torque."""
    fig = Figure(figsize=(6.8, 4.4), layout="constrained")
    ax = fig.add_subplot()
    for k, tv in enumerate(study.torque):
        c = tv.curve
        ax.plot(
            c.current,
            c.torque,
            color=f"C{k}",
            lw=2.0,
            label=f"{tv.wheel}: MR (ω = {c.omega:.0f} rad/s)",
        )
        ax.plot(c.current, tv.hydraulic, color=f"C{k}", ls="--", label=f"{tv.wheel}: hydraulic")
    ax.set_xlabel("command current $i$ [A]")
    ax.set_ylabel("brake torque [N m]")
    ax.set_xlim(left=0.0)
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(f"{study.design}: brake torque against command current", fontsize=10)
    return fig


def efficiency_matrix(study: Study, brake: str, variant: str | None = None) -> np.ndarray:
    """Efficiency per controller (rows) and scenario (columns) on ``brake`` in ``variant``
    (default: the headline; NaN: no stop)."""
    v = study.headline if variant is None else variant
    cell: Mapping[tuple[str, str], float] = {
        (r["controller"], r["scenario"]): r["efficiency"] if r["status"] == "stopped" else np.nan
        for r in study.rows
        if r["brake"] == brake and r["variant"] == v
    }
    return np.array(
        [[cell[(c, s.name)] for s in study.scenarios] for c in study.controllers], dtype=float
    )


def efficiency_heatmap_figure(study: Study) -> Figure:
    """Braking efficiency, controllers down and scenarios across, one panel per brake."""
    n_s = len(study.scenarios)
    fig = Figure(
        figsize=(max(7.0, 0.42 * n_s + 3.0), 2.2 + 1.1 * len(study.controllers)),
        layout="constrained",
    )
    axes = fig.subplots(len(study.brakes), 1, squeeze=False)[:, 0]
    im = None
    for ax, brake in zip(axes, study.brakes, strict=True):
        m = efficiency_matrix(study, brake)
        im = ax.imshow(m, vmin=0.5, vmax=1.0, cmap="viridis", aspect="auto")
        for (i, j), x in np.ndenumerate(m):
            text = "n/a" if not np.isfinite(x) else f"{x:.2f}"
            ax.text(
                j,
                i,
                text,
                ha="center",
                va="center",
                fontsize=6,
                color="w" if np.isfinite(x) and x < 0.8 else "k",
            )
        ax.set_yticks(range(len(study.controllers)), study.controllers)
        ax.set_xticks(range(n_s), [s.name for s in study.scenarios], rotation=90, fontsize=7)
        ax.set_title(f"{brake} brake", fontsize=10)
    if im is not None:
        fig.colorbar(im, ax=list(axes), label="braking efficiency η [-]", shrink=0.8)
    fig.suptitle(
        f"{study.design}: braking efficiency per controller and scenario ({study.headline})",
        fontsize=11,
    )
    return fig


_MARKERS = "osD^vP*X"
"""Marker per controller in :func:`variants_figure` (cycled)."""


def variants_figure(
    study: Study,
    reference: str,
    pairs: Sequence[Pair],
    contrasts: Sequence[VariantContrast],
) -> Figure:
    """The headline variant against ``reference``, one column per brake.

    Top: the headline's braking efficiency (y) against ``reference``'s (x) for every straight
    stop, a colour and marker per controller (below the diagonal the headline is worse; large
    open markers: each controller's mean over the stops where both stopped). Bottom: those
    means as paired bars per controller, labelled with the cost in efficiency points.

    ``pairs`` and ``contrasts``: :func:`~mrabs_ctrl.study.findings.variant_pairs` and
    :func:`~mrabs_ctrl.study.findings.variant_contrast` of the study.
    """
    head = study.headline
    means = {(x.controller, x.brake): x for x in contrasts if x.reference == reference}
    fig = Figure(figsize=(11.0, 8.6), layout="constrained")
    grid = fig.subplots(
        2, len(study.brakes), squeeze=False, gridspec_kw={"height_ratios": (1.6, 1.0)}
    )
    finite = [e for p in pairs for e in (p.efficiency, p.efficiency_reference) if np.isfinite(e)]
    lo = min([*finite, 0.9]) - 0.02
    n_c = len(study.controllers)
    for col, brake in enumerate(study.brakes):
        ax, bars = grid[0, col], grid[1, col]
        ax.plot([lo, 1.0], [lo, 1.0], color="0.5", lw=0.8, ls="--", label="equal")
        for k, c in enumerate(study.controllers):
            mine = [p for p in pairs if p.controller == c and p.brake == brake]
            x = np.array([p.efficiency_reference for p in mine], dtype=float)
            y = np.array([p.efficiency for p in mine], dtype=float)
            m = _MARKERS[k % len(_MARKERS)]
            mean = means[(c, brake)]
            ax.scatter(x, y, s=14, color=f"C{k}", marker=m, alpha=0.75, lw=0)
            ax.scatter(
                [mean.mean_efficiency_reference],
                [mean.mean_efficiency],
                s=90,
                facecolors="none",
                edgecolors=f"C{k}",
                marker=m,
                lw=1.5,
                label=c,
            )
        ax.set_xlim(lo, 1.005)
        ax.set_ylim(lo, 1.005)
        ax.set_xlabel(f"efficiency η, {reference} [-]")
        ax.set_ylabel(f"efficiency η, {head} [-]")
        ax.set_title(f"{brake} brake, every straight stop", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small", loc="upper left")
        xs = np.arange(n_c)
        a = np.array([means[(c, brake)].mean_efficiency for c in study.controllers])
        r = np.array([means[(c, brake)].mean_efficiency_reference for c in study.controllers])
        bars.bar(xs - 0.2, a, width=0.4, color="C0", label=head)
        bars.bar(xs + 0.2, r, width=0.4, color="0.6", label=reference)
        for k, c in enumerate(study.controllers):
            cost = means[(c, brake)].cost
            text = "n/a" if not np.isfinite(cost) else f"{cost:.1f}"
            top = np.nanmax([a[k], r[k], 0.0])
            bars.text(k, top + 0.01, text, ha="center", va="bottom", fontsize=7)
        bars.set_xticks(xs, study.controllers, fontsize=8)
        bars.set_ylim(max(0.0, lo - 0.05), 1.12)
        bars.set_ylabel("mean η, straight stops [-]")
        bars.set_title(f"{brake} brake: mean η (labels: cost in points)", fontsize=10)
        bars.grid(True, axis="y", alpha=0.3)
        bars.legend(fontsize="x-small", loc="upper right", ncol=2)
    fig.suptitle(f"{study.design}: {head} against {reference}", fontsize=11)
    return fig
