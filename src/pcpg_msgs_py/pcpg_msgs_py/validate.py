"""Input checks at the boundary: a bad observation is dropped with a counted reason.

Nothing here raises on bad *values*; :func:`check_observation` returns a reason code that
the caller counts in a :class:`DropCounter` and reports in diagnostics.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable
from typing import Final

from .types import Observation

__all__ = ["REASONS", "DropCounter", "check_observation"]

MAX_STAMP: Final = float(2**31 - 1)
"""Largest stamp [s] builtin_interfaces/Time can carry."""

REASONS: Final = (
    "empty_id",
    "non_finite",
    "absurd_stamp",
    "absurd_position",
    "absurd_speed",
    "bad_size",
    "unknown_frame",
    "stale_stamp",
)
"""Reason codes of :func:`check_observation`, in the order they are tested."""


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


def check_observation(
    obs: Observation,
    *,
    last_stamp: float | None,
    known_frames: Iterable[str] = ("map", "odom", ""),
    max_abs_position: float = 1e5,
    max_speed: float = 100.0,
) -> str | None:
    """Return why ``obs`` must be dropped, or None when it is acceptable.

    Reasons, tested in this order: ``empty_id`` (blank agent id), ``non_finite`` (NaN or
    inf in stamp, position, velocity, yaw, length or width), ``absurd_stamp`` (outside
    [0, 2**31) s), ``absurd_position`` (|x| or |y| > ``max_abs_position`` m),
    ``absurd_speed`` (speed > ``max_speed`` m/s), ``bad_size`` (length or width <= 0),
    ``unknown_frame`` (frame_id not in ``known_frames``), ``stale_stamp`` (older than
    ``last_stamp``, the newest stamp the caller already consumed; None: no such stamp).
    """
    if not obs.agent_id.strip():
        return "empty_id"
    yaw = 0.0 if obs.yaw is None else obs.yaw
    if not _finite(obs.stamp, *obs.position, *obs.velocity, yaw, obs.length, obs.width):
        return "non_finite"
    if not 0.0 <= obs.stamp <= MAX_STAMP:
        return "absurd_stamp"
    if max(abs(obs.position[0]), abs(obs.position[1])) > max_abs_position:
        return "absurd_position"
    if math.hypot(*obs.velocity) > max_speed:
        return "absurd_speed"
    if obs.length <= 0.0 or obs.width <= 0.0:
        return "bad_size"
    if obs.frame_id not in tuple(known_frames):
        return "unknown_frame"
    if last_stamp is not None and obs.stamp < last_stamp:
        return "stale_stamp"
    return None


class DropCounter:
    """Counts dropped inputs by reason, for diagnostics (``{reason: count}``)."""

    def __init__(self) -> None:
        self._counts: Counter[str] = Counter()

    def add(self, reason: str, count: int = 1) -> None:
        """Count ``count`` drops for ``reason``."""
        self._counts[reason] += count

    @property
    def counts(self) -> dict[str, int]:
        """A copy of the counts, sorted by reason."""
        return dict(sorted(self._counts.items()))

    @property
    def total(self) -> int:
        """All drops counted so far."""
        return sum(self._counts.values())

    def __getitem__(self, reason: str) -> int:
        return self._counts[reason]

    def clear(self) -> None:
        """Forget all counts."""
        self._counts.clear()

    def __repr__(self) -> str:
        return f"DropCounter({self.counts})"
