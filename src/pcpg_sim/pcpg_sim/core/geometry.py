"""Plane geometry of lanes and cars: lanelets, polylines, oriented rectangles.

Used by the merge episodes (lane-5 frame, collision and gap metrics) and the importer.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from pcpg_planner.core.game import FloatArray

__all__ = ["Lane", "local_frame", "longitudinal_gap", "point_in_polygon", "project",
           "rect_corners", "rect_distance", "rects_overlap"]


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
