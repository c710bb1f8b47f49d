"""What a managed node's five lifecycle services cost the executor per spin.

A lifecycle node (``rclpy.lifecycle.LifecycleNode``) has ``change_state``, ``get_state``,
``get_available_states``, ``get_available_transitions`` and ``get_transition_graph`` on
top of a node's parameter services, and rclpy's executor walks every entity of every node
to build its wait set on each ``spin_once``. This times ``spin_once`` (one always-ready
timer: one callback per spin) on a plain ``Node`` and on a ``LifecycleNode``, alternating,
``--repeats`` times ``--spins`` spins, in one private context and this ROS domain.

    .venv/bin/python tools/lifecycle_spin_cost.py --spins 2000 --repeats 5

Prints one line per repeat and the medians [us per spin]; the difference is the cost of
the lifecycle services per node per spin (a tick of the graph takes about a dozen spins).
"""

from __future__ import annotations

import argparse
import statistics
import time

from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.lifecycle import LifecycleNode
from rclpy.node import Node


def spin_cost(cls: type, spins: int) -> float:
    """Seconds per ``spin_once`` of an executor holding one node of class ``cls``."""
    context = Context()
    context.init(args=[])
    node = cls("spin_cost", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    node.create_timer(0.0, lambda: None)
    try:
        for _ in range(spins // 10):  # warm: first wait sets, caches
            executor.spin_once(timeout_sec=0)
        start = time.perf_counter()
        for _ in range(spins):
            executor.spin_once(timeout_sec=0)
        return (time.perf_counter() - start) / spins
    finally:
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spins", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    plain, managed = [], []
    for k in range(args.repeats):
        plain.append(1e6 * spin_cost(Node, args.spins))
        managed.append(1e6 * spin_cost(LifecycleNode, args.spins))
        print(f"repeat {k}: Node {plain[-1]:.1f} us/spin, LifecycleNode {managed[-1]:.1f}")
    a, b = statistics.median(plain), statistics.median(managed)
    print(f"median: Node {a:.1f} us/spin, LifecycleNode {b:.1f} us/spin, "
          f"difference {b - a:+.1f} us/spin")


if __name__ == "__main__":
    main()
