"""The corrector prepares a tick's players (the snapshot as the core's observations, the
``max_players`` nearest) when the snapshot comes, while its prediction is still on the
way, and its answer uses them: the work waits beside the predictor's solve instead of
after the prediction's arrival (docs/performance.md, "ROS graph"). The same pure
functions of the snapshot either way, so the decision does not change
(tests/ros/test_ros_run.py compares the lockstep runs with the ROS-free ones)."""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_msgs_py import seconds_to_ns
from pcpg_planner.core.decision import nearest_players
from pcpg_planner.nodes import corrector_node
from pcpg_planner.nodes.adapters import snapshot_to_core

pytestmark = pytest.mark.ros

#: three agents, of which max_players 2 keeps the two nearest to the ego at (0, 0)
OTHERS = {"far": ((0.5, 90.0), (0.0, -5.0)), "v2": ((0.5, 40.0), (0.0, -5.0)),
          "v3": ((3.5, 20.0), (0.0, 5.0))}


def test_the_players_are_prepared_before_the_prediction_and_used_once(graph_factory,
                                                                      monkeypatch):
    g = graph_factory(with_predictor=False, corrector={"max_players": 2})
    g.tick(0, others=OTHERS, wait=False)  # no predictor: the prediction never comes
    ns = seconds_to_ns(g.stamp(0))
    g.spin_until(lambda: g.corrector._prepared is not None, 30.0, "the prepared players")
    snapshot, cap, ego, others = g.corrector._prepared
    assert seconds_to_ns(snapshot.stamp) == ns and cap == 2
    want_ego, want = snapshot_to_core(snapshot)
    want = nearest_players(want_ego, want, 2)
    assert [o.id for o in others] == [o.id for o in want] == ["v2", "v3"]
    assert np.array_equal(ego.position, want_ego.position)
    for got, expected in zip(others, want, strict=True):
        assert np.array_equal(got.position, expected.position)
        assert np.array_equal(got.velocity, expected.velocity)

    calls: list[float] = []

    def counted(s):  # the players computed again: counted
        calls.append(s.stamp)
        return snapshot_to_core(s)

    monkeypatch.setattr(corrector_node, "snapshot_to_core", counted)
    got_ego, got = g.corrector._players(snapshot)
    assert got_ego is ego and got is others and calls == []  # the prepared ones
    assert g.corrector._prepared is None  # used once
    _, again = g.corrector._players(snapshot)  # nothing prepared: computed
    assert calls == [snapshot.stamp] and [o.id for o in again] == ["v2", "v3"]
    g.corrector._prepared = (snapshot, 1, ego, others)  # another cap: computed
    assert [o.id for o in g.corrector._players(snapshot)[1]] == ["v2", "v3"]
    assert len(calls) == 2
