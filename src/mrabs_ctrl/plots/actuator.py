"""Figure of the actuator sweep (:func:`mrabs_ctrl.compare.actuator_sweep`). Figures only."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from ..compare import ActuatorSweep

__all__ = ["actuator_sweep_figure"]

_EDDY_STYLE = {"solid": ("-", "o", "solid steel"), "none": ("-.", "^", "no eddy")}
"""Line style, marker and label per eddy model of the swept steel."""


def actuator_sweep_figure(
    sweep: ActuatorSweep | Sequence[ActuatorSweep], title: str | None = None
) -> Figure:
    """Efficiency, rise time and field torque against the swept MR-brake quantity.

    Top: braking efficiency [-] per controller and sweep (solid steel: solid lines and
    circles; no eddy currents: dash-dot lines and triangles; gaps where the design was
    rejected, marked "rejected", or the controller refused it) with the same controller
    on the hydraulic brake as a dashed line. Middle: the coil's 10-90 % rise time at full
    supply [ms] per wheel and sweep. Bottom: field torque at ``i_max`` [N m] per wheel (of
    the first sweep) with the torque that locks the wheel at the dry-asphalt friction peak
    (dotted). The shared x axis is logarithmic when the values span a factor of 8 or more,
    with a tick at each value; the legends stand to the right of the panels.

    Parameters
    ----------
    sweep : ActuatorSweep or sequence of ActuatorSweep
        One sweep, or several of the same design, quantity, controllers and road (e.g. one
        per eddy model); the hydraulic reference is drawn once, from the first.
    title : str, optional
        Figure title (default: design, road and speed).

    Returns
    -------
    matplotlib.figure.Figure
        Not registered with pyplot; save it with ``fig.savefig``.

    Raises
    ------
    ValueError
        No sweep, or sweeps of different designs, quantities, controllers or roads.
    """
    sweeps = (sweep,) if isinstance(sweep, ActuatorSweep) else tuple(sweep)
    if not sweeps:
        raise ValueError("actuator_sweep_figure needs at least one sweep")
    first = sweeps[0]
    key = (first.design, first.quantity, first.controllers, first.road, first.wheels)
    if any((s.design, s.quantity, s.controllers, s.road, s.wheels) != key for s in sweeps):
        raise ValueError("the sweeps of one figure must share design, quantity, controllers, road")
    many = len(sweeps) > 1
    fig = Figure(figsize=(8.4, 7.5), layout="constrained")
    ax_eff, ax_rise, ax_t = fig.subplots(3, 1, sharex=True, height_ratios=(2.0, 1.2, 1.0))
    for k, c in enumerate(first.controllers):
        colour = f"C{k}"
        for s in sweeps:
            ls, mk, what = _EDDY_STYLE.get(s.eddy, ("-", "o", s.eddy))
            label = f"{c} (MR, {what})" if many else f"{c} (MR)"
            x = np.asarray(s.values, dtype=float)
            ax_eff.plot(x, s.mr[c]["efficiency"], color=colour, ls=ls, marker=mk, label=label)
        ref = first.hydraulic[c]["efficiency"]
        if np.isfinite(ref):
            ax_eff.axhline(ref, color=colour, ls="--", lw=1.2, label=f"{c} (hydraulic)")
    for x, msg in zip(first.values, first.rejected, strict=True):
        if msg is not None:  # the design loader rejected this value: no stop
            ax_eff.annotate("rejected", (x, 0.02), xycoords=("data", "axes fraction"),
                            rotation=90, ha="center", va="bottom", fontsize="x-small",
                            color="0.4")  # fmt: skip
    ax_eff.set_ylabel("braking efficiency η [-]")
    ax_eff.grid(True, alpha=0.3)
    ax_eff.legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    for k, w in enumerate(first.wheels):
        colour = f"C{k}"
        for s in sweeps:
            ls, mk, what = _EDDY_STYLE.get(s.eddy, ("-", "o", s.eddy))
            rise = 1e3 * np.asarray(s.brake[w]["rise_time"], dtype=float)
            x = np.asarray(s.values, dtype=float)
            ax_rise.plot(x, rise, color=colour, ls=ls, marker=mk, label=f"{w}, {what}")
        t_h = first.brake[w]["field_torque_max"]
        x = np.asarray(first.values, dtype=float)
        ax_t.plot(x, t_h, color=colour, marker="s", label=f"{w}: field torque at i_max")
        ax_t.axhline(first.lock_torque[w], color=colour, ls=":", label=f"{w}: lock torque")
    ax_rise.set_ylabel("coil rise time 10-90 % [ms]")
    ax_rise.set_ylim(bottom=0.0)
    ax_rise.grid(True, alpha=0.3)
    ax_rise.legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    xs = np.asarray(first.values, dtype=float)
    if xs.min() > 0.0 and xs.max() >= 8.0 * xs.min():  # e.g. supply 12-200 V
        ax_t.set_xscale("log")
    ax_t.set_xticks(xs, [f"{x:g}" for x in xs], minor=False)
    ax_t.set_xticks([], minor=True)
    ax_t.set_xlabel(f"{first.quantity} [{first.unit}]")
    ax_t.set_ylabel("torque [N m]")
    ax_t.set_ylim(0.0, 1.15 * ax_t.get_ylim()[1])
    ax_t.grid(True, alpha=0.3)
    ax_t.legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.suptitle(
        title
        if title is not None
        else f"{first.design}: {first.road}, {first.speed * 3.6:.0f} km/h, MR vs hydraulic"
    )
    return fig
