"""A planner's table of latched lanes is bounded (LRU): a deployment meets new agent ids
without end, and the agents still being seen keep their lanes."""

from __future__ import annotations

import numpy as np

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.planner import Observation, PCPGPlanner


def _car(i: int, x: float) -> Observation:
    return Observation(id=f"car{i}", position=np.array([x, 40.0]),
                       velocity=np.array([0.0, -5.0]))


def test_lanes_are_bounded_and_the_agents_in_view_keep_theirs():
    planner = PCPGPlanner(PlannerConfig(), options=SolverOptions(lane_memory=8))
    ego = Observation(id="ego", position=np.zeros(2), velocity=np.array([0.0, 5.0]))
    keep = _car(0, 1.5)  # in view at every tick
    for k in range(12):  # a new car at every tick: 14 ids in all
        planner.predict(0.5 * k, ego, [keep, _car(k + 1, -1.5)])
        assert len(planner.lanes) <= 8
    assert len(planner.lanes) == 8
    # the ego and car0, seen at every tick, kept the lanes latched at their first tick
    np.testing.assert_array_equal(planner.lanes["car0"][0], [1.5, 40.0])
    assert "ego" in planner.lanes
    # the oldest one-tick cars are forgotten, the newest kept
    assert "car1" not in planner.lanes and "car12" in planner.lanes
    assert set(list(planner.lanes)[-3:]) == {"ego", "car0", "car12"}  # the last tick's


def test_set_lane_counts_as_use_and_is_bounded_too():
    planner = PCPGPlanner(PlannerConfig(), options=SolverOptions(lane_memory=4))
    for i in range(10):
        planner.set_lane(f"a{i}", [float(i), 0.0], [1.0, 0.0])
    assert list(planner.lanes) == ["a6", "a7", "a8", "a9"]
    planner.set_lane("a6", [6.0, 1.0], [0.0, 2.0])  # reset: now the most recent
    planner.set_lane("b", [0.0, 0.0], [1.0, 0.0])
    assert list(planner.lanes) == ["a8", "a9", "a6", "b"]
    np.testing.assert_array_equal(planner.lanes["a6"][1], [0.0, 1.0])


def test_the_default_bound_is_far_above_what_one_ego_sees():
    assert SolverOptions().lane_memory >= 1000
