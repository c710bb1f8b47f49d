"""visualization_msgs/MarkerArray for RViz and Foxglove, styled like the paper's Fig. 6.

Per message: per agent (ego first) a body cylinder (length x width, turned by yaw, ego
blue, others red), its safety circle (LINE_STRIP of radius ``safety_radius``, 2 m in the
paper) and an id label; then one LINE_STRIP per agent for the predicted paths (yellow) and
for the corrected paths (green), each starting at the agent's observed position.
Namespaces: ``<node>/agents``, ``<node>/safety``, ``<node>/labels``, ``<node>/predicted``,
``<node>/corrected`` with ``<node>`` the publisher's role (``predictor``, ``corrector``);
ids are the agent's index.

Both planner nodes publish on one ``pcpg/markers``, so a message must touch only its own
node's markers: no DELETEALL (it would erase the other node's, and the corrected path
blinked every tick). A :class:`MarkerStream` per node instead adds a DELETE for each of
that node's markers of the previous message that the new one lacks (an agent that left).
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from .stamps import to_time
from .types import DEFAULT_FRAME, Observation, PredictionData, Snapshot

__all__ = ["BLUE", "GREEN", "RED", "YELLOW", "MarkerStream", "make_markers"]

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


def _agent(obs: Observation, index: int, color: tuple[float, ...], radius: float,
           ns: str) -> list[Marker]:
    x, y = obs.position
    heading = obs.yaw if obs.yaw is not None else math.atan2(obs.velocity[1], obs.velocity[0])
    body = _marker(f"{ns}agents", index, Marker.CYLINDER, color, obs.frame_id or DEFAULT_FRAME)
    body.pose.position.x, body.pose.position.y = x, y
    body.pose.position.z = 0.5 * _BODY_HEIGHT
    body.pose.orientation.z = math.sin(0.5 * heading)
    body.pose.orientation.w = math.cos(0.5 * heading)
    body.scale.x, body.scale.y, body.scale.z = obs.length, obs.width, _BODY_HEIGHT
    circle = _marker(f"{ns}safety", index, Marker.LINE_STRIP, (*color[:3], 0.8),
                     body.header.frame_id)
    circle.points = [
        Point(x=x + radius * math.cos(a), y=y + radius * math.sin(a))
        for a in (2.0 * math.pi * k / _CIRCLE_POINTS for k in range(_CIRCLE_POINTS + 1))
    ]
    label = _marker(
        f"{ns}labels", index, Marker.TEXT_VIEW_FACING, (1.0, 1.0, 1.0, 1.0), body.header.frame_id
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
    node: str = "",
) -> MarkerArray:
    """Return the markers of one tick: agents and safety circles of ``snapshot``, and the
    predicted (yellow) and corrected (green) paths, all stamped ``snapshot.stamp``, in the
    namespaces of ``node`` (``<node>/agents`` ...; bare ``agents`` ... for ``""``)."""
    ns = f"{node}/" if node else ""
    markers: list[Marker] = []
    everyone = ([snapshot.ego] if snapshot.ego is not None else []) + list(snapshot.agents)
    for index, obs in enumerate(everyone):
        color = BLUE if obs is snapshot.ego else RED
        markers += _agent(obs, index, color, safety_radius, ns)
    start = {obs.agent_id: obs.position for obs in everyone}
    if prediction is not None:
        markers += _paths(prediction, f"{ns}predicted", YELLOW, frame_id, start)
    if corrected is not None:
        markers += _paths(corrected, f"{ns}corrected", GREEN, frame_id, start)
    for marker in markers:
        marker.header.stamp = to_time(snapshot.stamp)
    return MarkerArray(markers=markers)


class MarkerStream:
    """One node's successive marker messages: each gets a DELETE (same ns and id, the new
    message's stamp) for every marker of the previous one it no longer has, so markers of
    agents that left disappear and no other node's markers are touched."""

    def __init__(self) -> None:
        self._shown: dict[tuple[str, int], str] = {}  # (ns, id) -> frame_id

    def next(self, array: MarkerArray) -> MarkerArray:
        """``array`` followed by the DELETEs of the stale markers (returned, modified)."""
        shown = {(m.ns, m.id): m.header.frame_id for m in array.markers
                 if m.action == Marker.ADD}
        stamp = array.markers[0].header.stamp if array.markers else None
        for (ns, index), frame_id in sorted(self._shown.items()):
            if (ns, index) not in shown:
                gone = Marker(ns=ns, id=index, action=Marker.DELETE)
                gone.header.frame_id = frame_id
                if stamp is not None:
                    gone.header.stamp = stamp
                array.markers.append(gone)
        self._shown = shown
        return array
