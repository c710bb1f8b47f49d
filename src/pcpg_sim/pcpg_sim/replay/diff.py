"""Tolerances and the diff: a message as ``{field path: value}``, compared field by field.

A field's tolerance is chosen by the first ``(pattern, tolerance)`` rule whose fnmatch
pattern matches ``topic:field``: the user's rules first, then :data:`DEFAULT_TOLERANCES`.
Messages of two runs are paired by (topic, stamp, sender, occurrence), so an added or a
missing message shows as itself and not as a shift of every later one.
"""

from __future__ import annotations

import bisect
import collections
import contextlib
import dataclasses
import fnmatch
import math
from collections.abc import Iterable, Sequence
from typing import Any

from pcpg_msgs_py import BagMessage
from pcpg_planner.core.errors import ConfigError

from .contract import ORDER, signature

__all__ = ["DEFAULT_TOLERANCES", "IGNORE", "Divergence", "Tolerance", "close",
           "diff_messages", "flatten", "lookup", "parse_tolerance"]


@dataclasses.dataclass(frozen=True)
class Tolerance:
    """How one field is compared: ignored, or numbers within ``atol`` (strings exactly)."""

    atol: float = 0.0
    ignore: bool = False

    def __str__(self) -> str:
        return "ignore" if self.ignore else f"{self.atol:g}"


IGNORE = Tolerance(ignore=True)
DEFAULT_TOLERANCES: tuple[tuple[str, Tolerance], ...] = (
    # timing and how the solver got there (iterations, local solves, budget, convergence
    # flags): they change with machine load and solver tuning, not with behaviour
    ("diagnostics:*.values.*time*", IGNORE),
    ("diagnostics:*.values.iterations", IGNORE),
    ("diagnostics:*.values.local_solves", IGNORE),
    ("diagnostics:*.values.budget_exceeded", IGNORE),
    ("diagnostics:*.values.converged", IGNORE),
    ("diagnostics:*.values.solver_fallback", IGNORE),
    # level and message fold the flags above in; hardware_id is the node's full name,
    # which the replay's private namespace changes
    ("diagnostics:*.level", IGNORE),
    ("diagnostics:*.message", IGNORE),
    ("diagnostics:*.hardware_id", IGNORE),
    # everything else: numbers to 1e-6 (m, m/s, m/s^2, cost units), text exactly
    ("*", Tolerance(atol=1e-6)),
)
"""``(pattern, tolerance)``: the first pattern (fnmatch, on ``topic:field``) that matches a
field decides; patterns given by the user are tried before these."""


def parse_tolerance(text: str) -> tuple[str, Tolerance]:
    """``PATTERN=VALUE`` (VALUE: a number [field unit], ``exact`` or ``ignore``)."""
    pattern, sep, value = text.rpartition("=")
    if not sep or not pattern:
        raise ConfigError(f"Tolerance {text!r} must be PATTERN=VALUE, e.g. "
                          "'ego/cmd_accel:*=1e-4' or 'diagnostics:*.potential=ignore'.")
    if value == "ignore":
        return pattern, IGNORE
    if value == "exact":
        return pattern, Tolerance(0.0)
    try:
        atol = float(value)
    except ValueError:
        atol = math.nan
    if not atol >= 0.0:
        raise ConfigError(f"Tolerance value {value!r} of {pattern!r} must be a non-negative "
                          "number, 'exact' or 'ignore'.")
    return pattern, Tolerance(atol)


def lookup(rules: Sequence[tuple[str, Tolerance]], key: str) -> Tolerance:
    for pattern, tol in rules:
        if fnmatch.fnmatchcase(key, pattern):
            return tol
    return Tolerance(0.0)


def _leaf(value: Any) -> Any:
    if isinstance(value, bytes | bytearray):
        return int.from_bytes(value, "little") if len(value) <= 8 else bytes(value)
    if hasattr(value, "item") and not isinstance(value, str):  # numpy scalar
        return value.item()
    return value


def _number(text: Any) -> Any:
    if isinstance(text, str) and text not in ("true", "false"):
        with contextlib.suppress(ValueError):
            return float(text)
    return text


def flatten(msg: Any) -> dict[str, Any]:
    """A message as ``{field path: leaf value}``, in field order.

    Lists are indexed by what identifies their items where the contract says so: joint
    names for a trajectory point's transforms/velocities/accelerations, ``ns#id`` for
    markers, the status name for diagnostics (whose values are keyed by ``key``, numbers
    read as floats), so an added diagnostic value or agent shows as itself."""
    out: dict[str, Any] = {}
    names = list(getattr(msg, "joint_names", []) or [])

    def walk(value: Any, path: str, field: str) -> None:
        if hasattr(value, "get_fields_and_field_types"):
            if type(value).__name__ == "DiagnosticStatus":
                for name in ("name", "level", "message", "hardware_id"):
                    out[f"{path}.{name}"] = _leaf(getattr(value, name))
                for kv in value.values:
                    out[f"{path}.values.{kv.key}"] = _number(kv.value)
                return
            for name in value.get_fields_and_field_types():
                walk(getattr(value, name), f"{path}.{name}" if path else name, name)
            return
        if isinstance(value, str | bytes | bytearray) or not hasattr(value, "__len__"):
            out[path] = _leaf(value)
            return
        items = list(value)
        out[f"{path}.len"] = len(items)
        for i, item in enumerate(items):
            label = str(i)
            if field in ("transforms", "velocities", "accelerations") and len(items) == len(names):
                label = names[i]
            elif field == "markers":
                label = f"{item.ns}#{item.id}"
            elif field == "status":
                label = item.name
            walk(item, f"{path}[{label}]", field)

    walk(msg, "", "")
    return out


def close(expected: Any, got: Any, tol: Tolerance) -> bool:
    numbers = (int, float)
    if (isinstance(expected, numbers) and isinstance(got, numbers)
            and not isinstance(expected, bool) and not isinstance(got, bool)):
        if math.isnan(expected) or math.isnan(got):
            return math.isnan(expected) and math.isnan(got)
        if math.isinf(expected) or math.isinf(got):
            return expected == got
        return abs(expected - got) <= tol.atol
    return bool(expected == got)


@dataclasses.dataclass(frozen=True)
class Divergence:
    """One field (or message) where the replay differs from the bag."""

    tick: int  #: index of the tick in the bag's ego/odom stamps (-1: not a tick)
    stamp: float  #: [s]
    topic: str
    field: str  #: field path, or ``<message>`` when a whole message is missing or extra
    expected: Any
    got: Any
    tolerance: Tolerance

    def describe(self) -> str:
        what = (f"tick {self.tick} (t = {self.stamp:.3f} s), topic {self.topic}, "
                f"field {self.field}: expected {self.expected!r}, got {self.got!r}")
        if isinstance(self.expected, int | float) and isinstance(self.got, int | float):
            with contextlib.suppress(TypeError, ValueError):
                gap = abs(self.expected - self.got)
                what += f" (|diff| {gap:.3g} > tolerance {self.tolerance})"
        return what


def diff_messages(expected: Sequence[BagMessage], got: Sequence[BagMessage],
                  ticks: Sequence[int], *, tolerances: Sequence[tuple[str, Tolerance]] = (),
                  compare_extra_after: int | None = None) -> list[Divergence]:
    """Every divergence of ``got`` from ``expected``, in tick order, then causal topic order.

    Messages are paired by (topic, stamp, sender, occurrence). A message of ``got`` that is
    not in ``expected`` is a divergence unless its stamp is at or after
    ``compare_extra_after`` [ns] (a truncated reference ends there)."""
    rules = [*tolerances, *DEFAULT_TOLERANCES]

    def group(messages: Iterable[BagMessage]) -> dict[tuple, list[BagMessage]]:
        table: dict[tuple, list[BagMessage]] = collections.defaultdict(list)
        for m in messages:
            table[(m.stamp_ns, m.topic, signature(m.msg))].append(m)
        return table

    want, have = group(expected), group(got)
    rank = {t: i for i, t in enumerate(ORDER)}
    keys = sorted(set(want) | set(have), key=lambda k: (k[0], rank.get(k[1], 99), k[1], k[2]))
    out: list[Divergence] = []
    for key in keys:
        stamp_ns, topic, _ = key
        i = bisect.bisect_left(ticks, stamp_ns)
        tick = i if i < len(ticks) and ticks[i] == stamp_ns else -1
        stamp = stamp_ns * 1e-9
        a, b = want.get(key, []), have.get(key, [])
        for k in range(max(len(a), len(b))):
            if k >= len(b):
                out.append(Divergence(tick, stamp, topic, "<message>", "a message", "none",
                                      Tolerance()))
                continue
            if k >= len(a):
                if compare_extra_after is None or stamp_ns < compare_extra_after:
                    out.append(Divergence(tick, stamp, topic, "<message>", "none",
                                          "a message", Tolerance()))
                continue
            fa, fb = flatten(a[k].msg), flatten(b[k].msg)
            for field in [*fa, *(f for f in fb if f not in fa)]:
                tol = lookup(rules, f"{topic}:{field}")
                if tol.ignore:
                    continue
                ea, gb = fa.get(field, "<absent>"), fb.get(field, "<absent>")
                if not close(ea, gb, tol):
                    out.append(Divergence(tick, stamp, topic, field, ea, gb, tol))
    return out
