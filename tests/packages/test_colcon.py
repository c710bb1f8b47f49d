"""colcon (from PyPI) builds src/ as a ROS 2 workspace, installing the executables where
``ros2 run`` looks for them (lib/<package>/)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src"
COLCON = Path(sys.executable).parent / "colcon"


def test_colcon_builds_the_workspace(tmp_path):
    ws = tmp_path / "ws"
    shutil.copytree(SRC, ws / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    out = subprocess.run([str(COLCON), "build", "--event-handlers", "console_direct-"],
                         cwd=ws, capture_output=True, text=True, timeout=300, check=False)
    assert out.returncode == 0, out.stdout + out.stderr
    for pkg in ("pcpg_msgs_py", "pcpg_planner", "pcpg_sim"):
        assert f"Finished <<< {pkg}" in out.stdout
    assert (ws / "install/pcpg_planner/lib/pcpg_planner/pcpg-predictor").exists()
    assert (ws / "install/pcpg_planner/lib/pcpg_planner/pcpg-corrector").exists()
    assert (ws / "install/pcpg_sim/lib/pcpg_sim/pcpg-sim").exists()
    assert (ws / "install/pcpg_sim/share/pcpg_sim/package.xml").exists()
