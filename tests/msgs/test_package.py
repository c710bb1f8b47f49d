"""Package contract: public names, ROS-free core modules, ament_python files."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from catkin_pkg.package import parse_package

import pcpg_msgs_py

ROOT = Path(__file__).resolve().parents[2] / "src" / "pcpg_msgs_py"


def isort_key(name: str) -> tuple[int, str]:
    """The order of ruff's RUF022: CONSTANTS, then Classes, then functions."""
    return (0 if name.isupper() else 1 if name[0].isupper() else 2, name)


def test_all_is_sorted_and_resolves() -> None:
    assert pcpg_msgs_py.__all__ == sorted(pcpg_msgs_py.__all__, key=isort_key)
    assert set(pcpg_msgs_py.__all__) == set(pcpg_msgs_py._HOME)
    for name in pcpg_msgs_py.__all__:
        assert getattr(pcpg_msgs_py, name) is not None


def test_ros_free_modules_import_without_ros() -> None:
    """types, stamps, validate, snapshot and topics work with rclpy and msgs unimportable."""
    code = (
        "import sys\n"
        "for name in ('rclpy', 'builtin_interfaces', 'nav_msgs', 'geometry_msgs', 'std_msgs',"
        " 'rosbags', 'diagnostic_msgs'):\n"
        "    sys.modules[name] = None\n"
        f"sys.path.insert(0, {str(ROOT)!r})\n"
        "from pcpg_msgs_py import Observation, SnapshotAssembler, seconds_to_ns, EGO_ODOM\n"
        "asm = SnapshotAssembler(expected_ids=())\n"
        "asm.add_ego(Observation('ego', 0.5, (0, 0), (1, 0)))\n"
        "assert asm.pop_ready()[0].stamp == 0.5 and seconds_to_ns(0.5) == 500_000_000\n"
        "try:\n"
        "    import pcpg_msgs_py.convert\n"
        "except ImportError:\n"
        "    print('convert needs ROS, as expected')\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "as expected" in proc.stdout


def test_ament_python_layout() -> None:
    assert (ROOT / "resource" / "pcpg_msgs_py").is_file()
    assert (ROOT / "pcpg_msgs_py" / "py.typed").is_file()
    assert "install_scripts=$base/lib/pcpg_msgs_py" in (ROOT / "setup.cfg").read_text()
    tree = ET.parse(ROOT / "package.xml").getroot()
    assert tree.get("format") == "3" and tree.findtext("name") == "pcpg_msgs_py"
    deps = {e.text for e in tree.findall("exec_depend")}
    assert {
        "rclpy",
        "nav_msgs",
        "geometry_msgs",
        "trajectory_msgs",
        "diagnostic_msgs",
        "visualization_msgs",
        "rosgraph_msgs",
        "builtin_interfaces",
        "std_msgs",
        "python3-numpy",
    } <= deps
    assert not any("pcpg_" in (d or "") for d in deps)
    assert tree.findtext("export/build_type") == "ament_python"


def test_no_dependency_on_other_pcpg_packages() -> None:
    for source in (ROOT / "pcpg_msgs_py").glob("*.py"):
        text = source.read_text()
        assert "pcpg_planner" not in text and "pcpg_sim" not in text, source


def test_package_xml_parses_with_catkin_pkg() -> None:
    package = parse_package(ROOT / "package.xml")
    assert package.name == "pcpg_msgs_py" and package.get_build_type() == "ament_python"
