"""A ROS-free multi-agent world: the double integrator of eq. 33 for every agent, each
driven by its own policy, stepped in lockstep. Used by the batch studies and by the sim
node alike, so a ROS run and a ROS-free run of one scenario and seed are the same run."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from pcpg_planner.core.game import FloatArray, Model
from pcpg_planner.core.metrics import (
    heading_deviation_deg,
    pairwise_min_distance,
    paper_average,
    speed_deviation,
)
from pcpg_planner.core.planner import Decision, Observation, PCPGPlanner

__all__ = ["RunMetrics", "RunTrace", "SimAgent", "World", "run_metrics"]


@dataclasses.dataclass
class SimAgent:
    """One simulated agent: its true state and its own decision maker (if any)."""

    id: str
    position: FloatArray
    velocity: FloatArray
    heading: FloatArray
    model: Model = Model.PLANAR
    policy: PCPGPlanner | None = None  #: None: constant velocity (or externally driven)
    length: float = 4.4
    width: float = 1.8

    def observation(self) -> Observation:
        return Observation(id=self.id, position=self.position.copy(),
                           velocity=self.velocity.copy(), heading=self.heading.copy(),
                           length=self.length, width=self.width)


class World:
    """Agents in lockstep. Agent 0 is the ego, commanded from outside each tick."""

    def __init__(self, agents: list[SimAgent], dt: float, accel_max: float) -> None:
        self.agents = agents
        self.dt = dt
        self.accel_max = accel_max
        self.tick = 0

    @property
    def time(self) -> float:
        return self.tick * self.dt

    @property
    def ego(self) -> SimAgent:
        return self.agents[0]

    def observations(self) -> list[Observation]:
        return [a.observation() for a in self.agents]

    def others_commands(self) -> dict[str, FloatArray]:
        """Each non-ego agent's own decision at the current state."""
        obs = self.observations()
        cmds = {}
        for i, agent in enumerate(self.agents[1:], start=1):
            if agent.policy is None:
                cmds[agent.id] = np.zeros(2)
                continue
            view = [o for j, o in enumerate(obs) if j != i]
            dec = agent.policy.step(self.time, obs[i], view)
            cmds[agent.id] = dec.command
        return cmds

    def step(self, ego_command: FloatArray, others: dict[str, FloatArray]) -> None:
        """Apply one action per agent for one dt (eq. 33).

        A path agent is a car on its lane: only the along-path component acts, and braking
        stops it rather than backing it up (its speed along the path never goes below 0:
        the deceleration is cut at ``v / dt``)."""
        for agent in self.agents:
            acc = np.asarray(ego_command if agent is self.ego else others[agent.id], float)
            if agent.model is Model.PATH:
                along = float(np.clip(float(acc @ agent.heading), -self.accel_max,
                                      self.accel_max))
                speed = float(agent.velocity @ agent.heading)
                acc = max(along, -speed / self.dt) * agent.heading
            else:
                acc = np.clip(acc, -self.accel_max, self.accel_max)
            agent.position = agent.position + agent.velocity * self.dt
            agent.velocity = agent.velocity + acc * self.dt
        self.tick += 1


@dataclasses.dataclass
class RunTrace:
    """Everything recorded of one run."""

    ids: tuple[str, ...]
    dt: float
    positions: FloatArray  #: (n+1, N, 2)
    velocities: FloatArray  #: (n+1, N, 2)
    commands: FloatArray  #: (n, 2) ego commands
    decisions: list[Decision]


@dataclasses.dataclass(frozen=True)
class RunMetrics:
    """The per-run figures of Table I."""

    collision: bool
    collision_time: float  #: start of the first step whose motion overlaps [s] (nan: none)
    min_distance: float  #: exact minimum centre distance ego-any other over the run [m]
    speed_dev_avg: float
    speed_dev_max: float
    heading_dev_avg_deg: float
    heading_dev_max_deg: float
    decision_time_avg_s: float
    decision_time_max_s: float
    unsafe_ticks: int  #: ticks where the corrector found no safe strategy
    bound_violations: int  #: ticks where the Theorem 2 bound broke
    bound_ticks: int
    empirical_c: float  #: largest |e| / ((tau - t + 1) dt) seen [m/s^3]


def run_metrics(trace: RunTrace, *, heading: FloatArray, desired_speed: float,
                safe_distance: float, skip: Callable[[int], bool] | None = None) -> RunMetrics:
    """Metrics of the ego (agent 0) over a trace."""
    ego = trace.positions[:, 0]
    dmin = math.inf
    first = math.nan
    for j in range(1, trace.positions.shape[1]):
        d = pairwise_min_distance(ego, trace.positions[:, j])
        if d.size:
            dmin = min(dmin, float(d.min()))
            hit = np.flatnonzero(d < safe_distance)
            if hit.size and (math.isnan(first) or hit[0] * trace.dt < first):
                first = float(hit[0] * trace.dt)
    sv = speed_deviation(trace.velocities[:, 0], heading, desired_speed)
    hd = heading_deviation_deg(trace.velocities[:, 0], heading)
    times = [d.diagnostics.total_time for d in trace.decisions] or [0.0]
    last = trace.decisions[-1].diagnostics if trace.decisions else None
    return RunMetrics(
        collision=not math.isnan(first), collision_time=first, min_distance=dmin,
        speed_dev_avg=paper_average(sv), speed_dev_max=float(sv.max()),
        heading_dev_avg_deg=paper_average(hd), heading_dev_max_deg=float(hd.max()),
        decision_time_avg_s=float(np.mean(times)), decision_time_max_s=float(np.max(times)),
        unsafe_ticks=sum(1 for d in trace.decisions if not d.diagnostics.safe),
        bound_violations=last.bound_violations if last else 0,
        bound_ticks=last.bound_ticks if last else 0,
        empirical_c=last.empirical_c if last else 0.0)
