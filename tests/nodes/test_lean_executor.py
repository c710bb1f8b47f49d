"""The ``lean`` executor: per-tick waits hold the per-tick entities only, every entity is
waited on at least every SLOW_PERIOD, and nothing queued is lost."""

from __future__ import annotations

import time

from rcl_interfaces.srv import GetParameters
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import Int32

from pcpg_planner.nodes.executors import create_executor
from pcpg_planner.nodes.lean_executor import SLOW_PERIOD, LeanExecutor


def _spin_until(executor, done, limit=30.0):
    end = time.monotonic() + limit
    while not done() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.1)


def test_the_lean_executor_is_the_named_one(context):
    executor = create_executor("lean", context=context)
    try:
        assert isinstance(executor, LeanExecutor)
    finally:
        executor.shutdown()


def test_messages_in_order_and_a_parameter_request_served_beside_a_busy_timer(context):
    """A 2 ms timer publishes 200 numbers to a subscription on the same executor while a
    client asks the publisher's node for a parameter: every number arrives once, in
    order, the request is answered, and most waits held the per-tick entities only
    (at most one full wait per SLOW_PERIOD of spinning, plus the first)."""
    node = Node("lean_pub", context=context)
    node.declare_parameter("answer", 42)
    listener = Node("lean_sub", context=context)
    pub = node.create_publisher(Int32, "lean_numbers", 1000)
    got: list[int] = []
    listener.create_subscription(Int32, "lean_numbers", lambda m: got.append(m.data), 1000)
    sent = [0]

    def tick() -> None:
        if sent[0] < 200:
            pub.publish(Int32(data=sent[0]))
            sent[0] += 1

    node.create_timer(0.002, tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
    client = listener.create_client(GetParameters, "/lean_pub/get_parameters")
    executor = LeanExecutor(context=context)
    executor.add_node(node)
    executor.add_node(listener)
    started = time.monotonic()
    try:
        _spin_until(executor, lambda: pub.get_subscription_count() > 0
                    and client.service_is_ready())
        future = client.call_async(GetParameters.Request(names=["answer"]))
        _spin_until(executor, lambda: future.done() and len(got) >= 200)
        spun = time.monotonic() - started
        assert future.done() and future.result().values[0].integer_value == 42
        assert got == list(range(200))
        assert executor.waits["tick"] > executor.waits["full"]
        assert executor.waits["full"] <= 1 + spun / SLOW_PERIOD  # one per SLOW_PERIOD
    finally:
        executor.shutdown()
        node.destroy_node()
        listener.destroy_node()


def test_a_zero_timeout_spin_returns_without_work(context):
    """spin_once(timeout_sec=0) with nothing ready returns (rclpy's TimeoutException
    inside), on either tier."""
    node = Node("lean_idle", context=context)
    executor = LeanExecutor(context=context)
    executor.add_node(node)
    try:
        for _ in range(5):
            executor.spin_once(timeout_sec=0)
        assert executor.waits["full"] >= 1
        assert sum(executor.waits.values()) >= 5
    finally:
        executor.shutdown()
        node.destroy_node()
