"""colcon (from PyPI) builds src/ as a ROS 2 workspace, installing the executables where
``ros2 run`` looks for them (lib/<package>/), and writes setup scripts for sh, bash and
zsh."""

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
    # colcon-bash and colcon-zsh: the workspace can be sourced from bash and zsh, not
    # only from POSIX sh; sourced, it overlays the packages on this Python
    for shell in ("sh", "bash", "zsh"):
        assert (ws / f"install/setup.{shell}").is_file(), shell
    probe = (f"source install/setup.bash && echo $AMENT_PREFIX_PATH && {sys.executable} -c "
             "'import pcpg_planner, pcpg_sim; print(pcpg_planner.__file__); "
             "print(pcpg_sim.__file__)'")
    sourced = subprocess.run(["bash", "-c", probe], cwd=ws, capture_output=True, text=True,
                             timeout=60, check=True).stdout.split()
    assert sorted(sourced[0].split(":")) == sorted(
        str(ws / "install" / pkg) for pkg in ("pcpg_msgs_py", "pcpg_planner", "pcpg_sim"))
    for imported in sourced[1:]:
        assert imported.startswith(str(ws / "install")), imported
