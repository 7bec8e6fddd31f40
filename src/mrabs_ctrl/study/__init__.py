"""The MR-vs-hydraulic ABS study as one reproducible report (``mrabs compare``).

:func:`run_study` (:mod:`.run`) runs every controller on both brakes over the study's stops
(:mod:`.scenarios`: straight stops on every road, UN R13-H and R78 style checks) in each
variant of :data:`VARIANTS` (``realistic``: realistic sensing, controllers designed on the
default road; ``oracle``: ideal sensing, controllers designed for the road) and returns
a :class:`Study`; :mod:`.findings` turns its rows into sentences and tables;
:func:`write_report` (:mod:`.report`) writes ``results.json``, ``results.csv``, the figures
and a self-contained ``report.html`` into a folder, atomically.
"""

from .run import BRAKES, STUDY_CONTROLLERS, LoopView, Study, TorqueView, run_study, study_size
from .scenarios import (
    CHECKS,
    VARIANTS,
    Check,
    StudyScenario,
    Variant,
    check_variants,
    study_scenarios,
)

__all__ = [
    "BRAKES",
    "CHECKS",
    "STUDY_CONTROLLERS",
    "VARIANTS",
    "Check",
    "LoopView",
    "Study",
    "StudyScenario",
    "TorqueView",
    "Variant",
    "check_variants",
    "run_study",
    "study_scenarios",
    "study_size",
]
