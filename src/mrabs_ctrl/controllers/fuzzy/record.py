"""The fuzzy design record: scaling gains per wheel, the rule table, the file schema.

:class:`FuzzyDesign` declares its design-file keys once (read and written by
:mod:`mrabs_ctrl.controllers.designfile`) and builds its controller around the cached
surface (:func:`fuzzy_from_design`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import control
import numpy as np

from ...analysis.loops import Margins
from ...design.params import Design
from ...errors import DesignError
from ...linear.wheel_plant import wheel_plant
from ..defaults import DELAY_ORDER, SAMPLE_TIME
from ..margin_check import MARGIN_REPORT
from ..protocol import Controller
from ..schema import DesignRecord, Key
from .actuator import lead_table
from .cache import load_surface
from .kernel import fuzzy_controller
from .rules import RULE_TABLE, rule_table_from_rows, rule_table_to_rows
from .surface import DEFAULT_N_GRID, FuzzySurface

__all__ = ["DEFAULT_ENGAGE", "FuzzyDesign", "fuzzy_from_design"]

DEFAULT_ENGAGE = 0.5
"""Engagement threshold of the fuzzy controller, fraction of the slip reference [-]: earlier
than the PID's 0.8 (:data:`mrabs_ctrl.controllers.defaults.DEFAULT_ENGAGE`), because the
fuzzy command's rate is bounded by ``Ku`` and a later engagement lets the slip overshoot
further (motorcycle, wet asphalt, reference 0.118: peak slip 0.20 engaging at 0.8, 0.155 at
0.5)."""


@dataclass(frozen=True)
class FuzzyDesign(DesignRecord):
    """A tuned fuzzy controller: scaling gains per wheel, the rule table and the design point.

    Attributes
    ----------
    design_name, road : str
    wheel_names : tuple of str
    speed : float
        Design speed = ``Ku`` schedule reference [m/s].
    slip_ref : tuple of float
        Design slip per wheel [-].
    crossover : tuple of float
        Small-signal crossover per wheel [rad/s] (each wheel's fastest that meets the
        margin floor, :func:`~mrabs_ctrl.controllers.fuzzy.design_fuzzy`).
    integral_ratio : tuple of float
        ``alpha_f`` per wheel: the small-signal PI's integral zero at ``w_c / alpha_f`` [-].
    ke : tuple of float
        [1/slip].
    kde : tuple of float
        [s/slip].
    ku : tuple of float
        [A/s].
    k_p, k_i : tuple of float
        Small-signal PI gains [A], [A/s] per unit slip.
    brake_gain : tuple of float
        ``dT_H/di`` at the design point [N m/A].
    current : tuple of float
        Equilibrium coil current per wheel at the design point [A].
    lead_time : tuple of float
        ``T_a`` per wheel: the actuator lag at ``current``, by which the command leads the
        fuzzy law's integrated current [s] (:func:`~.actuator.lead_time`); the controller
        follows the coil's lag over the current range (:func:`~.actuator.lead_table`).
    slopes : (float, float)
        ``(s_e, s_de)`` of the surface at the origin [-].
    rule_table : tuple of tuple of int
        7 x 7 term indices.
    n_grid : int
        Surface grid points per axis.
    engage : float
        Engagement threshold [-].
    margins : tuple of Margins
        Of the small-signal loop at the design point.
    """

    kind: ClassVar[str] = "fuzzy"
    HEAD: ClassVar[dict[str, Key]] = {
        "speed": Key("design speed, schedule reference [m/s]", bounds="> 0"),
        "engage": Key("engage at this fraction of slip_ref [-]", bounds="in [0, 1]"),
        "n_grid": Key("surface grid points per axis [-]", "int", ">= 2"),
        "surface_slopes": Key("dF/de_n, dF/dde_n at the origin [-]", "pair", "> 0", attr="slopes"),
        "rule_table": Key(
            "rows e = NB..PB, columns de = NB..PB",
            "custom",
            parse=rule_table_from_rows,
            dump=rule_table_to_rows,
        ),
    }
    WHEEL: ClassVar[dict[str, Key]] = {
        "slip_ref": Key("design slip reference [-]", bounds="in (0, 1)"),
        "crossover": Key("small-signal loop crossover [rad/s]", bounds="> 0"),
        "integral_ratio": Key("PI integral zero at crossover / this [-]", bounds="> 0"),
        "ke": Key("error scaling [1/slip]", bounds="> 0"),
        "kde": Key("error-rate scaling [s/slip]", bounds="> 0"),
        "ku": Key("command-rate scaling [A/s]", bounds="> 0"),
        "k_p": Key("small-signal proportional [A per unit slip]", bounds="> 0"),
        "k_i": Key("small-signal integral [A/s per unit slip]", bounds="> 0"),
        "brake_gain": Key("dT_H/di at the design point [N m/A]", bounds="> 0"),
        "current": Key("equilibrium coil current at the design point [A]", bounds=">= 0"),
        "lead_time": Key("actuator lag the command leads by, at current [s]", bounds=">= 0"),
    }
    REPORTS: ClassVar = {"margins": replace(MARGIN_REPORT, required=False)}

    design_name: str
    road: str
    wheel_names: tuple[str, ...]
    speed: float
    slip_ref: tuple[float, ...]
    crossover: tuple[float, ...]
    integral_ratio: tuple[float, ...]
    ke: tuple[float, ...]
    kde: tuple[float, ...]
    ku: tuple[float, ...]
    k_p: tuple[float, ...]
    k_i: tuple[float, ...]
    brake_gain: tuple[float, ...]
    current: tuple[float, ...]
    lead_time: tuple[float, ...]
    slopes: tuple[float, float]
    rule_table: tuple[tuple[int, ...], ...] = RULE_TABLE
    n_grid: int = DEFAULT_N_GRID
    engage: float = DEFAULT_ENGAGE
    margins: tuple[Margins, ...] = field(default=())

    def loop(
        self,
        design: Design,
        wheel: int = 0,
        *,
        sample_time: float = SAMPLE_TIME,
        delay_order: int = DELAY_ORDER,
    ) -> Any:
        """Small-signal loop ``(K_P + K_I / s)(1 + T_a s) P(s)`` at the design point."""
        pl = wheel_plant(
            design,
            wheel,
            speed=self.speed,
            slip=self.slip_ref[wheel],
            road=self.road,
            delay=0.5 * sample_time,
            delay_order=delay_order,
        )
        s = control.tf("s")
        lead = 1.0 + self.lead_time[wheel] * s
        return (self.k_p[wheel] + self.k_i[wheel] / s) * lead * pl.tf

    def controller(self, design: Design) -> Controller:
        """The :class:`Controller` of this design for ``design`` (:func:`fuzzy_from_design`)."""
        return fuzzy_from_design(design, self)


def fuzzy_from_design(
    design: Design, rec: FuzzyDesign, surface: FuzzySurface | None = None
) -> Controller:
    """Build the :class:`Controller` of a :class:`FuzzyDesign` for ``design``."""
    n = design.vehicle.n_wheels
    if len(rec.ke) != n:
        raise DesignError(
            "fuzzy",
            "wheels",
            f"the fuzzy design has {len(rec.ke)} wheels, design {design.name!r} has {n}",
        )
    surf = load_surface(rec.rule_table, rec.n_grid) if surface is None else surface
    ctl = fuzzy_controller(
        surf,
        rec.ke,
        rec.kde,
        rec.ku,
        n_wheels=n,
        v_ref=rec.speed,
        engage=rec.engage,
        lead=np.array([lead_table(design, w, rec.current[w], rec.lead_time[w]) for w in range(n)]),
        lead_top=[float(design.brakes[w].mr.driver.i_max) for w in range(n)],
    )
    info = dict(ctl.info)
    info.update(rec.as_dict())
    return Controller("fuzzy", ctl.gains, ctl.initial_state, ctl.kernel, info)
