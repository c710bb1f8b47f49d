"""The three executables as separate OS processes, started the way ``ros2 run`` would."""

from __future__ import annotations

import json
import signal
import subprocess

import numpy as np
import pytest

from pcpg_sim.core.loader import load_scenario
from pcpg_sim.core.runner import simulate

from .conftest import CONFIG, executable

pytestmark = pytest.mark.ros

NAMES = ("pcpg-predictor", "pcpg-corrector", "pcpg-sim")


@pytest.mark.parametrize(("name", "own"), [
    ("pcpg-predictor", "snapshot_grace"), ("pcpg-corrector", "method"),
    ("pcpg-sim", "lockstep")])
def test_help_exits_0_and_lists_the_parameters(name, own, ros_env):
    out = subprocess.run([executable(name), "--help"], env=ros_env, check=False,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith(f"usage: {name}")
    for key in ("planner.dt", "planner.horizon_steps", "planner.safe_distance", own):
        assert f"  {key} (" in out.stdout
    assert "unit s, [0.01, 2]" in out.stdout  # planner.dt's unit and range


@pytest.mark.parametrize(("args", "message"), [
    (["--executor", "multi"], "--executor takes one of lean, single, events, not 'multi'"),
    (["--executor"], "--executor takes one of lean, single, events, not ''"),
    (["--executor=events", "--foxglove", "0"], "--foxglove needs --executor single")])
def test_a_bad_executor_is_refused(args, message, ros_env):
    out = subprocess.run([executable("pcpg-predictor"), *args], env=ros_env, check=False,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert message in out.stderr


def test_help_lists_the_executors(ros_env):
    out = subprocess.run([executable("pcpg-corrector"), "--help"], env=ros_env, check=False,
                         capture_output=True, text=True, timeout=60)
    assert "--executor events" in out.stdout and "--executor single" in out.stdout


def test_an_unknown_argument_is_refused(ros_env):
    out = subprocess.run([executable("pcpg-predictor"), "--frobnicate"], env=ros_env,
                         check=False, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert "unknown argument '--frobnicate'" in out.stderr


@pytest.mark.parametrize(("name", "section", "text", "message"), [
    ("pcpg-predictor", "planner", "dt: 5.0",
     "'planner.dt' = 5.0 is out of range; allowed [0.01, 2] s"),
    ("pcpg-corrector", "planner", "dt: 0.0", "'planner.dt' = 0.0 is out of range"),
    ("pcpg-sim", "planner", "dt: -1.0", "'planner.dt' = -1.0 is out of range"),
    ("pcpg-predictor", "planner", "dtt: 0.5", "Unknown parameter 'planner.dtt'"),
    ("pcpg-sim", "scenario", "speed: 99.0", "'scenario.speed' = 99.0 is out of range"),
])
def test_a_bad_params_file_stops_the_node_naming_the_key(name, section, text, message,
                                                         tmp_path, ros_env):
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"/**:\n  ros__parameters:\n    {section}:\n      {text}\n")
    out = subprocess.run([executable(name), "--ros-args", "--params-file", str(bad)],
                         env=ros_env, check=False, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2, out.stdout + out.stderr
    assert message in out.stderr
    assert "Traceback" not in out.stderr


@pytest.mark.parametrize("executor", ["lean", "single", "events"])
def test_three_processes_run_oncoming_in_lockstep_to_the_end(executor, ros_env, processes):
    """predictor, corrector and sim as three processes, in a namespace, on sim time, on
    either executor (``--executor``), with the ROS-free run's outcome."""
    common = ["--executor", executor, "--ros-args", "--params-file", str(CONFIG), "-r",
              f"__ns:=/pcpg_test_{executor}"]
    for name in NAMES[:2]:
        processes.append(subprocess.Popen(
            [executable(name), *common, "-p", "use_sim_time:=true", "-p", "trigger:=lockstep"],
            env=ros_env,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    sim = subprocess.Popen([executable("pcpg-sim"), *common, "-p", "seed:=0", "-p", "run:=1"],
                           env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True)
    processes.append(sim)
    out, err = sim.communicate(timeout=90)  # discovery, then 30 lockstep ticks
    assert sim.returncode == 0, err
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["ticks"] == summary["steps"] == 30
    assert summary["mode"] == "lockstep"
    assert summary["unanswered_ticks"] == 0, err
    assert summary["metrics"]["collision"] is False
    assert summary["metrics"]["bound_ticks"] > 0  # the corrector's diagnostics came through
    scenario = load_scenario("oncoming", CONFIG)
    _, metrics = simulate(scenario, scenario.sample(np.random.default_rng([0, 1])), "pcpg")
    assert summary["metrics"]["min_distance"] == pytest.approx(metrics.min_distance, abs=1e-9)
    # each status tells its node's whole stage call, which holds its reported solve
    staged, over = np.array(summary["stage_overhead_ms"]), np.array(summary["overhead_ms"])
    assert np.isfinite(staged).all() and (staged <= over).all()
    assert "Traceback" not in err
    for proc in processes[:2]:  # Ctrl-C ends a node quietly
        proc.send_signal(signal.SIGINT)
        _, perr = proc.communicate(timeout=20)
        assert proc.returncode == 0, perr
        assert "Traceback" not in perr
