"""Small builders shared by the core tests."""

from __future__ import annotations

import numpy as np

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.game import AgentState, CostParams, Game, Model

CFG = PlannerConfig()


def planar_game(positions, velocities, headings=None, thetas=None, cfg=CFG) -> Game:
    n = len(positions)
    headings = headings or [[0.0, 1.0]] * n
    thetas = thetas or [1.0] * n
    agents = [AgentState(id=f"a{i}", position=positions[i], velocity=velocities[i],
                         heading=headings[i]) for i in range(n)]
    costs = [CostParams.typical(cfg, theta=thetas[i], desired_speed=5.0) for i in range(n)]
    return Game.build(agents, costs, cfg)


def path_game(starts, directions, speeds, thetas=None, desired=None, cfg=CFG) -> Game:
    n = len(starts)
    thetas = thetas or [1.0] * n
    desired = desired or [5.0] * n
    agents = []
    for i in range(n):
        d = np.asarray(directions[i], float)
        d = d / np.linalg.norm(d)
        agents.append(AgentState(id=f"p{i}", position=starts[i], velocity=speeds[i] * d,
                                 heading=d, model=Model.PATH))
    costs = [CostParams.typical(cfg, theta=thetas[i], desired_speed=desired[i]) for i in range(n)]
    return Game.build(agents, costs, cfg)


def oncoming_game(offset=0.5, gap=12.0, theta2=1.0, cfg=CFG) -> Game:
    return planar_game([[0.0, 0.0], [offset, gap]], [[0.0, 5.0], [0.0, -5.0]],
                       headings=[[0.0, 1.0], [0.0, -1.0]], thetas=[1.0, theta2], cfg=cfg)
