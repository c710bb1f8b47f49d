"""``--executor``: the names, the defaults, the events executor's finite spins."""

from __future__ import annotations

import io
import time

import pytest
from rclpy.clock import Clock, ClockType
from rclpy.context import Context
from rclpy.node import Node

from pcpg_planner.core.errors import ConfigError
from pcpg_planner.nodes.executors import (
    create_executor,
    default_executor,
    parse_executor_args,
    spin_timeout,
)


@pytest.mark.parametrize(("args", "name", "rest"), [
    ([], None, []),
    (["--executor", "events", "--ros-args", "-p", "x:=1"], "events", ["--ros-args", "-p", "x:=1"]),
    (["--foxglove", "0", "--executor=single"], "single", ["--foxglove", "0"])])
def test_executor_arguments_are_taken_out(args, name, rest):
    assert parse_executor_args(args) == (name, rest)


@pytest.mark.parametrize("args", [["--executor", "multi"], ["--executor"], ["--executor="]])
def test_a_bad_executor_name_is_refused(args):
    with pytest.raises(ConfigError, match="--executor takes one of lean, single, events"):
        parse_executor_args(args)


def test_the_default_is_lean():
    assert default_executor(False) == default_executor(True) == "lean"
    with pytest.raises(ConfigError, match="Unknown executor 'threads'"):
        create_executor("threads")


def test_the_events_executor_always_spins_with_a_deadline():
    assert spin_timeout("events", None, 0.1) == 0.1
    assert spin_timeout("events", 0.5, 0.1) == 0.5
    assert spin_timeout("single", None, 0.1) is None


def test_the_events_executor_runs_a_timer_and_returns_with_stderr_replaced(monkeypatch):
    """rclpy's factory enables faulthandler on sys.stderr, which a capture stream (no file
    descriptor) refused; and each finite spin returns, a callback or not."""
    monkeypatch.setattr("sys.stderr", io.StringIO())
    context = Context()
    context.init(args=[])
    node = Node("executor_test", context=context)
    calls = []
    node.create_timer(0.05, lambda: calls.append(1),
                      clock=Clock(clock_type=ClockType.STEADY_TIME))
    executor = create_executor("events", context=context)
    executor.add_node(node)
    try:
        end = time.monotonic() + 30.0
        while len(calls) < 3 and time.monotonic() < end:
            executor.spin_once(timeout_sec=spin_timeout("events", None, 0.1))
        assert len(calls) >= 3
    finally:
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
