"""Adapters between the message layer's value types and the core's, ROS-free.

``pcpg_msgs_py`` does not import the core: it speaks its own plain types
(:class:`~pcpg_msgs_py.Observation` with a yaw, :class:`~pcpg_msgs_py.PredictionData` with
per-step accelerations, :class:`~pcpg_msgs_py.LaneReferences` with quaternions), and the
core speaks heading vectors and constant actions. Every translation between the two lives
here, so the nodes, the sim loop and the replay convert one way. Nothing here imports
rclpy or a message package (a test imports this module with them unimportable).
"""

from __future__ import annotations

import math

import numpy as np

from pcpg_msgs_py.errors import MsgsError
from pcpg_msgs_py.types import LaneReferences, PredictionData, Snapshot
from pcpg_msgs_py.types import Observation as MsgObservation
from pcpg_planner.core.planner import Observation, PCPGPlanner, Prediction

__all__ = [
    "apply_lane_references",
    "core_prediction",
    "heading_of",
    "message_observation",
    "prediction_data",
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
