"""Shared fixtures of the message-layer tests."""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import pytest

PACKAGE_ROOT = Path(__file__).resolve().parents[2] / "src" / "pcpg_msgs_py"
if str(PACKAGE_ROOT) not in sys.path:
    sys.path.insert(0, str(PACKAGE_ROOT))

from pcpg_msgs_py.types import Observation  # noqa: E402 (after the path set-up)

# rclpy imports lark (DeprecationWarning on import) when it first loads a type support;
# load it now, or the warning lands inside whichever test's pytest.warns comes first.
with warnings.catch_warnings():
    warnings.simplefilter("ignore", DeprecationWarning)
    import rosidl_generator_py  # noqa: F401


@pytest.fixture
def make_obs():
    """Factory of valid observations with overridable fields."""

    def make(agent_id: str = "a1", stamp: float = 0.5, **fields: object) -> Observation:
        values: dict[str, object] = {
            "position": (1.0, 2.0),
            "velocity": (3.0, -0.5),
            "yaw": 0.25,
            "length": 4.4,
            "width": 1.8,
            "frame_id": "map",
        }
        values.update(fields)
        return Observation(agent_id, stamp, **values)  # type: ignore[arg-type]

    return make
