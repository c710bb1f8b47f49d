"""The executables' ``main``: arguments, one node on an executor, errors as one sentence."""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from typing import Any

from rclpy.node import Node

from pcpg_msgs_py import MsgsError
from pcpg_planner.core.errors import PCPGError

__all__ = ["run_node", "user_args"]


def user_args(argv: Sequence[str]) -> list[str]:
    """The arguments of ``argv`` that are not ROS's (``--ros-args ...`` removed)."""
    from rclpy.utilities import remove_ros_args

    return list(remove_ros_args(args=["prog", *argv])[1:])


def run_node(prog: str, usage: str, factory: Callable[[], Node], args: list[str] | None,
             *, after: Callable[[Any], int] | None = None) -> int:
    """``main`` of a node executable: ``--help`` before init, errors as one sentence,
    a quiet end on Ctrl-C. Spins until the node's ``finished`` future (if any) is done,
    then returns ``after(node)`` (or 0)."""
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    from .live_view import LIVE_VIEW_HELP, attach_live_view, parse_live_view_args

    argv = sys.argv[1:] if args is None else list(args)
    extra = user_args(argv)
    if "-h" in extra or "--help" in extra:
        print(usage + LIVE_VIEW_HELP)
        return 0
    try:
        live, extra = parse_live_view_args(extra)
    except PCPGError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    if extra:
        print(f"{prog}: error: unknown argument {extra[0]!r}; see {prog} --help.",
              file=sys.stderr)
        return 2
    rclpy.init(args=[prog, *argv])
    node = view = None
    try:
        node = factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        if live is not None:  # --foxglove PORT
            view = attach_live_view(node, live)
            executor.add_node(view)
        finished = getattr(node, "finished", None)
        if finished is None:
            executor.spin()
        else:
            executor.spin_until_future_complete(finished)
        return after(node) if after is not None else 0
    except (PCPGError, MsgsError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        if view is not None:
            view.destroy_node()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
