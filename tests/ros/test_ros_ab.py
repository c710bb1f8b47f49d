"""``tools/ros_ab.py``: variants of the three-process lockstep graph alternate run by run
and each gets its figures (every tick answered, the options applied)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from .conftest import load_tool

pytestmark = pytest.mark.ros

TOOL = Path(__file__).resolve().parents[2] / "tools" / "ros_ab.py"


def _tool():
    return load_tool("ros_ab")


def test_a_variant_names_its_options():
    v = _tool()._variant("quiet,reliable,env:PCPG_X=1,sim:drain_timeout=2,executor=single")
    assert v == {"name": "quiet,reliable,env:PCPG_X=1,sim:drain_timeout=2,executor=single",
                 "env": {"PCPG_X": "1"}, "sim": ["-p", "drain_timeout:=2"], "reliable": True,
                 "executor": "single"}
    with pytest.raises(SystemExit, match="unknown option 'fast'"):
        _tool()._variant("base,fast")


def test_each_variant_runs_the_graph_to_the_end(ros_env):
    out = subprocess.run([sys.executable, str(TOOL), "--rounds", "1", "--json", "base",
                          "base,reliable"], env=ros_env, capture_output=True, text=True,
                         timeout=300, check=True).stdout
    result = json.loads(out.strip().splitlines()[-1])
    assert result["rounds"] == 1
    assert sorted(result["variants"]) == ["base", "base,reliable"]
    for name, fig in result["variants"].items():
        assert fig["ticks"] >= 28  # of 29 (the first of 30 apart; a status may be missing)
        assert 0.0 < fig["staged_median_ms"] < fig["round_trip_median_ms"]
        # best-effort odometry can lose tick 0 (docs/performance.md, "the lost lockstep
        # tick"); read reliably, nothing is lost
        assert fig["unanswered_ticks"] <= (0 if name == "base,reliable" else 1)
