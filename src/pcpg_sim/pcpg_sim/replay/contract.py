"""The contract topics as the replay sees them: what it feeds the nodes, in which order,
and which node produces each output it compares (DESIGN.md 4). A new topic of the
contract that the nodes read or write is one line here."""

from __future__ import annotations

from typing import Any

from pcpg_msgs_py import (
    AGENTS_ODOM,
    CLOCK,
    CMD,
    CORRECTED,
    DIAGNOSTICS,
    EGO_ODOM,
    LANE_REFERENCES,
    MARKERS,
    PREDICTION,
    BagMessage,
)

__all__ = ["INPUTS", "NODES", "ORDER", "OUTPUTS", "producer", "signature"]

NODES = ("predictor", "corrector")
"""Nodes the harness can replay."""
INPUTS = (CLOCK, LANE_REFERENCES, AGENTS_ODOM, EGO_ODOM)
"""Topics fed to the nodes, in this order within a tick (the sim's publishing order; a
behaviour layer's lane references before the odometry they apply to)."""
OUTPUTS: dict[str, str | None] = {
    PREDICTION: "predictor",
    CORRECTED: "corrector",
    CMD: "corrector",
    DIAGNOSTICS: None,  # both: told apart by the status names
    MARKERS: None,  # both: told apart by the marker namespaces (<node>/...)
}
"""The outputs in their causal order within a tick, each with the node that publishes it
(None: either, see :func:`producer`)."""
ORDER = tuple(OUTPUTS)
_STATUS = {"pcpg_predictor": "predictor", "pcpg_corrector": "corrector"}


def signature(msg: Any) -> str:
    """What tells apart two messages of one topic and stamp (the node that sent them)."""
    if hasattr(msg, "status"):
        return ",".join(s.name for s in msg.status)
    if hasattr(msg, "markers"):
        return "corrector" if any(m.ns.startswith("corrector/") for m in msg.markers) \
            else "predictor"
    return ""


def producer(m: BagMessage) -> str | None:
    """The node that published output ``m`` (None: not an output, or not one node's)."""
    if m.topic not in OUTPUTS:
        return None
    node = OUTPUTS[m.topic]
    if node is not None:
        return node
    if m.topic == DIAGNOSTICS:
        names = {_STATUS.get(s.name) for s in m.msg.status}
        return names.pop() if len(names) == 1 else None
    return signature(m.msg)
