"""The nodes' module map: the ROS-free modules import with rclpy and every message
package unimportable, so the sim loop, the replay and the tools can use them anywhere."""

from __future__ import annotations

import subprocess
import sys

ROS = ("rclpy", "builtin_interfaces", "nav_msgs", "geometry_msgs", "std_msgs",
       "diagnostic_msgs", "trajectory_msgs", "visualization_msgs", "rosgraph_msgs",
       "rcl_interfaces")
ROS_FREE = ("pcpg_planner.nodes.adapters", "pcpg_msgs_py.status",
            "pcpg_planner.nodes.warmup", "pcpg_planner.testing.faults", "pcpg_sim.nodes.loop")


def test_the_ros_free_modules_import_without_ros():
    code = (
        "import importlib, sys\n"
        f"for name in {ROS!r}:\n"
        "    sys.modules[name] = None\n"
        f"for name in {ROS_FREE!r}:\n"
        "    importlib.import_module(name)\n"
        "from pcpg_planner.nodes.adapters import heading_of, to_core\n"
        "from pcpg_msgs_py import Observation\n"
        "obs = to_core(Observation('v2', 0.5, (1.0, 2.0), (0.0, -5.0), yaw=-1.5707963267948966))\n"
        "assert obs.heading.tolist() == [0.0, -1.0], obs.heading\n"
        "loaded = sorted(m for m in sys.modules if m.split('.')[0] in "
        f"{ROS!r} and sys.modules[m] is not None)\n"
        "assert not loaded, loaded\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=False, timeout=120)
    assert out.returncode == 0, out.stderr
