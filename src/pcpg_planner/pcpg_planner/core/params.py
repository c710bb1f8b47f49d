"""Typed parameter schemas: one definition read by ROS nodes and ROS-free tools alike.

A schema is a frozen dataclass whose fields carry their unit, allowed range and reason in
``field(metadata=...)`` (use :func:`param`). :func:`load_section` builds one from a plain
mapping (a section of a ROS 2 parameter file) and refuses unknown keys, wrong types and
out-of-range values with a sentence naming the key, the value and the allowed range.
Keys missing from the mapping take their documented default, as a ROS parameter would.

A schema may list *retired* keys (a class attribute ``RETIRED``: key -> why it went and
what to use instead): a parameter file that still sets one is refused with that reason,
so a setting that no longer does anything never passes silently. A recording made while
the key existed is read with :func:`drop_retired`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import yaml

from .errors import ConfigError

__all__ = ["ParamInfo", "describe", "drop_retired", "load_section", "load_yaml_sections",
           "param", "retired", "to_mapping"]

T = TypeVar("T")


@dataclasses.dataclass(frozen=True)
class ParamInfo:
    """What a parameter means: its unit, inclusive range and the reason for its default."""

    name: str
    type: type
    default: Any
    unit: str
    lo: float | None
    hi: float | None
    choices: tuple[str, ...] | None
    doc: str


def param(
    default: Any,
    *,
    unit: str = "-",
    lo: float | None = None,
    hi: float | None = None,
    choices: tuple[str, ...] | None = None,
    doc: str,
) -> Any:
    """A dataclass field with a unit, an inclusive range (or choices) and a reason."""
    return dataclasses.field(
        default=default,
        metadata={"unit": unit, "lo": lo, "hi": hi, "choices": choices, "doc": doc},
    )


def describe(cls: type) -> list[ParamInfo]:
    """The parameters of a schema class, in declaration order."""
    infos = []
    hints = _hints(cls)
    for f in dataclasses.fields(cls):
        md = f.metadata
        infos.append(
            ParamInfo(
                name=f.name,
                type=hints[f.name],
                default=f.default,
                unit=md.get("unit", "-"),
                lo=md.get("lo"),
                hi=md.get("hi"),
                choices=md.get("choices"),
                doc=md.get("doc", ""),
            )
        )
    return infos


def _hints(cls: type) -> dict[str, type]:
    import typing

    return typing.get_type_hints(cls)


def _range_text(info: ParamInfo) -> str:
    if info.choices is not None:
        return "one of " + ", ".join(repr(c) for c in info.choices)
    lo = "-inf" if info.lo is None else f"{info.lo:g}"
    hi = "inf" if info.hi is None else f"{info.hi:g}"
    return f"[{lo}, {hi}] {info.unit}"


def _coerce(info: ParamInfo, value: Any, where: str) -> Any:
    key = f"{where}.{info.name}" if where else info.name
    if info.type is bool:
        if not isinstance(value, bool):
            raise ConfigError(
                f"Parameter '{key}' must be a bool (true or false), got {value!r}."
            )
        return value
    if info.type is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"Parameter '{key}' must be an integer, got {value!r}.")
    elif info.type is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(
                f"Parameter '{key}' must be a number in {_range_text(info)}, got {value!r}."
            )
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"Parameter '{key}' must be finite, got {value!r}.")
    elif info.type is str:
        if not isinstance(value, str):
            raise ConfigError(f"Parameter '{key}' must be a string, got {value!r}.")
        if info.choices is not None and value not in info.choices:
            raise ConfigError(
                f"Parameter '{key}' = {value!r} is not allowed; use {_range_text(info)}."
            )
        return value
    else:  # pragma: no cover - schema authoring error
        raise TypeError(f"unsupported parameter type {info.type} for {key}")
    if (info.lo is not None and value < info.lo) or (info.hi is not None and value > info.hi):
        raise ConfigError(
            f"Parameter '{key}' = {value!r} is out of range; allowed {_range_text(info)}."
        )
    return value


def retired(cls: type) -> Mapping[str, str]:
    """The retired keys of schema ``cls`` and why each went (empty for most schemas)."""
    return dict(getattr(cls, "RETIRED", {}))


def drop_retired(cls: type, mapping: Mapping[str, Any] | None) -> tuple[dict[str, Any],
                                                                         list[str]]:
    """``mapping`` without the retired keys of ``cls``, and the keys dropped: for the
    parameters of a recording made while they existed (a bag), which cannot be edited."""
    gone = retired(cls)
    values = dict(mapping or {})
    dropped = sorted(k for k in values if k in gone)
    return {k: v for k, v in values.items() if k not in gone}, dropped


def load_section(cls: type[T], mapping: Mapping[str, Any] | None, *, where: str = "") -> T:
    """Build schema ``cls`` from ``mapping``; unknown or retired keys, bad types and
    ranges raise."""
    mapping = dict(mapping or {})
    infos = {i.name: i for i in describe(cls)}
    prefix = f"{where}." if where else ""
    gone = retired(cls)
    for key in sorted(mapping):
        if key in gone:
            raise ConfigError(f"Parameter '{prefix}{key}' was removed: {gone[key]}")
    unknown = sorted(set(mapping) - set(infos))
    if unknown:
        raise ConfigError(
            f"Unknown parameter '{prefix}{unknown[0]}'"
            + (f" (and {len(unknown) - 1} more)" if len(unknown) > 1 else "")
            + f"; known keys are: {', '.join(sorted(infos))}."
        )
    values = {name: _coerce(infos[name], v, where) for name, v in mapping.items()}
    obj = cls(**values)
    check = getattr(obj, "check", None)
    if check is not None:
        check()
    return obj


def to_mapping(obj: Any) -> dict[str, Any]:
    """The plain mapping of a schema instance (the inverse of :func:`load_section`)."""
    return {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}


def load_yaml_sections(path: str | Path, *, plain: bool = False
                       ) -> dict[str, dict[str, Any]]:
    """Read a ROS 2 parameter file into ``{section: {key: value}}`` for every node entry.

    The file layout is ``node_name: ros__parameters: section: key: value``; entries of all
    node names (including the ``/**`` wildcard) are merged in file order. With ``plain``,
    a file without any ``ros__parameters`` entry is read as ``section: key: value``
    itself (a library user's own file). YAML is read with the safe loader only.
    """
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except FileNotFoundError as exc:
        raise ConfigError(f"Parameter file {str(path)!r} does not exist.") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"Parameter file {str(path)!r} is not valid YAML: {exc}") from exc
    if not isinstance(doc, dict):
        raise ConfigError(f"Parameter file {str(path)!r} must map node names to entries.")
    if plain and not any(isinstance(e, dict) and "ros__parameters" in e for e in doc.values()):
        doc = {"/**": {"ros__parameters": doc}}
    sections: dict[str, dict[str, Any]] = {}
    for node, entry in doc.items():
        if not isinstance(entry, dict) or "ros__parameters" not in entry:
            raise ConfigError(
                f"Entry {node!r} of {str(path)!r} has no 'ros__parameters' mapping."
            )
        params = entry["ros__parameters"] or {}
        if not isinstance(params, dict):
            raise ConfigError(f"'ros__parameters' of {node!r} in {str(path)!r} is not a mapping.")
        for key, value in params.items():
            if isinstance(value, dict):
                sections.setdefault(key, {}).update(value)
            else:
                sections.setdefault("", {})[key] = value
    return sections
