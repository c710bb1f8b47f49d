"""Section VI-A: two vehicles meet on a narrow road; the other driver's theta is hidden."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import numpy as np

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.game import CostParams, Model
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.params import param
from pcpg_planner.core.planner import PCPGPlanner

from ..world import SimAgent, World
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

__all__ = ["SPEC", "OncomingConfig", "OncomingScenario"]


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

    def build(self, sample: dict[str, float], method: str, cache: ProblemCache) -> World:
        c, pc = self.config, self.planner_config
        true_cost = CostParams.typical(pc, theta=sample["theta2"], desired_speed=c.speed)
        ego = SimAgent(id="ego", position=np.array([0.0, 0.0]),
                       velocity=np.array([0.0, c.speed]), heading=np.array([0.0, 1.0]),
                       policy=ego_policy(pc, method, Model.PLANAR, cache,  # type: ignore[arg-type]
                                         known={"v2": true_cost}))
        other = SimAgent(
            id="v2", position=np.array([sample["offset"], c.initial_gap]),
            velocity=np.array([0.0, -c.speed]), heading=np.array([0.0, -1.0]),
            policy=PCPGPlanner(pc, method="pg", self_cost=true_cost,
                               self_rate_limit=c.jerk_limit, cache=cache))
        return World([ego, other], pc.dt, world_accel_limit(pc, method))


SPEC = ScenarioSpec(
    name="oncoming", title="Oncoming-traffic scenario (paper section VI-A)",
    kind=Kind.SAMPLED, config=OncomingConfig, scenario=OncomingScenario,
    planner={"reach_set": PlannerValue("jerk", (
        "Oncoming: 'jerk', not the paper's C ball. The other car's action stays within K1 "
        "(tau - t + 1) dt of its last observed one (eq. 19; the simulated driver's rate "
        "limit keeps it) and in the action box; its predicted change a+(t) - a+(t-1) is "
        "known at t, so the K2 half of C need not be assumed. The set is about half the "
        "ball (3.6 m against 5.4 m at 2 s), and no less than the driver can do "
        "(docs/results.md, oncoming: 0/500 collisions, 0 broken ticks of eq. 19 or of "
        "C); 'ball' reproduces the paper's sets."))})
