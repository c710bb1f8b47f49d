"""Merging with naturalistic traffic (paper section VI-C, Table II), ROS-free.

An :class:`Episode` is one recorded merge: every other vehicle's recorded track, the
human merger's track (the reference) and the lane geometry. :func:`run_episode` replaces
the merger by a PCPG ego started from the merger's recorded state at step 0; every other
vehicle replays exactly as recorded (open loop, as in the NGSIM replay: their policy is
None and their positions are set from the recording each tick).

The merge set-up:

* lane-aligned frame: each tick the game is posed in a straight frame at the ego's
  projection on the centre line of the target lane (NGSIM lane 5), ``(s / kappa, d)``
  with ``kappa = longitudinal_scale``: the planner's circles become ellipses ``kappa``
  times longer along the lane, which fits 4.4 m x 1.8 m cars in 3.7 m lanes. The double
  integrator is linear, so the frame is exact; the command is mapped back to the world.
  Each player's lane reference (:meth:`PCPGPlanner.set_lane`) is its own lateral place;
* the merge decision (:class:`MergeSetup`): the ego's lateral reference is the centre of
  the side lane it is in (auxiliary lane or on-ramp) until the lane-5 gap beside it
  passes a critical-gap rule (1 s ahead and behind, now and after the lane change) or
  the deadline (the end of the recorded window or of the mapped lane 5) is near; then
  it is the lane-5 centre (d = 0) for good, and ``q_lat`` pulls the ego into lane 5;
* desired speed (``desired_speed_mode``): from the traffic ahead in lane 5 and the ramp
  chain, the merger's own initial speed, or the larger of the two, re-read every tick;
* players: the TTC rule of :mod:`pcpg_planner.core.players`, capped at ``max_players``.

Metrics, computed the same way for the PCPG ego and the human merger over the same steps:

* ``merged``: the ego's centre is inside a lane-5 lanelet polygon at some step (SOURCE.md's
  rule for the human merge step);
* ``collision``: the ego's oriented rectangle overlaps another's at some step (separating
  axis test at every 0.1 s sample; closing speeds in these windows are a few m/s, so a
  0.1 s sample moves the gap by well under a car's width);
* ``min_distance``: the paper's metric, the minimum *longitudinal* distance to the other
  vehicles: along the lane direction, the bumper-to-bumper gap between the two
  rectangles' projections, over the vehicles whose lateral projections overlap the ego's
  (those in its way; a car beside in the next lane has no longitudinal gap to keep).
  0 means the rectangles overlap along the lane while sharing lateral space. Over every
  step (``min_distance``) and over the steps after the first commanded one
  (``min_distance_judged``, steps ``JUDGED_FROM_STEP``..K-1): step 0 is the recorded
  state both trajectories start from, which no planner changes, so Table II's
  comparison (:func:`judge_distance`) leaves it out;
* ``min_box_gap``: the minimum Euclidean distance between the two rectangles (any
  direction, any vehicle): reported beside it;
* ``avg_speed``: the mean of the ego's speed over the samples.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from typing import Protocol

import numpy as np

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.errors import ConfigError
from pcpg_planner.core.game import FloatArray
from pcpg_planner.core.lanes import LaneLine, apply_lanes
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.planner import Observation, PCPGPlanner
from pcpg_planner.core.players import Candidate, select_players

from .gaps import GapCheck, gap_rule
from .geometry import (
    Lane,
    local_frame,
    longitudinal_gap,
    point_in_polygon,
    project,
    rect_corners,
    rect_distance,
    rects_overlap,
)
from .scenarios.merge import MergeConfig

__all__ = [
    "JUDGED_FROM_STEP",
    "Decider",
    "Episode",
    "GapCheck",
    "Lane",
    "MergeConfig",
    "MergeMetrics",
    "MergeRun",
    "MergeSetup",
    "PlannerDecider",
    "TickDecision",
    "TickPlan",
    "episode_metrics",
    "finish_run",
    "gap_rule",
    "integrate",
    "judge_distance",
    "real_window",
    "run_episode",
    "run_loop",
]


@dataclasses.dataclass(frozen=True)
class Episode:
    """One recorded merge. Arrays are per step ``k = 0..K-1`` (``dt`` apart); the others'
    entries are NaN at steps where a vehicle was not observed."""

    id: str
    dt: float
    merge_step: int  #: the human merger's first step inside lane 5
    other_ids: tuple[str, ...]
    positions: FloatArray  #: (K, M, 2)
    velocities: FloatArray  #: (K, M, 2)
    yaws: FloatArray  #: (K, M)
    sizes: FloatArray  #: (M, 2) length, width
    human_id: str
    human_positions: FloatArray  #: (K, 2)
    human_velocities: FloatArray  #: (K, 2)
    human_yaws: FloatArray  #: (K,)
    human_size: tuple[float, float]
    lanes: tuple[Lane, ...]
    source: str = ""

    @property
    def steps(self) -> int:
        return int(self.human_positions.shape[0])

    @property
    def target_lanes(self) -> tuple[Lane, ...]:
        return tuple(lane for lane in self.lanes if lane.role == "main5")

    @property
    def target_centre(self) -> FloatArray:
        """Centre line of lane 5, its lanelets joined in driving order."""
        lanes = self.target_lanes
        if not lanes:
            raise ConfigError(f"Episode {self.id} has no lane-5 lanelet.")
        pts = [lanes[0].centre]
        for lane in lanes[1:]:
            pts.append(lane.centre[1:])
        return np.concatenate(pts)

    def in_target(self, point: FloatArray) -> bool:
        return any(point_in_polygon(point, lane.polygon) for lane in self.target_lanes)

    def in_roles(self, point: FloatArray, roles: Sequence[str]) -> bool:
        return any(point_in_polygon(point, lane.polygon) for lane in self.lanes
                   if lane.role in roles)


JUDGED_FROM_STEP = 1
"""The first step Table II's distance is judged at: the ego's first command is given at
step 0 from the recorded state, so steps 1.. are the ones after it."""


@dataclasses.dataclass(frozen=True)
class MergeMetrics:
    """The Table II figures of one trajectory (PCPG or human) over an episode."""

    merged: bool
    merge_step: int | None
    collision: bool
    min_distance: float  #: min longitudinal gap over every step [m] (inf: nobody in the way)
    min_distance_judged: float  #: the same from step JUDGED_FROM_STEP on [m]
    min_distance_step: int | None  #: the step of ``min_distance_judged`` (None: inf)
    min_distance_vehicle: str | None  #: the other vehicle it is to
    min_box_gap: float  #: min Euclidean rectangle distance [m]
    avg_speed: float  #: [m/s]


@dataclasses.dataclass(frozen=True)
class MergeRun:
    """An episode run: the PCPG ego's trace, its metrics and the human's."""

    episode: Episode
    positions: FloatArray  #: (K, 2) ego
    velocities: FloatArray  #: (K, 2)
    players: list[tuple[str, ...]]  #: the players chosen at each decision
    decision_times: FloatArray  #: (K-1,) [s]
    unsafe_ticks: int
    pcpg: MergeMetrics
    human: MergeMetrics
    commit_step: int | None = None  #: step the lateral reference moved to lane 5
    commit_reason: str = ""  #: "gap accepted", "deadline", "already in lane 5", ...

    def as_dict(self) -> dict[str, object]:
        def num(x: float) -> float | None:
            return None if not math.isfinite(x) else round(float(x), 3)
        return {"id": self.episode.id, "merged": self.pcpg.merged,
                "collision": self.pcpg.collision, "min_distance": num(self.pcpg.min_distance),
                "avg_speed": num(self.pcpg.avg_speed),
                "human_min_distance": num(self.human.min_distance),
                "min_distance_judged": num(self.pcpg.min_distance_judged),
                "human_min_distance_judged": num(self.human.min_distance_judged),
                "min_distance_step": self.pcpg.min_distance_step,
                "min_distance_vehicle": self.pcpg.min_distance_vehicle,
                "human_min_distance_step": self.human.min_distance_step,
                "human_min_distance_vehicle": self.human.min_distance_vehicle,
                "human_avg_speed": num(self.human.avg_speed),
                "merge_step": self.pcpg.merge_step, "human_merge_step": self.human.merge_step,
                "min_box_gap": num(self.pcpg.min_box_gap),
                "human_min_box_gap": num(self.human.min_box_gap),
                "human_collision": self.human.collision,
                "commit_step": self.commit_step, "commit_reason": self.commit_reason,
                "unsafe_ticks": self.unsafe_ticks,
                "decision_time_avg_ms": num(1e3 * float(np.mean(self.decision_times)))
                if self.decision_times.size else None,
                "decision_time_max_ms": num(1e3 * float(np.max(self.decision_times)))
                if self.decision_times.size else None}


def _yaw_of(v: FloatArray, fallback: float) -> float:
    return math.atan2(v[1], v[0]) if np.hypot(*v) > 0.1 else fallback


def episode_metrics(episode: Episode, positions: FloatArray, velocities: FloatArray,
                    yaws: FloatArray, size: tuple[float, float]) -> MergeMetrics:
    """Table II figures of an ego trajectory ``(K, 2)`` against the recorded others."""
    centre = episode.target_centre
    merge_step = None
    collision = False
    dmin = math.inf  # every step
    judged = math.inf  # from JUDGED_FROM_STEP on
    judged_at: tuple[int | None, str | None] = (None, None)
    box = math.inf
    for k in range(positions.shape[0]):
        p = positions[k]
        if merge_step is None and episode.in_target(p):
            merge_step = k
        _, tangent, _ = project(p, centre)
        ego_rect = rect_corners(p, float(yaws[k]), *size)
        for j in range(episode.positions.shape[1]):
            q = episode.positions[k, j]
            if not np.all(np.isfinite(q)):
                continue
            if np.hypot(*(q - p)) > 60.0:
                continue
            rect = rect_corners(q, float(episode.yaws[k, j]), *episode.sizes[j])
            if rects_overlap(ego_rect, rect):
                collision = True
                box = 0.0
                gap: float | None = 0.0
            else:
                box = min(box, rect_distance(ego_rect, rect))
                gap = longitudinal_gap(ego_rect, rect, tangent)
            if gap is not None:
                dmin = min(dmin, gap)
                if k >= JUDGED_FROM_STEP and gap < judged:
                    judged, judged_at = gap, (k, episode.other_ids[j])
    speeds = np.hypot(velocities[:, 0], velocities[:, 1])
    return MergeMetrics(merged=merge_step is not None, merge_step=merge_step,
                        collision=collision, min_distance=dmin,
                        min_distance_judged=judged, min_distance_step=judged_at[0],
                        min_distance_vehicle=judged_at[1], min_box_gap=box,
                        avg_speed=float(np.mean(speeds)))


def _traffic_speed(episode: Episode, k: int, p: FloatArray, tangent: FloatArray,
                   own: float, window: float) -> float:
    """Mean speed of the vehicles ahead of the ego within ``window`` in lane 5 or in the
    ramp chain (the lanes it drives in and merges into); its own speed if none."""
    speeds = []
    for j in range(episode.positions.shape[1]):
        q = episode.positions[k, j]
        if not np.all(np.isfinite(q)) or np.hypot(*(q - p)) > window or (q - p) @ tangent < 0:
            continue
        if episode.in_target(q) or episode.in_roles(q, ("aux", "ramp")):
            speeds.append(float(np.hypot(*episode.velocities[k, j])))
    return float(np.mean(speeds)) if speeds else own


def _to_lane(x: FloatArray, vel: FloatArray,
             frame: tuple[FloatArray, FloatArray, FloatArray, float]
             ) -> tuple[FloatArray, FloatArray]:
    """World position and velocity -> the scaled lane frame ``(s / kappa, d)``."""
    near, tangent, normal, kappa = frame
    rel = x - near
    return (np.array([rel @ tangent / kappa, rel @ normal]),
            np.array([vel @ tangent / kappa, vel @ normal]))


@dataclasses.dataclass(frozen=True)
class TickPlan:
    """What the merge set-up gives the planner at one tick (all in the scaled lane frame).

    ``ego`` and ``others`` are the game's observations (others sorted by id, the order in
    which a ROS snapshot lists them), ``lanes`` each agent's lane reference (point,
    direction), ``desired_speed`` the ego's desired speed in lane-frame units."""

    k: int
    frame: tuple[FloatArray, FloatArray, FloatArray, float]
    ego: Observation
    others: tuple[Observation, ...]
    lanes: dict[str, tuple[FloatArray, FloatArray]]
    desired_speed: float
    picks: tuple[str, ...]
    committed: bool
    gap: GapCheck | None

    @property
    def lines(self) -> tuple[LaneLine, ...]:
        """The plan's lane references as a behaviour layer gives them: every agent's
        lane line, the ego's with its desired speed."""
        return tuple(LaneLine(aid, tuple(point), tuple(axis),
                              self.desired_speed if aid == self.ego.id else math.nan)
                     for aid, (point, axis) in self.lanes.items())

    def to_world(self, command: Sequence[float] | FloatArray, accel_max: float) -> FloatArray:
        """A lane-frame command (clipped to the action box) as a world acceleration."""
        _, tangent, normal, kappa = self.frame
        a = np.clip(np.asarray(command, float), -accel_max, accel_max)
        return np.asarray(kappa * a[0] * tangent + a[1] * normal, dtype=np.float64)


class MergeSetup:
    """The merge set-up of one episode, tick by tick, for any planner front end.

    Given the ego's world state at step ``k`` it poses the game (lane-aligned frame,
    players by TTC, lane references, desired speed) and keeps the merge decision: the ego
    holds the centre of the lane it is in (auxiliary lane or on-ramp) until the lane-5 gap
    beside it passes the acceptance rule (:class:`GapCheck`, ``scenario.accept_*``) or the
    deadline is near (``scenario.lane_change_time`` before the end of the recorded window
    or of the mapped lane 5, whichever comes first); from then on (latched) its lateral
    reference is the lane-5 centre. ``scenario.merge_policy: immediate`` skips the rule
    (the reference is lane 5 from the start). The ROS-free study
    (:func:`run_episode`) and the closed loop through the ROS nodes
    (:mod:`pcpg_sim.replay.merge_loop`) both use this object, so they pose the same games.
    """

    def __init__(self, episode: Episode, merge_config: MergeConfig) -> None:
        self.episode, self.mc = episode, merge_config
        self.centre = episode.target_centre
        seg = np.hypot(*np.diff(self.centre, axis=0).T)
        self._arc = np.concatenate([[0.0], np.cumsum(seg)])
        self.v0 = float(np.hypot(*episode.human_velocities[0]))
        self.committed = merge_config.merge_policy == "immediate"
        self.commit_step: int | None = 0 if self.committed else None
        self.commit_reason = "policy immediate" if self.committed else ""
        # the auxiliary lane first: where the on-ramp and the auxiliary-lane polygons
        # overlap (the junction), the ego's lane is the one running beside lane 5
        self._side = sorted((ln for ln in episode.lanes if ln.role in ("aux", "ramp")),
                            key=lambda ln: ln.role != "aux")
        self._wait_d: float | None = None
        self.gaps: list[GapCheck | None] = []

    def _arc_of(self, point: FloatArray) -> tuple[float, float]:
        """(s, d) of a world point along the lane-5 centre [m]."""
        line = self.centre
        a, b = line[:-1], line[1:]
        ab = b - a
        seg2 = np.einsum("nd,nd->n", ab, ab)
        t = np.clip(np.einsum("nd,nd->n", point - a, ab) / seg2, 0.0, 1.0)
        near = a + t[:, None] * ab
        k = int(np.argmin(np.hypot(*(near - point).T)))
        u = ab[k] / math.sqrt(seg2[k])
        r = point - near[k]
        return (float(self._arc[k] + t[k] * math.sqrt(seg2[k])),
                float(u[0] * r[1] - u[1] * r[0]))

    def gap_check(self, k: int, p: FloatArray, v: FloatArray,
                  tangent: FloatArray) -> GapCheck:
        """The lane-5 gap beside the ego at step ``k`` against the acceptance rule.

        A vehicle is in lane 5 when its centre is within ``lateral_threshold`` of the
        lane-5 centre line. The lead gap must be at least ``accept_lead_headway`` times
        the ego's speed and the lag gap ``accept_lag_headway`` times the lag vehicle's
        speed, now and after ``lane_change_time`` if everyone keeps their speed."""
        ep, mc = self.episode, self.mc
        s_e, _ = self._arc_of(p)
        v_e = max(0.0, float(v @ tangent))
        lane = []
        for j in range(ep.positions.shape[1]):
            q = ep.positions[k, j]
            if not np.all(np.isfinite(q)) or np.hypot(*(q - p)) > mc.max_range:
                continue
            s_j, d_j = self._arc_of(q)
            if abs(d_j) > mc.lateral_threshold:
                continue
            lane.append((s_j, max(0.0, float(ep.velocities[k, j] @ tangent)),
                         0.5 * ep.sizes[j, 0]))
        steps_left = (ep.steps - 1 - k) * ep.dt
        road_left = (self._arc[-1] - s_e) / max(v_e, 1.0)
        return gap_rule(s_e, v_e, 0.5 * ep.human_size[0], lane,
                        lead_headway=mc.accept_lead_headway,
                        lag_headway=mc.accept_lag_headway, tau=mc.lane_change_time,
                        time_left=min(steps_left, road_left))

    def _wait_offset(self, p: FloatArray, near: FloatArray, normal: FloatArray) -> float:
        """Lateral offset [m] from the lane-5 centre of the centre of the side lane
        (auxiliary lane or on-ramp) the ego is in; the last one known if in none."""
        for lane in self._side:
            if point_in_polygon(p, lane.polygon):
                c, _, _ = project(p, lane.centre)
                self._wait_d = float((c - near) @ normal)
                break
        if self._wait_d is None:
            self._wait_d = float((p - near) @ normal)
        return self._wait_d

    def tick(self, k: int, p: FloatArray, v: FloatArray) -> TickPlan:
        ep, mc = self.episode, self.mc
        kappa = mc.longitudinal_scale
        near, tangent = local_frame(p, self.centre)
        normal = np.array([-tangent[1], tangent[0]])
        frame = (near, tangent, normal, kappa)
        gap = None
        if not self.committed:
            if ep.in_target(p):
                self.committed, self.commit_reason = True, "already in lane 5"
            else:
                gap = self.gap_check(k, p, v, tangent)
                if gap.acceptable:
                    self.committed, self.commit_reason = True, "gap accepted"
                elif gap.time_left <= mc.lane_change_time:
                    self.committed, self.commit_reason = True, "deadline"
            if self.committed:
                self.commit_step = k
        self.gaps.append(gap)

        # the ego's two paths: where it is, and projected onto the target lane
        v_lane = float(v @ tangent) * tangent
        cands = []
        for j, oid in enumerate(ep.other_ids):
            q = ep.positions[k, j]
            if np.all(np.isfinite(q)):
                cands.append(Candidate(oid, q, ep.velocities[k, j]))
        picks = select_players([(p, v), (near, v_lane)], cands, delta_t=mc.delta_t,
                               max_players=mc.max_players, max_range=mc.max_range,
                               lateral_threshold=mc.lateral_threshold)
        axis = np.array([1.0, 0.0])
        index = {oid: j for j, oid in enumerate(ep.other_ids)}
        others, lanes = [], {}
        for oid in sorted(pk.id for pk in picks):
            j = index[oid]
            q, w = _to_lane(ep.positions[k, j], ep.velocities[k, j], frame)
            lanes[oid] = (q, axis)  # keeps its own lateral place
            others.append(Observation(oid, q, w, heading=axis,
                                      length=float(ep.sizes[j, 0]),
                                      width=float(ep.sizes[j, 1])))
        pe, ve = _to_lane(p, v, frame)
        d_ref = 0.0 if self.committed else self._wait_offset(p, near, normal)
        lanes[mc.ego_id] = (np.array([pe[0], d_ref]), axis)
        desired = self.v0
        if mc.desired_speed_mode != "initial":
            traffic = _traffic_speed(ep, k, p, tangent, self.v0, mc.speed_window)
            desired = traffic if mc.desired_speed_mode == "traffic" else max(traffic, self.v0)
        length, width = ep.human_size
        ego = Observation(mc.ego_id, pe, ve, heading=axis, length=length, width=width)
        return TickPlan(k=k, frame=frame, ego=ego, others=tuple(others), lanes=lanes,
                        desired_speed=desired / kappa, picks=tuple(pk.id for pk in picks),
                        committed=self.committed, gap=gap)


def integrate(p: FloatArray, v: FloatArray, a: FloatArray,
              dt: float) -> tuple[FloatArray, FloatArray]:
    """One step of eq. 33 at the recording's step: position with the old velocity."""
    return p + v * dt, v + a * dt


def finish_run(episode: Episode, setup: MergeSetup, positions: FloatArray,
               velocities: FloatArray, players: list[tuple[str, ...]],
               times: Sequence[float], unsafe: int) -> MergeRun:
    """Judge a trajectory of the ego (and the human's) into a :class:`MergeRun`."""
    yaws = np.empty(len(positions))
    last = float(episode.human_yaws[0])
    for k, vk in enumerate(velocities):
        last = _yaw_of(vk, last)
        yaws[k] = last
    pcpg = episode_metrics(episode, positions, velocities, yaws, episode.human_size)
    human = episode_metrics(episode, episode.human_positions, episode.human_velocities,
                            episode.human_yaws, episode.human_size)
    return MergeRun(episode=episode, positions=positions, velocities=velocities,
                    players=players, decision_times=np.asarray(times), unsafe_ticks=unsafe,
                    pcpg=pcpg, human=human, commit_step=setup.commit_step,
                    commit_reason=setup.commit_reason)


@dataclasses.dataclass(frozen=True)
class TickDecision:
    """A decider's answer to one :class:`TickPlan`."""

    command: FloatArray  #: the ego's acceleration in the plan's scaled lane frame
    safe: bool | None  #: whether a safe strategy existed (None: the decider cannot tell)


class Decider(Protocol):
    """Who decides the ego's command of a merge episode, tick by tick."""

    def decide(self, t: float, plan: TickPlan) -> TickDecision: ...


class PlannerDecider:
    """The ROS-free decider: one :class:`PCPGPlanner` given each plan's lane references
    and desired speed, then stepped on its observations."""

    def __init__(self, planner: PCPGPlanner) -> None:
        self.planner = planner

    def decide(self, t: float, plan: TickPlan) -> TickDecision:
        apply_lanes(self.planner, plan.lines, plan.ego.id)
        decision = self.planner.step(t, plan.ego, list(plan.others))
        return TickDecision(decision.command, bool(decision.diagnostics.safe))


def run_loop(episode: Episode, setup: MergeSetup, decider: Decider, accel_max: float,
             *, steps: int | None = None) -> MergeRun:
    """The episode loop: each step the set-up poses the game from the ego's simulated
    state, ``decider`` answers, and the command (mapped to the world, clipped to
    ``accel_max``) is integrated; the others replay as recorded. ``steps`` caps the
    decisions (default: every step of the recording but the last)."""
    n = episode.steps - 1 if steps is None else min(steps, episode.steps - 1)
    p = episode.human_positions[0].copy()
    v = episode.human_velocities[0].copy()
    pos, vel, chosen, times = [p.copy()], [v.copy()], [], []
    unsafe = 0
    for k in range(n):
        plan = setup.tick(k, p, v)
        t0 = time.perf_counter()
        answer = decider.decide(k * episode.dt, plan)
        times.append(time.perf_counter() - t0)
        unsafe += answer.safe is False
        chosen.append(plan.picks)
        p, v = integrate(p, v, plan.to_world(answer.command, accel_max), episode.dt)
        pos.append(p.copy())
        vel.append(v.copy())
    return finish_run(episode, setup, np.stack(pos), np.stack(vel), chosen, times, unsafe)


def run_episode(episode: Episode, planner_config: PlannerConfig, merge_config: MergeConfig,
                *, method: str = "pcpg", cache: ProblemCache | None = None,
                steps: int | None = None) -> MergeRun:
    """Replace the merger by the PCPG ego; replay the others as recorded; measure both."""
    cfg = planner_config
    cache = cache if cache is not None else ProblemCache(cfg.max_iter)
    decider = PlannerDecider(PCPGPlanner(cfg, method=method, cache=cache))
    return run_loop(episode, MergeSetup(episode, merge_config), decider, cfg.accel_max,
                    steps=steps)


def judge_distance(pcpg: float, human: float, tie: float) -> str:
    """Table II's safety comparison of two minimum distances [m] (the judged ones):
    ``"win"`` when PCPG keeps more than ``tie`` beyond the human, ``"tie"`` within
    ``tie`` either way (counted as not worse), ``"loss"`` otherwise. Infinite minima
    (nobody in the way) compare as equal to each other and larger than any finite one."""
    if pcpg == human or abs(pcpg - human) <= tie:
        return "tie"
    return "win" if pcpg > human else "loss"


def real_window(episode: Episode, merge_config: MergeConfig) -> bool:
    """Whether the human needed at least ``min_window`` to reach lane 5."""
    return episode.merge_step * episode.dt >= merge_config.min_window - 1e-9
