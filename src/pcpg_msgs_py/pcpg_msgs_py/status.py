"""The schema of the planner nodes' ``diagnostics``: one dataclass per node, ROS-free.

Each planner node publishes one DiagnosticStatus per tick, named :data:`PREDICTOR_STATUS`
or :data:`CORRECTOR_STATUS`, whose key/value pairs are :meth:`PredictorStatus.to_values`
or :meth:`CorrectorStatus.to_values` (turned into text by
:func:`~pcpg_msgs_py.diagnostics.make_diagnostics`: booleans ``true``/``false``, floats
with ``repr``, so they read back exactly). Readers (the sim, the soak, the replay, tests)
parse them back with ``from_values``, which refuses an unknown key, a missing key or a
value of the wrong type with :class:`~pcpg_msgs_py.errors.MsgsError`: a renamed key breaks
its readers loudly instead of reading as a default.

The keys are the field names, in field order, except for two groups: ``dropped`` is
written as ``dropped_inputs`` (the total) followed by one ``dropped.<reason>`` per reason,
and ``lane_references`` (None while no ``pcpg/lane_references`` message was applied) as
``lane_reference_stamp``, ``lane_reference_agents`` and ``desired_speed``; and an optional
field (``stage_time_s``: None) is left out, so a status written before the field existed
(the golden bags) reads back, and writes out, as it was.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, ClassVar, TypeVar

from .errors import MsgsError

__all__ = [
    "CORRECTOR_STATUS",
    "PREDICTOR_STATUS",
    "CorrectorStatus",
    "LaneReferenceStatus",
    "PredictorStatus",
    "drop_note",
    "parse_status",
    "with_drops",
]

PREDICTOR_STATUS = "pcpg_predictor"
"""DiagnosticStatus name of the predictor's figures."""
CORRECTOR_STATUS = "pcpg_corrector"
"""DiagnosticStatus name of the corrector's figures."""

_DROPPED = "dropped"
_DROPPED_TOTAL = "dropped_inputs"
_DROPPED_PREFIX = "dropped."
_LANE = "lane_references"
_LANE_KEYS = {"lane_reference_stamp": "float", "lane_reference_agents": "int",
              "desired_speed": "float"}
#: fields that may be None (then not written) and may be absent when read, with their kind
_OPTIONAL = {"stage_time_s": "float"}

S = TypeVar("S", bound="_Status")


@dataclasses.dataclass(frozen=True, slots=True)
class LaneReferenceStatus:
    """The ``pcpg/lane_references`` message in force at a tick."""

    lane_reference_stamp: float  #: [s] the stamp of the message in force
    lane_reference_agents: int  #: agents it has a reference for
    desired_speed: float  #: [m/s] the ego's desired speed in force

    def __post_init__(self) -> None:
        for key, kind in _LANE_KEYS.items():
            object.__setattr__(self, key, _coerce(kind, getattr(self, key)))


def _parse(key: str, kind: str, text: str, where: str) -> Any:
    try:
        if kind == "float":
            return float(text)
        if kind == "int":
            return int(text)
    except ValueError:
        raise MsgsError(f"{where}: {key!r} = {text!r} is not a valid {kind}.") from None
    if kind == "bool":
        if text not in ("true", "false"):
            raise MsgsError(f"{where}: {key!r} = {text!r} is not 'true' or 'false'.")
        return text == "true"
    return text


def _coerce(kind: str, value: Any) -> Any:
    """A field value as the plain Python type of its kind (numpy scalars included)."""
    if kind == "float":
        return float(value)
    if kind == "int":
        return int(value)
    if kind == "bool":
        return bool(value)
    return str(value)


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Status:
    """Key/value round trip shared by the two schemas (see the module notes)."""

    NAME: ClassVar[str]

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == _DROPPED:
                value = {str(k): int(v) for k, v in sorted(value.items())}
            elif f.name in _OPTIONAL:
                value = None if value is None else _coerce(_OPTIONAL[f.name], value)
            elif f.name != _LANE:
                value = _coerce(str(f.type), value)
            object.__setattr__(self, f.name, value)

    def to_values(self) -> dict[str, object]:
        """The DiagnosticStatus values, in the wire order (see the module notes)."""
        out: dict[str, object] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == _DROPPED:
                out[_DROPPED_TOTAL] = sum(value.values())
                out.update({f"{_DROPPED_PREFIX}{k}": v for k, v in value.items()})
            elif f.name == _LANE:
                if value is not None:
                    out.update({k: getattr(value, k) for k in _LANE_KEYS})
            elif f.name in _OPTIONAL:
                if value is not None:
                    out[f.name] = value
            else:
                out[f.name] = value
        return out

    @classmethod
    def from_values(cls: type[S], values: Mapping[str, str]) -> S:
        """The status of DiagnosticStatus values (text, as
        :func:`~pcpg_msgs_py.diagnostics.read_diagnostics` returns them).

        Raises :class:`MsgsError` naming the key for a key the schema does not know, a
        key it needs that is missing, or a value that does not parse as its type.
        """
        where = f"The {cls.NAME} diagnostics"
        fields = {f.name: str(f.type) for f in dataclasses.fields(cls)}
        plain = {k for k in fields if k not in (_DROPPED, _LANE)}
        unknown = sorted(k for k in values if k not in plain and k not in _LANE_KEYS
                         and k != _DROPPED_TOTAL and not k.startswith(_DROPPED_PREFIX))
        if unknown:
            raise MsgsError(f"{where} have unknown key(s) {unknown}; the schema "
                            f"{cls.__name__} knows {sorted(plain)}, {_DROPPED_TOTAL}, "
                            f"{_DROPPED_PREFIX}<reason> and {list(_LANE_KEYS)}.")
        needed = sorted(k for k in (*plain, _DROPPED_TOTAL)
                        if k not in values and k not in _OPTIONAL)
        if needed:
            raise MsgsError(f"{where} lack the key(s) {needed}.")
        args: dict[str, Any] = {
            k: _parse(k, _OPTIONAL.get(k, fields[k]), values[k], where)
            for k in plain if k in values}
        dropped = {k[len(_DROPPED_PREFIX):]: _parse(k, "int", v, where)
                   for k, v in values.items() if k.startswith(_DROPPED_PREFIX)}
        total = _parse(_DROPPED_TOTAL, "int", values[_DROPPED_TOTAL], where)
        if total != sum(dropped.values()):
            raise MsgsError(f"{where}: {_DROPPED_TOTAL} = {total} is not the sum of the "
                            f"{_DROPPED_PREFIX}<reason> counts {dropped}.")
        args[_DROPPED] = dropped
        lane = [k for k in _LANE_KEYS if k in values]
        if lane and len(lane) != len(_LANE_KEYS):
            missing = [k for k in _LANE_KEYS if k not in values]
            raise MsgsError(f"{where} have {lane} but lack {missing}: the lane-reference "
                            "keys come all together or not at all.")
        args[_LANE] = LaneReferenceStatus(**{
            k: _parse(k, kind, values[k], where) for k, kind in _LANE_KEYS.items()}) \
            if lane else None
        return cls(**args)


@dataclasses.dataclass(frozen=True, kw_only=True)
class PredictorStatus(_Status):
    """The predictor's figures of one tick (:data:`PREDICTOR_STATUS`)."""

    NAME: ClassVar[str] = PREDICTOR_STATUS

    solve_time_s: float  #: [s] wall time of the predictor's decision
    #: [s] wall time of the node's whole call of its core stage (``Predictor.predict``:
    #: game build, screens and solve, the work a ROS-free run does too); None: not told
    stage_time_s: float | None = None
    players: int  #: agents in the predicted game (0: no prediction)
    iterations: int  #: iterations of the potential minimisation
    local_solves: int  #: local solves of the multi-start
    potential: float  #: potential at the answer (nan: no solve)
    converged: bool
    budget_exceeded: bool  #: the time budget cut the solve short
    solver_fallback: bool  #: a local solve needed IPOPT
    fallback: str  #: "" or why no prediction was made
    dropped: Mapping[str, int]  #: dropped inputs so far, by reason
    fallbacks: int  #: ticks without a prediction so far
    lane_references: LaneReferenceStatus | None = None


@dataclasses.dataclass(frozen=True, kw_only=True)
class CorrectorStatus(_Status):
    """The corrector's figures of one tick (:data:`CORRECTOR_STATUS`)."""

    NAME: ClassVar[str] = CORRECTOR_STATUS

    corrector_time_s: float  #: [s] wall time of the corrector's safe best response
    #: [s] wall time of the node's whole call of its core stage (``Corrector.correct``:
    #: game build, omega, the safe best response and the rollouts, the work a ROS-free run
    #: does too); None: not told
    stage_time_s: float | None = None
    players: int  #: agents in the corrected game
    iterations: int  #: iterations of the safe best response
    omega_norm: float  #: [m/s^2] norm of the observed prediction error omega
    safe: bool  #: a strategy outside every reachable set was found
    margin_m: float  #: [m] safety margin of the command (inf: nothing near)
    fallback: str  #: "" or why the braking fallback was commanded
    bound_held: bool  #: the Theorem 2 bound held at this tick
    bound_violations: int  #: ticks where the bound broke so far
    bound_ticks: int  #: ticks where the bound was checked so far
    empirical_c: float  #: largest observed error against the bound's C
    solver_fallback: bool  #: a local solve needed IPOPT
    skipped_ticks: int  #: ticks skipped so far (snapshot or prediction never came)
    dropped: Mapping[str, int]  #: dropped inputs so far, by reason
    lane_references: LaneReferenceStatus | None = None
    fallbacks: int  #: ticks answered with the braking fallback so far
    missing_ego_ticks: int  #: ticks answered without their ego/odom so far


_SCHEMAS: dict[str, type[PredictorStatus] | type[CorrectorStatus]] = {
    PREDICTOR_STATUS: PredictorStatus, CORRECTOR_STATUS: CorrectorStatus}


def parse_status(name: str, values: Mapping[str, str]) -> PredictorStatus | CorrectorStatus:
    """The status of the planner node that publishes DiagnosticStatus ``name``."""
    if name not in _SCHEMAS:
        raise MsgsError(f"No diagnostics schema is named {name!r}; the planner's are "
                        f"{sorted(_SCHEMAS)}.")
    return _SCHEMAS[name].from_values(values)


def drop_note(counts: Mapping[str, int], before: Mapping[str, int]) -> str:
    """Text naming the inputs dropped since ``before`` (empty if none), e.g.
    ``"dropped input: non_finite x2 (total 5)"``."""
    new = {k: v - before.get(k, 0) for k, v in counts.items() if v > before.get(k, 0)}
    if not new:
        return ""
    what = ", ".join(f"{k} x{v}" for k, v in sorted(new.items()))
    return f"dropped input: {what} (total {sum(counts.values())})"


def with_drops(level: str, text: str, note: str) -> tuple[str, str]:
    """(level, message) of a tick that also dropped inputs: at least WARN, reason named."""
    if not note:
        return level, text
    return ("WARN" if level == "OK" else level), f"{text}; {note}"

