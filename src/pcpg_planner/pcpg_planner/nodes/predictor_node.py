"""``pcpg-predictor``: odometry snapshot -> potential game (Algorithm 2) -> ``pcpg/prediction``.

Subscribes ``ego/odom`` and ``agents/odom``; per complete snapshot of stamp t it runs the
predictor stage (:meth:`~pcpg_planner.core.predictor.Predictor.predict`; the node builds
no corrector) and publishes the joint PSNE a+(t) on ``pcpg/prediction``
(stamped t; a trajectory with no points when the predictor failed, which tells the
corrector to take the safe fallback), its figures on ``diagnostics`` and the agents and
predicted paths on ``pcpg/markers``. Also subscribes ``pcpg/lane_references`` (optional:
a behaviour layer's lane reference per agent and the ego's desired speed): before the
snapshot of t is solved, the newest references stamped <= t are given to the stage
(:class:`~pcpg_planner.nodes.inputs.LaneReferenceInput`); without the topic each agent's
lane is latched from its first odometry and the desired speed is
``planner.ego_desired_speed``. The diagnostics then also carry ``lane_reference_stamp``,
``lane_reference_agents`` and the ego's ``desired_speed`` in force.

When it decides is the ``trigger`` parameter. ``lockstep`` (the project's simulator,
which passes it): per complete snapshot of stamp t, as above, exact to the stamp.
``rate`` (the default: any other feed): a timer at ``rate_hz`` on the node's clock
decides at its time t with each track's newest odometry moved to t
(:class:`~pcpg_planner.nodes.rate.TrackInput`, the rules of
:mod:`pcpg_msgs_py.tracks`) and publishes the prediction stamped t. No current ego
(``track_timeout``): an empty prediction stamped t (the corrector brakes) and an ERROR
status; no ego since the activation or the last clock reset: no decision (nothing to
plan from). A clock jump (:func:`~pcpg_planner.nodes.rate.watch_clock_jumps`) resets the
stage's memories, its latched lanes and the inputs.
"""

from __future__ import annotations

import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from pcpg_msgs_py import (
    DIAGNOSTICS,
    MARKERS,
    PREDICTION,
    PREDICTOR_STATUS,
    MarkerStream,
    Snapshot,
    drop_note,
    make_markers,
    to_time,
    with_drops,
)
from pcpg_msgs_py.cdr import diagnostics_cdr, trajectory_cdr
from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.decision import PredictorResult, nearest_players
from pcpg_planner.core.game import Model
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.predictor import Predictor
from pcpg_planner.testing.faults import FaultPlan

from .adapters import (
    lane_reference_status,
    prediction_data,
    predictor_status,
    snapshot_to_core,
)
from .endpoints import advertise
from .entry import run_node
from .inputs import LaneReferenceInput, OdometryInput, input_drops
from .lifecycle import LIFECYCLE_HELP, PlannerNode
from .live_params import LIVE_HELP
from .params import PREDICTOR_PARAMS, SOLVER_SECTION, help_text, others_model
from .rate import TrackInput, now_seconds, reset_memories, watch_clock_jumps
from .warmup import kernel_note, warm_kernel, warm_up

__all__ = ["NODE_PARAMS", "PredictorNode", "main"]

NODE_PARAMS = PREDICTOR_PARAMS


class PredictorNode(PlannerNode):
    """The predictor of the PCPG loop as a managed rclpy node (translation only;
    states and transitions: :mod:`~pcpg_planner.nodes.lifecycle`)."""

    def __init__(self, name: str = "pcpg_predictor", **kwargs: object) -> None:
        self.input: OdometryInput | TrackInput | None = None
        super().__init__(name, NODE_PARAMS, **kwargs)

    def configure_stage(self, config: PlannerConfig, opts: dict[str, Any],
                        solver: SolverOptions) -> None:
        self.config = config
        self.opts = opts
        self.stage = Predictor(self.config, model=Model(opts["model"]), options=solver,
                               others_model=others_model(opts))
        compiled = warm_kernel(solver)  # the kernel path: compiled or loaded now
        self._path_note = f"solver path {solver.path}{kernel_note(compiled)}"
        if opts["fault_injection"]:
            self.stage.inject = FaultPlan(opts["fault_injection"])
        self.max_players = int(opts["max_players"])
        warm_up(self.stage, self.max_players)
        self.fallbacks = 0
        self._reported: dict[str, int] = {}
        self.markers = bool(opts["publish_markers"])
        self.max_age = float(opts["max_age"])
        self.time_budget = self.config.time_budget  # live: the watchdog of each decision
        self.pub_prediction = advertise(self, MultiDOFJointTrajectory, PREDICTION)
        self.pub_diagnostics = advertise(self, DiagnosticArray, DIAGNOSTICS)
        self.pub_markers = advertise(self, MarkerArray, MARKERS)
        self.marker_stream = MarkerStream()  # ns predictor/*: the corrector's stay
        # before the odometry: a reference ready with a tick's odometry is taken first
        self.references = LaneReferenceInput(self)
        self._jumps = watch_clock_jumps(self, opts["jump_threshold"], self.reset)

    def start_inputs(self) -> None:
        self.stage.reset()  # a fresh start: no last tick from before the activation
        if self.opts["trigger"] == "lockstep":
            self.input = OdometryInput(self, self.on_snapshot,
                                       grace=self.opts["snapshot_grace"], max_age=self.max_age,
                                       ego_timeout=self.opts["ego_timeout"])
        else:
            self.input = TrackInput(self, dt=self.config.dt,
                                    track_timeout=self.opts["track_timeout"],
                                    max_extrapolation=self.opts["max_extrapolation"])
            self.create_timer(1.0 / self.opts["rate_hz"], self.on_timer)
        self.get_logger().info(f"Predictor ready: dt {self.config.dt} s, horizon "
                               f"{self.config.horizon_steps} steps, {self._path_note}.")

    def stop_inputs(self) -> None:
        self.input = None

    def drop_stage(self) -> None:
        for name in ("stage", "references", "pub_prediction", "pub_diagnostics",
                     "pub_markers"):
            self.__dict__.pop(name, None)

    def reset(self) -> None:
        """Forget the stage's memories and lanes and the inputs (a clock jump)."""
        if not self.configured:
            return
        reset_memories(self.stage, self.references, self.input)

    def on_timer(self) -> None:
        """trigger 'rate': decide now with each track's newest odometry."""
        now = now_seconds(self)
        if not self.active or not isinstance(self.input, TrackInput) or now <= 0.0:
            return  # (no time yet: use_sim_time before the first /clock)
        tracked = self.input.snapshot_at(now)
        if tracked.snapshot.ego is not None:
            self.on_snapshot(tracked.snapshot)
        elif self.input.ego_seen:  # it timed out: the corrector brakes on this
            msg = MultiDOFJointTrajectory(joint_names=list(tracked.snapshot.ids))
            msg.header.stamp = to_time(now)
            msg.header.frame_id = "map"
            self.pub_prediction.publish(msg)
            self.fallbacks += 1
            why = (f"missing ego/odom: none within track_timeout "
                   f"{self.input.buffer.track_timeout} s of t={now:.3f} s")
            self.get_logger().warning(why, throttle_duration_sec=2.0)
            self._status(now, PredictorResult(stamp=now, prediction=None, solve=None,
                                              time=0.0, fallback=why))

    def _status(self, stamp: float, result: PredictorResult,
                stage_time: float | None = None) -> None:
        drops = input_drops({} if self.input is None else self.input.drops,
                            self.references.drops)
        level, text, status = predictor_status(
            result, dropped=drops, fallbacks=self.fallbacks,
            lane=lane_reference_status(self.references.current, self.stage.beliefs),
            stage_time=stage_time)
        level, text = with_drops(level, text, drop_note(drops, self._reported))
        self._reported = drops
        self.pub_diagnostics.publish(diagnostics_cdr(
            stamp, [(PREDICTOR_STATUS, level, text, status.to_values())],
            hardware_id=self.get_fully_qualified_name()))

    def on_snapshot(self, snapshot: Snapshot) -> None:
        if not self.active or self.input is None:
            return
        ego, others = snapshot_to_core(snapshot)
        self.references.apply(self.stage.beliefs, snapshot.stamp, ego.id)
        others = nearest_players(ego, others, self.max_players)
        start = time.perf_counter()
        result = self.stage.predict(snapshot.stamp, ego, others,
                                    deadline=start + self.time_budget)
        stage_time = time.perf_counter() - start  # the whole stage: stage_time_s
        msg: MultiDOFJointTrajectory | bytes
        if result.prediction is None:
            msg = MultiDOFJointTrajectory(joint_names=list(snapshot.ids))
            msg.header.stamp = to_time(snapshot.stamp)
            msg.header.frame_id = "map"
            data = None
            self.fallbacks += 1
            self.get_logger().warning(f"t={snapshot.stamp:.3f} s: {result.fallback}",
                                      throttle_duration_sec=2.0)
        else:
            data = prediction_data(snapshot.stamp, self.config.dt, result.prediction)
            msg = trajectory_cdr(data)  # serialized here: no rclpy message objects
        self.pub_prediction.publish(msg)
        self._status(snapshot.stamp, result, stage_time)
        if self.markers and self.pub_markers.get_subscription_count() > 0:  # lazy
            self.pub_markers.publish(self.marker_stream.next(make_markers(
                snapshot, prediction=data, safety_radius=0.5 * self.config.safe_distance,
                node="predictor")))


USAGE = f"""usage: pcpg-predictor [--help] [--ros-args ...]

The PCPG predictor node (Algorithm 2): subscribes ego/odom and agents/odom
(nav_msgs/Odometry, agent id in child_frame_id) and, optionally, pcpg/lane_references
(trajectory_msgs/MultiDOFJointTrajectory: each agent's lane line and the ego's desired
speed, applied from their stamp on), publishes pcpg/prediction
(trajectory_msgs/MultiDOFJointTrajectory), diagnostics and pcpg/markers.

  pcpg-predictor --ros-args --params-file config/oncoming.yaml -p use_sim_time:=true
  pcpg-predictor --ros-args -r __ns:=/car1 -r ego/odom:=/car1/odometry

parameters:
{help_text([("planner", PlannerConfig), SOLVER_SECTION], NODE_PARAMS)}

{LIVE_HELP}

{LIFECYCLE_HELP}
"""


def main(args: list[str] | None = None) -> int:
    return run_node("pcpg-predictor", USAGE, PredictorNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
