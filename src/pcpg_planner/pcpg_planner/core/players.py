"""Player selection by time to the conflict point (paper section VI-C).

The paper keeps a surrounding vehicle ``j`` in the game when ``|T_j1 - T_1j| <= dT``,
where ``T_1j`` is the time the ego (vehicle 1) needs to reach the conflict point of the
two vehicles' paths and ``T_j1`` the time vehicle ``j`` needs to reach it. Two vehicles
that would arrive at the same place at about the same time are the "dangerous" ones; a
vehicle far from any common point, or arriving long before or after the ego, is left out.

Definitions used here (constant-velocity paths, world frame, SI units):

* A path is the straight line through a vehicle's position along its velocity.
* **Crossing paths** (angle between the velocities above ``min_angle_deg``): the conflict
  point is the intersection of the two lines. ``T = (distance along the path to it) /
  speed``. If the point lies behind either vehicle (negative time), the paths do not
  conflict (both times are infinite).
* **Parallel paths** (angle below ``min_angle_deg``, same direction) whose lateral
  separation is at most ``lateral_threshold``: the two share a lane, and the conflict
  point is where the vehicle ahead is now. The vehicle ahead has ``T = 0``; the one
  behind needs ``gap / its speed``; so ``|T_j1 - T_1j|`` is the time headway between them.
* Parallel paths farther apart laterally, opposite directions on parallel lines, or
  stopped vehicles that are not in the way: no conflict.

An ego may pass several candidate paths (for a merge: its path in its current lane and
its path projected onto the target lane, since a merging vehicle occupies both); the
smallest ``|T_j1 - T_1j|`` over them counts. Players are returned most dangerous first
(smallest time difference, then nearest), at most ``max_players``, and only within
``max_range`` (the field of view).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from .errors import PCPGError
from .game import FloatArray

__all__ = ["Candidate", "PlayerChoice", "conflict_times", "select_players"]


@dataclasses.dataclass(frozen=True)
class Candidate:
    """A surrounding vehicle offered to the selection (world frame)."""

    id: str
    position: FloatArray
    velocity: FloatArray


@dataclasses.dataclass(frozen=True)
class PlayerChoice:
    """One selected player and why: its two times and their difference [s]."""

    id: str
    t_ego: float  #: T_1j
    t_other: float  #: T_j1
    difference: float  #: |T_j1 - T_1j|
    distance: float  #: centre distance to the ego now [m]


def conflict_times(p1: FloatArray, v1: FloatArray, pj: FloatArray, vj: FloatArray, *,
                   lateral_threshold: float = 2.5, min_angle_deg: float = 5.0,
                   min_speed: float = 0.1) -> tuple[float, float]:
    """``(T_1j, T_j1)`` [s] to the conflict point of the two paths (``inf``: none)."""
    p1, v1 = np.asarray(p1, float), np.asarray(v1, float)
    pj, vj = np.asarray(pj, float), np.asarray(vj, float)
    s1, sj = float(np.hypot(*v1)), float(np.hypot(*vj))
    inf = (math.inf, math.inf)
    if s1 < min_speed and sj < min_speed:
        return inf
    # a stopped vehicle's "path" is its spot; use the other's direction for both
    u1 = v1 / s1 if s1 >= min_speed else vj / sj
    uj = vj / sj if sj >= min_speed else u1
    cross = float(u1[0] * uj[1] - u1[1] * uj[0])
    dot = float(u1 @ uj)
    d = pj - p1
    if abs(cross) > math.sin(math.radians(min_angle_deg)):
        # p1 + a u1 = pj + b uj  ->  solve for the distances a, b along each path
        a = float(d[0] * uj[1] - d[1] * uj[0]) / cross
        b = float(d[0] * u1[1] - d[1] * u1[0]) / cross
        if a < 0.0 or b < 0.0:
            return inf
        t1 = a / s1 if s1 >= min_speed else (0.0 if a < 1e-9 else math.inf)
        tj = b / sj if sj >= min_speed else (0.0 if b < 1e-9 else math.inf)
        return t1, tj
    if dot < 0.0:  # opposite directions on parallel lines: not a merge conflict
        return inf
    lateral = abs(float(d[0] * u1[1] - d[1] * u1[0]))
    if lateral > lateral_threshold:
        return inf
    ahead = float(d @ u1)  # > 0: j is ahead of the ego
    if ahead >= 0.0:  # the ego must reach j's spot; j is already there
        return (ahead / s1 if s1 >= min_speed else math.inf), 0.0
    return 0.0, (-ahead / sj if sj >= min_speed else math.inf)


def select_players(ego_paths: Sequence[tuple[FloatArray, FloatArray]],
                   others: Sequence[Candidate], *, delta_t: float, max_players: int,
                   max_range: float = math.inf, lateral_threshold: float = 2.5,
                   min_angle_deg: float = 5.0) -> list[PlayerChoice]:
    """The vehicles with ``|T_j1 - T_1j| <= delta_t``, most dangerous first, capped.

    ``ego_paths`` are (position, velocity) pairs of the ego's candidate paths; the first
    one's position is the ego's actual position (used for ``max_range`` and ``distance``).
    """
    if not ego_paths:
        raise PCPGError("select_players needs at least one ego path.")
    if delta_t < 0.0 or max_players < 0:
        raise PCPGError(f"delta_t ({delta_t}) and max_players ({max_players}) must be >= 0.")
    p_ego = np.asarray(ego_paths[0][0], float)
    chosen = []
    for c in others:
        dist = float(np.hypot(*(np.asarray(c.position, float) - p_ego)))
        if dist > max_range:
            continue
        best: tuple[float, float, float] | None = None
        for p1, v1 in ego_paths:
            t1, tj = conflict_times(p1, v1, c.position, c.velocity,
                                    lateral_threshold=lateral_threshold,
                                    min_angle_deg=min_angle_deg)
            if math.isinf(t1) or math.isinf(tj):
                continue
            diff = abs(tj - t1)
            if best is None or diff < best[2]:
                best = (t1, tj, diff)
        if best is not None and best[2] <= delta_t:
            chosen.append(PlayerChoice(id=c.id, t_ego=best[0], t_other=best[1],
                                       difference=best[2], distance=dist))
    chosen.sort(key=lambda p: (p.difference, p.distance))
    return chosen[:max_players]
