"""``mrabs``: the command-line front of the toolbox (thin: parse, call the library, print).

Each sub-command lives in its own module of this package and exposes
``register(subparsers) -> None``, which adds its parser with ``set_defaults(func=handler)``;
a handler takes the parsed namespace and returns the exit status. Bad input (a
:class:`~mrabs_ctrl.DesignError`, ``ValueError``) prints one line to stderr and exits 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

__all__ = ["COMMAND_MODULES", "build_parser", "main"]

COMMAND_MODULES: tuple[str, ...] = ("info", "linear", "design", "simulate")
"""Sub-command modules, in the order of ``mrabs --help``."""


def build_parser() -> argparse.ArgumentParser:
    """The ``mrabs`` argument parser with every available sub-command."""
    from .. import __version__

    parser = argparse.ArgumentParser(
        prog="mrabs",
        description="Anti-lock braking control design with a magnetorheological brake.",
    )
    parser.add_argument("--version", action="version", version=f"mrabs_ctrl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mrabs`` console script; returns the exit status."""
    from ._common import run_handler

    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    return run_handler(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
