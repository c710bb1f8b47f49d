"""Input checks at the boundary: a bad observation is dropped with a counted reason.

Nothing here raises on bad *values*; :func:`check_observation` returns a reason code that
the caller counts in a :class:`DropCounter` and reports in diagnostics, and
:func:`check_lane_references` returns the reason (and the agent) a whole
``pcpg/lane_references`` message must be dropped for.
"""

from __future__ import annotations

import itertools
import math
from collections import Counter
from collections.abc import Iterable
from typing import Final

from .types import LaneReference, LaneReferences, Observation

__all__ = [
    "ID_CHARACTERS",
    "LANE_REFERENCE_REASONS",
    "MAX_ID_LENGTH",
    "REASONS",
    "DropCounter",
    "check_id",
    "check_lane_references",
    "check_observation",
    "shown_id",
]

MAX_STAMP: Final = float(2**31 - 1)
"""Largest stamp [s] builtin_interfaces/Time can carry."""

MAX_ID_LENGTH: Final = 64
"""Longest agent id [characters] a message may carry (a tf frame id or a tracker's number
is far shorter; an id is a key of every per-agent table, a joint name of every
trajectory and a word of the logs, so its length is bounded)."""
ID_CHARACTERS: Final = frozenset(
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-./")
"""The characters an agent id may hold: ASCII letters, digits and ``_ - . /`` (the
characters of tf frame ids and ROS names, with the dot and the dash of tracker ids)."""

REASONS: Final = (
    "empty_id",
    "bad_id",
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


def check_id(agent_id: str) -> str | None:
    """``empty_id`` for a blank id, ``bad_id`` for one longer than :data:`MAX_ID_LENGTH`
    or with a character outside :data:`ID_CHARACTERS`, else None."""
    if not agent_id.strip():
        return "empty_id"
    if len(agent_id) > MAX_ID_LENGTH or not ID_CHARACTERS.issuperset(agent_id):
        return "bad_id"
    return None


def shown_id(agent_id: str) -> str:
    """``agent_id`` as a log line shows it: quoted, cut to :data:`MAX_ID_LENGTH` characters
    (with its full length named) so a hostile id cannot flood the log."""
    if len(agent_id) <= MAX_ID_LENGTH:
        return repr(agent_id)
    return f"{agent_id[:MAX_ID_LENGTH]!r}... ({len(agent_id)} characters)"


def check_observation(
    obs: Observation,
    *,
    last_stamp: float | None,
    known_frames: Iterable[str] = ("map", "odom", ""),
    max_abs_position: float = 1e5,
    max_speed: float = 100.0,
) -> str | None:
    """Return why ``obs`` must be dropped, or None when it is acceptable.

    Reasons, tested in this order: ``empty_id`` (blank agent id), ``bad_id`` (an id
    longer than :data:`MAX_ID_LENGTH` or with characters outside :data:`ID_CHARACTERS`,
    see :func:`check_id`), ``non_finite`` (NaN or
    inf in stamp, position, velocity, yaw, length or width), ``absurd_stamp`` (outside
    [0, 2**31) s), ``absurd_position`` (|x| or |y| > ``max_abs_position`` m),
    ``absurd_speed`` (speed > ``max_speed`` m/s), ``bad_size`` (length or width <= 0),
    ``unknown_frame`` (frame_id not in ``known_frames``), ``stale_stamp`` (older than
    ``last_stamp``, the newest stamp the caller already consumed; None: no such stamp).
    """
    bad = check_id(obs.agent_id)
    if bad is not None:
        return bad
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


LANE_REFERENCE_REASONS: Final = (
    "absurd_stamp",
    "unknown_frame",
    "empty_id",
    "bad_id",
    "duplicate_id",
    "non_finite",
    "bad_rotation",
    "absurd_position",
    "absurd_speed",
    "bad_polyline",
    "bad_corridor",
)
"""Reason codes of :func:`check_lane_references`, in the order they are tested."""
ROTATION_TOLERANCE: Final = 1e-3
"""How far a reference's quaternion may be from a unit rotation about z (norm, x, y)."""
MIN_SEGMENT: Final = 1e-3
"""Shortest segment [m] of a lane polyline (two vertices closer than this are a repeat)."""


def check_lane_references(
    refs: LaneReferences,
    *,
    known_frames: Iterable[str] = ("map", "odom", ""),
    max_abs_position: float = 1e5,
    max_speed: float = 100.0,
) -> tuple[str, str] | None:
    """Return (reason, agent id) why the message ``refs`` must be dropped as a whole (the
    id is "" for a reason of the message, not of one agent), or None when it is usable.

    A message is all or nothing: applying part of a behaviour layer's decision would
    pose a game nobody asked for. Reasons, tested in this order: ``absurd_stamp`` (not
    finite or outside [0, 2**31) s), ``unknown_frame`` (frame_id not in
    ``known_frames``), then per agent: ``empty_id``, ``bad_id`` (:func:`check_id`),
    ``duplicate_id`` (an id twice),
    ``non_finite`` (NaN or inf in the point or the quaternion, or an infinite speed; a
    NaN speed means "keep the current one"), ``bad_rotation`` (the quaternion is not a
    unit rotation about z to :data:`ROTATION_TOLERANCE`: zero, not normalised, or tilted
    out of the plane), ``absurd_position`` (|x| or |y| > ``max_abs_position`` m),
    ``absurd_speed`` (speed < 0 or > ``max_speed``), then of a polyline (several points):
    ``non_finite``, ``absurd_position`` (a vertex or the offset), ``bad_polyline`` (two
    consecutive vertices closer than :data:`MIN_SEGMENT`, or edge lists of another
    length), ``bad_corridor`` (an edge given at the first vertex that is not positive at
    every vertex), then of what the message tells of the agent: ``bad_agent`` (a
    footprint length or width not in (0, :data:`MAX_FOOTPRINT`] m, a theta not in
    [:data:`THETA_RANGE`], or a model code that is none of the contract's).
    """
    if not (_finite(refs.stamp) and 0.0 <= refs.stamp <= MAX_STAMP):
        return "absurd_stamp", ""
    if refs.frame_id not in tuple(known_frames):
        return "unknown_frame", ""
    seen: set[str] = set()
    for ref in refs.references:
        bad = check_id(ref.agent_id)
        if bad is not None:
            return bad, ref.agent_id[:MAX_ID_LENGTH]
        if ref.agent_id in seen:
            return "duplicate_id", ref.agent_id
        seen.add(ref.agent_id)
        if not _finite(*ref.point, *ref.orientation) or math.isinf(ref.speed):
            return "non_finite", ref.agent_id
        qx, qy, qz, qw = ref.orientation
        if (abs(math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw) - 1.0) > ROTATION_TOLERANCE
                or max(abs(qx), abs(qy)) > ROTATION_TOLERANCE):
            return "bad_rotation", ref.agent_id
        if max(abs(ref.point[0]), abs(ref.point[1])) > max_abs_position:
            return "absurd_position", ref.agent_id
        if not math.isnan(ref.speed) and not 0.0 <= ref.speed <= max_speed:
            return "absurd_speed", ref.agent_id
        bad = _check_polyline(ref, max_abs_position)
        if bad is not None:
            return bad, ref.agent_id
        if not _agent_ok(ref):
            return "bad_agent", ref.agent_id
    return None


#: [m] the largest footprint length or width a lane reference may tell of an agent
MAX_FOOTPRINT = 50.0
#: the theta a lane reference may tell of an agent (``assumed_theta``'s range)
THETA_RANGE = (1e-3, 1e3)


def _agent_ok(ref: LaneReference) -> bool:
    """Whether what ``ref`` tells of its agent (NaN: nothing) is usable."""
    sizes = [v for v in (ref.length, ref.width) if not math.isnan(v)]
    if not all(0.0 < v <= MAX_FOOTPRINT for v in sizes):
        return False
    if not math.isnan(ref.theta) and not THETA_RANGE[0] <= ref.theta <= THETA_RANGE[1]:
        return False
    return ref.model in ("", "planar", "path")


def _check_polyline(ref: LaneReference, max_abs_position: float) -> str | None:
    """Why a lane reference's polyline and corridor are unusable (None: usable)."""
    if not ref.polyline:
        return None
    flat = [c for p in ref.polyline for c in p]
    if (not _finite(*flat, ref.offset)
            or any(math.isinf(v) for v in (*ref.left, *ref.right))):
        return "non_finite"
    if max(abs(c) for c in flat) > max_abs_position or abs(ref.offset) > max_abs_position:
        return "absurd_position"
    for (x0, y0), (x1, y1) in itertools.pairwise(ref.polyline):
        if math.hypot(x1 - x0, y1 - y0) < MIN_SEGMENT:
            return "bad_polyline"
    for side in (ref.left, ref.right):
        if side and len(side) != len(ref.polyline):
            return "bad_polyline"
        if side and side[0] > 0.0 and not all(v > 0.0 for v in side):
            return "bad_corridor"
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
