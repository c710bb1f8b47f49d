"""Section VI-A: two vehicles meet on a narrow road; the other driver's theta is hidden.

The paper's road has no edges (the study's default, Table I). ``scenario.road_edges``
gives it a pair (issue 16): a straight road ``road_width`` wide whose centre line lies
midway between the two drivers' lines (``offset / 2`` to the ego's right), so each driver
has ``(road_width - offset) / 2`` to the edge on its own left, the side it swerves to.
Both planners are given both lanes as :class:`~pcpg_planner.core.lanes.LanePath` lines
with that corridor (the ego's and the other's cost carry the edge barrier, the ego's
corrector the edge as a hard constraint), and :meth:`OncomingScenario.extra_metrics`
adds the time the ego's rectangle is off the road. ``car_length`` and ``car_width`` are
both cars' footprint (the cover's rectangles when ``planner.footprint_circles`` > 1);
``standstill`` makes both cars brake to a standstill instead of backing up (as
``oncoming_arc``'s; the planner's own ``standstill`` and ``stop_in_lane`` are set apart).
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import numpy as np

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.game import CostParams, Model
from pcpg_planner.core.lanes import LanePath
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.params import param
from pcpg_planner.core.planner import PCPGPlanner

from ..roads import off_road
from ..world import RunTrace, SimAgent, World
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

__all__ = ["SPEC", "OncomingConfig", "OncomingRoadConfig", "OncomingScenario"]


@dataclasses.dataclass(frozen=True)
class OncomingConfig:
    """Section VI-A: two vehicles meet on a narrow road (section ``scenario``)."""

    duration: float = param(15.0, unit="s", lo=0.5, hi=600.0, doc="Run length (paper: 15 s).")
    speed: float = param(5.0, unit="m/s", lo=0.0, hi=40.0,
                         doc="Initial and desired speed of both vehicles (paper: 5 m/s).")
    initial_gap: float = param(
        60.0, unit="m", lo=5.0, hi=1000.0,
        doc="Initial longitudinal distance. 60 m at a 10 m/s closing speed puts the "
            "encounter at about 6 s, where the paper's PG run collides (6.2 s).")
    offset_min: float = param(0.2, unit="m", lo=0.0, hi=10.0,
                              doc="Lower end of x2(0) - x1(0) ~ U[0.2, 2] (paper).")
    offset_max: float = param(2.0, unit="m", lo=0.0, hi=10.0,
                              doc="Upper end of the lateral offset (paper).")
    theta_min: float = param(1.0, lo=1e-3, hi=1e3, doc="Lower end of theta2 ~ U[1, 10].")
    theta_max: float = param(10.0, lo=1e-3, hi=1e3, doc="Upper end of theta2 (paper).")
    jerk_limit: float = param(
        2.94, unit="m/s^3", lo=0.0, hi=1e3,
        doc="How fast a simulated human may change its action: K1's six-sigma highway "
            "jerk. The decision makers are human drivers, and humans are jerk-limited.")
    obs_noise_pos: float = noise_params("other vehicle")[0]
    obs_noise_vel: float = noise_params("other vehicle")[1]

    def check(self) -> None:
        ordered(self, "offset")
        ordered(self, "theta")


@dataclasses.dataclass(frozen=True)
class OncomingRoadConfig(OncomingConfig):
    """The straight oncoming road's file section: the paper's values, and the road's
    edges and the cars' size (off by default: the paper's edgeless road, Table I)."""

    road_edges: bool = param(
        False, doc="Give the road its two edges, road_width apart, midway about the two "
                   "drivers' lines (issue 16); false: the paper's road without edges.")
    road_width: float = param(
        7.0, unit="m", lo=2.0, hi=30.0,
        doc="Width between the road's edges: 7 m, two 3.5 m rural lanes, as the arc "
            "world's road; each driver has (7 - offset) / 2 = 2.5-3.4 m to its outer edge.")
    car_length: float = param(4.4, unit="m", lo=1.0, hi=20.0,
                              doc="Length of both cars (the sim's default car).")
    car_width: float = param(1.8, unit="m", lo=0.5, hi=5.0, doc="Width of both cars.")
    standstill: bool = param(
        False, doc="Both cars brake to a standstill and do not back up (pcpg_sim "
                   "SimAgent.standstill; with road edges, pair it with planner.standstill "
                   "and planner.stop_in_lane); false: eq. 33, a car brakes through zero "
                   "and reverses, as in the paper.")


@dataclasses.dataclass
class OncomingScenario(EgoNorthbound):
    """Ego heads +y from (0, 0); vehicle 2 heads -y from (offset, gap), theta2 unknown."""

    config: OncomingConfig
    planner_config: PlannerConfig
    name: ClassVar[str] = "oncoming"
    model: ClassVar[Model] = Model.PLANAR


    def sample(self, rng: np.random.Generator) -> dict[str, float]:
        c = self.config
        return {"offset": float(rng.uniform(c.offset_min, c.offset_max)),
                "theta2": float(rng.uniform(c.theta_min, c.theta_max))}

    def _road(self) -> OncomingRoadConfig | None:
        """The road's edges and the cars' size, if the file has them (the arc world's
        config is an :class:`OncomingConfig` of its own)."""
        c = self.config
        return c if isinstance(c, OncomingRoadConfig) else None

    def road_lanes(self, offset: float) -> dict[str, LanePath]:
        """Both lanes as the drivers keep them, the ego's line ``x = 0`` heading +y and
        the other's ``x = offset`` heading -y, each with the road's edges (the road
        ``road_width`` wide about ``x = offset / 2``) when ``road_edges`` is on."""
        road = self._road()
        span = (-100.0, self.config.initial_gap + 100.0)
        ego_pts = np.array([[0.0, span[0]], [0.0, span[1]]])
        other_pts = np.array([[offset, span[1]], [offset, span[0]]])
        if road is None or not road.road_edges:
            return {"ego": LanePath(ego_pts), "v2": LanePath(other_pts)}
        near = 0.5 * (road.road_width - offset)  # to each driver's left edge
        far = 0.5 * (road.road_width + offset)
        return {"ego": LanePath(ego_pts, 0.0, left=near, right=far),
                "v2": LanePath(other_pts, 0.0, left=near, right=far)}

    def build(self, sample: dict[str, float], method: str, cache: ProblemCache) -> World:
        c, pc = self.config, self.planner_config
        road = self._road()
        true_cost = CostParams.typical(pc, theta=sample["theta2"], desired_speed=c.speed)
        policy = ego_policy(pc, method, Model.PLANAR, cache, known={"v2": true_cost})
        other_policy = PCPGPlanner(pc, method="pg", self_cost=true_cost,
                                   self_rate_limit=c.jerk_limit, cache=cache)
        length, width = SimAgent.length, SimAgent.width  # the sim's default car
        standstill = False
        if road is not None:
            length, width, standstill = road.car_length, road.car_width, road.standstill
            lanes = self.road_lanes(sample["offset"]) if road.road_edges else {}
            for planner in (policy, other_policy):
                if isinstance(planner, PCPGPlanner):
                    for agent_id, lane in lanes.items():
                        planner.set_lane(agent_id, lane)
        ego = SimAgent(id="ego", position=np.array([0.0, 0.0]),
                       velocity=np.array([0.0, c.speed]), heading=np.array([0.0, 1.0]),
                       policy=policy, length=length, width=width,  # type: ignore[arg-type]
                       standstill=standstill)
        other = SimAgent(
            id="v2", position=np.array([sample["offset"], c.initial_gap]),
            velocity=np.array([0.0, -c.speed]), heading=np.array([0.0, -1.0]),
            policy=other_policy, length=length, width=width, standstill=standstill)
        return World([ego, other], pc.dt, world_accel_limit(pc, method))

    def lane_paths(self, sample: dict[str, float]) -> dict[str, LanePath]:
        """Both lanes of a run with the road's edges (what the sim node publishes on
        ``pcpg/lane_references``); without edges, none: the planners latch the lines."""
        road = self._road()
        return self.road_lanes(sample["offset"]) if road and road.road_edges else {}

    def extra_metrics(self, trace: RunTrace) -> dict[str, float]:
        """With road edges: the ego's time off the road (:func:`..roads.off_road`), and
        the same figures for the other car (``v2_`` prefix); without: nothing (the
        paper's runs and their goldens keep their columns)."""
        road = self._road()
        if road is None or not road.road_edges:
            return {}
        offset = float(trace.positions[0, 1, 0])
        lanes = self.road_lanes(offset)
        near, far = 0.5 * (road.road_width - offset), 0.5 * (road.road_width + offset)
        out = {}
        for index, (agent_id, prefix) in enumerate((("ego", ""), ("v2", "v2_"))):
            figures = off_road(trace, index, lanes[agent_id], near, far,
                               length=road.car_length, width=road.car_width,
                               edge_margin=self.planner_config.edge_margin)
            out.update({prefix + k: v for k, v in figures.items()})
        return out


SPEC = ScenarioSpec(
    name="oncoming", title="Oncoming-traffic scenario (paper section VI-A)",
    kind=Kind.SAMPLED, config=OncomingRoadConfig, scenario=OncomingScenario,
    planner={"comfort_distance": PlannerValue(16.0, (
        "Oncoming: 16 m, not the schema's 15. J_ij = d_d^2 / (d^2 + delta) per step; with "
        "known costs (pg-known) the game at 15 m chose passes just above 4 m at the 0.5 s "
        "samples that dipped below it between them (3/100 grazes at 3.93 m on seed 101; "
        "23/500 at 3.89 m on seed 0 before this value). Chosen as the smallest whole "
        "metre with no pg-known collision on the calibration seeds 100 and 101 (100 runs "
        "each; never reported): pg-known 0/200 (closest 4.13 m, 4.10 m), pcpg 0/200 with "
        "5.81 and 5.93 deg average heading deviation, while pg with the assumed costs "
        "still collides (29/100 on seed 101). 17 m: pg-known 0/100 (4.28 m) but pcpg "
        "6.01 deg on seed 101; a 1.5 s horizon with 17 m: pg-known 2/100 and 10 ticks "
        "without a safe strategy (docs/results.md).")),
        "reach_set": PlannerValue("jerk", (
        "Oncoming: 'jerk', not the paper's C ball. The other car's action stays within K1 "
        "(tau - t + 1) dt of its last observed one (eq. 19; the simulated driver's rate "
        "limit keeps it) and in the action box; its predicted change a+(t) - a+(t-1) is "
        "known at t, so the K2 half of C need not be assumed. The set is about half the "
        "ball (3.6 m against 5.4 m at 2 s), and no less than the driver can do "
        "(docs/results.md, oncoming: 0/500 collisions, 0 broken ticks of eq. 19 or of "
        "C); 'ball' reproduces the paper's sets."))})
