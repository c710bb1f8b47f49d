"""``pcpg run``: the sim, predictor and corrector nodes composed in one process.

The nodes (and, with ``record``, a recorder node) share one rclpy context and one
executor; no launch system. They talk over DDS exactly as three processes would (same
topics, QoS and parameters), so the run is the ROS graph, and its ego trajectory equals
``simulate()``'s for the same scenario, parameters and seed.

The executor is single-threaded by default (``lean``: rclpy's ``SingleThreadedExecutor``
whose waits hold the per-tick entities, every entity at least every 50 ms,
:mod:`pcpg_planner.nodes.lean_executor`; ``single``: rclpy's as it is), on purpose: with
rclpy's ``MultiThreadedExecutor`` (Jazzy, rclpy 7.1) an entity whose task is queued but not yet
running is put into the next wait set again and found ready again, so the spinning thread
loops while holding the GIL and starves the worker threads; measured on oncoming, a 30-tick
lockstep run took 15-33 s of wall time instead of 0.8 s, with 2-4 ticks timing out. The
GIL gives threads no parallelism here anyway. ``executor="multi"`` keeps the other one.
``executor="events"`` is rclpy's EventsExecutor (:mod:`pcpg_planner.nodes.executors`:
no wait set rebuilt per callback, a lower per-tick overhead; not with the live view,
whose guard condition it refuses). It is spun one callback at a time (``spin_once``):
its ``spin_until_future_complete`` looks at its timeout only when its event queue is
empty, which in one process, where every callback queues the next message, it never is
until the run ends (a SIGINT then waited for the end of a 100 s run).

The parameters come from the scenario's parameter file (``config/<scenario>.yaml`` or
``config``), checked by the same schema as ``pcpg sim``; with ``record`` the bag gets every
contract topic and, first, the parameters used (``pcpg/parameters``). The run uses the
current ``ROS_DOMAIN_ID``: two runs at once on one domain would see each other's topics.

Ctrl-C (SIGINT) stops the run cleanly: while the graph spins, a handler of our own (not
Python's default, which raises ``KeyboardInterrupt`` wherever the main thread is, and
inside an rclpy pybind11 call that surfaces as a ``RuntimeError`` that aborts the bag) only
sets a flag; the spin loop sees it within ``_POLL`` s, the last messages are drained into
the bag, the nodes and the context are shut down, the bag is closed (``metadata.yaml``), and
then ``KeyboardInterrupt`` is raised (``pcpg`` exits 130). A second SIGINT while that is
under way gets Python's default behaviour back (abort at once: the bag is kept, marked).
"""

from __future__ import annotations

import contextlib
import dataclasses
import signal
import threading
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from rclpy.context import Context
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.parameter import Parameter

from pcpg_msgs_py import (
    AGENTS_ODOM,
    EGO_ODOM,
    MESSAGE_TYPES,
    PARAMETERS,
    BagWriter,
    message_type,
    qos_profile,
)
from pcpg_planner.core.errors import ConfigError, PCPGError
from pcpg_planner.core.params import load_yaml_sections, to_mapping
from pcpg_planner.nodes.corrector_node import CorrectorNode
from pcpg_planner.nodes.executors import EXECUTORS, create_executor
from pcpg_planner.nodes.live_view import LiveViewOptions, attach_live_view
from pcpg_planner.nodes.predictor_node import PredictorNode

from .core.loader import default_config_path, load_scenario
from .core.world import RunMetrics, RunTrace
from .lockstep import LOCKSTEP_TIMEOUT, lockstep_watchdogs
from .nodes.sim_node import SimNode

__all__ = ["EXECUTORS", "Recorder", "RosRun", "run_ros", "unmatched"]



@dataclasses.dataclass
class RosRun:
    """The outcome of one ``pcpg run``."""

    summary: dict[str, Any]  #: the sim's summary (metrics, timing) plus the method
    trace: RunTrace
    metrics: RunMetrics
    parameters: dict[str, Any]  #: what was recorded as the run's parameters
    bag: Path | None


def _import_type(name: str) -> type:
    import importlib

    package, kind, cls = name.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), cls)


class Recorder(Node):
    """Writes every contract topic into a rosbag2 MCAP bag.

    Each message keeps its header stamp and is logged at its *receive* time: the
    recorder's clock when the message reached it (sim time with ``use_sim_time``, as
    ``pcpg run`` records; the wall clock otherwise, as on a live graph), which is what
    ``ros2 bag record`` does. So messages with and without a header (``/clock``, the
    parameters) share one time line, and a bag of wall-clock stamps spans its run in a
    viewer, not the decades back to a zero stamp. The replay reads the header stamps
    (:func:`pcpg_sim.replay.bag.stamp_ns`), so it does not depend on the log times.
    """

    def __init__(self, writer: BagWriter, parameters: Mapping[str, Any], *,
                 use_sim_time: bool = False, **kwargs: Any) -> None:
        overrides = [*kwargs.pop("parameter_overrides", []),
                     Parameter("use_sim_time", value=use_sim_time)]
        super().__init__("pcpg_recorder", parameter_overrides=overrides, **kwargs)
        self.writer = writer
        self.count = 0
        writer.write_parameters(parameters, stamp_ns=self._now_ns())
        for topic in MESSAGE_TYPES:
            if topic == PARAMETERS:
                continue  # written above, once
            sub = self.create_subscription(_import_type(message_type(topic)), topic,
                                           lambda m, t=topic: self._write(t, m),
                                           qos_profile(topic))
            self.get_logger().debug(f"recording {sub.topic_name}")
        self._names = {t: self.resolve_topic_name(t) for t in MESSAGE_TYPES}

    def _now_ns(self) -> int:
        return max(int(self.get_clock().now().nanoseconds), 0)

    def _write(self, topic: str, msg: Any) -> None:
        self.writer.write(self._names[topic], msg, self._now_ns())
        self.count += 1


def unmatched(nodes: list[Node]) -> list[str]:
    """The contract-topic readers among ``nodes`` that have not matched every writer of
    their topic among ``nodes`` yet, as ``node <- topic (matched/writers)``.

    Matching is asynchronous (DDS discovery), also within one process: a reader not yet
    matched when the first message goes out never gets it. ``pcpg run`` holds its first
    tick until this is empty, so the recorder has every recorded topic (the predictor's
    ``pcpg/prediction`` included, which no odometry count tells) and the sim every output
    it collects, from tick 0 on."""
    writers: dict[str, int] = {}
    for node in nodes:
        for pub in node.publishers:
            writers[pub.topic_name] = writers.get(pub.topic_name, 0) + 1
    missing = []
    for node in nodes:
        contract = {node.resolve_topic_name(t) for t in MESSAGE_TYPES}
        for sub in node.subscriptions:
            want = writers.get(sub.topic_name, 0)
            if sub.topic_name in contract and (have := sub.get_publisher_count()) < want:
                missing.append(f"{node.get_name()} <- {sub.topic_name} ({have}/{want})")
    return missing


def _drain(spinner: Executor, recorder: Recorder, *, idle: float = 0.2,
           limit: float = 5.0) -> None:
    """Spin until the recorder got nothing new for ``idle`` s (at most ``limit`` s)."""
    start = last_change = time.monotonic()
    count = recorder.count
    while time.monotonic() - last_change < idle and time.monotonic() - start < limit:
        spinner.spin_once(timeout_sec=idle / 4)
        if recorder.count != count:
            count, last_change = recorder.count, time.monotonic()


_POLL = 0.1
"""[s] longest wait of the spin loop, so a SIGINT stops it within this time."""


class _Interrupt:
    """SIGINT -> a flag (installed in the main thread only, restored on exit)."""

    def __init__(self) -> None:
        self.raised = False
        self._previous: Any = None

    def __enter__(self) -> _Interrupt:
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def _handle(self, signum: int, frame: Any) -> None:
        self.raised = True
        signal.signal(signal.SIGINT, signal.default_int_handler)  # a 2nd Ctrl-C aborts

    def __exit__(self, *exc: object) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)


#: Lockstep asks for every tick's command, so the planners read this simulator's odometry
#: reliably (the standard QoS override parameters): a best-effort reader (the nodes'
#: default, for foreign feeds) loses a sample sent before it matched the sim's writer, and
#: the lockstep tick would then wait out its timeout unanswered.
LOCKSTEP_INPUT_QOS = {f"qos_overrides./{topic}.subscription.reliability": "reliable"
                      for topic in (EGO_ODOM, AGENTS_ODOM)}


def _overrides(values: Mapping[str, Any]) -> list[Parameter]:
    return [Parameter(k, value=v) for k, v in values.items()]


def run_ros(scenario: str = "oncoming", *, seed: int = 0, run: int = 0, method: str = "pcpg",
            config: str | Path | None = None, free_run: bool = False, speed: float = 1.0,
            timeout: float = LOCKSTEP_TIMEOUT, record: str | Path | None = None,
            markers: bool = True, executor: str = "lean",
            live_view: LiveViewOptions | None = None,
            prediction_timeout: float | None = None) -> RosRun:
    """Run ``scenario`` through the three nodes in this process; return its outcome.

    ``executor`` is ``"lean"`` (the default: one SingleThreadedExecutor that waits on
    the per-tick entities, :mod:`pcpg_planner.nodes.lean_executor`), ``"single"`` (one
    SingleThreadedExecutor as rclpy has it),
    ``"events"`` (rclpy's EventsExecutor) or ``"multi"`` (rclpy's MultiThreadedExecutor,
    one thread per node and one spare); see the module notes.
    ``live_view`` serves the contract topics on a Foxglove WebSocket
    (:mod:`pcpg_planner.nodes.live_view`) from before the first tick.
    ``prediction_timeout`` [s] overrides the corrector's wait for the predictor (None: in
    lockstep, half of ``timeout``, :func:`pcpg_sim.lockstep.lockstep_watchdogs`; free-run,
    the node's default): the golden runs wait as long as the lockstep tick does, so a first
    tick slowed by a busy machine is never answered by the braking fallback.
    """
    if executor not in EXECUTORS:
        raise ConfigError(f"Unknown executor {executor!r}; use one of {', '.join(EXECUTORS)}.")
    if executor == "events" and live_view is not None:
        raise ConfigError("The live view needs the single or multi executor (the events "
                          "executor does not support its guard condition).")
    path = Path(config) if config is not None else default_config_path(scenario)
    checked = load_scenario(scenario, path)  # refuse bad parameters before any node starts
    sections = load_yaml_sections(path)
    schema = {f"{section}.{k}": v for section in ("planner", "scenario")
              for k, v in sections.get(section, {}).items()}
    planning = {**{f"planner.{k}": v for k, v in sections.get("planner", {}).items()},
                "use_sim_time": True, "publish_markers": markers, "trigger": "lockstep",
                "model": checked.model.value,
                # what the scenario tells the planner nodes beyond the file (highway4:
                # the others are path agents, the player cap)
                **getattr(checked, "node_params", {}),
                **(LOCKSTEP_INPUT_QOS if not free_run else {})}
    watchdogs = lockstep_watchdogs(timeout) if not free_run else {}
    if watchdogs:
        planning["ego_timeout"] = watchdogs["ego_timeout"]
    sim_params = {**schema, "scenario_name": scenario, "seed": seed, "run": run,
                  "lockstep": not free_run, "speed": speed, "timeout": timeout,
                  "subscribers": 3 if record else 2}
    parameters = {
        "planner": to_mapping(checked.planner_config), "scenario": to_mapping(checked.config),
        "run": {"scenario_name": scenario, "seed": seed, "run": run, "method": method,
                "model": checked.model.value, **getattr(checked, "node_params", {}),
                "lockstep": not free_run, "speed": speed, "timeout": timeout,
                "config": str(path)}}
    if record is not None and Path(record).exists():
        raise ConfigError(f"The bag folder {str(record)!r} exists already; choose a new one.")
    interrupt = _Interrupt()
    with interrupt, contextlib.ExitStack() as stack:  # unwinds: nodes, context, the bag
        writer = stack.enter_context(BagWriter(record)) if record is not None else None
        context = Context()
        context.init(args=[])
        stack.callback(context.try_shutdown)
        nodes: list[Node] = []
        stack.callback(lambda: [node.destroy_node() for node in nodes])
        nodes.append(PredictorNode(context=context, parameter_overrides=_overrides(planning)))
        waits = ({"prediction_timeout": watchdogs["prediction_timeout"]} if watchdogs else {}) \
            if prediction_timeout is None else {"prediction_timeout": prediction_timeout}
        nodes.append(CorrectorNode(context=context, parameter_overrides=_overrides(
            {**planning, "method": method, **waits})))
        recorder = None
        if writer is not None:
            recorder = Recorder(writer, parameters, use_sim_time=True, context=context)
            nodes.append(recorder)
        if live_view is not None:
            nodes.append(attach_live_view(nodes[0], live_view))
        sim = SimNode(context=context, parameter_overrides=_overrides(sim_params))
        nodes.append(sim)
        graph = list(nodes)
        sim.start_conditions.append(lambda: unmatched(graph))
        spinner = create_executor(executor, context=context, threads=len(nodes) + 1)
        stack.callback(spinner.shutdown)
        for node in nodes:
            spinner.add_node(node)
        per_tick = timeout if not free_run else checked.planner_config.dt / speed
        limit = 30.0 + checked.steps * per_tick
        started = time.monotonic()
        while not (sim.finished.done() or interrupt.raised) \
                and time.monotonic() - started < limit:
            if executor == "events":  # one callback at a time: see the module notes
                spinner.spin_once(timeout_sec=_POLL)
            else:
                spinner.spin_until_future_complete(sim.finished, timeout_sec=_POLL)
        if not (sim.finished.done() or interrupt.raised):
            missing = unmatched(graph)
            raise PCPGError(f"The run did not finish within {limit:.0f} s of wall time"
                            + (f"; not matched: {', '.join(missing)}." if missing else "."))
        if interrupt.raised:  # no new ticks: the drain below ends once the graph is idle
            spinner.remove_node(sim)
        if recorder is not None:  # let the last tick's messages reach the bag
            _drain(spinner, recorder)
    if interrupt.raised:  # everything is closed: now stop the way Ctrl-C does
        raise KeyboardInterrupt
    summary = {**(sim.summary or {}), "method": method, "transport": "ros-in-process"}
    return RosRun(summary=summary, trace=sim.trace, metrics=RunMetrics(**summary["metrics"]),
                  parameters=parameters, bag=Path(record) if record is not None else None)
