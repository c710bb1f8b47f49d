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
