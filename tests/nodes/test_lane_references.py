"""``pcpg/lane_references`` into running predictor + corrector nodes over real DDS topics:
a published reference sets both planners' lane for the agents it names and the ego's
desired speed from its stamp on, changes the command as the core predicts, survives a
bad message, and reaches a node that starts after it was published (transient local)."""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Iterator

import numpy as np
import pytest
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from trajectory_msgs.msg import MultiDOFJointTrajectory

from pcpg_msgs_py import (
    LANE_REFERENCES,
    LaneReference,
    LaneReferences,
    from_odometry,
    qos_profile,
    seconds_to_ns,
    to_lane_references,
)
from pcpg_planner.core.beliefs import Beliefs
from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.planner import PCPGPlanner
from pcpg_planner.nodes.adapters import to_core
from pcpg_planner.nodes.predictor_node import PredictorNode

from ..reliability.conftest import Graph, odom

pytestmark = pytest.mark.ros

BUDGET = {"planner.time_budget": 10.0}  # no solve is cut short on a loaded machine
DEFAULT_SPEED = PlannerConfig().ego_desired_speed  # 5 m/s


@pytest.fixture
def graph() -> Iterator[Graph]:
    g = Graph(predictor=BUDGET, corrector=BUDGET)
    g.pub_refs = g.driver.create_publisher(MultiDOFJointTrajectory, LANE_REFERENCES,
                                           qos_profile(LANE_REFERENCES))
    yield g
    g.close()


def planners(g: Graph) -> tuple[Beliefs, Beliefs]:
    """What each node's stage believes (lanes, own cost)."""
    return g.predictor.stage.beliefs, g.corrector.stage.beliefs


def publish(g: Graph, refs: LaneReferences, *, dropped: str | None = None) -> None:
    """Publish ``refs`` and spin until both nodes took it in (kept, or counted as
    ``dropped``)."""
    ns = seconds_to_ns(refs.stamp)
    nodes = (g.predictor, g.corrector)
    before = [n.references.drops.get(dropped, 0) for n in nodes] if dropped else []
    g.pub_refs.publish(to_lane_references(refs))
    if dropped is None:
        g.spin_until(lambda: all(ns in n.references.pending for n in nodes), 10.0,
                     "the lane references taken in")
    else:
        g.spin_until(lambda: all(n.references.drops.get(dropped, 0) > b
                                 for n, b in zip(nodes, before, strict=True)), 10.0,
                     f"the lane references dropped as {dropped}")


def lane(beliefs: Beliefs, agent_id: str) -> tuple[list[float], list[float]]:
    point, heading = beliefs.lanes[agent_id]
    return point.tolist(), heading.tolist()


def test_a_reference_sets_both_planners_lanes_and_desired_speed(graph) -> None:
    g = graph
    g.tick(0)
    _, (_, _, values) = g.tick(1)
    for p in planners(g):  # no topic yet: lanes latched from the first odometry
        assert lane(p, "ego") == ([0.0, 0.0], [0.0, 1.0])
        assert p.self_cost.desired_speed == DEFAULT_SPEED
    assert "desired_speed" not in values and "lane_reference_stamp" not in values

    refs = LaneReferences(g.stamp(2), (
        LaneReference.along("ego", (1.5, 0.0), (0.0, 1.0), 8.0),
        LaneReference.along("v2", (0.5, 100.0), (0.0, -1.0), 2.0)))  # v2's desired speed
    publish(g, refs)
    cmd, (level, _, values) = g.tick(2)
    for p in planners(g):
        assert lane(p, "ego") == ([1.5, 0.0], [0.0, 1.0])
        assert lane(p, "v2") == ([0.5, 100.0], [0.0, -1.0])
        assert p.self_cost.desired_speed == 8.0
        assert p.self_cost.theta == PlannerConfig().theta_ego  # other weights unchanged
        assert p.settings["v2"].desired_speed == 2.0  # in place of the assumed 5 m/s
        assert "ego" not in p.settings  # the ego's speed is its own cost's
    assert level == "OK"
    assert values["desired_speed"] == "8.0" and values["lane_reference_agents"] == "2"
    assert values["lane_reference_stamp"] == repr(g.stamp(2))
    assert g.predictor_status(g.stamp(2))[2]["desired_speed"] == "8.0"

    # the command is the core's for the same ticks with the reference set by hand, and
    # not the one without it
    with_ref, without = core_command(g, 2, refs), core_command(g, 2, None)
    assert np.max(np.abs(np.subtract(cmd, with_ref))) < 1e-9
    assert np.max(np.abs(np.subtract(with_ref, without))) > 1e-2


def core_command(g: Graph, last: int, refs: LaneReferences | None) -> tuple[float, float]:
    """The ego command of tick ``last`` from two core planners (the nodes' predictor and
    corrector) given the graph's default ticks, with ``refs`` set at ``last``."""
    config = dataclasses.replace(PlannerConfig(), time_budget=BUDGET["planner.time_budget"])
    predictor, corrector = PCPGPlanner(config), PCPGPlanner(config)
    command = (math.nan, math.nan)
    for k in range(last + 1):
        t = g.stamp(k)
        ego = to_core(from_odometry(odom("ego", t, (0.0, 2.5 * k), (0.0, 5.0))))
        others = [to_core(from_odometry(odom("v2", t, (0.5, 60.0 - 5.0 * k), (0.0, -5.0))))]
        if k == last and refs is not None:
            for p in (predictor, corrector):
                for r in refs.references:
                    p.set_lane(r.agent_id, r.point, (math.cos(r.yaw), math.sin(r.yaw)))
                    if r.agent_id != "ego" and not math.isnan(r.speed):
                        p.set_agent(r.agent_id, desired_speed=r.speed)
                p.self_cost = dataclasses.replace(p.self_cost,
                                                  desired_speed=refs.get("ego").speed)
        result = predictor.predict(t, ego, others)
        command = tuple(corrector.correct(t, ego, others, result).command)
    return command


def test_a_reference_applies_from_its_stamp_and_nan_keeps_the_speed(graph) -> None:
    g = graph
    g.tick(0)
    publish(g, LaneReferences(g.stamp(2), (
        LaneReference.along("ego", (-1.0, 0.0), (0.0, 1.0), 3.0),)))
    g.tick(1)  # stamped later than this tick: not yet
    for p in planners(g):
        assert lane(p, "ego") == ([0.0, 0.0], [0.0, 1.0])
        assert p.self_cost.desired_speed == DEFAULT_SPEED
    g.tick(2)
    for p in planners(g):
        assert lane(p, "ego") == ([-1.0, 0.0], [0.0, 1.0])
        assert p.self_cost.desired_speed == 3.0
    # two waiting: at tick 4 the newest stamped <= 4 applies (3.5), not the one at 5
    publish(g, LaneReferences(g.stamp(3.5), (LaneReference.along("ego", (2.0, 0.0),
                                                                 (0.0, 1.0)),)))  # NaN speed
    publish(g, LaneReferences(g.stamp(5), (LaneReference.along("ego", (9.0, 0.0),
                                                               (0.0, 1.0), 9.0),)))
    g.tick(3)
    assert lane(g.predictor.stage.beliefs, "ego")[0] == [-1.0, 0.0]
    _, (_, _, values) = g.tick(4)
    for p in planners(g):
        assert lane(p, "ego")[0] == [2.0, 0.0]
        assert p.self_cost.desired_speed == 3.0  # NaN: the speed in force is kept
        assert p.lanes["v2"][0].tolist() == [0.5, 60.0]  # not named: its latched lane
    assert values["lane_reference_stamp"] == repr(g.stamp(3.5))
    assert list(g.corrector.references.pending) == [seconds_to_ns(g.stamp(5))]


def test_a_bad_reference_is_dropped_named_and_the_one_in_force_stays(graph) -> None:
    g = graph
    g.tick(0)
    good = LaneReferences(g.stamp(1), (LaneReference.along("ego", (1.0, 0.0), (0.0, 1.0),
                                                           6.0),))
    publish(g, good)
    g.tick(1)
    bad = dataclasses.replace(good, stamp=g.stamp(2), references=(
        LaneReference("ego", (math.nan, 0.0), (0.0, 0.0, 0.0, 1.0), 9.0),))
    publish(g, bad, dropped="lane_reference.non_finite")
    cmd, (level, text, values) = g.tick(2)
    assert all(math.isfinite(c) and abs(c) <= PlannerConfig().accel_max + 1e-9 for c in cmd)
    assert level == "WARN" and "dropped input: lane_reference.non_finite x1" in text
    assert values["dropped.lane_reference.non_finite"] == "1"
    for p in planners(g):
        assert lane(p, "ego")[0] == [1.0, 0.0] and p.self_cost.desired_speed == 6.0
    tilted = to_lane_references(dataclasses.replace(good, stamp=g.stamp(3)))
    tilted.points[0].transforms[0].rotation.x = 0.5  # not a rotation about z
    short = to_lane_references(dataclasses.replace(good, stamp=g.stamp(3)))
    short.joint_names.append("v2")  # 1 transform for 2 names
    for msg, reason in ((tilted, "bad_rotation"), (short, "unreadable")):
        key = f"lane_reference.{reason}"
        before = g.corrector.references.drops.get(key, 0)
        g.pub_refs.publish(msg)
        g.spin_until(lambda k=key, b=before: g.corrector.references.drops.get(k, 0) > b
                     and g.predictor.references.drops.get(k, 0) > b, 10.0, key)
    _, (level, text, values) = g.tick(3)
    assert level == "WARN" and "lane_reference.bad_rotation x1" in text
    assert "lane_reference.unreadable x1" in text
    assert values["lane_reference_stamp"] == repr(g.stamp(1))  # still the good one
    _, (level, _, _) = g.tick(4)
    assert level == "OK"


def test_a_node_started_later_gets_the_reference_in_force() -> None:
    """Transient local: the reference published before the predictor existed reaches it
    (the publisher offers transient local too, as the contract's profile says)."""
    context = Context()
    context.init(args=[])
    ns = f"/late_{os.getpid()}"
    made: list[Node] = []
    try:
        driver = Node("behaviour", namespace=ns, context=context)
        made.append(driver)
        pub = driver.create_publisher(MultiDOFJointTrajectory, LANE_REFERENCES,
                                      qos_profile(LANE_REFERENCES))
        refs = LaneReferences(3.0, (LaneReference.along("ego", (0.0, 1.75), (1.0, 0.0),
                                                        12.0),))
        pub.publish(to_lane_references(refs))
        node = PredictorNode(context=context, cli_args=["--ros-args", "-r", f"__ns:={ns}"],
                             parameter_overrides=[Parameter("publish_markers", value=False),
                                                  Parameter("trigger", value="lockstep")])
        made.append(node)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        end = time.monotonic() + 10.0
        while seconds_to_ns(3.0) not in node.references.pending:
            assert time.monotonic() < end, "the late joiner never got the reference"
            executor.spin_once(timeout_sec=0.05)
        got = node.references.pending[seconds_to_ns(3.0)]
        assert got.get("ego").point == (0.0, 1.75) and got.get("ego").speed == 12.0
        executor.shutdown()
    finally:
        for n in made:
            n.destroy_node()
        context.try_shutdown()


def test_an_open_loop_replay_feeds_recorded_lane_references(tmp_path) -> None:
    """A bag that recorded a reference replays with it: the golden oncoming run plus a
    reference at tick 3 (the ego's desired speed 8 m/s) matches the golden up to tick 2
    and diverges from tick 3, where the nodes report the speed in force."""
    from pcpg_msgs_py import BagMessage, message_type
    from pcpg_sim.replay import BAGS_DIR, load_bag, replay, write_bag

    golden = load_bag(BAGS_DIR / "oncoming_pcpg")
    tick = golden.ticks[3]
    refs = LaneReferences(tick * 1e-9, (LaneReference.along("ego", (0.0, 0.0), (0.0, 1.0),
                                                            8.0),))
    extra = BagMessage(LANE_REFERENCES, message_type(LANE_REFERENCES), tick,
                       to_lane_references(refs))
    bag = write_bag(tmp_path / "with_refs", [*golden.messages, extra],
                    parameters=golden.parameters, namespace=golden.namespace)
    result = replay(bag)
    assert result.exit_code == 1
    assert min(d.tick for d in result.divergences) == 3
    speeds = {m.stamp_ns: {kv.key: kv.value for s in m.msg.status for kv in s.values}
              .get("desired_speed") for m in result.outputs if m.topic == "diagnostics"}
    assert speeds[golden.ticks[2]] is None and speeds[tick] == "8.0"
    assert speeds[golden.ticks[-1]] == "8.0"  # in force from then on


def test_a_polyline_reference_reaches_both_stages_and_a_bad_one_is_dropped(graph) -> None:
    """Issue 16: several points are a polyline per agent with its corridor; both nodes'
    stages hold it as a LanePath (the ego's edges and offset as sent), and a message with
    a repeated vertex is dropped whole, the polyline in force kept."""
    from pcpg_planner.core.lanes import LanePath

    g = graph
    g.tick(0)
    verts = tuple((0.1 * k * k, 10.0 * k) for k in range(6))  # a gentle curve northwards
    good = LaneReferences(g.stamp(1), (
        LaneReference("ego", verts[0], (0.0, 0.0, 0.0, 1.0), 6.0, polyline=verts,
                      offset=0.25, left=(1.75,) * 6, right=(1.5,) * 6),))
    publish(g, good)
    cmd, (level, _, _) = g.tick(1)
    assert level == "OK" and all(math.isfinite(c) for c in cmd)
    for p in planners(g):
        ego = p.lanes["ego"]
        assert isinstance(ego, LanePath) and ego.offset == 0.25
        assert ego.points.tolist() == [list(v) for v in verts]
        assert ego.left.tolist() == [1.75] * 6 and ego.right.tolist() == [1.5] * 6
        assert p.self_cost.desired_speed == 6.0
    bad = dataclasses.replace(good, stamp=g.stamp(2), references=(dataclasses.replace(
        good.references[0], polyline=(verts[0], (0.0, 1e-4), *verts[1:]), left=(),
        right=()),))
    publish(g, bad, dropped="lane_reference.bad_polyline")
    _, (level, text, _) = g.tick(2)
    assert level == "WARN" and "lane_reference.bad_polyline x1" in text
    for p in planners(g):
        assert p.lanes["ego"].points.shape == (6, 2)  # the one in force stays
