"""The nodes' publishers and subscriptions: contract QoS, standard overrides, QoS errors.

Every endpoint is created with ``qos_overriding_options``
(``QoSOverridingOptions.with_default_policies()``), so the standard parameters
``qos_overrides.<resolved topic>.<publisher|subscription>.<history|depth|reliability>``
(in a params file or with ``-p``) change its profile; rclpy reads them once, when the
endpoint is created. Subscriptions take :func:`~pcpg_msgs_py.topics.subscription_qos`
(best effort for the odometry inputs, which then match best-effort and reliable
publishers alike), publishers the offered :func:`~pcpg_msgs_py.topics.qos_profile`.

An incompatible pairing (a reliable subscription offered best effort, a volatile
publisher asked for transient local, ...) delivers nothing; rclpy's own warning names
the topic as the code spells it (``ego/odom``) even when it is remapped. Here it is an
ERROR log and an ERROR diagnostic on the node's ``diagnostics`` (status ``<node name>:
qos``) naming the resolved topic, the endpoint and the policy, counted in
:attr:`QosErrors.count`.
"""

from __future__ import annotations

from typing import Any

from rclpy.event_handler import (
    PublisherEventCallbacks,
    QoSOfferedIncompatibleQoSInfo,
    QoSRequestedIncompatibleQoSInfo,
    SubscriptionEventCallbacks,
)
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import QoSPolicyKind
from rclpy.qos_overriding_options import QoSOverridingOptions
from rclpy.subscription import Subscription

from pcpg_msgs_py import make_diagnostics, qos_profile, subscription_qos

__all__ = ["QosErrors", "advertise", "subscribe"]


def _policy(kind: int) -> str:
    try:
        return QoSPolicyKind(kind).name.lower()
    except ValueError:
        return f"policy {kind}"


class QosErrors:
    """The QoS incompatibilities of one node's endpoints: logged, published, counted."""

    def __init__(self, node: Node) -> None:
        self._node = node
        self.count = 0
        self.last = ""  #: the sentence of the last one ("" while none)

    def report(self, endpoint: str, topic: str, kind: int, total: int) -> None:
        """One incompatible pairing of ``endpoint`` ('subscription' or 'publisher') on
        the resolved ``topic`` (``total``: rclpy's count for that endpoint)."""
        self.count += 1
        peer = "publisher" if endpoint == "subscription" else "subscription"
        self.last = (f"incompatible QoS on {topic}: this node's {endpoint} and a "
                     f"{peer} disagree on {_policy(kind)} ({total} so far): nothing is "
                     f"delivered between them; see README 'Into an existing AV graph'")
        self._node.get_logger().error(self.last)
        pub = getattr(self._node, "pub_diagnostics", None)  # the node's own
        if not isinstance(pub, Publisher) or not getattr(self._node, "active", True):
            return  # an inactive managed node publishes nothing
        stamp = self._node.get_clock().now().nanoseconds * 1e-9
        pub.publish(make_diagnostics(
            stamp, [(f"{self._node.get_name()}: qos", "ERROR", self.last,
                     {"topic": topic, "endpoint": endpoint, "policy": _policy(kind),
                      "incompatible_qos": str(self.count)})],
            hardware_id=self._node.get_fully_qualified_name()))


def _errors(node: Node) -> QosErrors:
    errors = getattr(node, "qos_errors", None)
    if not isinstance(errors, QosErrors):
        errors = QosErrors(node)
        node.qos_errors = errors  # type: ignore[attr-defined]
    return errors


def subscribe(node: Node, msg_type: Any, topic: str, callback: Any, *,
              matched: Any = None, raw: bool = False) -> Subscription:
    """A subscription of contract ``topic`` with its input QoS, overridable, whose
    incompatible pairings are reported with the resolved name."""
    errors, name = _errors(node), node.resolve_topic_name(topic)

    def incompatible(info: QoSRequestedIncompatibleQoSInfo) -> None:
        errors.report("subscription", name, info.last_policy_kind, info.total_count)

    events = SubscriptionEventCallbacks(incompatible_qos=incompatible, matched=matched)
    return node.create_subscription(
        msg_type, topic, callback, subscription_qos(topic), raw=raw, event_callbacks=events,
        qos_overriding_options=QoSOverridingOptions.with_default_policies())


def advertise(node: Node, msg_type: Any, topic: str) -> Publisher:
    """A publisher of contract ``topic`` with its QoS, overridable, whose incompatible
    pairings are reported with the resolved name."""
    errors, name = _errors(node), node.resolve_topic_name(topic)

    def incompatible(info: QoSOfferedIncompatibleQoSInfo) -> None:
        errors.report("publisher", name, info.last_policy_kind, info.total_count)

    return node.create_publisher(
        msg_type, topic, qos_profile(topic),
        event_callbacks=PublisherEventCallbacks(incompatible_qos=incompatible),
        qos_overriding_options=QoSOverridingOptions.with_default_policies())
