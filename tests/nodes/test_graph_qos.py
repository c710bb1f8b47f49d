"""The nodes' QoS in a foreign graph, over real DDS topics: a best-effort (sensor-data)
odometry publisher on remapped topics reaches both planners and a command comes out; the
standard ``qos_overrides.<topic>.<endpoint>.<policy>`` parameters change an endpoint's
profile; an incompatible pairing is an ERROR log and diagnostic naming the remapped
topic."""

from __future__ import annotations

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import ReliabilityPolicy, qos_profile_sensor_data

from pcpg_msgs_py import DIAGNOSTICS, qos_profile, read_diagnostics

pytestmark = pytest.mark.ros

BUDGET = {"planner.time_budget": 10.0}  # no solve is cut short on a loaded machine
REMAPS = {"ego/odom": "/car/localization/odometry", "agents/odom": "/car/perception/tracks"}


def test_a_best_effort_publisher_on_remapped_topics_reaches_the_planners(graph_factory):
    g = graph_factory(predictor=BUDGET, corrector=BUDGET, remaps=REMAPS,
                      input_qos=qos_profile_sensor_data)
    for node in (g.predictor, g.corrector):
        assert node.input._sub_ego.topic_name == "/car/localization/odometry"
        assert node.input._sub_ego.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
        assert node.input._sub_agents.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
        # the lane references stay reliable + transient local, as contracted
        assert node.references.sub.qos_profile == qos_profile("pcpg/lane_references")
    for k in range(3):
        command, status = g.tick(k)
        assert command is not None and status is not None
        level, _, values = status
        assert level != "ERROR" and not values["fallback"], status  # planned, no brake
        assert values["players"] == "2"  # the ego and v2: nothing was lost
    assert len(g.commands) == 3
    assert g.predictor.qos_errors.count == 0 and g.corrector.qos_errors.count == 0


def test_a_qos_override_takes_effect_and_an_incompatible_pairing_is_an_error(graph_factory):
    # the override makes the predictor's ego/odom subscription reliable: a best-effort
    # publisher then cannot match it, which the predictor reports with the remapped name
    topic = REMAPS["ego/odom"]
    key = f"qos_overrides.{topic}.subscription.reliability"
    depth = "qos_overrides./car/control/accel.publisher.depth"
    g = graph_factory(predictor={**BUDGET, key: "reliable"}, corrector={**BUDGET, depth: 3},
                      remaps={**REMAPS, "ego/cmd_accel": "/car/control/accel"},
                      input_qos=qos_profile_sensor_data, wait_for_matching=False)
    seen: list[tuple[str, str, dict[str, str]]] = []

    def on_diag(msg: DiagnosticArray) -> None:
        for name, (level, text, values) in read_diagnostics(msg).items():
            if name == "pcpg_predictor: qos":
                seen.append((level.value, text, values))

    g.driver.create_subscription(DiagnosticArray, DIAGNOSTICS, on_diag,
                                 qos_profile(DIAGNOSTICS))
    assert g.predictor.input._sub_ego.qos_profile.reliability == ReliabilityPolicy.RELIABLE
    assert g.predictor.get_parameter(key).value == "reliable"
    assert g.corrector.input._sub_ego.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
    g.spin_until(lambda: bool(seen) and g.corrector.pub_cmd is not None, 15.0,
                 "the predictor's QoS error diagnostic and the corrector's command publisher")
    level, text, values = seen[0]
    assert level == "ERROR"
    assert f"incompatible QoS on {topic}" in text and "reliability" in text
    assert values["topic"] == topic and values["endpoint"] == "subscription"
    assert values["policy"] == "reliability"
    assert g.predictor.qos_errors.count >= 1
    assert g.corrector.qos_errors.count == 0  # best effort: matched
    assert g.corrector.pub_cmd.topic_name == "/car/control/accel"
    assert g.corrector.pub_cmd.qos_profile.depth == 3  # the override, not the contract's 10
    assert qos_profile("ego/cmd_accel").depth == 10
