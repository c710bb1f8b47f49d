"""Plane geometry of lanes and cars: lanelets, polylines, oriented rectangles.

Used by the merge episodes (lane-5 frame, collision and gap metrics) and the importer.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from pcpg_planner.core.game import FloatArray

__all__ = ["Lane", "car_corners", "convex_gap", "local_frame", "longitudinal_gap",
           "point_in_polygon", "project", "rect_corners", "rect_distance", "rects_overlap",
           "swept_gap"]


@dataclasses.dataclass(frozen=True)
class Lane:
    """One lanelet: its left and right bounds ``(n, 2)`` in driving order."""

    id: str
    role: str  #: "main1".."main5", "aux", "ramp", "exit"
    left: FloatArray
    right: FloatArray

    @property
    def centre(self) -> FloatArray:
        return np.asarray(0.5 * (np.asarray(self.left, float) + np.asarray(self.right, float)),
                          dtype=np.float64)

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
    corners = np.array([hl * u + hw * n, -hl * u + hw * n, -hl * u - hw * n, hl * u - hw * n])
    return np.asarray(np.asarray(centre, float) + corners, dtype=np.float64)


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


def car_corners(centre: FloatArray, axis: FloatArray, length: float,
                width: float) -> FloatArray:
    """The 4 corners ``(4, 2)`` of a car centred on ``centre`` with its long axis along
    the unit vector ``axis`` (corners in counter-clockwise order)."""
    u = np.asarray(axis, float).reshape(2)
    n = np.array([-u[1], u[0]])
    hl, hw = 0.5 * float(length), 0.5 * float(width)
    corners = np.array([hl * u - hw * n, hl * u + hw * n, -hl * u + hw * n, -hl * u - hw * n])
    return np.asarray(np.asarray(centre, float) + corners, dtype=np.float64)


def _hull(points: FloatArray) -> FloatArray:
    """Convex hull ``(h, 2)`` of a few points, counter-clockwise (monotone chain)."""
    pts = sorted({(float(x), float(y)) for x, y in points})
    if len(pts) < 3:
        return np.asarray(pts, float)

    def half(seq: list[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for p in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.asarray(lower[:-1] + upper[:-1], float)


def _separated(a: FloatArray, b: FloatArray) -> bool:
    """Whether an edge normal of convex ``a`` or ``b`` separates them (touching is not)."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        axes = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
        pa, pb = a @ axes.T, b @ axes.T  # (n_a, E), (n_b, E)
        if np.any((pa.max(axis=0) < pb.min(axis=0)) | (pb.max(axis=0) < pa.min(axis=0))):
            return True
    return False


def _points_to_edges(p: FloatArray, poly: FloatArray) -> float:
    """Least distance from the points ``p`` to the edges of the polygon ``poly``."""
    a = poly
    ab = np.roll(poly, -1, axis=0) - a  # (E, 2)
    rel = p[:, None, :] - a[None]  # (n, E, 2)
    den = np.maximum((ab * ab).sum(axis=1), 1e-300)
    t = np.clip((rel * ab[None]).sum(axis=2) / den[None], 0.0, 1.0)
    d = rel - t[..., None] * ab[None]
    return float(np.sqrt((d * d).sum(axis=2)).min())


def convex_gap(a: FloatArray, b: FloatArray) -> float:
    """Euclidean distance between two convex polygons ``(n, 2)`` (0 when they overlap
    or touch) [m]: separated convex sets are closest at a vertex of one against an edge
    of the other."""
    if not _separated(a, b):
        return 0.0
    return min(_points_to_edges(a, b), _points_to_edges(b, a))


def swept_gap(a: FloatArray, shift: FloatArray, b: FloatArray) -> float:
    """The least distance between the convex polygon ``b`` and ``a`` translated by
    ``s * shift`` over ``s in [0, 1]`` [m]: exactly the distance from ``b`` to the convex
    hull of ``a`` and ``a + shift`` (the union of the translates, which is convex)."""
    return convex_gap(_hull(np.concatenate([a, a + np.asarray(shift, float)])), b)
