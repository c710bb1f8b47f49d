"""Bag I/O for the replay: read a bag's contract messages, write one, swap a bag folder,
and the effective parameters of a replay (the bag's, changed only on request)."""

from __future__ import annotations

import collections
import dataclasses
import shutil
import warnings
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from pcpg_msgs_py import (
    CLOCK,
    EGO_ODOM,
    MESSAGE_TYPES,
    PARAMETERS,
    BagMessage,
    BagWarning,
    BagWriter,
    MsgsError,
    read_bag,
    read_parameters,
    read_topics,
)
from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.errors import ConfigError, PCPGError
from pcpg_planner.core.params import drop_retired, load_section, load_yaml_sections, to_mapping

__all__ = ["REMAP_TARGETS", "RecordedBag", "Remap", "ReplayError", "effective_parameters",
           "load_bag", "merge_streams", "param_file", "replace_bag", "stamp_ns", "write_bag"]


class ReplayError(PCPGError):
    """The bag cannot be replayed (unreadable, no ego odometry, bad parameters)."""


def stamp_ns(msg: Any, fallback: int) -> int:
    """A message's stamp [ns]: its header's (a marker array's first marker's), a clock's
    time, else ``fallback``."""
    header = getattr(msg, "header", None)
    if header is None and getattr(msg, "markers", None):
        header = msg.markers[0].header
    if header is not None:
        return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)
    clock = getattr(msg, "clock", None)
    if clock is not None:
        return int(clock.sec) * 1_000_000_000 + int(clock.nanosec)
    return fallback


@dataclasses.dataclass
class RecordedBag:
    """A bag as the harness sees it: contract messages under their contract names."""

    path: Path
    namespace: str  #: the prefix of the bag's contract topics ('' or e.g. '/car1')
    messages: list[BagMessage]  #: in the bag's order, stamped by their header stamps
    parameters: dict[str, Any] | None
    notes: list[str]
    truncated: bool
    log_ns: list[int] = dataclasses.field(default_factory=list)  #: each message's log time
    topics: dict[str, str] = dataclasses.field(default_factory=dict)  #: the bag's, by type

    @property
    def ticks(self) -> list[int]:
        """The stamps [ns] of the bag's ego odometry, sorted."""
        return sorted({m.stamp_ns for m in self.messages if m.topic == EGO_ODOM})

    def topic(self, name: str) -> list[BagMessage]:
        return [m for m in self.messages if m.topic == name]


@dataclasses.dataclass(frozen=True)
class Remap:
    """``--remap FROM:=TO``: the bag's topic FROM is read as the contract topic TO."""

    source: str  #: the bag's topic, absolute
    target: str  #: a contract topic name (``ego/odom``, ``/clock``, ...)

    @classmethod
    def parse(cls, text: str) -> Remap:
        """``FROM:=TO``, as ``ros2 run ... -r`` writes it; refuses anything else."""
        source, sep, target = text.partition(":=")
        source, target = source.strip(), target.strip()
        if not sep or not source or not target or ":=" in target:
            raise ReplayError(f"The remap {text!r} is not FROM:=TO (e.g. "
                              f"--remap /localization/odom:={EGO_ODOM}).")
        name = CLOCK if target in (CLOCK, CLOCK[1:]) else target.lstrip("/")
        if name not in REMAP_TARGETS:
            raise ReplayError(f"The remap {text!r} names {target!r}, which is not a topic "
                              "of the contract; remap onto one of "
                              f"{', '.join(REMAP_TARGETS)}.")
        return cls("/" + source.lstrip("/"), name)


REMAP_TARGETS = tuple(t for t in MESSAGE_TYPES if t != PARAMETERS)
"""The contract topics a bag's topic can be remapped onto."""


def _listing(topics: Mapping[str, str]) -> str:
    return ", ".join(f"{t} ({k})" for t, k in sorted(topics.items())) or "none"


def _remapped(raw: Sequence[BagMessage], remaps: Sequence[Remap], path: Path,
              topics: Mapping[str, str]) -> tuple[list[BagMessage], str | None]:
    """``raw`` with the remapped topics renamed to their contract names (absolute, without
    a namespace); the namespace the remaps imply ('' when one names ego/odom)."""
    if not remaps:
        return list(raw), None
    table: dict[str, str] = {}
    for r in remaps:
        if r.source not in topics:
            raise ReplayError(f"The bag {path} has no topic {r.source!r} to remap; its "
                              f"topics: {_listing(topics)}.")
        if r.source in table:
            raise ReplayError(f"The bag's topic {r.source} is remapped twice "
                              f"({table[r.source]} and {r.target}); remap it once.")
        if topics[r.source] != MESSAGE_TYPES[r.target]:
            raise ReplayError(f"The bag's topic {r.source} carries {topics[r.source]}; "
                              f"{r.target} is {MESSAGE_TYPES[r.target]} (its topics: "
                              f"{_listing(topics)}).")
        table[r.source] = r.target
    egos = [s for s, t in table.items() if t == EGO_ODOM]
    native = [t for t in topics if t.endswith("/" + EGO_ODOM) and t not in table]
    if len(egos) > 1 or (egos and native):
        raise ReplayError(f"Two ego odometry feeds: {', '.join([*egos, *native])}; the "
                          f"replay needs one {EGO_ODOM}.")
    namespace = "" if egos else None
    renamed = [m._replace(topic=CLOCK if table[m.topic] == CLOCK else f"/{table[m.topic]}")
               if m.topic in table else m for m in raw]
    return renamed, namespace


def load_bag(path: str | Path, remaps: Sequence[Remap] = ()) -> RecordedBag:
    """Read a bag for replay, its topics renamed by ``remaps``; raise :class:`ReplayError`
    if it cannot be replayed."""
    path = Path(path)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", BagWarning)
        try:
            topics = read_topics(path)
            raw = read_bag(path)
            parameters = read_parameters(path)
        except MsgsError as exc:
            raise ReplayError(f"The bag {path} cannot be read: {exc}") from exc
    notes = list(dict.fromkeys(str(w.message) for w in caught
                               if issubclass(w.category, BagWarning)))
    truncated = any("read in part" in n for n in notes)
    for note in notes:  # said again, once, to the caller
        warnings.warn(note, BagWarning, stacklevel=2)
    raw, namespace = _remapped(raw, remaps, path, topics)
    if namespace is None:
        egos = [m.topic for m in raw if m.topic.endswith("/" + EGO_ODOM)]
        if not egos:
            raise ReplayError(f"The bag {path} holds no {EGO_ODOM} message (its topics: "
                              f"{_listing(topics)}): nothing to replay; name the ego's "
                              f"odometry with --remap FROM:={EGO_ODOM}.")
        namespace = egos[0][: -len("/" + EGO_ODOM)]
    messages: list[BagMessage] = []
    log_ns: list[int] = []
    skipped: collections.Counter[str] = collections.Counter()
    for m in raw:
        if m.topic == CLOCK:
            name = CLOCK
        elif m.topic.startswith(namespace + "/") and m.topic[len(namespace) + 1:] in MESSAGE_TYPES:
            name = m.topic[len(namespace) + 1:]
        else:
            skipped[f"{m.topic} ({m.msgtype})"] += 1
            continue
        if name == PARAMETERS:
            continue
        if m.msgtype != MESSAGE_TYPES[name]:
            skipped[f"{m.topic} ({m.msgtype}, the contract says {MESSAGE_TYPES[name]})"] += 1
            continue
        messages.append(BagMessage(name, m.msgtype, stamp_ns(m.msg, m.stamp_ns), m.msg))
        log_ns.append(m.stamp_ns)
    notes += [f"Skipped {n} message(s) on {what}: not a contract topic." for what, n in
              sorted(skipped.items())]
    notes += [f"Read the bag's {r.source} as {r.target}." for r in remaps]
    return RecordedBag(path, namespace, messages, parameters, notes, truncated, log_ns, topics)


def write_bag(path: str | Path, messages: Iterable[BagMessage], *,
              parameters: Mapping[str, Any] | None, namespace: str = "",
              log_ns: Sequence[int] | None = None) -> Path:
    """Write contract ``messages`` and ``parameters`` as a bag, each message logged at its
    ``log_ns`` (default: its ``stamp_ns``)."""
    path = Path(path)
    if path.exists():
        raise ReplayError(f"The bag folder {str(path)!r} exists already; choose a new one.")
    messages = list(messages)
    logs = [m.stamp_ns for m in messages] if log_ns is None else list(log_ns)
    with BagWriter(path) as writer:
        if parameters is not None:
            writer.write_parameters(parameters, stamp_ns=min(logs, default=0))
        for m, log in zip(messages, logs, strict=True):
            topic = CLOCK if m.topic == CLOCK else f"{namespace}/{m.topic}"
            writer.write(topic, m.msg, log)
    return path


def effective_parameters(recorded: Mapping[str, Any] | None, params_file: str | Path | None,
               overrides: Mapping[str, Any] | None) -> tuple[dict[str, Any], list[str]]:
    """The parameters of the replay: the bag's, changed only by the explicit arguments."""
    notes: list[str] = []
    params = yaml.safe_load(yaml.safe_dump(dict(recorded or {})))  # a deep copy
    if "planner" in params:  # a bag keeps the keys of its day: retired ones change nothing
        params["planner"], dropped = drop_retired(PlannerConfig, params["planner"])
        if dropped:
            notes.append(f"The bag's retired planner parameters {', '.join(dropped)} "
                         "are not used (they changed nothing when it was recorded).")
    if not recorded:
        notes.append("The bag holds no parameters (pcpg/parameters): the schema defaults "
                     "are used for the planner, and method pcpg.")
    params.setdefault("planner", to_mapping(PlannerConfig()))
    params.setdefault("run", {}).setdefault("method", "pcpg")
    changes: dict[str, Any] = {}
    if params_file is not None:
        for section, values in load_yaml_sections(params_file).items():
            for key, value in values.items():
                changes[f"{section}.{key}" if section else key] = value
    changes.update(overrides or {})
    for key, value in changes.items():
        section, _, name = key.rpartition(".")
        if not section and name == "method":  # the corrector's own parameter
            section = "run"
        if section not in ("planner", "scenario", "run"):
            raise ConfigError(f"Parameter {key!r} is not under planner., scenario. or run.")
        old = params.setdefault(section, {}).get(name, "<unset>")
        params[section][name] = value
        if old != value:
            notes.append(f"Replayed with another parameter than the bag's: {key} "
                         f"{old!r} -> {value!r}.")
    load_section(PlannerConfig, params["planner"], where="planner")  # refuse bad values
    return params, notes


def merge_streams(inputs: Sequence[BagMessage], outputs: Sequence[BagMessage]) -> list[BagMessage]:
    """Inputs then outputs within each stamp, each in its own order."""
    tagged = [(m.stamp_ns, 0, i, m) for i, m in enumerate(inputs)]
    tagged += [(m.stamp_ns, 1, i, m) for i, m in enumerate(outputs)]
    return [m for *_, m in sorted(tagged, key=lambda t: t[:3])]


def replace_bag(target: Path, new: Path) -> None:
    """Put the bag folder ``new`` where ``target`` is (removing the old one)."""
    old = new.with_name(new.name + ".old")
    if target.exists():
        target.rename(old)
    new.rename(target)
    shutil.rmtree(old, ignore_errors=True)


def param_file(params: Mapping[str, Any], directory: Path) -> Path:
    """A ROS parameter file of ``params``' planner and scenario sections in ``directory``."""
    path = directory / "parameters.yaml"
    doc = {"/**": {"ros__parameters": {"planner": dict(params["planner"]),
                                       "scenario": dict(params.get("scenario", {}))}}}
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path
