"""The executables' ``main``: arguments, one node on an executor, errors as one sentence,
and a quiet stop on SIGINT or SIGTERM.

Stopping: rclpy's own signal handlers shut the context down from their signal thread
while the executor may be inside a callback or building its wait set, which then raises
(``RCLError: failed to initialize wait set: the given context is not valid``, or
``publisher's context is invalid`` from a callback that was publishing). So the
executables install none of rclpy's handlers: SIGINT and SIGTERM only set a flag
(:class:`StopSignals`), the executor spins one callback at a time while it is unset (a
steady timer of :data:`STOP_POLL` s makes sure it looks at least that often), and then
the node is destroyed and the context shut down in order, on the main thread.

``--executor lean|single|events`` chooses the executor (:mod:`.executors`; default lean;
the events executor is given the :data:`STOP_POLL` timeout on each spin instead of the
timer).
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable, Sequence
from types import FrameType
from typing import Any

from rclpy.node import Node

from pcpg_msgs_py import MsgsError
from pcpg_planner.core.errors import PCPGError

__all__ = ["SIGNALS_HELP", "STOP_POLL", "StopSignals", "run_node", "user_args"]

STOP_POLL = 0.1
"""[s] Longest time between two looks of a spinning executable at its stop flag."""

SIGNALS_HELP = """
signals:
  SIGINT (Ctrl-C) or SIGTERM stops the node: the callback in progress finishes, the node
  is destroyed and the process exits quietly with status 0.
"""


class StopSignals:
    """While entered: SIGINT and SIGTERM set :attr:`requested` instead of raising or
    killing (the handlers in place before are restored on exit). Entered outside the
    main thread, where Python cannot install handlers, it does nothing."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.requested: int | None = None  #: the signal received, if any
        self._before: dict[int, Any] = {}

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        self.requested = signum

    def __enter__(self) -> StopSignals:
        try:
            for sig in self.SIGNALS:
                self._before[sig] = signal.signal(sig, self._handle)
        except ValueError:  # not the main thread
            pass
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, handler in self._before.items():
            signal.signal(sig, handler)
        self._before.clear()


def user_args(argv: Sequence[str]) -> list[str]:
    """The arguments of ``argv`` that are not ROS's (``--ros-args ...`` removed)."""
    from rclpy.utilities import remove_ros_args

    return list(remove_ros_args(args=["prog", *argv])[1:])


def run_node(prog: str, usage: str, factory: Callable[..., Node], args: list[str] | None,
             *, after: Callable[[Any], int] | None = None) -> int:
    """``main`` of a node executable: ``--help`` before init, errors as one sentence,
    a quiet end with status 0 on SIGINT or SIGTERM (:class:`StopSignals`). Spins until
    the node's ``finished`` future (if any) is done, then returns ``after(node)`` (or 0)."""
    from rclpy._rclpy_pybind11 import RCLInvalidROSArgsError

    from .executors import EXECUTOR_HELP, default_executor, parse_executor_args
    from .live_view import LIVE_VIEW_HELP, parse_live_view_args
    from .ros_args import check_params_files, ros_arg_error

    argv = sys.argv[1:] if args is None else list(args)
    try:
        check_params_files(argv)
        extra = user_args(argv)
    except PCPGError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except RCLInvalidROSArgsError as exc:
        print(f"{prog}: error: {ros_arg_error(exc)}", file=sys.stderr)
        return 2
    if "-h" in extra or "--help" in extra:
        print(usage + LIVE_VIEW_HELP + EXECUTOR_HELP + SIGNALS_HELP)
        return 0
    try:
        live, extra = parse_live_view_args(extra)
        named, extra = parse_executor_args(extra)
        executor = named or default_executor(live is not None)
        if live is not None and executor == "events":
            raise PCPGError("--foxglove needs --executor single or lean (the live view "
                            "wakes the executor with a guard condition, which the events "
                            "executor does not support).")
    except PCPGError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    if extra:
        print(f"{prog}: error: unknown argument {extra[0]!r}; see {prog} --help.",
              file=sys.stderr)
        return 2
    with StopSignals() as stop:
        return _spin(prog, argv, factory, after, live, stop, executor)


def _spin(prog: str, argv: list[str], factory: Callable[..., Node],
          after: Callable[[Any], int] | None, live: Any, stop: StopSignals,
          kind: str) -> int:
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    from .executors import create_executor, spin_timeout
    from .inputs import steady_clock
    from .live_view import attach_live_view
    from .ros_args import cli_overrides

    rclpy.init(args=[prog, *argv], signal_handler_options=SignalHandlerOptions.NO)
    node = view = None
    try:
        overrides = cli_overrides(argv)  # -p on top of the params files, checked alike
        node = factory(parameter_overrides=overrides) if overrides else factory()
        executor = create_executor(kind)
        executor.add_node(node)
        if live is not None:  # --foxglove PORT
            view = attach_live_view(node, live)
            executor.add_node(view)
        poll = spin_timeout(kind, None, STOP_POLL)
        if poll is None:  # a wait set without a deadline: a timer makes it look at the flag
            node.create_timer(STOP_POLL, _idle, clock=steady_clock())
        finished = getattr(node, "finished", None)
        while stop.requested is None and (finished is None or not finished.done()):
            executor.spin_once(timeout_sec=poll)
        if stop.requested is not None:
            return 0
        _linger(executor, getattr(node, "LINGER", 0.0))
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


def _linger(executor: Any, seconds: float) -> None:
    """Spin ``seconds`` more (steady time) before the node is destroyed: a managed node
    finishes in its shutdown transition, whose service response is still to be sent."""
    import time

    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)


def _idle() -> None:
    """The stop-poll timer's callback: it only returns control to the spin loop."""
