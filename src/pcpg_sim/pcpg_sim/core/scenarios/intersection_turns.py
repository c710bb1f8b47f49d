"""The intersection with curved turning paths (issue 16): the ego turns left across
oncoming traffic on a 12 m arc while an oncoming car goes straight, a second oncoming car
turns right on a 10 m arc into the ego's exit lane, and a car from the ego's left crosses
straight; 5 m x 2 m cars, every driver's theta and desired speed hidden.

Every car is a path car (:attr:`Model.PATH`, as at the paper's intersection: along-path
speed never negative) on its own lane given as a :class:`~pcpg_planner.core.lanes.LanePath`
polyline (:mod:`._turning`: straight approach, quarter arc, straight exit), to every
planner, the ego's included, so the game's path model follows the curve
(:mod:`pcpg_planner.core.frenet`), and the world moves each car along its polyline
(:class:`._turning.PathWorld`). Every lane carries its road's edges as its corridor
(``road_edges``: half a lane to its right, the kerb, one and a half to its left, the far
side of the road), the barrier of each car's own cost and a hard constraint of the ego's
corrector; a path car has no lateral freedom (its lateral offset is the chord's,
millimetres), so the corridor bounds only the game's chord-following rollout, whose
braking deviation falls inside the curve (towards the left edge of a left turn, 4.25 m
away after the margin). Whether the ego stays on the road is judged on its rectangle
against the crossing's drivable surface (the roads and the kerb fillets).

Judged on the cars' rectangles (:meth:`IntersectionTurnsScenario.run_metrics`): a
collision is an overlap of the ego's rectangle with another's over a step's motion (each
car's body axis its velocity, at rest its lane tangent where it is), speed and heading
deviations are against the ego's lane tangent where it is, and ``off_road_s`` is the time
any corner of the ego's rectangle is off the drivable surface.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.footprint import body_axis
from pcpg_planner.core.game import CostParams, FloatArray, Model
from pcpg_planner.core.lanes import LanePath
from pcpg_planner.core.metrics import paper_average
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.params import param
from pcpg_planner.core.pcca import PCCAController
from pcpg_planner.core.planner import Observation, PCPGPlanner

from ..geometry import car_corners, swept_gap
from ..world import RunMetrics, RunTrace, SimAgent, World, run_metrics
from ._turning import PathWorld, TurnGeometry, off_surface, turn_polyline
from .base import (
    EgoNorthbound,
    Kind,
    PlannerValue,
    ScenarioSpec,
    ego_policy,
    noise_params,
    ordered,
    world_accel_limit,
)

__all__ = ["SPEC", "TURNS_AGENTS", "IntersectionTurnsConfig", "IntersectionTurnsScenario",
           "PathTangents"]

#: points per step at which the ego's rectangle is checked against the drivable surface
EDGE_SUBSTEPS = 4

#: every car: id, travel direction on its approach, turn
TURNS_AGENTS = (("ego", (0.0, 1.0), "left"), ("v2", (0.0, -1.0), "straight"),
                ("v3", (0.0, -1.0), "right"), ("v4", (1.0, 0.0), "straight"))


@dataclasses.dataclass(frozen=True)
class IntersectionTurnsConfig:
    """The intersection with turning paths (section ``scenario``). Distances are along
    each car's approach from its start to the crossing road's centreline."""

    duration: float = param(
        12.0, unit="s", lo=0.5, hi=600.0,
        doc="Run length: 12 s carries the ego at 5 m/s from its start through the 19 m "
            "quarter arc (6.7 s in) and 26 m into its exit lane.")
    lane_width: float = param(
        3.5, unit="m", lo=2.5, hi=6.0,
        doc="Lane width: 3.5 m, an urban lane; each road has one lane each way (7 m), "
            "lane centres 1.75 m right of the road's centreline (traffic keeps right).")
    left_radius: float = param(
        12.0, unit="m", lo=5.0, hi=50.0,
        doc="Radius of the ego's left turn (its lane centre): 12 m, a left turn at an "
            "urban crossing; at 5 m/s it needs 2.1 m/s^2 of lateral acceleration. It "
            "starts 10.25 m before the crossing road's centreline and ends on the exit "
            "lane's centre: the path stays on the roads and the box (tested).")
    right_radius: float = param(
        10.0, unit="m", lo=4.0, hi=50.0,
        doc="Radius of v3's right turn: 10 m, half a lane inside a kerb of radius 8.25 m "
            "(right_radius - lane_width / 2, the corner fillets' radius); 3.6 m/s^2 "
            "lateral at its top desired speed of 6 m/s.")
    spacing: float = param(1.0, unit="m", lo=0.1, hi=10.0,
                           doc="Point spacing of the straight parts of the polylines (the "
                               "arcs have a point every 5 deg: within 11 mm of a 12 m arc).")
    exit_length: float = param(
        80.0, unit="m", lo=5.0, hi=1000.0,
        doc="Straight exit of each polyline past its arc (beyond it the lane continues "
            "straight anyway): longer than a run's travel at 15 m/s after the turn.")
    initial_speed: float = param(
        5.0, unit="m/s", lo=0.0, hi=40.0,
        doc="Initial speed of every car: the 5 m/s the ego assumes as everyone's desired "
            "speed, as at the straight intersection.")
    ego_distance: float = param(
        25.0, unit="m", lo=11.0, hi=500.0,
        doc="Ego start before the crossing road's centreline: 14.75 m of approach before "
            "its arc; at 5 m/s its rectangle enters v4's and v2's lanes at about 3.9 s "
            "(tools/turns_conflicts.py), more than the 1.7 s / 4.2 m it needs to stop "
            "at 3 m/s^2.")
    v2_distance: float = param(
        22.0, unit="m", lo=5.0, hi=500.0,
        doc="v2 (oncoming, straight) start: at 5 m/s it occupies the ego's swept path "
            "over 3.8-5.8 s, when the ego is in v2's lane (3.8-5.7 s): a simultaneous "
            "arrival, as at the straight intersection; any desired speed above 5 m/s "
            "brings it forward, below 5 back.")
    v3_distance: float = param(
        31.0, unit="m", lo=12.0, hi=500.0,
        doc="v3 (oncoming, turning right into the ego's exit lane) start: 9 m behind v2 "
            "(4 m between the bumpers at the start; v3 is the slower), so at 5 m/s it "
            "enters the exit lane the ego turns into at the same instant (5.45 s).")
    v4_distance: float = param(
        26.5, unit="m", lo=5.0, hi=500.0,
        doc="v4 (from the ego's left, straight) start: at 5 m/s it occupies the ego's "
            "swept path over 3.9-5.9 s while the ego is in v4's lane (3.95-5.85 s), the "
            "same simultaneous arrival.")
    theta_min: float = param(1.0, lo=1e-3, hi=1e3, doc="Lower end of theta_j ~ U[1, 100].")
    theta_max: float = param(100.0, lo=1e-3, hi=1e3,
                             doc="Upper end of theta_j (paper's intersection): 100 weighs "
                                 "collision avoidance very lightly.")
    speed_min: float = param(5.0, unit="m/s", lo=0.0, hi=60.0,
                             doc="Lower end of a straight driver's desired speed ~ U[5, 15] "
                                 "(the paper's intersection).")
    speed_max: float = param(15.0, unit="m/s", lo=0.0, hi=60.0,
                             doc="Upper end of a straight driver's desired speed.")
    turn_speed_min: float = param(
        3.0, unit="m/s", lo=0.0, hi=60.0,
        doc="Lower end of the right-turner's desired speed ~ U[3, 6]: a driver turning on "
            "a 10 m arc keeps its lateral acceleration under 3.6 m/s^2.")
    turn_speed_max: float = param(6.0, unit="m/s", lo=0.0, hi=60.0,
                                  doc="Upper end of the right-turner's desired speed.")
    jerk_limit: float = param(
        2.94, unit="m/s^3", lo=0.0, hi=1e3,
        doc="How fast a simulated driver may change its action (K1's six-sigma jerk).")
    road_edges: bool = param(
        True, doc="Give every lane its road's edges as its corridor: half a lane to its "
                  "right (the kerb), one and a half to its left (the road's far edge); "
                  "false: lanes without edges, a diagnostic (calibration seed 100, runs "
                  "0-5, pcpg: the same outcomes, progress within 0.4 m).")
    car_length: float = param(5.0, unit="m", lo=1.0, hi=20.0,
                              doc="Length of every car (issue 16: 5 m x 2 m cars).")
    car_width: float = param(2.0, unit="m", lo=0.5, hi=5.0, doc="Width of every car.")
    obs_noise_pos: float = noise_params("other vehicles")[0]
    obs_noise_vel: float = noise_params("other vehicles")[1]

    def check(self) -> None:
        ordered(self, "theta")
        ordered(self, "speed")
        ordered(self, "turn_speed")

    @property
    def curb_radius(self) -> float:
        """[m] the corner fillets' kerb radius: the right turn half a lane inside it."""
        return self.right_radius - 0.5 * self.lane_width


def geometries(c: IntersectionTurnsConfig) -> dict[str, TurnGeometry]:
    """Every car's path geometry (ego first)."""
    dist = {"ego": c.ego_distance, "v2": c.v2_distance, "v3": c.v3_distance,
            "v4": c.v4_distance}
    out = {}
    for aid, u, turn in TURNS_AGENTS:
        radius = {"left": c.left_radius, "right": c.right_radius}.get(turn, math.inf)
        out[aid] = TurnGeometry(u, turn, radius, c.lane_width, dist[aid], c.exit_length,
                                c.spacing)
    return out


class PathTangents:
    """A :class:`PCCAController` whose straight lanes are, every tick, each car's lane
    tangent line where it is (its baseline's path model maps its action along it), so
    the baseline turns with its path instead of keeping the direction of its first sight."""

    def __init__(self, inner: PCCAController, lanes: dict[str, LanePath]) -> None:
        self.inner = inner
        self.paths = lanes
        self.method = inner.method

    def step(self, stamp: float, ego: Observation, others: Sequence[Observation]) -> Any:
        for obs in (ego, *others):
            lane = self.paths.get(obs.id)
            if lane is not None:
                s, _ = lane.project(obs.position)
                pts, tan = lane.sample([s])
                self.inner.lanes[obs.id] = (pts[0], tan[0])
        return self.inner.step(stamp, ego, others)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)


@dataclasses.dataclass
class IntersectionTurnsScenario(EgoNorthbound):
    """Ego northbound turning left; v2 oncoming straight, v3 oncoming turning right, v4
    from the ego's left straight; all path cars with hidden costs."""

    config: IntersectionTurnsConfig
    planner_config: PlannerConfig
    name: ClassVar[str] = "intersection_turns"
    model: ClassVar[Model] = Model.PATH

    def lanes(self) -> dict[str, LanePath]:
        """Every car's lane: its path's polyline with its road's edges (module notes)."""
        c = self.config
        if c.road_edges:
            return {aid: LanePath(turn_polyline(g), left=1.5 * c.lane_width,
                                  right=0.5 * c.lane_width)
                    for aid, g in geometries(c).items()}
        return {aid: LanePath(turn_polyline(g)) for aid, g in geometries(c).items()}

    def lane_paths(self, sample: dict[str, float]) -> dict[str, LanePath]:
        """Every car's lane of a run (what the sim node publishes on
        ``pcpg/lane_references``)."""
        return self.lanes()

    def sample(self, rng: np.random.Generator) -> dict[str, float]:
        c = self.config
        out: dict[str, float] = {}
        for aid, _, turn in TURNS_AGENTS[1:]:
            out[f"theta_{aid}"] = float(rng.uniform(c.theta_min, c.theta_max))
            lo, hi = ((c.turn_speed_min, c.turn_speed_max) if turn != "straight"
                      else (c.speed_min, c.speed_max))
            out[f"vd_{aid}"] = float(rng.uniform(lo, hi))
        return out

    def build(self, sample: dict[str, float], method: str, cache: ProblemCache) -> World:
        c, pc = self.config, self.planner_config
        lanes = self.lanes()
        true_costs = {aid: CostParams.typical(pc, theta=sample[f"theta_{aid}"],
                                              desired_speed=sample[f"vd_{aid}"])
                      for aid, _, _ in TURNS_AGENTS[1:]}
        agents = []
        for aid, _, _ in TURNS_AGENTS:
            policy: Any
            if aid == "ego":
                policy = ego_policy(pc, method, Model.PATH, cache, known=true_costs)
                if isinstance(policy, PCCAController):
                    policy = PathTangents(policy, lanes)
            else:
                policy = PCPGPlanner(pc, method="pg", model=Model.PATH,
                                     self_cost=true_costs[aid],
                                     self_rate_limit=c.jerk_limit, cache=cache)
            if isinstance(policy, PCPGPlanner):
                for other_id, lane in lanes.items():
                    policy.set_lane(other_id, lane)
                    policy.set_agent(other_id, length=c.car_length, width=c.car_width)
            pts, tan = lanes[aid].sample([0.0])
            agents.append(SimAgent(id=aid, position=pts[0], velocity=c.initial_speed * tan[0],
                                   heading=tan[0].copy(), model=Model.PATH, policy=policy,
                                   length=c.car_length, width=c.car_width))
        return PathWorld(agents, pc.dt, world_accel_limit(pc, method), lanes)

    def tangents(self, trace: RunTrace) -> FloatArray:
        """Each car's lane tangent where it is at each sample ``(n+1, N, 2)``."""
        lanes = self.lanes()
        out = np.zeros_like(trace.positions)
        for j, aid in enumerate(trace.ids):
            lane = lanes[aid]
            for k, p in enumerate(trace.positions[:, j]):
                out[k, j] = lane.sample([lane.project(p)[0]])[1][0]
        return out

    def footprint_gaps(self, trace: RunTrace, tangents: FloatArray) -> FloatArray:
        """Least gap ``(n, N-1)`` between the ego's rectangle and each other's over each
        step's motion (the chord; body axes by :func:`body_axis` with the lane tangent
        where each car is, so a car at rest in the arc keeps the arc's direction)."""
        c = self.config
        n = trace.positions.shape[0] - 1
        size = (c.car_length, c.car_width)
        pos, vel = trace.positions, trace.velocities
        out = np.full((n, pos.shape[1] - 1), math.inf)
        for k in range(n):
            a = car_corners(pos[k, 0], body_axis(vel[k, 0], tangents[k, 0]), *size)
            for j in range(1, pos.shape[1]):
                b = car_corners(pos[k, j], body_axis(vel[k, j], tangents[k, j]), *size)
                rel = (pos[k + 1, 0] - pos[k, 0]) - (pos[k + 1, j] - pos[k, j])
                out[k, j - 1] = swept_gap(a, rel, b)
        return out

    def run_metrics(self, trace: RunTrace) -> RunMetrics:
        """The runner's metrics with the collisions and the gap of the rectangles along
        the curved paths, and the speed and heading deviations against the ego's lane
        tangent where it is."""
        pc = self.planner_config
        base = run_metrics(dataclasses.replace(trace, sizes=None), heading=self.ego_heading,
                           desired_speed=pc.ego_desired_speed,
                           safe_distance=pc.safe_distance)
        tangents = self.tangents(trace)
        gaps = self.footprint_gaps(trace, tangents)
        hit = np.flatnonzero((gaps <= 0.0).any(axis=1))
        first = float(hit[0] * trace.dt) if hit.size else math.nan
        tan, v = tangents[:, 0], trace.velocities[:, 0]
        along = np.einsum("ij,ij->i", v, tan)
        sv = np.abs(along - pc.ego_desired_speed)
        cross = tan[:, 0] * v[:, 1] - tan[:, 1] * v[:, 0]
        hd = np.degrees(np.abs(np.arctan2(cross, along)))
        return dataclasses.replace(
            base, collision=bool(hit.size), collision_time=first,
            min_gap=max(0.0, float(gaps.min())), footprint_collision=bool(hit.size),
            speed_dev_avg=paper_average(sv), speed_dev_max=float(sv.max()),
            heading_dev_avg_deg=paper_average(hd), heading_dev_max_deg=float(hd.max()))

    def extra_metrics(self, trace: RunTrace) -> dict[str, float]:
        """``off_road_s``: time [s] with a corner of the ego's rectangle off the drivable
        surface, checked at ``EDGE_SUBSTEPS`` points per step of the chord motion with
        the step's body axis (each point stands for ``dt / EDGE_SUBSTEPS``);
        ``edge_excess_m``: the farthest a corner got off it; ``progress_m``: the ego's
        travel along its lane; ``turned``: 1 if the ego's centre left the arc onto its
        exit lane within the run, else 0."""
        c = self.config
        lane = self.lanes()["ego"]
        pos, vel = trace.positions[:, 0], trace.velocities[:, 0]
        tangents = self.tangents(trace)[:, 0]
        worst, outside = 0.0, 0
        for k in range(pos.shape[0] - 1):
            axis = body_axis(vel[k], tangents[k])
            for q in range(EDGE_SUBSTEPS):
                p = pos[k] + (q / EDGE_SUBSTEPS) * (pos[k + 1] - pos[k])
                excess = max(off_surface(x, c.lane_width, c.curb_radius)
                             for x in car_corners(p, axis, c.car_length, c.car_width))
                worst = max(worst, excess)
                outside += excess > 0.0
        g = geometries(c)["ego"]
        s0, s1 = lane.project(pos[0])[0], lane.project(pos[-1])[0]
        arc_end = (g.distance + g.arc_start) + 0.5 * math.pi * g.radius
        return {"off_road_s": outside * trace.dt / EDGE_SUBSTEPS, "edge_excess_m": worst,
                "progress_m": s1 - s0, "turned": float(s1 > arc_end)}


SPEC = ScenarioSpec(
    name="intersection_turns",
    title="Intersection with curved turning paths: unprotected left turn on a 12 m arc, "
          "an oncoming right turn on a 10 m arc, 5 m x 2 m cars (issue 16)",
    kind=Kind.SAMPLED, config=IntersectionTurnsConfig, scenario=IntersectionTurnsScenario,
    planner={
        "horizon_steps": PlannerValue(
            6, "3 s (6 steps), as at the straight intersection: stopping from 5 m/s at "
               "3 m/s^2 (1.7 s) plus the time a crossing car takes to pass the conflict "
               "zone."),
        "comfort_distance": PlannerValue(
            50.0, "50 m, as at the straight intersection (issue 17's calibration on seeds "
                  "101-103): at 15 m the game trades a close pass for speed."),
        "footprint_circles": PlannerValue(
            3, "the cover on: three circles of radius 1.30 m cover each 5 m x 2 m car, so "
               "the game and the corrector see the cars' length and heading (issue 16)."),
    })
