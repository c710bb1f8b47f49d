"""Every package under src/ is an ament_python package whose package.xml parses
(catkin_pkg) and declares the ROS packages its code really imports."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from catkin_pkg.package import parse_package

SRC = Path(__file__).resolve().parents[2] / "src"
PACKAGES = sorted(p.name for p in SRC.iterdir() if (p / "package.xml").exists())
ROS_IMPORT = re.compile(r"^\s*(?:from|import)\s+([a-z_]+(?:_msgs|_interfaces)|rclpy)\b", re.M)
OURS = {"pcpg_msgs_py", "pcpg_planner", "pcpg_sim"}


def test_the_three_packages_exist():
    assert PACKAGES == ["pcpg_msgs_py", "pcpg_planner", "pcpg_sim"]


@pytest.mark.parametrize("name", PACKAGES)
def test_package_xml_parses_and_declares_real_dependencies(name):
    root = SRC / name
    pkg = parse_package(str(root / "package.xml"))
    assert pkg.name == name and pkg.package_format == 3
    assert pkg.get_build_type() == "ament_python"
    declared = {d.name for d in pkg.exec_depends}
    used = set()
    for py in (root / name).rglob("*.py"):
        used |= set(ROS_IMPORT.findall(py.read_text()))
        used |= {m for m in re.findall(r"^\s*(?:from|import)\s+(pcpg_[a-z_]+)", py.read_text(),
                                       re.M) if m in OURS and m != name}
    missing = sorted(used - declared)
    assert not missing, f"{name}/package.xml lacks exec_depend on {missing}"
    assert (root / "resource" / name).is_file()
    # ros2 run looks in lib/<pkg>; no [develop] script_dir, so pip -e puts scripts in bin/
    assert f"install_scripts=$base/lib/{name}" in (root / "setup.cfg").read_text()
    assert "[develop]" not in (root / "setup.cfg").read_text()
