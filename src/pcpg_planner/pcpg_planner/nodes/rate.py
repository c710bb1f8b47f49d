"""The ``rate`` trigger's node side: odometry into a track buffer, the decision timer,
clock jumps.

The rules are ROS-free and tested on their own: :class:`~pcpg_msgs_py.tracks.TrackBuffer`
(the newest sample per track, constant velocity to the decision time with a capped
horizon, ``track_timeout``, eq. 16's observed actions from each track's own stamps) and
:class:`~pcpg_msgs_py.ticks.RatePairing` (which predictions the corrector answers, when
it brakes without one). Here they are fed from the subscriptions and the node's clock.

**Clock jumps** (:func:`watch_clock_jumps`): rclpy's time-jump callbacks on the node's
clock (with ``use_sim_time`` the ``/clock`` it follows) call the node's reset for a jump
backwards of any size or forwards by more than ``jump_threshold``, with one WARN: the
planner's memories (latched lanes, omega, the K2 box), the inputs and the pairing start
again, as after a restart, and the next timer call plans (rcl moves a timer's next call
with the jump, so it fires within a period of the new time). The jump from "no time yet"
(0, before the first ``/clock``) to the first time is not a jump of the feed and is
ignored.
"""

from __future__ import annotations

from collections.abc import Callable

from nav_msgs.msg import Odometry
from rclpy.clock import JumpThreshold, TimeJump
from rclpy.duration import Duration
from rclpy.node import Node

from pcpg_msgs_py import AGENTS_ODOM, EGO_ODOM, TrackBuffer, TrackedSnapshot
from pcpg_msgs_py import Observation as MsgObservation
from pcpg_msgs_py.validate import shown_id
from pcpg_planner.core.correction import Corrector
from pcpg_planner.core.predictor import Predictor

from .endpoints import subscribe
from .inputs import UNREADABLE, LaneReferenceInput, OdometryInput, feed_odometry, take_queued

__all__ = ["TrackInput", "now_seconds", "reset_memories", "watch_clock_jumps"]


def now_seconds(node: Node) -> float:
    """The node's clock [s] (sim time with use_sim_time; 0 before the first /clock)."""
    return node.get_clock().now().nanoseconds * 1e-9


class TrackInput:
    """``ego/odom`` + ``agents/odom`` -> a :class:`~pcpg_msgs_py.tracks.TrackBuffer`;
    :meth:`snapshot_at` first takes what is queued on both subscriptions, so a decision
    uses the newest odometry delivered. Dropped samples are logged (throttled) and
    counted in :attr:`drops` with the buffer's reasons and ``unreadable``.
    :attr:`ego_seen` tells whether an ego sample was kept since the start or the last
    :meth:`reset` (a decision without an ego is then a fault, not a start)."""

    def __init__(self, node: Node, *, dt: float, track_timeout: float,
                 max_extrapolation: float) -> None:
        self._node = node
        self.buffer = TrackBuffer(dt=dt, track_timeout=track_timeout,
                                  max_extrapolation=max_extrapolation)
        self.max_age = 0.0  #: unused by the rate trigger (kept for the live parameter)
        self._unreadable = 0
        self.ego_seen = False
        self._sub_ego = subscribe(node, Odometry, EGO_ODOM, self._ego, raw=True)
        self._sub_agents = subscribe(node, Odometry, AGENTS_ODOM, self._agent, raw=True)

    @property
    def drops(self) -> dict[str, int]:
        """Dropped inputs by reason (see :mod:`pcpg_msgs_py.tracks`; ``unreadable``)."""
        counts = self.buffer.drops.counts
        if self._unreadable:
            counts["unreadable"] = self._unreadable
        return dict(sorted(counts.items()))

    def snapshot_at(self, t: float, *, only: frozenset[str] | None = None) -> TrackedSnapshot:
        """The state at decision time ``t`` [s] from the newest odometry."""
        take_queued(self._sub_ego, self._ego_one)
        take_queued(self._sub_agents, self._agent_one)
        tracked = self.buffer.snapshot_at(t, only=only)
        if tracked.timed_out:
            self._node.get_logger().warning(
                f"t={t:.3f} s: track(s) {', '.join(shown_id(i) for i in tracked.timed_out)}"
                f" dropped: no odometry within track_timeout {self.buffer.track_timeout} s "
                "of the decision time.", throttle_duration_sec=5.0)
        return tracked

    def reset(self) -> None:
        """Forget every track (a clock jump)."""
        self.buffer.reset()
        self.ego_seen = False

    def _ego(self, msg: bytes) -> None:
        self._ego_one(msg)
        take_queued(self._sub_ego, self._ego_one)

    def _agent(self, msg: bytes) -> None:
        self._agent_one(msg)
        take_queued(self._sub_agents, self._agent_one)

    def _ego_one(self, msg: bytes | Odometry) -> None:
        if self._feed(self.buffer.add_ego, msg):
            self.ego_seen = True

    def _agent_one(self, msg: bytes | Odometry) -> None:
        self._feed(self.buffer.add_agent, msg)

    def _feed(self, add: Callable[[MsgObservation], str | None], msg: bytes | Odometry
              ) -> bool:
        """Add one sample; whether it was kept."""
        reason = feed_odometry(self._node, add, msg)
        self._unreadable += reason == UNREADABLE
        return reason is None


def reset_memories(stage: Predictor | Corrector, references: LaneReferenceInput,
                   inputs: OdometryInput | TrackInput | None) -> None:
    """After a clock jump: the stage forgets its last tick (omega, the K2 box, the bound
    monitor) and its lanes, the lane references their stamps (those in force are given
    again), the odometry input its samples."""
    stage.reset()
    stage.beliefs.reset()
    references.reset()
    if inputs is not None:
        inputs.reset()


def watch_clock_jumps(node: Node, threshold: float, reset: Callable[[], None]) -> object:
    """Call ``reset()`` (after one WARN) when ``node``'s clock jumps backwards, or forwards
    by more than ``threshold`` [s] (see the module text); return the handle to keep (the
    callback lives as long as it)."""

    def jumped(jump: TimeJump) -> None:
        delta = jump.delta.nanoseconds * 1e-9
        now = now_seconds(node)
        if now - delta <= 0.0:  # from "no time yet" to the first /clock
            return
        way = "back" if delta < 0 else "forward"
        node.get_logger().warning(
            f"The clock jumped {way} by {abs(delta):.3f} s (to {now:.3f} s; "
            f"jump_threshold {threshold} s): the planner's memories (latched lanes, omega, "
            "the K2 box) and the inputs are reset; planning resumes at the next decision.")
        reset()

    return node.get_clock().create_jump_callback(
        JumpThreshold(min_forward=Duration(nanoseconds=max(1, round(threshold * 1e9))),
                      min_backward=Duration(nanoseconds=-1), on_clock_change=False),
        post_callback=jumped)
