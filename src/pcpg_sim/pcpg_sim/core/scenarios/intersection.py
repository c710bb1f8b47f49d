"""Section VI-B: five vehicles on fixed straight paths cross a four-way intersection.

``scenario.road_edges`` (off by default, the paper's Table I) gives every vehicle's lane
its road's edges (issue 16): each road is two lanes ``2 lane_offset`` wide, so a lane's
corridor reaches ``lane_offset`` to its right and ``3 lane_offset`` to its left (across
the opposing lane); every planner is given every lane as a
:class:`~pcpg_planner.core.lanes.LanePath` with that corridor, and
:meth:`IntersectionScenario.extra_metrics` adds the time the ego's rectangle is off its
road. Every vehicle here follows its path (the path model), so the edges bound nothing a
car can do; they are there so that the same study runs with every issue-16 input on.
``car_length`` and ``car_width`` are every car's footprint.
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

import numpy as np

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.game import CostParams, FloatArray, Model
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

__all__ = ["INTERSECTION_OTHERS", "SPEC", "IntersectionConfig", "IntersectionScenario"]


@dataclasses.dataclass(frozen=True)
class IntersectionConfig:
    """Section VI-B: five vehicles cross a four-way intersection (section ``scenario``).

    The intersection centre is the origin; traffic keeps right. Every vehicle drives a
    fixed straight path through the centre of its lane, ``lane_offset`` from the road's
    centreline: the ego northbound (+y), ``v2`` and ``v5`` eastbound (+x, ``v5`` behind
    ``v2``), ``v3`` westbound (-x), ``v4`` southbound (-y, the ego's oncoming traffic).
    Distances are measured along each path from the start to the intersection centre.
    """

    duration: float = param(
        12.0, unit="s", lo=0.5, hi=600.0,
        doc="Run length: 12 s carries the ego from 30 m before to 30 m past the centre at "
            "5 m/s, through both conflict points and out of the box.")
    lane_offset: float = param(
        2.5, unit="m", lo=0.0, hi=10.0,
        doc="Lane centre to road centreline. 2.5 m (5 m lanes of a wide urban crossing) "
            "puts opposing lanes 5 m apart, so oncoming vehicles pass outside d_safe = 4 m; "
            "a 3.5 m lane would make every oncoming pass an overlap of the 2 m circles.")
    initial_speed: float = param(
        5.0, unit="m/s", lo=0.0, hi=40.0,
        doc="Initial speed of every vehicle: the 5 m/s the ego assumes as everyone's "
            "desired speed, so the hidden desired speeds show up only as the others "
            "accelerate, as in the paper's Fig. 8 story.")
    ego_distance: float = param(
        30.0, unit="m", lo=5.0, hi=500.0,
        doc="Ego start before the centre. 30 m is 5.5 s to the first conflict point at "
            "5 m/s: about 3 s longer than its 1.7 s / 4.2 m stop at 3 m/s^2, so a timely "
            "decision can always yield, and long enough for the others to speed up.")
    v2_distance: float = param(
        25.0, unit="m", lo=5.0, hi=500.0,
        doc="v2 (eastbound, the ego's near-side crossing) start before the centre: "
            "ego_distance - 2 lane_offset, so at 5 m/s both reach their conflict point "
            "(lane_offset, -lane_offset) at the same instant -- a real conflict that any "
            "desired speed above 5 m/s brings forward.")
    v3_distance: float = param(
        35.0, unit="m", lo=5.0, hi=500.0,
        doc="v3 (westbound, far side) start: ego_distance + 2 lane_offset, the same "
            "simultaneous arrival at (lane_offset, lane_offset).")
    v4_distance: float = param(
        30.0, unit="m", lo=5.0, hi=500.0,
        doc="v4 (southbound, oncoming) start: it crosses v2, v3 and v5 at the same time "
            "as the ego does, so it takes part in every crossing negotiation.")
    v5_distance: float = param(
        37.0, unit="m", lo=5.0, hi=500.0,
        doc="v5 (eastbound behind v2) start: 12 m behind v2, a 2.4 s gap at 5 m/s -- "
            "wide enough to slot into only if both keep 5 m/s, closed by a fast v5.")
    theta_min: float = param(1.0, lo=1e-3, hi=1e3, doc="Lower end of theta_j ~ U[1, 100].")
    theta_max: float = param(
        100.0, lo=1e-3, hi=1e3,
        doc="Upper end of theta_j (paper): 100 weighs collision avoidance very lightly, a "
            "safety-agnostic driver.")
    speed_min: float = param(5.0, unit="m/s", lo=0.0, hi=60.0,
                             doc="Lower end of the desired speed v_j ~ U[5, 15] (paper).")
    speed_max: float = param(15.0, unit="m/s", lo=0.0, hi=60.0,
                             doc="Upper end of v_j (paper); the ego assumes 5 m/s for all.")
    jerk_limit: float = param(
        2.94, unit="m/s^3", lo=0.0, hi=1e3,
        doc="How fast a simulated driver may change its action (K1's six-sigma jerk), as "
            "in the oncoming scenario.")
    obs_noise_pos: float = noise_params("other vehicles")[0]
    obs_noise_vel: float = noise_params("other vehicles")[1]
    road_edges: bool = param(
        False, doc="Give every lane its road's edges (two-lane roads 4 lane_offset wide, "
                   "issue 16); false: the paper's lanes without edges.")
    car_length: float = param(4.4, unit="m", lo=1.0, hi=20.0,
                              doc="Length of every car (the sim's default car).")
    car_width: float = param(1.8, unit="m", lo=0.5, hi=5.0, doc="Width of every car.")

    def check(self) -> None:
        ordered(self, "theta")
        ordered(self, "speed")


#: the other vehicles of the intersection: id, travel direction
INTERSECTION_OTHERS = (("v2", (1.0, 0.0)), ("v3", (-1.0, 0.0)), ("v4", (0.0, -1.0)),
                       ("v5", (1.0, 0.0)))


@dataclasses.dataclass
class IntersectionScenario(EgoNorthbound):
    """Ego northbound through the intersection; four path agents with hidden costs."""

    config: IntersectionConfig
    planner_config: PlannerConfig
    name: ClassVar[str] = "intersection"
    model: ClassVar[Model] = Model.PATH


    def paths(self) -> dict[str, tuple[FloatArray, FloatArray]]:
        """Each vehicle's start point and unit direction (ego first)."""
        c = self.config
        off = c.lane_offset
        out = {"ego": (np.array([off, -c.ego_distance]), np.array([0.0, 1.0]))}
        dist = {"v2": c.v2_distance, "v3": c.v3_distance, "v4": c.v4_distance,
                "v5": c.v5_distance}
        for aid, (ux, uy) in INTERSECTION_OTHERS:
            u = np.array([ux, uy])
            n = np.array([u[1], -u[0]])  # right-hand side of the direction of travel
            out[aid] = (-dist[aid] * u + off * n, u)
        return out

    def lane_paths(self, sample: dict[str, float] | None = None) -> dict[str, LanePath]:
        """Every vehicle's lane with its road's edges when ``road_edges`` is on (what
        the sim node publishes on ``pcpg/lane_references``); off: none, the planners
        latch each path at first sight."""
        c = self.config
        if not c.road_edges:
            return {}
        out = {}
        for aid, (start, u) in self.paths().items():
            out[aid] = LanePath(np.stack([start - 100.0 * u, start + 200.0 * u]), 0.0,
                                left=3.0 * c.lane_offset, right=c.lane_offset)
        return out

    def extra_metrics(self, trace: RunTrace) -> dict[str, float]:
        """With road edges: the ego's time off its road (:func:`..roads.off_road`);
        without: nothing (the paper's runs and their goldens keep their columns)."""
        c = self.config
        if not c.road_edges:
            return {}
        return off_road(trace, 0, self.lane_paths()["ego"], 3.0 * c.lane_offset,
                        c.lane_offset, length=c.car_length, width=c.car_width,
                        edge_margin=self.planner_config.edge_margin)

    def sample(self, rng: np.random.Generator) -> dict[str, float]:
        c = self.config
        out: dict[str, float] = {}
        for aid, _ in INTERSECTION_OTHERS:
            out[f"theta_{aid}"] = float(rng.uniform(c.theta_min, c.theta_max))
            out[f"vd_{aid}"] = float(rng.uniform(c.speed_min, c.speed_max))
        return out

    def build(self, sample: dict[str, float], method: str, cache: ProblemCache) -> World:
        c, pc = self.config, self.planner_config
        true_costs = {aid: CostParams.typical(pc, theta=sample[f"theta_{aid}"],
                                              desired_speed=sample[f"vd_{aid}"])
                      for aid, _ in INTERSECTION_OTHERS}
        agents = []
        lanes = self.lane_paths()
        for aid, (start, u) in self.paths().items():
            if aid == "ego":
                policy: Any = ego_policy(pc, method, Model.PATH, cache, known=true_costs)
            else:
                policy = PCPGPlanner(pc, method="pg", model=Model.PATH,
                                     self_cost=true_costs[aid],
                                     self_rate_limit=c.jerk_limit, cache=cache)
            if isinstance(policy, PCPGPlanner):
                for lane_id, lane in lanes.items():
                    policy.set_lane(lane_id, lane)
            agents.append(SimAgent(id=aid, position=start.copy(),
                                   velocity=c.initial_speed * u, heading=u.copy(),
                                   model=Model.PATH, policy=policy,
                                   length=c.car_length, width=c.car_width))
        return World(agents, pc.dt, world_accel_limit(pc, method))


SPEC = ScenarioSpec(
    name="intersection", title="Intersection-crossing scenario (paper section VI-B)",
    kind=Kind.SAMPLED, config=IntersectionConfig, scenario=IntersectionScenario,
    planner={"horizon_steps": PlannerValue(6, (
        "Intersection: 3 s (6 steps), not the oncoming 2 s. The corrector's safety "
        "constraints look only as far as the horizon, so it must cover stopping plus the "
        "time a crossing car occupies the conflict zone: 5 m/s / 3 m/s^2 = 1.7 s to stop "
        "and 2 d_safe / v = 0.5-1.6 s for a crossing car at 5-15 m/s to pass: 2.2-3.3 s, "
        "so 3 s. With 2 s the ego can enter the strip between two crossing lanes before "
        "the second car is within the horizon and then find no safe strategy (measured: "
        "seed 1, run 23, four ticks without one and a collision at 3.42 m). The paper "
        "does not state its intersection horizon.")),
        "comfort_distance": PlannerValue(50.0, (
            "Intersection: 50 m, not the oncoming 15 m. J_ij = (d_d / d)^2 per step weighs "
            "a car at distance d like a speed error of d_d / d m/s: at 15 m a pass at 4 m "
            "costs what 3.7 m/s of lost speed does, and with known costs the game chose "
            "passes at 1.6-3.5 m; at 50 m it costs 12.5 m/s. Chosen on calibration seeds "
            "101-103 only (40 runs each; never reported): pg-known 0/120 collisions "
            "(closest 4.42 m; at 15 m 18/40 and at 35 m 4/40 on seed 101), pcpg 0/120, "
            "pcpg-nominal 1/120, while pg with the assumed costs still collides (15/120). "
            "Eq. 26 (the ego's cost minimiser safe whenever a safe strategy exists) then "
            "fails on 11 of 105 sampled conflicts, against 40 at 15 m "
            "(tests/core/test_eq26_safety_conscious.py)."))})
