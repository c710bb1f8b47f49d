"""``pcpg lifecycle NODE TRANSITION``: drive a managed node's lifecycle (no ros2 CLI here).

  pcpg lifecycle /car1/pcpg_predictor configure    then activate, deactivate, cleanup,
                                                   shutdown
  pcpg lifecycle /car1/pcpg_predictor get          print the current state

Calls ``NODE/change_state`` (the transition by its label) or ``NODE/get_state`` on this
ROS domain, as ``ros2 lifecycle set NODE TRANSITION`` / ``ros2 lifecycle get NODE`` do,
and prints the state the node is in afterwards (after a shutdown: finalized, and the
node's executable exits). Exit status: 0 done, 1 the node refused
or failed the transition (a transition not available in its state, or a configure that
failed: the node's log says why), 2 no such node or no answer within ``--timeout``.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

__all__ = ["TRANSITIONS", "register", "run"]

TRANSITIONS = ("configure", "activate", "deactivate", "cleanup", "shutdown")
"""The transitions by their label (rcl's labels of the primary transitions)."""


def _call(node: Any, executor: Any, srv_type: Any, name: str, request: Any,
          timeout: float) -> Any:
    """``request`` on service ``name``; its response, or None after ``timeout`` s."""
    client = node.create_client(srv_type, name)
    end = time.monotonic() + timeout
    try:
        while not client.service_is_ready():
            if time.monotonic() > end:
                return None
            executor.spin_once(timeout_sec=0.05)
        future = client.call_async(request)
        while not future.done():
            if time.monotonic() > end:
                return None
            executor.spin_once(timeout_sec=0.05)
        return future.result()
    finally:
        node.destroy_client(client)


def run(target: str, transition: str, *, timeout: float = 30.0) -> int:
    """Do ``transition`` (one of :data:`TRANSITIONS`, or ``get``) on the node ``target``
    (its fully qualified name); print the outcome; return the exit status."""
    import rclpy
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState, GetState
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    target = target.rstrip("/")
    if not target.startswith("/"):
        target = "/" + target
    context = Context()
    rclpy.init(args=[], context=context, signal_handler_options=rclpy.signals.
               SignalHandlerOptions.NO)
    node = Node("pcpg_lifecycle", context=context, start_parameter_services=False,
                use_global_arguments=False)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        if transition != "get":
            done = _call(node, executor, ChangeState, f"{target}/change_state",
                         ChangeState.Request(transition=Transition(label=transition)),
                         timeout)
            if done is None:
                print(f"pcpg lifecycle: error: no answer from {target}/change_state within "
                      f"{timeout:g} s (is the node running on ROS_DOMAIN_ID "
                      f"{context.get_domain_id()}?).", file=sys.stderr)
                return 2
        if transition == "shutdown" and done.success:  # the executable exits now
            print(f"{target}: shutdown done; state finalized")
            return 0
        state = _call(node, executor, GetState, f"{target}/get_state", GetState.Request(),
                      timeout)
        if state is None:
            print(f"pcpg lifecycle: error: no answer from {target}/get_state within "
                  f"{timeout:g} s.", file=sys.stderr)
            return 2
        label = state.current_state.label
        if transition != "get" and not done.success:
            print(f"{target}: {transition} refused or failed; state {label} (the node's "
                  "log says why).")
            return 1
        print(f"{target}: {label}" if transition == "get" else
              f"{target}: {transition} done; state {label}")
        return 0
    finally:
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()


def _run(args: argparse.Namespace) -> int:
    return run(args.node, args.transition, timeout=args.timeout)


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    parser = subparsers.add_parser(
        "lifecycle", help="drive a managed planner node's lifecycle: configure, activate, "
        "deactivate, cleanup, shutdown, or get its state", description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("node", help="the node's fully qualified name, e.g. "
                        "/car1/pcpg_predictor")
    parser.add_argument("transition", choices=(*TRANSITIONS, "get"))
    parser.add_argument("--timeout", type=float, default=30.0,
                        help="seconds to wait for the node's services and answer (default "
                        "30: a configure builds and warms the solver problems)")
    parser.set_defaults(func=_run)
