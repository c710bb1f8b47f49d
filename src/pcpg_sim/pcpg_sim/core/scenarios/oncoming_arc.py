"""The oncoming road of section VI-A bent on an arc: two 5 m x 2 m cars meet on a
two-lane road curving left with radius 60 m, the other driver's theta hidden.

The road: one centreline polyline, the ego's lane centre, an arc of ``radius`` about
``(-radius, 0)`` traversed counter-clockwise from ``(0, 0)`` (heading +y, so the road
bends to the ego's left), sampled every ``spacing`` metres. The opposing lane lies to
the ego's left; the road's edges are the outer lane boundaries, ``lane_width / 2`` to
the ego's right and ``1.5 lane_width`` to its left. The other driver, as in the paper,
keeps a line only ``offset ~ U[offset_min, offset_max]`` left of the ego's centreline
(an arc of radius ``radius - offset``), cutting across the centre of the road: the
interaction of section VI-A on a curve. Every lane is given to every planner as a
:class:`~pcpg_planner.core.lanes.LanePath` with its corridor, the ego's too (its own
lane, ``ego_keeps_lane``; the other's the whole road); the other
drives its own curved lane in the sim (its planar game tracks the arc in the lane's
Frenet frame). PCCA, whose nominal controller tracks a straight line, is given each
tick every lane's chord from that agent's place on it to one horizon ahead.

Judged on the cars' rectangles (:meth:`OncomingArcScenario.run_metrics`): collisions
are overlaps of the rectangles, speed and heading deviations are measured against the
ego's lane tangent at its place on the arc, and ``off_road_s`` is the time any corner of
the ego's rectangle is outside the road's edges (``off_road_centre_s``: its centre
outside the planner's corridor, the edges less ``edge_margin``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.footprint import BODY_MIN_SPEED, body_axis
from pcpg_planner.core.game import CostParams, FloatArray, Model
from pcpg_planner.core.lanes import LanePath
from pcpg_planner.core.metrics import paper_average
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.params import param
from pcpg_planner.core.pcca import PCCAController
from pcpg_planner.core.planner import Observation, PCPGPlanner

from ..geometry import car_corners
from ..world import RunMetrics, RunTrace, SimAgent, World, run_metrics
from .base import (
    Kind,
    PlannerValue,
    ScenarioSpec,
    ego_policy,
    world_accel_limit,
)
from .oncoming import OncomingConfig, OncomingScenario

__all__ = ["SPEC", "OncomingArcConfig", "OncomingArcScenario", "TangentLanes"]

#: [m/s] a speed along the lane tangent below minus this is backing up (``backing_s``)
BACKING_SPEED = 0.05

#: points per step at which the ego's rectangle is checked against the road edges
#: (the motion is linear within a step, eq. 33; 0 and every quarter step)
EDGE_SUBSTEPS = 4


@dataclasses.dataclass(frozen=True)
class OncomingArcConfig(OncomingConfig):
    """The oncoming road on an arc (section ``scenario``): the straight road's values
    (run length, speed, gap, offset and theta2 ranges, jerk limit, noise), measured along
    the arc, and the road's and cars' geometry."""

    speed: float = param(5.0, unit="m/s", lo=0.0, hi=40.0,
                         doc="Initial and desired speed of both cars (paper: 5 m/s); "
                             "on a 60 m arc it needs 0.42 m/s^2 of lateral acceleration.")
    initial_gap: float = param(
        60.0, unit="m", lo=5.0, hi=1000.0,
        doc="Initial distance along the ego's centreline (as the straight road's 60 m: "
            "the encounter at about 6 s at a 10 m/s closing speed).")
    offset_min: float = param(0.2, unit="m", lo=0.0, hi=10.0,
                              doc="Lower end of the other's line, left of the ego's "
                                  "centreline, ~ U[0.2, 2] (the paper's offset).")
    radius: float = param(60.0, unit="m", lo=10.0, hi=10000.0,
                          doc="Radius of the ego's lane centreline (issue 16: 60 m).")
    lane_width: float = param(3.5, unit="m", lo=2.0, hi=6.0,
                              doc="Width of each of the two lanes: 3.5 m, a rural road's "
                                  "lane; the road is 7 m between its edges.")
    spacing: float = param(2.0, unit="m", lo=0.1, hi=10.0,
                           doc="Arc length between the centreline polyline's points: "
                               "2 m chords of a 60 m arc lie within 8 mm of it.")
    road_edges: bool = param(
        True, doc="Give every lane its corridor (the road's edges); false: lanes without "
                  "edges, a diagnostic (the metrics still judge against the road's edges).")
    ego_keeps_lane: bool = param(
        True, doc="The ego's corridor is its own lane (its left bound lane_width / 2 "
                  "from its centreline, the right one the road's edge): it never swerves "
                  "into the oncoming lane, so where it finds no safe strategy it stops in "
                  "its own lane, not in the other's way (seed 100, run 5, with the whole "
                  "road: it swerved left, stopped there and was hit). False: the whole "
                  "road. The metrics judge against the road's edges either way.")
    car_length: float = param(5.0, unit="m", lo=1.0, hi=20.0,
                              doc="Length of both cars (issue 16: 5 m x 2 m cars).")
    car_width: float = param(2.0, unit="m", lo=0.5, hi=5.0, doc="Width of both cars.")
    standstill: bool = param(
        True, doc="Both cars brake to a standstill and do not back up (pcpg_sim "
                  "SimAgent.standstill: the speed along the lane's direction floored at "
                  "0); false: eq. 33, a car brakes through zero and reverses.")


def arc_centreline(cfg: OncomingArcConfig) -> FloatArray:
    """The ego's lane centreline ``(P, 2)``: the arc from 40 m behind the ego's start to
    40 m past where it would be at the end of a run at its speed."""
    reach = cfg.speed * cfg.duration + 40.0
    count = int(math.ceil((reach + 40.0) / cfg.spacing)) + 1
    s = np.linspace(-40.0, reach, count)
    phi = s / cfg.radius
    return np.stack([-cfg.radius + cfg.radius * np.cos(phi), cfg.radius * np.sin(phi)],
                    axis=1)


class TangentLanes:
    """A :class:`PCCAController` whose straight lanes are, every tick, each agent's lane
    chord from its place on the lane to the point one horizon ahead at its speed (the
    line kept, ``offset`` from the centreline, through both), so the baseline's LQR
    nominal, which tracks a straight line, steers round the curve; on the tangent line it
    would see no error and drive straight off the arc."""

    def __init__(self, inner: PCCAController, lanes: dict[str, LanePath],
                 horizon: float) -> None:
        self.inner = inner
        self.paths = lanes
        self.horizon = horizon  #: [s] how far ahead the chord reaches, at each car's speed
        self.method = inner.method

    def step(self, stamp: float, ego: Observation, others: Sequence[Observation]) -> Any:
        for obs in (ego, *others):
            lane = self.paths.get(obs.id)
            if lane is None:
                continue
            s, _ = lane.project(obs.position)
            ahead = max(float(np.hypot(*obs.velocity)) * self.horizon, 1.0)
            pts, tan = lane.sample([s, s + ahead])
            kept = pts + lane.offset * np.stack([-tan[:, 1], tan[:, 0]], axis=1)
            chord = kept[1] - kept[0]
            self.inner.lanes[obs.id] = (kept[0], chord / float(np.hypot(*chord)))
        return self.inner.step(stamp, ego, others)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)


@dataclasses.dataclass
class OncomingArcScenario(OncomingScenario):
    """Ego starts at (0, 0) heading +y on the arc; the other starts ``initial_gap``
    further along it, on its own line ``offset`` to the ego's left, heading back (the
    straight road's samples: offset and theta2)."""

    config: OncomingArcConfig
    planner_config: PlannerConfig
    name: ClassVar[str] = "oncoming_arc"

    def lanes(self, offset: float) -> dict[str, LanePath]:
        """Both agents' lanes: the ego's centreline with the road's edges, and the same
        centreline reversed for the other with its line ``offset`` to the ego's left
        (to its own right) and the same edges seen from its side."""
        c = self.config
        pts = arc_centreline(c)
        near, far = 0.5 * c.lane_width, 1.5 * c.lane_width
        if not c.road_edges:
            return {"ego": LanePath(pts), "v2": LanePath(pts[::-1].copy(), -offset)}
        left = near if c.ego_keeps_lane else far
        return {"ego": LanePath(pts, 0.0, left=left, right=near),
                "v2": LanePath(pts[::-1].copy(), -offset, left=near, right=far)}

    def lane_paths(self, sample: dict[str, float]) -> dict[str, LanePath]:
        """Every agent's lane of a run (what the sim node publishes on
        ``pcpg/lane_references`` for the planner nodes)."""
        return self.lanes(sample["offset"])

    def build(self, sample: dict[str, float], method: str, cache: ProblemCache) -> World:
        c, pc = self.config, self.planner_config
        lanes = self.lanes(sample["offset"])
        true_cost = CostParams.typical(pc, theta=sample["theta2"], desired_speed=c.speed)
        policy: Any = ego_policy(pc, method, Model.PLANAR, cache, known={"v2": true_cost})
        if isinstance(policy, PCCAController):
            policy = TangentLanes(policy, lanes, pc.horizon_steps * pc.dt)
        other_policy = PCPGPlanner(pc, method="pg", self_cost=true_cost,
                                   self_rate_limit=c.jerk_limit, cache=cache)
        for planner in (policy, other_policy):
            if isinstance(planner, PCPGPlanner):
                for agent_id, lane in lanes.items():
                    planner.set_lane(agent_id, lane)
                    planner.set_agent(agent_id, length=c.car_length, width=c.car_width)
        phi = c.initial_gap / c.radius
        r2 = c.radius - sample["offset"]
        heading2 = np.array([math.sin(phi), -math.cos(phi)])
        ego = SimAgent(id="ego", position=np.array([0.0, 0.0]),
                       velocity=np.array([0.0, c.speed]), heading=np.array([0.0, 1.0]),
                       policy=policy, length=c.car_length, width=c.car_width,
                       standstill=c.standstill, lane=lanes["ego"])
        other = SimAgent(
            id="v2", position=np.array([-c.radius + r2 * math.cos(phi), r2 * math.sin(phi)]),
            velocity=c.speed * heading2, heading=heading2, policy=other_policy,
            length=c.car_length, width=c.car_width, standstill=c.standstill,
            lane=lanes["v2"])
        return World([ego, other], pc.dt, world_accel_limit(pc, method))

    def _ego_lane_samples(self, trace: RunTrace) -> tuple[FloatArray, FloatArray]:
        """The ego lane's unit tangent ``(n+1, 2)`` at the ego's place each sample, and
        the ego's lateral offset ``(n+1,)`` from its centreline."""
        lane = self.lanes(0.0)["ego"]
        tangents, lats = [], []
        for p in trace.positions[:, 0]:
            s, lat = lane.project(p)
            tangents.append(lane.sample([s])[1][0])
            lats.append(lat)
        return np.stack(tangents), np.array(lats)

    def run_metrics(self, trace: RunTrace) -> RunMetrics:
        """The runner's metrics on the rectangles, with the speed and heading deviations
        against the lane tangent at the ego's place (not a fixed axis); the heading
        deviation counts 0 at a standstill (speed under ``BODY_MIN_SPEED``): a stopped
        car has no heading."""
        pc = self.planner_config
        base = run_metrics(trace, heading=self.ego_heading,
                           desired_speed=pc.ego_desired_speed,
                           safe_distance=pc.safe_distance, footprint=True)
        tangents, _ = self._ego_lane_samples(trace)
        v = trace.velocities[:, 0]
        sv = np.abs(np.einsum("ij,ij->i", v, tangents) - pc.ego_desired_speed)
        cross = tangents[:, 0] * v[:, 1] - tangents[:, 1] * v[:, 0]
        hd = np.degrees(np.abs(np.arctan2(cross, np.einsum("ij,ij->i", v, tangents))))
        # a car standing still has no heading: the direction of a residual mm/s velocity
        # (a stopped car's lateral speed is kept by the standstill floor) counts 0
        hd = np.where(np.hypot(v[:, 0], v[:, 1]) >= BODY_MIN_SPEED, hd, 0.0)
        return dataclasses.replace(
            base, speed_dev_avg=paper_average(sv), speed_dev_max=float(sv.max()),
            heading_dev_avg_deg=paper_average(hd), heading_dev_max_deg=float(hd.max()))

    def extra_metrics(self, trace: RunTrace) -> dict[str, float]:
        """``off_road_s``: time [s] with a corner of the ego's rectangle outside the road
        edges, checked at ``EDGE_SUBSTEPS`` points per step of the linear motion with the
        step's body axis (each checked point stands for ``dt / EDGE_SUBSTEPS``);
        ``edge_excess_m``: the largest distance a corner got past an edge (0: none);
        ``off_road_centre_s``: the same time for the ego's centre outside the corridor the
        planner keeps it in (the edges less ``edge_margin``); ``backing_s``: the time the
        ego moves backwards along its lane (its speed along the tangent below
        ``-BACKING_SPEED``)."""
        c, pc = self.config, self.planner_config
        lane = self.lanes(0.0)["ego"]  # its centreline; the edges are the road's
        left, right = 1.5 * c.lane_width, 0.5 * c.lane_width
        pos, vel = trace.positions[:, 0], trace.velocities[:, 0]
        n = pos.shape[0] - 1
        tangents, _ = self._ego_lane_samples(trace)
        worst, outside, centre_out = -math.inf, 0, 0
        for k in range(n):
            axis = body_axis(vel[k], tangents[k])
            for q in range(EDGE_SUBSTEPS):
                p = pos[k] + (q / EDGE_SUBSTEPS) * (pos[k + 1] - pos[k])
                lats = [lane.project(x)[1] for x in car_corners(p, axis, c.car_length,
                                                                 c.car_width)]
                excess = max(max(lats) - left, -right - min(lats))
                worst = max(worst, excess)
                outside += excess > 0.0
                lat = lane.project(p)[1]
                centre_out += (lat > left - pc.edge_margin + 1e-9
                               or lat < -(right - pc.edge_margin) - 1e-9)
        step = trace.dt / EDGE_SUBSTEPS
        back = np.einsum("ij,ij->i", vel, tangents) < -BACKING_SPEED
        return {"off_road_s": outside * step, "edge_excess_m": max(worst, 0.0),
                "off_road_centre_s": centre_out * step,
                "backing_s": float(np.count_nonzero(back[:-1])) * trace.dt}


SPEC = ScenarioSpec(
    name="oncoming_arc",
    title="Oncoming road on a 60 m arc, 5 m x 2 m cars, road edges (issue 16)",
    kind=Kind.SAMPLED, config=OncomingArcConfig, scenario=OncomingArcScenario,
    planner={
        "footprint_circles": PlannerValue(
            3, "the cover on: three circles of radius 1.30 m cover each 5 m x 2 m car, "
               "so the game and the corrector see the cars' length (issue 16)"),
        "edge_margin": PlannerValue(
            1.3, "the cover circles' radius: a centre this far inside an edge keeps the "
                 "2 m wide car's corners on the road at a heading error up to 7 deg "
                 "(1.0 + 2.5 sin 7 deg = 1.30 m)"),
        "standstill": PlannerValue(
            True, "the world's cars brake to a standstill and do not back up "
                  "(scenario.standstill), and the corrector predicts them, and the ego, "
                  "on that motion."),
        "stop_in_lane": PlannerValue(
            True, "issue 16: never off the road. With the paper's reachable sets the road "
                  "has no safe strategy at the encounter on some ticks (docs/results.md), "
                  "and the minimum-loss one left the road in 200/200 runs."),
    })
