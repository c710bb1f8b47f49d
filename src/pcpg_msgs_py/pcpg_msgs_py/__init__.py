"""PCPG message layer: topics, QoS, conversions, validation, snapshots and bags.

Names are loaded on first use, so the ROS-free parts (``types``, ``stamps``,
``validate``, ``snapshot``, ``topics``) import without rclpy or message packages.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .bag import BagMessage, BagWarning, BagWriter, Compression, read_bag, read_parameters
    from .convert import (
        from_accel,
        from_clock,
        from_lane_references,
        from_odometry,
        from_trajectory,
        odometry_from_cdr,
        to_accel,
        to_clock,
        to_lane_references,
        to_odometry,
        to_trajectory,
    )
    from .diagnostics import Level, make_diagnostics, read_diagnostics
    from .errors import MsgsError
    from .markers import make_markers
    from .snapshot import SnapshotAssembler
    from .stamps import from_time, ns_to_seconds, seconds_to_ns, to_time
    from .topics import (
        AGENTS_ODOM,
        CLOCK,
        CMD,
        CORRECTED,
        DIAGNOSTICS,
        EGO_ODOM,
        LANE_REFERENCES,
        MARKERS,
        MESSAGE_TYPES,
        PARAMETERS,
        PREDICTION,
        QosSpec,
        message_type,
        qos_profile,
    )
    from .types import (
        EgoCommand,
        LaneReference,
        LaneReferences,
        Observation,
        PredictionData,
        Snapshot,
    )
    from .validate import DropCounter, check_lane_references, check_observation

_HOME = {  # public name -> defining module
    "AGENTS_ODOM": "topics",
    "BagMessage": "bag",
    "BagWarning": "bag",
    "BagWriter": "bag",
    "CLOCK": "topics",
    "CMD": "topics",
    "CORRECTED": "topics",
    "Compression": "bag",
    "DIAGNOSTICS": "topics",
    "DropCounter": "validate",
    "EGO_ODOM": "topics",
    "EgoCommand": "types",
    "LANE_REFERENCES": "topics",
    "LaneReference": "types",
    "LaneReferences": "types",
    "Level": "diagnostics",
    "MARKERS": "topics",
    "MESSAGE_TYPES": "topics",
    "MsgsError": "errors",
    "Observation": "types",
    "PARAMETERS": "topics",
    "PREDICTION": "topics",
    "PredictionData": "types",
    "QosSpec": "topics",
    "Snapshot": "types",
    "SnapshotAssembler": "snapshot",
    "check_lane_references": "validate",
    "check_observation": "validate",
    "from_accel": "convert",
    "from_clock": "convert",
    "from_lane_references": "convert",
    "from_odometry": "convert",
    "from_time": "stamps",
    "from_trajectory": "convert",
    "make_diagnostics": "diagnostics",
    "make_markers": "markers",
    "message_type": "topics",
    "ns_to_seconds": "stamps",
    "odometry_from_cdr": "convert",
    "qos_profile": "topics",
    "read_bag": "bag",
    "read_diagnostics": "diagnostics",
    "read_parameters": "bag",
    "seconds_to_ns": "stamps",
    "to_accel": "convert",
    "to_clock": "convert",
    "to_lane_references": "convert",
    "to_odometry": "convert",
    "to_time": "stamps",
    "to_trajectory": "convert",
}

__all__ = [
    "AGENTS_ODOM",
    "CLOCK",
    "CMD",
    "CORRECTED",
    "DIAGNOSTICS",
    "EGO_ODOM",
    "LANE_REFERENCES",
    "MARKERS",
    "MESSAGE_TYPES",
    "PARAMETERS",
    "PREDICTION",
    "BagMessage",
    "BagWarning",
    "BagWriter",
    "Compression",
    "DropCounter",
    "EgoCommand",
    "LaneReference",
    "LaneReferences",
    "Level",
    "MsgsError",
    "Observation",
    "PredictionData",
    "QosSpec",
    "Snapshot",
    "SnapshotAssembler",
    "check_lane_references",
    "check_observation",
    "from_accel",
    "from_clock",
    "from_lane_references",
    "from_odometry",
    "from_time",
    "from_trajectory",
    "make_diagnostics",
    "make_markers",
    "message_type",
    "ns_to_seconds",
    "odometry_from_cdr",
    "qos_profile",
    "read_bag",
    "read_diagnostics",
    "read_parameters",
    "seconds_to_ns",
    "to_accel",
    "to_clock",
    "to_lane_references",
    "to_odometry",
    "to_time",
    "to_trajectory",
]


def __getattr__(name: str) -> Any:
    """Import the module that defines ``name`` on first access (PEP 562)."""
    if name not in _HOME:
        text = f"module {__name__!r} has no attribute {name!r}"
        raise AttributeError(text)
    value = getattr(importlib.import_module(f".{_HOME[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
