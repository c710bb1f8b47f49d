"""CommonRoad NGSIM US-101 scenarios -> one rosbag2 MCAP per merge episode, and back.

Finding the mergers follows ``../shared/data/commonroad_ngsim_us101_merge/SOURCE.md``:

* the *ramp chain* is a predecessor/successor-connected set of lanelets of which at least
  one has neither a left nor a right neighbour (on-ramp, auxiliary lane, exit);
* main lanes are the other lanelets, numbered from the one with no left neighbour
  (lane 1) rightwards; the chain lanelet whose left neighbour is a main lanelet is the
  auxiliary lane (lane 6) and that neighbour's lane is lane 5, the merge target;
* a merger starts (its step-0 centre) in a ramp-chain lanelet and is later inside a main
  lanelet; the merge step is its first main-lane step (point-in-polygon of leftBound +
  reversed rightBound).

An episode bag (``bags/ngsim/<id>/``) holds, at every 0.1 s step ``k`` (stamp ``k dt``):
``/clock``, ``ego/odom`` (the human merger, the reference the planner replaces) and one
``agents/odom`` per other vehicle observed at that step (within ``keep_range`` of the
merger at some step; farther ones cannot interact in the window). Odometry has no field
for a vehicle's size, so the sizes (``sizes``: id -> [length, width]) and the lane
geometry (``lanes``: each lanelet's role and bounds) go into the bag's parameters
(:meth:`BagWriter.write_parameters`), with the episode id, source file, merger id, merge
step and dt. Chunks are zstd-compressed, which keeps each bag far below 1 MB.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pcpg_msgs_py.bag import BagWriter, Compression, read_bag, read_parameters
from pcpg_msgs_py.convert import from_odometry, to_clock, to_odometry
from pcpg_msgs_py.stamps import seconds_to_ns
from pcpg_msgs_py.types import Observation as MsgObservation

from .core.geometry import Lane, point_in_polygon
from .core.merge import Episode

__all__ = ["Merger", "Track", "find_mergers", "import_files", "read_episode",
           "read_scenario", "write_episode"]

KEEP_RANGE = 100.0
"""Other vehicles that never come within this distance [m] of the merger are left out."""


class Track:
    """One recorded vehicle: states per step (NaN where not observed)."""

    def __init__(self, vid: str, steps: int, length: float, width: float) -> None:
        self.id = vid
        self.length, self.width = length, width
        self.pos = np.full((steps, 2), np.nan)
        self.vel = np.full((steps, 2), np.nan)
        self.yaw = np.full(steps, np.nan)

    def observed(self) -> np.ndarray:
        return np.flatnonzero(np.isfinite(self.pos[:, 0]))


class Merger:
    """A merge found in a scenario file."""

    def __init__(self, source: str, vid: str, first: int, last: int, merge_step: int,
                 start_role: str, into: str) -> None:
        self.source, self.id = source, vid
        self.first, self.last, self.merge_step = first, last, merge_step
        self.start_role, self.into = start_role, into

    @property
    def episode_id(self) -> str:
        stem = Path(self.source).name.split(".")[0].replace("USA_", "").replace("_T-1", "")
        return f"{stem}_v{self.id}"


def _roles(network: Any) -> dict[int, str]:
    lanelets = {ll.lanelet_id: ll for ll in network.lanelets}
    # connected components by predecessor/successor
    comp: dict[int, int] = {}
    for lid in lanelets:
        if lid in comp:
            continue
        stack, comp[lid] = [lid], lid
        while stack:
            cur = lanelets[stack.pop()]
            for nb in list(cur.predecessor) + list(cur.successor):
                if nb in lanelets and nb not in comp:
                    comp[nb] = lid
                    stack.append(nb)
    lonely = {lid for lid, ll in lanelets.items() if ll.adj_left is None and ll.adj_right is None}
    chain_roots = {comp[lid] for lid in lonely}
    chain = {lid for lid in lanelets if comp[lid] in chain_roots}
    roles: dict[int, str] = {}
    for lid, ll in lanelets.items():
        if lid in chain:
            continue
        n, cur = 1, ll
        while cur.adj_left is not None and cur.adj_left in lanelets and n < 20:
            cur, n = lanelets[cur.adj_left], n + 1
        roles[lid] = f"main{n}"
    for lid in chain:
        ll = lanelets[lid]
        if ll.adj_left is not None and ll.adj_left in roles:
            roles[lid] = "aux"
        elif not ll.predecessor:
            roles[lid] = "ramp"
        else:
            roles[lid] = "exit"
    return roles


def read_scenario(path: str | Path) -> tuple[float, list[Lane], dict[str, Track], int]:
    """The dt, lanelets (with roles), tracks and step count of one CommonRoad file."""
    from commonroad.common.file_reader import CommonRoadFileReader

    scenario, _ = CommonRoadFileReader(str(path)).open()
    roles = _roles(scenario.lanelet_network)
    lanes = [Lane(id=str(ll.lanelet_id), role=roles[ll.lanelet_id],
                  left=np.asarray(ll.left_vertices, float),
                  right=np.asarray(ll.right_vertices, float))
             for ll in scenario.lanelet_network.lanelets]
    states: dict[str, list[Any]] = {}
    shapes: dict[str, tuple[float, float]] = {}
    last = 0
    for ob in scenario.dynamic_obstacles:
        vid = str(ob.obstacle_id)
        seq = [ob.initial_state, *ob.prediction.trajectory.state_list]
        states[vid] = seq
        shapes[vid] = (float(ob.obstacle_shape.length), float(ob.obstacle_shape.width))
        last = max([last] + [int(s.time_step) for s in seq])
    steps = last + 1
    tracks = {}
    for vid, seq in states.items():
        tr = Track(vid, steps, *shapes[vid])
        for s in seq:
            k = int(s.time_step)
            yaw, speed = float(s.orientation), float(s.velocity)
            tr.pos[k] = np.asarray(s.position, float)
            tr.vel[k] = speed * np.array([math.cos(yaw), math.sin(yaw)])
            tr.yaw[k] = yaw
        tracks[vid] = tr
    return float(scenario.dt), lanes, tracks, steps


def _lane_of(point: np.ndarray, lanes: Sequence[Lane]) -> Lane | None:
    for lane in lanes:
        if point_in_polygon(point, lane.polygon):
            return lane
    return None


def find_mergers(path: str | Path) -> list[Merger]:
    """The vehicles of one file that start in the ramp chain and later enter a main lane."""
    _, lanes, tracks, _ = read_scenario(path)
    out = []
    for vid, tr in tracks.items():
        ks = tr.observed()
        if ks.size == 0:
            continue
        start = _lane_of(tr.pos[ks[0]], lanes)
        if start is None or start.role.startswith("main"):
            continue
        for k in ks:
            lane = _lane_of(tr.pos[k], lanes)
            if lane is not None and lane.role.startswith("main"):
                out.append(Merger(str(path), vid, int(ks[0]), int(ks[-1]), int(k),
                                  start.role, lane.id))
                break
    return sorted(out, key=lambda m: int(m.id))


def write_episode(path: str | Path, out_dir: str | Path, merger: Merger) -> Path:
    """Write the episode of ``merger`` (a file's merger) as ``out_dir/<episode id>``."""
    dt, lanes, tracks, _ = read_scenario(path)
    human = tracks[merger.id]
    ks = range(merger.first, merger.last + 1)
    keep = []
    for vid, tr in tracks.items():
        if vid == merger.id:
            continue
        d = np.hypot(*(tr.pos[merger.first:merger.last + 1] - human.pos[ks.start:ks.stop]).T)
        if np.any(d[np.isfinite(d)] <= KEEP_RANGE):
            keep.append(vid)
    keep.sort(key=int)
    params = {
        "episode": merger.episode_id, "source": Path(path).name, "merger": merger.id,
        "merge_step": merger.merge_step - merger.first, "dt": dt, "steps": len(ks),
        "start_role": merger.start_role, "into_lanelet": merger.into,
        "sizes": {vid: [tracks[vid].length, tracks[vid].width] for vid in [merger.id, *keep]},
        "lanes": [{"id": ln.id, "role": ln.role,
                   "left": np.round(ln.left, 3).tolist(),
                   "right": np.round(ln.right, 3).tolist()} for ln in lanes],
        "credit": "NGSIM US-101 (US DOT FHWA); CommonRoad conversion (TUM)",
    }
    target = Path(out_dir) / merger.episode_id
    if target.exists():
        import shutil
        shutil.rmtree(target)
    with BagWriter(target, compression=Compression.ZSTD) as bag:
        bag.write_parameters(params)
        for i, k in enumerate(ks):
            t = i * dt
            ns = seconds_to_ns(t)
            bag.write("/clock", to_clock(t), ns)
            bag.write("ego/odom", to_odometry(MsgObservation(
                agent_id=merger.id, stamp=t, position=tuple(human.pos[k]),
                velocity=tuple(human.vel[k]), yaw=float(human.yaw[k]),
                length=human.length, width=human.width)), ns)
            for vid in keep:
                tr = tracks[vid]
                if not np.isfinite(tr.pos[k, 0]):
                    continue
                bag.write("agents/odom", to_odometry(MsgObservation(
                    agent_id=vid, stamp=t, position=tuple(tr.pos[k]),
                    velocity=tuple(tr.vel[k]), yaw=float(tr.yaw[k]),
                    length=tr.length, width=tr.width)), ns)
    return target


def import_files(paths: Iterable[str | Path], out_dir: str | Path) -> list[tuple[Merger, Path]]:
    """Write every merge episode of the given CommonRoad files.

    Windows that overlap in time share vehicles (SOURCE.md: 118 is in 13_1 and 23_1, 441
    in 19_1 and 28_1): a vehicle found merging in several files is written once, from the
    file that observes it longest.
    """
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    best: dict[str, Merger] = {}
    for path in paths:
        for merger in find_mergers(path):
            old = best.get(merger.id)
            if old is None or merger.last - merger.first > old.last - old.first:
                best[merger.id] = merger
    done = []
    for merger in sorted(best.values(), key=lambda m: m.episode_id):
        done.append((merger, write_episode(merger.source, out_dir, merger)))
    return done


def read_episode(bag: str | Path) -> Episode:
    """Read an episode bag written by :func:`write_episode` into a core :class:`Episode`."""
    params = read_parameters(bag)
    if not params or "episode" not in params:
        raise ValueError(f"{bag} is not a merge episode bag (no episode parameters).")
    dt, steps = float(params["dt"]), int(params["steps"])
    sizes = {k: (float(v[0]), float(v[1])) for k, v in params["sizes"].items()}
    human_id = str(params["merger"])
    others = sorted((k for k in sizes if k != human_id), key=lambda s: (len(s), s))
    index = {k: j for j, k in enumerate(others)}
    pos = np.full((steps, len(others), 2), np.nan)
    vel = np.full((steps, len(others), 2), np.nan)
    yaw = np.full((steps, len(others)), np.nan)
    hp, hv, hy = np.full((steps, 2), np.nan), np.full((steps, 2), np.nan), np.full(steps, np.nan)
    for m in read_bag(bag, topics=["ego/odom", "agents/odom"]):
        obs = from_odometry(m.msg, sizes=sizes)
        k = int(round(obs.stamp / dt))
        if m.topic.endswith("ego/odom"):
            hp[k], hv[k], hy[k] = obs.position, obs.velocity, obs.yaw
        else:
            j = index[obs.agent_id]
            pos[k, j], vel[k, j], yaw[k, j] = obs.position, obs.velocity, obs.yaw
    lanes = tuple(Lane(id=str(ln["id"]), role=str(ln["role"]),
                       left=np.asarray(ln["left"], float), right=np.asarray(ln["right"], float))
                  for ln in params["lanes"])
    return Episode(id=str(params["episode"]), dt=dt, merge_step=int(params["merge_step"]),
                   other_ids=tuple(others), positions=pos, velocities=vel, yaws=yaw,
                   sizes=np.asarray([sizes[k] for k in others], float).reshape(-1, 2),
                   human_id=human_id, human_positions=hp, human_velocities=hv,
                   human_yaws=hy, human_size=sizes[human_id], lanes=lanes,
                   source=str(params["source"]))
