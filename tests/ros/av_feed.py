"""The rate-trigger tests' harness (test_rate_trigger.py, test_forward_jump.py): the two
planner executables with the README's integration command line (params file, the "Into
an existing AV graph" remaps in a namespace of their own, /clock inside it so another
test session's clock cannot move it), a listener of their outputs, and the stand-in
tracker (standin_tracker.py) feeding them until its run ends."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from trajectory_msgs.msg import MultiDOFJointTrajectory

from pcpg_msgs_py import (
    CMD,
    CORRECTOR_STATUS,
    from_trajectory,
    parse_status,
    qos_profile,
    read_diagnostics,
)
from pcpg_msgs_py.stamps import time_to_ns

from .conftest import CONFIG, executable

STANDIN = Path(__file__).with_name("standin_tracker.py")
RATE_HZ = 2.0  # the default
PERIOD = 1.0 / RATE_HZ


@dataclasses.dataclass(frozen=True)
class Graph:
    """The namespaced topics of one test's graph."""

    ns: str

    @classmethod
    def named(cls, prefix: str) -> Graph:
        return cls(f"/{prefix}_{os.getpid()}")

    @property
    def remaps(self) -> list[str]:
        return ["-r", f"__ns:={self.ns}", "-r", "ego/odom:=localization/odometry",
                "-r", "agents/odom:=perception/tracks", "-r", "/clock:=clock"]

    @property
    def ego(self) -> str:
        return f"{self.ns}/localization/odometry"

    @property
    def agents(self) -> str:
        return f"{self.ns}/perception/tracks"

    @property
    def commands(self) -> str:
        return f"{self.ns}/control/accel_cmd"

    @property
    def diagnostics(self) -> str:
        return f"{self.ns}/diagnostics"


@dataclasses.dataclass
class FeedRun:
    """What the listener got during one feed, and the planners' logs."""

    commands: list[tuple[float, int]]  #: (wall receipt, stamp ns)
    statuses: list[tuple[float, int, Any]]  #: (wall receipt, stamp ns, corrector status)
    trajectories: dict[str, list[tuple[float, Any]]]  #: topic -> (wall receipt, data)
    text: dict[str, str]  #: executable -> its log
    record: Path  #: the stand-in's JSON lines
    running: list[int | None]  #: the planners' poll() when the feed ended (None: up)
    returncodes: list[int | None]  #: after SIGTERM


def spin_until(executor: SingleThreadedExecutor, condition: Callable[[], bool],
               timeout: float, what: str) -> None:
    end = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > end:
            pytest.fail(f"timed out after {timeout} s waiting for {what}")
        executor.spin_once(timeout_sec=0.05)


def run_feed(ros_env: dict[str, str], processes: list[subprocess.Popen[Any]], tmp_path: Path,
             graph: Graph, standin_args: Sequence[str], *, duration: float,
             trajectories: Sequence[str] = ()) -> FeedRun:
    """Start the predictor and the corrector on ``graph``, wait until both are on its
    topics, run the stand-in with ``standin_args`` to its end (plus 2 s for the last
    decision's messages), then stop the planners with SIGTERM. ``trajectories``: the
    relative trajectory topics to keep as well."""
    common = ["--ros-args", "--params-file", str(CONFIG), *graph.remaps,
              "-p", "use_sim_time:=true", "-p", "publish_markers:=false"]
    logs = {name: tmp_path / f"{name}.log" for name in ("pcpg-predictor", "pcpg-corrector")}
    planners = []
    for name, extra in (("pcpg-predictor", []),
                        ("pcpg-corrector", ["-r", "ego/cmd_accel:=control/accel_cmd"])):
        with open(logs[name], "w") as log:
            planners.append(subprocess.Popen([executable(name), *common, *extra],
                                             env=ros_env, stdout=log, stderr=subprocess.STDOUT))
            processes.append(planners[-1])
    context = Context()
    context.init(args=[])
    listener = Node("listener", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(listener)
    commands: list[tuple[float, int]] = []
    statuses: list[tuple[float, int, Any]] = []
    kept: dict[str, list[tuple[float, Any]]] = {topic: [] for topic in trajectories}
    listener.create_subscription(AccelStamped, graph.commands, lambda m: commands.append(
        (time.time(), time_to_ns(m.header.stamp))), qos_profile(CMD))
    listener.create_subscription(DiagnosticArray, graph.diagnostics, lambda m: statuses.extend(
        (time.time(), time_to_ns(m.header.stamp), parse_status(CORRECTOR_STATUS, values))
        for name, (_, _, values) in read_diagnostics(m).items() if name == CORRECTOR_STATUS),
        10)
    for topic, table in kept.items():
        listener.create_subscription(
            MultiDOFJointTrajectory, f"{graph.ns}/{topic}",
            lambda m, t=table: m.points and t.append((time.time(), from_trajectory(m))),
            qos_profile(topic))
    record = tmp_path / "standin.jsonl"
    try:
        spin_until(executor, lambda: listener.count_subscribers(graph.ego) >= 2
                   and listener.count_subscribers(graph.agents) >= 2
                   and listener.count_publishers(graph.commands) >= 1, 120,
                   "both planners on the remapped topics")
        standin = subprocess.Popen(
            [sys.executable, str(STANDIN), "--ego-topic", graph.ego,
             "--agents-topic", graph.agents, "--clock-topic", f"{graph.ns}/clock",
             *standin_args, "--log", str(record)],
            env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        processes.append(standin)
        spin_until(executor, lambda: standin.poll() is not None, duration + 60,
                   "the stand-in tracker's run")
        assert standin.returncode == 0, standin.stdout.read() if standin.stdout else ""
        end = time.monotonic() + 2.0  # the last decision's messages in flight
        spin_until(executor, lambda: time.monotonic() > end, 5.0, "the last messages")
    finally:
        listener.destroy_node()
        context.try_shutdown()
    running = [proc.poll() for proc in planners]  # nothing crashed during the run
    for proc in planners:
        proc.terminate()
        proc.wait(timeout=20)
    return FeedRun(commands, statuses, kept, {n: p.read_text() for n, p in logs.items()},
                   record, running, [proc.returncode for proc in planners])
