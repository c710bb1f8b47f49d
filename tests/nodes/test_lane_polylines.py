"""``pcpg/lane_references`` with polylines (issue 16): a message of several points, read
and checked as the nodes do (:class:`~pcpg_planner.nodes.inputs.LaneReferenceInput`),
gives a stage's beliefs each agent's polyline with its offset and corridor, and the
planner the same decision as the library's ``set_lane``; a bad polyline drops the
message whole. No node is started: the message goes through CDR as it would travel."""

from __future__ import annotations

import math

import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from trajectory_msgs.msg import MultiDOFJointTrajectory

from pcpg_msgs_py import LaneReference, LaneReferences, from_lane_references, to_lane_references
from pcpg_msgs_py.validate import check_lane_references
from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.lanes import LanePath
from pcpg_planner.core.planner import Observation, PCPGPlanner
from pcpg_planner.nodes.adapters import apply_lane_references

CFG = PlannerConfig()
ARC = tuple((60.0 * math.cos(t), 60.0 * math.sin(t)) for t in np.linspace(-0.2, 2.5, 60))
IDENTITY = (0.0, 0.0, 0.0, 1.0)


def received(refs: LaneReferences) -> LaneReferences:
    msg = deserialize_message(serialize_message(to_lane_references(refs)),
                              MultiDOFJointTrajectory)
    return from_lane_references(msg)


def test_a_polyline_message_sets_the_lanes_the_library_sets() -> None:
    refs = LaneReferences(0.0, tuple(
        LaneReference(aid, ARC[0], IDENTITY, speed, polyline=ARC, left=(1.75,) * len(ARC),
                      right=(1.75,) * len(ARC)) for aid, speed in (("ego", 6.0),
                                                                   ("lead", math.nan))))
    got = received(refs)
    assert check_lane_references(got) is None
    by_topic, by_hand = PCPGPlanner(CFG), PCPGPlanner(CFG)
    apply_lane_references(by_topic, got, "ego")
    for aid in ("ego", "lead"):
        by_hand.set_lane(aid, np.array(ARC), left=1.75, right=1.75)
    by_hand.set_desired_speed(6.0)
    lane = by_topic.lanes["ego"]
    assert isinstance(lane, LanePath) and lane.has_edges and lane.points.shape == (60, 2)
    assert by_topic.self_cost.desired_speed == 6.0
    ego = Observation("ego", [60.0, 0.0], [0.0, 5.0])
    lead = Observation("lead", [60.0 * math.cos(0.3), 60.0 * math.sin(0.3)],
                       [-3.0 * math.sin(0.3), 3.0 * math.cos(0.3)])
    cmd = [p.step(0.0, ego, [lead]).command for p in (by_topic, by_hand)]
    assert np.array_equal(cmd[0], cmd[1])


def test_a_bad_polyline_drops_the_whole_message() -> None:
    """Two vertices 0.1 mm apart for one agent: the message is refused as bad_polyline,
    naming that agent, though the other agent's line is good."""
    bad = ((0.0, 0.0), (0.0, 1e-4), (0.0, 10.0))
    refs = LaneReferences(1.0, (LaneReference.along("ego", (0.0, 0.0), (0.0, 1.0), 5.0),
                                LaneReference("v2", bad[0], IDENTITY, polyline=bad)))
    assert check_lane_references(received(refs)) == ("bad_polyline", "v2")
