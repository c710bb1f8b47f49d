"""Stopping the planner executables with SIGTERM or SIGINT (issue 18): each exits with
status 0 and no traceback, whether it is idle, between ticks or in the middle of a flood
of odometry. With rclpy's own signal handlers about 8 of 10 busy stops raised
(``RCLError: failed to initialize wait set`` or ``publisher's context is invalid``)."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import tempfile
import time
from collections.abc import Callable

import pytest
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from pcpg_msgs_py import (
    AGENTS_ODOM,
    CMD,
    EGO_ODOM,
    Observation,
    from_accel,
    qos_profile,
    seconds_to_ns,
    to_odometry,
)

from .conftest import executable

pytestmark = pytest.mark.ros

ROUNDS = 11  # two executables per round: 22 stops, 20 by SIGTERM and 2 by SIGINT
STREAM = 5  # commands answered from a stream of ticks before a busy stop
FLOOD = 10  # ticks sent back to back after the signal of a busy stop
NAMES = ("pcpg-predictor", "pcpg-corrector")


class Driver:
    """Publishes ticks into one namespace and records the commands that answer them."""

    def __init__(self, context: Context, ns: str) -> None:
        self.node = Node("stop_driver", namespace=ns, context=context)
        self.pub_ego = self.node.create_publisher(Odometry, EGO_ODOM, qos_profile(EGO_ODOM))
        self.pub_agents = self.node.create_publisher(Odometry, AGENTS_ODOM,
                                                     qos_profile(AGENTS_ODOM))
        self.commands: set[int] = set()
        self.sub_cmd = self.node.create_subscription(
            AccelStamped, CMD, lambda m: self.commands.add(seconds_to_ns(from_accel(m).stamp)),
            qos_profile(CMD))
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.k = 0

    def spin_until(self, condition, timeout: float, what: str) -> None:
        end = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > end:
                pytest.fail(f"timed out after {timeout} s waiting for {what}")
            self.executor.spin_once(timeout_sec=0.01)

    def tick(self) -> int:
        """Publish the next tick (five oncoming agents, then the ego); return its stamp. A
        six-player game takes longer to solve than the driver takes to send a tick."""
        self.k += 1
        t = 0.5 * self.k
        for j in range(5):
            self.pub_agents.publish(to_odometry(Observation(
                f"v{j}", t, (3.0 * j - 6.0, 60.0 - 5.0 * self.k), (0.0, -5.0),
                yaw=-math.pi / 2)))
        self.pub_ego.publish(to_odometry(Observation(
            "ego", t, (0.0, 2.5 * self.k), (0.0, 5.0), yaw=math.pi / 2)))
        return seconds_to_ns(t)

    def answered(self, count: int) -> Callable[[], bool]:
        """A condition: ``count`` commands came. It sends a tick now and a new one after
        each second without that: the nodes read odometry best effort, and a sample sent
        before a reader has matched the driver's writer (discovery is not symmetric in
        time) is lost, not retransmitted."""
        sent = [-math.inf]

        def condition() -> bool:
            if len(self.commands) >= count:
                return True
            if time.monotonic() - sent[0] > 1.0:
                self.tick()
                sent[0] = time.monotonic()
            return False

        return condition

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


def test_sigterm_and_sigint_stop_the_nodes_quietly_at_any_moment(ros_env, processes):
    context = Context()
    context.init(args=[])
    stops = []
    try:
        for i in range(ROUNDS):
            ns = f"/stop_{os.getpid()}_{i}"
            driver = Driver(context, ns)
            logs = [tempfile.TemporaryFile("w+") for _ in NAMES]  # noqa: SIM115 (closed below)
            procs = [subprocess.Popen(
                [executable(name), "--ros-args", "-r", f"__ns:={ns}", "-p",
                 "publish_markers:=false", "-p", "max_age:=0.0", "-p", "trigger:=lockstep"],
                env=ros_env,
                stdout=subprocess.DEVNULL, stderr=log, text=True)
                for name, log in zip(NAMES, logs, strict=True)]
            processes.extend(procs)
            # the corrector advertises ego/cmd_accel once it matched the predictor
            driver.spin_until(lambda d=driver: d.pub_ego.get_subscription_count() >= 2
                              and d.sub_cmd.get_publisher_count() >= 1, 60, "the graph")
            # the moment: after 0-2 answered ticks, idle (one round in four) or busy: the
            # first ticks of a stream answered, later ones queued or being solved
            for _ in range(i % 3):
                driver.spin_until(driver.answered(len(driver.commands) + 1), 30, "a command")
            if i % 4:  # a stream of ticks, faster than they are planned
                answered = len(driver.commands)
                driver.spin_until(lambda d=driver, n=answered: (
                    d.tick(), len(d.commands) >= n + STREAM)[1], 30, "the stream's commands")
            sig = signal.SIGINT if i == ROUNDS - 1 else signal.SIGTERM
            for proc in procs:
                proc.send_signal(sig)
            if i % 4:  # and more input while they stop
                for _ in range(FLOOD):
                    driver.tick()
            for name, proc, log in zip(NAMES, procs, logs, strict=True):
                proc.wait(timeout=30)
                log.seek(0)
                stops.append((name, sig.name, i, proc.returncode, log.read()))
                log.close()
            driver.close()
    finally:
        context.try_shutdown()
    bad = [(name, sig, i, rc, err[-2000:]) for name, sig, i, rc, err in stops
           if rc != 0 or "Traceback" in err or "Error" in err]
    assert not bad, bad
    assert sum(s[1] == "SIGTERM" for s in stops) == 20 and len(stops) == 22
