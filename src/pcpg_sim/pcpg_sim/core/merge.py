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
  0 means the rectangles overlap along the lane while sharing lateral space;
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
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.params import param
from pcpg_planner.core.planner import Observation, PCPGPlanner
from pcpg_planner.core.players import Candidate, select_players

__all__ = [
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
    "apply_plan",
    "episode_metrics",
    "finish_run",
    "integrate",
    "local_frame",
    "longitudinal_gap",
    "point_in_polygon",
    "project",
    "real_window",
    "rect_corners",
    "rect_distance",
    "rects_overlap",
    "run_episode",
    "run_loop",
]


# -- geometry ----------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Lane:
    """One lanelet: its left and right bounds ``(n, 2)`` in driving order."""

    id: str
    role: str  #: "main1".."main5", "aux", "ramp", "exit"
    left: FloatArray
    right: FloatArray

    @property
    def centre(self) -> FloatArray:
        return 0.5 * (np.asarray(self.left, float) + np.asarray(self.right, float))

    @property
    def polygon(self) -> FloatArray:
        return np.concatenate([np.asarray(self.left, float),
                               np.asarray(self.right, float)[::-1]])


def point_in_polygon(point: FloatArray, polygon: FloatArray) -> bool:
    """Ray casting: whether ``point`` lies inside ``polygon`` ``(n, 2)``."""
    x, y = float(point[0]), float(point[1])
    px, py = polygon[:, 0], polygon[:, 1]
    qx, qy = np.roll(px, -1), np.roll(py, -1)
    crosses = (py > y) != (qy > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xs = px + (y - py) * (qx - px) / (qy - py)
    return bool(np.count_nonzero(crosses & (x < xs)) % 2)


def project(point: FloatArray, polyline: FloatArray) -> tuple[FloatArray, FloatArray, float]:
    """Nearest point of a polyline, its unit tangent, and the signed lateral offset
    (positive to the left of the driving direction) [m]."""
    p = np.asarray(point, float)
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    t = np.clip(np.einsum("nd,nd->n", p - a, ab) / np.einsum("nd,nd->n", ab, ab), 0.0, 1.0)
    near = a + t[:, None] * ab
    k = int(np.argmin(np.hypot(*(near - p).T)))
    tangent = ab[k] / np.hypot(*ab[k])
    d = p - near[k]
    return near[k], tangent, float(tangent[0] * d[1] - tangent[1] * d[0])


def local_frame(point: FloatArray, polyline: FloatArray,
                half: float = 15.0) -> tuple[FloatArray, FloatArray]:
    """A straight lane frame at ``point``: the nearest point of ``polyline`` and the unit
    direction of the chord between the polyline points ``half`` metres before and after it
    along the line (smooths the digitisation noise of the lanelet bounds)."""
    near, _, _ = project(point, polyline)
    seg = np.hypot(*np.diff(polyline, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    t = np.clip(np.einsum("nd,nd->n", near - a, ab) / np.maximum(seg**2, 1e-12), 0, 1)
    k = int(np.argmin(np.hypot(*(a + t[:, None] * ab - near).T)))
    s0 = arc[k] + t[k] * seg[k]
    lo = np.array([np.interp(s0 - half, arc, polyline[:, i]) for i in range(2)])
    hi = np.array([np.interp(s0 + half, arc, polyline[:, i]) for i in range(2)])
    chord = hi - lo
    return near, chord / np.hypot(*chord)


def rect_corners(centre: FloatArray, yaw: float, length: float, width: float) -> FloatArray:
    """The 4 corners ``(4, 2)`` of an oriented rectangle."""
    c, s = math.cos(yaw), math.sin(yaw)
    u, n = np.array([c, s]), np.array([-s, c])
    hl, hw = 0.5 * length, 0.5 * width
    return np.asarray(centre, float) + np.array([hl * u + hw * n, -hl * u + hw * n,
                                                 -hl * u - hw * n, hl * u - hw * n])


def rects_overlap(a: FloatArray, b: FloatArray) -> bool:
    """Separating axis test for two convex quadrilaterals ``(4, 2)`` (touching counts)."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        for e in edges:
            axis = np.array([-e[1], e[0]])
            pa, pb = a @ axis, b @ axis
            if pa.max() < pb.min() or pb.max() < pa.min():
                return False
    return True


def _point_segment(p: FloatArray, a: FloatArray, b: FloatArray) -> float:
    ab = b - a
    t = float(np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0))
    return float(np.hypot(*(p - a - t * ab)))


def rect_distance(a: FloatArray, b: FloatArray) -> float:
    """Minimum Euclidean distance between two rectangles (0 when they overlap) [m]."""
    if rects_overlap(a, b):
        return 0.0
    best = math.inf
    for p_set, q_set in ((a, b), (b, a)):
        for p in p_set:
            for i in range(4):
                best = min(best, _point_segment(p, q_set[i], q_set[(i + 1) % 4]))
    return best


def longitudinal_gap(a: FloatArray, b: FloatArray, tangent: FloatArray) -> float | None:
    """Bumper-to-bumper gap along ``tangent`` between rectangles whose projections on the
    lane normal overlap (None when they do not: not in each other's way) [m]."""
    n = np.array([-tangent[1], tangent[0]])
    la, lb = a @ n, b @ n
    if la.max() < lb.min() or lb.max() < la.min():
        return None
    sa, sb = a @ tangent, b @ tangent
    return float(max(0.0, sb.min() - sa.max(), sa.min() - sb.max()))


# -- episodes ----------------------------------------------------------------------------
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


@dataclasses.dataclass(frozen=True)
class MergeConfig:
    """How the merge episodes are run and judged (section ``scenario`` of merge.yaml)."""

    delta_t: float = param(
        3.0, unit="s", lo=0.0, hi=60.0,
        doc="dT of the TTC rule |T_j1 - T_1j| <= dT: 3 s is about twice the 1.5 s time "
            "headway of dense freeway traffic, so the leader and follower of the gap the "
            "ego aims for are players and vehicles well ahead or behind are not.")
    max_players: int = param(
        4, lo=0, hi=10,
        doc="Cap on the surrounding players: the paper's merge study used 3, highway "
            "games up to 6; 4 covers the lane-5 leader and follower plus the lane-6 "
            "leader and one more.")
    max_range: float = param(
        80.0, unit="m", lo=1.0, hi=1000.0,
        doc="Field of view for player selection: 80 m is over 5 s at the 15 m/s speeds "
            "of these windows.")
    lateral_threshold: float = param(
        2.5, unit="m", lo=0.1, hi=10.0,
        doc="Lateral offset under which parallel paths share a lane: 2/3 of the 3.7 m "
            "lane width, so a car in the next lane is not 'in the lane' but one half-way "
            "through a lane change is.")
    speed_window: float = param(
        50.0, unit="m", lo=1.0, hi=1000.0,
        doc="The vehicles ahead of the ego within this distance, in lane 5 and in the "
            "ramp/auxiliary lane, set its desired speed (the traffic it follows and merges "
            "into): 50 m is about 3 s ahead at 15 m/s.")
    longitudinal_scale: float = param(
        2.5, lo=1.0, hi=10.0,
        doc="kappa of the lane-aligned planning frame (s / kappa, d): the planner's circles "
            "of radius r become ellipses kappa*r long and r wide on the road, so d_safe = "
            "3 m keeps 7.5 m between centres along the lane (a 4.4 m car plus 3 m) but only "
            "3 m across (lane centres are 3.7 m apart). The double integrator is linear, so "
            "the scaled frame is exact; the action box accel_max then bounds lateral "
            "acceleration by accel_max and longitudinal by kappa * accel_max.")
    desired_speed_mode: str = param(
        "max", choices=("traffic", "initial", "max"),
        doc="The ego's desired speed: 'traffic' = mean speed of the vehicles ahead (see "
            "speed_window), re-read each tick; 'initial' = the merger's own recorded speed "
            "at step 0 (the speed it chose to drive); 'max' = the larger of the two: a "
            "driver keeps its own pace unless the traffic it joins is faster (with "
            "'traffic' alone the ego fell 14-16% below the humans who drove faster than "
            "lane 5, e.g. 19_1 v452).")
    critical_gap: float = param(
        15.0, unit="m", lo=0.0, hi=1000.0,
        doc="A human merge is safety-critical when its minimum longitudinal distance is "
            "below this: 15 m is a 1 s headway at 15 m/s (the paper used 40 m on I-80).")
    min_window: float = param(
        1.5, unit="s", lo=0.0, hi=60.0,
        doc="An episode has a real merge window when the human needed at least this long "
            "from the episode start to enter lane 5: a lane change takes 1.5-4 s, so a "
            "merger already crossing at the start leaves nothing to plan.")
    merge_policy: str = param(
        "gap", choices=("gap", "immediate"),
        doc="When the ego's lateral reference moves to lane 5: 'gap' = it keeps the centre "
            "of its own lane (auxiliary lane or on-ramp) until the lane-5 gap beside it "
            "passes the acceptance rule (accept_lead_headway, accept_lag_headway) or the "
            "deadline is near (lane_change_time), as a driver on a US-101 auxiliary lane "
            "may wait; 'immediate' = lane 5 from the first tick (the earlier set-up, kept "
            "for comparison: it merged early into the nearest gap and kept less room "
            "than the humans).")
    accept_lead_headway: float = param(
        1.0, unit="s", lo=0.0, hi=10.0,
        doc="Gap acceptance, ahead: the bumper-to-bumper gap to the lane-5 vehicle ahead "
            "must be at least this time at the ego's speed. 1 s is the safety-critical "
            "line of critical_gap (15 m at 15 m/s) and the lower end of the 1-2 s time "
            "headways of dense freeway traffic, so an accepted merge starts outside the "
            "critical range.")
    accept_lag_headway: float = param(
        1.0, unit="s", lo=0.0, hi=10.0,
        doc="Gap acceptance, behind: the gap to the lane-5 vehicle behind must be at "
            "least this time at that vehicle's speed (its time headway once the ego is "
            "in), 1 s for the same reason as accept_lead_headway.")
    lane_change_time: float = param(
        3.0, unit="s", lo=0.1, hi=20.0,
        doc="Duration of the lane change, used twice: the acceptance rule must still hold "
            "after it if everyone keeps their speed, and the ego commits to lane 5 (forced "
            "merge) once less than this is left before the deadline (the end of the "
            "recorded window or of the mapped lane 5). 3 s: to bring the centre from the "
            "auxiliary-lane centre (3.7 m off) over the lane line takes ~2.7 s at the 1.4 "
            "m/s^2 lateral bound (bang-bang, 2 sqrt(2.5 m / 1.4 m/s^2)); observed freeway "
            "lane changes last 3-6 s.")
    follow_headway: float = param(
        0.0, unit="s", lo=0.0, hi=10.0,
        doc="Car following (constant time-headway policy), 0 = off: the ego's desired "
            "speed is capped by v_lead + (gap - follow_headway v) / follow_relax, for the "
            "nearest vehicle ahead on its path (its own lane or its lateral reference's). "
            "Off: measured on the 14 episodes with 1.5 s (the IDM's highway time headway, "
            "Treiber, Hennecke and Helbing 2000) the ego fell 10-16% below the human's "
            "average speed in 6 episodes and missed the merge in 18_1 v352; with 1.0 s it "
            "fell >10% below in 2 and kept more room than the human in no more "
            "safety-critical episodes than without it. The game's comfort distance "
            "already keeps the car ahead at a distance.")
    follow_relax: float = param(
        2.0, unit="s", lo=0.1, hi=60.0,
        doc="Time over which the headway error of follow_headway is closed (gain 0.5/s): "
            "of the order of the 1-2 s of a driver's reaction and of the game's 1.5 s "
            "horizon, so the cap acts within the window without braking hard.")
    match_leader: bool = param(
        False,
        doc="Speed matching: the ego does not desire to go faster than the nearest "
            "vehicle ahead on its path (its own lane or its lateral reference's, as for "
            "follow_headway) within speed_window; no headway is imposed, only closing on "
            "the car ahead is not wanted. Off: measured on the 14 episodes (pcpg study "
            "merge --set scenario.match_leader=true) it kept more room than the human in "
            "19_1 v452 (10.16 vs 8.03 m) but less in 12_1 v296 (6.10 vs 8.37 m: slower on "
            "the ramp, the ego met a tighter lane-5 gap), 8 of 13 safety-critical "
            "episodes as without it, and 27_1 v340 fell 10.7% below its human's average "
            "speed.")
    line_up: bool = param(
        False,
        doc="While it waits, adapt the ego's desired speed to line it up with the nearest "
            "acceptable lane-5 gap (align_time, align_speed_offset). Off: measured on the "
            "14 episodes (docs/results.md, merge section) it kept more room than the human "
            "in one more safety-critical episode but failed to merge in 26_1 v42 and fell "
            "10.2% below the human's average speed in 27_1 v340 (offset 3 m/s; 1.5 m/s was "
            "worse), so the waiting ego keeps the desired speed of desired_speed_mode.")
    align_time: float = param(
        2.0, unit="s", lo=0.1, hi=20.0,
        doc="While it waits, the ego lines up with the nearest lane-5 gap that is wide "
            "enough for the acceptance rule: its desired speed is the gap's speed plus "
            "(distance to the nearest acceptable spot in the gap) / align_time. 2 s, "
            "under the 3 s lane change, so the spacing is made before the ego moves over.")
    align_speed_offset: float = param(
        3.0, unit="m/s", lo=0.0, hi=20.0,
        doc="The most the ego's desired speed differs from its target gap's speed while "
            "lining up: 3 m/s, about 20% of the 15 m/s of these windows; a larger speed "
            "difference at the lane line is what the acceptance rule's prediction over "
            "lane_change_time refuses anyway.")
    ego_id: str = param("ego", doc="Agent id of the PCPG ego in the game.")

    def check(self) -> None:
        if self.desired_speed_mode not in ("traffic", "initial", "max"):
            raise ConfigError(f"desired_speed_mode {self.desired_speed_mode!r} is unknown.")
        if self.merge_policy not in ("gap", "immediate"):
            raise ConfigError(f"merge_policy {self.merge_policy!r} is unknown.")


@dataclasses.dataclass(frozen=True)
class MergeMetrics:
    """The Table II figures of one trajectory (PCPG or human) over an episode."""

    merged: bool
    merge_step: int | None
    collision: bool
    min_distance: float  #: min longitudinal gap [m] (inf: nobody in the ego's way)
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
    dmin = math.inf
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
                dmin = 0.0
                continue
            box = min(box, rect_distance(ego_rect, rect))
            gap = longitudinal_gap(ego_rect, rect, tangent)
            if gap is not None:
                dmin = min(dmin, gap)
    speeds = np.hypot(velocities[:, 0], velocities[:, 1])
    return MergeMetrics(merged=merge_step is not None, merge_step=merge_step,
                        collision=collision, min_distance=dmin, min_box_gap=box,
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
class GapCheck:
    """The lane-5 gap beside the ego at one tick, as the acceptance rule sees it."""

    lead_gap: float  #: bumper-to-bumper gap to the nearest lane-5 vehicle ahead [m] (inf)
    lag_gap: float  #: to the nearest lane-5 vehicle behind [m] (inf)
    lead_needed: float  #: what the rule asks for ahead [m]
    lag_needed: float  #: and behind [m]
    time_left: float  #: until the merge deadline [s]

    @property
    def acceptable(self) -> bool:
        return self.lead_gap >= self.lead_needed and self.lag_gap >= self.lag_needed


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

    def to_world(self, command: Sequence[float], accel_max: float) -> FloatArray:
        """A lane-frame command (clipped to the action box) as a world acceleration."""
        _, tangent, normal, kappa = self.frame
        a = np.clip(np.asarray(command, float), -accel_max, accel_max)
        return kappa * a[0] * tangent + a[1] * normal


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
        self.targets: list[float | None] = []  #: desired speed while lining up [m/s]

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
        half = 0.5 * ep.human_size[0]
        lead = lag = (math.inf, 0.0)
        for j in range(ep.positions.shape[1]):
            q = ep.positions[k, j]
            if not np.all(np.isfinite(q)) or np.hypot(*(q - p)) > mc.max_range:
                continue
            s_j, d_j = self._arc_of(q)
            if abs(d_j) > mc.lateral_threshold:
                continue
            v_j = max(0.0, float(ep.velocities[k, j] @ tangent))
            if s_j >= s_e:
                gap = s_j - s_e - half - 0.5 * ep.sizes[j, 0]
                if gap < lead[0]:
                    lead = (gap, v_j)
            else:
                gap = s_e - s_j - half - 0.5 * ep.sizes[j, 0]
                if gap < lag[0]:
                    lag = (gap, v_j)
        tau = mc.lane_change_time
        lead_gap = min(lead[0], lead[0] + (lead[1] - v_e) * tau)
        lag_gap = min(lag[0], lag[0] + (v_e - lag[1]) * tau)
        steps_left = (ep.steps - 1 - k) * ep.dt
        road_left = (self._arc[-1] - s_e) / max(v_e, 1.0)
        return GapCheck(lead_gap=lead_gap, lag_gap=lag_gap,
                        lead_needed=mc.accept_lead_headway * v_e,
                        lag_needed=mc.accept_lag_headway * lag[1],
                        time_left=min(steps_left, road_left))

    def _lane5(self, k: int, p: FloatArray, tangent: FloatArray
               ) -> list[tuple[float, float, float]]:
        """(s, speed along the lane, length) of the lane-5 vehicles within range, by s."""
        ep, mc = self.episode, self.mc
        out = []
        for j in range(ep.positions.shape[1]):
            q = ep.positions[k, j]
            if not np.all(np.isfinite(q)) or np.hypot(*(q - p)) > mc.max_range:
                continue
            s_j, d_j = self._arc_of(q)
            if abs(d_j) <= mc.lateral_threshold:
                out.append((s_j, max(0.0, float(ep.velocities[k, j] @ tangent)),
                            float(ep.sizes[j, 0])))
        return sorted(out)

    def align_speed(self, k: int, p: FloatArray, v: FloatArray,
                    tangent: FloatArray) -> float | None:
        """The desired speed [m/s] that lines the ego up with the nearest acceptable lane-5
        gap (None: no lane-5 traffic within range, or no gap wide enough).

        For each gap between consecutive lane-5 vehicles (open-ended before the first and
        after the last), the ego's centre may be anywhere in ``[s_lag + half lengths +
        accept_lag_headway v_lag, s_lead - half lengths - accept_lead_headway v_gap]``;
        the nearest such spot over all gaps is the target, and the speed is the gap's
        (its lag vehicle's, else its lead's) plus the offset / ``align_time``, within
        ``align_speed_offset``."""
        mc = self.mc
        cars = self._lane5(k, p, tangent)
        if not cars:
            return None
        s_e, _ = self._arc_of(p)
        half = 0.5 * self.episode.human_size[0]
        best: tuple[float, float] | None = None  # (offset, gap speed)
        for i in range(len(cars) + 1):
            lag = cars[i - 1] if i > 0 else None
            lead = cars[i] if i < len(cars) else None
            v_gap = lag[1] if lag is not None else lead[1]  # type: ignore[index]
            lo = (-math.inf if lag is None else
                  lag[0] + 0.5 * lag[2] + half + mc.accept_lag_headway * lag[1])
            hi = (math.inf if lead is None else
                  lead[0] - 0.5 * lead[2] - half - mc.accept_lead_headway * v_gap)
            if hi < lo:
                continue
            offset = min(max(s_e, lo), hi) - s_e
            if best is None or abs(offset) < abs(best[0]):
                best = (offset, v_gap)
        if best is None:
            return None
        offset, v_gap = best
        dv = float(np.clip(offset / mc.align_time, -mc.align_speed_offset,
                           mc.align_speed_offset))
        return max(0.0, v_gap + dv)

    def leader(self, k: int, p: FloatArray, v: FloatArray, tangent: FloatArray,
               d_ref: float) -> tuple[float, float] | None:
        """(bumper-to-bumper gap [m], speed along the lane [m/s]) of the nearest vehicle
        ahead on the ego's path: centre within ``lateral_threshold`` of the ego's lateral
        position or of its lateral reference ``d_ref`` (None: nobody ahead in range)."""
        ep, mc = self.episode, self.mc
        s_e, d_e = self._arc_of(p)
        half = 0.5 * ep.human_size[0]
        best: tuple[float, float] | None = None
        for j in range(ep.positions.shape[1]):
            q = ep.positions[k, j]
            if not np.all(np.isfinite(q)) or np.hypot(*(q - p)) > mc.max_range:
                continue
            s_j, d_j = self._arc_of(q)
            if s_j <= s_e or min(abs(d_j - d_e), abs(d_j - d_ref)) > mc.lateral_threshold:
                continue
            gap = s_j - s_e - half - 0.5 * ep.sizes[j, 0]
            if best is None or gap < best[0]:
                best = (gap, max(0.0, float(ep.velocities[k, j] @ tangent)))
        return best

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
        target = (None if self.committed or not mc.line_up
                  else self.align_speed(k, p, v, tangent))
        self.targets.append(target)
        if target is not None:
            desired = target
        lead = (self.leader(k, p, v, tangent, d_ref)
                if mc.follow_headway > 0 or mc.match_leader else None)
        if lead is not None:
            gap, v_lead = lead
            v_e = max(0.0, float(v @ tangent))
            if mc.follow_headway > 0:
                desired = min(desired, max(0.0, v_lead + (gap - mc.follow_headway * v_e)
                                           / mc.follow_relax))
            if mc.match_leader and gap <= mc.speed_window:
                desired = min(desired, v_lead)
        length, width = ep.human_size
        ego = Observation(mc.ego_id, pe, ve, heading=axis, length=length, width=width)
        return TickPlan(k=k, frame=frame, ego=ego, others=tuple(others), lanes=lanes,
                        desired_speed=desired / kappa, picks=tuple(pk.id for pk in picks),
                        committed=self.committed, gap=gap)


def apply_plan(planner: PCPGPlanner, plan: TickPlan) -> None:
    """Give ``planner`` the tick's lane references and the ego's desired speed (the ROS
    nodes do the same with what ``pcpg/lane_references`` carries)."""
    for aid, (point, axis) in plan.lanes.items():
        planner.set_lane(aid, point, axis)
    planner.set_desired_speed(plan.desired_speed)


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
        apply_plan(self.planner, plan)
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


def real_window(episode: Episode, merge_config: MergeConfig) -> bool:
    """Whether the human needed at least ``min_window`` to reach lane 5."""
    return episode.merge_step * episode.dt >= merge_config.min_window - 1e-9


def check_episodes(episodes: Sequence[Episode]) -> None:
    ids = [e.id for e in episodes]
    if len(set(ids)) != len(ids):
        raise ConfigError(f"Episode ids must be unique, got {ids}.")
