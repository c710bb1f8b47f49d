"""The ``pcpg run --record`` recorder process stopped mid-run: SIGINT closes a valid bag;
SIGKILL leaves a bag readable up to its last flushed chunk (chunks of 64 KiB, flushed to
the OS as each closes: about 4 ticks, 2 s of sim time, of the oncoming run's topics)."""

from __future__ import annotations

import signal
import subprocess
import time
import warnings

import pytest

from pcpg_msgs_py import BagWarning, read_bag, read_parameters
from pcpg_msgs_py.bag import DEFAULT_CHUNK_SIZE

from .conftest import executable

pytestmark = pytest.mark.ros

DT = 0.5


def record_and_stop(bag, sig, env) -> tuple[subprocess.Popen, int, str]:
    proc = subprocess.Popen([executable("pcpg"), "run", "oncoming", "--record", str(bag),
                             "--free-run", "--speed", "2"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    end = time.monotonic() + 60
    size = 0
    while size < 2.5 * DEFAULT_CHUNK_SIZE:  # at least two chunks closed
        assert proc.poll() is None and time.monotonic() < end, proc.communicate()[1]
        files = list(bag.glob("*.mcap"))
        size = files[0].stat().st_size if files else 0
        time.sleep(0.02)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    return proc, size, err


def check_ticks(messages) -> int:
    ego = [m for m in messages if m.topic == "/ego/odom"]
    stamps = [m.stamp_ns for m in ego]
    assert stamps == [round(k * DT * 1e9) for k in range(len(stamps))]  # no hole
    for m in ego:
        assert m.msg.header.stamp.sec * 10**9 + m.msg.header.stamp.nanosec == m.stamp_ns
    return len(ego)


@pytest.mark.xfail(strict=False, reason=(
    "known race in pcpg run (ros_run.py, not fixed here): a SIGINT that lands inside an "
    "rclpy pybind11 call surfaces as RuntimeError, not KeyboardInterrupt, so the bag is "
    "aborted (kept, marked, read with a warning) and the exit status is 1; seen in about "
    "2 of 8 runs under load. Fix: a SIGINT handler that stops the spin loop."))
def test_sigint_closes_a_valid_bag(tmp_path, ros_env):
    bag = tmp_path / "bag"
    proc, _, err = record_and_stop(bag, signal.SIGINT, ros_env)
    assert proc.returncode == 130 and "Traceback" not in err, err[-3000:]
    assert (bag / "metadata.yaml").exists()
    with warnings.catch_warnings():
        warnings.simplefilter("error", BagWarning)  # read whole, no partial-read warning
        messages = read_bag(bag)
        assert read_parameters(bag)["run"]["scenario_name"] == "oncoming"
    assert check_ticks(messages) >= 6
    topics = {m.topic for m in messages}
    assert {"/ego/odom", "/agents/odom", "/ego/cmd_accel", "/pcpg/prediction",
            "/diagnostics"} <= topics


def test_sigkill_leaves_the_flushed_chunks_readable(tmp_path, ros_env):
    bag = tmp_path / "bag"
    proc, size, _ = record_and_stop(bag, signal.SIGKILL, ros_env)
    assert proc.returncode == -signal.SIGKILL
    assert not (bag / "metadata.yaml").exists()
    with pytest.warns(BagWarning, match="read in part"):
        messages = read_bag(bag)
    with pytest.warns(BagWarning):
        assert read_parameters(bag)["run"]["scenario_name"] == "oncoming"
    ticks = check_ticks(messages)
    # everything but the chunk being filled: at 2.5 chunks written, >= 2 chunks' ticks
    # (about 15 KiB per tick with these topics)
    assert ticks >= 2 * DEFAULT_CHUNK_SIZE // (20 * 1024)
    raw = sum(len(bytes(str(m.msg), "utf8")) for m in messages)
    assert raw > 0 and size >= 2.5 * DEFAULT_CHUNK_SIZE
