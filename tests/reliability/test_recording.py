"""The ``pcpg run --record`` recorder process stopped mid-run: SIGINT closes a valid bag;
SIGKILL leaves a bag readable up to its last flushed chunk (chunks of 64 KiB, flushed to
the OS as each closes: about 4 ticks, 2 s of sim time, of the oncoming run's topics);
``pcpg replay`` reads both and replays every tick they hold."""

from __future__ import annotations

import re
import signal
import subprocess
import time
import warnings

import pytest

from pcpg_msgs_py import BagWarning, read_bag, read_parameters
from pcpg_msgs_py.bag import ABORTED_MARKER, DEFAULT_CHUNK_SIZE

from .conftest import CONFIG, executable

pytestmark = pytest.mark.ros

DT = 0.5


def record_and_stop(bag, sig, env, *, chunks: float = 2.5) -> tuple[subprocess.Popen, int, str]:
    """Record a lockstep run of oncoming lasting 100 s of sim time (200 ticks, each
    answered or timed out: about 15 KiB each), and send ``sig`` once ``chunks`` chunks
    are on disk (3.5 chunks: about 15 ticks). The bag grows by ticks, not by wall time,
    so however loaded the machine, the signal lands mid-run, never after its end."""
    config = bag.parent / "oncoming_100s.yaml"
    text = CONFIG.read_text()
    assert text.count("duration: 15.0") == 1
    config.write_text(text.replace("duration: 15.0", "duration: 100.0"))
    proc = subprocess.Popen([executable("pcpg"), "run", "oncoming", "--record", str(bag),
                             "--config", str(config)],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    end = time.monotonic() + 60
    size = 0
    while size < chunks * DEFAULT_CHUNK_SIZE:  # e.g. 2.5: at least two chunks closed
        assert proc.poll() is None and time.monotonic() < end, proc.communicate()[1]
        files = list(bag.glob("*.mcap"))
        size = files[0].stat().st_size if files else 0
        time.sleep(0.02)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    return proc, size, err


def replay(bag, env, ticks: int) -> None:
    """``pcpg replay`` reads the bag (whole or in part) and replays every tick it holds
    through fresh nodes: exit 0 (match) or 1 (divergence), not 2 (unusable bag). What is
    tested here is that a cut-off bag is read, not whether it matches (the golden bags'
    tests do that)."""
    out = subprocess.run([executable("pcpg"), "replay", str(bag)], env=env, text=True,
                         capture_output=True, timeout=300, check=False)
    assert out.returncode in (0, 1), (out.stdout + out.stderr)[-3000:]
    found = re.search(r": (\d+) ticks, ", out.stdout)
    assert found and int(found.group(1)) >= ticks, out.stdout[-2000:]


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def check_ticks(messages) -> int:
    """The ticks the bag holds: the ego odometry's header stamps (which tick each message
    is) are 0, dt, 2 dt, ... with no hole and no repeat. The log times are receive times on
    the recorder's sim clock (the last /clock its time source took in), so they identify
    no tick: how far they lag or lead a stamp depends on the load and on the order in
    which the executor takes the ready subscriptions, and messages of equal log time may
    be read in either order (tests/ros/test_bag.py checks them on a whole run)."""
    ego = [m for m in messages if m.topic == "/ego/odom"]
    stamps = sorted(stamp_ns(m.msg) for m in ego)
    assert stamps == [round(k * DT * 1e9) for k in range(len(stamps))]  # no hole
    return len(ego)


@pytest.mark.parametrize("chunks", [1.5, 2.5, 3.5])
def test_sigint_closes_a_valid_bag(tmp_path, ros_env, chunks):
    """SIGINT at three points of the run (it lands wherever the main thread is: in a
    solve, in an rclpy call, in the bag writer): each time exit 130 without a traceback,
    a closed bag (metadata.yaml) read whole without warning, every tick from 0 on."""
    bag = tmp_path / "bag"
    proc, _, err = record_and_stop(bag, signal.SIGINT, ros_env, chunks=chunks)
    assert proc.returncode == 130 and "Traceback" not in err, err[-3000:]
    assert (bag / "metadata.yaml").exists() and not (bag / ABORTED_MARKER).exists()
    with warnings.catch_warnings():
        warnings.simplefilter("error", BagWarning)  # read whole, no partial-read warning
        messages = read_bag(bag)
        assert read_parameters(bag)["run"]["scenario_name"] == "oncoming"
    assert check_ticks(messages) >= int(chunks * DEFAULT_CHUNK_SIZE) // (20 * 1024)
    topics = {m.topic for m in messages}
    assert {"/ego/odom", "/agents/odom", "/ego/cmd_accel", "/pcpg/prediction",
            "/diagnostics"} <= topics
    # the last tick recorded was answered: the graph was drained before the bag closed
    last = max(stamp_ns(m.msg) for m in messages if m.topic == "/ego/odom")
    assert any(m.topic == "/ego/cmd_accel" and stamp_ns(m.msg) == last for m in messages)
    if chunks == 2.5:
        replay(bag, ros_env, check_ticks(messages))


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
    replay(bag, ros_env, ticks - 1)  # the last tick's outputs may be cut off
    # everything but the chunk being filled: at 2.5 chunks written, >= 2 chunks' ticks
    # (about 15 KiB per tick with these topics)
    assert ticks >= 2 * DEFAULT_CHUNK_SIZE // (20 * 1024)
    raw = sum(len(bytes(str(m.msg), "utf8")) for m in messages)
    assert raw > 0 and size >= 2.5 * DEFAULT_CHUNK_SIZE
