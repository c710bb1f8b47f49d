"""diagnostic_msgs/DiagnosticArray building and reading.

Values are written as text: booleans as ``true``/``false``, floats with ``repr`` (so
they read back exactly with ``float``), everything else with ``str``.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping, Sequence

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from .errors import MsgsError
from .stamps import to_time

__all__ = ["Level", "make_diagnostics", "read_diagnostics", "value_text"]


class Level(str, enum.Enum):
    """Diagnostic level names; the byte values are DiagnosticStatus's."""

    OK = "OK"
    WARN = "WARN"
    ERROR = "ERROR"
    STALE = "STALE"

    @property
    def byte(self) -> bytes:
        """The level as DiagnosticStatus stores it."""
        return bytes([list(Level).index(self)])


StatusTuple = tuple[str, "Level | str", str, Mapping[str, object]]


def value_text(value: object) -> str:
    """A diagnostic value as its text (see the module notes)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def make_diagnostics(
    stamp: float, statuses: Sequence[StatusTuple], *, hardware_id: str = "pcpg"
) -> DiagnosticArray:
    """Return a DiagnosticArray from ``(name, level, message, {key: value})`` tuples.

    ``level`` is 'OK', 'WARN', 'ERROR' or 'STALE' (or a :class:`Level`).
    """
    array = DiagnosticArray()
    array.header.stamp = to_time(stamp)
    for name, level, message, values in statuses:
        try:
            level_ = Level(level)
        except ValueError:
            allowed = [x.value for x in Level]
            text = f"Diagnostic level {level!r} of {name!r} is not one of {allowed}."
            raise MsgsError(text) from None
        status = DiagnosticStatus(
            level=level_.byte, name=name, message=message, hardware_id=hardware_id
        )
        status.values = [KeyValue(key=str(k), value=value_text(v)) for k, v in values.items()]
        array.status.append(status)
    return array


def read_diagnostics(array: DiagnosticArray) -> dict[str, tuple[Level, str, dict[str, str]]]:
    """Return ``{name: (level, message, {key: value text})}`` from a DiagnosticArray."""
    levels = list(Level)
    out: dict[str, tuple[Level, str, dict[str, str]]] = {}
    for status in array.status:
        raw = status.level
        index = raw[0] if isinstance(raw, bytes | bytearray) else int(raw)
        level = levels[index] if index < len(levels) else Level.ERROR
        out[status.name] = (level, status.message, {kv.key: kv.value for kv in status.values})
    return out
