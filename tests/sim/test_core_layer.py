"""pcpg_sim.core is the ROS-free layer: every module of it (the scenario registry with
every scenario included) imports with ROS, the message layer and the nodes blocked."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path


def test_every_sim_core_module_imports_without_ros_messages_or_nodes():
    code = textwrap.dedent("""
        import importlib, pkgutil, sys
        BLOCKED = ('rclpy', 'nav_msgs', 'geometry_msgs', 'std_msgs', 'trajectory_msgs',
                   'rosidl_runtime_py', 'rosbags', 'pcpg_msgs_py', 'pcpg_planner.nodes')
        class Block:
            def find_spec(self, name, path=None, target=None):
                if any(name == b or name.startswith(b + '.') for b in BLOCKED):
                    raise ImportError('blocked in this test: ' + name)
        sys.meta_path.insert(0, Block())
        import pcpg_sim.core
        names = [m.name for m in pkgutil.walk_packages(pcpg_sim.core.__path__,
                                                       'pcpg_sim.core.')]
        for name in names:
            importlib.import_module(name)
        from pcpg_sim.core.scenarios import SCENARIOS
        print(len(names), ','.join(SCENARIOS))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=False)
    assert out.returncode == 0, out.stderr
    count, scenarios = out.stdout.split()
    # the registry holds every scenario module of core/scenarios/ (not base.py, nor a
    # private helper shared by scenarios, such as _turning.py)
    import pcpg_sim.core.scenarios as registry
    folder = Path(registry.__file__).parent
    on_disk = sorted(f.stem for f in folder.glob("*.py")
                     if f.stem != "base" and not f.stem.startswith("_"))
    assert int(count) >= 12
    assert scenarios.split(",") == on_disk
    assert {"oncoming", "intersection", "merge"} <= set(on_disk)
