"""Topic names, their message types, and their QoS profiles (the contract of DESIGN.md 4).

Names are relative (remappable, namespace-able) except ``/clock``. QoS is described here
by plain :class:`QosSpec` values; :func:`qos_profile` builds the rclpy profile and imports
rclpy only when called, and :func:`bag_qos` builds the rosbags profile stored in bags.

Every profile is RELIABLE + KEEP_LAST + VOLATILE unless noted. Depths are sized so that a
subscriber that falls a few ticks behind loses nothing: ``agents/odom`` carries one message
per agent per tick, so its depth 640 holds ten ticks of the maximum 64 agents, as many
ticks as ``ego/odom``'s depth 10. Equal in ticks on purpose: with a shorter agents history
a node that fell behind found the egos of old ticks whose agents had been overwritten and
planned them as ego-only snapshots (seen in the 10 Hz soak); now an old tick loses its
ego first (``missing_ego``) or is complete.

``pcpg/lane_references`` (the behaviour layer's lane references and the ego's desired
speed) is RELIABLE + TRANSIENT_LOCAL, depth :data:`EGO_DEPTH`. Transient local because a
behaviour layer may publish a reference only when it changes: a node that starts or
restarts later must still get the one in force (the publisher must offer transient local
too: DDS does not match a volatile writer with a transient-local reader). Depth 10
rather than 1 because a reference applies from its stamp: a publisher may send the next
tick's reference while the node still solves this tick, and with depth 1 a node that
fell behind would lose a reference it still needs; ten ticks, as ``ego/odom``.

What a node *requests* of its inputs (:func:`subscription_qos`) is, for the odometry,
BEST_EFFORT: a best-effort subscription matches best-effort publishers (most perception and
localization stacks publish with the sensor-data profile) and reliable ones (the sim's);
a reliable one would match only the latter, and DDS delivers nothing, with only a warning,
to a reliable reader offered best effort. ``pcpg/lane_references`` stays RELIABLE +
TRANSIENT_LOCAL (its publisher must offer both, as contracted: it may publish once), and
``pcpg/prediction`` stays RELIABLE: its only publisher is the stack's predictor, and a lost
prediction is a braking tick. Outputs are offered RELIABLE (:data:`QOS`), which both kinds
of subscriber accept.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

from .errors import MsgsError

if TYPE_CHECKING:
    from rclpy.qos import QoSProfile
    from rosbags.interfaces import Qos

__all__ = [
    "AGENTS_ODOM",
    "CLOCK",
    "CMD",
    "CORRECTED",
    "DIAGNOSTICS",
    "EGO_ODOM",
    "LANE_REFERENCES",
    "MARKERS",
    "MAX_AGENTS",
    "MESSAGE_TYPES",
    "PARAMETERS",
    "PREDICTION",
    "QOS",
    "QosSpec",
    "bag_qos",
    "message_type",
    "qos_profile",
    "subscription_qos",
]

CLOCK = "/clock"
EGO_ODOM = "ego/odom"
AGENTS_ODOM = "agents/odom"
PREDICTION = "pcpg/prediction"
CORRECTED = "pcpg/corrected_prediction"
CMD = "ego/cmd_accel"
"""The ego command, geometry_msgs/AccelStamped in the world frame, stamped with the tick it
answers: ``accel.linear.x`` and ``.y`` each lie in ``[-accel_max, accel_max]`` (the paper's
action set is a box, clipped per component), so the vector norm reaches
``sqrt(2) * accel_max`` (4.24 m/s^2 at the default 3); a path-following ego's command lies
along its path with ``|a| <= accel_max``."""
DIAGNOSTICS = "diagnostics"
MARKERS = "pcpg/markers"
LANE_REFERENCES = "pcpg/lane_references"
"""Each agent's lane reference and the ego's desired speed, from a behaviour layer."""
PARAMETERS = "pcpg/parameters"
"""Parameters of a run as YAML (std_msgs/String), latched; written once into each bag."""

MAX_AGENTS = 64
"""Largest number of surrounding agents per tick the QoS depths are sized for."""
EGO_DEPTH = 10
"""Ticks of history of ``ego/odom`` (and, times :data:`MAX_AGENTS`, of ``agents/odom``)."""

MESSAGE_TYPES: dict[str, str] = {
    CLOCK: "rosgraph_msgs/msg/Clock",
    EGO_ODOM: "nav_msgs/msg/Odometry",
    AGENTS_ODOM: "nav_msgs/msg/Odometry",
    PREDICTION: "trajectory_msgs/msg/MultiDOFJointTrajectory",
    CORRECTED: "trajectory_msgs/msg/MultiDOFJointTrajectory",
    CMD: "geometry_msgs/msg/AccelStamped",
    DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray",
    MARKERS: "visualization_msgs/msg/MarkerArray",
    PARAMETERS: "std_msgs/msg/String",
    LANE_REFERENCES: "trajectory_msgs/msg/MultiDOFJointTrajectory",
}
"""ROS type name (``pkg/msg/Type``) of each topic."""


@dataclasses.dataclass(frozen=True, slots=True)
class QosSpec:
    """A ROS-free QoS description: keep-last ``depth``, reliability and durability."""

    depth: int
    reliable: bool = True
    transient_local: bool = False


QOS: dict[str, QosSpec] = {
    CLOCK: QosSpec(depth=10),  # rclpy's time source subscribes best-effort: compatible
    EGO_ODOM: QosSpec(depth=EGO_DEPTH),
    AGENTS_ODOM: QosSpec(depth=EGO_DEPTH * MAX_AGENTS),  # as many ticks as ego/odom
    PREDICTION: QosSpec(depth=10),
    CORRECTED: QosSpec(depth=10),
    CMD: QosSpec(depth=10),
    DIAGNOSTICS: QosSpec(depth=10),
    MARKERS: QosSpec(depth=5),
    PARAMETERS: QosSpec(depth=1, transient_local=True),  # late joiners still get it
    # late joiners get the references in force; 10 ticks of them (see the module text)
    LANE_REFERENCES: QosSpec(depth=EGO_DEPTH, transient_local=True),
}
"""QoS of each topic."""


BEST_EFFORT_INPUTS = frozenset({EGO_ODOM, AGENTS_ODOM})
"""Inputs a node subscribes BEST_EFFORT, so that publishers of either reliability match."""


def _key(topic: str, table: dict[str, object]) -> str:
    """Find ``topic`` in ``table``, also as an absolute name (``/ego/odom``)."""
    for key in (topic, topic.lstrip("/")):
        if key in table:
            return key
    msg = f"Unknown topic {topic!r}; the known topics are {sorted(table)}."
    raise MsgsError(msg)


def message_type(topic: str) -> str:
    """Return the ROS type name of a contract topic (leading '/' optional)."""
    return MESSAGE_TYPES[_key(topic, dict(MESSAGE_TYPES))]


def qos_profile(topic: str) -> QoSProfile:
    """Return the rclpy QoSProfile of a contract topic (imports rclpy on first use)."""
    from rclpy.qos import (
        DurabilityPolicy,
        HistoryPolicy,
        QoSProfile,
        ReliabilityPolicy,
    )

    spec = QOS[_key(topic, dict(QOS))]
    return QoSProfile(  # type: ignore[no-untyped-call]  # rclpy's constructor is untyped
        history=HistoryPolicy.KEEP_LAST,
        depth=spec.depth,
        reliability=ReliabilityPolicy.RELIABLE if spec.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL if spec.transient_local else DurabilityPolicy.VOLATILE
        ),
    )


def subscription_qos(topic: str) -> QoSProfile:
    """Return the rclpy QoSProfile a node requests for a contract topic it subscribes:
    :func:`qos_profile`, BEST_EFFORT for :data:`BEST_EFFORT_INPUTS`."""
    from rclpy.qos import ReliabilityPolicy

    profile = qos_profile(topic)
    if _key(topic, dict(QOS)) in BEST_EFFORT_INPUTS:
        profile.reliability = ReliabilityPolicy.BEST_EFFORT
    return profile


def bag_qos(topic: str) -> Qos:
    """Return the rosbags Qos recorded as a topic's offered profile in bag metadata."""
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    spec = QOS[_key(topic, dict(QOS))]
    zero = QosTime(sec=0, nsec=0)
    return Qos(
        history=QosHistory.KEEP_LAST,
        depth=spec.depth,
        reliability=QosReliability.RELIABLE if spec.reliable else QosReliability.BEST_EFFORT,
        durability=(
            QosDurability.TRANSIENT_LOCAL if spec.transient_local else QosDurability.VOLATILE
        ),
        deadline=zero,
        lifespan=zero,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=zero,
        avoid_ros_namespace_conventions=False,
    )
