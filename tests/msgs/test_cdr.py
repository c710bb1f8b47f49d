"""``odometry_from_cdr`` (the planner nodes' raw odometry input) gives exactly what
``from_odometry`` of the deserialized message gives, for any Odometry (strings of any
length and alignment, any float, covariances, orientations), and only ``MsgsError`` for
bytes that are not one."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message

from pcpg_msgs_py.convert import YAW_UNKNOWN_INDEX, from_odometry, odometry_from_cdr
from pcpg_msgs_py.errors import MsgsError

anyfloat = st.floats(allow_nan=True, allow_infinity=True, width=64)
text = st.text(max_size=12)


def same(a: object, b: object) -> bool:  # NaN == NaN here
    return repr(a) == repr(b)


@settings(max_examples=300, deadline=None)
@given(sec=st.integers(-2**31, 2**31 - 1), nanosec=st.integers(0, 2**32 - 1),
       frame=text, child=text, values=st.lists(anyfloat, min_size=13, max_size=13),
       yaw_cov=anyfloat)
def test_matches_the_deserialized_message(sec, nanosec, frame, child, values, yaw_cov):
    msg = Odometry()
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
    msg.header.frame_id, msg.child_frame_id = frame, child
    p, q, v = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear
    p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z = values[:10]
    w = msg.twist.twist.angular
    w.x, w.y, w.z = values[10:]
    cov = [0.0] * 36
    cov[YAW_UNKNOWN_INDEX] = yaw_cov
    msg.pose.covariance = cov
    data = serialize_message(msg)
    assert same(odometry_from_cdr(data), from_odometry(deserialize_message(data, Odometry)))


@settings(max_examples=300, deadline=None)
@given(cut=st.integers(0, 800), junk=st.binary(max_size=64))
def test_truncated_or_garbage_bytes_raise_msgs_error_only(cut, junk):
    msg = Odometry()
    msg.child_frame_id = "a01"
    data = bytes(serialize_message(msg))
    for blob in (data[:cut], b"\x00\x01\x00\x00" + junk):
        try:
            obs = odometry_from_cdr(blob)
        except MsgsError:
            continue
        assert isinstance(obs.agent_id, str)  # a prefix that happens to parse
    with pytest.raises(MsgsError):
        odometry_from_cdr(data[:len(data) - 1])  # the covariance cut short


def test_big_endian_cdr_goes_through_rclpy():
    with pytest.raises(MsgsError):
        odometry_from_cdr(b"\x00\x00\x00\x00" + b"\x00" * 8)  # big-endian header, garbage


# -- the writers and the other readers (pcpg_msgs_py.cdr): the nodes' per-tick messages ----
ids = st.text(st.characters(blacklist_characters="\x00", blacklist_categories=("Cs",)),
              min_size=1, max_size=9)
stamps = st.integers(0, 2**31 - 1).map(lambda s: s / 2) | st.floats(0, 1e6)


def _equal(ours: bytes, msg: object) -> None:
    """Our bytes deserialize to ``msg`` (the message convert.py builds), compared as
    messages and through their serialization by rmw (NaN-safe: through the bytes'
    deserialized values, read back with repr)."""
    back = deserialize_message(ours, type(msg))
    assert repr(back) == repr(msg)


@settings(max_examples=200, deadline=None)
@given(agent=ids, frame=st.sampled_from(["map", "", "odom", "wörld"]), stamp=stamps,
       values=st.lists(anyfloat, min_size=4, max_size=4),
       yaw=st.none() | st.floats(-10, 10))
def test_odometry_writer_is_the_converted_message(agent, frame, stamp, values, yaw):
    from pcpg_msgs_py.cdr import odometry_cdr
    from pcpg_msgs_py.convert import to_odometry
    from pcpg_msgs_py.types import Observation

    obs = Observation(agent, stamp, values[:2], values[2:], yaw=yaw, frame_id=frame)
    ours = odometry_cdr(obs)
    _equal(ours, to_odometry(obs))
    assert same(odometry_from_cdr(ours), odometry_from_cdr(serialize_message(to_odometry(obs))))


@settings(max_examples=200, deadline=None)
@given(stamp=stamps, ax=anyfloat, ay=anyfloat, frame=st.sampled_from(["map", "x" * 5]))
def test_accel_writer_and_reader_are_the_converted_message(stamp, ax, ay, frame):
    from pcpg_msgs_py.cdr import accel_cdr, accel_from_cdr
    from pcpg_msgs_py.convert import from_accel, to_accel
    from pcpg_msgs_py.types import EgoCommand

    cmd = EgoCommand(stamp, (ax, ay))
    ours = accel_cdr(cmd, frame_id=frame)
    _equal(ours, to_accel(cmd, frame_id=frame))
    rmw = serialize_message(to_accel(cmd, frame_id=frame))
    assert same(accel_from_cdr(rmw), from_accel(deserialize_message(rmw, type(
        to_accel(cmd)))))
    assert same(accel_from_cdr(ours), accel_from_cdr(rmw))


def test_clock_writer_is_the_converted_message():
    from pcpg_msgs_py.cdr import clock_cdr
    from pcpg_msgs_py.convert import to_clock

    for t in (0.0, 0.5, 1.1, 2**31 - 1.0, 123.000000001):
        _equal(clock_cdr(t), to_clock(t))
    with pytest.raises(MsgsError):
        clock_cdr(-1.0)


@settings(max_examples=150, deadline=None)
@given(steps=st.integers(1, 6), names=st.lists(ids, min_size=1, max_size=5, unique=True),
       dt=st.sampled_from([0.5, 0.1, 0.05, 1.7]), stamp=stamps, seed=st.integers(0, 99),
       nan=st.booleans())
def test_trajectory_writer_and_reader_are_the_converted_message(steps, names, dt, stamp,
                                                                 seed, nan):
    import numpy as np

    from pcpg_msgs_py.cdr import cdr_stamp, trajectory_cdr, trajectory_from_cdr
    from pcpg_msgs_py.convert import from_trajectory, to_trajectory
    from pcpg_msgs_py.types import PredictionData

    rng = np.random.default_rng(seed)
    arrays = [rng.normal(size=(steps, len(names), 2)) * 30 for _ in range(3)]
    if nan:
        arrays[1][0, 0, 1] = np.nan
        arrays[2][-1, -1, 0] = np.inf
    pred = PredictionData(stamp, tuple(names), dt, *arrays)
    ours = trajectory_cdr(pred)
    _equal(ours, to_trajectory(pred))
    rmw = serialize_message(to_trajectory(pred))
    expected = from_trajectory(deserialize_message(rmw, type(to_trajectory(pred))))
    for data in (ours, rmw):
        got = trajectory_from_cdr(data)
        assert got is not None and got.same_as(expected)
        assert cdr_stamp(data) == expected.stamp


def test_trajectory_reader_refuses_what_from_trajectory_refuses():
    import numpy as np
    from trajectory_msgs.msg import MultiDOFJointTrajectory

    from pcpg_msgs_py.cdr import trajectory_from_cdr
    from pcpg_msgs_py.convert import to_trajectory
    from pcpg_msgs_py.types import PredictionData

    pred = PredictionData(1.0, ("ego", "a"), 0.5, *(np.ones((3, 2, 2)),) * 3)
    msg = to_trajectory(pred)
    msg.points[2].time_from_start.sec = 9
    with pytest.raises(MsgsError, match="Point 2 is at 9500000000 ns from start"):
        trajectory_from_cdr(serialize_message(msg))
    msg = to_trajectory(pred)
    msg.points[1].transforms = msg.points[1].transforms[:1]
    with pytest.raises(MsgsError, match="Point 1 has 1 transforms for 2 joint names"):
        trajectory_from_cdr(serialize_message(msg))
    msg = to_trajectory(pred)
    for point in msg.points:
        point.velocities = []
    got = trajectory_from_cdr(serialize_message(msg))
    assert got is not None and np.isnan(got.velocities).all()
    empty = MultiDOFJointTrajectory(joint_names=["ego", "a"])  # the predictor's "none"
    assert trajectory_from_cdr(serialize_message(empty)) is None
    data = serialize_message(to_trajectory(pred))
    for cut in range(0, len(data), 7):
        with pytest.raises(MsgsError):
            trajectory_from_cdr(data[:cut])


@settings(max_examples=150, deadline=None)
@given(stamp=stamps, statuses=st.lists(st.tuples(
    ids, st.sampled_from(["OK", "WARN", "ERROR", "STALE"]), st.text(max_size=30).filter(
        lambda t: "\x00" not in t),
    st.dictionaries(ids, st.one_of(st.booleans(), st.integers(), anyfloat, ids),
                    max_size=6)), max_size=3, unique_by=lambda s: s[0]),
       hw=st.sampled_from(["pcpg", "/ns/pcpg_corrector", ""]))
def test_diagnostics_writer_and_reader_are_the_converted_message(stamp, statuses, hw):
    from diagnostic_msgs.msg import DiagnosticArray

    from pcpg_msgs_py.cdr import diagnostics_cdr, diagnostics_from_cdr
    from pcpg_msgs_py.diagnostics import make_diagnostics, read_diagnostics
    from pcpg_msgs_py.stamps import from_time

    ours = diagnostics_cdr(stamp, statuses, hardware_id=hw)
    msg = make_diagnostics(stamp, statuses, hardware_id=hw)
    _equal(ours, msg)
    rmw = serialize_message(msg)
    expected = (from_time(msg.header.stamp),
                read_diagnostics(deserialize_message(rmw, DiagnosticArray)))
    assert diagnostics_from_cdr(ours) == diagnostics_from_cdr(rmw) == expected


def test_diagnostics_writer_checks_the_level():
    from pcpg_msgs_py.cdr import diagnostics_cdr

    with pytest.raises(MsgsError, match="Diagnostic level 'FINE' of 'x' is not one of"):
        diagnostics_cdr(0.0, [("x", "FINE", "", {})])
