"""``tools/ros_ring.py``: the three-hop ring (the floor under ``pcpg bench --ros``) runs
every round in one process and as three, and sends a valid std_msgs/String."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from rclpy.serialization import deserialize_message
from std_msgs.msg import String

from .conftest import load_tool

pytestmark = pytest.mark.ros

TOOL = Path(__file__).resolve().parents[2] / "tools" / "ros_ring.py"


def test_the_payload_is_a_serialized_string_of_the_size_asked():
    ring = load_tool("ros_ring")
    data = ring._payload(1380)
    assert len(data) == 1389  # about a 2-agent, 4-step pcpg/prediction (1388 bytes)
    assert deserialize_message(data, String).data == "x" * 1380


def test_the_ring_times_every_round_in_one_process_and_in_three():
    out = subprocess.run([sys.executable, str(TOOL), "--rounds", "30", "--warmup", "5",
                          "--repeats", "1", "--work", "0.001"],
                         capture_output=True, text=True, timeout=120, check=True).stdout
    result = json.loads(out.strip().splitlines()[-1])
    assert result["work_s"] == 0.001
    for key in ("one_process", "three_processes"):
        (fig,) = result[key]
        assert fig["rounds"] == 30
        # the relays' 2 x 1 ms of work is taken off, and a round cannot beat it
        assert 0.0 < fig["median_ms"] <= fig["p90_ms"] <= fig["max_ms"]
        assert fig["cpu_ms_per_round"] > 0.0
