"""The Foxglove live view: a real WebSocket client subscribes and decodes with the schema
the server embedded (tests/ros/foxglove_client.py); every wait is bounded."""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from mcap.reader import make_reader
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from pcpg_msgs_py import MESSAGE_TYPES, BagWriter, qos_profile
from pcpg_planner.core.errors import ConfigError
from pcpg_planner.nodes.live_view import (
    DEFAULT_HOST,
    LiveView,
    LiveViewOptions,
    attach_live_view,
    parse_live_view_args,
)

from .conftest import wait_for
from .foxglove_client import SUBPROTOCOLS, FoxgloveClient

pytestmark = pytest.mark.ros


@pytest.fixture
def ros() -> Iterator[tuple[Context, SingleThreadedExecutor]]:
    """A context and an executor spinning in a thread until the test ends."""
    context = Context()
    context.init(args=[])
    executor = SingleThreadedExecutor(context=context)
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    yield context, executor
    stop.set()
    thread.join(timeout=10)
    for node in list(executor.get_nodes()):
        executor.remove_node(node)
        node.destroy_node()
    executor.shutdown()
    context.try_shutdown()


def listening_addresses(port: int) -> set[str]:
    """Local addresses of the LISTEN sockets on ``port`` (Linux /proc/net/tcp{,6})."""
    found = set()
    for name, family in (("tcp", socket.AF_INET), ("tcp6", socket.AF_INET6)):
        path = Path("/proc/net") / name
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, _, hex_port = local.partition(":")
            if state != "0A" or int(hex_port, 16) != port:
                continue
            raw = bytes.fromhex(address)
            raw = b"".join(raw[i:i + 4][::-1] for i in range(0, len(raw), 4))  # host order
            found.add(socket.inet_ntop(family, raw))
    return found


def bag_schemas(tmp_path: Path) -> dict[str, str]:
    """The ros2msg schema text of every contract type, as a bag of ours stores it."""
    import importlib

    bag = tmp_path / "schemas_bag"
    with BagWriter(bag) as writer:
        for topic, msgtype in MESSAGE_TYPES.items():
            package, kind, name = msgtype.split("/")
            writer.write(topic, getattr(importlib.import_module(f"{package}.{kind}"), name)(), 0)
    with next(bag.glob("*.mcap")).open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    schemas = {s.name: s for s in summary.schemas.values()}
    assert all(s.encoding == "ros2msg" for s in schemas.values())
    return {name: s.data.decode() for name, s in schemas.items()}


def test_a_client_subscribes_and_decodes_a_contract_topic_with_the_embedded_schema(
        ros, tmp_path):
    context, executor = ros
    # the host node's namespace and remaps decide the served names, as for the executables
    host = Node("pcpg_predictor", namespace="/car1", context=context,
                cli_args=["--ros-args", "-r", "ego/odom:=/loc/odom"])
    feed = Node("feed", context=context)
    pub = feed.create_publisher(Odometry, "/loc/odom", qos_profile("ego/odom"))  # reliable
    msg = Odometry()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 7, 250_000_000
    msg.header.frame_id, msg.child_frame_id = "map", "ego"
    msg.pose.pose.position.x, msg.pose.pose.position.y = 12.5, -3.25
    msg.twist.twist.linear.x, msg.twist.twist.linear.y = 4.0, 0.125
    feed.create_timer(0.02, lambda: pub.publish(msg))  # the data source, not a wait
    view = attach_live_view(host, LiveViewOptions(0))
    for node in (host, feed, view):
        executor.add_node(node)
    assert view.port > 0
    assert listening_addresses(view.port) == {DEFAULT_HOST}  # loopback only
    names = {t: host.resolve_topic_name(t) for t in MESSAGE_TYPES}
    assert names["ego/odom"] == "/loc/odom" and names["agents/odom"] == "/car1/agents/odom"
    want_schemas = bag_schemas(tmp_path)

    with FoxgloveClient(view.url) as client:
        assert client.subprotocol in SUBPROTOCOLS
        channels = client.advertised(len(MESSAGE_TYPES))
        assert set(channels) == set(names.values())  # the contract topics, and only those
        for topic, name in names.items():
            channel = channels[name]
            assert channel["encoding"] == "cdr"
            assert channel["schemaEncoding"] == "ros2msg"
            assert channel["schemaName"] == MESSAGE_TYPES[topic]
            assert channel["schema"] == want_schemas[MESSAGE_TYPES[topic]]  # the bags' text
        assert view.watched == []  # no ROS subscription while no client watches

        sub = client.subscribe(["/loc/odom"])
        got = client.next_message(timeout=20.0)
        assert got is not None, "no message within 20 s"
        topic, log_time, payload = got
        assert topic == "/loc/odom"
        assert abs(log_time - time.time_ns()) < 60e9  # the host's clock (system time here)
        decoded = client.decode(topic, payload)
        assert (decoded.header.stamp.sec, decoded.header.stamp.nanosec) == (7, 250_000_000)
        assert (decoded.header.frame_id, decoded.child_frame_id) == ("map", "ego")
        assert (decoded.pose.pose.position.x, decoded.pose.pose.position.y) == (12.5, -3.25)
        assert (decoded.twist.twist.linear.x, decoded.twist.twist.linear.y) == (4.0, 0.125)
        assert view.watched == ["ego/odom"] and view.forwarded["ego/odom"] >= 1

        client.unsubscribe(sub)
        wait_for(lambda: view.watched == [], 10.0, "the ROS subscription to be dropped")
    view.destroy_node()
    executor.remove_node(view)
    wait_for(lambda: not listening_addresses(view.port), 10.0,
             "the server to stop listening with its node")  # it stops asynchronously


def test_a_disconnecting_client_releases_its_subscriptions(ros):
    context, executor = ros
    host = Node("host", context=context)
    view = attach_live_view(host, LiveViewOptions(0))
    executor.add_node(host)
    executor.add_node(view)
    with FoxgloveClient(view.url) as client:
        client.advertised(len(MESSAGE_TYPES))
        client.subscribe(["/diagnostics", "/pcpg/markers"])
        wait_for(lambda: view.watched == ["diagnostics", "pcpg/markers"], 10.0,
                   "the ROS subscriptions of the watched channels")
    wait_for(lambda: view.watched == [], 10.0, "the subscriptions to go with the client")


@pytest.mark.parametrize(("args", "options", "rest"), [
    ([], None, []),
    (["--foxglove", "8765"], LiveViewOptions(8765), []),
    (["x", "--foxglove=0", "--foxglove-host", "::1", "y"], LiveViewOptions(0, "::1"),
     ["x", "y"]),
])
def test_the_live_view_arguments_are_parsed(args, options, rest):
    assert parse_live_view_args(args) == (options, rest)


@pytest.mark.parametrize(("args", "error"), [
    (["--foxglove"], "--foxglove needs a value"),
    (["--foxglove", "--ros-args"], "--foxglove needs a value"),
    (["--foxglove", "http"], "must be an integer in [0, 65535], got 'http'"),
    (["--foxglove", "70000"], "must be an integer in [0, 65535], got 70000"),
    (["--foxglove", "-1"], "got -1"),
    (["--foxglove-host", "0.0.0.0"], "--foxglove-host needs --foxglove PORT"),
    (["--foxglove", "1", "--foxglove", "2"], "--foxglove is given twice"),
    (["--foxglove", "1", "--foxglove-host="], "--foxglove-host must name an address"),
])
def test_bad_live_view_arguments_are_one_clear_error(args, error):
    with pytest.raises(ConfigError) as caught:
        parse_live_view_args(args)
    assert error in str(caught.value)


def test_a_port_in_use_is_a_clear_error(ros):
    context, _ = ros
    with socket.socket() as taken:
        taken.bind((DEFAULT_HOST, 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(ConfigError, match=f"Cannot start the Foxglove live view on "
                           f"127.0.0.1:{port}"):
            LiveView(LiveViewOptions(port), context=context)
