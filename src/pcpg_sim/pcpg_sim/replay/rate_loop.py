"""A bag of asynchronous inputs through the nodes in the ``rate`` trigger, on the bag's time.

The inputs (``ego/odom``, ``agents/odom``, ``pcpg/lane_references``) are fed in log-time
order to the nodes' own subscriptions (:mod:`.bus`), into the same track buffers the
nodes fill on a live feed, and at each decision time of :func:`~.timing.rate_schedule`
the replay sets the nodes' ``/clock`` to it and calls their decision timers
(:meth:`~.bus.NodeGraph.fire_timers`): the predictor decides from its tracks, the
corrector answers its prediction from its own. So the decision times are on the bag's
time axis, never the wall clock, and every decision is complete when the call returns. A
jump of the inputs' time sets the clock to the new time first (the nodes' clock-jump
reset runs). The outputs' stamps are matched with the decision times to within
:data:`STAMP_SLACK`: a wall-clock epoch stamp keeps about 0.2 us in the float seconds the
core carries, so a node's stamp may sit a few tens of ns from its decision time.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

from rosgraph_msgs.msg import Clock

from pcpg_msgs_py import (
    AGENTS_ODOM,
    CLOCK,
    CMD,
    EGO_ODOM,
    LANE_REFERENCES,
    BagMessage,
)
from pcpg_msgs_py.stamps import ns_to_time, time_to_ns

from .bag import RecordedBag, ReplayError
from .bus import NodeGraph
from .timing import JUMP, Feed, RateSchedule, rate_schedule

__all__ = ["RATE_INPUTS", "STAMP_SLACK", "RateRun", "at_decision", "node_timing", "rate_feed",
           "rate_parameters", "replay_rate", "run_rate", "track"]

RATE_INPUTS = (LANE_REFERENCES, AGENTS_ODOM, EGO_ODOM)
"""The topics a rate replay feeds (the bag's ``/clock`` is not: the replay steps its own)."""
STAMP_SLACK = 1000
"""[ns] how far a command's stamp may sit from its decision time (float seconds)."""


@dataclasses.dataclass
class RateRun:
    """What a rate replay fed and produced."""

    schedule: RateSchedule
    inputs: list[BagMessage]  #: as fed, in log-time order, stamped on the replay's axis
    input_log_ns: list[int]  #: their log times
    outputs: list[BagMessage]
    unanswered: list[int]  #: [ns] decisions that gave no command

    def logged(self) -> tuple[list[BagMessage], list[int]]:
        """Inputs and outputs in log-time order with their log times: an input's from the
        bag, an output's its stamp (its decision time), after the inputs of that time."""
        tagged = [(log, 0, i, m) for i, (m, log) in enumerate(zip(
            self.inputs, self.input_log_ns, strict=True))]
        tagged += [(m.stamp_ns, 1, i, m) for i, m in enumerate(self.outputs)]
        tagged.sort(key=lambda t: t[:3])
        return [t[3] for t in tagged], [t[0] for t in tagged]


def track(m: BagMessage) -> str:
    """What orders an input's stamps: its topic and, for odometry, the agent's id."""
    agent = getattr(m.msg, "child_frame_id", "")
    return f"{m.topic} of {agent}" if agent else m.topic


def rate_feed(bag: RecordedBag, rate_hz: float, time: str,
              jump: float = JUMP) -> tuple[RateSchedule, list[BagMessage], list[int]]:
    """The schedule of ``bag``'s inputs, the inputs as they will be fed (in log-time
    order, stamped on the schedule's time axis: under log time, their header stamps are
    set to it) and their log times."""
    picked = sorted((log, i) for i, (m, log) in enumerate(zip(bag.messages, bag.log_ns,
                                                              strict=True))
                    if m.topic in RATE_INPUTS)
    messages = [bag.messages[i] for _, i in picked]
    feed = [Feed(log, m.stamp_ns, track(m), m.topic == EGO_ODOM)
            for (log, _), m in zip(picked, messages, strict=True)]
    schedule = rate_schedule(feed, rate_hz, time=time, jump=jump)
    fed = []
    for m, t in zip(messages, schedule.times, strict=True):
        if schedule.source == "log" and hasattr(m.msg, "header"):
            m.msg.header.stamp = ns_to_time(t)
        fed.append(m._replace(stamp_ns=t))
    return schedule, fed, [log for log, _ in picked]


def run_rate(bag: RecordedBag, predictor: list[Any] | None, corrector: list[Any] | None,
             *, rate_hz: float, time: str = "auto", jump: float = JUMP,
             notes: list[str] | None = None) -> RateRun:
    """Replay ``bag`` through fresh nodes (their parameter overrides, None: not run; the
    trigger parameters: :func:`rate_parameters`) deciding at ``rate_hz``."""
    notes = [] if notes is None else notes
    try:
        schedule, fed, logs = rate_feed(bag, rate_hz, time, jump)
    except ValueError as exc:
        raise ReplayError(f"The bag {bag.path} cannot be replayed at a rate: {exc}") from exc
    notes.extend(schedule.notes)
    if bag.topic(CLOCK):
        notes.append(f"The bag's {CLOCK} is not fed: the replay sets the clock to each "
                     "decision time.")
    unanswered: list[int] = []
    with NodeGraph(predictor, corrector, drive_timers=True) as graph:
        cmd = graph.resolved[CMD]
        for kind, value in schedule.events:
            if kind == "input":
                m = fed[value]
                graph.send(m.topic, m.msg)
                graph.bus.drain()
                continue
            since = len(graph.bus.published)
            graph.send(CLOCK, Clock(clock=ns_to_time(value)))
            graph.bus.drain()
            if kind == "decide":
                graph.fire_timers(value)
                if corrector is not None and not any(
                        topic == cmd and abs(time_to_ns(msg.header.stamp) - value)
                        <= STAMP_SLACK for topic, msg in graph.bus.published[since:]):
                    unanswered.append(value)
        outputs = [at_decision(m, schedule) for m in graph.outputs()]
    if unanswered:
        notes.append(f"{len(unanswered)} of {len(schedule.decisions)} decision(s) gave no "
                     f"command (see the diagnostics), the first at "
                     f"{unanswered[0] * 1e-9:.3f} s.")
    return RateRun(schedule, fed, logs, outputs, unanswered)


def at_decision(m: BagMessage, schedule: RateSchedule) -> BagMessage:
    """``m`` keyed by the decision time it answers (its header stamp is that time to
    within :data:`STAMP_SLACK`), so outputs pair with the decisions and across replays."""
    near = round(m.stamp_ns / schedule.period_ns) * schedule.period_ns
    return m._replace(stamp_ns=near) if abs(near - m.stamp_ns) <= STAMP_SLACK else m


def node_timing() -> dict[str, Any]:
    """The nodes' rate-trigger parameters by name (``ParamInfo``: default, unit, range)."""
    from pcpg_planner.nodes.params import TIMING_PARAMS

    return {p.info.name: p.info for p in TIMING_PARAMS}


def replay_rate(bag: RecordedBag, params: dict[str, Any], predictor: list[Any] | None,
                corrector: list[Any] | None, *, rate_hz: float | None, time: str,
                notes: list[str]) -> RateRun:
    """:func:`run_rate` with the nodes' overrides set to the rate trigger. ``rate_hz``
    (None: the bag's ``run.rate_hz``, else the nodes' default) and ``time`` (``auto``: the
    bag's ``run.time``, else :func:`~.timing.time_axis`'s rule) are recorded in
    ``params['run']``, so an ``--out`` bag replays as it was made; a jump of the inputs'
    time is one beyond the nodes' ``jump_threshold``, so the replay and the nodes agree
    on what a jump is."""
    info = node_timing()
    run_params = params.setdefault("run", {})
    rate = info["rate_hz"]
    hz = float(rate_hz if rate_hz is not None else run_params.get("rate_hz", rate.default))
    if not rate.lo <= hz <= rate.hi:
        raise ReplayError(f"A rate of {hz:g} Hz is outside the nodes' rate_hz range "
                          f"[{rate.lo:g}, {rate.hi:g}] Hz; choose --rate-hz in it.")
    if time == "auto" and run_params.get("time") in ("header", "log"):
        time = str(run_params["time"])
    jump = float(info["jump_threshold"].default)
    run = run_rate(bag, None if predictor is None else rate_parameters(predictor, hz),
                   None if corrector is None else rate_parameters(corrector, hz),
                   rate_hz=hz, time=time, jump=jump, notes=notes)
    run_params.update(trigger="rate", rate_hz=hz, time=run.schedule.source)
    return run


def rate_parameters(overrides: Sequence[Any], rate_hz: float,
                    extra: Mapping[str, Any] | None = None) -> list[Any]:
    """``overrides`` with the nodes set to the rate trigger at ``rate_hz``."""
    from rclpy.parameter import Parameter

    values = {"trigger": "rate", "rate_hz": float(rate_hz), **(extra or {})}
    kept = [p for p in overrides if p.name not in values]
    return [*kept, *(Parameter(k, value=v) for k, v in values.items())]
