"""``pcpg-corrector``: snapshot + prediction -> omega -> ego best response -> ``ego/cmd_accel``.

Pairs each complete odometry snapshot of stamp t with the ``pcpg/prediction`` of the same
stamp (:class:`~pcpg_msgs_py.ticks.TickPairing`) and runs the corrector stage
(:meth:`~pcpg_planner.core.correction.Corrector.correct`, Algorithm 3): omega from the
observed velocities of t-1 and t and the a+(t-1) of the previous prediction it was given,
the corrected prediction, the safety-conscious best response. Publishes the command on
``ego/cmd_accel`` (stamped t, the tick it answers), the corrected prediction of the others
with the ego's response on ``pcpg/corrected_prediction``, diagnostics and markers. A tick
whose partner never comes is skipped (counted, warned) once a newer pair is complete.
``ego/cmd_accel`` is advertised only once a ``pcpg/prediction`` publisher is matched
(configured: also while inactive, when nothing is published on it; see
:mod:`~pcpg_planner.nodes.lifecycle`).
Faults get the core's braking fallback, flagged ERROR: a snapshot whose prediction has not
come ``prediction_timeout`` s (wall) after it (the predictor is down or late), a snapshot
older than ``max_age``, a failed or empty prediction, a failed corrector solve, and a tick
whose agents came without its ``ego/odom`` (``ego_timeout``): that tick is answered with
the brake on the ego state dead-reckoned from the last tick answered
(:func:`~pcpg_msgs_py.ticks.dead_reckon`: moved on by the last command, a speed that would
reverse stopping at 0), and the
status counts it in ``missing_ego_ticks``. Before any ego was seen there is no state to
brake from: such a tick gets the ERROR status and no command.

Like the predictor it subscribes ``pcpg/lane_references`` (optional): before the tick of
stamp t is corrected, the newest references stamped <= t are given to its stage (the
same :class:`~pcpg_planner.nodes.inputs.LaneReferenceInput` rule, so both planners pose
the same game), and its diagnostics carry the references in force.

All of the above is the ``lockstep`` trigger (the project's simulator passes it). With
``rate`` (the default: any other feed) the corrector keeps its own track buffer
(:class:`~pcpg_planner.nodes.rate.TrackInput`, the predictor's rules) and pairs by the
prediction's stamp (:class:`~pcpg_msgs_py.ticks.RatePairing`): a ``pcpg/prediction``
stamped t is answered *when it arrives*, for t: the ego and the agents the prediction
names, each track's newest odometry moved to t by the same rule (so both stages pose the
same game, and the corrector uses any odometry that came during the predictor's solve),
and eq. 16's observed actions from each track's own stamps. A prediction that is not
newer than the last one answered, or is stamped before the last clock reset or more
than a period ahead of the node's clock (another timeline), is ignored and counted
(``dropped.<reason>``); one older than ``max_age`` gets the braking fallback. Its own
timer at ``rate_hz`` (node clock) brakes on the state at its time when no prediction has
come for 1.5 periods (predictor down or late); a decision without a current ego
(``track_timeout``) brakes from the dead-reckoned ego as above. Before the first ego
odometry since the activation or the last clock reset there is nothing to command and
no decision. A clock jump (:func:`~pcpg_planner.nodes.rate.watch_clock_jumps`) resets
the stage's memories, its lanes, the inputs and the pairing.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped
from rclpy.event_handler import QoSSubscriptionMatchedInfo
from rclpy.publisher import Publisher
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from pcpg_msgs_py import (
    CMD,
    CORRECTED,
    CORRECTOR_STATUS,
    DIAGNOSTICS,
    MARKERS,
    PREDICTION,
    EgoCommand,
    MarkerStream,
    MsgsError,
    Snapshot,
    TickPairing,
    dead_reckon,
    drop_note,
    from_time,
    from_trajectory,
    make_markers,
    ns_to_seconds,
    seconds_to_ns,
    with_drops,
)
from pcpg_msgs_py import Observation as MsgObservation
from pcpg_msgs_py.cdr import (
    accel_cdr,
    cdr_stamp,
    diagnostics_cdr,
    trajectory_cdr,
    trajectory_from_cdr,
)
from pcpg_msgs_py.ticks import OVERDUE_PERIODS, RatePairing
from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.correction import Corrector
from pcpg_planner.core.decision import (
    Diagnostics,
    Observation,
    Prediction,
    PredictorResult,
    nearest_players,
)
from pcpg_planner.core.game import Model
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.testing.faults import FaultPlan

from .adapters import (
    core_prediction,
    corrector_headline,
    corrector_status,
    lane_reference_status,
    prediction_data,
    snapshot_to_core,
)
from .endpoints import advertise, subscribe
from .entry import run_node
from .inputs import LaneReferenceInput, OdometryInput, input_drops, steady_clock
from .lifecycle import LIFECYCLE_HELP, PlannerNode
from .live_params import LIVE_HELP
from .params import CORRECTOR_PARAMS, SOLVER_SECTION, help_text, others_model
from .rate import TrackInput, now_seconds, reset_memories, watch_clock_jumps
from .warmup import kernel_note, warm_kernel, warm_up

__all__ = ["NODE_PARAMS", "CorrectorNode", "main"]

NODE_PARAMS = CORRECTOR_PARAMS


class CorrectorNode(PlannerNode):
    """The corrector of the PCPG loop as a managed rclpy node (translation only;
    states and transitions: :mod:`~pcpg_planner.nodes.lifecycle`)."""

    def __init__(self, name: str = "pcpg_corrector", **kwargs: object) -> None:
        self.input: OdometryInput | TrackInput | None = None
        self.pub_cmd: Publisher | None = None  # advertised once a predictor is matched
        self.ticks: TickPairing[Snapshot, bytes | MultiDOFJointTrajectory] = TickPairing()
        #: (snapshot, max_players, ego, others) of the tick waiting for its prediction
        self._prepared: tuple[Snapshot, int, Observation, list[Observation]] | None = None
        super().__init__(name, NODE_PARAMS, **kwargs)

    def configure_stage(self, config: PlannerConfig, opts: dict[str, Any],
                        solver: SolverOptions) -> None:
        self.config = config
        self.opts = opts
        self.stage = Corrector(self.config, opts["method"], model=Model(opts["model"]),
                               options=solver, others_model=others_model(opts))
        compiled = warm_kernel(solver)  # the kernel path: compiled or loaded now
        self._path_note = f"solver path {solver.path}{kernel_note(compiled)}"
        if opts["fault_injection"]:
            self.stage.inject = FaultPlan(opts["fault_injection"])
        self.markers = bool(opts["publish_markers"])
        self.time_budget = self.config.time_budget  # live: the watchdog of each decision
        self.prediction_timeout = float(opts["prediction_timeout"])
        self.max_age = float(opts["max_age"])
        self.max_players = int(opts["max_players"])
        warm_up(self.stage, self.max_players)
        self.fallbacks = 0
        self._reported: dict[str, int] = {}
        self.ticks = TickPairing()
        self.missing_ego = 0  # ticks answered without their ego/odom
        self._ego: tuple[MsgObservation, tuple[float, float]] | None = None  # last answered
        self.pub_corrected = advertise(self, MultiDOFJointTrajectory, CORRECTED)
        self.pub_diagnostics = advertise(self, DiagnosticArray, DIAGNOSTICS)
        self.pub_markers = advertise(self, MarkerArray, MARKERS)
        self.marker_stream = MarkerStream()  # ns corrector/*: the predictor's stay
        subscribe(self, MultiDOFJointTrajectory, PREDICTION, self.on_prediction,
                  matched=self.on_matched, raw=True)  # CDR bytes, read by pcpg_msgs_py.cdr
        # before the odometry: a reference ready with a tick's odometry is taken first
        self.references = LaneReferenceInput(self)
        self.pairing = RatePairing(1.0 / opts["rate_hz"])
        self._ignored: dict[str, int] = {}  # predictions the rate trigger did not answer
        if opts["trigger"] == "lockstep":
            self.create_timer(min(0.05, self.prediction_timeout / 4), self.on_watchdog,
                              clock=steady_clock())
        self._jumps = watch_clock_jumps(self, opts["jump_threshold"], self.reset)
        self._method = opts["method"]

    def start_inputs(self) -> None:
        self.stage.reset()  # a fresh start: no last tick from before the activation
        self.ticks = TickPairing()
        self._ego = None
        if self.opts["trigger"] == "lockstep":
            self.input = OdometryInput(self, self.on_snapshot,
                                       grace=self.opts["snapshot_grace"], max_age=self.max_age,
                                       on_stale=self.on_stale,
                                       ego_timeout=self.opts["ego_timeout"],
                                       on_missing_ego=self.on_missing_ego)
        else:
            self.input = TrackInput(self, dt=self.config.dt,
                                    track_timeout=self.opts["track_timeout"],
                                    max_extrapolation=self.opts["max_extrapolation"])
            self.pairing.reset(now_seconds(self))
            self.create_timer(self.pairing.period, self.on_rate_timer)
        self.get_logger().info(f"Corrector ready: method {self._method}, {self._path_note}.")

    def stop_inputs(self) -> None:
        self.input = None

    def drop_stage(self) -> None:
        if self.pub_cmd is not None:
            self.destroy_publisher(self.pub_cmd)
            self.pub_cmd = None
        for name in ("stage", "references", "pub_corrected", "pub_diagnostics",
                     "pub_markers"):
            self.__dict__.pop(name, None)

    @property
    def skipped(self) -> int:
        """Ticks skipped so far (their snapshot or prediction never came)."""
        return self.ticks.skipped

    def _drops(self) -> dict[str, int]:
        return input_drops({} if self.input is None else self.input.drops,
                           self.references.drops, self._ignored)

    def on_matched(self, info: QoSSubscriptionMatchedInfo) -> None:
        """Advertise ``ego/cmd_accel`` once a prediction source is matched, so a lockstep
        sim that waits for a command publisher knows the whole pipeline is connected."""
        if self.pub_cmd is None and info.current_count > 0 and self.configured:
            self.pub_cmd = advertise(self, AccelStamped, CMD)
            self.get_logger().info("Prediction source matched: ego/cmd_accel advertised.")

    def on_snapshot(self, snapshot: Snapshot) -> None:
        if not self.active:
            return
        ns = seconds_to_ns(snapshot.stamp)
        if not self.ticks.add_snapshot(ns, snapshot, time.monotonic()):
            return  # the tick is done
        if ns not in self.ticks.predictions and snapshot.ego is not None:
            # its prediction is still on the way: the players now, beside its solve
            self._prepared = (snapshot, self.max_players, *self._players(snapshot))
        self._answer_complete()

    def _players(self, snapshot: Snapshot) -> tuple[Observation, list[Observation]]:
        """The tick's (ego, others) as the stage takes them (:func:`snapshot_to_core`, the
        ``max_players`` nearest): prepared when the snapshot came, if it is the snapshot
        prepared and the cap is the same, so the work waits beside the predictor's solve
        instead of after the prediction's arrival (the same pure functions of the
        snapshot either way)."""
        prepared, self._prepared = self._prepared, None
        if prepared is not None and prepared[0] is snapshot \
                and prepared[1] == self.max_players:
            return prepared[2], prepared[3]
        ego, others = snapshot_to_core(snapshot)
        return ego, nearest_players(ego, others, self.max_players)

    def on_prediction(self, msg: bytes | MultiDOFJointTrajectory) -> None:
        """One ``pcpg/prediction``: serialized (the raw subscription) or a message."""
        if not self.active:  # inactive: a prediction pairs with no tick
            return
        try:
            stamp = cdr_stamp(msg) if isinstance(msg, bytes) else from_time(msg.header.stamp)
        except MsgsError as exc:
            self.get_logger().warning(f"Unreadable prediction: {exc}",
                                      throttle_duration_sec=5.0)
            return
        if isinstance(self.input, TrackInput):
            self.on_rate_prediction(seconds_to_ns(stamp), msg, self.input)
        elif self.ticks.add_prediction(seconds_to_ns(stamp), msg):
            self._answer_complete()

    def reset(self) -> None:
        """Forget the stage's memories and lanes, the inputs, the pairing and the last ego
        state (a clock jump)."""
        if not self.configured:
            return
        reset_memories(self.stage, self.references, self.input)
        skipped, self.ticks = self.ticks.skipped, TickPairing()
        self.ticks.skipped = skipped
        self._ego = None
        self.pairing.reset(now_seconds(self))

    def on_rate_prediction(self, ns: int, msg: bytes | MultiDOFJointTrajectory,
                           tracks: TrackInput) -> None:
        """trigger 'rate': answer the prediction stamped ``ns`` from the own tracks."""
        now = now_seconds(self)
        ignored = self.pairing.accept(ns, now)
        if ignored is not None:
            self._ignored[ignored] = self._ignored.get(ignored, 0) + 1
            self.get_logger().warning(
                f"pcpg/prediction stamped {ns * 1e-9:.3f} s not answered at {now:.3f} s: "
                f"{ignored}.", throttle_duration_sec=2.0)
            return
        stamp = ns_to_seconds(ns)
        try:  # the agents it names (none: the predictor failed, the tick brakes)
            data = trajectory_from_cdr(msg) if isinstance(msg, bytes) \
                else from_trajectory(msg) if msg.points else None
        except MsgsError:
            data = None  # _decide says why
        tracked = tracks.snapshot_at(stamp, only=None if data is None else frozenset(data.ids))
        if tracked.snapshot.ego is None:
            self._brake_without_ego(tracked.snapshot)
        elif self.max_age > 0.0 and now - stamp > self.max_age:
            self._decide(tracked.snapshot, None, why=(
                f"snapshot too old: {now - stamp:.3f} s > max_age {self.max_age} s"))
        else:
            self._decide(tracked.snapshot, msg, observed=tracked.observed)

    def on_rate_timer(self) -> None:
        """trigger 'rate': brake when no prediction came for 1.5 periods."""
        now = now_seconds(self)
        if not self.active or not isinstance(self.input, TrackInput) or now <= 0.0:
            return  # (no time yet: use_sim_time before the first /clock)
        if not self.input.ego_seen:
            self.pairing.hold(now)  # nothing to command yet
            return
        if not self.pairing.overdue(now):
            return
        tracked = self.input.snapshot_at(now)
        if tracked.snapshot.ego is None:
            self._brake_without_ego(tracked.snapshot)
            return
        self._decide(tracked.snapshot, None, why=(
            f"no pcpg/prediction for {OVERDUE_PERIODS} periods "
            f"({OVERDUE_PERIODS * self.pairing.period:.3f} s: predictor down or late)"))

    def _answer_complete(self) -> None:
        for ns in self.ticks.complete():
            snapshot, msg, skipped = self.ticks.take(ns)
            self._warn_skipped(skipped)
            self._decide(snapshot, msg)

    def on_stale(self, snapshot: Snapshot, age: float) -> None:
        """A snapshot older than max_age: its tick gets the braking fallback at once."""
        ns = seconds_to_ns(snapshot.stamp)
        if self.active and not self.ticks.done(ns):
            self._warn_skipped(self.ticks.close(ns))
            self._decide(snapshot, None, why=f"snapshot too old: {age:.3f} s > max_age "
                         f"{self.max_age} s")

    def on_missing_ego(self, lost: Snapshot) -> None:
        """A tick whose agents came but whose ego/odom did not: brake from the ego state
        dead-reckoned from the last tick answered (ERROR, counted)."""
        ns = seconds_to_ns(lost.stamp)
        if not self.active or self.ticks.done(ns):
            return
        self._warn_skipped(self.ticks.close(ns))
        self._brake_without_ego(lost)

    def _brake_without_ego(self, lost: Snapshot) -> None:
        """Brake from the ego dead-reckoned from the last tick answered (ERROR, counted);
        without one, an ERROR status and no command."""
        self.missing_ego += 1
        if self._ego is None:
            self._status(lost.stamp, "ERROR", f"missing ego/odom at t={lost.stamp:.3f} s and "
                         "no earlier ego state: no command",
                         Diagnostics(fallback="missing ego/odom"),
                         self._drops())
            return
        last, command = self._ego
        ego = dead_reckon(last, command, lost.stamp)
        agents = tuple(a for a in lost.agents if a.agent_id != ego.agent_id)  # as assembled
        self._decide(Snapshot(lost.stamp, ego, agents), None, why=(
            f"missing ego/odom at t={lost.stamp:.3f} s: braking from the ego state "
            f"dead-reckoned from t={last.stamp:.3f} s"))

    def on_watchdog(self) -> None:
        """Answer the oldest snapshot whose prediction is overdue with the brake."""
        if not self.active:
            return
        ns = self.ticks.overdue(time.monotonic(), self.prediction_timeout)
        if ns is not None:
            snapshot = self.ticks.snapshots[ns]
            self._warn_skipped(self.ticks.close(ns))
            self._decide(snapshot, None, why=(
                f"no pcpg/prediction within prediction_timeout "
                f"{self.prediction_timeout} s (predictor down or late)"))

    def _warn_skipped(self, skipped: list[int]) -> None:
        for old in skipped:
            self.get_logger().warning(f"Tick {old * 1e-9:.3f} s skipped: its snapshot "
                                      f"or prediction never came ({self.skipped} so far).",
                                      throttle_duration_sec=2.0)

    def _decide(self, snapshot: Snapshot, msg: bytes | MultiDOFJointTrajectory | None,
                *, why: str = "", observed: Mapping[str, tuple[float, float]] | None = None
                ) -> None:
        """Correct the tick of ``snapshot`` with its prediction ``msg`` (None: none to use,
        the core's braking fallback for ``why``) and publish the command and figures.
        ``observed``: eq. 16's observed actions of the rate trigger (None: the stage's
        own velocity differences, lockstep)."""
        prediction: Prediction | PredictorResult | None = None
        data = None
        if msg is None:
            prediction = PredictorResult(stamp=snapshot.stamp, prediction=None, solve=None,
                                         time=0.0, fallback=why)
        elif isinstance(msg, bytes) or msg.points:  # no points: the predictor failed
            try:
                data = trajectory_from_cdr(msg) if isinstance(msg, bytes) \
                    else from_trajectory(msg)
                prediction = None if data is None else core_prediction(data)
            except MsgsError as exc:
                self.get_logger().warning(f"Unreadable prediction at {snapshot.stamp} s: {exc}")
        ego, others = self._players(snapshot)
        self.references.apply(self.stage.beliefs, snapshot.stamp, ego.id)
        start = time.perf_counter()
        decision = self.stage.correct(snapshot.stamp, ego, others, prediction,
                                      deadline=start + self.time_budget, observed=observed)
        stage_time = time.perf_counter() - start  # the whole stage: stage_time_s
        command = EgoCommand(snapshot.stamp, tuple(decision.command))
        if snapshot.ego is not None:  # always (snapshot_to_core checked it)
            self._ego = (snapshot.ego, command.acceleration)
        if self.pub_cmd is None:  # a prediction came before its matched event
            self.pub_cmd = advertise(self, AccelStamped, CMD)
        self.pub_cmd.publish(accel_cdr(command))  # serialized here, as the trajectories
        corrected = prediction_data(snapshot.stamp, self.config.dt, decision.corrected)
        self.pub_corrected.publish(trajectory_cdr(corrected))
        drops = self._drops()
        if decision.diagnostics.fallback:
            self.fallbacks += 1
        level, text = corrector_headline(decision.diagnostics)
        level, text = with_drops(level, text, drop_note(drops, self._reported))
        self._reported = drops
        if decision.diagnostics.fallback:
            self.get_logger().warning(f"t={snapshot.stamp:.3f} s: safe fallback: {text}",
                                      throttle_duration_sec=2.0)
        self._status(snapshot.stamp, level, text, decision.diagnostics, drops, stage_time)
        if self.markers and self.pub_markers.get_subscription_count() > 0:  # lazy
            self.pub_markers.publish(self.marker_stream.next(make_markers(
                snapshot, prediction=data, corrected=corrected,
                safety_radius=0.5 * self.config.safe_distance, node="corrector")))

    def _status(self, stamp: float, level: str, text: str, diagnostics: Diagnostics,
                drops: dict[str, int], stage_time: float | None = None) -> None:
        status = corrector_status(
            diagnostics, dropped=drops, skipped=self.skipped, fallbacks=self.fallbacks,
            missing_ego=self.missing_ego,
            lane=lane_reference_status(self.references.current, self.stage.beliefs),
            stage_time=stage_time)
        self.pub_diagnostics.publish(diagnostics_cdr(
            stamp, [(CORRECTOR_STATUS, level, text, status.to_values())],
            hardware_id=self.get_fully_qualified_name()))


USAGE = f"""usage: pcpg-corrector [--help] [--ros-args ...]

The PCPG corrector node (Algorithm 3): subscribes ego/odom, agents/odom,
pcpg/prediction and, optionally, pcpg/lane_references (each agent's lane line and the
ego's desired speed, applied from their stamp on), publishes ego/cmd_accel
(geometry_msgs/AccelStamped, stamped with the tick it answers),
pcpg/corrected_prediction, diagnostics and pcpg/markers.

The command is a box, not a disc: accel.linear.x and .y each lie in
[-accel_max, accel_max] (the paper's action set, clipped per component), so its norm
reaches sqrt(2) * accel_max (4.24 m/s^2 at the default 3 m/s^2).

  pcpg-corrector --ros-args --params-file config/oncoming.yaml -p method:=pcpg
  pcpg-corrector --ros-args -r ego/cmd_accel:=/vehicle/accel_cmd

parameters:
{help_text([("planner", PlannerConfig), SOLVER_SECTION], NODE_PARAMS)}

{LIVE_HELP}

{LIFECYCLE_HELP}
"""


def main(args: list[str] | None = None) -> int:
    return run_node("pcpg-corrector", USAGE, CorrectorNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
