"""A behaviour layer's lane references, applied to a planner.

One step for every front end: the nodes apply what ``pcpg/lane_references`` carries
(:func:`pcpg_planner.nodes.adapters.apply_lane_references`), the ROS-free merge study
what its set-up poses each tick (:class:`pcpg_sim.core.merge.PlannerDecider`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import NamedTuple

from .planner import PCPGPlanner

__all__ = ["LaneLine", "apply_lanes"]


class LaneLine(NamedTuple):
    """One agent's lane reference: a point on its lane centre and the lane's direction,
    and a desired speed [m/s] (NaN: none given)."""

    agent_id: str
    point: Sequence[float]
    direction: Sequence[float]
    speed: float = math.nan


def apply_lanes(planner: PCPGPlanner, lines: Iterable[LaneLine], ego_id: str) -> None:
    """:meth:`PCPGPlanner.set_lane` for every line; the ego's finite speed, if given, as
    the planner's own desired speed (:meth:`PCPGPlanner.set_desired_speed`). The others'
    speeds are not used: the planner assumes their desired speeds itself. Agents without
    a line keep their lanes."""
    for line in lines:
        planner.set_lane(line.agent_id, line.point, line.direction)
        if line.agent_id == ego_id and not math.isnan(line.speed):
            planner.set_desired_speed(line.speed)
