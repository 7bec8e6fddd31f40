"""The stops of the MR-vs-hydraulic study and the regulation-style checks on them.

Every scenario is one set of :func:`mrabs_ctrl.simulate.simulate` keyword arguments (the
scenario defaults otherwise), so each study row can be rerun alone with
``mrabs simulate --road R --speed V [--mu-jump ROAD@V_J --jump-by speed]``.

The set (:func:`study_scenarios`):

- **straight stops** from 50, 100 and 130 km/h on every preset road
  (:data:`~mrabs_ctrl.tyre.ROADS`);
- **UN R13-H style** (Annex 6): the adhesion utilisation ``epsilon = z_AL / k``
  (docs/model.md#metrics) of the straight stops from 50 km/h must reach
  :data:`ADHESION_MIN` of the vehicle kind (0.75 for a car, as R13-H Annex 6 asks; 0.70 for a
  motorcycle, as UN R78's ABS annex asks); and two mu-jumps, high to low and low to high
  adhesion (:data:`R13H_JUMP`: ``k_H >= 0.5`` and ``k_H / k_L >= 2`` with ``k`` the road's
  peak friction, checked by :func:`jump_pair`), passed at 50 km/h with the ABS cycling on the
  first surface, where no wheel may lock;
- **UN R78 style** (motorcycles, Annex 3, ABS tests): a stop on a high-friction surface
  (dry asphalt) from 80 km/h, a stop on a low-friction surface (peak friction <= 0.45: wet
  cobblestone, 0.38) from 60 km/h, and the transitions high to low and low to high friction
  passed at 50 km/h; no wheel may lock in any of them.

A transition is passed at the jump speed ``v_J`` = 50 km/h with the ABS cycling: the stop
starts at ``v_0 = v_J + g mu*_1 T_A`` (:data:`APPROACH_TIME` ``T_A`` = 1 s of braking at the
first road's peak friction ``mu*_1`` before the jump, more in the simulated stop, which starts
from free rolling with the driver's ramp) and the road changes when the body speed falls below
``v_J`` (``change_by="speed"``). A wheel counts as locked as the metrics count it
(``lock_time > 0``: slip above 0.9 while ABS is active); a run that pitches over or does not
stop fails every check.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..design.params import Design, G
from ..errors import InputError
from ..tyre import ROADS, get_road

__all__ = [
    "ADHESION_MIN",
    "APPROACH_TIME",
    "CHECKS",
    "EXTRA_SCENARIOS",
    "FIGURE_ROAD",
    "FIGURE_SPEED",
    "JUMP_SPEED",
    "QUICK_ROADS",
    "QUICK_SPEEDS",
    "R13H_JUMP",
    "R78_HIGH",
    "R78_LOW",
    "STRAIGHT_SPEEDS",
    "VARIANTS",
    "Check",
    "StudyScenario",
    "Variant",
    "check_variants",
    "fixed_reference",
    "jump_pair",
    "study_scenarios",
]

KMH = 1.0 / 3.6
"""One km/h in m/s."""
STRAIGHT_SPEEDS: tuple[float, ...] = (50.0 * KMH, 100.0 * KMH, 130.0 * KMH)
"""Initial speeds of the straight stops [m/s] (50, 100, 130 km/h)."""
QUICK_SPEEDS: tuple[float, ...] = (100.0 * KMH,)
"""Initial speed of the ``quick`` set [m/s]."""
QUICK_ROADS: tuple[str, ...] = ("asphalt_dry", "asphalt_wet", "snow")
"""Roads of the ``quick`` set."""
FIGURE_ROAD = "asphalt_wet"
"""Road of the time-series figures (every set has it)."""
FIGURE_SPEED = 100.0 * KMH
"""Initial speed of the time-series figures [m/s] (every set has it)."""
JUMP_SPEED = 50.0 * KMH
"""Body speed at which a mu-jump or transition happens [m/s] (R13-H, R78: 50 km/h)."""
APPROACH_TIME = 1.0
"""Braking time at the first road's peak friction before a jump [s] (sets ``v_0``)."""
ADHESION_SPEED = 50.0 * KMH
"""Initial speed of the stops the adhesion check applies to [m/s]."""
ADHESION_MIN: Mapping[str, float] = {"quarter_car": 0.75, "motorcycle": 0.70}
"""Least adhesion utilisation per vehicle kind [-] (R13-H: 0.75; R78: 0.70)."""
R13H_JUMP: tuple[str, str] = ("asphalt_dry", "snow")
"""High- and low-adhesion roads of the R13-H mu-jumps (k_H = 1.17, k_L = 0.19)."""
R78_HIGH = ("asphalt_dry", 80.0 * KMH)
"""R78 high-friction stop: road and initial speed [m/s]."""
R78_LOW = ("cobblestone_wet", 60.0 * KMH)
"""R78 low-friction stop (peak friction <= 0.45): road and initial speed [m/s]."""
R78_LOW_MU_MAX = 0.45
"""Largest peak friction of R78's low-friction surface [-]."""


@dataclass(frozen=True)
class Check:
    """A regulation-style pass/fail check on one stop's metrics.

    Attributes
    ----------
    name : str
        Column of the results (``check_<name>``).
    rule : str
        What passes, in words (the report's table of checks).
    passes : callable
        ``passes(metrics, design) -> bool``.
    """

    name: str
    rule: str
    passes: Callable[[Mapping[str, Any], Design], bool] = field(repr=False)


def _stopped(m: Mapping[str, Any]) -> bool:
    return m.get("status") == "stopped"


def _no_lock(m: Mapping[str, Any], _design: Design) -> bool:
    return _stopped(m) and float(m["lock_time"]) == 0.0


def _adhesion(m: Mapping[str, Any], design: Design) -> bool:
    eps = float(m["adhesion_utilisation"])  # NaN (no stop) compares False
    return _stopped(m) and eps >= ADHESION_MIN[design.vehicle.kind]


CHECKS: dict[str, Check] = {
    "adhesion": Check(
        "adhesion",
        "adhesion utilisation epsilon >= 0.75 (car, UN R13-H) or >= 0.70 (motorcycle, UN R78) "
        "on a straight stop from 50 km/h",
        _adhesion,
    ),
    "mu_jump": Check(
        "mu_jump",
        "UN R13-H mu-jump at 50 km/h (k_H >= 0.5, k_H/k_L >= 2): no wheel locks (lock_time = 0) "
        "and the vehicle stops",
        _no_lock,
    ),
    "r78_stop": Check(
        "r78_stop",
        "UN R78 ABS stop (high friction from 80 km/h, low friction <= 0.45 from 60 km/h): no "
        "wheel locks and the vehicle stops",
        _no_lock,
    ),
    "r78_transition": Check(
        "r78_transition",
        "UN R78 friction transition at 50 km/h (high to low, low to high): no wheel locks and "
        "the vehicle stops",
        _no_lock,
    ),
}
"""Every check by name, in the order of the results' columns."""


@dataclass(frozen=True)
class StudyScenario:
    """One stop of the study: its label, :func:`~mrabs_ctrl.simulate.simulate` options and
    the checks that apply to it.

    Attributes
    ----------
    name : str
        Unique label (``straight_100_asphalt_wet``, ``r13h_high_low``, ...).
    road : str
        Road at the start.
    speed : float
        Initial speed [m/s].
    road_after : str or None
        Road after the jump (None: one road).
    jump_speed : float or None
        Body speed at which the road changes [m/s].
    checks : tuple of str
        Keys of :data:`CHECKS`.
    kwargs : mapping of str to any
        Further :func:`~mrabs_ctrl.simulate.simulate` keyword arguments of this stop, passed
        as they are (they win over the variant's, e.g. ``{"pitch_protection": "off"}``).
    """

    name: str
    road: str
    speed: float
    road_after: str | None = None
    jump_speed: float | None = None
    checks: tuple[str, ...] = ()
    kwargs: Mapping[str, Any] = field(default_factory=dict, hash=False)

    def options(
        self, variant: Variant | None = None, design: Design | None = None
    ) -> dict[str, Any]:
        """Keyword arguments of :func:`~mrabs_ctrl.simulate.simulate` (without ``brake``):
        the ``variant``'s (none: the simulator's defaults), then the road, speed and road
        changes, then :attr:`kwargs` (which win)."""
        out: dict[str, Any] = {} if variant is None else variant.options(design)
        out.update(road=self.road, speed=self.speed)
        if self.road_after is not None:
            out["road_changes"] = [(self.jump_speed, self.road_after)]
            out["change_by"] = "speed"
        out.update(self.kwargs)
        return out


DESIGN_ROADS = ("default", "start")
DESIGN_ROAD_REF = "design_road"
"""A variant's ``slip_ref`` that stands for the fixed reference of the design's default road
(:func:`fixed_reference`)."""
"""Where a variant designs its controllers: on the design's ``default_road`` (once per
controller and brake) or on the road each stop starts on."""


@dataclass(frozen=True)
class Variant:
    """One configuration of the whole study: what the controllers see and know.

    Attributes
    ----------
    name : str
        Key of :data:`VARIANTS` and the rows' ``variant`` column.
    sensing : str
        ``simulate(sensing=...)``: ``"ideal"`` or ``"realistic"``.
    slip_ref : str, float or None
        ``simulate(slip_ref=...)``; None leaves it out (the simulator's default, the oracle
        reference: ``slip_ref_fraction`` of the true road's peak slip).
    design_road : str
        ``"default"``: each controller designed once per brake on the design's
        ``default_road``; ``"start"``: designed for the road each stop starts on.
    purpose : str
        What the variant is for, in words (the report's table of variants).
    """

    name: str
    sensing: str
    slip_ref: str | float | None
    design_road: str
    purpose: str = ""

    def __post_init__(self) -> None:
        if self.design_road not in DESIGN_ROADS:
            raise InputError(
                f"variant {self.name}: design_road = {self.design_road!r}; choose from "
                f"{', '.join(DESIGN_ROADS)}"
            )

    def options(self, design: Design | None = None) -> dict[str, Any]:
        """The variant's :func:`~mrabs_ctrl.simulate.simulate` keyword arguments.

        ``slip_ref = "design_road"`` (:data:`DESIGN_ROAD_REF`) becomes the fixed number a
        road-unaware ECU would be given: :data:`~mrabs_ctrl.scenario` 's default fraction (0.9)
        of the peak slip of ``design``'s ``default_road``, the road its controllers are
        designed on.
        """
        out: dict[str, Any] = {"sensing": self.sensing}
        if self.slip_ref == DESIGN_ROAD_REF:
            if design is None:
                raise InputError(f"variant {self.name}: its fixed slip reference needs the design")
            out["slip_ref"] = fixed_reference(design)
        elif self.slip_ref is not None:
            out["slip_ref"] = self.slip_ref
        return out

    def road_for(self, design: Design, scenario: StudyScenario) -> str:
        """The road this variant designs ``scenario``'s controllers on."""
        return design.default_road if self.design_road == "default" else scenario.road

    def describe(self, default_road: str | None = None) -> str:
        """The variant in words, from its fields (the report's sentences); ``default_road``:
        the design's, named where the variant designs on it."""
        if self.slip_ref is None:
            ref = "the oracle slip reference (0.9 of the true road's peak slip)"
        elif self.slip_ref == DESIGN_ROAD_REF:
            ref = (
                f"a fixed slip reference, 0.9 of the peak slip of "
                f"{default_road or 'the default road'}"
            )
        elif isinstance(self.slip_ref, str):
            ref = f"the {self.slip_ref} slip reference"
        else:
            ref = f"a fixed slip reference {self.slip_ref}"
        if self.design_road == "default":
            where = f"controllers designed once per brake on {default_road or 'the default road'}"
        else:
            where = "controllers designed for the road each stop starts on"
        return f"{self.sensing} sensing, {ref}, {where}"


VARIANTS: dict[str, Variant] = {
    "realistic": Variant(
        "realistic",
        sensing="realistic",
        slip_ref="adaptive",
        design_road="default",
        purpose="the headline: what an ECU that senses wheel pulses and an accelerometer "
        "and does not know the road achieves, with the road-adaptive slip reference",
    ),
    "fixed": Variant(
        "fixed",
        sensing="realistic",
        slip_ref=DESIGN_ROAD_REF,
        design_road="default",
        purpose="the same ECU with a fixed slip reference, the one of the road its "
        "controllers are designed on: what the adaptive reference adds",
    ),
    "oracle": Variant(
        "oracle",
        sensing="ideal",
        slip_ref=None,
        design_road="start",
        purpose="the ceiling and design validation: the true body speed and a controller "
        "designed for the road",
    ),
}
"""The study's variants by name; the first is the headline (the report's first column)."""


def fixed_reference(design: Design) -> float:
    """The fixed slip reference of the ``fixed`` variant: 0.9 (the oracle's fraction) of the
    peak slip of ``design.default_road`` [-]."""
    return 0.9 * get_road(design.default_road).peak_slip


def check_variants(variants: Sequence[str]) -> tuple[str, ...]:
    """``variants`` as a tuple of distinct keys of :data:`VARIANTS`, in the given order.

    Raises
    ------
    InputError
        None given, a name repeated or not a key of :data:`VARIANTS`.
    """
    names = tuple(str(v) for v in variants)
    unknown = [v for v in names if v not in VARIANTS]
    if unknown or not names or len(set(names)) != len(names):
        raise InputError(
            f"variants {', '.join(names) or '(none)'}: give distinct names from "
            f"{', '.join(VARIANTS)}" + (f" ({', '.join(unknown)} unknown)" if unknown else "")
        )
    return names


def jump_pair(high: str, low: str) -> tuple[str, str]:
    """``(high, low)`` after checking R13-H's ``k_H >= 0.5`` and ``k_H / k_L >= 2``.

    Raises
    ------
    InputError
        The pair does not satisfy them (``k`` = the road's peak friction).
    """
    k_h, k_l = get_road(high).peak_mu, get_road(low).peak_mu
    if not (k_h >= 0.5 and k_h >= 2.0 * k_l):
        raise InputError(
            f"mu-jump {high} -> {low}: k_H = {k_h:.3f}, k_L = {k_l:.3f}; R13-H needs "
            "k_H >= 0.5 and k_H / k_L >= 2"
        )
    return high, low


def _transition(name: str, first: str, second: str, check: str) -> StudyScenario:
    v0 = JUMP_SPEED + G * get_road(first).peak_mu * APPROACH_TIME
    return StudyScenario(name, first, v0, second, JUMP_SPEED, (check,))


EXTRA_SCENARIOS: Mapping[str, tuple[StudyScenario, ...]] = {
    "motorcycle": (
        # the cost of pitch protection: the same stop with it off (it is on by default)
        StudyScenario(
            "pitch_off_100_asphalt_dry",
            "asphalt_dry",
            100 * KMH,
            kwargs={"pitch_protection": "off"},
        ),
    ),
    "quarter_car": (),
}
"""Further stops of the full set per vehicle kind, appended after the regulation-style ones:
one line each, e.g. ``StudyScenario("pitch_off_asphalt_dry", "asphalt_dry", 100 * KMH,
kwargs={"pitch_protection": "off"})`` (``kwargs`` go to :func:`~mrabs_ctrl.simulate.simulate`
as they are)."""


def study_scenarios(design: Design, *, quick: bool = False) -> tuple[StudyScenario, ...]:
    """The study's stops for ``design`` (module docstring), or the ``quick`` set.

    ``quick``: straight stops from 100 km/h on :data:`QUICK_ROADS`, no checks. The full set
    ends with :data:`EXTRA_SCENARIOS` of the vehicle kind.
    """
    speeds, roads = (QUICK_SPEEDS, QUICK_ROADS) if quick else (STRAIGHT_SPEEDS, tuple(ROADS))
    out = [
        StudyScenario(
            f"straight_{round(v / KMH)}_{r}",
            r,
            v,
            checks=("adhesion",) if not quick and v == ADHESION_SPEED else (),
        )
        for v in speeds
        for r in roads
    ]
    if quick:
        return tuple(out)
    high, low = jump_pair(*R13H_JUMP)
    out.append(_transition("r13h_high_low", high, low, "mu_jump"))
    out.append(_transition("r13h_low_high", low, high, "mu_jump"))
    if design.vehicle.kind == "motorcycle":
        (r_hi, v_hi), (r_lo, v_lo) = R78_HIGH, R78_LOW
        if not get_road(r_lo).peak_mu <= R78_LOW_MU_MAX:  # pragma: no cover - preset data
            raise InputError(f"R78 low-friction road {r_lo} has peak friction above 0.45")
        out.append(StudyScenario("r78_high_mu", r_hi, v_hi, checks=("r78_stop",)))
        out.append(StudyScenario("r78_low_mu", r_lo, v_lo, checks=("r78_stop",)))
        out.append(_transition("r78_high_low", r_hi, r_lo, "r78_transition"))
        out.append(_transition("r78_low_high", r_lo, r_hi, "r78_transition"))
    out.extend(EXTRA_SCENARIOS.get(design.vehicle.kind, ()))
    return tuple(out)
