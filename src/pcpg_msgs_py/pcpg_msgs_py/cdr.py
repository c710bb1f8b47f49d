"""The per-tick messages as serialized CDR bytes, written and read without rclpy objects.

Building an rclpy message costs a Python object and a checked property setter per field,
and publishing it converts every object again in C; a raw subscription gets the bytes
and rclpy's deserializer would build the objects back. For the messages of every tick
(``/clock``, the odometry, ``pcpg/prediction`` and ``pcpg/corrected_prediction``,
``ego/cmd_accel``, ``diagnostics``) the nodes write the bytes here instead (a publisher
takes them as they are) and read them with raw subscriptions: a few ``struct`` calls per
message. The bytes are the same message: :func:`rclpy.serialization.deserialize_message`
of them equals what :mod:`pcpg_msgs_py.convert` builds from the same values, and the
readers return what the ``from_*`` readers of :mod:`~pcpg_msgs_py.convert` return for
the deserialized message (tests/msgs/test_cdr.py checks both). Only the padding bytes
may differ: these are zero, rmw's are whatever was in its buffer.

The layout is plain CDR, little endian (encapsulation ``00 01 00 00``), as the ROS 2
middleware writes it: primitives aligned to their size relative to the first byte after
the 4-byte encapsulation header, strings as a uint32 length (with the terminating NUL)
and their UTF-8 bytes and NUL, sequences as a uint32 count and their elements. A reader
given another encapsulation (big-endian CDR) goes through rclpy's deserializer.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .diagnostics import Level, StatusTuple, value_text
from .errors import MsgsError
from .stamps import NS_PER_S, ns_to_seconds, seconds_to_ns
from .types import (
    DEFAULT_FRAME,
    DEFAULT_LENGTH,
    DEFAULT_WIDTH,
    EgoCommand,
    Observation,
    PredictionData,
)

__all__ = [
    "accel_cdr",
    "accel_from_cdr",
    "cdr_stamp",
    "clock_cdr",
    "diagnostics_cdr",
    "diagnostics_from_cdr",
    "odometry_cdr",
    "odometry_from_cdr",
    "trajectory_cdr",
    "trajectory_from_cdr",
]

YAW_UNKNOWN_INDEX = 35
"""Index of the yaw variance in ``pose.covariance``; -1 there means yaw not provided."""
SPACING_TOLERANCE_NS = 1000
"""How far [ns] a trajectory point may sit from (k+1) dt."""
_ENCAPSULATION = b"\x00\x01\x00\x00"  # plain CDR, little endian, no options
_CDR_LE = b"\x00\x01"
_INT32_MAX = 2**31 - 1
_TIME = struct.Struct("<iI")
_U32 = struct.Struct("<I")
_ODOM_TAIL = struct.Struct("<7d36d6d36d")  # pose (position, orientation), its covariance,
# twist (linear, angular), its covariance: the doubles that follow the two strings
_ACCEL = struct.Struct("<6d")
_ZEROS_36 = (0.0,) * 36
_YAW_UNKNOWN_COV = (0.0,) * YAW_UNKNOWN_INDEX + (-1.0,)
_LEVELS = tuple(Level)


# -- writing --------------------------------------------------------------------------------
def _align(buf: bytearray, n: int) -> None:
    pad = -(len(buf) - 4) % n
    if pad:
        buf += bytes(pad)


def _string(buf: bytearray, text: str) -> None:
    raw = text.encode("utf8")
    _align(buf, 4)
    buf += _U32.pack(len(raw) + 1)
    buf += raw
    buf += b"\x00"


def _count(buf: bytearray, n: int) -> None:
    _align(buf, 4)
    buf += _U32.pack(n)


def _header(stamp: float, frame_id: str) -> bytearray:
    """The encapsulation and a std_msgs/Header of ``stamp`` [s] (>= 0, as to_time)."""
    sec, nanosec = divmod(seconds_to_ns(stamp), NS_PER_S)
    if not 0 <= sec <= _INT32_MAX:
        raise MsgsError(f"The stamp {stamp!r} s is outside builtin_interfaces/Time's range "
                        f"[0, {_INT32_MAX}] s; ROS time cannot be negative.")
    buf = bytearray(_ENCAPSULATION)
    buf += _TIME.pack(sec, nanosec)
    _string(buf, frame_id)
    return buf


def clock_cdr(seconds: float) -> bytes:
    """rosgraph_msgs/Clock of sim time ``seconds``, serialized (as ``to_clock``)."""
    sec, nanosec = divmod(seconds_to_ns(seconds), NS_PER_S)
    if not 0 <= sec <= _INT32_MAX:
        raise MsgsError(f"The clock {seconds!r} s is outside builtin_interfaces/Time's range.")
    return _ENCAPSULATION + _TIME.pack(sec, nanosec)


def odometry_cdr(obs: Observation) -> bytes:
    """nav_msgs/Odometry of ``obs``, serialized (as ``to_odometry``: world-frame twist,
    unknown yaw as the identity quaternion with yaw variance -1)."""
    buf = _header(obs.stamp, obs.frame_id)
    _string(buf, obs.agent_id)
    _align(buf, 8)
    if obs.yaw is None:
        qz, qw, cov = 0.0, 1.0, _YAW_UNKNOWN_COV
    else:
        qz, qw, cov = math.sin(0.5 * obs.yaw), math.cos(0.5 * obs.yaw), _ZEROS_36
    buf += _ODOM_TAIL.pack(obs.position[0], obs.position[1], 0.0, 0.0, 0.0, qz, qw, *cov,
                           obs.velocity[0], obs.velocity[1], 0.0, 0.0, 0.0, 0.0, *_ZEROS_36)
    return bytes(buf)


def accel_cdr(cmd: EgoCommand, *, frame_id: str = DEFAULT_FRAME) -> bytes:
    """geometry_msgs/AccelStamped of the ego command, serialized (as ``to_accel``)."""
    buf = _header(cmd.stamp, frame_id)
    _align(buf, 8)
    buf += _ACCEL.pack(cmd.acceleration[0], cmd.acceleration[1], 0.0, 0.0, 0.0, 0.0)
    return bytes(buf)


def trajectory_cdr(pred: PredictionData, *, frame_id: str = DEFAULT_FRAME) -> bytes:
    """trajectory_msgs/MultiDOFJointTrajectory of ``pred``, serialized (as
    ``to_trajectory``: identity rotations, zero angular parts)."""
    steps, n = pred.steps, len(pred.ids)
    buf = _header(pred.stamp, frame_id)
    _count(buf, n)
    for name in pred.ids:
        _string(buf, name)
    _count(buf, steps)
    transforms = np.zeros((steps, n, 7), "<f8")
    transforms[:, :, :2] = pred.positions
    transforms[:, :, 6] = 1.0
    velocities = np.zeros((steps, n, 6), "<f8")
    velocities[:, :, :2] = pred.velocities
    accelerations = np.zeros((steps, n, 6), "<f8")
    accelerations[:, :, :2] = pred.accelerations
    dt_ns = seconds_to_ns(pred.dt)
    for k in range(steps):
        for block in (transforms[k], velocities[k], accelerations[k]):
            _count(buf, n)
            if n:
                _align(buf, 8)
                buf += block.tobytes()
        sec, nanosec = divmod((k + 1) * dt_ns, NS_PER_S)
        if sec > _INT32_MAX:
            raise MsgsError(f"The duration {(k + 1) * dt_ns} ns is outside "
                            "builtin_interfaces/Duration's range.")
        _align(buf, 4)
        buf += _TIME.pack(sec, nanosec)
    return bytes(buf)


def diagnostics_cdr(stamp: float, statuses: Sequence[StatusTuple], *,
                    hardware_id: str = "pcpg") -> bytes:
    """diagnostic_msgs/DiagnosticArray of ``(name, level, message, {key: value})`` tuples,
    serialized (as ``make_diagnostics``: the same level check and value texts)."""
    buf = _header(stamp, "")
    _count(buf, len(statuses))
    for name, level, message, values in statuses:
        try:
            byte = _LEVELS.index(Level(level))
        except ValueError:
            allowed = [x.value for x in Level]
            raise MsgsError(f"Diagnostic level {level!r} of {name!r} is not one of "
                            f"{allowed}.") from None
        buf.append(byte)
        _string(buf, name)
        _string(buf, message)
        _string(buf, hardware_id)
        _count(buf, len(values))
        for k, v in values.items():
            _string(buf, str(k))
            _string(buf, value_text(v))
    return bytes(buf)


# -- reading --------------------------------------------------------------------------------
class _Reader:
    """A cursor over the CDR body (the bytes after the encapsulation header)."""

    __slots__ = ("body", "off", "what")

    def __init__(self, body: memoryview, what: str) -> None:
        self.body, self.off, self.what = body, 0, what

    def _need(self, n: int) -> None:
        if self.off + n > len(self.body):
            raise MsgsError(f"Unreadable {self.what} CDR: it ends at byte {len(self.body)}, "
                            f"{n} more needed at byte {self.off}.")

    def align(self, n: int) -> None:
        self.off += -self.off % n

    def unpack(self, fmt: struct.Struct, align: int) -> tuple[Any, ...]:
        self.align(align)
        self._need(fmt.size)
        out = fmt.unpack_from(self.body, self.off)
        self.off += fmt.size
        return out

    def count(self) -> int:
        (n,) = self.unpack(_U32, 4)
        return int(n)

    def string(self) -> str:
        n = self.count()
        self._need(n)
        if n < 1 or self.body[self.off + n - 1] != 0:
            raise MsgsError(f"Bad CDR string of length {n} at byte {self.off} of a "
                            f"{self.what}.")
        try:
            text = bytes(self.body[self.off:self.off + n - 1]).decode("utf8")
        except UnicodeDecodeError as exc:
            raise MsgsError(f"Unreadable {self.what} CDR: {exc}") from exc
        self.off += n
        return text

    def doubles(self, n: int) -> np.ndarray:
        if n == 0:
            return np.zeros(0)
        self.align(8)
        self._need(8 * n)
        out = np.frombuffer(self.body, "<f8", n, self.off)
        self.off += 8 * n
        return out

    def stamp_ns(self) -> int:
        sec, nanosec = self.unpack(_TIME, 4)
        return int(sec) * NS_PER_S + int(nanosec)


def _body(data: bytes | bytearray | memoryview, what: str) -> memoryview | None:
    """The CDR body of little-endian ``data``; None for another encapsulation."""
    view = memoryview(data).cast("B")
    if len(view) < 4:
        raise MsgsError(f"{what} of {len(view)} bytes: too short for CDR.")
    return view[4:] if bytes(view[:2]) == _CDR_LE else None


def _deserialized(data: bytes | bytearray | memoryview, msg_type: Any, what: str) -> Any:
    from rclpy.serialization import deserialize_message

    try:
        return deserialize_message(bytes(data), msg_type)
    except Exception as exc:  # rclpy raises assorted errors
        raise MsgsError(f"Unreadable {what}: {exc}") from exc


def cdr_stamp(data: bytes | bytearray | memoryview) -> float:
    """The ``header.stamp`` [s] of a serialized message that begins with a std_msgs/Header
    (Odometry, AccelStamped, MultiDOFJointTrajectory, DiagnosticArray), little endian."""
    body = _body(data, "message")
    if body is None:
        raise MsgsError("The message is not little-endian CDR: its stamp is not read here.")
    return ns_to_seconds(_Reader(body, "message").stamp_ns())


def odometry_from_cdr(
    data: bytes | bytearray | memoryview,
    *,
    sizes: Mapping[str, tuple[float, float]] | None = None,
) -> Observation:
    """Return a serialized nav_msgs/Odometry (as a raw subscription gets it) as an
    Observation, the same as ``from_odometry(deserialize_message(data, Odometry))``.

    Reads only the fields an Observation needs, straight from the bytes (about 15 times
    cheaper per message than building the rclpy message: a node that takes 50 agents at
    10 Hz spends its time in message objects otherwise). Truncated or malformed bytes
    raise :class:`MsgsError`.
    """
    body = _body(data, "Odometry")
    if body is None:
        from nav_msgs.msg import Odometry

        from .convert import from_odometry

        return from_odometry(_deserialized(data, Odometry, "Odometry"), sizes=sizes)
    r = _Reader(body, "Odometry")
    ns = r.stamp_ns()
    frame_id = r.string()
    child = r.string()
    vals = r.unpack(_ODOM_TAIL, 8)
    qx, qy, qz, qw = vals[3:7]
    yaw = None
    if not (vals[7 + YAW_UNKNOWN_INDEX] < 0.0 or qx == qy == qz == qw == 0.0):
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    length, width = (sizes or {}).get(child, (DEFAULT_LENGTH, DEFAULT_WIDTH))
    return Observation(agent_id=child, stamp=ns_to_seconds(ns), position=(vals[0], vals[1]),
                       velocity=(vals[43], vals[44]), yaw=yaw, length=length, width=width,
                       frame_id=frame_id)


def accel_from_cdr(data: bytes | bytearray | memoryview) -> EgoCommand:
    """A serialized geometry_msgs/AccelStamped as an EgoCommand (as ``from_accel``)."""
    body = _body(data, "AccelStamped")
    if body is None:
        from geometry_msgs.msg import AccelStamped

        from .convert import from_accel

        return from_accel(_deserialized(data, AccelStamped, "AccelStamped"))
    r = _Reader(body, "AccelStamped")
    ns = r.stamp_ns()
    r.string()  # frame_id
    ax, ay, *_ = r.unpack(_ACCEL, 8)
    return EgoCommand(ns_to_seconds(ns), (ax, ay))


def _xy(r: _Reader, n: int, width: int, what: str, k: int) -> np.ndarray:
    """The x, y of one point's ``what`` (``width`` doubles each); NaN when absent."""
    m = r.count()
    if m == 0:  # velocities and accelerations are optional in trajectory_msgs
        return np.full((n, 2), math.nan)
    if m != n:
        raise MsgsError(f"Point {k} has {m} {what} for {n} joint names.")
    return r.doubles(m * width).reshape(m, width)[:, :2]


def trajectory_from_cdr(data: bytes | bytearray | memoryview) -> PredictionData | None:
    """A serialized trajectory_msgs/MultiDOFJointTrajectory as PredictionData (as
    ``from_trajectory``, with the same checks and errors), or None when it has no points
    (the predictor's "no prediction" message)."""
    body = _body(data, "MultiDOFJointTrajectory")
    if body is None:
        from trajectory_msgs.msg import MultiDOFJointTrajectory

        from .convert import from_trajectory

        msg = _deserialized(data, MultiDOFJointTrajectory, "MultiDOFJointTrajectory")
        return from_trajectory(msg) if msg.points else None
    r = _Reader(body, "MultiDOFJointTrajectory")
    stamp_ns = r.stamp_ns()
    r.string()  # frame_id
    names = tuple(r.string() for _ in range(r.count()))
    steps = r.count()
    if steps == 0:
        return None
    n = len(names)
    positions = np.empty((steps, n, 2))
    velocities = np.empty((steps, n, 2))
    accelerations = np.empty((steps, n, 2))
    dt_ns = 0
    for k in range(steps):
        positions[k] = _xy(r, n, 7, "transforms", k)
        velocities[k] = _xy(r, n, 6, "velocities", k)
        accelerations[k] = _xy(r, n, 6, "accelerations", k)
        offset = r.stamp_ns()
        if k == 0:
            dt_ns = offset
        if dt_ns <= 0 or abs(offset - (k + 1) * dt_ns) > SPACING_TOLERANCE_NS:
            raise MsgsError(f"Point {k} is at {offset} ns from start; evenly spaced points "
                            f"need {(k + 1) * dt_ns} ns (dt = {dt_ns} ns, from point 0).")
    return PredictionData(stamp=ns_to_seconds(stamp_ns), ids=names, dt=ns_to_seconds(dt_ns),
                          positions=positions, velocities=velocities,
                          accelerations=accelerations)


def diagnostics_from_cdr(data: bytes | bytearray | memoryview,
                         ) -> tuple[float, dict[str, tuple[Level, str, dict[str, str]]]]:
    """(stamp [s], ``{name: (level, message, {key: value text})}``) of a serialized
    diagnostic_msgs/DiagnosticArray (the second as ``read_diagnostics``)."""
    body = _body(data, "DiagnosticArray")
    if body is None:
        from diagnostic_msgs.msg import DiagnosticArray

        from .diagnostics import read_diagnostics
        from .stamps import from_time

        msg = _deserialized(data, DiagnosticArray, "DiagnosticArray")
        return from_time(msg.header.stamp), read_diagnostics(msg)
    r = _Reader(body, "DiagnosticArray")
    stamp_ns = r.stamp_ns()
    r.string()  # frame_id
    out: dict[str, tuple[Level, str, dict[str, str]]] = {}
    for _ in range(r.count()):
        r._need(1)
        index = r.body[r.off]
        r.off += 1
        name, message = r.string(), r.string()
        r.string()  # hardware_id
        values = {}
        for _ in range(r.count()):
            key = r.string()
            values[key] = r.string()
        out[name] = (_LEVELS[index] if index < len(_LEVELS) else Level.ERROR, message, values)
    return ns_to_seconds(stamp_ns), out
