"""The rclpy executors a node executable (``--executor``) or ``pcpg run`` spins on.

- ``lean`` (the default, :func:`default_executor`): rclpy's ``SingleThreadedExecutor``
  with a two-tier wait (:mod:`.lean_executor`): most waits hold only the entities that
  carry ticks (subscriptions, timers, the nodes' guard conditions), and at least every
  50 ms one holds every entity, so the parameter and lifecycle services, the QoS events
  and ``wake()`` are served within 50 ms. The same callbacks in the same order per wait.
- ``single``: rclpy's ``SingleThreadedExecutor``. It rebuilds its wait set in Python
  from every entity of its nodes (subscriptions, timers, the parameter and lifecycle
  services, QoS event handlers) before each callback, and rmw attaches each of them
  in every wait (docs/performance.md, "ROS graph").
- ``events``: rclpy's ``EventsExecutor``
  (``rclpy.experimental``, backported to Jazzy in rclpy 7.1.4): rmw's "new data"
  callbacks feed an event queue in C++, so a callback costs no wait set. On the
  lockstep oncoming graph it gives a lower per-tick overhead and CPU time than
  ``single``, in one process and in three (docs/performance.md, "ROS graph"); not the
  default because under overload (``pcpg soak``: 50 agents at 10 Hz, at load 26) it
  dropped 32 of 291 snapshots (too old, or skipped) where ``single`` dropped none
  (both runs, back to back, missed the soak's other checks at that load). Two limits
  of rclpy 7.1.6, the version pinned here: its ``spin_once()`` *without* a timeout never
  returns, even with a 0.1 s timer due (a node with that one timer: 20 calls in 2 s with
  ``timeout_sec=0.5``, none and no return in 20 s without; under gdb the main thread
  loops in C++ on ``steady_clock::now()`` with the GIL released, so no callback and no
  Python signal handler runs: that is how the three-process run hung until killed), so
  every spin here passes a finite timeout (:func:`spin_timeout`); and it refuses nodes
  with guard conditions (``RuntimeError: Guard conditions not supported``): the planner
  and sim nodes have none, the live view (``--foxglove``) has one, so the two are
  refused together.
- ``multi``: rclpy's ``MultiThreadedExecutor`` (``pcpg run`` only; see
  :mod:`pcpg_sim.ros_run` for why it is not the default there).
"""

from __future__ import annotations

import contextlib
import sys
from typing import Any

from pcpg_planner.core.errors import ConfigError

__all__ = ["EXECUTORS", "EXECUTOR_HELP", "NODE_EXECUTORS", "create_executor",
           "default_executor", "parse_executor_args", "spin_timeout"]

EXECUTORS = ("lean", "single", "events", "multi")
"""Every executor name :func:`create_executor` knows."""

NODE_EXECUTORS = ("lean", "single", "events")
"""The executors of the node executables (one node each: threads would buy nothing)."""

EXECUTOR_HELP = """
executor:
  --executor lean     rclpy's SingleThreadedExecutor waiting on the per-tick entities,
                      every entity at least every 50 ms (the default)
  --executor single   rclpy's SingleThreadedExecutor as it is
  --executor events   rclpy's EventsExecutor (rclpy.experimental): no wait set rebuilt
                      per callback, a lower per-tick overhead in lockstep
                      (docs/performance.md, "ROS graph"); not with --foxglove
"""


def default_executor(live_view: bool) -> str:
    """The executor when none is named: ``lean`` (module notes: why not ``events``;
    with the live view, ``events`` cannot be used at all)."""
    return "lean"


def create_executor(name: str, *, context: Any = None, threads: int | None = None) -> Any:
    """The executor called ``name`` (one of :data:`EXECUTORS`) on ``context`` (None: the
    default context); ``threads`` is the ``multi`` executor's thread count."""
    if name == "lean":
        from .lean_executor import LeanExecutor

        return LeanExecutor(context=context)
    if name == "single":
        from rclpy.executors import SingleThreadedExecutor

        return SingleThreadedExecutor(context=context)
    if name == "events":
        from rclpy.experimental import EventsExecutor

        # rclpy's factory calls faulthandler.enable(), which needs sys.stderr to have a
        # file descriptor: not so under pytest's capsys or any stream put in its place
        with contextlib.redirect_stderr(sys.stderr if _has_fileno(sys.stderr)
                                        else sys.__stderr__):
            return EventsExecutor(context=context)
    if name == "multi":
        from rclpy.executors import MultiThreadedExecutor

        return MultiThreadedExecutor(num_threads=threads, context=context)
    raise ConfigError(f"Unknown executor {name!r}; use one of {', '.join(EXECUTORS)}.")


def _has_fileno(stream: Any) -> bool:
    try:
        return int(stream.fileno()) >= 0
    except (AttributeError, OSError, ValueError):
        return False


def spin_timeout(name: str, wanted: float | None, poll: float) -> float | None:
    """The ``timeout_sec`` to pass to ``spin_once``: ``wanted`` (None: block until a
    callback), except that the ``events`` executor never blocks without a deadline
    (module notes): it waits at most ``poll`` s."""
    if name == "events" and wanted is None:
        return poll
    return wanted


def parse_executor_args(args: list[str]) -> tuple[str | None, list[str]]:
    """``--executor NAME`` (or ``--executor=NAME``) taken out of ``args``: the name
    (None when absent: :func:`default_executor`) and the other arguments."""
    name: str | None = None
    rest: list[str] = []
    it = iter(args)
    for arg in it:
        if arg == "--executor" or arg.startswith("--executor="):
            value = arg.partition("=")[2] if "=" in arg else next(it, "")
            if value not in NODE_EXECUTORS:
                raise ConfigError(f"--executor takes one of {', '.join(NODE_EXECUTORS)}, "
                                  f"not {value!r}.")
            name = value
        else:
            rest.append(arg)
    return name, rest
