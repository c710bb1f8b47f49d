"""Plug-in subcommands of ``pcpg``.

Every module in this package that defines ``register(subparsers)`` adds its subcommands
(``subparsers.add_parser(...)`` with ``set_defaults(func=...)``, where ``func(args)``
returns the exit status). ``pcpg_sim.cli`` imports them all, in name order, so a new
command is one new file here and no edit elsewhere.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil

__all__ = ["register_all"]


def register_all(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{__name__}.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(subparsers)
