"""``pcpg run``: the nodes composed in one process give the ROS-free study's trajectory."""

from __future__ import annotations

import json
import os
import time

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import AccelStamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from trajectory_msgs.msg import MultiDOFJointTrajectory

from pcpg_msgs_py import CMD, PREDICTION, qos_profile
from pcpg_planner.core.errors import ConfigError
from pcpg_planner.nodes.corrector_node import CorrectorNode
from pcpg_planner.nodes.predictor_node import PredictorNode
from pcpg_sim.cli import main as cli_main
from pcpg_sim.core.loader import load_scenario
from pcpg_sim.core.runner import simulate
from pcpg_sim.nodes.sim_node import SimNode
from pcpg_sim.ros_run import run_ros, unmatched

pytestmark = pytest.mark.ros

#: [s] lockstep wait for a tick's command in the tests that compare trajectories: what is
#: compared is the decisions, not the machine's speed, so a loaded machine must not turn a
#: late answer into a skipped tick (the sim node's default, 2 s, is a real-time setting)
LOCKSTEP_TIMEOUT = 60.0


@pytest.mark.parametrize(("method", "seed", "executor"), [("pcpg", 0, "single"),
                                                        ("pg", 1, "single"),
                                                        ("pcpg", 0, "events"),
                                                        ("pcpg", 0, "lean"),
                                                        ("pg", 1, "lean")])
def test_ros_run_equals_the_ros_free_simulation(method, seed, executor):
    ros = run_ros("oncoming", seed=seed, method=method, timeout=LOCKSTEP_TIMEOUT,
                  executor=executor)
    scenario = load_scenario("oncoming")
    sample = scenario.sample(np.random.default_rng([seed, 0]))
    trace, metrics = simulate(scenario, sample, method)
    assert ros.summary["sample"] == sample
    assert ros.summary["unanswered_ticks"] == 0
    np.testing.assert_allclose(ros.trace.positions[:, 0], trace.positions[:, 0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(ros.trace.velocities[:, 0], trace.velocities[:, 0], rtol=0,
                               atol=1e-9)
    np.testing.assert_allclose(ros.trace.positions, trace.positions, rtol=0, atol=1e-9)
    assert ros.metrics.collision == metrics.collision
    assert ros.metrics.min_distance == pytest.approx(metrics.min_distance, abs=1e-9)
    # the decisions published by the nodes are the core's decisions
    for got, want in zip(ros.trace.decisions, trace.decisions):
        np.testing.assert_allclose(got.corrected.positions, want.corrected.positions, atol=1e-9)
        np.testing.assert_allclose(got.prediction.accelerations, want.prediction.accelerations,
                                   atol=1e-9)
        assert got.diagnostics.safe == want.diagnostics.safe
    # each status tells its node's whole stage call (stage_time_s), which holds its
    # reported solve: the overhead over the stages is at most the overhead over the solves
    staged = np.array(ros.summary["stage_overhead_ms"])
    over = np.array(ros.summary["overhead_ms"])
    assert np.isfinite(staged).all() and (staged <= over).all()
    assert ros.summary["stage_ms_median"] >= ros.summary["decision_ms_median"]


def test_ros_run_of_the_intersection_uses_path_agents_and_equals_the_ros_free_run(tmp_path):
    """The nodes plan with the scenario's agent model (path agents here): the ROS graph's
    trajectory is the core's. The 10 s budget of the golden runs keeps load out of it."""
    from pcpg_sim.replay import golden_config

    config = golden_config("intersection", tmp_path)
    ros = run_ros("intersection", seed=0, run=1, method="pcpg", config=config,
                  timeout=LOCKSTEP_TIMEOUT)
    scenario = load_scenario("intersection", config)
    sample = scenario.sample(np.random.default_rng([0, 1]))
    trace, metrics = simulate(scenario, sample, "pcpg")
    assert ros.summary["unanswered_ticks"] == 0
    np.testing.assert_allclose(ros.trace.positions, trace.positions, rtol=0, atol=1e-9)
    assert ros.metrics.min_distance == pytest.approx(metrics.min_distance, abs=1e-9)
    # path agents: the ego never leaves its lane (x = 2.5 m northbound)
    np.testing.assert_allclose(ros.trace.positions[:, 0, 0], 2.5, atol=1e-9)
    assert ros.metrics.heading_dev_max_deg == pytest.approx(metrics.heading_dev_max_deg)


def test_free_run_steps_on_the_wall_timer():
    """Free run steps on its wall timer whether or not a command came: how many ticks the
    planner answers in time depends on the machine (that is the mode's point), so the
    test checks the stepping and the bookkeeping, not a count of answered ticks."""
    ros = run_ros("oncoming", seed=0, free_run=True, speed=10.0)  # 50 ms per tick
    assert ros.summary["mode"] == "free-run"
    assert ros.summary["ticks"] == 30
    assert ros.summary["wall_time_s"] >= 29 * 0.05 * 0.9  # never faster than the timer
    assert 0 <= ros.summary["unanswered_ticks"] <= 30
    assert ros.trace.positions.shape[0] == 31  # every tick stepped the world


def test_cli_run_prints_a_json_summary(capsys):
    assert cli_main(["run", "oncoming", "--seed", "0", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["ticks"] == 30
    assert doc["metrics"]["collision"] is False
    assert doc["method"] == "pcpg"


def test_cli_run_refuses_a_bad_config(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    planner:\n      horizon_steps: 0\n")
    assert cli_main(["run", "oncoming", "--config", str(bad)]) == 2
    assert "'planner.horizon_steps' = 0 is out of range" in capsys.readouterr().err


@pytest.fixture
def context():
    ctx = Context()
    ctx.init(args=[])
    yield ctx
    ctx.try_shutdown()


def test_lockstep_timeout_holds_the_last_command_and_warns(context):
    """A command source that never answers: every tick times out, the run still ends."""
    mute = Node("mute_corrector", context=context)
    mute.create_publisher(AccelStamped, CMD, qos_profile(CMD))
    sim = SimNode(context=context, parameter_overrides=[
        Parameter("timeout", value=0.02), Parameter("subscribers", value=0),
        Parameter("scenario.duration", value=2.0)])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(mute)
    executor.add_node(sim)
    executor.spin_until_future_complete(sim.finished, timeout_sec=30)
    assert sim.finished.done()
    summary = sim.summary
    assert summary["ticks"] == 4 and summary["unanswered_ticks"] == 4
    np.testing.assert_array_equal(sim.trace.commands, 0.0)
    for node in (mute, sim):
        node.destroy_node()


def test_the_first_tick_waits_until_every_reader_matched_its_writers(context):
    """A start condition of :func:`unmatched`: while one reader of ``pcpg/prediction``
    has not matched the writer (here never: it asks for transient local of a volatile
    writer) the sim does not tick, though a compatible reader of it has matched; once
    that reader is gone, the run starts and ends."""
    from rclpy.qos import DurabilityPolicy
    from rosgraph_msgs.msg import Clock

    ns = f"/unmatched_{os.getpid()}"
    args = ["--ros-args", "-r", f"__ns:={ns}"]
    mute = Node("mute_corrector", context=context, cli_args=args)
    mute.create_publisher(AccelStamped, CMD, qos_profile(CMD))
    mute.create_publisher(MultiDOFJointTrajectory, PREDICTION, qos_profile(PREDICTION))
    good = Node("good_reader", context=context, cli_args=args)
    seen = good.create_subscription(MultiDOFJointTrajectory, PREDICTION, lambda m: None,
                                    qos_profile(PREDICTION))
    bad = Node("bad_reader", context=context, cli_args=args)
    strict = qos_profile(PREDICTION)
    strict.durability = DurabilityPolicy.TRANSIENT_LOCAL
    bad_sub = bad.create_subscription(MultiDOFJointTrajectory, PREDICTION, lambda m: None,
                                      strict)
    sim = SimNode(context=context, cli_args=args, parameter_overrides=[
        Parameter("timeout", value=0.02), Parameter("subscribers", value=0),
        Parameter("collect_decisions", value=False), Parameter("scenario.duration", value=2.0)])
    graph = [mute, good, bad, sim]
    asked: list[list[str]] = []  # what the sim's start found missing, each time it looked
    sim.start_conditions.append(lambda: asked.append(unmatched(graph)) or asked[-1])
    ticks: list[object] = []
    mute.create_subscription(Clock, "/clock", ticks.append, qos_profile("/clock"))
    executor = SingleThreadedExecutor(context=context)
    for node in graph:
        executor.add_node(node)
    end = time.monotonic() + 30.0
    bad_only = [f"bad_reader <- {ns}/{PREDICTION} (0/1)"]
    while not (len(asked) >= 3 and asked[-3:] == [bad_only] * 3):  # the sim looked 3 times
        assert time.monotonic() < end, asked[-3:]
        executor.spin_once(timeout_sec=0.01)
    assert seen.get_publisher_count() == 1  # discovery did its work: the good one matched
    assert ticks == [] and not sim.finished.done()  # no /clock: no tick went out
    bad.destroy_subscription(bad_sub)
    executor.spin_until_future_complete(sim.finished, timeout_sec=30)
    assert sim.finished.done() and sim.summary["ticks"] == 4
    for node in graph:
        node.destroy_node()


def test_parameters_are_declared_with_descriptors(context):
    node = PredictorNode(context=context, parameter_overrides=[
        Parameter("planner.dt", value=1)])  # a whole number for a float: accepted
    assert node.config.dt == 1.0
    desc = node.describe_parameter("planner.dt")
    assert desc.type == Parameter.Type.DOUBLE.value
    # not read-only: a managed node takes it while unconfigured or inactive (used at the
    # next configure); while active its on-set callback refuses it
    assert not desc.read_only
    assert (desc.floating_point_range[0].from_value, desc.floating_point_range[0].to_value) == (
        0.01, 2.0)
    assert "Unit: s" in desc.description
    steps = node.describe_parameter("planner.horizon_steps")
    assert (steps.integer_range[0].from_value, steps.integer_range[0].to_value) == (1, 20)
    mode = node.describe_parameter("planner.assumed_speed_mode")
    assert "fixed" in mode.additional_constraints
    result = node.set_parameters([Parameter("planner.dt", value=0.25)])[0]
    assert not result.successful  # active: the solver problems are built for it
    assert "lifecycle state active" in result.reason
    node.destroy_node()


@pytest.mark.parametrize(("overrides", "message"), [
    ([Parameter("planner.k1", value=-1.0)], "'planner.k1' = -1.0 is out of range"),
    ([Parameter("planner.bogus", value=1.0)], "Unknown parameter 'planner.bogus'"),
    ([Parameter("planner.enforce_k2", value="yes")], "'planner.enforce_k2' must be a bool"),
    ([Parameter("method", value="magic")], "'method' = 'magic' is not allowed"),
])
def test_bad_parameters_raise_a_config_error_naming_the_key(context, overrides, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        CorrectorNode(context=context, parameter_overrides=overrides)


def test_rclpy_is_not_left_initialised():
    assert not rclpy.ok()


def test_remaps_and_namespaces_apply_to_every_contract_topic(context):
    node = CorrectorNode(context=context, cli_args=[
        "--ros-args", "-r", "__ns:=/car1", "-r", "ego/odom:=/vehicle/odometry",
        "-r", "ego/cmd_accel:=/vehicle/accel_cmd"])
    subs = {s.topic_name for s in node.subscriptions}
    assert {"/vehicle/odometry", "/car1/agents/odom", "/car1/pcpg/prediction"} <= subs
    pubs = {p.topic_name for p in node.publishers}
    assert {"/car1/pcpg/corrected_prediction", "/car1/diagnostics"} <= pubs
    assert node.resolve_topic_name("ego/cmd_accel") == "/vehicle/accel_cmd"
    node.destroy_node()


def test_ros_run_of_the_arc_gets_the_lanes_and_equals_the_ros_free_run(tmp_path):
    """The sim node publishes the scenario's polyline lanes and edges on
    pcpg/lane_references before the first tick, so the nodes' ego plans on the arc as the
    ROS-free one does (with lanes latched straight from the odometry it would not)."""
    from pcpg_sim.replay import golden_config

    config = golden_config("oncoming_arc", tmp_path, duration=2.0)  # 4 ticks
    ros = run_ros("oncoming_arc", seed=0, method="pcpg", config=config,
                  timeout=LOCKSTEP_TIMEOUT)
    scenario = load_scenario("oncoming_arc", config)
    sample = scenario.sample(np.random.default_rng([0, 0]))
    trace, _ = simulate(scenario, sample, "pcpg")
    assert ros.summary["unanswered_ticks"] == 0 and ros.summary["ticks"] == 4
    # to 1e-9 m, as the straight roads: the lanes, edges and footprints on
    # pcpg/lane_references are the ROS-free planner's (measured 0.0 m at every tick; the
    # 2.4e-5 m at tick 4 once written here was the footprints the references did not carry
    # before 5a8a028, the nodes' cars the default 4.4 m x 1.8 m)
    np.testing.assert_allclose(ros.trace.positions, trace.positions, rtol=0, atol=1e-9)
    # on the arc the ego steers left (-x) from the first tick: a straight lane would not
    assert ros.trace.commands[0, 0] < -0.2


def test_ros_run_of_the_turns_follows_the_polylines_as_the_ros_free_run(tmp_path):
    """intersection_turns through the nodes: the sim node moves every car along its
    polyline (the path world) and publishes the polylines with their edges, so the whole
    12 s run is the ROS-free run, judged on the rectangles as the study judges it."""
    from pcpg_sim.replay import golden_config

    config = golden_config("intersection_turns", tmp_path)  # the golden run's file
    ros = run_ros("intersection_turns", seed=0, method="pcpg", config=config,
                  timeout=LOCKSTEP_TIMEOUT, prediction_timeout=60.0)
    scenario = load_scenario("intersection_turns", config)
    sample = scenario.sample(np.random.default_rng([0, 0]))
    trace, metrics = simulate(scenario, sample, "pcpg")
    assert ros.summary["unanswered_ticks"] == 0 and ros.summary["ticks"] == 24
    # to 1e-9 m as the arc's: measured 0.0 m in positions, 4.4e-16 m/s^2 in commands (3792920)
    np.testing.assert_allclose(ros.trace.positions, trace.positions, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ros.trace.commands, trace.commands, rtol=0, atol=1e-9)
    # the rectangles' verdict, not the point model's (centre distance 3.50 m < 4 m)
    assert not ros.metrics.collision and not metrics.collision
    assert ros.metrics.min_gap == pytest.approx(metrics.min_gap, abs=1e-9)
    assert ros.metrics.min_gap > 1.0 and ros.metrics.min_distance < 4.0


def test_ros_run_of_the_arc_stops_in_lane_as_the_ros_free_run_does(tmp_path):
    """The whole 15 s run through the encounter (seed 100, run 0, 30 ticks): the nodes'
    ego is the ROS-free one to 1e-9 m at every tick (measured 0.0: the same commands bit
    for bit). It finds no safe strategy on ticks 7-14, stops in its lane
    (planner.stop_in_lane) and stands (planner.standstill, the sim's
    scenario.standstill) without backing up, then drives on once the other has passed.

    Before 5a8a028 the nodes planned with the default 4.4 m x 1.8 m cars (odometry
    carries no size; pcpg/lane_references then did not either) while the ROS-free
    planner was told 5 m x 2 m: the first command differed by 1.2e-5 m/s^2, the positions
    by 2.9e-6 m at tick 2, 5.9e-5 m at tick 5 and 0.86 m at tick 12 (the safe response
    at tick 6 lateral 0.18 vs 0.36 m/s^2); with only that commit's sim_node.py on its
    parent, 0.0 m at every tick."""
    from pcpg_sim.replay import golden_config

    config = golden_config("oncoming_arc", tmp_path)  # the whole run: 15 s, 30 ticks
    ros = run_ros("oncoming_arc", seed=100, method="pcpg", config=config,
                  timeout=LOCKSTEP_TIMEOUT)
    scenario = load_scenario("oncoming_arc", config)
    sample = scenario.sample(np.random.default_rng([100, 0]))
    trace, metrics = simulate(scenario, sample, "pcpg")
    assert ros.summary["unanswered_ticks"] == 0 and ros.summary["ticks"] == 30
    np.testing.assert_allclose(ros.trace.positions, trace.positions, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ros.trace.velocities, trace.velocities, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ros.trace.commands, trace.commands, rtol=0, atol=1e-9)
    unsafe = [k for k, d in enumerate(trace.decisions) if not d.diagnostics.safe]
    assert unsafe == list(range(7, 15))
    assert [k for k, d in enumerate(ros.trace.decisions) if not d.diagnostics.safe] == unsafe
    assert not ros.metrics.collision and not metrics.collision
    assert ros.metrics.min_gap == pytest.approx(metrics.min_gap, abs=1e-9)
    assert metrics.min_gap > 1.5  # measured 1.51 m between the rectangles
    assert scenario.extra_metrics(ros.trace) == pytest.approx(scenario.extra_metrics(trace),
                                                              abs=1e-9)
    assert scenario.extra_metrics(trace)["off_road_s"] == 0.0
    lane = scenario.lanes(0.0)["ego"]
    tangents = np.stack([lane.sample([lane.project(p)[0]])[1][0]
                         for p in trace.positions[:, 0]])
    speeds = np.hypot(trace.velocities[:, 0, 0], trace.velocities[:, 0, 1])
    # it brakes on every unsafe tick, to under 0.01 m/s (measured 0.0045 m/s), never
    # backs up along its lane, and is back to 4.96 m/s at the end
    assert np.all(np.diff(speeds[7:16]) <= 1e-12) and float(speeds[7:16].min()) < 0.01
    assert float(np.einsum("ij,ij->i", trace.velocities[:, 0], tangents).min()) > -1e-9
    assert float(speeds[-1]) > 4.9
    lats = [lane.project(p)[1] for p in trace.positions[:, 0]]
    assert max(abs(v) for v in lats) <= 0.45 + 0.01  # in its lane's corridor


def test_ros_run_of_highway4_changes_lanes_as_the_ros_free_run(tmp_path):
    """The highway's lane choice is the sim's behaviour layer: the sim node publishes the
    ego's chosen lane and desired speed on pcpg/lane_references every tick, and the nodes
    play with the scenario's others_model (path) and max_players (4 nearest), so the ROS
    graph's ego changes lanes exactly as the ROS-free one (seed 0, run 17: its leader is
    slow and the lane to its right free at t = 0)."""
    from pcpg_sim.replay import golden_config

    config = golden_config("highway4", tmp_path, duration=2.0)  # 4 ticks
    ros = run_ros("highway4", seed=0, run=17, method="pcpg", config=config,
                  timeout=LOCKSTEP_TIMEOUT)
    scenario = load_scenario("highway4", config)
    sample = scenario.sample(np.random.default_rng([0, 17]))
    trace, _ = simulate(scenario, sample, "pcpg")
    assert ros.summary["unanswered_ticks"] == 0 and ros.summary["ticks"] == 4
    assert ros.parameters["run"]["others_model"] == "path"
    assert ros.parameters["run"]["max_players"] == 4
    # to 1e-4 m as the arc's: measured 1.3e-6 m at tick 4 (headings and speeds pass
    # through the messages' quaternions and floats)
    np.testing.assert_allclose(ros.trace.positions, trace.positions, rtol=0, atol=1e-4)
    # heading for lane 0 (y = 0) from lane 1 (y = 3.7): the reference the sim published
    assert ros.trace.positions[-1, 0, 1] < 3.7 - 0.5
    assert all(len(d.prediction.ids) == 5 for d in ros.trace.decisions)
