"""Parameters changed on a running node (``SetParameters``, ``ros2 param set``).

Only the parameters in :data:`LIVE` change live: the node applies them at its next
decision. Every other parameter of the node's own is refused with ``successful=False``
and a reason: the solver problems, the stage and the inputs are built for them at start,
so a change would be reported and not used. rclpy checks a new value's type and range
against the parameter's descriptor before :func:`live_parameters` sees it; ROS's own
parameters (``use_sim_time``) are left to rclpy.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

__all__ = ["LIVE", "LIVE_HELP", "live_parameters"]

LIVE = {
    "max_age": "from the next snapshot on",
    "publish_markers": "from the next decision on",
    "planner.time_budget": "the watchdog of the next decision (it changes no answer)",
}
"""The parameters a running node applies, and when."""

LIVE_HELP = "live parameters (SetParameters on a running node; the rest are refused):\n" + \
    "\n".join(f"  {k}: {v}" for k, v in LIVE.items())
"""The ``--help`` paragraph listing :data:`LIVE`."""


def live_parameters(node: Node, own: Iterable[str],
                    apply: Callable[[str, object], None]) -> None:
    """Make ``node`` accept live changes of :data:`LIVE` (each handed to ``apply(name,
    value)`` once set) and refuse a change of any other name in ``own``."""
    fixed = frozenset(own) - frozenset(LIVE)

    def check(params: list[Parameter]) -> SetParametersResult:
        refused = sorted(p.name for p in params if p.name in fixed)
        if refused:
            return SetParametersResult(successful=False, reason=(
                f"{', '.join(refused)} cannot change while {node.get_name()} runs (its "
                f"solver problems and inputs are built for it at start: restart the node "
                f"with the new value); live: {', '.join(LIVE)}"))
        return SetParametersResult(successful=True)

    def applied(params: list[Parameter]) -> None:
        for p in params:
            if p.name in LIVE:
                apply(p.name, p.value)
                node.get_logger().info(f"{p.name} = {p.value!r} ({LIVE[p.name]}).")

    node.add_on_set_parameters_callback(check)
    node.add_post_set_parameters_callback(applied)
