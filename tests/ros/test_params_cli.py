"""``--params-file`` and ``-p`` on the executables' command lines: a ``-p`` on top of a
params file wins over the file's value and is checked like it; a missing, unreadable or
unparsable params file is one line and exit code 2."""

from __future__ import annotations

import os
import subprocess

import pytest

from .conftest import CONFIG, executable

pytestmark = pytest.mark.ros


def run(args: list[str], env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(args, env=env, check=False, capture_output=True, text=True,
                          timeout=120)


@pytest.mark.parametrize(("exe", "param", "message"), [
    ("pcpg-predictor", "planner.horizon_steps:=2.5",
     "Parameter 'planner.horizon_steps' must be an integer, got 2.5."),
    ("pcpg-corrector", "planner.dt:=5.0", "'planner.dt' = 5.0 is out of range"),
    ("pcpg-sim", "seed:=-1", "'seed' = -1 is out of range"),
])
def test_a_p_override_on_top_of_a_params_file_is_checked_like_the_file(exe, param, message,
                                                                       ros_env):
    out = run([executable(exe), "--ros-args", "--params-file", str(CONFIG), "-p", param],
              ros_env)
    assert out.returncode == 2, out.stdout + out.stderr
    assert message in out.stderr
    assert "Traceback" not in out.stderr


def test_a_p_override_wins_over_the_params_file(ros_env):
    assert "horizon_steps: 4" in CONFIG.read_text()
    proc = subprocess.Popen(
        [executable("pcpg-predictor"), "--ros-args", "--params-file", str(CONFIG), "-p",
         "planner.horizon_steps:=6", "-r", f"__ns:=/params_cli_{os.getpid()}"],
        env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert proc.stdout is not None
        lines = []
        for line in proc.stdout:  # ends at the ready line (or when the process exits)
            lines.append(line)
            if "Predictor ready" in line:
                break
        assert "horizon 6 steps" in lines[-1], "".join(lines)
    finally:
        proc.kill()
        proc.wait(timeout=10)


@pytest.mark.parametrize("exe", ["pcpg-predictor", "pcpg-sim"])
def test_a_missing_params_file_is_one_line_and_exit_2(exe, tmp_path, ros_env):
    missing = tmp_path / "nowhere.yaml"
    out = run([executable(exe), "--ros-args", "--params-file", str(missing)], ros_env)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        f"{exe}: error: cannot read the params file '{missing}': No such file or directory."]


def test_an_unreadable_params_file_is_one_line_and_exit_2(tmp_path, ros_env):
    folder = tmp_path / "config.yaml"  # a folder: unreadable as a file, even for root
    folder.mkdir()
    out = run([executable("pcpg-corrector"), "--ros-args", "--params-file", str(folder)],
              ros_env)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        f"pcpg-corrector: error: cannot read the params file '{folder}': Is a directory."]


def test_an_unparsable_params_file_is_one_line_and_exit_2(tmp_path, ros_env):
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: [b\n")
    out = run([executable("pcpg-predictor"), "--ros-args", "--params-file", str(bad)],
              ros_env)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert lines[0].startswith("pcpg-predictor: error: Failed to parse ROS arguments: "
                               "Couldn't parse params file")
    assert "/project/src" not in lines[0]
