"""A ROS-free multi-agent world: the double integrator of eq. 33 for every agent, each
driven by its own policy, stepped in lockstep. Used by the batch studies and by the sim
node alike, so a ROS run and a ROS-free run of one scenario and seed are the same run."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from pcpg_planner.core.footprint import body_axis
from pcpg_planner.core.game import FloatArray, Model
from pcpg_planner.core.lanes import LanePath
from pcpg_planner.core.metrics import (
    heading_deviation_deg,
    pairwise_min_distance,
    paper_average,
    speed_deviation,
)
from pcpg_planner.core.planner import Decision, Observation, PCPGPlanner

from .geometry import car_corners, swept_gap

__all__ = ["RunMetrics", "RunTrace", "SimAgent", "World", "footprint_gaps", "run_metrics",
           "stacked"]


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
    #: a planar car that brakes to a standstill and does not back up (:meth:`World.step`)
    standstill: bool = False
    #: the car's lane centreline, if curved (its direction where the car is; None:
    #: ``heading`` everywhere)
    lane: LanePath | None = None

    def direction(self) -> FloatArray:
        """The car's lane direction where it is (``heading`` without a ``lane``)."""
        if self.lane is None:
            return self.heading
        s, _ = self.lane.project(self.position)
        out: FloatArray = self.lane.sample([s])[1][0]
        return out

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

    def orientations(self) -> FloatArray | None:
        """Each car's lane direction where it is ``(N, 2)``, its body axis at rest
        (:attr:`RunTrace.orientations`' sample), where a car has a curved ``lane``; None
        when none has (``headings`` everywhere). The runner and the sim node both record
        it, so a ROS run is judged as the ROS-free one."""
        if all(a.lane is None for a in self.agents):
            return None
        return np.stack([a.direction() for a in self.agents])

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
        the deceleration is cut at ``v / dt``). A planar agent with ``standstill`` does
        the same along its lane direction ``u`` where it is (:meth:`SimAgent.direction`):
        the new velocity's component along ``u`` is floored at 0, its lateral component
        kept (core/standstill.py in pcpg_planner: along the lane, not the velocity, which
        a crawling point mass turns any way in one step)."""
        for agent in self.agents:
            acc = np.asarray(ego_command if agent is self.ego else others[agent.id], float)
            if agent.model is Model.PATH:
                along = float(np.clip(float(acc @ agent.heading), -self.accel_max,
                                      self.accel_max))
                speed = float(agent.velocity @ agent.heading)
                acc = max(along, -speed / self.dt) * agent.heading
            else:
                acc = np.clip(acc, -self.accel_max, self.accel_max)
            velocity = agent.velocity + acc * self.dt
            if agent.model is Model.PLANAR and agent.standstill:
                u = agent.direction()
                velocity = velocity - min(float(velocity @ u), 0.0) * u
            agent.position = agent.position + agent.velocity * self.dt
            agent.velocity = velocity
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
    sizes: FloatArray | None = None  #: (N, 2) each car's length and width [m]
    headings: FloatArray | None = None  #: (N, 2) each car's lane direction
    #: (n+1, N, 2) each car's lane direction where it is at each sample, a car's body
    #: axis at rest (recorded where a car has a curved ``lane``; None: ``headings``)
    orientations: FloatArray | None = None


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
    #: exact least gap between the ego's rectangle and any other's over the run's motion
    #: (0: they touched or overlapped) [m]; nan without the cars' sizes
    min_gap: float = math.nan
    #: the rectangles touched or overlapped at some point of the motion
    footprint_collision: bool = False


def stacked(samples: list[FloatArray | None]) -> FloatArray | None:
    """:attr:`RunTrace.orientations` from each sample's :meth:`World.orientations`
    (None when the world has no curved lane)."""
    if not samples or any(o is None for o in samples):
        return None
    return np.stack([o for o in samples if o is not None])


def footprint_gaps(trace: RunTrace, j: int, steps: NDArray[np.intp] | None = None,
                   ) -> FloatArray:
    """Least gap ``(n,)`` between the ego's rectangle and agent ``j``'s over each step's
    motion [m] (``steps``: only those steps, the others nan).

    Over a step every car moves on a straight line (eq. 33, ``X(t+1) = X(t) + v(t) dt``)
    with its body axis at the step's start (core/footprint.py's rule: its velocity's
    direction above 0.5 m/s, else its lane's, ``orientations`` where recorded), so the
    ego's rectangle sweeps a convex polygon relative to ``j``'s and the gap is that
    polygon's distance to ``j``'s rectangle (:func:`~.geometry.swept_gap`), exact."""
    sizes = trace.sizes if trace.sizes is not None else np.tile([4.4, 1.8],
                                                               (trace.positions.shape[1], 1))
    lanes = trace.headings if trace.headings is not None else np.tile(
        [0.0, 1.0], (trace.positions.shape[1], 1))
    n = trace.positions.shape[0] - 1
    out = np.full(n, np.nan)
    todo = range(n) if steps is None else (int(k) for k in steps)
    for k in todo:
        p0, v0 = trace.positions[k], trace.velocities[k]
        rel = (trace.positions[k + 1, 0] - p0[0]) - (trace.positions[k + 1, j] - p0[j])
        rest = lanes if trace.orientations is None else trace.orientations[k]
        a = car_corners(p0[0], body_axis(v0[0], rest[0]), *sizes[0])
        b = car_corners(p0[j], body_axis(v0[j], rest[j]), *sizes[j])
        out[k] = swept_gap(a, rel, b)
    return out


def _footprint_metrics(trace: RunTrace) -> tuple[float, float]:
    """``(min_gap, first overlap time)`` of the ego against every other (nan: none).

    The centre distance bounds the gap from below (the gap is at least the centre
    distance minus both half-diagonals), so only the steps whose bound is under the best
    gap found so far are measured exactly."""
    sizes = trace.sizes if trace.sizes is not None else np.tile([4.4, 1.8],
                                                               (trace.positions.shape[1], 1))
    half_diag = 0.5 * np.hypot(sizes[:, 0], sizes[:, 1])
    ego = trace.positions[:, 0]
    best, first = math.inf, math.nan
    for j in range(1, trace.positions.shape[1]):
        lb = pairwise_min_distance(ego, trace.positions[:, j]) - half_diag[0] - half_diag[j]
        if not lb.size:
            continue
        touching = np.flatnonzero(lb <= 0.0)  # only these steps can overlap
        if touching.size:
            gaps = footprint_gaps(trace, j, touching)[touching]
            hit = touching[gaps <= 0.0]
            if hit.size and (math.isnan(first) or hit[0] * trace.dt < first):
                first = float(hit[0] * trace.dt)
            best = min(best, float(gaps.min()))
        for k in np.argsort(lb, kind="stable"):
            if lb[k] >= best:
                break
            best = min(best, float(footprint_gaps(trace, j, np.array([k]))[k]))
    return best, first


def run_metrics(trace: RunTrace, *, heading: FloatArray, desired_speed: float,
                safe_distance: float, skip: Callable[[int], bool] | None = None,
                footprint: bool = False) -> RunMetrics:
    """Metrics of the ego (agent 0) over a trace.

    ``collision`` is the point model's, the centre distance below ``safe_distance``
    along the motion (Table I), unless ``footprint``: then it is the overlap of the cars'
    rectangles (``footprint_collision``), and ``collision_time`` the first overlap's.
    ``min_distance`` is always the centre distance, ``min_gap`` the rectangles' gap."""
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
    gap, overlap = (_footprint_metrics(trace) if trace.sizes is not None
                    else (math.nan, math.nan))
    if footprint:
        first = overlap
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
        empirical_c=last.empirical_c if last else 0.0,
        min_gap=gap, footprint_collision=not math.isnan(overlap))
