"""The replay's bus: messages reach the replayed nodes' own subscription callbacks, not DDS.

Each input message is serialized and deserialized (so a node gets exactly what the wire
would give it) and handed to the callback of the node's own rclpy subscription object
(``node.subscriptions``, matched by resolved topic name). What a node publishes is caught
by its publishers (the node classes are subclassed only to wrap ``create_publisher``;
their code is the real one) and queued for the other replayed node's subscriptions,
delivered after the publishing callback returns, as DDS would. So there is no discovery
and no matching to wait for (DESIGN.md 9: 1 run in 8 takes 2-3 s to match), no lost or
reordered message, and a tick is fed only after the previous one is fully answered
(lockstep, as the runs are recorded). The nodes are spun on their own executor between
ticks, so their timers (the snapshot grace flush of the first tick) run as in a live
graph. The nodes live in a private namespace (``/pcpg_replay_<pid>_<n>``, ``/clock``
remapped into it), so a graph running on the same ROS domain is neither heard nor
disturbed. The harness counts as a subscriber of every output, so lazily built outputs
(markers) are built as they were for the recorder.

In the ``rate`` trigger (``NodeGraph(..., drive_timers=True)``) the timers a node creates
on its own clock (the decision timer, the corrector's overdue brake) are the harness's to
call: they are created stopped, and :meth:`NodeGraph.fire_timers` calls each one that is
due at the replay's clock, in the order they were created (the predictor's first), with
what each publishes delivered before the next. That is what rcl does when the sim clock
reaches the timers' next call, without the wall-time wait and the timers' phase: the
decision times are the replay's, and every decision is complete when the call returns.
Timers on another clock (a steady clock) run as before.
"""

from __future__ import annotations

import collections
import itertools
import os
import time
from collections.abc import Callable, Mapping
from typing import Any

from pcpg_msgs_py import CLOCK, MESSAGE_TYPES, BagMessage

from .bag import stamp_ns
from .contract import ORDER

__all__ = ["TICK_LIMIT", "Bus", "DrivenTimer", "NodeGraph", "TapPublisher", "node_parameters",
           "tapped"]

TICK_LIMIT = 30.0
"""[s] wall time a tick may take before the harness gives up on it."""
_GRAPHS = itertools.count()  # numbers the private namespaces of this process


class Bus:
    """Delivers messages to the replayed nodes' own subscription callbacks, in order."""

    def __init__(self) -> None:
        from rclpy.serialization import deserialize_message, serialize_message

        self._ser, self._de = serialize_message, deserialize_message
        self.nodes: list[Any] = []
        self.queue: collections.deque[tuple[Any, Any]] = collections.deque()
        self.published: list[tuple[str, Any]] = []
        self.drive_timers = False  #: take over the timers on a node's own clock
        self.timers: list[DrivenTimer] = []

    def send(self, topic_name: str, msg: Any) -> None:
        """Queue ``msg`` (a message, or its serialized bytes) for every subscription of
        the topic, as it comes off the wire: bytes for a raw subscription."""
        data = msg if isinstance(msg, bytes) else self._ser(msg)
        for node in self.nodes:
            for sub in node.subscriptions:
                if sub.topic_name == topic_name:
                    self.queue.append((sub, data if sub.raw else self._de(data, sub.msg_type)))

    def publish(self, topic_name: str, msg: Any, msg_type: Any) -> None:
        """A node published ``msg`` (of ``msg_type``; a publisher also takes the bytes)."""
        data = msg if isinstance(msg, bytes) else self._ser(msg)
        self.published.append((topic_name, self._de(data, msg_type)))
        self.send(topic_name, data)

    def drain(self) -> None:
        while self.queue:
            sub, msg = self.queue.popleft()
            sub.callback(msg)


class TapPublisher:
    """A node's publisher whose messages go to the bus (the harness is its subscriber)."""

    def __init__(self, real: Any, bus: Bus) -> None:
        self._real, self._bus = real, bus

    def publish(self, msg: Any) -> None:
        self._bus.publish(self._real.topic_name, msg, self._real.msg_type)

    def get_subscription_count(self) -> int:
        return 1

    def __getattr__(self, name: str) -> Any:
        return getattr(self._real, name)


class DrivenTimer:
    """A node's timer on its own clock, called by the harness (:meth:`NodeGraph.fire_timers`)."""

    def __init__(self, timer: Any, callback: Callable[[], Any]) -> None:
        self.timer, self.callback = timer, callback
        self.period_ns = int(timer.timer_period_ns)
        self.due: int | None = None  #: [ns] the next call (None: at the first clock)


def tapped(cls: type, bus: Bus) -> type:
    """``cls`` with its publishers wired to ``bus`` (an adapter: nothing else changes) and,
    with ``bus.drive_timers``, its timers on its own clock handed to the harness."""

    class Tapped(cls):  # type: ignore[misc, valid-type]
        def create_publisher(self, *args: Any, **kwargs: Any) -> Any:
            return TapPublisher(super().create_publisher(*args, **kwargs), bus)

        def create_timer(self, timer_period_sec: float, callback: Callable[[], Any],
                         callback_group: Any = None, clock: Any = None,
                         autostart: bool = True) -> Any:
            if not bus.drive_timers or clock is not None:
                return super().create_timer(timer_period_sec, callback, callback_group,
                                            clock, autostart)
            timer = super().create_timer(timer_period_sec, callback, callback_group,
                                         autostart=False)
            bus.timers.append(DrivenTimer(timer, callback))
            return timer

    Tapped.__name__ = Tapped.__qualname__ = f"Replayed{cls.__name__}"
    return Tapped


def node_parameters(params: Mapping[str, Any], markers: bool) -> list[Any]:
    """The nodes' parameter overrides for a replay with ``params`` (a bag's parameters)."""
    from rclpy.parameter import Parameter

    # a bag whose run parameters name no model is a planar run; others_model and
    # max_players as the run was told them (a scenario's node_params, e.g. highway4's)
    run = params.get("run", {})
    values = {**{f"planner.{k}": v for k, v in params["planner"].items()},
              "use_sim_time": True, "publish_markers": markers, "trigger": "lockstep",
              "model": str(run.get("model", "planar")),
              **{k: run[k] for k in ("others_model", "max_players") if k in run}}
    return [Parameter(k, value=v) for k, v in values.items()]


class NodeGraph:
    """Fresh predictor and/or corrector nodes on one bus, in a private rclpy context.

    A context manager: on exit the executor stops, the nodes are destroyed and the
    context is shut down. ``predictor`` / ``corrector``: the node's parameter overrides
    (``rclpy.parameter.Parameter`` list), or None for a node that is not run."""

    def __init__(self, predictor: list[Any] | None, corrector: list[Any] | None, *,
                 drive_timers: bool = False) -> None:
        self._wanted = (predictor, corrector)
        self.bus = Bus()
        self.bus.drive_timers = drive_timers
        self.nodes: list[Any] = []
        self.resolved: dict[str, str] = {}  #: contract topic -> the nodes' topic name

    def __enter__(self) -> NodeGraph:
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor

        from pcpg_planner.nodes.corrector_node import CorrectorNode
        from pcpg_planner.nodes.predictor_node import PredictorNode

        namespace = f"/pcpg_replay_{os.getpid()}_{next(_GRAPHS)}"
        self.context = Context()
        self.context.init(args=[])
        common = {"context": self.context, "namespace": namespace,
                  "cli_args": ["--ros-args", "-r", f"{CLOCK}:={namespace}{CLOCK}"]}
        try:
            for cls, overrides in zip((PredictorNode, CorrectorNode), self._wanted,
                                      strict=True):
                if overrides is not None:
                    self.nodes.append(tapped(cls, self.bus)(parameter_overrides=overrides,
                                                            **common))
            self.bus.nodes = self.nodes
            self.executor = SingleThreadedExecutor(context=self.context)
            for node in self.nodes:
                self.executor.add_node(node)
        except BaseException:
            self._close()
            raise
        self.resolved = {t: self.nodes[0].resolve_topic_name(t) for t in MESSAGE_TYPES}
        return self

    def __exit__(self, *exc: object) -> None:
        if hasattr(self, "executor"):
            self.executor.shutdown()
        self._close()

    def _close(self) -> None:
        for node in self.nodes:
            node.destroy_node()
        self.context.try_shutdown()

    def send(self, topic: str, msg: Any) -> None:
        """Queue ``msg`` on the contract ``topic`` for the nodes' subscriptions."""
        self.bus.send(self.resolved[topic], msg)

    def spin_until(self, done: Callable[[], bool], limit: float = TICK_LIMIT) -> bool:
        """Deliver the queued messages, then spin the nodes (delivering what they publish)
        until ``done()``; False if ``limit`` seconds of wall time pass first."""
        bus = self.bus
        bus.drain()
        start = time.monotonic()
        while not done():
            if time.monotonic() - start > limit:
                return False
            self.executor.spin_once(timeout_sec=0.005)
            bus.drain()
        return True

    def fire_timers(self, now_ns: int) -> int:
        """Call every driven timer due at ``now_ns`` (the nodes' clock, set before), each
        followed by the delivery of what it published; return how many were called. A
        timer is due at its first clock, once its period has passed since its last call,
        and when the clock went back before its last call (as rcl moves a timer with a
        jump back)."""
        called = 0
        for t in self.bus.timers:
            if t.due is not None and t.due - t.period_ns <= now_ns < t.due:
                continue
            t.callback()
            self.bus.drain()
            t.due = now_ns + t.period_ns
            called += 1
        return called

    def outputs(self, since: int = 0) -> list[BagMessage]:
        """The outputs the nodes published (from the ``since``-th message on), as contract
        messages stamped by their header stamps."""
        back = {v: k for k, v in self.resolved.items()}
        out = []
        for topic_name, msg in self.bus.published[since:]:
            topic = back.get(topic_name)
            if topic in ORDER:
                out.append(BagMessage(topic, MESSAGE_TYPES[topic], stamp_ns(msg, 0), msg))
        return out
