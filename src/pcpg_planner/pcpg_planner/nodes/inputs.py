"""The nodes' inputs: odometry to complete snapshots, lane references to the planner.

Both inputs take, inside their callback, the messages already queued on their
subscription (:func:`take_queued`): rclpy's executors take one message per subscription
per wait set, which they rebuild in Python each time, so the 51 messages of one tick
would cost 51 waits (about 0.25 ms each here) and the ego of the next tick would overtake
its agents.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import Any

from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidHandle
from rclpy.node import Node
from rclpy.subscription import Subscription
from trajectory_msgs.msg import MultiDOFJointTrajectory

from pcpg_msgs_py import (
    AGENTS_ODOM,
    EGO_ODOM,
    LANE_REFERENCES,
    LaneReferences,
    MsgsError,
    Snapshot,
    SnapshotAssembler,
    check_lane_references,
    from_lane_references,
    from_odometry,
    odometry_from_cdr,
    seconds_to_ns,
)
from pcpg_msgs_py import Observation as MsgObservation
from pcpg_msgs_py.validate import shown_id
from pcpg_planner.core.beliefs import Beliefs

from . import adapters
from .endpoints import subscribe

__all__ = [
    "UNREADABLE",
    "LaneReferenceInput",
    "OdometryInput",
    "feed_odometry",
    "input_drops",
    "steady_clock",
    "take_queued",
]


def steady_clock() -> Clock:
    """A wall (steady) clock for timers that must run while sim time stands still."""
    return Clock(clock_type=ClockType.STEADY_TIME)


def take_queued(sub: Subscription, handle: Callable[[Any], None]) -> None:
    """Hand the messages already queued on ``sub`` to ``handle`` (at most its QoS depth:
    one tick's worth), as rclpy's executor would take them one wait set at a time."""
    for _ in range(sub.qos_profile.depth):
        try:
            with sub.handle:
                got = sub.handle.take_message(sub.msg_type, sub.raw)
        except InvalidHandle:  # destroyed while shutting down
            return
        if got is None:
            return
        handle(got[0])


UNREADABLE = "unreadable"
"""The drop reason of bytes that are not an Odometry (:func:`feed_odometry`)."""


def feed_odometry(node: Node, add: Callable[[MsgObservation], str | None],
                  msg: bytes | Odometry) -> str | None:
    """Decode one odometry message (serialized, from a raw subscription, or an rclpy
    object) and hand it to ``add``; return why it was dropped (logged, throttled):
    ``add``'s reason or :data:`UNREADABLE` (the caller counts that one), or None."""
    what = "unreadable odometry"
    try:
        obs = odometry_from_cdr(msg) if isinstance(msg, (bytes, bytearray, memoryview)) \
            else from_odometry(msg)
        what = f"the odometry of {shown_id(obs.agent_id)} stamped {obs.stamp:.9f} s"
        reason = add(obs)
        text = reason
    except MsgsError as exc:
        reason, text = UNREADABLE, str(exc)
    if reason is not None:
        node.get_logger().warning(f"Dropped {what}: {text}.", throttle_duration_sec=5.0)
    return reason


def input_drops(*counts: Mapping[str, int]) -> dict[str, int]:
    """The drop counts of several inputs in one table, sorted by reason."""
    table: dict[str, int] = {}
    for c in counts:
        table.update(c)
    return dict(sorted(table.items()))


class OdometryInput:
    """``ego/odom`` + ``agents/odom`` -> complete snapshots, oldest first, to a callback.

    A snapshot that has its ego but may still miss agents (the first tick, or after an
    agent left) is flushed once no odometry has come for ``grace`` seconds of wall time
    (idle time, not time since the ego: a node busy taking in 50 agents one executor
    iteration at a time is not idle), as the assembler advises
    (checked by a steady timer that is never cancelled from another callback: rclpy
    raises if a timer found ready is cancelled before it is taken). A timer call that
    comes late (more than two periods after the last one: the node was busy solving, and
    odometry may be queued in DDS that the executor has not taken yet) restarts the idle
    time instead of flushing, so a busy node does not plan a tick without the agents that
    wait in its queue. A tick whose agents came but whose ego has not come for
    ``ego_timeout`` s of idle input is dropped (``missing_ego``) and handed to
    ``on_missing_ego`` (with its agents, ``ego`` None), as is one dropped because a newer
    tick completed first. Dropped inputs are logged (throttled) and counted in ``drops``.
    """

    def __init__(self, node: Node, on_snapshot: Callable[[Snapshot], None], *,
                 grace: float, max_age: float = 0.0,
                 on_stale: Callable[[Snapshot, float], None] | None = None,
                 ego_timeout: float = 0.5,
                 on_missing_ego: Callable[[Snapshot], None] | None = None) -> None:
        self._node = node
        self._on_snapshot = on_snapshot
        self._grace = grace
        self.max_age = max_age  #: [s]; 0: no check (may change between snapshots)
        self._on_stale = on_stale
        self._ego_timeout = ego_timeout
        self._on_missing_ego = on_missing_ego
        self.assembler = SnapshotAssembler()
        self._own: dict[str, int] = {}  # drops counted here (too_old, unreadable)
        self._waiting: tuple[float, float] | None = None  # (stamp, wall time of last input)
        self._last_input = time.monotonic()
        self._period = max(min(grace, ego_timeout) / 4.0, 0.005)
        self._last_check = time.monotonic()
        # raw: the CDR bytes are read by odometry_from_cdr, no rclpy message objects
        self._sub_ego = subscribe(node, Odometry, EGO_ODOM, self._ego, raw=True)
        self._sub_agents = subscribe(node, Odometry, AGENTS_ODOM, self._agent, raw=True)
        node.create_timer(self._period, self._check, clock=steady_clock())

    @property
    def drops(self) -> dict[str, int]:
        """Dropped inputs by reason: the assembler's codes, ``too_old`` (snapshots
        older than ``max_age`` on the node's clock) and ``unreadable`` (bytes that are
        not an Odometry)."""
        return dict(sorted({**self.assembler.drops.counts, **self._own}.items()))

    def reset(self) -> None:
        """Forget every pending tick and the stamps seen (a clock jump: stamps start again
        in another timeline). The drop counts stay."""
        self.assembler.reset()
        self._waiting = None

    def age(self, snapshot: Snapshot) -> float:
        """Age [s] of ``snapshot`` on the node's clock (sim time with use_sim_time)."""
        return self._node.get_clock().now().nanoseconds * 1e-9 - snapshot.stamp

    def _ego(self, msg: bytes | Odometry) -> None:
        self._feed(self.assembler.add_ego, msg)
        take_queued(self._sub_ego, lambda m: self._feed(self.assembler.add_ego, m))

    def _agent(self, msg: bytes | Odometry) -> None:
        self._feed(self.assembler.add_agent, msg)
        take_queued(self._sub_agents, lambda m: self._feed(self.assembler.add_agent, m))

    def _feed(self, add: Callable[[MsgObservation], str | None], msg: bytes | Odometry) -> None:
        """One odometry message: serialized (the raw subscriptions) or an rclpy object."""
        if feed_odometry(self._node, add, msg) == UNREADABLE:
            self._own[UNREADABLE] = self._own.get(UNREADABLE, 0) + 1
        self._drain()

    def _drain(self) -> None:
        self._last_input = time.monotonic()
        if self._on_missing_ego is not None:
            for lost in self.assembler.pop_missing_ego():
                self._on_missing_ego(lost)
        for snapshot in self.assembler.pop_ready():
            age = self.age(snapshot)
            if self.max_age > 0.0 and age > self.max_age:
                self._own["too_old"] = self._own.get("too_old", 0) + 1
                self._node.get_logger().warning(
                    f"Snapshot {snapshot.stamp:.3f} s is {age:.3f} s old (max_age "
                    f"{self.max_age} s): not planned.", throttle_duration_sec=5.0)
                if self._on_stale is not None:
                    self._on_stale(snapshot, age)
                continue
            self._on_snapshot(snapshot)
        stamp = self.assembler.waiting()
        if stamp is None:
            self._waiting = None
        else:  # any input restarts the grace: the flush waits for an idle input
            self._waiting = (stamp, time.monotonic())

    def _check(self) -> None:
        now = time.monotonic()
        late = now - self._last_check > 2.0 * self._period + 0.01
        self._last_check = now
        if late:  # the node was busy: inputs may be queued, idle time starts again
            self._last_input = now
            if self._waiting is not None:
                self._waiting = (self._waiting[0], now)
            return
        if self._waiting is not None and now - self._waiting[1] >= self._grace:
            self.assembler.flush(self._waiting[0])
            self._drain()
            return
        lost = self.assembler.waiting_for_ego()
        if lost is not None and now - self._last_input >= self._ego_timeout:
            self.assembler.flush(lost)  # dropped as missing_ego (and older ticks go out)
            self._drain()


_MAX_PENDING_REFERENCES = 32
"""Lane-reference messages a node keeps waiting for their tick (the newest are kept)."""


class LaneReferenceInput:
    """``pcpg/lane_references`` -> the references in force at each tick, given to a stage.

    A valid message waits (by stamp) until a tick is due for it: at the tick of stamp t
    the newest message stamped <= t is applied
    (:func:`~pcpg_planner.nodes.adapters.apply_lane_references`) and the older ones are
    forgotten; later ones keep waiting. Before choosing, :meth:`apply` takes the messages
    already queued on the subscription, so a reference published before a tick's
    odometry applies to that tick even when the executor would have run the odometry
    callback first. No message at all: the stage keeps the lanes it latches from each
    agent's first odometry and the configured desired speed. A message that cannot be
    decoded or fails :func:`~pcpg_msgs_py.validate.check_lane_references` is dropped as a
    whole (logged, counted in :attr:`drops` as ``lane_reference.<reason>``); the
    references in force stay. One stamped before the one in force is superseded by it
    and ignored.
    """

    def __init__(self, node: Node) -> None:
        self._node = node
        self.pending: dict[int, LaneReferences] = {}
        self.current: LaneReferences | None = None  #: the references in force, if any
        self._current_ns = -1
        self._reapply = False  # the references in force are given again at the next tick
        self._drops: dict[str, int] = {}
        self.sub = subscribe(node, MultiDOFJointTrajectory, LANE_REFERENCES, self.on_message)

    @property
    def drops(self) -> dict[str, int]:
        """Dropped lane-reference messages by reason (``lane_reference.<reason>``)."""
        return dict(sorted(self._drops.items()))

    def on_message(self, msg: MultiDOFJointTrajectory) -> None:
        """Decode, check and keep one message (or drop it, counted)."""
        try:
            refs = from_lane_references(msg)
        except MsgsError as exc:
            self._drop("unreadable", f"unreadable lane references: {exc}")
            return
        bad = check_lane_references(refs)
        if bad is not None:
            reason, agent = bad
            of = f" (agent {shown_id(agent)})" if agent else ""
            ids = ", ".join(shown_id(i) for i in refs.ids[:8])
            more = f" and {len(refs.ids) - 8} more" if len(refs.ids) > 8 else ""
            self._drop(reason, f"the lane references stamped {refs.stamp:.9f} s for "
                       f"[{ids}]{more}: {reason}{of}")
            return
        ns = seconds_to_ns(refs.stamp)
        if ns < self._current_ns:
            return  # superseded by the references in force
        self.pending[ns] = refs
        for old in sorted(self.pending)[:-_MAX_PENDING_REFERENCES]:
            del self.pending[old]

    def reset(self) -> None:
        """A clock jump: forget the waiting messages and the stamp in force (the next
        timeline's references apply from their stamps), and give the stage the
        references in force again at the next tick (its beliefs were reset)."""
        self.pending.clear()
        self._current_ns = -1
        self._reapply = self.current is not None

    def _drop(self, reason: str, text: str) -> None:
        key = f"lane_reference.{reason}"
        self._drops[key] = self._drops.get(key, 0) + 1
        self._node.get_logger().warning(f"Dropped {text}; the references in force stay.",
                                        throttle_duration_sec=5.0)

    def apply(self, beliefs: Beliefs, stamp: float, ego_id: str) -> LaneReferences | None:
        """Give ``beliefs`` (the node's stage's) the references due at the tick ``stamp``
        [s] (``ego_id``: the snapshot's ego); return the references in force (None: none
        ever came)."""
        take_queued(self.sub, self.on_message)
        ns = seconds_to_ns(stamp)
        due = sorted(k for k in self.pending if k <= ns)
        if due:
            refs = self.pending[due[-1]]
            for k in due:
                del self.pending[k]
            adapters.apply_lane_references(beliefs, refs, ego_id)
            self.current, self._current_ns = refs, due[-1]
        elif self._reapply and self.current is not None:
            adapters.apply_lane_references(beliefs, self.current, ego_id)
        self._reapply = False
        return self.current
