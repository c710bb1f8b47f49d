"""Adapters between the message layer's value types and the core's, ROS-free.

``pcpg_msgs_py`` does not import the core: it speaks its own plain types
(:class:`~pcpg_msgs_py.Observation` with a yaw, :class:`~pcpg_msgs_py.PredictionData` with
per-step accelerations, :class:`~pcpg_msgs_py.LaneReferences` with quaternions), and the
core speaks heading vectors and constant actions. Every translation between the two lives
here, so the nodes, the sim loop and the replay convert one way: observations,
snapshots, predictions, lane references, and the core's results to the diagnostics schema
(:mod:`pcpg_msgs_py.status`) and back to the core's :class:`Diagnostics`. Nothing here
imports rclpy or a message package (a test imports this module with them unimportable).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from pcpg_msgs_py.errors import MsgsError
from pcpg_msgs_py.status import CorrectorStatus, LaneReferenceStatus, PredictorStatus
from pcpg_msgs_py.types import LaneReference, LaneReferences, PredictionData, Snapshot
from pcpg_msgs_py.types import Observation as MsgObservation
from pcpg_planner.core.beliefs import Beliefs
from pcpg_planner.core.decision import Diagnostics, Observation, Prediction, PredictorResult
from pcpg_planner.core.lanes import LaneLine, LanePath, apply_lanes

__all__ = [
    "apply_lane_references",
    "core_prediction",
    "corrector_headline",
    "corrector_status",
    "decision_diagnostics",
    "heading_of",
    "lane_path_of",
    "lane_reference_status",
    "message_observation",
    "prediction_data",
    "predictor_status",
    "snapshot_to_core",
    "to_core",
]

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


def apply_lane_references(beliefs: Beliefs, refs: LaneReferences, ego_id: str) -> None:
    """Give ``beliefs`` (a stage's, or a planner with the same setters) the lane
    references of ``refs`` (:func:`pcpg_planner.core.lanes.apply_lanes`), each line's
    direction from its yaw, as :func:`to_core` takes an odometry's, and each polyline as
    a :class:`~pcpg_planner.core.lanes.LanePath` with its offset and corridor; what a
    reference tells of its agent (footprint, theta, model) goes to ``set_agent``."""
    apply_lanes(beliefs, (LaneLine(r.agent_id, r.point, heading_of(r.yaw), r.speed,
                                   path=lane_path_of(r), theta=_told(r.theta),
                                   length=_told(r.length), width=_told(r.width),
                                   model=r.model or None)
                          for r in refs.references), ego_id)


def _told(value: float) -> float | None:
    """A property of a lane reference as ``set_agent`` takes it (NaN: not told)."""
    return None if math.isnan(value) else value


def lane_path_of(ref: LaneReference) -> LanePath | None:
    """The polyline lane of a (validated) reference, None for a line."""
    if not ref.polyline:
        return None
    return LanePath(np.asarray(ref.polyline, float), offset=ref.offset,
                    left=ref.left or None, right=ref.right or None)


def lane_reference_status(refs: LaneReferences | None,
                          beliefs: Beliefs) -> LaneReferenceStatus | None:
    """The diagnostics of the lane references in force (None while none came, so a run
    without the topic reports what it always did)."""
    if refs is None:
        return None
    return LaneReferenceStatus(lane_reference_stamp=refs.stamp,
                               lane_reference_agents=len(refs.references),
                               desired_speed=beliefs.self_cost.desired_speed)


def predictor_status(result: PredictorResult, *, dropped: Mapping[str, int], fallbacks: int,
                     lane: LaneReferenceStatus | None, stage_time: float | None = None
                     ) -> tuple[str, str, PredictorStatus]:
    """(level, message, status) of one predictor tick: ERROR with the reason when no
    prediction was made, WARN when the solve did not converge or ran out of time.
    ``stage_time``: the wall time of the node's stage call [s] (None: none was made)."""
    s = result.solve
    status = PredictorStatus(
        solve_time_s=result.time, stage_time_s=stage_time,
        players=0 if result.prediction is None else len(result.prediction.ids),
        iterations=s.iterations if s else 0, local_solves=s.local_solves if s else 0,
        potential=s.value if s else math.nan, converged=bool(s and s.success),
        budget_exceeded=bool(s and s.budget_exceeded),
        solver_fallback=bool(s and s.fallback_used), fallback=result.fallback,
        dropped=dropped, fallbacks=fallbacks, lane_references=lane)
    if result.fallback:
        return "ERROR", result.fallback, status
    if s is not None and (not s.success or s.budget_exceeded):
        return "WARN", "not converged" if not s.success else "time budget spent", status
    return "OK", "a+ found", status


def corrector_status(d: Diagnostics, *, dropped: Mapping[str, int], skipped: int,
                     fallbacks: int, missing_ego: int, lane: LaneReferenceStatus | None,
                     stage_time: float | None = None) -> CorrectorStatus:
    """The status of one corrector tick from the decision's diagnostics and the node's
    counters (``Diagnostics()`` for a tick that got no decision); ``stage_time``: the wall
    time of the node's stage call [s] (None: none was made)."""
    return CorrectorStatus(
        corrector_time_s=d.corrector_time, stage_time_s=stage_time, players=d.players,
        iterations=d.iterations,
        omega_norm=d.omega_norm, safe=d.safe, margin_m=d.margin, fallback=d.fallback,
        bound_held=d.bound_held, bound_violations=d.bound_violations,
        bound_ticks=d.bound_ticks, empirical_c=d.empirical_c,
        solver_fallback=d.solver_fallback, skipped_ticks=skipped, dropped=dropped,
        lane_references=lane, fallbacks=fallbacks, missing_ego_ticks=missing_ego)


def corrector_headline(d: Diagnostics) -> tuple[str, str]:
    """(level, message) of one corrector decision: ERROR with the reason for the braking
    fallback, WARN without a safe strategy or with the Theorem 2 bound broken."""
    if d.fallback:
        return "ERROR", d.fallback
    if not d.safe:
        return "WARN", "no safe strategy: minimum-loss command"
    if not d.bound_held:
        return "WARN", "Theorem 2 bound broken"
    return "OK", "command sent"


def decision_diagnostics(pred: PredictorStatus | None,
                         corr: CorrectorStatus | None) -> Diagnostics:
    """The core's Diagnostics of one tick from the two nodes' statuses. A status that
    never came (None) contributes nothing: its figures keep ``Diagnostics()``'s values.
    ``players`` is the corrector's when it came, ``fallback`` the corrector's reason
    before the predictor's, and the iterations are the sum of both."""
    fields: dict[str, Any] = {}
    if pred is not None:
        fields.update(predictor_time=pred.solve_time_s, iterations=pred.iterations,
                      local_solves=pred.local_solves, potential=pred.potential,
                      converged=pred.converged, players=pred.players,
                      fallback=pred.fallback, solver_fallback=pred.solver_fallback,
                      budget_exceeded=pred.budget_exceeded)
    if corr is not None:
        fields.update(corrector_time=corr.corrector_time_s,
                      iterations=fields.get("iterations", 0) + corr.iterations,
                      players=corr.players, omega_norm=corr.omega_norm, safe=corr.safe,
                      margin=corr.margin_m, fallback=corr.fallback or fields.get("fallback", ""),
                      solver_fallback=corr.solver_fallback
                      or fields.get("solver_fallback", False),
                      bound_held=corr.bound_held, bound_violations=corr.bound_violations,
                      bound_ticks=corr.bound_ticks, empirical_c=corr.empirical_c)
    return Diagnostics(**fields)

