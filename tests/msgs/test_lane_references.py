"""``pcpg/lane_references``: the converters' round trip, the message layout, the shape
errors of the decoder and the reason codes of check_lane_references."""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st
from rclpy.qos import DurabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from trajectory_msgs.msg import MultiDOFJointTrajectory

from pcpg_msgs_py import topics
from pcpg_msgs_py.convert import (
    LaneReference,
    LaneReferences,
    from_lane_references,
    to_lane_references,
)
from pcpg_msgs_py.errors import MsgsError
from pcpg_msgs_py.validate import LANE_REFERENCE_REASONS, check_lane_references

finite = st.floats(min_value=-1e4, max_value=1e4, allow_nan=False)


def wire(msg: MultiDOFJointTrajectory) -> MultiDOFJointTrajectory:
    """Send ``msg`` through CDR, as it would travel."""
    return deserialize_message(serialize_message(msg), MultiDOFJointTrajectory)


def sample() -> LaneReferences:
    return LaneReferences(2.5, (LaneReference.along("ego", (10.0, -3.7), (1.0, 0.0), 7.5),
                                LaneReference.along("v12", (4.0, 0.0), (0.0, 2.0))))


@given(x=finite, y=finite, yaw=st.floats(min_value=-3.1, max_value=3.1),
       speed=st.one_of(st.just(math.nan), st.floats(min_value=0.0, max_value=60.0)),
       tick=st.integers(min_value=0, max_value=10**6))
def test_round_trip(x, y, yaw, speed, tick) -> None:
    refs = LaneReferences(tick * 0.1, (
        LaneReference.along("ego", (x, y), (math.cos(yaw), math.sin(yaw)), speed),
        LaneReference.along("car_7", (y, x), (1.0, 0.0))))
    back = from_lane_references(wire(to_lane_references(refs)))
    assert back.stamp == round(tick * 0.1, 9) and back.frame_id == "map"
    assert back.ids == ("ego", "car_7")
    ego = back.get("ego")
    assert ego is not None and ego.point == (x, y)
    assert ego.orientation == refs.references[0].orientation
    assert ego.yaw == pytest.approx(yaw, abs=1e-12)
    assert ego.speed == speed or (math.isnan(ego.speed) and math.isnan(speed))
    assert math.isnan(back.references[1].speed)
    assert check_lane_references(back) is None


def test_layout_follows_the_contract() -> None:
    msg = to_lane_references(sample())
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (2, 500_000_000)
    assert msg.header.frame_id == "map" and list(msg.joint_names) == ["ego", "v12"]
    assert len(msg.points) == 1
    point = msg.points[0]
    ego, other = point.transforms
    assert (ego.translation.x, ego.translation.y, ego.translation.z) == (10.0, -3.7, 0.0)
    assert (ego.rotation.x, ego.rotation.y, ego.rotation.z, ego.rotation.w) == (
        0.0, 0.0, 0.0, 1.0)  # yaw 0: the identity, exactly
    assert (other.rotation.z, other.rotation.w) == pytest.approx(
        (math.sqrt(0.5), math.sqrt(0.5)), abs=1e-15)  # yaw pi/2
    assert point.velocities[0].linear.x == 7.5 and math.isnan(point.velocities[1].linear.x)
    assert sample().get("v12").yaw == pytest.approx(math.pi / 2, abs=1e-15)
    assert sample().get("nobody") is None


def test_velocities_may_be_absent() -> None:
    msg = to_lane_references(sample())
    msg.points[0].velocities = []
    back = from_lane_references(msg)
    assert all(math.isnan(r.speed) for r in back.references)  # keep the current speeds


def test_empty_message_is_no_reference() -> None:
    back = from_lane_references(wire(to_lane_references(LaneReferences(1.0, ()))))
    assert back.references == () and check_lane_references(back) is None


@pytest.mark.parametrize(("change", "match"), [
    (lambda m: setattr(m, "points", []), r"have 0 points; pcpg/lane_references carries "
                                         r"one \(a line per agent\) or more"),
    (lambda m: m.points[0].transforms.pop(), r"1 transforms for 2 joint names \['ego', 'v12'\]"),
    (lambda m: m.joint_names.append("v13"), "2 transforms for 3 joint names"),
    (lambda m: m.points[0].velocities.pop(), r"1 velocities for 2 joint names .*or none"),
])
def test_a_badly_shaped_message_is_refused_with_a_clear_error(change, match) -> None:
    msg = to_lane_references(sample())
    change(msg)
    with pytest.raises(MsgsError, match=match):
        from_lane_references(msg)


def _one(ref: LaneReference, **fields: object) -> LaneReferences:
    return LaneReferences(1.0, (dataclasses.replace(ref, **fields),))


EGO = LaneReference.along("ego", (1.0, 2.0), (1.0, 0.0), 5.0)
HALF = math.sqrt(0.5)
CASES = [
    (dataclasses.replace(sample(), stamp=-0.1), ("absurd_stamp", "")),
    (dataclasses.replace(sample(), stamp=math.nan), ("absurd_stamp", "")),
    (dataclasses.replace(sample(), frame_id="base_link"), ("unknown_frame", "")),
    (_one(EGO, agent_id=" "), ("empty_id", " ")),
    (_one(EGO, agent_id="v" * 65), ("bad_id", "v" * 64)),  # named cut to the limit
    (_one(EGO, agent_id="car 7"), ("bad_id", "car 7")),
    (LaneReferences(1.0, (EGO, EGO)), ("duplicate_id", "ego")),
    (_one(EGO, point=(math.nan, 0.0)), ("non_finite", "ego")),
    (_one(EGO, orientation=(0.0, 0.0, math.inf, 1.0)), ("non_finite", "ego")),
    (_one(EGO, speed=math.inf), ("non_finite", "ego")),
    (_one(EGO, orientation=(0.0, 0.0, 0.0, 0.0)), ("bad_rotation", "ego")),  # all zero
    (_one(EGO, orientation=(0.0, 0.0, 1.0, 1.0)), ("bad_rotation", "ego")),  # not normalised
    (_one(EGO, orientation=(HALF, 0.0, 0.0, HALF)), ("bad_rotation", "ego")),  # roll 90 deg
    (_one(EGO, point=(0.0, 2e5)), ("absurd_position", "ego")),
    (_one(EGO, speed=-1.0), ("absurd_speed", "ego")),
    (_one(EGO, speed=150.0), ("absurd_speed", "ego")),
    (_one(EGO, polyline=((0.0, 0.0), (math.nan, 1.0))), ("non_finite", "ego")),
    (_one(EGO, polyline=((0.0, 0.0), (0.0, 1.0)), left=(math.inf, 2.0)), ("non_finite", "ego")),
    (_one(EGO, polyline=((0.0, 0.0), (0.0, 2e5))), ("absurd_position", "ego")),
    (_one(EGO, polyline=((0.0, 0.0), (0.0, 1e-4), (0.0, 5.0))), ("bad_polyline", "ego")),
    (_one(EGO, polyline=((0.0, 0.0), (0.0, 5.0)), left=(2.0,)), ("bad_polyline", "ego")),
    (_one(EGO, polyline=((0.0, 0.0), (0.0, 5.0)), right=(2.0, -1.0)), ("bad_corridor", "ego")),
]


@pytest.mark.parametrize(("refs", "expected"), CASES)
def test_each_reason(refs: LaneReferences, expected: tuple[str, str]) -> None:
    assert check_lane_references(refs) == expected
    assert expected[0] in LANE_REFERENCE_REASONS


def test_every_reason_is_tested_and_good_values_pass() -> None:
    assert {reason for _, (reason, _) in CASES} == set(LANE_REFERENCE_REASONS)
    assert check_lane_references(sample()) is None
    assert check_lane_references(_one(EGO, speed=math.nan)) is None  # NaN: keep the speed
    # a unit quaternion about z with round-off (a yaw of 0.3 rad from another library)
    q = (1e-12, 0.0, math.sin(0.15) * (1 + 1e-9), math.cos(0.15))
    assert check_lane_references(_one(EGO, orientation=q)) is None


def test_qos_latches_ten_ticks_of_references() -> None:
    assert topics.LANE_REFERENCES == "pcpg/lane_references"
    assert topics.message_type(topics.LANE_REFERENCES) == (
        "trajectory_msgs/msg/MultiDOFJointTrajectory")
    profile = topics.qos_profile(topics.LANE_REFERENCES)
    assert profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert profile.depth == topics.qos_profile(topics.EGO_ODOM).depth == 10


ARC = tuple((60.0 * math.cos(t), 60.0 * math.sin(t)) for t in (0.0, 0.1, 0.2, 0.3))


def test_polylines_round_trip_with_offset_and_corridor_beside_a_line() -> None:
    """Several points: each agent's polyline, its offset and per-vertex edges; a shorter
    polyline and a line in the same message come back as they were sent."""
    refs = LaneReferences(3.0, (
        LaneReference("ego", ARC[0], (0.0, 0.0, 0.0, 1.0), 8.0, polyline=ARC, offset=0.5,
                      left=(1.75, 1.75, 2.0, 2.5), right=(1.75,) * 4),
        LaneReference("car", (0.0, 1.0), (0.0, 0.0, 0.0, 1.0), polyline=((0.0, 1.0),
                                                                          (5.0, 1.0))),
        LaneReference.along("v9", (3.0, 4.0), (0.0, 1.0), 6.0)))
    msg = wire(to_lane_references(refs))
    assert len(msg.points) == 4 and list(msg.joint_names) == ["ego", "car", "v9"]
    assert msg.points[2].velocities[0].angular.x == 2.0
    back = from_lane_references(msg)
    assert check_lane_references(back) is None
    ego, car, v9 = back.references
    assert ego.polyline == ARC and ego.offset == 0.5 and ego.speed == 8.0
    assert ego.left == (1.75, 1.75, 2.0, 2.5) and ego.right == (1.75,) * 4
    assert car.polyline == ((0.0, 1.0), (5.0, 1.0)) and car.left == car.right == ()
    assert v9.polyline == () and v9.point == (3.0, 4.0) and v9.speed == 6.0
    assert v9.yaw == pytest.approx(math.pi / 2, abs=1e-12)


def test_a_one_point_message_is_the_same_message_as_before() -> None:
    """A line-only message still has exactly one point, and each Twist only the speed."""
    msg = to_lane_references(sample())
    assert len(msg.points) == 1
    v = msg.points[0].velocities[0]
    assert (v.linear.y, v.angular.x, v.angular.y) == (0.0, 0.0, 0.0)
