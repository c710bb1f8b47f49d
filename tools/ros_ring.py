"""The floor under ``pcpg bench --ros``: three rclpy hops in a ring, with no planner work.

A driver node publishes a message on ``ring/hop0``; relay 1 republishes it (the same
serialized bytes, raw subscriptions: no decoding) on ``ring/hop1``, relay 2 on ``ring/hop2``,
and the driver's callback on ``ring/hop2`` stamps the round and sends the next one: the
three hops of a lockstep tick (sim -> predictor -> corrector -> sim) with the same
executor, the same QoS as ``pcpg/prediction`` and ``ego/cmd_accel`` (reliable, keep last
10) and a payload of a prediction's size, but no message building, no solve and no
status. ``three processes``: the relays are two more OS processes; ``one process``: the
three nodes on one executor. The two alternate ``--repeats`` times, so they see the same
load. The round trip of the real graph minus its stages cannot go below this ring's.

    ROS_DOMAIN_ID=17 .venv/bin/python tools/ros_ring.py [--rounds 300] [--executor lean]

Prints, per transport, the median/p90/max round trip (minus the relays' ``--work``) over
the rounds after the first ``--warmup`` ones [ms] and the driver process's CPU time per
round. ``--work 0.002`` keeps each relay busy 2 ms per round, as a stage would, so the
processes sleep between their turns as in the graph.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from typing import Any

QOS_DEPTH = 10  # as pcpg/prediction and ego/cmd_accel (pcpg_msgs_py.topics)
RESEND_S = 1.0  # a round not back in this long (a hop not matched yet) is sent again


def _qos() -> Any:
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=QOS_DEPTH,  # type: ignore[no-untyped-call]
                      reliability=ReliabilityPolicy.RELIABLE)


def _payload(size: int) -> bytes:
    """A serialized std_msgs/String of ``size`` characters (little-endian CDR)."""
    text = b"x" * size + b"\0"
    return b"\x00\x01\x00\x00" + len(text).to_bytes(4, "little") + text


def _relay(context: Any, k: int, work: float) -> Any:
    """A node that republishes ``ring/hop<k-1>`` on ``ring/hop<k>`` as it came, after
    ``work`` s of busy CPU (a stand-in for a stage: the other processes sleep meanwhile)."""
    from rclpy.node import Node
    from std_msgs.msg import String

    node = Node(f"ring_relay{k}", context=context)
    pub = node.create_publisher(String, f"ring/hop{k}", _qos())

    def relay(msg: bytes) -> None:
        end = time.perf_counter() + work
        while time.perf_counter() < end:
            pass
        pub.publish(msg)

    node.create_subscription(String, f"ring/hop{k - 1}", relay, _qos(), raw=True)
    return node


class _Driver:
    """Sends ``ring/hop0`` and times the round until ``ring/hop2`` brings it back."""

    def __init__(self, context: Any, rounds: int, size: int) -> None:
        from rclpy.node import Node
        from std_msgs.msg import String

        self.node = Node("ring_driver", context=context)
        self.pub = self.node.create_publisher(String, "ring/hop0", _qos())
        self.sub = self.node.create_subscription(String, "ring/hop2", self.on_back, _qos(),
                                                 raw=True)
        self.data, self.rounds = _payload(size), rounds
        self.trips: list[float] = []
        self.resent = 0
        self.sent = 0.0

    def send(self) -> None:
        self.sent = time.perf_counter()
        self.pub.publish(self.data)

    def on_back(self, _msg: bytes) -> None:
        self.trips.append(time.perf_counter() - self.sent)
        if len(self.trips) < self.rounds:
            self.send()

    def run(self, executor: Any, ready: Any) -> float:
        """Spin until every round is back (resending a lost first round); the CPU time
        [s] of this process over the rounds."""
        while not ready():
            executor.spin_once(timeout_sec=0.05)
        cpu = time.process_time()
        self.send()
        while len(self.trips) < self.rounds:
            executor.spin_once(timeout_sec=0.05)
            if not self.trips and time.perf_counter() - self.sent > RESEND_S:
                self.resent += 1  # a relay matched after the first send: send again
                self.send()
        return time.process_time() - cpu


def _figures(driver: _Driver, cpu: float, warmup: int, work: float) -> dict[str, Any]:
    trips = [1e3 * (t - 2.0 * work) for t in driver.trips[warmup:]]
    trips.sort()
    return {"rounds": len(trips), "median_ms": statistics.median(trips),
            "p90_ms": trips[int(0.9 * (len(trips) - 1))], "max_ms": trips[-1],
            "cpu_ms_per_round": 1e3 * cpu / len(driver.trips), "resent": driver.resent}


def _ring(processes: bool, args: argparse.Namespace) -> dict[str, Any]:
    import rclpy
    from rclpy.context import Context

    from pcpg_planner.nodes.executors import create_executor

    context = Context()
    rclpy.init(context=context)
    children: list[subprocess.Popen[bytes]] = []
    try:
        executor = create_executor(args.executor, context=context)
        driver = _Driver(context, args.rounds + args.warmup, args.size)
        executor.add_node(driver.node)
        if processes:
            children = [subprocess.Popen([sys.executable, __file__, "--relay", str(k),
                                          "--executor", args.executor,
                                          "--work", str(args.work)])
                        for k in (1, 2)]
        else:
            for k in (1, 2):
                executor.add_node(_relay(context, k, args.work))
        def ready() -> bool:
            return driver.pub.get_subscription_count() >= 1 \
                and driver.sub.get_publisher_count() >= 1

        cpu = driver.run(executor, ready)
        return _figures(driver, cpu, args.warmup, args.work)
    finally:
        for child in children:
            child.terminate()
        for child in children:
            child.wait(timeout=20)
        rclpy.shutdown(context=context)


def _relay_main(k: int, executor_name: str, work: float) -> int:
    import signal

    import rclpy
    from rclpy.context import Context
    from rclpy.signals import SignalHandlerOptions

    from pcpg_planner.nodes.executors import create_executor

    context = Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    executor = create_executor(executor_name, context=context)
    executor.add_node(_relay(context, k, work))
    stop: list[bool] = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(True))
    while not stop:
        executor.spin_once(timeout_sec=0.1)
    rclpy.shutdown(context=context)
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--rounds", type=int, default=300, help="timed rounds (default 300)")
    p.add_argument("--warmup", type=int, default=20, help="untimed first rounds (20)")
    p.add_argument("--size", type=int, default=1380,
                   help="payload characters (default 1380: 1389 bytes, about a 2-agent, "
                        "4-step pcpg/prediction's 1388)")
    p.add_argument("--repeats", type=int, default=2, help="alternations (default 2)")
    p.add_argument("--executor", choices=("lean", "single", "events"), default="lean")
    p.add_argument("--work", type=float, default=0.0,
                   help="[s] busy CPU per relay before it republishes (a stage's stand-in; "
                        "default 0); the figures are the round trip minus twice this")
    p.add_argument("--relay", type=int, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.relay is not None:
        return _relay_main(args.relay, args.executor, args.work)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    load = os.getloadavg()[0]
    out: dict[str, Any] = {"executor": args.executor, "work_s": args.work,
                           "three_processes": [], "one_process": []}
    for _ in range(args.repeats):
        out["one_process"].append(_ring(False, args))
        out["three_processes"].append(_ring(True, args))
    out["load_1min"] = [load, os.getloadavg()[0]]
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
