"""PCPG message layer: topics, QoS, conversions, validation, snapshots, tracks, tick pairing, the
diagnostics schema and bags.

Names are loaded on first use, so the ROS-free parts (``types``, ``stamps``, ``validate``,
``snapshot``, ``status``, ``ticks``, ``tracks``, ``topics``) import without rclpy or message
packages.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .bag import (
        BagMessage,
        BagWarning,
        BagWriter,
        Compression,
        read_bag,
        read_parameters,
        read_topics,
    )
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
    from .markers import MarkerStream, make_markers
    from .snapshot import SnapshotAssembler
    from .stamps import from_time, ns_to_seconds, seconds_to_ns, to_time
    from .status import (
        CORRECTOR_STATUS,
        PREDICTOR_STATUS,
        CorrectorStatus,
        LaneReferenceStatus,
        PredictorStatus,
        drop_note,
        parse_status,
        with_drops,
    )
    from .ticks import TickPairing, dead_reckon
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
        subscription_qos,
    )
    from .tracks import TrackBuffer, TrackedSnapshot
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
    "CORRECTOR_STATUS": "status",
    "Compression": "bag",
    "CorrectorStatus": "status",
    "DIAGNOSTICS": "topics",
    "DropCounter": "validate",
    "EGO_ODOM": "topics",
    "EgoCommand": "types",
    "LANE_REFERENCES": "topics",
    "LaneReference": "types",
    "LaneReferenceStatus": "status",
    "LaneReferences": "types",
    "Level": "diagnostics",
    "MARKERS": "topics",
    "MESSAGE_TYPES": "topics",
    "MsgsError": "errors",
    "Observation": "types",
    "PARAMETERS": "topics",
    "PREDICTION": "topics",
    "PREDICTOR_STATUS": "status",
    "PredictionData": "types",
    "PredictorStatus": "status",
    "QosSpec": "topics",
    "Snapshot": "types",
    "SnapshotAssembler": "snapshot",
    "TickPairing": "ticks",
    "TrackBuffer": "tracks",
    "TrackedSnapshot": "tracks",
    "check_lane_references": "validate",
    "check_observation": "validate",
    "dead_reckon": "ticks",
    "drop_note": "status",
    "from_accel": "convert",
    "from_clock": "convert",
    "from_lane_references": "convert",
    "from_odometry": "convert",
    "from_time": "stamps",
    "from_trajectory": "convert",
    "make_diagnostics": "diagnostics",
    "make_markers": "markers",
    "MarkerStream": "markers",
    "message_type": "topics",
    "ns_to_seconds": "stamps",
    "odometry_from_cdr": "convert",
    "parse_status": "status",
    "qos_profile": "topics",
    "read_bag": "bag",
    "read_diagnostics": "diagnostics",
    "read_parameters": "bag",
    "read_topics": "bag",
    "seconds_to_ns": "stamps",
    "subscription_qos": "topics",
    "to_accel": "convert",
    "to_clock": "convert",
    "to_lane_references": "convert",
    "to_odometry": "convert",
    "to_time": "stamps",
    "to_trajectory": "convert",
    "with_drops": "status",
}

__all__ = [
    "AGENTS_ODOM",
    "CLOCK",
    "CMD",
    "CORRECTED",
    "CORRECTOR_STATUS",
    "DIAGNOSTICS",
    "EGO_ODOM",
    "LANE_REFERENCES",
    "MARKERS",
    "MESSAGE_TYPES",
    "PARAMETERS",
    "PREDICTION",
    "PREDICTOR_STATUS",
    "BagMessage",
    "BagWarning",
    "BagWriter",
    "Compression",
    "CorrectorStatus",
    "DropCounter",
    "EgoCommand",
    "LaneReference",
    "LaneReferenceStatus",
    "LaneReferences",
    "Level",
    "MarkerStream",
    "MsgsError",
    "Observation",
    "PredictionData",
    "PredictorStatus",
    "QosSpec",
    "Snapshot",
    "SnapshotAssembler",
    "TickPairing",
    "TrackBuffer",
    "TrackedSnapshot",
    "check_lane_references",
    "check_observation",
    "dead_reckon",
    "drop_note",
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
    "parse_status",
    "qos_profile",
    "read_bag",
    "read_diagnostics",
    "read_parameters",
    "read_topics",
    "seconds_to_ns",
    "subscription_qos",
    "to_accel",
    "to_clock",
    "to_lane_references",
    "to_odometry",
    "to_time",
    "to_trajectory",
    "with_drops",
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
