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

__all__ = ["override", "register_all"]


def override(text: str) -> tuple[str, object]:
    """An argparse type for ``--set SECTION.KEY=VALUE`` (the value read as YAML)."""
    import yaml

    key, sep, value = text.partition("=")
    if not sep or "." not in key:
        raise argparse.ArgumentTypeError(
            f"override {text!r} must look like scenario.KEY=VALUE or planner.KEY=VALUE")
    return key.strip(), yaml.safe_load(value)


def register_all(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{__name__}.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(subparsers)
