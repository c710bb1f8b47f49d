"""The benchmark's scenes: seeded, one generator per size and model.

* ``planar`` (oncoming/merge models): the ego drives +y at 5 m/s from the origin; the
  others are oncoming vehicles in the ego's lane or the next (lateral offset
  U[-2, 2] m or +-3.5 m, 25-70 m ahead, 3-7 m/s) and same-direction vehicles in the
  adjacent lanes (+-3.5 m, 10-40 m ahead or behind, 4-6 m/s);
* ``path`` (intersection model): the ego comes from the south (+y); the others come from
  all four approaches, 12-45 m from the centre, 4-12 m/s, offset 1.75 m to their right.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from pcpg_planner.core.game import FloatArray, Model
from pcpg_planner.core.planner import Observation

__all__ = ["Agent", "advance", "scene"]


@dataclasses.dataclass
class Agent:
    id: str
    position: FloatArray
    velocity: FloatArray
    heading: FloatArray
    accel: FloatArray

    def observation(self) -> Observation:
        return Observation(self.id, self.position.copy(), self.velocity.copy(),
                           heading=self.heading.copy())


def scene(rng: np.random.Generator, n: int, model: Model) -> list[Agent]:
    """One seeded scene of ``n`` agents (the ego first); see the module notes."""
    agents = [Agent("ego", np.zeros(2), np.array([0.0, 5.0]), np.array([0.0, 1.0]),
                     np.zeros(2))]
    for j in range(1, n):
        if model is Model.PLANAR:
            if j % 2 == 1 or n == 2:  # oncoming
                lane = rng.uniform(-2.0, 2.0) if rng.random() < 0.7 else rng.choice([-3.5, 3.5])
                pos = np.array([lane, rng.uniform(25.0, 70.0)])
                vel = np.array([0.0, -rng.uniform(3.0, 7.0)])
                head = np.array([0.0, -1.0])
            else:  # same direction, adjacent lane (merge-like)
                pos = np.array([rng.choice([-3.5, 3.5]), rng.uniform(-40.0, 40.0)])
                if abs(pos[1]) < 10.0:
                    pos[1] = 10.0 * np.sign(pos[1] or 1.0)
                vel = np.array([0.0, rng.uniform(4.0, 6.0)])
                head = np.array([0.0, 1.0])
        else:
            dirs = (np.array([0.0, -1.0]), np.array([1.0, 0.0]), np.array([-1.0, 0.0]),
                    np.array([0.0, 1.0]))
            head = dirs[(j - 1) % 4]
            right = np.array([head[1], -head[0]])
            pos = -head * rng.uniform(12.0, 45.0) + 1.75 * right
            pos = pos + head * 8.0 * ((j - 1) // 4)  # queue behind on the same approach
            vel = head * rng.uniform(4.0, 12.0)
        agents.append(Agent(f"v{j}", pos, vel, head, np.zeros(2)))
    if model is Model.PATH:
        agents[0].position = np.array([1.75, -rng.uniform(15.0, 35.0)])
    return agents


def advance(agents: list[Agent], ego_cmd: FloatArray, rng: np.random.Generator,
             model: Model, dt: float, amax: float) -> None:
    for i, a in enumerate(agents):
        if i == 0:
            acc = np.asarray(ego_cmd, float)
        else:  # a jerk-limited random walk of the acceleration
            a.accel = np.clip(a.accel + rng.normal(0.0, 0.5, 2) * dt, -1.0, 1.0)
            acc = a.accel
        if model is Model.PATH:
            acc = float(np.clip(acc @ a.heading, -amax, amax)) * a.heading
        acc = np.clip(acc, -amax, amax)
        a.position = a.position + a.velocity * dt
        a.velocity = a.velocity + acc * dt
        if model is Model.PATH and a.velocity @ a.heading < 0.0:
            a.velocity = np.zeros(2)  # path agents do not reverse
