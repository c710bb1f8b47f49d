"""The ROS arguments of an executable's command line that the stack checks itself.

``--params-file F``: a file that is missing or unreadable is one sentence (rcl reports it
as ``RCLInvalidROSArgsError`` with a C traceback), and so is one rcl cannot parse.

``-p NAME:=VALUE`` (``--param``): rclpy lets a params file's value win over a ``-p`` of the
same name whatever their order (``--params-file F -p planner.horizon_steps:=2.5`` runs with
the file's 4, silently). The stack gives the ``-p`` assignments to the node as its
explicit ``parameter_overrides``, which rclpy puts on top of the file's: ``-p`` wins, as in
rclcpp, and is checked by the same schema as the file's values. A value is read as YAML,
as rcl reads it (``2.5`` a float, ``4`` an int, ``true`` a bool, anything else a string).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import yaml

from pcpg_planner.core.errors import ConfigError

__all__ = ["check_params_files", "cli_overrides", "ros_arg_error"]

_PARAM_FLAGS = ("-p", "--param")


def _ros_tokens(argv: Sequence[str]) -> list[str]:
    """The tokens inside ``--ros-args ... [--]`` blocks."""
    out, inside = [], False
    for token in argv:
        if token == "--ros-args":
            inside = True
        elif token == "--":
            inside = False
        elif inside:
            out.append(token)
    return out


def _values(argv: Sequence[str], flags: tuple[str, ...]) -> list[str]:
    tokens = _ros_tokens(argv)
    return [tokens[i + 1] for i, t in enumerate(tokens[:-1]) if t in flags]


def check_params_files(argv: Sequence[str]) -> None:
    """Raise :class:`ConfigError` naming a ``--params-file`` that cannot be read."""
    for path in _values(argv, ("--params-file",)):
        try:
            with open(path, "rb"):
                pass
        except OSError as exc:
            reason = exc.strerror or type(exc).__name__
            where = "" if os.path.isabs(path) else f" (from {os.getcwd()})"
            raise ConfigError(f"cannot read the params file {path!r}{where}: {reason}.") from None


def cli_overrides(argv: Sequence[str]) -> list[Any]:
    """The ``-p NAME:=VALUE`` assignments of ``argv`` as rclpy Parameters, in order (a
    later one of the same name wins). A value YAML reads as null or as a mapping is left
    to rclpy."""
    from rclpy.parameter import Parameter

    table: dict[str, Parameter] = {}
    for item in _values(argv, _PARAM_FLAGS):
        name, sep, text = item.partition(":=")
        if not sep or not name:
            continue  # rcl refuses it
        try:
            value = yaml.safe_load(text)
            if value is None or isinstance(value, dict):
                continue
            table[name] = Parameter(name, value=value)
        except (yaml.YAMLError, TypeError, ValueError):
            table[name] = Parameter(name, value=text)
    return list(table.values())


def ros_arg_error(exc: Exception) -> str:
    """rcl's ``RCLInvalidROSArgsError`` text as one sentence (no C source locations)."""
    text = " ".join(str(exc).split())
    return text.split(", at /")[0].rstrip(" .") + "."
