"""Parameters changed on a running node (``SetParameters``, ``ros2 param set``).

The planner nodes are managed (lifecycle) nodes
(:mod:`~pcpg_planner.nodes.lifecycle`). While one is active, only the parameters in
:data:`LIVE` change: the node applies them at its next decision. Every other parameter of
the node's own is refused with ``successful=False`` and a reason: the solver problems, the
stage and the inputs are built for them at configure, so a change would be reported and
not used. While the node is unconfigured or inactive every parameter may be set; the
non-live ones are used from its next configure (inactive: after a cleanup). rclpy checks a
new value's type and range against the parameter's descriptor before
:func:`live_parameters` sees it, and configure checks the rest (choices, cross-field
checks) as for a params file; ROS's own parameters (``use_sim_time``) are left to rclpy.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

__all__ = ["LIVE", "LIVE_HELP", "SETTABLE", "live_parameters"]

LIVE = {
    "max_age": "from the next snapshot on",
    "publish_markers": "from the next decision on",
    "planner.time_budget": "the watchdog of the next decision (it changes no answer)",
}
"""The parameters a running node applies, and when."""

SETTABLE = frozenset({"unconfigured", "inactive"})
"""The lifecycle states in which every parameter may be set (used at the next configure)."""

LIVE_HELP = ("live parameters (SetParameters on a running node; while it is active the rest "
             "are refused):\n"
             + "\n".join(f"  {k}: {v}" for k, v in LIVE.items()) + "\n"
             "  every other parameter may be set while the node is unconfigured or inactive "
             "(autostart:=false,\n  or after a deactivate) and is used from its next "
             "configure (inactive: cleanup first);\n  configure checks it like a params "
             "file and fails, naming the key, on a bad value.")
"""The ``--help`` paragraph listing :data:`LIVE`."""


def live_parameters(node: Node, own: Iterable[str], apply: Callable[[str, object], None],
                    state: Callable[[], str] = lambda: "active") -> None:
    """Make ``node`` accept changes of :data:`LIVE` (each handed to ``apply(name,
    value)`` once set while the node is configured) and refuse a change of any other
    name in ``own`` unless ``state()`` (the lifecycle state's label) is in
    :data:`SETTABLE`."""
    fixed = frozenset(own) - frozenset(LIVE)

    def check(params: list[Parameter]) -> SetParametersResult:
        now = state()
        refused = sorted(p.name for p in params if p.name in fixed)
        if refused and now not in SETTABLE:
            return SetParametersResult(successful=False, reason=(
                f"{', '.join(refused)} cannot change while {node.get_name()} runs "
                f"(lifecycle state {now}: its solver problems and inputs are built for it "
                f"at configure; deactivate and clean up the node, set the value, then "
                f"configure and activate it, or restart it with the new value); live: "
                f"{', '.join(LIVE)}"))
        return SetParametersResult(successful=True)

    def applied(params: list[Parameter]) -> None:
        now = state()
        for p in params:
            if p.name in LIVE and now in ("inactive", "active"):
                apply(p.name, p.value)
                node.get_logger().info(f"{p.name} = {p.value!r} ({LIVE[p.name]}).")
            elif p.name in LIVE or p.name in fixed:
                node.get_logger().info(f"{p.name} = {p.value!r}: used from the next "
                                       f"configure (the node is {now}).")

    node.add_on_set_parameters_callback(check)
    node.add_post_set_parameters_callback(applied)
