"""Plain, ROS-free value types that the message layer converts to and from.

Units are SI (m, m/s, m/s^2, rad, s); positions and velocities are in the world frame.
The constructors only check structure (shapes, types). They accept non-finite numbers on
purpose: checking values is the job of :mod:`pcpg_msgs_py.validate`, at the boundary.
"""

from __future__ import annotations

import dataclasses
import math
import operator
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from .errors import MsgsError

__all__ = [
    "DEFAULT_FRAME",
    "DEFAULT_LENGTH",
    "DEFAULT_WIDTH",
    "EgoCommand",
    "LaneReference",
    "LaneReferences",
    "Observation",
    "PredictionData",
    "Snapshot",
]

DEFAULT_FRAME = "map"
"""World frame of every position, velocity and acceleration."""
DEFAULT_LENGTH = 4.4
"""Vehicle length [m] assumed when a message does not carry it (same as the core)."""
DEFAULT_WIDTH = 1.8
"""Vehicle width [m] assumed when a message does not carry it (same as the core)."""

FloatArray = npt.NDArray[np.float64]
_NDIM = 3  # (T, N, 2)


def _pair(name: str, value: Sequence[float]) -> tuple[float, float]:
    try:
        x, y = value
        return (float(x), float(y))
    except (TypeError, ValueError):
        msg = f"{name} must be a pair of numbers (x, y), got {value!r}."
        raise MsgsError(msg) from None


@dataclasses.dataclass(frozen=True, slots=True)
class Observation:
    """One agent's observed state at one instant.

    ``yaw`` [rad] is None when the source does not provide an orientation. ``length`` and
    ``width`` [m] default to :data:`DEFAULT_LENGTH` and :data:`DEFAULT_WIDTH`.
    """

    agent_id: str
    stamp: float  #: [s]
    position: tuple[float, float]  #: (x, y) [m]
    velocity: tuple[float, float]  #: (vx, vy) [m/s]
    yaw: float | None = None  #: [rad]
    length: float = DEFAULT_LENGTH  #: [m]
    width: float = DEFAULT_WIDTH  #: [m]
    frame_id: str = DEFAULT_FRAME

    def __post_init__(self) -> None:
        for name in ("agent_id", "frame_id"):  # callers need not honour the annotations
            text: object = getattr(self, name)
            if not isinstance(text, str):
                msg = f"{name} must be a string, got {text!r}."
                raise MsgsError(msg)
        object.__setattr__(self, "position", _pair("position", self.position))
        object.__setattr__(self, "velocity", _pair("velocity", self.velocity))
        for name in ("stamp", "length", "width") + (() if self.yaw is None else ("yaw",)):
            value = getattr(self, name)
            try:
                object.__setattr__(self, name, float(value))
            except (TypeError, ValueError):
                msg = f"{name} must be a number, got {value!r}."
                raise MsgsError(msg) from None


@dataclasses.dataclass(frozen=True, slots=True)
class Snapshot:
    """Everything observed at one stamp: the ego and the other agents, sorted by id."""

    stamp: float  #: [s]
    ego: Observation | None
    agents: tuple[Observation, ...] = ()

    def __post_init__(self) -> None:
        ordered = tuple(sorted(self.agents, key=operator.attrgetter("agent_id")))
        object.__setattr__(self, "agents", ordered)

    @property
    def ids(self) -> tuple[str, ...]:
        """Agent ids, ego first (when present), then the others sorted."""
        head = () if self.ego is None else (self.ego.agent_id,)
        return head + tuple(a.agent_id for a in self.agents)


@dataclasses.dataclass(frozen=True, slots=True)
class EgoCommand:
    """The ego's commanded world-frame acceleration, stamped with the tick it answers."""

    stamp: float  #: [s]
    acceleration: tuple[float, float]  #: (ax, ay) [m/s^2]

    def __post_init__(self) -> None:
        object.__setattr__(self, "acceleration", _pair("acceleration", self.acceleration))
        object.__setattr__(self, "stamp", float(self.stamp))


def _frozen_array(name: str, value: npt.ArrayLike, shape: tuple[int, int]) -> FloatArray:
    array = np.array(value, dtype=np.float64)  # a private copy
    if array.ndim != _NDIM or array.shape[1:] != (shape[1], 2) or array.shape[0] != shape[0]:
        msg = f"{name} must have shape (T, N, 2) = ({shape[0]}, {shape[1]}, 2), got {array.shape}."
        raise MsgsError(msg)
    array.flags.writeable = False
    return array


@dataclasses.dataclass(frozen=True, eq=False, slots=True)
class PredictionData:
    """A joint trajectory of N agents over T steps, from the stamp ``stamp`` = t.

    ``ids[0]`` is the ego. Step k (0-based) is the state at t + (k+1)*dt: ``positions[k]``
    [m] and ``velocities[k]`` [m/s] are that state, ``accelerations[k]`` [m/s^2] is the
    piecewise-constant control held from t + k*dt to t + (k+1)*dt that leads to it (so
    ``accelerations[0]`` is the action applied at t). Arrays are read-only copies.
    """

    stamp: float  #: t [s]
    ids: tuple[str, ...]
    dt: float  #: step [s]
    positions: FloatArray  #: (T, N, 2)
    velocities: FloatArray  #: (T, N, 2)
    accelerations: FloatArray  #: (T, N, 2)

    def __post_init__(self) -> None:
        ids = tuple(self.ids)
        if len(set(ids)) != len(ids) or not all(isinstance(i, str) and i for i in ids):
            msg = f"ids must be distinct non-empty strings, got {ids!r}."
            raise MsgsError(msg)
        if not float(self.dt) > 0.0:
            msg = f"dt must be a positive number of seconds, got {self.dt!r}."
            raise MsgsError(msg)
        object.__setattr__(self, "ids", ids)
        object.__setattr__(self, "dt", float(self.dt))
        object.__setattr__(self, "stamp", float(self.stamp))
        steps = np.shape(self.positions)[0] if np.ndim(self.positions) == _NDIM else -1
        for name in ("positions", "velocities", "accelerations"):
            array = _frozen_array(name, getattr(self, name), (steps, len(ids)))
            object.__setattr__(self, name, array)

    @property
    def steps(self) -> int:
        """T, the number of predicted steps."""
        return int(self.positions.shape[0])

    def same_as(self, other: PredictionData) -> bool:
        """Return True when both hold the same values (NaN equal to NaN)."""
        return (
            self.stamp == other.stamp
            and self.ids == other.ids
            and self.dt == other.dt
            and all(
                np.array_equal(getattr(self, n), getattr(other, n), equal_nan=True)
                for n in ("positions", "velocities", "accelerations")
            )
        )


@dataclasses.dataclass(frozen=True, slots=True)
class LaneReference:
    """One agent's lane reference: a line (a point on it and the yaw quaternion of its
    direction, as the message carries them) and the desired speed along it (NaN: keep
    the current one); or, with two or more ``polyline`` vertices, its centreline as a
    polyline (``point`` its first vertex), the ``offset`` of the line it keeps (to the
    left) and its corridor's road edges, ``left`` and ``right``, the distances from the
    centreline at each vertex (empty, or a value <= 0 or NaN at the first vertex: no
    edge on that side). What the planner is told of the agent besides its lane (each
    NaN or empty: keep what is in force): its footprint ``length`` and ``width`` [m] (in
    place of the observation's), its aggressiveness ``theta`` (eq. 34) and its ``model``
    (``"planar"`` or ``"path"``), as the planner library's ``PCPGPlanner.set_agent``
    takes them (this package names no other pcpg package). Values are not checked here (see
    :func:`pcpg_msgs_py.validate.check_lane_references`)."""

    agent_id: str
    point: tuple[float, float]  #: (x, y) [m] in the frame of the odometry
    orientation: tuple[float, float, float, float]  #: quaternion (x, y, z, w)
    speed: float = math.nan  #: [m/s, planning-frame units]; NaN: keep the current one
    polyline: tuple[tuple[float, float], ...] = ()  #: centreline vertices [m]; () a line
    offset: float = 0.0  #: [m] of the kept line from the centreline, to the left
    left: tuple[float, ...] = ()  #: [m] per vertex, left edge from the centreline
    right: tuple[float, ...] = ()  #: [m] per vertex, right edge from the centreline
    length: float = math.nan  #: [m] the agent's footprint length; NaN: keep
    width: float = math.nan  #: [m] the agent's footprint width; NaN: keep
    theta: float = math.nan  #: its aggressiveness (eq. 34); NaN: keep
    model: str = ""  #: "planar" or "path"; "": keep (anything else is refused)

    @property
    def has_properties(self) -> bool:
        """Whether it tells the planner anything of the agent besides lane and speed."""
        return bool(self.model) or not all(
            math.isnan(v) for v in (self.length, self.width, self.theta))

    @classmethod
    def along(cls, agent_id: str, point: Sequence[float], direction: Sequence[float],
              speed: float = math.nan) -> LaneReference:
        """The reference through ``point`` along ``direction`` (any length but 0)."""
        yaw = math.atan2(float(direction[1]), float(direction[0]))
        return cls(agent_id, (float(point[0]), float(point[1])),
                   (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)), float(speed))

    @property
    def yaw(self) -> float:
        """The direction of the line [rad] (the quaternion's yaw)."""
        qx, qy, qz, qw = self.orientation
        return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


@dataclasses.dataclass(frozen=True, slots=True)
class LaneReferences:
    """The lane references that apply from ``stamp`` on (``pcpg/lane_references``)."""

    stamp: float  #: [s] the first tick they apply to
    references: tuple[LaneReference, ...]
    frame_id: str = DEFAULT_FRAME

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(r.agent_id for r in self.references)

    def get(self, agent_id: str) -> LaneReference | None:
        """The reference of ``agent_id`` (None: it has none here)."""
        return next((r for r in self.references if r.agent_id == agent_id), None)
