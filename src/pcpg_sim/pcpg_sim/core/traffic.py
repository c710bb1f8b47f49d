"""Multi-lane traffic on a straight road along +x: who is ahead of whom in which lane, the
others' driver (IDM, jerk-limited, inside the action box) and a MOBIL-like gap acceptance
for an ego's lane change. ROS-free, no planner inside: the highway scenario
(:mod:`.scenarios.highway4`) puts them around the ego's decision maker.

Lanes are numbered from the right: lane ``k``'s centre is ``y = k * lane_width``. A car
*occupies* lane ``k`` when its centre is within ``occupy`` of that centre (so a car in the
middle of a lane change occupies both lanes: their followers see it).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from pcpg_planner.core.game import FloatArray
from pcpg_planner.core.planner import Observation

__all__ = ["Car", "IDMDriver", "IDMParams", "TrafficCommand", "cars_of", "gap_acceptable",
           "idm_accel", "lane_of", "neighbours"]


@dataclasses.dataclass(frozen=True)
class Car:
    """One car as the traffic rules see it: along-road centre ``x`` [m], lateral centre
    ``y`` [m], speed along the road ``v`` [m/s], its length [m]."""

    id: str
    x: float
    y: float
    v: float
    length: float


def cars_of(observations: Sequence[Observation]) -> list[Car]:
    return [Car(o.id, float(o.position[0]), float(o.position[1]), float(o.velocity[0]),
                float(o.length)) for o in observations]


def lane_of(y: float, lane_width: float, lanes: int) -> int:
    """The lane whose centre is nearest to ``y`` (clipped to the road's lanes)."""
    return int(min(max(round(y / lane_width), 0), lanes - 1))


def neighbours(me: Car, cars: Sequence[Car], lane: int, lane_width: float,
               occupy: float) -> tuple[tuple[float, Car] | None, tuple[float, Car] | None]:
    """``(leader, follower)`` of ``me`` in ``lane``: the nearest car occupying it ahead and
    behind, each with its bumper-to-bumper gap [m] (``me`` itself excluded); None: none."""
    centre = lane * lane_width
    lead: tuple[float, Car] | None = None
    lag: tuple[float, Car] | None = None
    for c in cars:
        if c.id == me.id or abs(c.y - centre) > occupy:
            continue
        gap = abs(c.x - me.x) - 0.5 * (c.length + me.length)
        if c.x >= me.x and (lead is None or gap < lead[0]):
            lead = (gap, c)
        elif c.x < me.x and (lag is None or gap < lag[0]):
            lag = (gap, c)
    return lead, lag


@dataclasses.dataclass(frozen=True)
class IDMParams:
    """The intelligent driver model's constants (Treiber, Hennecke and Helbing 2000)."""

    desired_speed: float  #: v0 [m/s]
    headway: float  #: T [s], the desired time gap
    accel: float = 1.5  #: a [m/s^2], the largest acceleration
    decel: float = 2.0  #: b [m/s^2], the comfortable deceleration
    min_gap: float = 2.0  #: s0 [m], the standstill gap


def idm_accel(p: IDMParams, v: float, lead: tuple[float, float] | None) -> float:
    """IDM's acceleration [m/s^2] at speed ``v`` behind ``lead`` = (bumper gap [m], the
    leader's speed [m/s]) (None: free road)."""
    free = 1.0 - (max(v, 0.0) / max(p.desired_speed, 0.1)) ** 4
    if lead is None:
        return p.accel * free
    gap, v_l = lead
    s_star = p.min_gap + max(0.0, v * p.headway + v * (v - v_l)
                             / (2.0 * math.sqrt(p.accel * p.decel)))
    return p.accel * (free - (s_star / max(gap, 0.1)) ** 2)


@dataclasses.dataclass(frozen=True)
class TrafficCommand:
    """What the world reads of a non-ego agent's decision: its command (ax, ay)."""

    command: FloatArray


class IDMDriver:
    """A car that keeps its lane and follows the car ahead occupying it (the ego
    included) by IDM; its acceleration stays in the action box ``[-accel_max,
    accel_max]`` and changes by at most ``jerk_limit * dt`` per tick (a human's jerk, K1:
    Theorem 2's premise holds by construction)."""

    method = "idm"

    def __init__(self, params: IDMParams, *, lane: int, lane_width: float,
                 occupy: float, accel_max: float, jerk_limit: float, dt: float) -> None:
        self.params, self.lane, self.lane_width = params, lane, lane_width
        self.occupy, self.accel_max = occupy, accel_max
        self.step_limit = jerk_limit * dt
        self.last = 0.0  #: the last acceleration [m/s^2]; every car starts cruising

    def step(self, stamp: float, me: Observation, others: Sequence[Observation],
             **_: object) -> TrafficCommand:
        mine = cars_of([me])[0]
        lead, _lag = neighbours(mine, cars_of(others), self.lane, self.lane_width,
                                self.occupy)
        want = idm_accel(self.params, mine.v, None if lead is None else (lead[0], lead[1].v))
        want = float(np.clip(want, -self.accel_max, self.accel_max))
        want = float(np.clip(want, self.last - self.step_limit, self.last + self.step_limit))
        self.last = want
        return TrafficCommand(np.array([want, 0.0]))


def gap_acceptable(me: Car, cars: Sequence[Car], lane: int, lane_width: float,
                   occupy: float, *, lead_headway: float, lag_headway: float,
                   min_gap: float, horizon: float) -> bool:
    """A lane-change gap in ``lane`` for ``me``: the bumper gaps to the car ahead and
    behind in it are at least ``min_gap`` plus ``lead_headway`` s at ``me``'s speed
    (ahead) and ``lag_headway`` s at the follower's speed (behind), now and after
    ``horizon`` s at everyone's present speed."""
    lead, lag = neighbours(me, cars, lane, lane_width, occupy)
    for t in (0.0, horizon):
        if lead is not None:
            gap = lead[0] + t * (lead[1].v - me.v)
            if gap < min_gap + lead_headway * max(me.v, 0.0):
                return False
        if lag is not None:
            gap = lag[0] + t * (me.v - lag[1].v)
            if gap < min_gap + lag_headway * max(lag[1].v, 0.0):
                return False
    return True
