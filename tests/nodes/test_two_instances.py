"""Two planners (predictor + corrector pairs) in two namespaces on one DDS domain, wired
with the README's relative remaps: each pair plans from its own odometry and its commands
arrive on its own command topic, never on the other's."""

from __future__ import annotations

import pytest

from pcpg_msgs_py import seconds_to_ns

pytestmark = pytest.mark.ros

BUDGET = {"planner.time_budget": 10.0}  # no solve is cut short on a loaded machine
# relative names: each resolves inside its node's namespace (README "Into an existing AV graph")
REMAPS = {"ego/odom": "localization/odometry", "agents/odom": "perception/tracks",
          "ego/cmd_accel": "control/accel_cmd"}


def test_two_planners_in_two_namespaces_keep_to_their_own_topics(graph_factory):
    one = graph_factory(predictor=BUDGET, corrector=BUDGET, remaps=REMAPS)
    two = graph_factory(predictor=BUDGET, corrector=BUDGET, remaps=REMAPS)
    assert one.ns != two.ns
    ticks = {id(one): (0, 1, 2), id(two): (5, 6, 7)}  # distinct stamps in each graph
    for g in (one, two):
        assert g.predictor.input._sub_ego.topic_name == f"{g.ns}/localization/odometry"
        assert g.corrector.input._sub_agents.topic_name == f"{g.ns}/perception/tracks"
    for step in range(3):
        for g in (one, two):
            command, status = g.tick(ticks[id(g)][step])
            assert command is not None and status[0] != "ERROR", status
            assert status[2]["players"] == "2"
    for g in (one, two):
        assert g.corrector.pub_cmd.topic_name == f"{g.ns}/control/accel_cmd"
        # each pair's markers stay inside its namespace (one node's namespaces per
        # message, no DELETEALL: tests/nodes/test_markers_live.py)
        assert g.predictor.pub_markers.topic_name == g.corrector.pub_markers.topic_name \
            == f"{g.ns}/pcpg/markers"
        # exactly this graph's ticks came in on its command topic: none of the other's
        assert sorted(g.commands) == sorted(
            seconds_to_ns(g.stamp(k)) for k in ticks[id(g)])
        assert g.corrector.pub_cmd.get_subscription_count() == 1  # its own driver only
