"""Bag I/O: round trips, third-party readers, parameters, killed and truncated bags."""

from __future__ import annotations

import array
import dataclasses
import os
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import StoragePlugin
from rosbags.typesys import Stores, get_typestore

from pcpg_msgs_py.bag import (
    ABORTED_MARKER,
    BagMessage,
    BagWarning,
    BagWriter,
    Compression,
    read_bag,
    read_parameters,
)
from pcpg_msgs_py.convert import to_accel, to_clock, to_odometry, to_trajectory
from pcpg_msgs_py.diagnostics import make_diagnostics
from pcpg_msgs_py.errors import MsgsError
from pcpg_msgs_py.markers import make_markers
from pcpg_msgs_py.types import EgoCommand, Observation, PredictionData, Snapshot

PACKAGE_ROOT = Path(__file__).resolve().parents[2] / "src" / "pcpg_msgs_py"
PARAMS = {
    "scenario": "oncoming",
    "dt": 0.5,
    "horizon": 2.0,
    "weights": {"q": [1.0, 2.5]},
    "seed": 7,
    "use_corrector": True,
}


def plain(x: Any) -> Any:
    """Decoded values as plain Python, whichever library decoded them."""
    if hasattr(type(x), "get_fields_and_field_types"):  # rclpy; a 'byte' field is bytes
        return {
            k: getattr(x, k)[0] if kind == "octet" else plain(getattr(x, k))
            for k, kind in x.get_fields_and_field_types().items()
        }
    if dataclasses.is_dataclass(x):  # rosbags
        return {
            f.name: plain(getattr(x, f.name))
            for f in dataclasses.fields(x)
            if f.name != "__msgtype__" and not f.name.isupper()
        }  # constants
    if hasattr(x, "__slots__") and hasattr(x, "_type"):  # mcap_ros2
        return {k: plain(getattr(x, k)) for k in x.__slots__}
    if isinstance(x, bytes | list | tuple | np.ndarray | array.array):
        return [plain(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    return x


def tick_messages(k: int) -> list[tuple[str, Any]]:
    """The messages of one tick of a two-agent run, as a node would publish them."""
    t = k / 2
    ego = Observation("ego", t, (k * 2.5, 0.1), (5.0, 0.0), 0.0)
    other = Observation("car", t, (100.0 - k * 2.5, 1.2), (-5.0, 0.0), None)
    steps = np.full((4, 2, 2), float(k)) + np.arange(4)[:, None, None]
    pred = PredictionData(t, ("ego", "car"), 0.5, steps, steps * 0.5, steps * 0.1)
    return [
        ("/clock", to_clock(t)),
        ("/ego/odom", to_odometry(ego)),
        ("/agents/odom", to_odometry(other)),
        ("/pcpg/prediction", to_trajectory(pred)),
        ("/ego/cmd_accel", to_accel(EgoCommand(t, (0.5, -0.25)))),
        ("/diagnostics", make_diagnostics(t, [("predictor", "OK", "ok", {"iterations": k})])),
        ("/pcpg/markers", make_markers(Snapshot(t, ego, (other,)), prediction=pred)),
    ]


def expected_messages(ticks: int) -> list[tuple[str, int, Any]]:
    return [(topic, k * 500_000_000, msg) for k in range(ticks) for topic, msg in tick_messages(k)]


def record(path: Path, ticks: int, **options: Any) -> list[tuple[str, int, Any]]:
    messages = expected_messages(ticks)
    with BagWriter(path, **options) as bag:
        bag.write_parameters(PARAMS)
        for topic, stamp, msg in messages:
            bag.write(topic, msg, stamp)
    return messages


@pytest.mark.parametrize("compression", list(Compression))
def test_round_trip_values_equal(tmp_path: Path, compression: Compression) -> None:
    path = tmp_path / "run"
    written = record(path, 12, compression=compression, chunk_size=8 * 1024)
    assert (path / "metadata.yaml").exists() and not (path / ABORTED_MARKER).exists()
    read = read_bag(path)
    assert all(isinstance(m, BagMessage) for m in read)
    assert read[0].topic == "/pcpg/parameters"
    got = [(m.topic, m.stamp_ns, m.msg) for m in read[1:]]
    assert [(t, s) for t, s, _ in got] == [(t, s) for t, s, _ in written]
    for (_, _, a), (_, _, b) in zip(got, written, strict=True):
        assert a == b  # rclpy messages compare by value
    assert read[2].msgtype == "nav_msgs/msg/Odometry"
    assert read_parameters(path) == PARAMS


def test_topic_filter(tmp_path: Path) -> None:
    record(tmp_path / "run", 3)
    with BagWriter(tmp_path / "relative") as bag:
        bag.write("ego/odom", to_odometry(Observation("ego", 0.0, (0, 0), (0, 0))), 0)
    assert [m.topic for m in read_bag(tmp_path / "relative")] == ["/ego/odom"]
    odom = read_bag(tmp_path / "run", topics=["ego/odom", "/agents/odom"])
    assert [m.topic for m in odom] == ["/ego/odom", "/agents/odom"] * 3
    assert read_bag(tmp_path / "run", topics=["nothing"]) == []


def test_rosbags_anyreader_reads_it(tmp_path: Path) -> None:
    written = record(tmp_path / "run", 5, compression=Compression.ZSTD)
    with AnyReader([tmp_path / "run"]) as reader:
        decoded = [
            (c.topic, t, reader.deserialize(raw, c.msgtype)) for c, t, raw in reader.messages()
        ]
    assert len(decoded) == len(written) + 1
    assert [plain(m) for _, _, m in decoded[1:]] == [plain(m) for _, _, m in written]


def test_mcap_ros2_decoder_reads_it(tmp_path: Path) -> None:
    written = record(tmp_path / "run", 5)
    with (tmp_path / "run" / "run.mcap").open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        decoded = [(c.topic, m.log_time, d) for _, c, m, d in reader.iter_decoded_messages()]
    assert [(t, s) for t, s, _ in decoded[1:]] == [(t, s) for t, s, _ in written]
    assert [plain(m) for _, _, m in decoded[1:]] == [plain(m) for _, _, m in written]


def test_parameters_absent_and_written_once(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "plain") as bag:
        bag.write("/clock", to_clock(0.0), 0)
    assert read_parameters(tmp_path / "plain") is None
    with BagWriter(tmp_path / "twice") as bag:
        bag.write_parameters({"a": 1})
        with pytest.raises(MsgsError, match="were already written"):
            bag.write_parameters({"a": 2})
    with BagWriter(tmp_path / "numpy") as bag, pytest.raises(MsgsError, match="plain YAML"):
        bag.write_parameters({"q": np.float64(1.0)})


KILLED_RECORDER = textwrap.dedent(
    """
    import os, signal, sys
    sys.path.insert(0, sys.argv[2])
    sys.path.insert(0, sys.argv[3])
    from test_bag import PARAMS, expected_messages
    from pcpg_msgs_py.bag import BagWriter
    bag = BagWriter(sys.argv[1], chunk_size=int(sys.argv[4]))
    bag.open()
    bag.write_parameters(PARAMS)
    for topic, stamp, msg in expected_messages(int(sys.argv[5])):
        bag.write(topic, msg, stamp)
    os.kill(os.getpid(), signal.SIGKILL)  # no close, no atexit, no buffers flushed
    """
)


def kill_recorder(path: Path, ticks: int, chunk_size: int) -> None:
    env = dict(os.environ, PYTHONWARNINGS="ignore::DeprecationWarning")
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            KILLED_RECORDER,
            str(path),
            str(PACKAGE_ROOT),
            str(Path(__file__).parent),
            str(chunk_size),
            str(ticks),
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == -9, proc.stderr


def test_killed_recorder_keeps_all_closed_chunks(tmp_path: Path) -> None:
    path = tmp_path / "killed"
    kill_recorder(path, 40, 16 * 1024)
    assert not (path / "metadata.yaml").exists()
    with pytest.warns(BagWarning, match=r"read in part.*no metadata.yaml"):
        read = read_bag(path)
    written = expected_messages(40)
    assert 0 < len(read) - 1 < len(written)
    got = [(m.topic, m.stamp_ns, m.msg) for m in read[1:]]
    assert got == written[: len(got)]  # a clean prefix, values equal
    assert len(written) - len(got) < 40  # lost less than a chunk's worth (~20 messages)
    with pytest.warns(BagWarning):
        assert read_parameters(path) == PARAMS


def test_recorder_killed_in_its_first_chunk_keeps_parameters(tmp_path: Path) -> None:
    path = tmp_path / "early"
    kill_recorder(path, 1, 1024 * 1024)
    with pytest.warns(BagWarning):
        read = read_bag(path)
    assert [m.topic for m in read] == ["/pcpg/parameters"]
    with pytest.warns(BagWarning):
        assert read_parameters(path) == PARAMS


@pytest.mark.parametrize("fraction", [0.3, 0.6, 0.97])
def test_truncated_file_reads_up_to_last_complete_chunk(tmp_path: Path, fraction: float) -> None:
    path = tmp_path / "cut"
    written = record(path, 30, chunk_size=8 * 1024, compression=Compression.ZSTD)
    file = path / "cut.mcap"
    data = file.read_bytes()
    file.write_bytes(data[: int(len(data) * fraction)])
    with pytest.warns(BagWarning, match="rosbags cannot read it"):
        read = read_bag(path)
    got = [(m.topic, m.stamp_ns, m.msg) for m in read[1:]]
    assert 0 < len(got) <= len(written) and got == written[: len(got)]
    if fraction < 0.9:  # a cut in the data section loses the chunks after it
        assert len(got) < len(written)


def test_exception_aborts_and_marks_the_bag(tmp_path: Path) -> None:
    path = tmp_path / "aborted"
    written = expected_messages(3)
    with (
        pytest.warns(BagWarning, match=r"aborted.*RuntimeError: solver exploded"),
        pytest.raises(RuntimeError, match="solver exploded"),
        BagWriter(path) as bag,
    ):
        for topic, stamp, msg in written:
            bag.write(topic, msg, stamp)
        raise RuntimeError("solver exploded")
    assert not (path / "metadata.yaml").exists()
    assert "solver exploded" in (path / ABORTED_MARKER).read_text()
    with pytest.warns(BagWarning, match="aborted: RuntimeError"):
        read = read_bag(path)
    assert [(m.topic, m.stamp_ns, m.msg) for m in read] == written  # nothing was lost


def test_exception_can_remove_the_partial_bag(tmp_path: Path) -> None:
    path = tmp_path / "gone"
    with (
        pytest.warns(BagWarning, match="removed"),
        pytest.raises(KeyError),
        BagWriter(path, keep_partial=False) as bag,
    ):
        bag.write("/clock", to_clock(0.0), 0)
        raise KeyError("x")
    assert not path.exists()


def test_ctrl_c_closes_the_bag_normally(tmp_path: Path) -> None:
    path = tmp_path / "stopped"
    with pytest.raises(KeyboardInterrupt), BagWriter(path) as bag:
        bag.write("/clock", to_clock(0.5), 500_000_000)
        raise KeyboardInterrupt
    assert (path / "metadata.yaml").exists() and not (path / ABORTED_MARKER).exists()
    assert [m.stamp_ns for m in read_bag(path)] == [500_000_000]


def test_writer_errors(tmp_path: Path) -> None:
    with pytest.raises(MsgsError, match=r"chunk_size must be in .* got 10\."):
        BagWriter(tmp_path / "a", chunk_size=10)
    (tmp_path / "exists").mkdir()
    with pytest.raises(MsgsError, match=r"Cannot create the bag .*exists"):
        BagWriter(tmp_path / "exists").open()
    bag = BagWriter(tmp_path / "closed")
    with pytest.raises(MsgsError, match="is not open"):
        bag.write("/clock", to_clock(0.0), 0)
    with pytest.warns(BagWarning), pytest.raises(MsgsError), BagWriter(tmp_path / "b") as bag:
        bag.write("/clock", to_clock(0.0), 0)
        with pytest.raises(MsgsError, match="carries rosgraph_msgs/msg/Clock, not"):
            bag.write("/clock", to_accel(EgoCommand(0.0, (0.0, 0.0))), 0)
        with pytest.raises(MsgsError, match=r"non-negative integer of nanoseconds, got 0\.5"):
            bag.write("/clock", to_clock(0.0), 0.5)  # type: ignore[arg-type]
        with pytest.raises(MsgsError, match="is not an rclpy message object"):
            bag.write("/x", {"not": "a message"}, 0)
        with pytest.raises(MsgsError, match="Cannot add topic '/y' of type 'no_pkg/msg/X'"):
            bag.add_connection("/y", "no_pkg/msg/X")
        raise MsgsError("end of the checks")
    with pytest.raises(MsgsError, match="does not exist"):
        read_bag(tmp_path / "missing")


def test_unknown_types_are_skipped_with_a_warning(tmp_path: Path) -> None:
    store = get_typestore(Stores.ROS2_JAZZY)
    tf_type = store.types["tf2_msgs/msg/TFMessage"]  # in the typestore, not in rclpy here
    with Writer(tmp_path / "mixed", version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        tf = writer.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=store)
        clock = writer.add_connection("/clock", "rosgraph_msgs/msg/Clock", typestore=store)
        writer.write(tf, 1, store.serialize_cdr(tf_type(transforms=[]), tf_type.__msgtype__))
        writer.write(
            clock,
            2,
            bytes(__import__("rclpy.serialization").serialization.serialize_message(to_clock(1.0))),
        )
    with pytest.warns(BagWarning, match="unknown type 'tf2_msgs/msg/TFMessage'"):
        read = read_bag(tmp_path / "mixed")
    assert [m.topic for m in read] == ["/clock"]
