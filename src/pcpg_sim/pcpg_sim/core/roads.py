"""The road-edge metric of the worlds with road edges: how long, and how far, a car's
rectangle is outside its road.

:func:`off_road` judges one agent of a run against its road: a lane centreline
(:class:`~pcpg_planner.core.lanes.LanePath`, its offset ignored) and the distances of the
road's left and right edges from it. The rectangle is checked at ``substeps`` points per
step of the linear motion (eq. 33), oriented by the heading rule of the collision metric
(the velocity's direction above 0.5 m/s, else the lane's); each checked point stands for
``dt / substeps`` seconds.
"""

from __future__ import annotations

import math

from pcpg_planner.core.footprint import body_axis
from pcpg_planner.core.lanes import LanePath

from .geometry import car_corners
from .world import RunTrace

__all__ = ["EDGE_SUBSTEPS", "off_road"]

#: points per step at which a rectangle is checked against the road edges (0 and every
#: quarter step of the linear motion)
EDGE_SUBSTEPS = 4


def off_road(trace: RunTrace, agent: int, lane: LanePath, left: float, right: float, *,
             length: float, width: float, edge_margin: float,
             substeps: int = EDGE_SUBSTEPS) -> dict[str, float]:
    """``off_road_s``: time [s] a corner of agent ``agent``'s ``length`` x ``width``
    rectangle is outside the road (``left`` / ``right`` [m] of ``lane``'s centreline);
    ``edge_excess_m``: the farthest a corner got past an edge (0: never);
    ``off_road_centre_s``: the time its centre is outside the corridor a planner keeps
    it in (the edges less ``edge_margin``)."""
    pos, vel = trace.positions[:, agent], trace.velocities[:, agent]
    worst, outside, centre_out = -math.inf, 0, 0
    for k in range(pos.shape[0] - 1):
        s, _ = lane.project(pos[k])
        axis = body_axis(vel[k], lane.sample([s])[1][0])
        for q in range(substeps):
            p = pos[k] + (q / substeps) * (pos[k + 1] - pos[k])
            lats = [lane.project(x)[1] for x in car_corners(p, axis, length, width)]
            excess = max(max(lats) - left, -right - min(lats))
            worst = max(worst, excess)
            outside += excess > 0.0
            lat = lane.project(p)[1]
            centre_out += (lat > left - edge_margin + 1e-9
                           or lat < -(right - edge_margin) - 1e-9)
    step = trace.dt / substeps
    return {"off_road_s": outside * step, "edge_excess_m": max(worst, 0.0),
            "off_road_centre_s": centre_out * step}
