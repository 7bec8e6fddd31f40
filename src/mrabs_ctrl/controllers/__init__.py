"""Slip controllers and the registry that builds them by name.

Every controller follows :mod:`mrabs_ctrl.controllers.protocol`. :func:`make_controller`
builds one by name for a design; :func:`register_controller` adds a user's factory.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..design.params import Design
from .protocol import Controller
from .trivial import constant_controller, no_abs_controller

__all__ = [
    "CONTROLLERS",
    "Controller",
    "constant_controller",
    "make_controller",
    "no_abs_controller",
    "register_controller",
]

Factory = Callable[..., Controller]
CONTROLLERS: dict[str, Factory] = {
    "none": no_abs_controller,
    "constant": constant_controller,
}
"""Controller factories by name: ``factory(design, **options) -> Controller``."""


def register_controller(name: str, factory: Factory) -> None:
    """Add a controller factory ``factory(design, **options) -> Controller`` under ``name``."""
    if not name or not name.replace("_", "").isalnum():
        raise ValueError(f"controller name {name!r}: use letters, digits and underscores")
    CONTROLLERS[name] = factory


def make_controller(name: str, design: Design, **options: Any) -> Controller:
    """Build the controller called ``name`` for ``design``.

    Raises
    ------
    ValueError
        Unknown name (the message lists the known ones and the closest match).
    """
    if name not in CONTROLLERS:
        import difflib

        close = difflib.get_close_matches(name, CONTROLLERS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        from ..design.load import DesignError

        raise DesignError(
            "controller",
            "name",
            f"{name!r} is unknown{hint}: choose one of {', '.join(CONTROLLERS)}",
        )
    return CONTROLLERS[name](design, **options)
