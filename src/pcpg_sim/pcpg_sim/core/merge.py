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
  The ego's lane reference (:meth:`PCPGPlanner.set_lane`) is the lane-5 centre (d = 0),
  so ``q_lat`` pulls it into lane 5; each player's reference is its own lateral place;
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

import numpy as np

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.errors import ConfigError
from pcpg_planner.core.game import CostParams, FloatArray
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.params import param
from pcpg_planner.core.planner import Observation, PCPGPlanner
from pcpg_planner.core.players import Candidate, select_players

__all__ = [
    "Episode",
    "Lane",
    "MergeConfig",
    "MergeMetrics",
    "MergeRun",
    "episode_metrics",
    "local_frame",
    "longitudinal_gap",
    "point_in_polygon",
    "project",
    "real_window",
    "rect_corners",
    "rect_distance",
    "rects_overlap",
    "run_episode",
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
    ego_id: str = param("ego", doc="Agent id of the PCPG ego in the game.")

    def check(self) -> None:
        if self.desired_speed_mode not in ("traffic", "initial", "max"):
            raise ConfigError(f"desired_speed_mode {self.desired_speed_mode!r} is unknown.")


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


def run_episode(episode: Episode, planner_config: PlannerConfig, merge_config: MergeConfig,
                *, method: str = "pcpg", cache: ProblemCache | None = None) -> MergeRun:
    """Replace the merger by the PCPG ego; replay the others as recorded; measure both."""
    cfg, mc = planner_config, merge_config
    cache = cache if cache is not None else ProblemCache(cfg.max_iter)
    planner = PCPGPlanner(cfg, method=method, cache=cache)
    centre = episode.target_centre
    dt = episode.dt
    p = episode.human_positions[0].copy()
    v = episode.human_velocities[0].copy()
    pos, vel, chosen, times = [p.copy()], [v.copy()], [], []
    unsafe = 0
    length, width = episode.human_size
    kappa = mc.longitudinal_scale
    v0 = float(np.hypot(*episode.human_velocities[0]))
    index = {oid: j for j, oid in enumerate(episode.other_ids)}
    for k in range(episode.steps - 1):
        near, tangent = local_frame(p, centre)
        normal = np.array([-tangent[1], tangent[0]])
        frame = (near, tangent, normal, kappa)

        # the ego's two paths: where it is, and projected onto the target lane
        v_lane = float(v @ tangent) * tangent
        cands = []
        for j, oid in enumerate(episode.other_ids):
            q = episode.positions[k, j]
            if np.all(np.isfinite(q)):
                cands.append(Candidate(oid, q, episode.velocities[k, j]))
        picks = select_players([(p, v), (near, v_lane)], cands, delta_t=mc.delta_t,
                               max_players=mc.max_players, max_range=mc.max_range,
                               lateral_threshold=mc.lateral_threshold)
        axis = np.array([1.0, 0.0])
        others = []
        for pick in picks:
            j = index[pick.id]
            q, w = _to_lane(episode.positions[k, j], episode.velocities[k, j], frame)
            planner.set_lane(pick.id, q, axis)  # keeps its own lateral place
            others.append(Observation(pick.id, q, w, heading=axis,
                                      length=float(episode.sizes[j, 0]),
                                      width=float(episode.sizes[j, 1])))
        pe, ve = _to_lane(p, v, frame)
        planner.set_lane(mc.ego_id, np.array([pe[0], 0.0]), axis)  # lane-5 centre: d = 0
        desired = v0
        if mc.desired_speed_mode != "initial":
            traffic = _traffic_speed(episode, k, p, tangent, v0, mc.speed_window)
            desired = traffic if mc.desired_speed_mode == "traffic" else max(traffic, v0)
        planner.self_cost = CostParams.typical(cfg, theta=cfg.theta_ego,
                                               desired_speed=desired / kappa)
        ego = Observation(mc.ego_id, pe, ve, heading=axis, length=length, width=width)
        t0 = time.perf_counter()
        decision = planner.step(k * dt, ego, others)
        times.append(time.perf_counter() - t0)
        unsafe += 0 if decision.diagnostics.safe else 1
        chosen.append(tuple(pk.id for pk in picks))
        a_lane = np.clip(decision.command, -cfg.accel_max, cfg.accel_max)
        a = kappa * a_lane[0] * tangent + a_lane[1] * normal  # back to the world frame
        p = p + v * dt  # eq. 33 at the recording's 0.1 s step
        v = v + a * dt
        pos.append(p.copy())
        vel.append(v.copy())
    positions, velocities = np.stack(pos), np.stack(vel)
    yaws = np.empty(len(positions))
    last = float(episode.human_yaws[0])
    for k, vk in enumerate(velocities):
        last = _yaw_of(vk, last)
        yaws[k] = last
    pcpg = episode_metrics(episode, positions, velocities, yaws, episode.human_size)
    human = episode_metrics(episode, episode.human_positions, episode.human_velocities,
                            episode.human_yaws, episode.human_size)
    return MergeRun(episode=episode, positions=positions, velocities=velocities,
                    players=chosen, decision_times=np.asarray(times), unsafe_ticks=unsafe,
                    pcpg=pcpg, human=human)


def real_window(episode: Episode, merge_config: MergeConfig) -> bool:
    """Whether the human needed at least ``min_window`` to reach lane 5."""
    return episode.merge_step * episode.dt >= merge_config.min_window - 1e-9


def check_episodes(episodes: Sequence[Episode]) -> None:
    ids = [e.id for e in episodes]
    if len(set(ids)) != len(ids):
        raise ConfigError(f"Episode ids must be unique, got {ids}.")
