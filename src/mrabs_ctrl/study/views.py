"""What the study's figures show beside the stops: the designed loops (Bode) and the torque
against current of both brakes."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..analysis import BodeData, Margins, bode
from ..brake import TorqueCurve, pack_brake, pressure_command, torque_curve
from ..design.params import Design
from .scenarios import FIGURE_SPEED

__all__ = ["LoopView", "TorqueView", "bode_view", "torque_views"]


@dataclass(frozen=True)
class LoopView:
    """The designed loop ``L = C P`` of one controller on one brake, per wheel.

    Attributes
    ----------
    controller, brake, road : str
    speed : float
        Design speed [m/s].
    bode : mapping of str to BodeData
        Wheel name -> Bode data of ``L``.
    margins : Margins
        The first wheel's margins as the design record holds them.
    """

    controller: str
    brake: str
    road: str
    speed: float
    bode: Mapping[str, BodeData]
    margins: Margins


@dataclass(frozen=True)
class TorqueView:
    """One wheel's brake torque against the command current, MR and hydraulic.

    Attributes
    ----------
    wheel : str
    curve : TorqueCurve
        MR brake at the wheel speed of :data:`~.scenarios.FIGURE_SPEED`.
    hydraulic : ndarray, shape (n,)
        Static hydraulic torque ``K_p p_cmd(i)`` at ``curve.current`` [N m]
        (:func:`mrabs_ctrl.brake.pressure_command`).
    """

    wheel: str
    curve: TorqueCurve
    hydraulic: np.ndarray


def bode_view(name: str, brake: str, d: Design, rec: Any) -> LoopView:
    data = {w: bode(rec.loop(d, k)) for k, w in enumerate(rec.wheel_names)}
    return LoopView(name, brake, str(rec.road), float(rec.speed), data, rec.margins[0])


def torque_views(design: Design) -> tuple[TorqueView, ...]:
    out = []
    for w, (name, wh) in enumerate(
        zip(design.vehicle.wheel_names, design.vehicle.wheels, strict=True)
    ):
        wb = design.brakes[w]
        curve = torque_curve(wb.mr, omega=FIGURE_SPEED / wh.radius)
        bp = pack_brake(wb, "hydraulic")[None, :]
        hyd = np.array(
            [wb.hydraulic.torque_gain * pressure_command(bp, 0, float(i)) for i in curve.current]
        )
        out.append(TorqueView(name, curve, hyd))
    return tuple(out)
