"""Conversions between the value types and the standard messages of the contract.

``nav_msgs/Odometry`` <-> :class:`Observation`
    ``header.stamp`` = stamp, ``header.frame_id`` = world frame (``map``),
    ``child_frame_id`` = agent id, ``pose.pose.position`` x, y (z = 0),
    ``pose.pose.orientation`` = yaw about z. Velocity goes in ``twist.twist.linear`` x, y
    **in the world frame** (DESIGN.md 4; REP-105 would put it in the child frame: pass
    ``twist_in_body_frame=True`` to read such messages). Unknown yaw is sent as the
    identity quaternion with ``pose.covariance[35]`` (yaw variance) = -1, the
    sensor_msgs/Imu convention for "not provided"; an all-zero quaternion also reads as
    unknown. Vehicle size is not carried: Odometry has no field for it, and hiding it in
    a covariance would be misread by other tools. The reader takes it from ``sizes``
    (agent id -> (length, width), for example from the scenario or NGSIM data), else the
    defaults 4.4 m x 1.8 m.
``trajectory_msgs/MultiDOFJointTrajectory`` <-> :class:`PredictionData`
    ``header.stamp`` = t, ``joint_names`` = ids (ego first); point k has
    ``time_from_start`` = (k+1) dt and, per joint i, ``transforms[i].translation`` x, y,
    ``velocities[i].linear`` x, y, ``accelerations[i].linear`` x, y (see PredictionData
    for what step k means). Rotations are identity: headings are not predicted.
``trajectory_msgs/MultiDOFJointTrajectory`` <-> :class:`LaneReferences` (``pcpg/lane_references``)
    ``header.stamp`` = the tick the references apply from, ``header.frame_id`` = the
    frame of the odometry they go with, ``joint_names`` = agent ids. One point
    (``time_from_start`` 0): ``transforms[i]`` is agent i's reference line
    (``translation`` x, y = a point on it, z = 0; ``rotation`` = the yaw quaternion of its
    direction) and ``velocities[i].linear.x`` the desired speed along it (NaN, or no
    ``velocities`` at all: keep the current one). The ego's speed sets its own cost's;
    another agent's replaces the desired speed the planner would assume for it
    (``planner.assumed_speed_mode``; ``PCPGPlanner.set_agent``). Several points: a
    polyline per agent, ``points[k].transforms[i].translation`` = vertex k of agent i's
    lane centreline (``rotation`` the yaw of its segment; an agent with fewer vertices
    repeats its last one, and one whose points all coincide is a line through it along
    its first rotation), with the corridor in the Twists:
    ``points[k].velocities[i].angular.x`` and ``.angular.y`` = the distances [m] from
    the centreline to the left and the right road edge at vertex k (0 or NaN at vertex
    0: no edge on that side; a point without velocities takes point 0's), and
    ``points[0].velocities[i].linear.y`` = the lateral offset [m, to the left] of the
    line the agent keeps. Why this message: it is the one this topic always was (a
    one-point publisher is unchanged), a standard message that carries a named pose per
    agent at each point and a Twist beside each, one message for the whole scene with its
    stamp and frame, and no custom message to build; ``nav_msgs/Path`` would carry one
    unnamed path with neither speed nor corridor. **Per agent** (optional; a message
    without them is as before): ``points[0].accelerations[i]``, one Twist per joint,
    tells the planner what agent i is: ``linear.x`` and ``linear.y`` its footprint
    length and width [m], ``linear.z`` its aggressiveness theta (eq. 34), ``angular.x``
    its model (1 planar, 2 path); NaN (and 0 for the model) keeps what is in force. The
    same Twist-beside-each-pose channel as the corridor: the message already names each
    agent and is the behaviour layer's one latched picture of the scene, and the
    properties of a car are what a behaviour layer or tracker knows of it; Odometry has
    no field for a size, and the standard messages that do (vision_msgs detections)
    are not part of the stack's wheels.
``geometry_msgs/AccelStamped`` <-> :class:`EgoCommand`
    ``accel.linear`` x, y in the world frame; ``header.stamp`` = the tick it answers.
``rosgraph_msgs/Clock`` <-> float seconds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import AccelStamped, Transform, Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from .cdr import SPACING_TOLERANCE_NS, YAW_UNKNOWN_INDEX, odometry_from_cdr
from .diagnostics import make_diagnostics
from .errors import MsgsError
from .markers import make_markers
from .stamps import (
    from_time,
    ns_to_duration,
    ns_to_seconds,
    seconds_to_ns,
    time_to_ns,
    to_time,
)
from .types import (
    DEFAULT_FRAME,
    DEFAULT_LENGTH,
    DEFAULT_WIDTH,
    EgoCommand,
    LaneReference,
    LaneReferences,
    Observation,
    PredictionData,
)

__all__ = [
    "YAW_UNKNOWN_INDEX",
    "from_accel",
    "from_clock",
    "from_lane_references",
    "from_odometry",
    "from_time",
    "from_trajectory",
    "make_diagnostics",
    "make_markers",
    "odometry_from_cdr",
    "to_accel",
    "to_clock",
    "to_lane_references",
    "to_odometry",
    "to_time",
    "to_trajectory",
]


def to_odometry(obs: Observation) -> Odometry:
    """Return ``obs`` as nav_msgs/Odometry (world-frame twist; size is not carried)."""
    msg = Odometry()
    msg.header.stamp = to_time(obs.stamp)
    msg.header.frame_id = obs.frame_id
    msg.child_frame_id = obs.agent_id
    msg.pose.pose.position.x, msg.pose.pose.position.y = obs.position
    if obs.yaw is None:
        msg.pose.covariance[YAW_UNKNOWN_INDEX] = -1.0
    else:
        msg.pose.pose.orientation.z = math.sin(0.5 * obs.yaw)
        msg.pose.pose.orientation.w = math.cos(0.5 * obs.yaw)
    msg.twist.twist.linear.x, msg.twist.twist.linear.y = obs.velocity
    return msg


def _yaw(msg: Odometry) -> float | None:
    q = msg.pose.pose.orientation
    if msg.pose.covariance[YAW_UNKNOWN_INDEX] < 0.0 or q.x == q.y == q.z == q.w == 0.0:
        return None
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def from_odometry(
    msg: Odometry,
    *,
    sizes: Mapping[str, tuple[float, float]] | None = None,
    twist_in_body_frame: bool = False,
) -> Observation:
    """Return nav_msgs/Odometry as an Observation (values are not validated here).

    ``sizes`` maps agent id to (length, width) [m]; ids not in it get the defaults.
    ``twist_in_body_frame`` rotates a REP-105 child-frame twist into the world frame.
    """
    yaw = _yaw(msg)
    vx, vy = msg.twist.twist.linear.x, msg.twist.twist.linear.y
    if twist_in_body_frame:
        if yaw is None:
            text = f"Odometry of {msg.child_frame_id!r} has a body-frame twist but no yaw."
            raise MsgsError(text)
        c, s = math.cos(yaw), math.sin(yaw)
        vx, vy = c * vx - s * vy, s * vx + c * vy
    length, width = (sizes or {}).get(msg.child_frame_id, (DEFAULT_LENGTH, DEFAULT_WIDTH))
    return Observation(
        agent_id=msg.child_frame_id,
        stamp=from_time(msg.header.stamp),
        position=(msg.pose.pose.position.x, msg.pose.pose.position.y),
        velocity=(vx, vy),
        yaw=yaw,
        length=length,
        width=width,
        frame_id=msg.header.frame_id,
    )


def to_trajectory(
    pred: PredictionData, *, frame_id: str = DEFAULT_FRAME
) -> MultiDOFJointTrajectory:
    """Return ``pred`` as trajectory_msgs/MultiDOFJointTrajectory."""
    msg = MultiDOFJointTrajectory()
    msg.header.stamp = to_time(pred.stamp)
    msg.header.frame_id = frame_id
    msg.joint_names = list(pred.ids)
    dt_ns = seconds_to_ns(pred.dt)
    points = []
    for k in range(pred.steps):
        point = MultiDOFJointTrajectoryPoint()
        point.time_from_start = ns_to_duration((k + 1) * dt_ns)
        for (px, py), (vx, vy), (ax, ay) in zip(
            pred.positions[k].tolist(),
            pred.velocities[k].tolist(),
            pred.accelerations[k].tolist(),
            strict=True,
        ):
            transform = Transform()
            transform.translation.x, transform.translation.y = px, py
            point.transforms.append(transform)
            velocity, acceleration = Twist(), Twist()
            velocity.linear.x, velocity.linear.y = vx, vy
            acceleration.linear.x, acceleration.linear.y = ax, ay
            point.velocities.append(velocity)
            point.accelerations.append(acceleration)
        points.append(point)
    msg.points = points
    return msg


def _xy(items: list[Transform] | list[Twist], n: int, what: str, k: int) -> list[list[float]]:
    if not items:  # velocities and accelerations are optional in trajectory_msgs
        return [[math.nan, math.nan]] * n
    if len(items) != n:
        text = f"Point {k} has {len(items)} {what} for {n} joint names."
        raise MsgsError(text)
    vectors = [t.translation if isinstance(t, Transform) else t.linear for t in items]
    return [[v.x, v.y] for v in vectors]


def from_trajectory(msg: MultiDOFJointTrajectory) -> PredictionData:
    """Return trajectory_msgs/MultiDOFJointTrajectory as PredictionData.

    The points must be evenly spaced at (k+1) dt (to 1 us); missing velocities or
    accelerations decode as NaN.
    """
    if not msg.points:
        text = f"The trajectory for {list(msg.joint_names)} has no points, so no dt."
        raise MsgsError(text)
    n = len(msg.joint_names)
    dt_ns = time_to_ns(msg.points[0].time_from_start)
    positions, velocities, accelerations = [], [], []
    for k, point in enumerate(msg.points):
        offset = time_to_ns(point.time_from_start)
        if dt_ns <= 0 or abs(offset - (k + 1) * dt_ns) > SPACING_TOLERANCE_NS:
            text = (
                f"Point {k} is at {offset} ns from start; evenly spaced points need "
                f"{(k + 1) * dt_ns} ns (dt = {dt_ns} ns, from point 0)."
            )
            raise MsgsError(text)
        positions.append(_xy(list(point.transforms), n, "transforms", k))
        velocities.append(_xy(list(point.velocities), n, "velocities", k))
        accelerations.append(_xy(list(point.accelerations), n, "accelerations", k))
    return PredictionData(
        stamp=from_time(msg.header.stamp),
        ids=tuple(msg.joint_names),
        dt=ns_to_seconds(dt_ns),
        positions=np.array(positions, dtype=np.float64).reshape(len(msg.points), n, 2),
        velocities=np.array(velocities, dtype=np.float64).reshape(len(msg.points), n, 2),
        accelerations=np.array(accelerations, dtype=np.float64).reshape(len(msg.points), n, 2),
    )


def to_lane_references(refs: LaneReferences) -> MultiDOFJointTrajectory:
    """Return ``refs`` as the trajectory_msgs/MultiDOFJointTrajectory of
    ``pcpg/lane_references`` (one point when every reference is a line, else one per
    vertex of the longest polyline; see the module text)."""
    msg = MultiDOFJointTrajectory()
    msg.header.stamp = to_time(refs.stamp)
    msg.header.frame_id = refs.frame_id
    msg.joint_names = list(refs.ids)
    count = max([len(r.polyline) for r in refs.references] + [1])
    msg.points = [MultiDOFJointTrajectoryPoint() for _ in range(count)]
    for ref in refs.references:
        verts = list(ref.polyline) or [ref.point]
        for k, point in enumerate(msg.points):
            at = min(k, len(verts) - 1)
            transform = Transform()
            transform.translation.x, transform.translation.y = verts[at]
            r = transform.rotation
            r.x, r.y, r.z, r.w = (_segment_rotation(verts, at) if ref.polyline
                                  else ref.orientation)
            point.transforms.append(transform)
            velocity = Twist()
            velocity.linear.x = ref.speed if k == 0 else math.nan
            if ref.polyline:
                velocity.linear.y = ref.offset if k == 0 else 0.0
                velocity.angular.x = ref.left[at] if ref.left else 0.0
                velocity.angular.y = ref.right[at] if ref.right else 0.0
            point.velocities.append(velocity)
    if any(r.has_properties for r in refs.references):
        for ref in refs.references:
            told = Twist()
            told.linear.x, told.linear.y, told.linear.z = ref.length, ref.width, ref.theta
            told.angular.x = float(MODEL_CODES.get(ref.model, math.nan))
            msg.points[0].accelerations.append(told)
    return msg


def _segment_rotation(verts: list[tuple[float, float]], at: int
                      ) -> tuple[float, float, float, float]:
    """The yaw quaternion of the polyline segment from vertex ``at`` (the last one's)."""
    a, b = (at, at + 1) if at + 1 < len(verts) else (at - 1, at)
    yaw = math.atan2(verts[b][1] - verts[a][1], verts[b][0] - verts[a][0])
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


def from_lane_references(msg: MultiDOFJointTrajectory) -> LaneReferences:
    """Return a ``pcpg/lane_references`` message as LaneReferences.

    Raises :class:`MsgsError` for a message of the wrong shape: no point, or a point with
    a number of transforms (or of velocities, when there are any) other than that of the
    joint names. Values (NaN, a quaternion that is not a yaw, duplicate ids, vertices too
    close) are left to :func:`pcpg_msgs_py.validate.check_lane_references`.
    """
    ids = list(msg.joint_names)
    if not msg.points:
        text = (f"The lane references for {ids} have 0 points; pcpg/lane_references "
                "carries one (a line per agent) or more (a polyline per agent).")
        raise MsgsError(text)
    for k, point in enumerate(msg.points):
        transforms, velocities = list(point.transforms), list(point.velocities)
        if len(transforms) != len(ids):
            text = (f"The lane references have {len(transforms)} transforms for "
                    f"{len(ids)} joint names {ids} (point {k}).")
            raise MsgsError(text)
        if velocities and len(velocities) != len(ids):
            text = (f"The lane references have {len(velocities)} velocities for "
                    f"{len(ids)} joint names {ids} (point {k}; give one per joint, or "
                    "none).")
            raise MsgsError(text)
    first = msg.points[0]
    twists0 = list(first.velocities)
    told = list(first.accelerations)
    if told and len(told) != len(ids):
        text = (f"The lane references have {len(told)} accelerations (each agent's "
                f"properties) for {len(ids)} joint names {ids} (point 0; give one per "
                "joint, or none).")
        raise MsgsError(text)
    refs = []
    for i, agent_id in enumerate(ids):
        t, r = first.transforms[i].translation, first.transforms[i].rotation
        speed = twists0[i].linear.x if twists0 else math.nan
        verts: list[tuple[float, float]] = []
        left: list[float] = []
        right: list[float] = []
        for point in msg.points:
            tr = point.transforms[i].translation
            tw = (point.velocities[i] if point.velocities
                  else twists0[i] if twists0 else Twist())
            if verts and (tr.x, tr.y) == verts[-1]:
                continue  # a repeated vertex: a shorter polyline's padding
            verts.append((tr.x, tr.y))
            left.append(tw.angular.x)
            right.append(tw.angular.y)
        poly = len(verts) > 1
        refs.append(LaneReference(
            agent_id, (t.x, t.y), (r.x, r.y, r.z, r.w), speed,
            polyline=tuple(verts) if poly else (),
            offset=twists0[i].linear.y if poly and twists0 else 0.0,
            left=_edge(left) if poly else (), right=_edge(right) if poly else (),
            **(_properties(told[i]) if told else {})))
    return LaneReferences(from_time(msg.header.stamp), tuple(refs), msg.header.frame_id)


#: ``angular.x`` of an agent's properties Twist: its model (0 or NaN: keep the one in force)
MODEL_CODES = {"planar": 1, "path": 2}


def _properties(told: Twist) -> dict[str, Any]:
    """One agent's properties from its Twist; a model code that is neither 0, NaN nor
    one of :data:`MODEL_CODES` is kept as ``"code <value>"`` for the check to refuse."""
    code = told.angular.x
    names = {v: k for k, v in MODEL_CODES.items()}
    model = ("" if math.isnan(code) or code == 0.0
             else names.get(int(code), "") if code == int(code) and int(code) in names
             else f"code {code!r}")
    return {"length": told.linear.x, "width": told.linear.y, "theta": told.linear.z,
            "model": model}


def _edge(side: list[float]) -> tuple[float, ...]:
    """One side's edge distances; () when vertex 0 has none (0 or NaN)."""
    return tuple(side) if side[0] > 0.0 else ()


def to_accel(cmd: EgoCommand, *, frame_id: str = DEFAULT_FRAME) -> AccelStamped:
    """Return the ego command as geometry_msgs/AccelStamped (world frame); its
    components are not clipped here (the planner keeps each within the action box)."""
    msg = AccelStamped()
    msg.header.stamp = to_time(cmd.stamp)
    msg.header.frame_id = frame_id
    msg.accel.linear.x, msg.accel.linear.y = cmd.acceleration
    return msg


def from_accel(msg: AccelStamped) -> EgoCommand:
    """Return geometry_msgs/AccelStamped as an EgoCommand."""
    return EgoCommand(from_time(msg.header.stamp), (msg.accel.linear.x, msg.accel.linear.y))


def to_clock(seconds: float) -> Clock:
    """Return sim time ``seconds`` as rosgraph_msgs/Clock."""
    return Clock(clock=to_time(seconds))


def from_clock(msg: Clock) -> float:
    """Return rosgraph_msgs/Clock as float seconds."""
    clock: Time = msg.clock
    return from_time(clock)
