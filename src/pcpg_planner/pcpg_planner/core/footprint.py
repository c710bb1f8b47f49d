"""Vehicle footprints: the circle cover of a car's rectangle used by the game's pair cost
(eq. 36) and the corrector's safety constraints (Theorem 3).

A car is a rectangle of length ``L`` and width ``W`` centred on its position, its long
axis along its *body axis* ``b``. With ``n`` circles (``PlannerConfig.footprint_circles``)
the rectangle is cut into ``n`` equal pieces of ``L / n`` by ``W`` along ``b``; circle
``a`` (a = 0..n-1) is centred on piece ``a``, at offset ``s_a b`` from the car's centre,
``s_a = (-1/2 + (a + 1/2) / n) L``, with the radius of the piece's circumcircle,
``r = hypot(L / (2 n), W / 2)``, so the circles cover the rectangle (every point of a
piece is within ``r`` of its centre). Two cars whose every circle pair is at least
``r_i + r_j`` apart cannot overlap; the corrector keeps ``r_i + r_j + footprint_margin``
plus the reachable-set radius.

The body axis is fixed per game (one constant offset per circle, so ``J_ij`` stays smooth
and the rollout stays affine in the actions): the direction of the agent's velocity at
the game's instant when it moves faster than :data:`BODY_MIN_SPEED` (a car points where
it drives), otherwise its lane direction (a car at rest keeps its lane's orientation).
A path agent's velocity is along its path, so its body axis is its path direction. The
simulator's collision metric orients the rectangles by the same rule
(:func:`body_axis`).

``n = 1`` is the point model of the paper: one circle at the centre, and the corrector
keeps the centre distance ``d_safe`` (``safe_distance``), as before footprints existed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["BODY_MIN_SPEED", "agents_cover", "body_axis", "circle_offsets", "circle_radius",
           "cover_pairs"]

FloatArray = NDArray[np.float64]

#: speed above which a car's body axis is its velocity direction [m/s]
BODY_MIN_SPEED = 0.5


def body_axis(velocity: FloatArray, heading: FloatArray,
              min_speed: float = BODY_MIN_SPEED) -> FloatArray:
    """Unit direction of a car's long axis: its velocity's above ``min_speed``, else its
    lane direction ``heading`` (a unit vector)."""
    v = np.asarray(velocity, float).reshape(2)
    speed = math.hypot(float(v[0]), float(v[1]))
    if speed > min_speed:
        return v / speed
    return np.asarray(heading, float).reshape(2).copy()


def circle_offsets(length: float, axis: FloatArray, circles: int) -> FloatArray:
    """Offsets ``(n, 2)`` of the ``n`` cover circles' centres from the car's centre."""
    n = max(1, int(circles))
    s = (-0.5 + (np.arange(n) + 0.5) / n) * float(length)
    out: FloatArray = s[:, None] * np.asarray(axis, float).reshape(1, 2)
    return out


def circle_radius(length: float, width: float, circles: int) -> float:
    """Radius of the ``n`` equal circles that cover an ``L`` by ``W`` rectangle [m]."""
    n = max(1, int(circles))
    return math.hypot(0.5 * float(length) / n, 0.5 * float(width))


def cover_pairs(rel: FloatArray, offs_i: FloatArray, offs_j: FloatArray) -> FloatArray:
    """Centre differences ``rel`` ``(T, *S, 2)`` of pairs ``(i, j)`` turned into their
    circle pairs' ``(T, *S, n^2, 2)``: ``p_i - p_j + o_i,a - o_j,b`` at ``a n + b``, with
    the offsets ``offs_i``, ``offs_j`` ``(*S, n, 2)`` of each pair's two cars."""
    n = offs_i.shape[-2]
    rel_off = offs_i[..., :, None, :] - offs_j[..., None, :, :]  # (*S, n, n, 2)
    out: FloatArray = rel[..., None, :] + rel_off.reshape(*rel_off.shape[:-3], n * n, 2)[None]
    return out


def agents_cover(agents: Sequence[Any], circles: int) -> tuple[FloatArray, FloatArray]:
    """The cover circles of game agents (``AgentState``: ``length``, ``width``,
    ``velocity``, ``heading``) at one instant: offsets ``(N, n, 2)`` along each one's
    :func:`body_axis` and radii ``(N,)`` (read-only)."""
    offs = np.stack([circle_offsets(a.length, body_axis(a.velocity, a.heading), circles)
                     for a in agents])
    radii = np.array([circle_radius(a.length, a.width, circles) for a in agents])
    offs.setflags(write=False)
    radii.setflags(write=False)
    return offs, radii
