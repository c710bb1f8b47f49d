"""``--foxglove PORT`` on ``pcpg run`` and on the node executables: a Foxglove client
watches the live graph (tests/ros/foxglove_client.py); every wait is bounded."""

from __future__ import annotations

import queue
import re
import signal
import subprocess
import threading
import time

import pytest

from pcpg_msgs_py import MESSAGE_TYPES, from_time, read_bag
from pcpg_sim.cli import main as cli_main

from .conftest import CONFIG, ROOT, executable
from .foxglove_client import FoxgloveClient

pytestmark = pytest.mark.ros

URL = re.compile(r"Foxglove live view on (ws://127\.0\.0\.1:\d+)")
WATCHED = ["/ego/cmd_accel", "/pcpg/prediction", "/diagnostics", "/pcpg/markers"]


def start(args: list[str], env: dict[str, str],
          processes: list[subprocess.Popen]) -> tuple[subprocess.Popen, queue.Queue[str]]:
    """Start a child; its stderr lines go to a queue (read by a thread, so never blocked)."""
    proc = subprocess.Popen(args, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    processes.append(proc)
    lines: queue.Queue[str] = queue.Queue()
    assert proc.stderr is not None
    stderr = proc.stderr
    threading.Thread(target=lambda: [lines.put(line) for line in stderr], daemon=True).start()
    return proc, lines


def live_url(proc: subprocess.Popen, lines: queue.Queue[str], timeout: float) -> str:
    """The URL the child's live view logs at start."""
    deadline, seen = time.monotonic() + timeout, []
    while time.monotonic() < deadline:
        try:
            line = lines.get(timeout=max(0.0, deadline - time.monotonic()))
        except queue.Empty:
            break
        seen.append(line)
        if match := URL.search(line):
            return match.group(1)
    proc.kill()
    pytest.fail(f"no live-view URL within {timeout} s; stderr: {''.join(seen)[-2000:]}")


def test_pcpg_run_serves_the_live_graph_and_the_client_decodes_what_the_bag_records(
        tmp_path, ros_env, processes):
    """A free run at speed 2 (30 ticks in 7.5 s of wall time) with --record: each command
    and prediction the client decodes with the embedded schema equals the recorded one of
    its stamp, and the diagnostics and markers decode into the nodes' fields."""
    bag = tmp_path / "bag"
    proc, lines = start([executable("pcpg"), "run", "oncoming", "--free-run", "--speed", "2",
                         "--foxglove", "0", "--record", str(bag), "--json"], ros_env, processes)
    url = live_url(proc, lines, timeout=120.0)
    got: dict[str, list] = {topic: [] for topic in WATCHED}
    with FoxgloveClient(url) as client:
        assert set(client.advertised(len(MESSAGE_TYPES))) == {
            t if t.startswith("/") else f"/{t}" for t in MESSAGE_TYPES}
        client.subscribe(WATCHED)
        deadline = time.monotonic() + 120.0
        while not client.closed and time.monotonic() < deadline:  # until the run ends
            message = client.next_message(timeout=max(0.0, deadline - time.monotonic()))
            if message is not None:
                topic, _, payload = message
                got[topic].append(client.decode(topic, payload))
    assert proc.wait(timeout=60) == 0
    assert all(got[topic] for topic in WATCHED), {t: len(v) for t, v in got.items()}

    recorded = {topic: {from_time(m.msg.header.stamp): m.msg for m in read_bag(bag, [topic])}
                for topic in ("/ego/cmd_accel", "/pcpg/prediction")}
    for live in got["/ego/cmd_accel"]:
        want = recorded["/ego/cmd_accel"][live.header.stamp.sec + 1e-9 * live.header.stamp.nanosec]
        assert (live.accel.linear.x, live.accel.linear.y) == (want.accel.linear.x,
                                                              want.accel.linear.y)
    for live in got["/pcpg/prediction"]:
        want = recorded["/pcpg/prediction"][live.header.stamp.sec
                                            + 1e-9 * live.header.stamp.nanosec]
        assert list(live.joint_names) == list(want.joint_names) and live.joint_names[0] == "ego"
        assert [[(t.translation.x, t.translation.y) for t in p.transforms] for p in live.points] \
            == [[(t.translation.x, t.translation.y) for t in p.transforms] for p in want.points]
    names = {s.name for d in got["/diagnostics"] for s in d.status}
    assert names <= {"pcpg_predictor", "pcpg_corrector"} and names
    for markers in got["/pcpg/markers"]:
        assert markers.markers and {m.header.frame_id for m in markers.markers} == {"map"}


def test_the_predictor_executable_serves_its_remapped_topics(ros_env, processes):
    proc, lines = start([executable("pcpg-predictor"), "--foxglove", "0", "--ros-args",
                         "--params-file", str(CONFIG),
                         "-r", "__ns:=/car1", "-r", "ego/odom:=/loc/odom"], ros_env, processes)
    with FoxgloveClient(live_url(proc, lines, timeout=120.0)) as client:
        channels = client.advertised(len(MESSAGE_TYPES))
    assert {"/loc/odom", "/car1/agents/odom", "/car1/pcpg/prediction", "/clock"} \
        <= set(channels)
    assert len(channels) == len(MESSAGE_TYPES) and "/ego/odom" not in channels
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=30) == 0


@pytest.mark.parametrize("exe", ["pcpg-predictor", "pcpg-corrector"])
def test_the_executables_refuse_a_bad_port_and_document_the_option(exe):
    bad = subprocess.run([executable(exe), "--foxglove", "70000"], check=False,
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2
    assert "--foxglove PORT must be an integer in [0, 65535], got 70000" in bad.stderr
    usage = subprocess.run([executable(exe), "--help"], check=False, capture_output=True,
                           text=True, timeout=60)
    assert usage.returncode == 0 and "--foxglove PORT" in usage.stdout


def test_pcpg_run_refuses_a_bad_port_before_any_node_starts(capsys):
    assert cli_main(["run", "oncoming", "--foxglove", "70000"]) == 2
    assert "--foxglove PORT must be an integer in [0, 65535], got 70000" in capsys.readouterr().err
