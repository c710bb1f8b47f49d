"""A recorded ``pcpg run`` bag holds every contract topic and reads back with rosbags'
AnyReader and with mcap + mcap_ros2, decoding to the values that were published."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from pcpg_msgs_py import LANE_REFERENCES, MESSAGE_TYPES
from pcpg_sim.ros_run import run_ros

pytestmark = pytest.mark.ros

#: every contract topic but the lane references: those come from a behaviour layer above
#: the planner, which a synthetic ``pcpg run`` has none of (the nodes keep their config's)
TOPICS = {"/" + t.lstrip("/"): ty for t, ty in MESSAGE_TYPES.items() if t != LANE_REFERENCES}


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    bag = tmp_path_factory.mktemp("bag") / "run"
    return run_ros("oncoming", seed=0, record=bag)


def _stamp(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def _check(recorded, topics: dict[str, str], messages: dict[str, list]) -> None:
    """Compare decoded messages (attribute access, any reader) with the run."""
    assert topics == TOPICS
    trace = recorded.trace
    n = len(trace.commands)
    ego = messages["/ego/odom"]
    assert [round(_stamp(m) / trace.dt) for m in ego] == list(range(n))
    np.testing.assert_array_equal([[m.pose.pose.position.x, m.pose.pose.position.y] for m in ego],
                                  trace.positions[:n, 0])
    np.testing.assert_array_equal([[m.twist.twist.linear.x, m.twist.twist.linear.y] for m in ego],
                                  trace.velocities[:n, 0])
    agents = messages["/agents/odom"]
    assert {m.child_frame_id for m in agents} == {"v2"}
    np.testing.assert_array_equal([[m.pose.pose.position.x, m.pose.pose.position.y]
                                   for m in agents], trace.positions[:n, 1])
    cmds = messages["/ego/cmd_accel"]
    np.testing.assert_array_equal([[m.accel.linear.x, m.accel.linear.y] for m in cmds],
                                  trace.commands)
    assert [_stamp(m) for m in cmds] == [_stamp(m) for m in ego]  # the tick each answers
    for topic, attr in (("/pcpg/prediction", "prediction"),
                        ("/pcpg/corrected_prediction", "corrected")):
        msgs = messages[topic]
        assert len(msgs) == n
        for msg, dec in zip(msgs, trace.decisions):
            assert list(msg.joint_names) == ["ego", "v2"]
            pos = np.array([[[t.translation.x, t.translation.y] for t in p.transforms]
                            for p in msg.points])
            np.testing.assert_array_equal(pos, getattr(dec, attr).positions)
    assert [m.clock.sec + 1e-9 * m.clock.nanosec for m in messages["/clock"]] == [
        k * trace.dt for k in range(n)]
    names = {s.name for m in messages["/diagnostics"] for s in m.status}
    assert names == {"pcpg_predictor", "pcpg_corrector"}
    assert len(messages["/pcpg/markers"]) == 2 * n  # predictor's and corrector's
    params = yaml.safe_load(messages["/pcpg/parameters"][0].data)
    assert params == recorded.parameters
    assert params["planner"]["dt"] == 0.5 and params["run"]["method"] == "pcpg"


def test_bag_reads_back_with_rosbags_anyreader(recorded):
    from rosbags.highlevel import AnyReader

    messages: dict[str, list] = {}
    with AnyReader([recorded.bag]) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        for conn, _, raw in reader.messages():
            messages.setdefault(conn.topic, []).append(reader.deserialize(raw, conn.msgtype))
    _check(recorded, topics, messages)


def test_bag_reads_back_with_mcap_ros2(recorded):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    (file,) = recorded.bag.glob("*.mcap")
    messages: dict[str, list] = {}
    topics: dict[str, str] = {}
    with file.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for schema, channel, _, decoded in reader.iter_decoded_messages(log_time_order=False):
            topics[channel.topic] = schema.name
            messages.setdefault(channel.topic, []).append(decoded)
    _check(recorded, topics, messages)


def test_bag_metadata_carries_the_parameters(recorded):
    meta = yaml.safe_load((recorded.bag / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    assert info["storage_identifier"] == "mcap"
    stored = yaml.safe_load(info["custom_data"]["pcpg.parameters"])
    assert stored == recorded.parameters


def test_recording_into_an_existing_folder_is_refused(recorded):
    from pcpg_planner.core.errors import ConfigError

    with pytest.raises(ConfigError, match="exists already"):
        run_ros("oncoming", record=recorded.bag)


def _log_times(bag) -> list[tuple[str, int, object]]:
    from pcpg_msgs_py import read_bag

    return [(m.topic, m.stamp_ns, m.msg) for m in read_bag(bag)]


def test_a_run_is_logged_at_its_receive_times_on_the_sim_clock(recorded):
    """Every message keeps its header stamp and is logged when the recorder got it, on
    the sim clock: the parameters at 0 (before the first /clock), everything else within
    the run's sim time (how far behind its stamp depends on the load: not checked)."""
    logged = _log_times(recorded.bag)
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, _, m in logged
              if hasattr(m, "header")]
    clocks = [m.clock.sec * 10**9 + m.clock.nanosec for t, _, m in logged if t == "/clock"]
    assert len(stamps) > 100 and max(stamps) == max(clocks)
    assert all(0 <= log <= max(clocks) for _, log, _ in logged)
    assert [log for t, log, _ in logged if t == "/pcpg/parameters"] == [0]


def test_the_recorder_logs_a_live_feed_at_wall_receive_times_not_its_stamps(tmp_path):
    """A feed stamped far from now (an old log played back, wall stamps of another
    machine) and a message without a header are logged on one time line, the recorder's
    wall clock at receipt, so the bag does not span decades; the stamps are kept."""
    import time

    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from pcpg_msgs_py import BagWriter, Observation, qos_profile, to_clock, to_odometry
    from pcpg_sim.ros_run import Recorder

    stamp = 1_000_000_000.25  # September 2001
    context = Context()
    context.init(args=[])
    before = time.time_ns()
    try:
        ns = {"namespace": f"/rec_{id(tmp_path) % 10**6}", "context": context}
        with BagWriter(tmp_path / "live") as writer:
            recorder = Recorder(writer, {"run": {"method": "pcpg"}}, **ns)
            source = Node("feed", **ns)
            odom = source.create_publisher(type(to_odometry(Observation(
                "ego", 0.0, (0.0, 0.0), (0.0, 0.0)))), "ego/odom", qos_profile("ego/odom"))
            clock = source.create_publisher(type(to_clock(0.0)), "/clock", 10)
            spinner = SingleThreadedExecutor(context=context)
            spinner.add_node(recorder)
            spinner.add_node(source)
            deadline = time.monotonic() + 10.0
            while recorder.count < 4 and time.monotonic() < deadline:
                odom.publish(to_odometry(Observation("ego", stamp, (1.0, 2.0), (0.0, 5.0))))
                clock.publish(to_clock(7.5))
                spinner.spin_once(timeout_sec=0.05)
            spinner.shutdown()
            for node in (recorder, source):
                node.destroy_node()
        assert recorder.count >= 4, "the recorder heard nothing within 10 s"
    finally:
        context.try_shutdown()
    after = time.time_ns()
    logged = _log_times(tmp_path / "live")
    assert {t for t, *_ in logged} >= {"/pcpg/parameters", f"{ns['namespace']}/ego/odom"}
    assert all(before <= log <= after for _, log, _ in logged), "logged at receive times"
    odoms = [m for t, _, m in logged if t.endswith("/ego/odom")]
    assert odoms and all(m.header.stamp.sec == 1_000_000_000
                         and m.header.stamp.nanosec == 250_000_000 for m in odoms)

