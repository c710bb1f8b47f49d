"""Round trips between value types and the contract's standard messages."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message

from pcpg_msgs_py.convert import (
    YAW_UNKNOWN_INDEX,
    from_accel,
    from_clock,
    from_odometry,
    from_trajectory,
    to_accel,
    to_clock,
    to_odometry,
    to_trajectory,
)
from pcpg_msgs_py.errors import MsgsError
from pcpg_msgs_py.types import EgoCommand, Observation, PredictionData

finite = st.floats(min_value=-1e4, max_value=1e4, allow_nan=False)


def wire(msg: object) -> object:
    """Send ``msg`` through CDR, as it would travel."""
    return deserialize_message(serialize_message(msg), type(msg))


@given(
    x=finite,
    y=finite,
    vx=finite,
    vy=finite,
    yaw=st.one_of(st.none(), st.floats(min_value=-3.1, max_value=3.1)),
    tick=st.integers(min_value=0, max_value=10**6),
)
def test_observation_odometry_round_trip(x, y, vx, vy, yaw, tick) -> None:
    obs = Observation("car_7", tick * 0.1, (x, y), (vx, vy), yaw, frame_id="map")
    msg = wire(to_odometry(obs))
    back = from_odometry(msg)
    assert back.agent_id == "car_7" and back.frame_id == "map"
    assert back.position == obs.position and back.velocity == obs.velocity
    assert back.stamp == round(tick * 0.1, 9)
    if yaw is None:
        assert back.yaw is None
    else:
        assert back.yaw == pytest.approx(yaw, abs=1e-12)
    assert (back.length, back.width) == (4.4, 1.8)


def test_odometry_layout_follows_the_contract(make_obs) -> None:
    msg = to_odometry(make_obs("ego", 1.5))
    assert msg.header.frame_id == "map" and msg.child_frame_id == "ego"
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1, 500_000_000)
    assert (msg.pose.pose.position.x, msg.pose.pose.position.y) == (1.0, 2.0)
    assert (msg.twist.twist.linear.x, msg.twist.twist.linear.y) == (3.0, -0.5)
    assert msg.pose.pose.position.z == 0.0
    assert msg.pose.covariance[YAW_UNKNOWN_INDEX] == 0.0
    unknown = to_odometry(make_obs(yaw=None))
    assert unknown.pose.covariance[YAW_UNKNOWN_INDEX] == -1.0
    assert unknown.pose.pose.orientation.w == 1.0


def test_sizes_and_body_frame_twist(make_obs) -> None:
    msg = to_odometry(make_obs("truck", yaw=math.pi / 2, velocity=(0.0, 0.0)))
    msg.twist.twist.linear.x = 2.0  # REP-105: forward speed in the child frame
    obs = from_odometry(msg, sizes={"truck": (12.0, 2.5)}, twist_in_body_frame=True)
    assert (obs.length, obs.width) == (12.0, 2.5)
    assert obs.velocity == pytest.approx((0.0, 2.0), abs=1e-12)
    no_yaw = to_odometry(make_obs("truck", yaw=None))
    with pytest.raises(MsgsError, match="'truck' has a body-frame twist but no yaw"):
        from_odometry(no_yaw, twist_in_body_frame=True)


def test_zero_quaternion_reads_as_unknown_yaw(make_obs) -> None:
    msg = to_odometry(make_obs())
    q = msg.pose.pose.orientation
    q.x = q.y = q.z = q.w = 0.0
    assert from_odometry(msg).yaw is None


def _prediction(steps: int, n: int, stamp: float = 2.5, dt: float = 0.5) -> PredictionData:
    rng = np.random.default_rng(steps * 100 + n)
    ids = ("ego", *(f"a{i}" for i in range(1, n)))
    return PredictionData(
        stamp,
        ids,
        dt,
        rng.normal(size=(steps, n, 2)) * 50,
        rng.normal(size=(steps, n, 2)) * 10,
        rng.normal(size=(steps, n, 2)),
    )


@pytest.mark.parametrize(
    ("steps", "n", "dt"), [(4, 2, 0.5), (20, 5, 0.1), (1, 1, 0.5), (2, 65, 0.5)]
)
def test_prediction_trajectory_round_trip(steps: int, n: int, dt: float) -> None:
    pred = _prediction(steps, n, dt=dt)
    msg = wire(to_trajectory(pred))
    assert list(msg.joint_names) == list(pred.ids)
    assert [p.time_from_start.nanosec + p.time_from_start.sec * 10**9 for p in msg.points] == [
        round((k + 1) * dt * 1e9) for k in range(steps)
    ]
    back = from_trajectory(msg)
    assert back.same_as(pred), (back, pred)
    assert back.steps == steps


def test_trajectory_layout_follows_the_contract() -> None:
    pred = _prediction(4, 2)
    msg = to_trajectory(pred)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (2, 500_000_000)
    assert msg.header.frame_id == "map"
    k, i = 2, 1
    point = msg.points[k]
    assert point.transforms[i].translation.x == pred.positions[k, i, 0]
    assert point.velocities[i].linear.y == pred.velocities[k, i, 1]
    assert point.accelerations[i].linear.x == pred.accelerations[k, i, 0]
    assert point.transforms[i].rotation.w == 1.0


def test_trajectory_errors() -> None:
    msg = to_trajectory(_prediction(3, 2))
    msg.points[2].time_from_start.sec = 9
    with pytest.raises(MsgsError, match="Point 2 is at 9500000000 ns from start"):
        from_trajectory(msg)
    msg = to_trajectory(_prediction(3, 2))
    msg.points[1].transforms = msg.points[1].transforms[:1]
    with pytest.raises(MsgsError, match="Point 1 has 1 transforms for 2 joint names"):
        from_trajectory(msg)
    msg.points = []
    with pytest.raises(MsgsError, match="has no points"):
        from_trajectory(msg)


def test_missing_velocities_decode_as_nan() -> None:
    msg = to_trajectory(_prediction(2, 2))
    for point in msg.points:
        point.velocities = []
    assert np.isnan(from_trajectory(msg).velocities).all()


def test_prediction_data_checks_shapes_and_is_read_only() -> None:
    with pytest.raises(MsgsError, match=r"velocities must have shape \(T, N, 2\) = \(2, 2, 2\)"):
        PredictionData(
            0.0, ("ego", "a"), 0.5, np.zeros((2, 2, 2)), np.zeros((3, 2, 2)), np.zeros((2, 2, 2))
        )
    with pytest.raises(MsgsError, match="ids must be distinct"):
        PredictionData(0.0, ("ego", "ego"), 0.5, *(np.zeros((1, 2, 2)),) * 3)
    with pytest.raises(MsgsError, match="dt must be a positive number of seconds, got 0"):
        PredictionData(0.0, ("ego",), 0, *(np.zeros((1, 1, 2)),) * 3)
    source = np.zeros((1, 1, 2))
    pred = PredictionData(0.0, ("ego",), 0.5, source, source, source)
    source[0, 0, 0] = 5.0
    assert pred.positions[0, 0, 0] == 0.0
    with pytest.raises(ValueError, match="read-only"):
        pred.positions[0, 0, 0] = 1.0


@given(ax=finite, ay=finite, tick=st.integers(min_value=0, max_value=10**6))
def test_command_round_trip(ax: float, ay: float, tick: int) -> None:
    cmd = EgoCommand(tick / 2, (ax, ay))
    msg = wire(to_accel(cmd))
    assert msg.header.frame_id == "map"
    assert (msg.accel.linear.x, msg.accel.linear.y) == (ax, ay)
    assert from_accel(msg) == cmd


@given(st.integers(min_value=0, max_value=10**7))
def test_clock_round_trip(tick: int) -> None:
    seconds = tick / 10
    assert from_clock(wire(to_clock(seconds))) == seconds


def test_observation_structure_errors() -> None:
    with pytest.raises(MsgsError, match=r"position must be a pair of numbers .* got \(1.0,\)"):
        Observation("a", 0.0, (1.0,), (0.0, 0.0))
    with pytest.raises(MsgsError, match="agent_id must be a string, got 7"):
        Observation(7, 0.0, (0.0, 0.0), (0.0, 0.0))  # type: ignore[arg-type]
    with pytest.raises(MsgsError, match="stamp must be a number, got 'soon'"):
        Observation("a", "soon", (0.0, 0.0), (0.0, 0.0))  # type: ignore[arg-type]
    nan = Observation("a", math.nan, (math.nan, 0.0), (0.0, math.inf))  # values are not judged
    assert math.isnan(nan.stamp)
