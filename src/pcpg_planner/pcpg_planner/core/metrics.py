"""Run metrics: collisions judged along each step's motion, and eqs. 39-41.

Between two samples every agent moves on a straight line at its velocity of the earlier
sample (eq. 33: ``X(t+1) = X(t) + v(t) dt``), so the exact minimum distance between two
agents over a step is the minimum over ``s in [0, 1]`` of a linear relative motion.
Vehicles closing at 10 m/s move 5 m per 0.5 s step: a check at the samples only misses
most crossings.
"""

from __future__ import annotations

import numpy as np

from .game import FloatArray

__all__ = [
    "heading_deviation_deg",
    "pairwise_min_distance",
    "paper_average",
    "segment_min_distance",
    "speed_deviation",
]


def segment_min_distance(a0: FloatArray, a1: FloatArray, b0: FloatArray,
                         b1: FloatArray) -> FloatArray:
    """Minimum distance between two points moving linearly from a0->a1 and b0->b1.

    Arrays ``(..., 2)``; returns ``(...)``.
    """
    r0 = np.asarray(a0, float) - np.asarray(b0, float)
    dr = (np.asarray(a1, float) - np.asarray(b1, float)) - r0
    den = np.einsum("...d,...d->...", dr, dr)
    num = -np.einsum("...d,...d->...", r0, dr)
    s = np.where(den > 1e-15, np.clip(num / np.where(den > 1e-15, den, 1.0), 0.0, 1.0), 0.0)
    closest = r0 + s[..., None] * dr
    out: FloatArray = np.sqrt(np.einsum("...d,...d->...", closest, closest))
    return out


def pairwise_min_distance(track_a: FloatArray, track_b: FloatArray) -> FloatArray:
    """Per-step exact minimum distance of two sampled tracks ``(n+1, 2)``: ``(n,)``."""
    return segment_min_distance(track_a[:-1], track_a[1:], track_b[:-1], track_b[1:])


def speed_deviation(velocities: FloatArray, heading: FloatArray, desired: float) -> FloatArray:
    """|v.u - v_d| per sample (eq. 40, absolute as in DESIGN.md section 7) [m/s]."""
    out: FloatArray = np.abs(np.asarray(velocities, float) @ np.asarray(heading, float)
                             - desired)
    return out


def heading_deviation_deg(velocities: FloatArray, heading: FloatArray) -> FloatArray:
    """|phi - phi_d| per sample (eq. 41, absolute) [deg], phi the velocity direction."""
    v = np.asarray(velocities, float)
    h = np.asarray(heading, float)
    ang = np.arctan2(h[0] * v[:, 1] - h[1] * v[:, 0], v @ h)
    out: FloatArray = np.degrees(np.abs(ang))
    return out


def paper_average(samples: FloatArray) -> float:
    """Eqs. 39/41 average: sum over t = 0..t_f divided by t_f (as the paper writes it)."""
    samples = np.asarray(samples, float)
    tf = max(len(samples) - 1, 1)
    return float(samples.sum() / tf)
