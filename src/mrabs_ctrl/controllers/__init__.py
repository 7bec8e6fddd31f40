"""Slip controllers and the registry that builds them by name.

Every controller follows :mod:`mrabs_ctrl.controllers.protocol`. :func:`make_controller`
builds one by name for a design (or from a controller design file, ``design_file=PATH``);
:func:`register_controller` adds a user's factory.

Layout, each layer importing only those below it (``tests/test_architecture.py`` checks that
the import graph has no cycle)::

    protocol, torque_map, defaults, schema, margin_check,     shared pieces
    actuator
    pid/, smc/, fuzzy/:  kernel <- record <- design           one package per designed kind
    baselines/ (bang_bang, rule_based), trivial               fixed-rule controllers
    designfile                                                generic design-file reader/writer
    this registry                                             loads the above lazily

A kind's ``kernel`` holds the gains layout and the compiled law; its ``record`` (a frozen
design record) declares its design-file schema and builds its :class:`Controller`; its
``design`` synthesises the record on the linear slip model. The documented names below are
loaded on first use, so ``import mrabs_ctrl`` stays light.
"""

from __future__ import annotations

import difflib
import importlib
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from ..design.params import Design
from ..errors import DesignError, InputError
from .protocol import Controller, Measurement
from .trivial import constant_controller, no_abs_controller

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from .baselines import bang_bang_controller, rule_based_controller
    from .designfile import (
        controller_design_toml,
        load_controller_design,
        read_controller_record,
        save_controller_design,
    )
    from .fuzzy import FuzzyDesign, design_fuzzy, fuzzy_from_design, load_surface
    from .pid import PIDDesign, design_pid, pid_from_design
    from .smc import SMCDesign, design_smc, smc_from_design

_LAZY = {
    "PIDDesign": "pid",
    "design_pid": "pid",
    "pid_from_design": "pid",
    "SMCDesign": "smc",
    "design_smc": "smc",
    "smc_from_design": "smc",
    "FuzzyDesign": "fuzzy",
    "design_fuzzy": "fuzzy",
    "fuzzy_from_design": "fuzzy",
    "load_surface": "fuzzy",
    "bang_bang_controller": "baselines",
    "rule_based_controller": "baselines",
    "controller_design_toml": "designfile",
    "load_controller_design": "designfile",
    "read_controller_record": "designfile",
    "save_controller_design": "designfile",
}

__all__ = [
    "CONTROLLERS",
    "Controller",
    "FuzzyDesign",
    "Measurement",
    "PIDDesign",
    "SMCDesign",
    "bang_bang_controller",
    "constant_controller",
    "controller_design_toml",
    "design_fuzzy",
    "design_pid",
    "design_smc",
    "fuzzy_from_design",
    "load_controller_design",
    "load_surface",
    "make_controller",
    "no_abs_controller",
    "pid_from_design",
    "read_controller_record",
    "register_controller",
    "rule_based_controller",
    "save_controller_design",
    "smc_from_design",
]

Factory = Callable[..., Controller]


def _load(module: str) -> Any:
    """Import the submodule ``module`` of this package (a downward, lazy load)."""
    return importlib.import_module(f"{__name__}.{module}")


def _lazy(module: str, func: str, *, kind: str | None = None) -> Factory:
    """A factory that imports ``module`` on first use (keeps ``import mrabs_ctrl`` light).

    With ``kind`` (a designed controller) it also accepts ``design_file=PATH``: the
    controller is then built from that file (:func:`~.designfile.load_controller_design`,
    which checks that the file holds a ``kind`` design) and the other options are ignored.
    """

    def factory(design: Design, **options: Any) -> Controller:
        path = options.pop("design_file", None) if kind is not None else None
        if path is not None:
            return _load("designfile").load_controller_design(path, design=design, expect=kind)
        return getattr(_load(module), func)(design, **options)

    factory.__name__ = func
    factory.__doc__ = f"Build with :func:`mrabs_ctrl.controllers.{module}.{func}`."
    return factory


CONTROLLERS: dict[str, Factory] = {
    "none": no_abs_controller,
    "constant": constant_controller,
    "pid": _lazy("pid.design", "pid_controller", kind="pid"),
    "smc": _lazy("smc.design", "smc_controller", kind="smc"),
    "fuzzy": _lazy("fuzzy.design", "fuzzy_slip_controller", kind="fuzzy"),
    "bang_bang": _lazy("baselines.bang_bang", "bang_bang_controller"),
    "rule_based": _lazy("baselines.rule_based", "rule_based_controller"),
}
"""Controller factories by name: ``factory(design, *, road=None, **options) -> Controller``.

``road`` is the design road (the slip controllers of this toolbox are designed on the
linear model at the known road's operating point); factories that do not use it accept and
ignore it. The designed kinds (``pid``, ``smc``, ``fuzzy``) also accept ``design_file=PATH``.
"""


def register_controller(name: str, factory: Factory) -> None:
    """Add a controller factory ``factory(design, **options) -> Controller`` under ``name``."""
    if not name or not name.replace("_", "").isalnum():
        raise InputError(f"controller name {name!r}: use letters, digits and underscores")
    CONTROLLERS[name] = factory


def make_controller(name: str, design: Design, **options: Any) -> Controller:
    """Build the controller called ``name`` for ``design``.

    Raises
    ------
    DesignError
        Unknown name (the message lists the known ones and the closest match).
    """
    if name not in CONTROLLERS:
        close = difflib.get_close_matches(name, CONTROLLERS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise DesignError(
            "controller",
            "name",
            f"{name!r} is unknown{hint}: choose one of {', '.join(CONTROLLERS)}",
        )
    return CONTROLLERS[name](design, **options)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(_load(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
