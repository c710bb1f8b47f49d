"""Lane references: straight lines and centreline polylines with a drivable corridor.

A :class:`LanePath` is one agent's lane: its centreline as a polyline (two or more
points, arc length ``s`` from the first point), a lateral ``offset`` of the line the agent
keeps (positive to the left, ``n = rot90(u)``), and optionally the road edges of its
corridor: ``left`` and ``right``, the distances [m] from the centreline to the left and to
the right edge at each vertex (linearly interpolated in ``s``; ``inf``: no edge). Beyond
its ends a polyline continues straight along its first and last segments.

A straight two-point polyline without edges is today's straight lane, and the beliefs
keep it as one (point, direction): every game of straight lanes is computed as before,
bit for bit (:mod:`.frenet` takes the others).

:func:`apply_lanes` is one step for every front end: the nodes apply what
``pcpg/lane_references`` carries (:func:`pcpg_planner.nodes.adapters.apply_lane_references`),
the ROS-free merge study what its set-up poses each tick
(:class:`pcpg_sim.core.merge.PlannerDecider`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from .errors import PCPGError

__all__ = ["LaneLine", "LanePath", "LaneTaker", "apply_lanes"]

FloatArray = NDArray[np.float64]


def _bounds(value: float | Sequence[float] | None, n: int, what: str) -> FloatArray:
    if value is None:
        return np.full(n, math.inf)
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.shape != (n,):
        raise PCPGError(f"{what} must be one value or one per polyline point ({n}), "
                        f"got {arr.size}.")
    if np.any(np.isnan(arr)) or np.any(arr <= 0.0):
        raise PCPGError(f"{what} must be positive distances from the centreline [m] "
                        f"(inf: no edge), got {arr.tolist()}.")
    return arr


@dataclasses.dataclass(frozen=True, eq=False)
class LanePath:
    """A lane centreline polyline ``points`` ``(P, 2)``, the lateral ``offset`` [m] of the
    line kept along it, and the corridor's ``left`` / ``right`` edge distances [m] from
    the centreline (one per point, or one for all; None: no edge)."""

    points: FloatArray
    offset: float = 0.0
    left: FloatArray | float | Sequence[float] | None = None
    right: FloatArray | float | Sequence[float] | None = None

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
            raise PCPGError(f"a lane polyline needs two or more (x, y) points, got shape "
                            f"{pts.shape}.")
        if not np.all(np.isfinite(pts)) or not math.isfinite(float(self.offset)):
            raise PCPGError("a lane polyline's points and offset must be finite.")
        seg = np.diff(pts, axis=0)
        length = np.hypot(seg[:, 0], seg[:, 1])
        if np.any(length < 1e-6):
            raise PCPGError("a lane polyline must not repeat a point (a segment shorter "
                            "than 1 um).")
        pts = pts.copy()
        pts.setflags(write=False)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "offset", float(self.offset))
        n = pts.shape[0]
        for name in ("left", "right"):
            arr = _bounds(getattr(self, name), n, name)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        dirs = seg / length[:, None]
        cum = np.concatenate([[0.0], np.cumsum(length)])
        for arr in (dirs, cum):
            arr.setflags(write=False)
        object.__setattr__(self, "_dirs", dirs)
        object.__setattr__(self, "_cum", cum)

    @classmethod
    def line(cls, point: Sequence[float], direction: Sequence[float],
             length: float = 1.0) -> LanePath:
        """The straight lane through ``point`` along ``direction`` (two points)."""
        p = np.asarray(point, float).reshape(2)
        d = np.asarray(direction, float).reshape(2)
        norm = math.hypot(float(d[0]), float(d[1]))
        if not math.isfinite(norm) or norm < 1e-9:
            raise PCPGError(f"a lane direction must be a non-zero vector, got {d}.")
        return cls(np.stack([p, p + length * d / norm]))

    @property
    def has_edges(self) -> bool:
        """Whether the corridor has an edge anywhere."""
        return bool(np.isfinite(np.asarray(self.left, float)).any()
                    or np.isfinite(np.asarray(self.right, float)).any())

    @property
    def straight_line(self) -> tuple[FloatArray, FloatArray] | None:
        """``(point, unit direction)`` when this is a plain straight lane (two points,
        no offset, no edges), which the game computes as before; else None."""
        if self.points.shape[0] != 2 or self.offset != 0.0 or self.has_edges:
            return None
        return self.points[0].copy(), self._dirs[0].copy()  # type: ignore[attr-defined]

    @property
    def length(self) -> float:
        return float(self._cum[-1])  # type: ignore[attr-defined]

    def _segment_of(self, s: FloatArray) -> NDArray[np.intp]:
        cum = self._cum  # type: ignore[attr-defined]
        idx = np.searchsorted(cum, s, side="right") - 1
        return np.clip(idx, 0, cum.size - 2)

    def sample(self, s: Sequence[float] | FloatArray) -> tuple[FloatArray, FloatArray]:
        """Centreline points ``(K, 2)`` and unit tangents ``(K, 2)`` at arc lengths ``s``
        (straight continuations before the start and past the end)."""
        s = np.asarray(s, dtype=float).reshape(-1)
        seg = self._segment_of(s)
        dirs, cum = self._dirs, self._cum  # type: ignore[attr-defined]
        pts = self.points[seg] + (s - cum[seg])[:, None] * dirs[seg]
        return pts, dirs[seg].copy()

    def edges_at(self, s: Sequence[float] | FloatArray) -> tuple[FloatArray, FloatArray]:
        """The corridor's ``(left, right)`` edge distances at arc lengths ``s`` (the end
        values beyond the ends)."""
        s = np.asarray(s, dtype=float).reshape(-1)
        cum = self._cum  # type: ignore[attr-defined]
        return (_interp(s, cum, np.asarray(self.left, float)),
                _interp(s, cum, np.asarray(self.right, float)))

    def project(self, p: Sequence[float] | FloatArray) -> tuple[float, float]:
        """``(s, l)``: the arc length of the centreline point nearest ``p`` and the signed
        lateral distance of ``p`` from it (positive to the left)."""
        q = np.asarray(p, dtype=float).reshape(2)
        a = self.points[:-1]
        dirs, cum = self._dirs, self._cum  # type: ignore[attr-defined]
        seglen = np.diff(cum)
        t = ((q - a) * dirs).sum(axis=1)
        lo = np.zeros_like(t)
        hi = seglen.copy()
        lo[0], hi[-1] = -math.inf, math.inf  # the straight continuations
        t = np.clip(t, lo, hi)
        foot = a + t[:, None] * dirs
        dist = np.hypot(q[0] - foot[:, 0], q[1] - foot[:, 1])
        k = int(np.argmin(dist))
        rel = q - foot[k]
        lat = float(-rel[0] * dirs[k, 1] + rel[1] * dirs[k, 0])
        return float(cum[k] + t[k]), lat


def _interp(s: FloatArray, cum: FloatArray, values: FloatArray) -> FloatArray:
    if np.all(np.isinf(values)):
        return np.full(s.shape, math.inf)
    finite = np.where(np.isfinite(values), values, 1e9)
    out = np.interp(s, cum, finite)
    return np.where(out >= 1e8, math.inf, out)


class LaneTaker(Protocol):
    """What lane references are given to: a :class:`~.planner.PCPGPlanner` or a stage's
    :class:`~.beliefs.Beliefs` (the same setters)."""

    def set_lane(self, agent_id: str, point: Sequence[float] | Sequence[Sequence[float]]
                 | LanePath, heading: Sequence[float] | None = None) -> None: ...

    def set_desired_speed(self, speed: float) -> None: ...

    def set_agent(self, agent_id: str, *, desired_speed: float | None = None,
                  theta: float | None = None, length: float | None = None,
                  width: float | None = None, model: str | None = None) -> None: ...


class LaneLine(NamedTuple):
    """One agent's lane reference: a point on its lane centre and the lane's direction,
    and a desired speed [m/s] (NaN: none given). ``path``, if given, is the agent's lane
    as a polyline with its corridor instead (``point`` and ``direction`` then unused).
    ``theta``, ``length``, ``width`` and ``model``, if given, are what the planner is
    told of the agent (:meth:`PCPGPlanner.set_agent`; None: keep what is in force)."""

    agent_id: str
    point: Sequence[float]
    direction: Sequence[float]
    speed: float = math.nan
    path: LanePath | None = None
    theta: float | None = None
    length: float | None = None
    width: float | None = None
    model: str | None = None


def apply_lanes(planner: LaneTaker, lines: Iterable[LaneLine], ego_id: str) -> None:
    """:meth:`PCPGPlanner.set_lane` for every line (its polyline, if it has one); a finite
    speed, if given, as the agent's desired speed: the ego's as the planner's own
    (:meth:`PCPGPlanner.set_desired_speed`), another's as what the planner is told of it
    in place of the assumed one (:meth:`PCPGPlanner.set_agent`). A NaN speed keeps the
    speed in force; agents without a line keep their lanes and speeds. A line's
    ``theta``, footprint and ``model`` (the ego's too) go to ``set_agent`` as given."""
    for line in lines:
        if line.path is not None:
            planner.set_lane(line.agent_id, line.path)
        else:
            planner.set_lane(line.agent_id, line.point, line.direction)
        if any(v is not None for v in (line.theta, line.length, line.width, line.model)):
            planner.set_agent(line.agent_id, theta=line.theta, length=line.length,
                              width=line.width, model=line.model)
        if math.isnan(line.speed):
            continue
        if line.agent_id == ego_id:
            planner.set_desired_speed(line.speed)
        else:
            planner.set_agent(line.agent_id, desired_speed=line.speed)
