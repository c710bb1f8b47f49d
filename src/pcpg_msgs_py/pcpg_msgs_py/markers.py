"""visualization_msgs/MarkerArray for RViz and Foxglove, styled like the paper's Fig. 6.

Per message: one DELETEALL (so agents that left disappear), then per agent (ego first) a
body cylinder (length x width, turned by yaw, ego blue, others red), its safety circle
(LINE_STRIP of radius ``safety_radius``, 2 m in the paper) and an id label; then one
LINE_STRIP per agent for the predicted paths (yellow) and for the corrected paths
(green), each starting at the agent's observed position. Namespaces: ``agents``,
``safety``, ``labels``, ``predicted``, ``corrected``; ids are the agent's index.
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from .stamps import to_time
from .types import DEFAULT_FRAME, Observation, PredictionData, Snapshot

__all__ = ["BLUE", "GREEN", "RED", "YELLOW", "make_markers"]

BLUE = (0.1, 0.3, 1.0, 1.0)
RED = (1.0, 0.2, 0.2, 1.0)
YELLOW = (1.0, 0.9, 0.0, 1.0)
GREEN = (0.0, 0.8, 0.2, 1.0)
_CIRCLE_POINTS = 36
_BODY_HEIGHT = 1.5  # [m]
_LINE_WIDTH = 0.08  # [m]


def _marker(ns: str, index: int, kind: int, color: tuple[float, ...], frame_id: str) -> Marker:
    marker = Marker(ns=ns, id=index, type=kind, action=Marker.ADD)
    marker.header.frame_id = frame_id
    r, g, b, a = (float(np.float32(c)) for c in color)  # float32 on the wire: store it so
    marker.color = ColorRGBA(r=r, g=g, b=b, a=a)
    marker.pose.orientation.w = 1.0
    marker.scale.x = marker.scale.y = marker.scale.z = _LINE_WIDTH
    return marker


def _agent(obs: Observation, index: int, color: tuple[float, ...], radius: float) -> list[Marker]:
    x, y = obs.position
    heading = obs.yaw if obs.yaw is not None else math.atan2(obs.velocity[1], obs.velocity[0])
    body = _marker("agents", index, Marker.CYLINDER, color, obs.frame_id or DEFAULT_FRAME)
    body.pose.position.x, body.pose.position.y = x, y
    body.pose.position.z = 0.5 * _BODY_HEIGHT
    body.pose.orientation.z = math.sin(0.5 * heading)
    body.pose.orientation.w = math.cos(0.5 * heading)
    body.scale.x, body.scale.y, body.scale.z = obs.length, obs.width, _BODY_HEIGHT
    circle = _marker("safety", index, Marker.LINE_STRIP, (*color[:3], 0.8), body.header.frame_id)
    circle.points = [
        Point(x=x + radius * math.cos(a), y=y + radius * math.sin(a))
        for a in (2.0 * math.pi * k / _CIRCLE_POINTS for k in range(_CIRCLE_POINTS + 1))
    ]
    label = _marker(
        "labels", index, Marker.TEXT_VIEW_FACING, (1.0, 1.0, 1.0, 1.0), body.header.frame_id
    )
    label.pose.position.x, label.pose.position.y = x, y
    label.pose.position.z = _BODY_HEIGHT + 0.5
    label.scale.z = 1.0
    label.text = obs.agent_id
    return [body, circle, label]


def _paths(
    pred: PredictionData,
    ns: str,
    color: tuple[float, ...],
    frame_id: str,
    start: dict[str, tuple[float, float]],
) -> list[Marker]:
    markers = []
    for j, agent_id in enumerate(pred.ids):
        line = _marker(ns, j, Marker.LINE_STRIP, color, frame_id)
        head = [start[agent_id]] if agent_id in start else []
        line.points = [Point(x=px, y=py) for px, py in head + pred.positions[:, j].tolist()]
        markers.append(line)
    return markers


def make_markers(
    snapshot: Snapshot,
    *,
    prediction: PredictionData | None = None,
    corrected: PredictionData | None = None,
    safety_radius: float = 2.0,
    frame_id: str = DEFAULT_FRAME,
) -> MarkerArray:
    """Return the markers of one tick: agents and safety circles of ``snapshot``, and the
    predicted (yellow) and corrected (green) paths, all stamped ``snapshot.stamp``."""
    clear = Marker(action=Marker.DELETEALL)
    clear.header.frame_id = frame_id
    markers = [clear]
    everyone = ([snapshot.ego] if snapshot.ego is not None else []) + list(snapshot.agents)
    for index, obs in enumerate(everyone):
        color = BLUE if obs is snapshot.ego else RED
        markers += _agent(obs, index, color, safety_radius)
    start = {obs.agent_id: obs.position for obs in everyone}
    if prediction is not None:
        markers += _paths(prediction, "predicted", YELLOW, frame_id, start)
    if corrected is not None:
        markers += _paths(corrected, "corrected", GREEN, frame_id, start)
    for marker in markers:
        marker.header.stamp = to_time(snapshot.stamp)
    return MarkerArray(markers=markers)
