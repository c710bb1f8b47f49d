"""Topic contract and QoS profiles; one live publish/subscribe through DDS."""

from __future__ import annotations

import importlib
import os
import time

import pytest
import rclpy
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy
from rosbags.interfaces import QosDurability, QosReliability

from pcpg_msgs_py import topics
from pcpg_msgs_py.convert import from_odometry, to_odometry
from pcpg_msgs_py.errors import MsgsError
from pcpg_msgs_py.types import Observation


def test_names_match_the_design() -> None:
    assert topics.CLOCK == "/clock"
    assert (topics.EGO_ODOM, topics.AGENTS_ODOM) == ("ego/odom", "agents/odom")
    assert (topics.PREDICTION, topics.CORRECTED) == ("pcpg/prediction", "pcpg/corrected_prediction")
    assert (topics.CMD, topics.DIAGNOSTICS, topics.MARKERS) == (
        "ego/cmd_accel",
        "diagnostics",
        "pcpg/markers",
    )


@pytest.mark.parametrize("topic", sorted(topics.MESSAGE_TYPES))
def test_every_topic_has_an_importable_type_and_a_qos(topic: str) -> None:
    package, kind, name = topics.message_type(topic).split("/")
    assert hasattr(importlib.import_module(f"{package}.{kind}"), name)
    profile = topics.qos_profile(topic)
    assert profile.history == HistoryPolicy.KEEP_LAST
    assert profile.reliability == ReliabilityPolicy.RELIABLE
    assert topics.bag_qos(topic).depth == profile.depth
    assert topics.bag_qos(topic).reliability == QosReliability.RELIABLE


def test_depths_hold_a_full_tick() -> None:
    assert topics.qos_profile(topics.AGENTS_ODOM).depth >= 4 * topics.MAX_AGENTS
    assert topics.qos_profile("/agents/odom").depth == 640  # absolute names work too
    # as many ticks of agents as of egos: an old tick never keeps its ego without agents
    ego = topics.qos_profile(topics.EGO_ODOM).depth
    assert topics.qos_profile(topics.AGENTS_ODOM).depth >= ego * topics.MAX_AGENTS
    latched = topics.qos_profile(topics.PARAMETERS)
    assert latched.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert topics.bag_qos(topics.PARAMETERS).durability == QosDurability.TRANSIENT_LOCAL


def test_unknown_topic() -> None:
    with pytest.raises(MsgsError, match=r"Unknown topic 'ego/odometry'; the known topics are"):
        topics.qos_profile("ego/odometry")


@pytest.mark.ros
def test_live_round_trip_over_dds(monkeypatch: pytest.MonkeyPatch) -> None:
    """A whole tick of 64 agents, sent before the reader spins once, arrives complete."""
    worker = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0")[2:] or 0)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    monkeypatch.setenv("ROS_DOMAIN_ID", os.environ.get("ROS_DOMAIN_ID", str(77 + worker)))
    rclpy.init()
    try:  # a private namespace keeps other tests' agents/odom out, whatever the domain
        node = rclpy.create_node("pcpg_msgs_py_test", namespace=f"/msgs_test_{os.getpid()}")
        got: list[Odometry] = []
        qos = topics.qos_profile(topics.AGENTS_ODOM)
        pub = node.create_publisher(Odometry, topics.AGENTS_ODOM, qos)
        node.create_subscription(Odometry, topics.AGENTS_ODOM, got.append, qos)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        deadline = time.monotonic() + 10.0
        while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        sent = [Observation(f"a{i:02d}", 0.5, (float(i), 0.0), (1.0, 0.0), 0.0) for i in range(64)]
        for obs in sent:
            pub.publish(to_odometry(obs))
        while len(got) < len(sent) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert [from_odometry(m) for m in got] == sent
        executor.shutdown()
        node.destroy_node()
    finally:
        rclpy.shutdown()
