"""``pcpg-sim``: a scenario world as an rclpy node.

Each tick t it publishes ``/clock`` = t, one ``agents/odom`` per surrounding agent and
``ego/odom``, all stamped t; the other agents decide with their own (true) policies inside
the world (once the ego's command for t is in, so not inside the round trip); the ego's
acceleration comes from ``ego/cmd_accel``. Lockstep (default): the world steps when the
command answering t arrives, or after ``timeout`` s of wall time with a warning, holding
the last command. Free-run: it steps on a wall timer every dt / ``speed`` s with the
newest command. The first tick waits until ``subscribers`` odometry subscribers and a
command publisher are matched (a planner node has its odometry subscriptions only while
active, so an inactive one is not counted) and every condition in ``start_conditions``
holds (``pcpg run``: every reader of the graph has matched every writer of its topic). A
scenario that knows its lanes as polylines (``lane_paths(sample)``, e.g. ``oncoming_arc``,
or ``oncoming`` with road edges; an empty answer: none) publishes them once on
``pcpg/lane_references`` (latched, stamped 0) just before the first tick, so the planner
nodes are given the lanes and road edges the ROS-free runs set directly. An ego whose
lane and desired speed a behaviour layer of the scenario chooses each tick (its policy's
``references(stamp, ego, others)``, e.g. ``highway4``'s lane changes) has them published
every tick instead, stamped with the tick, before its odometry: every lane, the ego's as
chosen with its desired speed. After the scenario's duration it stops and reports the
run's metrics (``summary``, printed as JSON by ``pcpg-sim``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory

from pcpg_msgs_py import (
    AGENTS_ODOM,
    CLOCK,
    CMD,
    CORRECTED,
    CORRECTOR_STATUS,
    DIAGNOSTICS,
    EGO_ODOM,
    LANE_REFERENCES,
    PREDICTION,
    PREDICTOR_STATUS,
    LaneReference,
    LaneReferences,
    MsgsError,
    from_accel,
    from_time,
    from_trajectory,
    parse_status,
    qos_profile,
    read_diagnostics,
    seconds_to_ns,
    to_lane_references,
)
from pcpg_msgs_py.cdr import (
    accel_from_cdr,
    clock_cdr,
    diagnostics_from_cdr,
    odometry_cdr,
    trajectory_from_cdr,
)
from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.nodes.adapters import message_observation
from pcpg_planner.nodes.entry import run_node
from pcpg_planner.nodes.inputs import steady_clock, take_queued
from pcpg_planner.nodes.params import NodeParam, declare_node_params, declare_section, help_text

from .. import jsonout
from ..core.scenarios import SCENARIOS, sampled
from ..core.world import RunTrace
from ..lockstep import LOCKSTEP_TIMEOUT
from .loop import SimLoop

__all__ = ["NODE_PARAMS", "SimNode", "main"]

_STATUS = (PREDICTOR_STATUS, CORRECTOR_STATUS)
NODE_PARAMS = (
    NodeParam("scenario_name", "oncoming", "Scenario world to run.",
              choices=sampled()),
    NodeParam("seed", 0, "Seed of the scenario's random parameters (as pcpg sim --seed).",
              lo=0, hi=2**31 - 1),
    NodeParam("run", 0, "Run index within the seed (as pcpg sim --run).", lo=0, hi=2**31 - 1),
    NodeParam("lockstep", True, "Step when the command of the tick arrives (true) or on a "
              "wall timer every dt/speed (false, free-run)."),
    NodeParam("timeout", LOCKSTEP_TIMEOUT, "Lockstep: wall time to wait for a tick's "
              "command before stepping with the last command (and a warning): a liveness "
              "watchdog, far above a decision on a loaded machine, since holding changes "
              "the run (pcpg_sim.lockstep).", unit="s", lo=1e-3, hi=3600.0),
    NodeParam("speed", 1.0, "Free-run: sim seconds per wall second.", lo=0.01, hi=1000.0),
    NodeParam("subscribers", 2, "Odometry subscribers (predictor, corrector, recorders) "
              "to wait for before the first tick.", lo=0, hi=64),
    NodeParam("collect_decisions", True, "Subscribe to the planner's predictions and "
              "diagnostics, so the summary has decision times and the trace can be plotted."),
    NodeParam("drain_timeout", 1.0, "Wall time to wait after the last step for the "
              "planner's outputs of the last tick.", unit="s", lo=0.0, hi=60.0),
)


def lane_references(paths: dict[str, Any],
                    sizes: dict[str, tuple[float, float]] | None = None, stamp: float = 0.0,
                    speeds: dict[str, float] | None = None) -> LaneReferences:
    """Each agent's :class:`~pcpg_planner.core.lanes.LanePath` as the reference of
    ``pcpg/lane_references`` that applies from the tick ``stamp`` (default the first),
    with its car's footprint from ``sizes`` (id -> (length, width) [m]): odometry does
    not carry it, and without it the nodes would plan with the default 4.4 m x 1.8 m;
    and the desired speed of ``speeds`` (speeds kept for the agents not in it). A side
    without an edge (infinite in the LanePath) is sent empty, as the message says it."""
    def edge(side: Any) -> tuple[float, ...]:
        values = tuple(float(v) for v in side)
        return values if all(math.isfinite(v) for v in values) else ()

    refs = []
    for agent_id, path in paths.items():
        pts = [(float(x), float(y)) for x, y in path.points]
        d = path.points[1] - path.points[0]
        length, width = (sizes or {}).get(agent_id, (math.nan, math.nan))
        speed = float((speeds or {}).get(agent_id, math.nan))
        refs.append(dataclasses.replace(
            LaneReference.along(agent_id, pts[0], d, speed), polyline=tuple(pts),
            offset=float(path.offset), left=edge(path.left), right=edge(path.right),
            length=float(length), width=float(width)))
    return LaneReferences(stamp=float(stamp), references=tuple(refs))


class SimNode(Node):
    """The scenario world; commands in, clock and odometry out (translation only)."""

    def __init__(self, name: str = "pcpg_sim", **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.opts = opts = declare_node_params(self, NODE_PARAMS)
        entry = SCENARIOS[opts["scenario_name"]]
        planner = declare_section(self, "planner", PlannerConfig)
        self.scenario = entry.scenario(declare_section(self, "scenario", entry.config), planner)
        self.sample = self.scenario.sample(np.random.default_rng([opts["seed"], opts["run"]]))
        self.loop = SimLoop(self.scenario, self.sample)
        self.finished: Future = Future()
        self.summary: dict[str, Any] | None = None
        self.trace: RunTrace | None = None
        self._latest: np.ndarray | None = None  # the command answering the current tick
        self._running = self._done = False
        self._t0 = self._wall = self._done_at = 0.0
        self._cpu = 0.0  # process CPU time [s] at the first tick, then over the ticks
        self.pub_clock = self.create_publisher(Clock, CLOCK, qos_profile(CLOCK))
        self.pub_ego = self.create_publisher(Odometry, EGO_ODOM, qos_profile(EGO_ODOM))
        self.pub_agents = self.create_publisher(Odometry, AGENTS_ODOM, qos_profile(AGENTS_ODOM))
        paths = getattr(self.scenario, "lane_paths", None)
        lanes = paths(self.sample) if paths is not None else {}  # none: lines latched
        sizes = {a.id: (a.length, a.width) for a in self.loop.world.agents}
        self.lanes_msg = to_lane_references(lane_references(lanes, sizes)) if lanes else None
        self.lanes, self.sizes = lanes, sizes
        #: the ego's behaviour layer (None: its lanes are the scenario's, sent once)
        self.behaviour = getattr(self.loop.world.agents[0].policy, "references", None) \
            if lanes else None
        self.pub_lanes = (self.create_publisher(MultiDOFJointTrajectory, LANE_REFERENCES,
                                                qos_profile(LANE_REFERENCES))
                          if self.lanes_msg is not None else None)
        # raw: every per-tick message is read from its CDR bytes (pcpg_msgs_py.cdr)
        self.sub_cmd = self.create_subscription(AccelStamped, CMD, self.on_cmd, qos_profile(CMD),
                                                raw=True)
        # The planner's outputs are kept as they come and read once the tick's command is
        # applied (:meth:`read_outputs`): reading them is the sim's bookkeeping, kept out
        # of the round trip it measures (in one process it would run inside it).
        self._outputs: list[tuple[Any, Any]] = []  # (subscription, its callback)
        self._kept: list[tuple[Any, Any]] = []  # (reader, message) not read yet
        if opts["collect_decisions"]:
            readers = [(MultiDOFJointTrajectory, PREDICTION, functools.partial(
                self.on_trajectory, corrected=False)), (MultiDOFJointTrajectory, CORRECTED,
                functools.partial(self.on_trajectory, corrected=True)),
                (DiagnosticArray, DIAGNOSTICS, self.on_diagnostics)]
            for msg_type, topic, reader in readers:
                def keep(msg: Any, reader: Any = reader) -> None:
                    self._kept.append((reader, msg))
                    if self._done:  # after the last step: nothing to wait for
                        self.read_outputs()
                self._outputs.append((self.create_subscription(
                    msg_type, topic, keep, qos_profile(topic), raw=True), keep))
        # Timers are never cancelled from another callback (rclpy raises if a timer found
        # ready is cancelled before it is taken): a watchdog checks the deadlines instead.
        steady = steady_clock()
        watch = max(1e-3, min(0.05, opts["timeout"] / 4, opts["drain_timeout"] / 4 or 0.05))
        self.create_timer(watch, self.on_watchdog, clock=steady)
        self.step_timer = self.create_timer(planner.dt / opts["speed"], self.on_step,
                                            clock=steady, autostart=False)  # free-run
        self.start_timer = self.create_timer(0.01, self.on_start, clock=steady)
        self._waited = time.monotonic()
        #: further conditions of the first tick: a callable returning what is still
        #: missing (empty when ready), e.g. the graph's unmatched topics
        self.start_conditions: list[Any] = []

    # -- ticks ---------------------------------------------------------------------------
    def on_start(self) -> None:
        subs = min(self.pub_ego.get_subscription_count(), self.pub_agents.get_subscription_count())
        if self.pub_lanes is not None:
            subs = min(subs, self.pub_lanes.get_subscription_count())
        connected = subs >= self.opts["subscribers"] and self.sub_cmd.get_publisher_count() >= 1
        missing = [m for cond in self.start_conditions for m in cond()] if connected else []
        if connected and not missing:
            self.start_timer.cancel()  # its own callback: safe
            self.get_logger().info(f"Graph connected; running {self.scenario.name} "
                                   f"{'lockstep' if self.opts['lockstep'] else 'free-run'}, "
                                   f"sample {self.sample}.")
            self._running, self._t0, self._cpu = True, time.perf_counter(), time.process_time()
            if self.pub_lanes is not None and self.behaviour is None:
                self.pub_lanes.publish(self.lanes_msg)
            self.publish_tick()
            if not self.opts["lockstep"]:
                self.step_timer.reset()
        elif time.monotonic() - self._waited > 5.0:
            self._waited = time.monotonic()
            self.get_logger().warning(
                f"Waiting for {self.opts['subscribers']} subscribers of {EGO_ODOM} and "
                f"{AGENTS_ODOM} (have {subs}) and a publisher of {CMD} "
                f"(have {self.sub_cmd.get_publisher_count()})"
                + (f"; not matched yet: {', '.join(missing)}." if missing else "."))

    def publish_tick(self) -> None:
        """Publish tick t: /clock, the agents' odometry, the ego's. All are serialized
        first (no rclpy message objects) and then sent back to back, so a planner woken
        by the clock finds the odometry already there instead of waking a second time;
        the tick counts as sent from its first message."""
        t = self.loop.stamp
        self._latest = None
        obs = self.loop.observations()
        if self.behaviour is not None and self.pub_lanes is not None:
            path, speed = self.behaviour(t, obs[0], obs[1:])
            self.pub_lanes.publish(to_lane_references(lane_references(
                {**self.lanes, obs[0].id: path}, self.sizes, t, {obs[0].id: speed})))
        clock = clock_cdr(t)
        agents = [odometry_cdr(message_observation(o, t)) for o in obs[1:]]
        ego = odometry_cdr(message_observation(obs[0], t))
        self.loop.sent = time.perf_counter()
        self.pub_clock.publish(clock)
        for data in agents:
            self.pub_agents.publish(data)
        self.pub_ego.publish(ego)

    def on_cmd(self, msg: bytes | AccelStamped) -> None:
        try:
            cmd = accel_from_cdr(msg) if isinstance(msg, bytes) else from_accel(msg)
        except MsgsError as exc:
            self.get_logger().warning(f"Unreadable command: {exc}", throttle_duration_sec=5.0)
            return
        if self._done or seconds_to_ns(cmd.stamp) != seconds_to_ns(self.loop.stamp):
            return  # not the tick being waited for (late, or a repeat)
        self._latest = np.array(cmd.acceleration, float)
        if self.opts["lockstep"]:
            self.advance(self._latest)

    def on_step(self) -> None:  # free-run: every dt / speed of wall time
        if not self._done:
            if self._latest is None:
                self._warn_unanswered(self.step_timer.timer_period_ns * 1e-9)
            self.advance(self._latest)

    def on_watchdog(self) -> None:
        now = time.perf_counter()
        if self._done and now - self._done_at >= self.opts["drain_timeout"]:
            self.finish()
        elif (self._running and not self._done and self.opts["lockstep"]
              and now - self.loop.sent >= self.opts["timeout"]):
            self._warn_unanswered(self.opts["timeout"])
            self.advance(None)

    def _warn_unanswered(self, waited: float) -> None:
        self.get_logger().warning(f"No command for t={self.loop.stamp:.3f} s within "
                                  f"{waited:.3f} s; holding the last command.",
                                  throttle_duration_sec=5.0)

    def advance(self, command: np.ndarray | None) -> None:
        self.loop.apply(command)
        for sub, keep in self._outputs:  # the tick's outputs already in, before the next
            take_queued(sub, keep)
        self.read_outputs()
        if not self.loop.done:
            self.publish_tick()
            return
        self._done, self._done_at = True, time.perf_counter()
        self._wall = self._done_at - self._t0
        self._cpu = time.process_time() - self._cpu
        self._maybe_finish()

    # -- the planner's outputs, for the trace ----------------------------------------------
    def read_outputs(self) -> None:
        """Read the planner's outputs kept so far into the trace."""
        kept, self._kept = self._kept, []
        for reader, msg in kept:
            reader(msg)

    def on_trajectory(self, msg: bytes | MultiDOFJointTrajectory, corrected: bool) -> None:
        try:
            data = trajectory_from_cdr(msg) if isinstance(msg, bytes) \
                else from_trajectory(msg) if msg.points else None
            if data is not None:
                self.loop.recorder.add_prediction(data, corrected=corrected)
        except MsgsError as exc:
            self.get_logger().warning(f"Unreadable trajectory: {exc}")
        self._maybe_finish()

    def on_diagnostics(self, msg: bytes | DiagnosticArray) -> None:
        try:
            stamp, statuses = diagnostics_from_cdr(msg) if isinstance(msg, bytes) \
                else (from_time(msg.header.stamp), read_diagnostics(msg))
        except MsgsError as exc:
            self.get_logger().warning(f"Unreadable diagnostics: {exc}", throttle_duration_sec=5.0)
            return
        for name, (_, _, values) in statuses.items():
            if name in _STATUS:
                try:
                    self.loop.recorder.add_status(stamp, parse_status(name, values))
                except MsgsError as exc:
                    self.get_logger().warning(f"Unreadable diagnostics: {exc}",
                                              throttle_duration_sec=5.0)
        self._maybe_finish()

    def _maybe_finish(self) -> None:
        if self._done and (not self.opts["collect_decisions"] or self.loop.recorder.has_outputs(
                self.loop.recorder.ticks[-1].stamp)):
            self.finish()

    def finish(self) -> None:
        if self.finished.done():
            return
        self.trace, metrics, timing = self.loop.result()
        self.summary = {
            "scenario": self.scenario.name, "seed": self.opts["seed"], "run": self.opts["run"],
            "mode": "lockstep" if self.opts["lockstep"] else "free-run",
            "sample": self.sample, "steps": self.scenario.steps, "wall_time_s": self._wall,
            "cpu_time_s": self._cpu,  # this process's, all of its threads and nodes
            **timing, "metrics": dataclasses.asdict(metrics)}
        self.get_logger().info(f"Run finished: {timing['ticks']} ticks, collision "
                               f"{metrics.collision}, min distance {metrics.min_distance:.2f} m.")
        self.finished.set_result(self.summary)


USAGE = f"""usage: pcpg-sim [--help] [--ros-args ...]

The scenario simulator node: publishes /clock, ego/odom and agents/odom each tick,
applies ego/cmd_accel, prints a JSON summary of the run's metrics at the end.

  pcpg-sim --ros-args --params-file config/oncoming.yaml -p seed:=3
  pcpg-sim --ros-args -p lockstep:=false -p speed:=2.0

parameters:
{help_text([("planner", PlannerConfig)]
          + [("scenario", SCENARIOS[n].config) for n in sampled()],
           NODE_PARAMS)}"""


def _print_summary(node: SimNode) -> int:
    print(jsonout.dumps(node.summary), flush=True)
    return 0


def main(args: list[str] | None = None) -> int:
    return run_node("pcpg-sim", USAGE, SimNode, args, after=_print_summary)


if __name__ == "__main__":
    raise SystemExit(main())
