"""Per agent over ROS (issue 16): ``pcpg/lane_references`` tells the predictor and the
corrector nodes each agent's model, desired speed, aggressiveness theta and footprint
(``points[0].accelerations``, one Twist per agent; see pcpg_msgs_py.convert), as the
library's ``set_lane`` / ``set_agent`` do. A path-following ego among planar cars of
different desired speeds and footprints, the cover on, gets over real DDS topics the
decision the library gives for the same ticks, and not the one it gives without being
told; a message telling a bad value is dropped whole, and one telling nothing is the
message it always was."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from trajectory_msgs.msg import MultiDOFJointTrajectory

from pcpg_msgs_py import (
    LANE_REFERENCES,
    LaneReference,
    LaneReferences,
    from_lane_references,
    from_odometry,
    qos_profile,
    seconds_to_ns,
    to_lane_references,
)
from pcpg_msgs_py.validate import check_lane_references
from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.game import Model
from pcpg_planner.core.planner import PCPGPlanner
from pcpg_planner.nodes.adapters import to_core

from ..reliability.conftest import Graph, odom

pytestmark = pytest.mark.ros

PARAMS = {"planner.time_budget": 10.0,  # no solve is cut short on a loaded machine
          "planner.footprint_circles": 3,  # the cover: the footprints enter the game
          "max_age": 600.0}  # the first tick builds the covered path game's problems,
# seconds on a loaded machine, and the later ticks' stamps are the scene's, not the wall's
#: the scene, per tick k: (position, velocity) of each other car; the ego drives north
#: at 5 m/s from (0, 0) (Graph.tick): a slow car ahead in its lane, an oncoming one
OTHERS = {"lead": (lambda k: (0.0, 14.0 + 1.5 * k), (0.0, 3.0)),
          "oncoming": (lambda k: (-3.5, 45.0 - 4.0 * k), (0.0, -4.0))}
#: what each agent is: (lane point, lane direction, desired speed, theta, length, width,
#: model); the ego's speed is its own cost's
AGENTS = {"ego": ((0.0, 0.0), (0.0, 1.0), 6.0, math.nan, 5.0, 2.0, "path"),
          "lead": ((0.0, 0.0), (0.0, 1.0), 3.0, 4.0, 5.5, 2.1, "planar"),
          "oncoming": ((-3.5, 0.0), (0.0, -1.0), 8.0, 0.5, 4.6, 1.9, "planar")}
TICKS = 3


def references(stamp: float, *, told: bool = True) -> LaneReferences:
    """The scene's lane references (each agent's line and desired speed), and, if
    ``told``, each agent's theta, footprint and model."""
    refs = []
    for aid, (point, direction, speed, theta, length, width, model) in AGENTS.items():
        ref = LaneReference.along(aid, point, direction, speed)
        if told:
            ref = dataclasses.replace(ref, theta=theta, length=length, width=width,
                                      model=model)
        refs.append(ref)
    return LaneReferences(stamp, tuple(refs))


def received(refs: LaneReferences) -> LaneReferences:
    msg = deserialize_message(serialize_message(to_lane_references(refs)),
                              MultiDOFJointTrajectory)
    return from_lane_references(msg)


@pytest.fixture
def graph() -> Iterator[Graph]:
    # the corrector waits for every prediction (the first one is built slowly, above)
    g = Graph(predictor=PARAMS, corrector={**PARAMS, "prediction_timeout": 60.0})
    g.pub_refs = g.driver.create_publisher(MultiDOFJointTrajectory, LANE_REFERENCES,
                                           qos_profile(LANE_REFERENCES))
    yield g
    g.close()


def library_commands(g: Graph, *, told: bool) -> list[tuple[float, float]]:
    """The ego's commands of the graph's ticks from two library planners (the nodes'
    predictor and corrector), told the scene by ``set_lane`` and ``set_agent``."""
    config = PlannerConfig().replace(time_budget=PARAMS["planner.time_budget"],
                                     footprint_circles=PARAMS["planner.footprint_circles"])
    planners = (PCPGPlanner(config), PCPGPlanner(config))
    for p in planners:
        for aid, (point, direction, speed, theta, length, width, model) in AGENTS.items():
            p.set_lane(aid, point, direction)
            if aid == "ego":
                p.set_desired_speed(speed)
            else:
                p.set_agent(aid, desired_speed=speed)
            if told:
                p.set_agent(aid, theta=None if math.isnan(theta) else theta,
                            length=length, width=width, model=model)
    predictor, corrector = planners
    out = []
    for k in range(TICKS):
        t = g.stamp(k)
        ego = to_core(from_odometry(odom("ego", t, (0.0, 2.5 * k), (0.0, 5.0))))
        others = [to_core(from_odometry(odom(aid, t, pos(k), vel)))
                  for aid, (pos, vel) in OTHERS.items()]
        result = predictor.predict(t, ego, others)
        out.append(tuple(corrector.correct(t, ego, others, result).command))
    return out


def test_a_path_ego_among_planar_cars_told_over_ros_decides_as_the_library(graph) -> None:
    g = graph
    refs = references(g.stamp(0))
    nodes = (g.predictor, g.corrector)
    g.pub_refs.publish(to_lane_references(refs))
    ns = seconds_to_ns(refs.stamp)
    g.spin_until(lambda: all(ns in n.references.pending for n in nodes), 10.0,
                 "the lane references taken in")
    got = []
    for k in range(TICKS):
        cmd, (level, _, _) = g.tick(k, others={aid: (pos(k), vel)
                                               for aid, (pos, vel) in OTHERS.items()},
                                    timeout=120.0)
        assert cmd is not None and level in ("OK", "WARN")
        got.append(cmd)
    for node in nodes:  # what each stage was told
        beliefs = node.stage.beliefs
        assert beliefs.model_of("ego", is_self=True) is Model.PATH
        assert beliefs.model_of("lead") is Model.PLANAR
        assert beliefs.self_cost.desired_speed == 6.0
        lead = beliefs.settings["lead"]
        assert (lead.desired_speed, lead.theta, lead.length, lead.width) == (3.0, 4.0, 5.5,
                                                                             2.1)
        assert (beliefs.settings["ego"].length, beliefs.settings["ego"].width) == (5.0, 2.0)
    # a path ego: its command lies along its path (north); and it is the library's
    assert all(abs(c[0]) < 1e-9 for c in got)
    want = library_commands(g, told=True)
    assert np.max(np.abs(np.subtract(got, want))) < 1e-9
    # being told matters: the library not told the models, thetas and footprints
    # (a planar ego, the default cars) decides otherwise
    untold = library_commands(g, told=False)
    assert np.max(np.abs(np.subtract(want, untold))) > 1e-2


def test_the_properties_travel_and_a_message_without_them_is_unchanged() -> None:
    refs = references(1.0)
    got = received(refs)
    assert check_lane_references(got) is None
    lead = got.get("lead")
    assert lead is not None
    assert (lead.speed, lead.theta, lead.length, lead.width, lead.model) == (3.0, 4.0, 5.5,
                                                                            2.1, "planar")
    ego = got.get("ego")
    assert ego is not None and ego.model == "path" and math.isnan(ego.theta)
    plain = to_lane_references(references(1.0, told=False))
    assert list(plain.points[0].accelerations) == []  # as it always was
    back = from_lane_references(plain).get("lead")
    assert back is not None and back.model == "" and math.isnan(back.length)


@pytest.mark.parametrize("bad", [{"length": -1.0}, {"width": 80.0}, {"theta": 0.0},
                                 {"model": "bicycle"}])
def test_a_bad_property_drops_the_whole_message(bad) -> None:
    refs = references(1.0)
    worse = LaneReferences(1.0, tuple(dataclasses.replace(r, **bad) if r.agent_id == "lead"
                                      else r for r in refs.references))
    msg = to_lane_references(worse)
    if "model" in bad:  # a code the contract does not have
        msg.points[0].accelerations[1].angular.x = 7.0
    got = from_lane_references(msg)
    assert check_lane_references(got) == ("bad_agent", "lead")
