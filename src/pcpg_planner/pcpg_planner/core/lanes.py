"""A behaviour layer's lane references, applied to a planner.

One step for every front end: the nodes apply what ``pcpg/lane_references`` carries
(:func:`pcpg_planner.nodes.adapters.apply_lane_references`), the ROS-free merge study
what its set-up poses each tick (:class:`pcpg_sim.core.merge.PlannerDecider`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import NamedTuple, Protocol

__all__ = ["LaneLine", "LaneTaker", "apply_lanes"]


class LaneTaker(Protocol):
    """What lane references are given to: a :class:`~.planner.PCPGPlanner` or a stage's
    :class:`~.beliefs.Beliefs` (the same setters)."""

    def set_lane(self, agent_id: str, point: Sequence[float],
                 heading: Sequence[float]) -> None: ...

    def set_desired_speed(self, speed: float) -> None: ...

    def set_agent(self, agent_id: str, *, desired_speed: float | None = None) -> None: ...


class LaneLine(NamedTuple):
    """One agent's lane reference: a point on its lane centre and the lane's direction,
    and a desired speed [m/s] (NaN: none given)."""

    agent_id: str
    point: Sequence[float]
    direction: Sequence[float]
    speed: float = math.nan


def apply_lanes(planner: LaneTaker, lines: Iterable[LaneLine], ego_id: str) -> None:
    """:meth:`PCPGPlanner.set_lane` for every line; a finite speed, if given, as the
    agent's desired speed: the ego's as the planner's own
    (:meth:`PCPGPlanner.set_desired_speed`), another's as what the planner is told of it
    in place of the assumed one (:meth:`PCPGPlanner.set_agent`). A NaN speed keeps the
    speed in force; agents without a line keep their lanes and speeds."""
    for line in lines:
        planner.set_lane(line.agent_id, line.point, line.direction)
        if math.isnan(line.speed):
            continue
        if line.agent_id == ego_id:
            planner.set_desired_speed(line.speed)
        else:
            planner.set_agent(line.agent_id, desired_speed=line.speed)
