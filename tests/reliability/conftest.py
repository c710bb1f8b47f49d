"""Fixtures of the reliability tests: an in-process predictor + corrector fed by a driver
node over real DDS topics (this worker's domain, localhost only, a namespace per graph),
and the ROS graph fixtures of tests/ros (executables, child environment, waits).

The driver stamps its ticks on the nodes' own (wall) clock, so ``max_age`` sees real ages:
tick k of a graph is stamped ``t0 + k dt`` with ``t0`` :data:`HEADROOM` after the next whole
second, so a tick's age stays < 0 unless a test backdates one, also where the ticks run
slower than real time (a loaded machine).
"""

from __future__ import annotations

import itertools
import math
import os
import time
from collections.abc import Iterator, Sequence
from typing import Any

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from trajectory_msgs.msg import MultiDOFJointTrajectory

from pcpg_msgs_py import (
    AGENTS_ODOM,
    CMD,
    CORRECTED,
    DIAGNOSTICS,
    EGO_ODOM,
    PREDICTION,
    Observation,
    from_accel,
    from_trajectory,
    qos_profile,
    read_diagnostics,
    seconds_to_ns,
    to_odometry,
)
from pcpg_planner.nodes.corrector_node import CorrectorNode
from pcpg_planner.nodes.predictor_node import PredictorNode

from ..ros.conftest import CONFIG, ROOT, executable, processes, ros_env, wait_for

__all__ = ["CONFIG", "FUZZ_EXAMPLES", "ROOT", "Graph", "executable", "processes", "ros_env",
           "wait_for"]

FUZZ_EXAMPLES = 10_000 if os.environ.get("HYPOTHESIS_PROFILE") == "soak" else 200
"""Examples per fuzz test: 200 in CI, 10 000 with ``HYPOTHESIS_PROFILE=soak``."""

DT = 0.5
HEADROOM = 30.0
"""[s] How far ahead of the wall clock a graph's tick 0 is stamped. With ``t0`` the next
whole second alone, a first tick (its problems built) that took 2 s on a loaded machine
left tick 1 1.4 s old, over the nodes' 1 s ``max_age``, and braked (a clean-clone CI run
beside two busy processes and other sessions, 2026-12-25); the nodes take stamps ahead of
their clock as they come."""
_graphs = itertools.count()
WAIT = 60.0
"""[s] How long a graph waits for a condition (matching, a tick's answer) before the test
fails: generous, since a wait on a condition ends as soon as it holds, and on a loaded
machine (load 20 on 2 cores) a node gets a tenth of a core."""


def odom(agent_id: str, stamp: float, position: Sequence[float],
         velocity: Sequence[float]) -> Odometry:
    """nav_msgs/Odometry of one agent (any values: NaN and absurd ones included)."""
    msg = to_odometry(Observation(agent_id=agent_id or "x", stamp=max(stamp, 0.0),
                                  position=(0.0, 0.0), velocity=(0.0, 0.0), yaw=math.pi / 2))
    msg.child_frame_id = agent_id
    msg.pose.pose.position.x, msg.pose.pose.position.y = map(float, position)
    msg.twist.twist.linear.x, msg.twist.twist.linear.y = map(float, velocity)
    return msg


class Graph:
    """Predictor + corrector nodes (or the corrector alone) and a driver, one executor."""

    def __init__(self, *, predictor: dict[str, Any] | None = None,
                 corrector: dict[str, Any] | None = None, with_predictor: bool = True,
                 remaps: dict[str, str] | None = None, input_qos: Any = None,
                 wait_for_matching: bool = True) -> None:
        """``remaps``: the nodes' topic remaps (the driver publishes the odometry and
        listens to the command on the remapped names); ``input_qos``: the driver's
        odometry QoS (default the contract's offered profile)."""
        self.ns = f"/rel_{os.getpid()}_{next(_graphs)}"
        self.context = Context()
        self.context.init(args=[])
        remaps = remaps or {}
        args = ["--ros-args", "-r", f"__ns:={self.ns}"]
        for old, new in remaps.items():
            args += ["-r", f"{old}:={new}"]
        base = {"publish_markers": False, "trigger": "lockstep"}
        self.nodes: list[Node] = []
        if with_predictor:
            self.predictor = PredictorNode(context=self.context, cli_args=args,
                                           parameter_overrides=_params({**base,
                                                                        **(predictor or {})}))
            self.nodes.append(self.predictor)
        self.corrector = CorrectorNode(context=self.context, cli_args=args,
                                       parameter_overrides=_params({**base, **(corrector or {})}))
        self.nodes.append(self.corrector)
        self.driver = Node("driver", namespace=self.ns, context=self.context)
        self.nodes.append(self.driver)
        self.pub_ego = self.driver.create_publisher(
            Odometry, remaps.get(EGO_ODOM, EGO_ODOM), input_qos or qos_profile(EGO_ODOM))
        self.pub_agents = self.driver.create_publisher(
            Odometry, remaps.get(AGENTS_ODOM, AGENTS_ODOM), input_qos or qos_profile(AGENTS_ODOM))
        self.commands: dict[int, tuple[float, float]] = {}
        self.status: dict[int, tuple[str, str, dict[str, str]]] = {}  # corrector's
        self.pstatus: dict[int, tuple[str, str, dict[str, str]]] = {}  # predictor's
        self.driver.create_subscription(AccelStamped, remaps.get(CMD, CMD), self._on_cmd,
                                        qos_profile(CMD))
        self.driver.create_subscription(DiagnosticArray, DIAGNOSTICS, self._on_diag,
                                        qos_profile(DIAGNOSTICS))
        self.predictions: dict[int, Any] = {}
        self.corrected: dict[int, Any] = {}
        for topic, table in ((PREDICTION, self.predictions), (CORRECTED, self.corrected)):
            self.driver.create_subscription(
                MultiDOFJointTrajectory, topic,
                lambda m, t=table: m.points and t.__setitem__(
                    seconds_to_ns(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec),
                    from_trajectory(m)), qos_profile(topic))
        self.executor = SingleThreadedExecutor(context=self.context)
        for node in self.nodes:
            self.executor.add_node(node)
        self.taken: dict[int, int] = {}
        self._counted: list[Any] = []
        self.count_inputs()
        self.t0 = math.ceil(time.time()) + HEADROOM  # ticks ahead of the clock: age < 0
        subs = (2 if with_predictor else 1) if wait_for_matching else 0
        self.spin_until(lambda: self.pub_ego.get_subscription_count() >= subs
                        and self.pub_agents.get_subscription_count() >= subs, WAIT, "matching")

    def count_inputs(self) -> None:
        """Count the agents each planner node's odometry input takes in (:meth:`send`
        waits for them); again after an activation, which creates a fresh input."""
        for node in self.nodes:
            if hasattr(getattr(node, "input", None), "assembler") \
                    and node.input not in self._counted:  # trigger lockstep's input
                self._counted.append(node.input)  # held: no id of a freed one is reused
                self.taken[id(node)] = 0
                node.input.assembler.add_agent = self._counting(node.input.assembler.add_agent,
                                                                id(node))
            elif getattr(node, "input", 1) is None:  # an inactive node takes nothing in
                self.taken.pop(id(node), None)

    def _on_cmd(self, msg: AccelStamped) -> None:
        cmd = from_accel(msg)
        self.commands[seconds_to_ns(cmd.stamp)] = cmd.acceleration

    def _on_diag(self, msg: DiagnosticArray) -> None:
        ns = seconds_to_ns(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
        for name, (level, text, values) in read_diagnostics(msg).items():
            table = self.status if name == "pcpg_corrector" else self.pstatus
            table[ns] = (level.value, text, values)

    def _counting(self, add: Any, key: int) -> Any:
        def counted(obs: Any) -> Any:
            self.taken[key] += 1
            return add(obs)
        return counted

    def stamp(self, k: float) -> float:
        return self.t0 + k * DT

    def predictor_status(self, stamp: float, timeout: float = WAIT
                         ) -> tuple[str, str, dict[str, str]]:
        """The predictor's status of the tick stamped ``stamp``, once it is in: the
        predictor publishes it after its prediction, so it can arrive after the
        corrector's answer that :meth:`tick` waits for."""
        ns = seconds_to_ns(stamp)
        self.spin_until(lambda: ns in self.pstatus, timeout,
                        f"the predictor's status of t={stamp}")
        return self.pstatus[ns]

    def spin_until(self, condition: Any, timeout: float, what: str) -> None:
        end = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > end:
                pytest.fail(f"timed out after {timeout} s waiting for {what}")
            self.executor.spin_once(timeout_sec=0.01)

    def send(self, stamp: float, ego: Odometry | None, agents: Sequence[Odometry]) -> None:
        """The agents first, then (once every node has taken them in) the ego."""
        want = {k: v + len(agents) for k, v in self.taken.items()}
        for msg in agents:
            self.pub_agents.publish(msg)
        self.spin_until(lambda: all(self.taken[k] >= v for k, v in want.items()
                                    if k in self.taken), WAIT, "the agents taken in")
        if ego is not None:
            self.pub_ego.publish(ego)

    def tick(self, k: float, *, others: dict[str, tuple[tuple[float, float],
                                                        tuple[float, float]]] | None = None,
             extra: Sequence[Odometry] = (), ego: bool = True, stamp: float | None = None,
             wait: bool = True, timeout: float = WAIT) -> tuple[tuple[float, float] | None,
                                                               tuple[str, str, dict[str, str]]
                                                               | None]:
        """Send tick k (ego driving north at 5 m/s, ``others`` by id: (position,
        velocity); default one oncoming car 'v2') after ``extra`` raw agent messages; wait for
        the command answering it and the corrector's status. Returns (command, status)."""
        t = self.stamp(k) if stamp is None else stamp
        if others is None:
            others = {"v2": ((0.5, 60.0 - 5.0 * k), (0.0, -5.0))}
        agents = list(extra) + [odom(i, t, p, v) for i, (p, v) in others.items()]
        self.send(t, odom("ego", t, (0.0, 2.5 * k), (0.0, 5.0)) if ego else None, agents)
        ns = seconds_to_ns(t)
        if not wait:
            return None, None
        self.spin_until(lambda: ns in self.commands and ns in self.status
                        and ns in self.corrected, timeout,
                        f"the command answering t={t}")
        return self.commands[ns], self.status[ns]

    def close(self) -> None:
        self.executor.shutdown()
        for node in self.nodes:
            node.destroy_node()
        self.context.try_shutdown()


def _params(values: dict[str, Any]) -> list[Parameter]:
    return [Parameter(k, value=v) for k, v in values.items()]


@pytest.fixture
def graph_factory() -> Iterator[Any]:
    made: list[Graph] = []

    def make(**kwargs: Any) -> Graph:
        made.append(Graph(**kwargs))
        return made[-1]

    yield make
    for g in made:
        g.close()


class Listener:
    """A node in the test process that records a namespace's commands, ego odometry and
    diagnostics (for graphs run as separate processes)."""

    def __init__(self, ns: str) -> None:
        self.context = Context()
        self.context.init(args=[])
        self.node = Node("listener", namespace=ns, context=self.context)
        self.commands: dict[int, tuple[float, float]] = {}
        self.ego: dict[int, tuple[float, float]] = {}
        self.status: dict[int, tuple[str, str, dict[str, str]]] = {}
        self.sub_cmd = self.node.create_subscription(AccelStamped, CMD, self._on_cmd,
                                                     qos_profile(CMD))
        self.node.create_subscription(Odometry, EGO_ODOM, self._on_ego, qos_profile(EGO_ODOM))
        self.node.create_subscription(Odometry, AGENTS_ODOM, lambda m: None,
                                      qos_profile(AGENTS_ODOM))  # a 3rd subscriber to wait for
        self.node.create_subscription(DiagnosticArray, DIAGNOSTICS, self._on_diag,
                                      qos_profile(DIAGNOSTICS))
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def _on_cmd(self, msg: AccelStamped) -> None:
        cmd = from_accel(msg)
        self.commands[seconds_to_ns(cmd.stamp)] = cmd.acceleration

    def _on_ego(self, msg: Odometry) -> None:
        ns = seconds_to_ns(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
        self.ego[ns] = (msg.twist.twist.linear.x, msg.twist.twist.linear.y)

    def _on_diag(self, msg: DiagnosticArray) -> None:
        ns = seconds_to_ns(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
        for name, (level, text, values) in read_diagnostics(msg).items():
            if name == "pcpg_corrector":
                self.status[ns] = (level.value, text, values)

    def spin_until(self, condition: Any, timeout: float, what: str) -> None:
        end = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > end:
                pytest.fail(f"timed out after {timeout} s waiting for {what}")
            self.executor.spin_once(timeout_sec=0.01)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


@pytest.fixture
def listener_factory() -> Iterator[Any]:
    made: list[Listener] = []

    def make(ns: str) -> Listener:
        made.append(Listener(ns))
        return made[-1]

    yield make
    for item in made:
        item.close()
