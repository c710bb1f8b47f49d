"""``pcpg/markers`` from both running planner nodes over real DDS: each message holds one
node's namespaces only, none has DELETEALL, and when an agent leaves each node DELETEs
its own markers of that agent, by ns/id."""

from __future__ import annotations

import pytest
from visualization_msgs.msg import Marker, MarkerArray

from pcpg_msgs_py import MARKERS, qos_profile

from ..reliability.conftest import WAIT

pytestmark = pytest.mark.ros

PARAMS = {"planner.time_budget": 10.0, "publish_markers": True}


def test_each_node_touches_only_its_own_markers(graph_factory):
    g = graph_factory(predictor=PARAMS, corrector=PARAMS)
    got: list[MarkerArray] = []
    g.driver.create_subscription(MarkerArray, MARKERS, got.append, qos_profile(MARKERS))
    g.spin_until(lambda: g.predictor.pub_markers.get_subscription_count() == 1
                 and g.corrector.pub_markers.get_subscription_count() == 1, WAIT,
                 "the marker subscription matched")
    two = {"v2": ((0.5, 60.0), (0.0, -5.0)), "v3": ((-3.5, 70.0), (0.0, -5.0))}
    g.tick(0, others=two)
    g.tick(1, others={"v2": two["v2"]})  # v3 left
    g.spin_until(lambda: len(got) >= 4, WAIT, "two marker messages per node")
    by_node: dict[str, list[list[tuple[str, int, int]]]] = {}
    for array in got:
        roles = {m.ns.split("/")[0] for m in array.markers}
        assert len(roles) == 1, roles  # one node's namespaces per message
        by_node.setdefault(roles.pop(), []).append(
            [(m.ns, m.id, m.action) for m in array.markers])
    assert sorted(by_node) == ["corrector", "predictor"]
    for role, (first, second) in by_node.items():
        assert Marker.DELETEALL not in {a for *_, a in first + second}
        assert Marker.DELETE not in {a for *_, a in first}
        deleted = sorted((ns, i) for ns, i, a in second if a == Marker.DELETE)
        # v3 was player 2 (ego 0, v2 1): its body, label and safety circle, and its
        # predicted (and, for the corrector, corrected) path
        paths = ("corrected", "predicted") if role == "corrector" else ("predicted",)
        assert deleted == sorted((f"{role}/{kind}", 2) for kind in
                                 ("agents", "labels", "safety", *paths))
