"""What the nodes share: adapters between the message layer's value types and the core's,
the odometry input (snapshot assembly with a grace flush), the lane-reference input
(``pcpg/lane_references`` given to the planner), the diagnostics each node publishes, and
the executables' ``main``.

The adapters are here rather than in ``pcpg_msgs_py`` because that layer does not import
the core: it speaks its own plain types (``Observation`` with a yaw, ``PredictionData``
with per-step accelerations), and the core speaks heading vectors and constant actions.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidHandle
from rclpy.node import Node
from trajectory_msgs.msg import MultiDOFJointTrajectory

from pcpg_msgs_py import (
    AGENTS_ODOM,
    EGO_ODOM,
    LANE_REFERENCES,
    LaneReferences,
    MsgsError,
    PredictionData,
    Snapshot,
    SnapshotAssembler,
    check_lane_references,
    from_lane_references,
    from_odometry,
    odometry_from_cdr,
    qos_profile,
    seconds_to_ns,
)
from pcpg_msgs_py import Observation as MsgObservation
from pcpg_planner.core.errors import ConfigError, PCPGError
from pcpg_planner.core.planner import (
    Decision,
    Diagnostics,
    Observation,
    PCPGPlanner,
    Prediction,
    PredictorResult,
)

__all__ = [
    "CORRECTOR_STATUS",
    "FAULTS",
    "PREDICTOR_STATUS",
    "FaultPlan",
    "LaneReferenceInput",
    "OdometryInput",
    "apply_lane_references",
    "core_prediction",
    "corrector_values",
    "decision_diagnostics",
    "drop_note",
    "heading_of",
    "input_drops",
    "message_observation",
    "prediction_data",
    "predictor_values",
    "run_node",
    "steady_clock",
    "to_core",
    "warm_up",
    "with_drops",
]

PREDICTOR_STATUS = "pcpg_predictor"
"""DiagnosticStatus name of the predictor's figures."""
CORRECTOR_STATUS = "pcpg_corrector"
"""DiagnosticStatus name of the corrector's figures."""


def steady_clock() -> Clock:
    """A wall (steady) clock for timers that must run while sim time stands still."""
    return Clock(clock_type=ClockType.STEADY_TIME)


# -- value adapters ----------------------------------------------------------------------
_SNAP = 1e-15


def heading_of(yaw: float) -> np.ndarray:
    """The unit heading of ``yaw`` [rad], with the ~1e-16 residues of cos(pi/2) and
    sin(pi) set to 0, so an axis-aligned lane is exactly axis-aligned, as the ROS-free
    world's heading vectors are (that keeps a ROS run bit-identical to ``simulate()``)."""
    h = np.array([math.cos(yaw), math.sin(yaw)])
    h[np.abs(h) < _SNAP] = 0.0
    return h


def to_core(obs: MsgObservation) -> Observation:
    """The core's observation of one agent (the lane heading from the odometry's yaw)."""
    heading = None if obs.yaw is None else heading_of(obs.yaw)
    return Observation(id=obs.agent_id, position=np.array(obs.position, float),
                       velocity=np.array(obs.velocity, float), heading=heading,
                       length=obs.length, width=obs.width)


def message_observation(obs: Observation, stamp: float) -> MsgObservation:
    """The message layer's observation of a core observation (yaw from its heading)."""
    yaw = None if obs.heading is None else math.atan2(obs.heading[1], obs.heading[0])
    return MsgObservation(agent_id=obs.id, stamp=stamp, position=tuple(obs.position),
                          velocity=tuple(obs.velocity), yaw=yaw, length=obs.length,
                          width=obs.width)


def snapshot_to_core(snapshot: Snapshot) -> tuple[Observation, list[Observation]]:
    """(ego, others) of a snapshot that has its ego."""
    if snapshot.ego is None:
        raise MsgsError(f"The snapshot at {snapshot.stamp} s has no ego.")
    return to_core(snapshot.ego), [to_core(a) for a in snapshot.agents]


def prediction_data(stamp: float, dt: float, pred: Prediction) -> PredictionData:
    """A core prediction (constant actions) as the message layer's per-step trajectory."""
    steps = pred.positions.shape[0]
    acc = np.broadcast_to(pred.accelerations[None], (steps, *pred.accelerations.shape))
    return PredictionData(stamp=stamp, ids=pred.ids, dt=dt, positions=pred.positions,
                          velocities=pred.velocities, accelerations=acc)


def core_prediction(data: PredictionData) -> Prediction:
    """A decoded ``pcpg/prediction`` as a core prediction; its actions are left for the
    corrector to read from the (constant) world accelerations of step 0."""
    return Prediction(ids=data.ids, actions={}, positions=np.array(data.positions),
                      velocities=np.array(data.velocities),
                      accelerations=np.array(data.accelerations[0]))


# -- fault injection (test-only) ---------------------------------------------------------
FAULTS = ("exception", "nonconvergence", "overrun")
"""Faults the test-only ``fault_injection`` parameter can inject into a node's solves."""


class FaultPlan:
    """Test-only: which of a node's solves fail on purpose, by the solve's index.

    Parsed from the ``fault_injection`` parameter, read once at start: comma-separated
    ``fault@index`` items (``"exception@3,overrun@5,nonconvergence@7"``), where index
    counts this node's calls of ``PCPGPlanner.predict`` (predictor) or ``correct``
    (corrector) from 0. Installed as the planner's ``inject`` hook. Empty: no faults.
    """

    def __init__(self, spec: str, *, key: str = "fault_injection") -> None:
        self.faults: dict[int, str] = {}
        self.calls = 0
        for item in filter(None, (x.strip() for x in spec.split(","))):
            kind, _, index = item.partition("@")
            if kind not in FAULTS or not index.isdigit():
                raise ConfigError(
                    f"'{key}' = {spec!r} is not allowed: item {item!r} must be fault@index "
                    f"with fault one of {', '.join(FAULTS)} and index a whole number >= 0.")
            self.faults[int(index)] = kind

    def __call__(self, stage: str) -> str | None:
        fault = self.faults.get(self.calls)
        self.calls += 1
        return fault


def warm_up(planner: Any, max_others: int, *, correct: bool) -> None:
    """Build the solver problems of every game size up to ``max_others`` + 1 players now
    (a node with a player cap knows them all), so no tick pays a build later and memory
    stops growing after start. Runs dummy ticks through the public API, then forgets
    them (``reset``). Nothing more to do without a cap.

    Each size then gets more dummy ticks through the solver paths a tick takes only when SQP
    fails (``SolverOptions.for_solver_path``, on a copy of the planner that shares its
    problem cache): every local solve by IPOPT, then every potential local solve by the
    projected Newton method. Their first use
    pages in code and sizes the heap once (IPOPT and MUMPS, LAPACK's ``eigh``): in a soak's
    predictor that came as RSS steps of +3.5 and +0.9 MB at the first SQP failure, minutes
    into a run (docs/reliability.md, "Memory"; ``tools/rss_probe.py``). With ``correct`` the
    SQP and IPOPT ticks run once per count of others alongside the ego (0..n), so each of
    the corrector's constraint-subset problems is solved, not only built (a problem's first
    solve allocates its workspace). The answers of these ticks are dropped too, so no
    decision depends on them. (The solvers' statistics keys stay interned because each
    problem keeps its last statistics, ``nlp.LocalProblem``.)"""
    if max_others <= 0:
        return
    ego = Observation(id="ego", position=np.zeros(2), velocity=np.array([0.0, 5.0]))
    inject, planner.inject = planner.inject, None  # warm-up solves are not counted
    try:
        for path in ("sqp", "ipopt", "newton"):
            forced = planner.with_options(planner.options.for_solver_path(path))
            for n in range(max_others + 1):
                # the corrector solves the safe problem with the constraints of the
                # `near` others only when the rest cannot reach the ego (one problem
                # per subset size): one tick per count of near others builds and
                # solves each; the predictor's problem depends on n alone
                for near in range(n + 1) if correct and path != "newton" else (0,):
                    _warm_tick(forced, ego, n, near, correct=correct and path != "newton")
    finally:
        planner.inject = inject


#: Where the warm-up's "near" others drive: alongside the ego, 7 m to its side, at its
#: speed, so the ego's reach touches their reachable sets (radii up to ~6 m at the first
#: tick) and their constraints are kept, while safe answers exist (at 5 m there were none
#: with two of them, and the constrained problem was never solved)
_NEAR = ((7.0, 0.0), (-7.0, 0.0), (7.0, 10.0), (-7.0, 10.0), (7.0, -10.0), (-7.0, -10.0))


def _warm_tick(planner: Any, ego: Observation, n: int, near: int, *, correct: bool) -> None:
    """One dummy tick of ``n`` others (predict, and correct if asked), forgotten: the
    first ``near`` alongside the ego (:data:`_NEAR`, another row 30 m on per six), the
    rest oncoming 40 m ahead (out of its reach)."""
    others = []
    for i in range(n):
        if i < near:
            x, y = _NEAR[i % len(_NEAR)]
            pos, vel = np.array([x, y + 30.0 * (i // len(_NEAR))]), np.array([0.0, 5.0])
        else:
            pos, vel = np.array([3.0 * i - 6.0, 40.0]), np.array([0.0, -5.0])
        others.append(Observation(id=f"warm{i}", position=pos, velocity=vel))
    result = planner.predict(0.0, ego, others, deadline=time.perf_counter() + 60.0)
    if correct:
        planner.correct(0.0, ego, others, result, deadline=time.perf_counter() + 60.0)
    planner.reset()


# -- diagnostics -------------------------------------------------------------------------
def _drops(counts: Mapping[str, int]) -> dict[str, object]:
    return {"dropped_inputs": sum(counts.values()),
            **{f"dropped.{k}": v for k, v in counts.items()}}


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


def predictor_values(result: PredictorResult, drops: Mapping[str, int]) -> tuple[str, str, dict]:
    """(level, message, values) of one predictor tick."""
    s = result.solve
    values: dict[str, object] = {
        "solve_time_s": result.time, "players": 0 if result.prediction is None
        else len(result.prediction.ids), "iterations": s.iterations if s else 0,
        "local_solves": s.local_solves if s else 0, "potential": s.value if s else math.nan,
        "converged": bool(s and s.success), "budget_exceeded": bool(s and s.budget_exceeded),
        "solver_fallback": bool(s and s.fallback_used), "fallback": result.fallback,
        **_drops(drops)}
    if result.fallback:
        return "ERROR", result.fallback, values
    if s is not None and (not s.success or s.budget_exceeded):
        return "WARN", "not converged" if not s.success else "time budget spent", values
    return "OK", "a+ found", values


def corrector_values(decision: Decision, drops: Mapping[str, int],
                     skipped: int) -> tuple[str, str, dict]:
    """(level, message, values) of one corrector tick."""
    d = decision.diagnostics
    values: dict[str, object] = {
        "corrector_time_s": d.corrector_time, "players": d.players,
        "iterations": d.iterations, "omega_norm": d.omega_norm, "safe": d.safe,
        "margin_m": d.margin, "fallback": d.fallback, "bound_held": d.bound_held,
        "bound_violations": d.bound_violations, "bound_ticks": d.bound_ticks,
        "empirical_c": d.empirical_c, "solver_fallback": d.solver_fallback,
        "skipped_ticks": skipped, **_drops(drops)}
    if d.fallback:
        return "ERROR", d.fallback, values
    if not d.safe:
        return "WARN", "no safe strategy: minimum-loss command", values
    if not d.bound_held:
        return "WARN", "Theorem 2 bound broken", values
    return "OK", "command sent", values


def decision_diagnostics(pred: Mapping[str, str], corr: Mapping[str, str]) -> Diagnostics:
    """The core's Diagnostics of one tick from the two nodes' status values (text)."""

    def num(table: Mapping[str, str], key: str, default: float = 0.0) -> float:
        return float(table[key]) if key in table else default

    def flag(table: Mapping[str, str], key: str, default: bool) -> bool:
        return table[key] == "true" if key in table else default

    return Diagnostics(
        predictor_time=num(pred, "solve_time_s"), corrector_time=num(corr, "corrector_time_s"),
        iterations=int(num(pred, "iterations") + num(corr, "iterations")),
        local_solves=int(num(pred, "local_solves")),
        potential=num(pred, "potential", math.nan), converged=flag(pred, "converged", False),
        players=int(num(corr, "players", num(pred, "players"))),
        omega_norm=num(corr, "omega_norm"), safe=flag(corr, "safe", True),
        margin=num(corr, "margin_m", math.inf),
        fallback=corr.get("fallback", "") or pred.get("fallback", ""),
        solver_fallback=flag(pred, "solver_fallback", False)
        or flag(corr, "solver_fallback", False),
        budget_exceeded=flag(pred, "budget_exceeded", False),
        bound_held=flag(corr, "bound_held", True),
        bound_violations=int(num(corr, "bound_violations")),
        bound_ticks=int(num(corr, "bound_ticks")), empirical_c=num(corr, "empirical_c"))


# -- odometry input ----------------------------------------------------------------------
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
        self._max_age = max_age
        self._on_stale = on_stale
        self._ego_timeout = ego_timeout
        self._on_missing_ego = on_missing_ego
        self.assembler = SnapshotAssembler()
        self._own: dict[str, int] = {}  # drops counted here (too_old)
        self._waiting: tuple[float, float] | None = None  # (stamp, wall time of last input)
        self._last_input = time.monotonic()
        self._period = max(min(grace, ego_timeout) / 4.0, 0.005)
        self._last_check = time.monotonic()
        # raw: the CDR bytes are read by odometry_from_cdr, no rclpy message objects
        self._sub_ego = node.create_subscription(Odometry, EGO_ODOM, self._ego,
                                                 qos_profile(EGO_ODOM), raw=True)
        self._sub_agents = node.create_subscription(Odometry, AGENTS_ODOM, self._agent,
                                                    qos_profile(AGENTS_ODOM), raw=True)
        node.create_timer(self._period, self._check, clock=steady_clock())

    @property
    def drops(self) -> dict[str, int]:
        """Dropped inputs by reason: the assembler's codes, ``too_old`` (snapshots
        older than ``max_age`` on the node's clock) and ``unreadable`` (bytes that are
        not an Odometry)."""
        return dict(sorted({**self.assembler.drops.counts, **self._own}.items()))

    def age(self, snapshot: Snapshot) -> float:
        """Age [s] of ``snapshot`` on the node's clock (sim time with use_sim_time)."""
        return self._node.get_clock().now().nanoseconds * 1e-9 - snapshot.stamp

    def _ego(self, msg: bytes | Odometry) -> None:
        self._feed(self.assembler.add_ego, msg)
        self._take_queued(self._sub_ego, self.assembler.add_ego)

    def _agent(self, msg: bytes | Odometry) -> None:
        self._feed(self.assembler.add_agent, msg)
        self._take_queued(self._sub_agents, self.assembler.add_agent)

    def _take_queued(self, sub: Any, add: Callable[[MsgObservation], str | None]) -> None:
        """Take the messages already queued on ``sub`` in this callback, as rclpy's
        executor takes one (``take_message`` until None, at most a tick's worth of the
        QoS depth). rclpy's executors take one message per subscription per wait set,
        which they rebuild in Python each time: 51 messages of one tick cost 51 waits
        (about 0.25 ms each here), and the ego of the next tick overtakes its agents."""
        for _ in range(sub.qos_profile.depth):
            try:
                with sub.handle:
                    got = sub.handle.take_message(sub.msg_type, sub.raw)
            except InvalidHandle:  # destroyed while shutting down
                return
            if got is None:
                return
            self._feed(add, got[0])

    def _feed(self, add: Callable[[MsgObservation], str | None], msg: bytes | Odometry) -> None:
        """One odometry message: serialized (the raw subscriptions) or an rclpy object."""
        what = "unreadable odometry"
        try:
            obs = odometry_from_cdr(msg) if isinstance(msg, (bytes, bytearray, memoryview)) \
                else from_odometry(msg)
            what = f"the odometry of {obs.agent_id!r} stamped {obs.stamp:.9f} s"
            reason = add(obs)
        except MsgsError as exc:
            self._own["unreadable"] = self._own.get("unreadable", 0) + 1
            reason = str(exc)
        if reason is not None:
            self._node.get_logger().warning(f"Dropped {what}: {reason}.",
                                            throttle_duration_sec=5.0)
        self._drain()

    def _drain(self) -> None:
        self._last_input = time.monotonic()
        if self._on_missing_ego is not None:
            for lost in self.assembler.pop_missing_ego():
                self._on_missing_ego(lost)
        for snapshot in self.assembler.pop_ready():
            age = self.age(snapshot)
            if self._max_age > 0.0 and age > self._max_age:
                self._own["too_old"] = self._own.get("too_old", 0) + 1
                self._node.get_logger().warning(
                    f"Snapshot {snapshot.stamp:.3f} s is {age:.3f} s old (max_age "
                    f"{self._max_age} s): not planned.", throttle_duration_sec=5.0)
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


# -- lane references ---------------------------------------------------------------------
_MAX_PENDING_REFERENCES = 32
"""Lane-reference messages a node keeps waiting for their tick (the newest are kept)."""


def apply_lane_references(planner: PCPGPlanner, refs: LaneReferences, ego_id: str) -> None:
    """Give ``planner`` the lane references of ``refs``: :meth:`PCPGPlanner.set_lane` for
    every agent in it (the line's direction from its yaw, as :func:`to_core` takes an
    odometry's), and, if ``refs`` has a finite speed for ``ego_id``, that desired speed in
    the planner's own cost (:meth:`PCPGPlanner.set_desired_speed`). The others'
    speeds are ignored: the planner assumes their desired speeds itself. Agents not in
    ``refs`` keep their lanes. The same step as :func:`pcpg_sim.core.merge.apply_plan`."""
    for ref in refs.references:
        planner.set_lane(ref.agent_id, ref.point, heading_of(ref.yaw))
        if ref.agent_id == ego_id and not math.isnan(ref.speed):
            planner.set_desired_speed(ref.speed)


class LaneReferenceInput:
    """``pcpg/lane_references`` -> the references in force at each tick, given to a planner.

    A valid message waits (by stamp) until a tick is due for it: at the tick of stamp t
    the newest message stamped <= t is applied (:func:`apply_lane_references`) and the
    older ones are forgotten; later ones keep waiting. Before choosing, :meth:`apply`
    takes the messages already queued on the subscription, so a reference published
    before a tick's odometry applies to that tick even when the executor would have run
    the odometry callback first. No message at all: the planner keeps the lanes it
    latches from each agent's first odometry and the configured desired speed, as before
    the topic existed. A message that cannot be decoded or fails
    :func:`~pcpg_msgs_py.validate.check_lane_references` is dropped as a whole (logged,
    counted in :attr:`drops` as ``lane_reference.<reason>``); the references in force
    stay. One stamped before the one in force is superseded by it and ignored.
    """

    def __init__(self, node: Node) -> None:
        self._node = node
        self.pending: dict[int, LaneReferences] = {}
        self.current: LaneReferences | None = None  #: the references in force, if any
        self._current_ns = -1
        self._drops: dict[str, int] = {}
        self.sub = node.create_subscription(MultiDOFJointTrajectory, LANE_REFERENCES,
                                            self.on_message, qos_profile(LANE_REFERENCES))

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
            of = f" (agent {agent!r})" if agent else ""
            self._drop(reason, f"the lane references stamped {refs.stamp:.9f} s for "
                       f"{list(refs.ids)}: {reason}{of}")
            return
        ns = seconds_to_ns(refs.stamp)
        if ns < self._current_ns:
            return  # superseded by the references in force
        self.pending[ns] = refs
        for old in sorted(self.pending)[:-_MAX_PENDING_REFERENCES]:
            del self.pending[old]

    def _drop(self, reason: str, text: str) -> None:
        key = f"lane_reference.{reason}"
        self._drops[key] = self._drops.get(key, 0) + 1
        self._node.get_logger().warning(f"Dropped {text}; the references in force stay.",
                                        throttle_duration_sec=5.0)

    def take_queued(self) -> None:
        """Take the messages already queued on the subscription (at most its depth)."""
        for _ in range(self.sub.qos_profile.depth):
            try:
                with self.sub.handle:
                    got = self.sub.handle.take_message(self.sub.msg_type, self.sub.raw)
            except InvalidHandle:  # destroyed while shutting down
                return
            if got is None:
                return
            self.on_message(got[0])

    def apply(self, planner: PCPGPlanner, stamp: float, ego_id: str) -> LaneReferences | None:
        """Give ``planner`` the references due at the tick ``stamp`` [s] (``ego_id``: the
        snapshot's ego); return the references in force (None: none ever came)."""
        self.take_queued()
        ns = seconds_to_ns(stamp)
        due = sorted(k for k in self.pending if k <= ns)
        if due:
            refs = self.pending[due[-1]]
            for k in due:
                del self.pending[k]
            apply_lane_references(planner, refs, ego_id)
            self.current, self._current_ns = refs, due[-1]
        return self.current

    def values(self, planner: PCPGPlanner) -> dict[str, object]:
        """Diagnostic values of the references in force (none while none came, so a run
        without the topic reports what it always did)."""
        if self.current is None:
            return {}
        return {"lane_reference_stamp": self.current.stamp,
                "lane_reference_agents": len(self.current.references),
                "desired_speed": planner.self_cost.desired_speed}


def input_drops(*counts: Mapping[str, int]) -> dict[str, int]:
    """The drop counts of several inputs in one table, sorted by reason."""
    table: dict[str, int] = {}
    for c in counts:
        table.update(c)
    return dict(sorted(table.items()))


# -- executables -------------------------------------------------------------------------
def _user_args(argv: Sequence[str]) -> list[str]:
    from rclpy.utilities import remove_ros_args

    return list(remove_ros_args(args=["prog", *argv])[1:])


def run_node(prog: str, usage: str, factory: Callable[[], Node], args: list[str] | None,
             *, after: Callable[[Any], int] | None = None) -> int:
    """``main`` of a node executable: ``--help`` before init, errors as one sentence,
    a quiet end on Ctrl-C. Spins until the node's ``finished`` future (if any) is done,
    then returns ``after(node)`` (or 0)."""
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    argv = sys.argv[1:] if args is None else list(args)
    extra = _user_args(argv)
    if "-h" in extra or "--help" in extra:
        print(usage)
        return 0
    if extra:
        print(f"{prog}: error: unknown argument {extra[0]!r}; see {prog} --help.",
              file=sys.stderr)
        return 2
    rclpy.init(args=[prog, *argv])
    node = None
    try:
        node = factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        finished = getattr(node, "finished", None)
        if finished is None:
            executor.spin()
        else:
            executor.spin_until_future_complete(finished)
        return after(node) if after is not None else 0
    except (PCPGError, MsgsError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
