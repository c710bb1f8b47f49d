"""What a decision maker believes of the agents it observes: lanes and costs.

Each agent's lane reference (a point on the line it keeps laterally, and its direction) is
latched the first time it is seen (the paper's agents keep the lateral position they start
with) or set from outside (:meth:`Beliefs.set_lane`, e.g. the ``pcpg/lane_references``
topic); the decision maker's own cost is its true one, the others get the *assumed*
typical cost (``assumed_theta`` and the assumed desired speed), unless the decision maker
is told an agent's true cost (``known_costs``: the studies' ``pg-known``, J-hat = J, the
premise under which the paper's PG does well). The predictor and the
corrector read the same beliefs (:class:`~.planner.PCPGPlanner` gives both stages one
object); a stage built alone keeps its own.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np

from .config import PlannerConfig
from .decision import Observation
from .game import AgentState, CostParams, FloatArray, Model

__all__ = ["Beliefs", "Lane", "first_lane"]

Lane = tuple[FloatArray, FloatArray]  #: (point on the lane centre, unit direction)


def first_lane(obs: Observation) -> Lane:
    """The lane latched from an agent's first observation: through its position, along
    its heading where known, else its velocity (above 0.1 m/s), else north."""
    if obs.heading is not None and np.linalg.norm(obs.heading) > 1e-9:
        h = np.asarray(obs.heading, float)
    elif np.linalg.norm(obs.velocity) > 0.1:
        h = np.asarray(obs.velocity, float)
    else:
        h = np.array([0.0, 1.0])
    return np.asarray(obs.position, float).copy(), h / np.linalg.norm(h)


class Beliefs:
    """Lane references (bounded: the ``lane_memory`` most recently used ids) and costs.

    ``self_cost`` is the decision maker's own (true) cost, by default the typical cost
    with ``theta_ego`` and ``ego_desired_speed``; ``model`` is every agent's model;
    ``known_costs`` (agent id -> cost) are the others' costs it is told."""

    def __init__(self, config: PlannerConfig, *, model: Model = Model.PLANAR,
                 self_cost: CostParams | None = None, lane_memory: int = 1024,
                 known_costs: Mapping[str, CostParams] | None = None) -> None:
        self.config = config
        self.model = model
        self.self_cost = self_cost or CostParams.typical(
            config, theta=config.theta_ego, desired_speed=config.ego_desired_speed)
        self.known_costs = dict(known_costs or {})
        self.lane_memory = lane_memory
        #: agent id -> lane, least recently used first
        self.lanes: dict[str, Lane] = {}

    def reset(self) -> None:
        """Forget every latched or given lane (the own cost is kept)."""
        self.lanes.clear()

    def set_lane(self, agent_id: str, point: Sequence[float], heading: Sequence[float]) -> None:
        """Fix an agent's lane reference (a point on its lane centre and its direction)."""
        h = np.asarray(heading, float)
        self._keep_lane(agent_id, (np.asarray(point, float), h / np.linalg.norm(h)))

    def set_desired_speed(self, speed: float) -> None:
        """Set the decision maker's own desired speed [m/s] (other weights unchanged)."""
        self.self_cost = dataclasses.replace(self.self_cost, desired_speed=float(speed))

    def _keep_lane(self, agent_id: str, lane: Lane) -> None:
        """Store ``agent_id``'s lane as the most recently used one; past ``lane_memory``
        ids, forget the least recently used (a deployment meets new ids without end, and
        each id's lane is otherwise kept for the process's life)."""
        self.lanes.pop(agent_id, None)
        self.lanes[agent_id] = lane
        while len(self.lanes) > self.lane_memory:
            del self.lanes[next(iter(self.lanes))]

    def state(self, obs: Observation) -> AgentState:
        """The game state of an observation: its lane latched (or refreshed as used), and
        for a path model its velocity projected on the path."""
        lane = self.lanes.get(obs.id)
        if lane is not None and next(reversed(self.lanes)) != obs.id:
            self._keep_lane(obs.id, lane)  # most recently used
        if lane is None:
            lane = first_lane(obs)
            self._keep_lane(obs.id, lane)
        vel = np.asarray(obs.velocity, float)
        if self.model is Model.PATH:  # a path agent's velocity is along its path
            vel = float(vel @ lane[1]) * lane[1]
        return AgentState(id=obs.id, position=obs.position, velocity=vel, heading=lane[1],
                          lane_point=lane[0], model=self.model, length=obs.length,
                          width=obs.width)

    def typical_cost(self, state: AgentState) -> CostParams:
        """The cost assumed for another agent (its true one if told)."""
        known = self.known_costs.get(state.id)
        if known is not None:
            return known
        cfg = self.config
        speed = (cfg.assumed_desired_speed if cfg.assumed_speed_mode == "fixed"
                 else max(0.0, state.speed_along))
        return CostParams.typical(cfg, theta=cfg.assumed_theta, desired_speed=speed)

    def game_inputs(self, ego: Observation, others: Sequence[Observation]
                    ) -> tuple[list[AgentState], list[CostParams]]:
        """The states and costs of one tick, the decision maker first."""
        states = [self.state(ego)] + [self.state(o) for o in others]
        return states, [self.self_cost] + [self.typical_cost(s) for s in states[1:]]
