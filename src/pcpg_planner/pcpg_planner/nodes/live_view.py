"""Live view: a Foxglove WebSocket server beside a node, serving the contract topics.

``--foxglove PORT`` (and ``--foxglove-host ADDR``, default 127.0.0.1) on ``pcpg run`` and
on the node executables starts a :class:`LiveView`: a small rclpy node in the host node's
context and a Foxglove WebSocket server (the ``foxglove-sdk`` package) with one channel per
contract topic of :data:`pcpg_msgs_py.MESSAGE_TYPES`, and only those, named by the host's
resolved name (its namespace and remaps apply: ``-r ego/odom:=/loc/odom`` serves
``/loc/odom``).

Each channel has ``encoding: cdr``, ``schemaEncoding: ros2msg`` and ``schemaName`` the ROS
type (``nav_msgs/msg/Odometry``); the schema text is what rosbags' typestore generates,
the text our MCAP bags carry (:mod:`pcpg_msgs_py.bag`). Messages are forwarded as the CDR
bytes DDS delivered (raw subscriptions: no decoding, no re-encoding), with the host's clock
as log time (sim time under ``use_sim_time``), the receive time of a live log.

The view costs the graph nothing while no client watches: a ROS subscription exists only
while at least one Foxglove client subscribes to its channel. The server reports
(un)subscriptions from its own thread; they are queued and applied by a guard condition
in the executor's thread, which alone creates and destroys the ROS subscriptions. That also
keeps lazy publishers lazy (the predictor's markers are built only while someone
subscribes). The ROS subscriptions are best effort (a viewer must never slow a reliable
publisher, and a best-effort reader matches best-effort and reliable writers), except for
the transient-local topics, which keep their contract profile so a client that subscribes
late still gets the lane references in force. The server drops a slow client's oldest
messages (its backlog) rather than block the executor.

The server listens on 127.0.0.1 unless another address is named: the view is for this
machine; ``--foxglove-host 0.0.0.0`` exposes every contract topic to the network.
"""

from __future__ import annotations

import dataclasses
import importlib
import threading
from collections.abc import Mapping, Sequence
from typing import Any

from rclpy.clock import Clock
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from pcpg_msgs_py import MESSAGE_TYPES, qos_profile
from pcpg_msgs_py.topics import QOS
from pcpg_planner.core.errors import ConfigError

__all__ = [
    "DEFAULT_HOST",
    "LIVE_VIEW_HELP",
    "SCHEMA_ENCODING",
    "LiveView",
    "LiveViewOptions",
    "attach_live_view",
    "parse_live_view_args",
    "schema_text",
]

DEFAULT_HOST = "127.0.0.1"
"""Address the server listens on unless the user names another."""
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"

LIVE_VIEW_HELP = f"""
live view (Foxglove WebSocket, the contract topics with their ros2msg schemas):
  --foxglove PORT        serve them on ws://HOST:PORT (0: any free port, logged at start)
  --foxglove-host ADDR   address to listen on (default {DEFAULT_HOST}, this machine only)"""


@dataclasses.dataclass(frozen=True, slots=True)
class LiveViewOptions:
    """Where the live view listens: ``port`` 0 takes any free port."""

    port: int
    host: str = DEFAULT_HOST

    def __post_init__(self) -> None:
        if isinstance(self.port, bool) or not isinstance(self.port, int) \
                or not 0 <= self.port <= 65535:
            raise ConfigError(f"--foxglove PORT must be an integer in [0, 65535], "
                              f"got {self.port!r}.")
        if not isinstance(self.host, str) or not self.host.strip():
            raise ConfigError(f"--foxglove-host must name an address, got {self.host!r}.")


def _port(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise ConfigError(f"--foxglove PORT must be an integer in [0, 65535], "
                          f"got {text!r}.") from None


def parse_live_view_args(args: Sequence[str]) -> tuple[LiveViewOptions | None, list[str]]:
    """Take ``--foxglove PORT`` and ``--foxglove-host ADDR`` (or ``--opt=value``) out of
    ``args``; return the options (None without ``--foxglove``) and the other arguments."""
    values: dict[str, str] = {}
    rest: list[str] = []
    items = iter(args)
    for arg in items:
        name, eq, value = arg.partition("=")
        if name not in ("--foxglove", "--foxglove-host"):
            rest.append(arg)
            continue
        if not eq:
            value = next(items, "")
            if not value or value.startswith("--"):
                raise ConfigError(f"{name} needs a value; see --help.")
        if name in values:
            raise ConfigError(f"{name} is given twice.")
        values[name] = value
    if "--foxglove" not in values:
        if values:
            raise ConfigError("--foxglove-host needs --foxglove PORT.")
        return None, rest
    return LiveViewOptions(_port(values["--foxglove"]),
                           values.get("--foxglove-host", DEFAULT_HOST)), rest


def schema_text(msgtype: str, typestore: Any = None) -> str:
    """The ros2msg schema of ``msgtype`` (``pkg/msg/Type``) as the bags carry it."""
    if typestore is None:
        from rosbags.typesys import Stores, get_typestore

        typestore = get_typestore(Stores.ROS2_JAZZY)
    text, _ = typestore.generate_msgdef(msgtype, ros_version=2)
    return str(text)


def _message_class(msgtype: str) -> type:
    package, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


def _viewer_qos(topic: str) -> QoSProfile:
    """The contract profile; best effort unless the topic is transient local."""
    profile = qos_profile(topic)
    if not QOS[topic].transient_local:
        profile.reliability = ReliabilityPolicy.BEST_EFFORT
    return profile


class _Listener:
    """The server's (un)subscription reports, from its thread, queued for the executor."""

    def __init__(self, view: LiveView) -> None:
        self._view = view

    def on_subscribe(self, client: Any, channel: Any) -> None:
        self._view._request(channel.id, +1)

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        self._view._request(channel.id, -1)


class LiveView(Node):
    """A Foxglove WebSocket server for the contract topics; spin it with the host's nodes.

    ``names`` maps each contract topic to the name subscribed and served (default: the
    topic made absolute); ``clock`` gives the log times (default: this node's clock).
    :attr:`port` is the port listened on, :attr:`forwarded` counts messages per topic.
    """

    def __init__(self, options: LiveViewOptions, *, names: Mapping[str, str] | None = None,
                 clock: Clock | None = None, node_name: str = "pcpg_live_view",
                 **kwargs: Any) -> None:
        super().__init__(node_name, start_parameter_services=False, **kwargs)
        import foxglove

        self.options = options
        self._topic_names = dict(names) if names is not None else {
            t: t if t.startswith("/") else f"/{t}" for t in MESSAGE_TYPES}
        unknown = sorted(set(self._topic_names) - set(MESSAGE_TYPES))
        if unknown:
            raise ConfigError(f"The live view serves contract topics only, not {unknown}.")
        self._log_clock = clock if clock is not None else self.get_clock()
        self._view_lock = threading.Lock()
        self._watchers: dict[int, int] = {}  # channel id -> subscribed clients
        self._watching: dict[int, Any] = {}  # channel id -> ROS subscription
        self._view_closed = False
        self.forwarded = dict.fromkeys(self._topic_names, 0)
        self._wake = self.create_guard_condition(self._apply)
        self._fox = foxglove.Context()
        from rosbags.typesys import Stores, get_typestore

        typestore = get_typestore(Stores.ROS2_JAZZY)
        self._served: dict[int, tuple[str, Any]] = {}
        for topic, name in self._topic_names.items():
            msgtype = MESSAGE_TYPES[topic]
            schema = foxglove.Schema(name=msgtype, encoding=SCHEMA_ENCODING,
                                     data=schema_text(msgtype, typestore).encode())
            channel = foxglove.Channel(name, schema=schema, message_encoding=MESSAGE_ENCODING,
                                       context=self._fox)
            self._served[channel.id()] = (topic, channel)
        try:
            self.server = foxglove.start_server(
                name=f"pcpg {self.get_fully_qualified_name()}", host=options.host,
                port=options.port, context=self._fox, server_listener=_Listener(self))
        except Exception as exc:  # the SDK raises RuntimeError (address in use, bad host)
            super().destroy_node()
            raise ConfigError(f"Cannot start the Foxglove live view on "
                              f"{options.host}:{options.port}: {exc}") from exc
        self.port = int(self.server.port)
        self.get_logger().info(f"Foxglove live view on {self.url}: "
                               f"{len(self._served)} contract topics.")

    @property
    def url(self) -> str:
        host = f"[{self.options.host}]" if ":" in self.options.host else self.options.host
        return f"ws://{host}:{self.port}"

    @property
    def watched(self) -> list[str]:
        """The topics with a ROS subscription now (some client watches them)."""
        return sorted(self._served[c][0] for c in self._watching)

    def _request(self, channel_id: int, change: int) -> None:
        with self._view_lock:  # close() takes it too: no trigger once the view is closed
            if self._view_closed or channel_id not in self._served:
                return
            self._watchers[channel_id] = max(0, self._watchers.get(channel_id, 0) + change)
            self._wake.trigger()

    def _apply(self) -> None:
        """Executor thread: make the ROS subscriptions match the watched channels."""
        with self._view_lock:
            if self._view_closed:
                return
            wanted = {c for c, n in self._watchers.items() if n > 0}
        for channel_id in sorted(set(self._watching) - wanted):
            self.destroy_subscription(self._watching.pop(channel_id))
        for channel_id in sorted(wanted - set(self._watching)):
            topic, channel = self._served[channel_id]
            self._watching[channel_id] = self.create_subscription(
                _message_class(MESSAGE_TYPES[topic]), self._topic_names[topic],
                lambda data, t=topic, ch=channel: self._forward(t, ch, data),
                _viewer_qos(topic), raw=True)

    def _forward(self, topic: str, channel: Any, data: bytes) -> None:
        channel.log(data, log_time=self._log_clock.now().nanoseconds)
        self.forwarded[topic] += 1

    def close(self) -> None:
        """Stop the server (its clients are disconnected); the node stays until destroyed."""
        with self._view_lock:
            if self._view_closed:
                return
            self._view_closed = True
        self.server.stop()
        for _, channel in self._served.values():
            channel.close()

    def destroy_node(self) -> None:
        self.close()
        super().destroy_node()


def attach_live_view(host: Node, options: LiveViewOptions) -> LiveView:
    """A :class:`LiveView` for ``host``: in its context, serving the contract topics under
    the names ``host`` resolves them to (its namespace and remaps), with ``host``'s clock.

    The view's own node ignores the command line's global arguments (``__node:=`` would
    give it the host's name); add it to the host's executor and destroy it with the host.
    """
    names = {t: host.resolve_topic_name(t) for t in MESSAGE_TYPES}
    return LiveView(options, names=names, clock=host.get_clock(),
                    node_name=f"{host.get_name()}_live_view", namespace=host.get_namespace(),
                    context=host.context, use_global_arguments=False)
