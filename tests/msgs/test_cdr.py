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
