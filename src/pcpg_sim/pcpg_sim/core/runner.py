"""Run one scenario sample with one method, ROS-free."""

from __future__ import annotations

import numpy as np

from pcpg_planner.core.nlp import ProblemCache

from .scenarios import Scenario
from .world import RunMetrics, RunTrace, run_metrics

__all__ = ["simulate"]


def simulate(scenario: Scenario, sample: dict[str, float], method: str,
             cache: ProblemCache | None = None) -> tuple[RunTrace, RunMetrics]:
    """Lockstep closed loop: every tick the ego decides, the others decide, all step."""
    cache = cache if cache is not None else ProblemCache(scenario.planner_config.max_iter)
    world = scenario.build(sample, method, cache)
    ids = tuple(a.id for a in world.agents)
    pos = [np.stack([a.position for a in world.agents])]
    vel = [np.stack([a.velocity for a in world.agents])]
    cmds, decisions = [], []
    ego_policy = world.ego.policy
    assert ego_policy is not None
    for _ in range(scenario.steps):
        obs = world.observations()
        decision = ego_policy.step(world.time, obs[0], obs[1:])
        others = world.others_commands()
        world.step(decision.command, others)
        cmds.append(decision.command)
        decisions.append(decision)
        pos.append(np.stack([a.position for a in world.agents]))
        vel.append(np.stack([a.velocity for a in world.agents]))
    trace = RunTrace(ids=ids, dt=world.dt, positions=np.stack(pos), velocities=np.stack(vel),
                     commands=np.stack(cmds), decisions=decisions)
    pc = scenario.planner_config
    metrics = run_metrics(trace, heading=scenario.ego_heading,
                          desired_speed=pc.ego_desired_speed, safe_distance=pc.safe_distance)
    return trace, metrics
