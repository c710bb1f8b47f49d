"""Property tests (hypothesis) with random and malformed messages: the snapshot
assembler, the message conversions and the nodes' callbacks never raise anything but the
message layer's MsgsError, and what comes out is valid.

CI runs FUZZ_EXAMPLES = 200 examples per test; ``HYPOTHESIS_PROFILE=soak`` runs 10 000:

    HYPOTHESIS_PROFILE=soak .venv/bin/python -m pytest -q tests/reliability/test_fuzz.py
"""

from __future__ import annotations

import math

import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Transform, Twist
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from pcpg_msgs_py import (
    MsgsError,
    Observation,
    SnapshotAssembler,
    from_odometry,
    from_trajectory,
    to_odometry,
)
from pcpg_msgs_py.cdr import accel_from_cdr
from pcpg_msgs_py.validate import MAX_STAMP
from pcpg_planner.nodes.corrector_node import CorrectorNode

from .conftest import FUZZ_EXAMPLES

pytestmark = pytest.mark.ros

FUZZ = settings(max_examples=FUZZ_EXAMPLES, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True, width=64)
NICE = st.floats(-80.0, 80.0)
IDS = st.sampled_from(["ego", "v2", "v3", "", " ", "ego ", "v\x00", "é"])
STAMPS = st.one_of(st.integers(0, 6).map(lambda k: 0.5 * k), ANY_FLOAT)


def observation(agent_id, stamp, x, y, vx, vy):
    return Observation(agent_id=agent_id, stamp=stamp, position=(x, y), velocity=(vx, vy))


OPS = st.lists(st.tuples(st.sampled_from(["ego", "agent", "agent", "flush"]), IDS, STAMPS,
                         st.one_of(NICE, ANY_FLOAT), NICE, NICE, st.one_of(NICE, ANY_FLOAT)),
               max_size=40)


@FUZZ
@given(OPS)
def test_the_assembler_takes_any_sequence_and_emits_valid_snapshots(ops):
    asm = SnapshotAssembler()
    out = []
    for kind, agent_id, stamp, x, y, vx, vy in ops:
        obs = observation(agent_id, stamp, x, y, vx, vy)
        if kind == "ego":
            reason = asm.add_ego(obs)
        elif kind == "agent":
            reason = asm.add_agent(obs)
        else:
            reason = None
            if math.isfinite(stamp) and 0 <= stamp <= MAX_STAMP:
                asm.flush(stamp)
        assert reason is None or isinstance(reason, str)
        out += asm.pop_ready()
    stamps = [s.stamp for s in out]
    assert stamps == sorted(set(stamps))  # strictly increasing
    for snap in out:
        assert snap.ego is not None
        ids = [a.agent_id for a in snap.agents]
        assert len(ids) == len(set(ids)) and snap.ego.agent_id not in ids
        for o in (snap.ego, *snap.agents):
            assert o.agent_id.strip() and o.stamp == snap.stamp
            assert all(math.isfinite(v) and abs(v) <= 1e5 for v in (*o.position, *o.velocity))
            assert math.hypot(*o.velocity) <= 100.0


def odometry_msg(frame, child, sec, nanosec, values):
    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = frame, child
    msg.header.stamp = Time(sec=sec, nanosec=nanosec)
    p, q, t = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear
    p.x, p.y, q.z, q.w, t.x, t.y, msg.pose.covariance[35] = values
    return msg


ODOM = st.builds(odometry_msg, st.sampled_from(["map", "odom", "", "base_link"]),
                 st.text(max_size=8), st.integers(-2**31, 2**31 - 1),
                 st.integers(0, 999_999_999), st.tuples(*[ANY_FLOAT] * 7))


@FUZZ
@given(ODOM, st.booleans())
def test_odometry_conversion_gives_an_observation_or_a_msgs_error(msg, body):
    try:
        obs = from_odometry(msg, twist_in_body_frame=body)
    except MsgsError:
        return
    assert obs.agent_id == msg.child_frame_id
    if all(map(math.isfinite, (*obs.position, *obs.velocity))) and obs.agent_id \
            and 0 <= obs.stamp <= MAX_STAMP:
        back = from_odometry(to_odometry(obs))
        assert back.position == obs.position and back.velocity == obs.velocity


def trajectory_msg(names, points, sec):
    msg = MultiDOFJointTrajectory(joint_names=names)
    msg.header.stamp = Time(sec=sec)
    for n_tf, n_v, value, k in points:
        pt = MultiDOFJointTrajectoryPoint()
        pt.transforms = [Transform() for _ in range(n_tf)]
        pt.velocities = [Twist() for _ in range(n_v)]
        pt.accelerations = [Twist() for _ in range(n_v)]
        for tf in pt.transforms:
            tf.translation.x = value
        for tw in pt.velocities:
            tw.linear.y = value
        pt.time_from_start.sec = k
        msg.points.append(pt)
    return msg


TRAJ = st.builds(trajectory_msg, st.lists(IDS, max_size=4),
                 st.lists(st.tuples(st.integers(0, 4), st.integers(0, 4), ANY_FLOAT,
                                    st.integers(-3, 6)), max_size=5),
                 st.integers(0, 5))


@FUZZ
@given(TRAJ)
def test_trajectory_conversion_gives_prediction_data_or_a_msgs_error(msg):
    try:
        data = from_trajectory(msg)
    except MsgsError:
        return
    assert tuple(data.ids) == tuple(msg.joint_names)
    assert len(data.positions) == len(msg.points)


@pytest.fixture(scope="module")
def corrector():
    """One corrector node for all examples; at the end, some examples must have reached
    the planner (answered ticks), or the test proved nothing."""
    ctx = Context()
    ctx.init(args=[])
    node = CorrectorNode(context=ctx, cli_args=["--ros-args", "-r", "__ns:=/rel_fuzz"],
                         parameter_overrides=[Parameter("max_age", value=0.0),
                                              Parameter("publish_markers", value=False),
                                              Parameter("trigger", value="lockstep")])
    yield node
    assert getattr(node, "answered", 0) >= 10
    node.destroy_node()
    ctx.try_shutdown()


NODE_ODOM = st.builds(odometry_msg, st.just("map"), IDS, st.integers(0, 5), st.just(0),
                      st.tuples(*[st.one_of(NICE, ANY_FLOAT)] * 7))


@FUZZ
@given(st.lists(st.one_of(st.tuples(st.just("ego"), NODE_ODOM),
                          st.tuples(st.just("agent"), NODE_ODOM),
                          st.tuples(st.just("agent"), ODOM),
                          st.tuples(st.just("prediction"), TRAJ)), max_size=12),
       st.lists(st.booleans(), min_size=12, max_size=12), st.binary(max_size=40))
def test_the_corrector_callbacks_survive_any_messages(corrector, calls, raw, junk):
    """Fed straight into the node's subscription callbacks (no DDS): nothing raises, and
    every tick answered gets a finite command within the action box. Odometry goes in as
    the raw subscriptions get it (CDR bytes) or as a message object, by ``raw``; ``junk``
    bytes (maybe a truncated CDR header) go in as one more agent message."""
    sent = []
    corrector.prediction_timeout = 0.0  # the watchdog answers a lone snapshot at once
    corrector.input._grace = 0.0  # and the grace flush is immediate
    corrector.pub_cmd = type("P", (), {"publish": lambda self, m: sent.append(m)})()
    base = corrector.base = getattr(corrector, "base", 0) + 10  # newer than the last example
    corrector.input._agent(b"\x00\x01\x00\x00" + junk if raw[-1] else junk)
    for (kind, msg), as_bytes in zip(calls, raw):
        if 0 <= msg.header.stamp.sec < 10:
            msg.header.stamp.sec += base
        if kind == "ego":
            msg.child_frame_id = "ego"
        wire = serialize_message(msg) if kind in ("ego", "agent") and as_bytes else msg
        if kind == "ego":
            corrector.input._ego(wire)
        elif kind == "agent":
            corrector.input._agent(wire)
        else:  # a raw subscription's bytes, or a message object
            corrector.on_prediction(serialize_message(msg) if as_bytes else msg)
        corrector.input._check()
        corrector.on_watchdog()
    corrector.answered = getattr(corrector, "answered", 0) + len(sent)
    for cmd in sent:  # the node publishes the command serialized
        assert all(math.isfinite(v) and abs(v) <= 3.0 + 1e-9
                   for v in accel_from_cdr(cmd).acceleration)
