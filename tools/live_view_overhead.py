"""Per-tick overhead of the Foxglove live view on ``pcpg run oncoming`` (lockstep, seed 0).

Runs :func:`pcpg_sim.ros_run.run_ros` ``--repeats`` times in each of four modes,
interleaved (off, on, watched, ..., off, on, ...) so a change of machine load hits all:

* ``off``: no live view;
* ``on``: ``--foxglove PORT``, no client (the view then holds no ROS subscription);
* ``watched``: ``--foxglove PORT`` and a Foxglove client (tests/ros/foxglove_client.py,
  in a process of its own as the Foxglove app would be) subscribed to every channel from
  the moment the server is up, counting what it receives; the nodes then also build their
  markers, which they skip while nobody subscribes to ``pcpg/markers``;
* ``watched-no-markers``: the same client subscribed to every channel but the markers.

The figure per run is the sim's ``overhead_ms_median`` (per tick: round trip from
publishing the tick to receiving its command, less the predictor's and corrector's own
solve times) net of the other agent's decision on the same thread, as ``pcpg bench --ros``
reports it; the ratio is each mode's median over the off median. ``cpu_s`` is the process
CPU time of the whole run (all threads: the nodes' start-up with its warm-up, the 30 ticks,
the server's threads), a second figure that load disturbs less than latencies.

    ROS_DOMAIN_ID=57 .venv/bin/python tools/live_view_overhead.py --repeats 5 --json
    ROS_DOMAIN_ID=57 .venv/bin/python tools/live_view_overhead.py --forwarding 20 --repeats 5
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

MODES = ("off", "on", "watched", "watched-no-markers")


def free_port() -> int:
    """A port free now on loopback (the watched mode's client must know it in advance)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def watch(port: int, skip: list[str]) -> int:
    """``--watch PORT``: connect as soon as the server is up, subscribe to every channel but
    ``skip``, count messages until the server goes away; print the count as JSON."""
    from pcpg_msgs_py import MESSAGE_TYPES
    from tests.ros.foxglove_client import FoxgloveClient

    deadline = time.monotonic() + 60.0
    while True:
        try:
            client = FoxgloveClient(f"ws://127.0.0.1:{port}", timeout=5.0)
            break
        except OSError as exc:  # not listening yet
            if time.monotonic() > deadline:
                print(json.dumps({"received": 0, "error": f"no server on {port}: {exc}"}))
                return 1
            time.sleep(0.005)
    received = 0
    with client:
        topics = [t for t in client.advertised(len(MESSAGE_TYPES)) if t not in skip]
        client.subscribe(topics)
        while not client.closed:
            if client.next_message(timeout=1.0) is not None:
                received += 1
    print(json.dumps({"received": received, "topics": len(topics)}))
    return 0


def one_run(mode: str, seed: int) -> dict[str, Any]:
    from pcpg_planner.nodes.live_view import LiveViewOptions
    from pcpg_sim.ros_run import run_ros

    live = None if mode == "off" else LiveViewOptions(free_port())
    watcher = None
    if mode.startswith("watched"):  # a separate process, as the Foxglove app would be
        skip = ["--skip", "/pcpg/markers"] if mode == "watched-no-markers" else []
        watcher = subprocess.Popen([sys.executable, __file__, "--watch", str(live.port), *skip],
                                   stdout=subprocess.PIPE, text=True)
    cpu = time.process_time()
    res = run_ros("oncoming", seed=seed, markers=True, live_view=live)
    cpu = time.process_time() - cpu
    s = res.summary
    out = {"mode": mode, "round_trip_ms_median": s["round_trip_ms_median"],
           "overhead_ms_median": s["overhead_ms_median"],
           "others_time_ms_median": s["others_time_ms_median"],
           "overhead_ms_median_net": s["overhead_ms_median"] - s["others_time_ms_median"],
           "wall_time_s": s["wall_time_s"], "unanswered_ticks": s["unanswered_ticks"],
           "cpu_s": cpu}
    if watcher is not None:
        report, _ = watcher.communicate(timeout=60)
        out["client"] = json.loads(report)
    return out


def forwarding_cpu(repeats: int, passes: int) -> dict[str, Any]:
    """``--forwarding``: CPU time (this process: publisher, view and server threads) per
    message forwarded, from publishing the contract messages of ``bags/oncoming_pcpg`` (30
    ticks, 8 a tick) ``passes`` times with no view (publishing only) and with a view
    watched on every channel by a client process (each message published, then spun until
    the view forwarded it), interleaved ``repeats`` times. CPU time, unlike the latencies
    above, is little disturbed by other processes on the machine."""
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from pcpg_msgs_py import PARAMETERS, qos_profile, read_bag
    from pcpg_planner.nodes.live_view import LiveViewOptions, attach_live_view

    messages = [m for m in read_bag(ROOT / "bags" / "oncoming_pcpg")
                if m.topic.lstrip("/") != PARAMETERS]
    topics = sorted({m.topic for m in messages})
    context = Context()
    context.init(args=[])
    executor = SingleThreadedExecutor(context=context)
    node = Node("pcpg_forwarding_bench", context=context)
    executor.add_node(node)
    pubs = {t: node.create_publisher(type(next(m.msg for m in messages if m.topic == t)), t,
                                     qos_profile(t)) for t in topics}

    def spin_until(condition: Any, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while not condition() and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        return bool(condition())

    runs = []
    for _ in range(repeats):
        for mode in ("off", "watched"):
            view = watcher = None
            if mode == "watched":
                view = attach_live_view(node, LiveViewOptions(0))
                executor.add_node(view)
                watcher = subprocess.Popen([sys.executable, __file__, "--watch", str(view.port)],
                                           stdout=subprocess.PIPE, text=True)
                ready = spin_until(lambda: all(pub.get_subscription_count() > 0
                                               for pub in pubs.values()), 30.0)
                assert ready, "the view's subscriptions did not match within 30 s"
            cpu = time.process_time()
            for _ in range(passes):
                for m in messages:
                    pubs[m.topic].publish(m.msg)
                    if view is not None:  # let the view forward it (a lost one: 50 ms)
                        count = sum(view.forwarded.values())
                        executor.spin_once(timeout_sec=0.05)
                        if sum(view.forwarded.values()) == count:
                            executor.spin_once(timeout_sec=0.05)
            total = len(messages) * passes
            cpu = time.process_time() - cpu
            run = {"mode": mode, "published": total, "cpu_s": cpu}
            if view is not None and watcher is not None:
                run["forwarded"] = sum(view.forwarded.values())
                executor.remove_node(view)
                view.destroy_node()
                run["client"] = json.loads(watcher.communicate(timeout=60)[0])
            runs.append(run)
    node.destroy_node()
    executor.shutdown()
    context.try_shutdown()
    off = statistics.median(r["cpu_s"] for r in runs if r["mode"] == "off")
    on = statistics.median(r["cpu_s"] for r in runs if r["mode"] == "watched")
    forwarded = statistics.median(r["forwarded"] for r in runs if r["mode"] == "watched")
    per_message = (on - off) / forwarded
    return {"messages_per_pass": len(messages), "passes": passes, "repeats": repeats,
            "cpu_s_median": {"off": off, "watched": on},
            "cpu_us_per_forwarded_message": 1e6 * per_message,
            "cpu_ms_per_tick_of_8_messages": 8e3 * per_message, "runs": runs}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeats", type=int, default=5, help="runs per mode (default 5)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.add_argument("--forwarding", type=int, default=None, metavar="PASSES",
                   help="instead: CPU time per forwarded message over PASSES passes of "
                   "bags/oncoming_pcpg's messages (see forwarding_cpu)")
    p.add_argument("--watch", type=int, default=None, metavar="PORT", help=argparse.SUPPRESS)
    p.add_argument("--skip", action="append", default=[], help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.watch is not None:
        return watch(args.watch, args.skip)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    started = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())
    load_before = os.getloadavg()
    if args.forwarding is not None:
        doc = {"started": started, "load_before": load_before,
               **forwarding_cpu(args.repeats, args.forwarding), "load_after": os.getloadavg()}
        print(json.dumps(doc, indent=2) if args.json else
              f"{doc['cpu_us_per_forwarded_message']:.0f} us CPU per forwarded message, "
              f"{doc['cpu_ms_per_tick_of_8_messages']:.2f} ms per tick of 8 "
              f"(off {doc['cpu_s_median']['off']:.2f} s, watched "
              f"{doc['cpu_s_median']['watched']:.2f} s); load {load_before[0]:.2f}, {started}")
        return 0
    runs = [one_run(mode, args.seed) for _ in range(args.repeats) for mode in MODES]
    medians = {m: statistics.median(r["overhead_ms_median_net"] for r in runs
                                    if r["mode"] == m) for m in MODES}
    trips = {m: statistics.median(r["round_trip_ms_median"] for r in runs if r["mode"] == m)
             for m in MODES}
    cpu = {m: statistics.median(r["cpu_s"] for r in runs if r["mode"] == m) for m in MODES}
    doc = {"started": started, "load_before": load_before, "load_after": os.getloadavg(),
           "domain_id": os.environ.get("ROS_DOMAIN_ID", "0"), "repeats": args.repeats,
           "overhead_ms_median_net": medians, "round_trip_ms_median": trips,
           "ratio_to_off": {m: medians[m] / medians["off"] for m in MODES},
           "round_trip_ratio_to_off": {m: trips[m] / trips["off"] for m in MODES},
           "cpu_s_median": cpu, "cpu_ratio_to_off": {m: cpu[m] / cpu["off"] for m in MODES},
           "runs": runs}
    if args.json:
        print(json.dumps(doc, indent=2))
    else:
        for m in MODES:
            print(f"{m:18s} overhead/tick median {medians[m]:6.2f} ms "
                  f"(x{doc['ratio_to_off'][m]:.2f}), round trip {trips[m]:6.2f} ms "
                  f"(x{doc['round_trip_ratio_to_off'][m]:.2f}), process CPU {cpu[m]:.2f} s "
                  f"(x{doc['cpu_ratio_to_off'][m]:.2f})")
        print(f"load {load_before[0]:.2f} -> {doc['load_after'][0]:.2f}, {started}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
