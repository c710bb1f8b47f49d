"""Issue 16, Table I with roads: ``scenario.road_edges`` of the oncoming and intersection
worlds (off by default: the paper's edgeless roads) and the road-edge metric
(``pcpg_sim.core.roads.off_road``)."""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_planner.core.lanes import LanePath
from pcpg_planner.core.nlp import ProblemCache
from pcpg_sim.core.loader import load_scenario
from pcpg_sim.core.roads import off_road
from pcpg_sim.core.runner import simulate
from pcpg_sim.core.study import apply_overrides
from pcpg_sim.core.world import RunTrace

NORTH = LanePath(np.array([[0.0, -50.0], [0.0, 50.0]]))


def _straight(x: float, *, vy: float = 5.0, steps: int = 8) -> RunTrace:
    """One car at ``x`` driving north at ``vy`` for ``steps`` 0.5 s steps."""
    t = np.arange(steps + 1) * 0.5
    pos = np.stack([np.full_like(t, x), vy * t], axis=1)[:, None]
    vel = np.tile([0.0, vy], (steps + 1, 1))[:, None]
    return RunTrace(ids=("ego",), dt=0.5, positions=pos, velocities=vel,
                    commands=np.zeros((steps, 2)), decisions=[])


def test_off_road_is_the_rectangles_time_and_excess_past_an_edge():
    # a 4.4 m x 1.8 m car centred 2.0 m left of the centreline: its left corners reach
    # 2.9 m; the left edge is 2.5 m away: 0.4 m past it for the whole 4 s
    left = off_road(_straight(-2.0), 0, NORTH, 2.5, 4.0, length=4.4, width=1.8,
                    edge_margin=1.0)
    assert left["off_road_s"] == pytest.approx(4.0)
    assert left["edge_excess_m"] == pytest.approx(0.4)
    assert left["off_road_centre_s"] == pytest.approx(4.0)  # beyond 2.5 - 1.0 too
    # 1.0 m left: corners at 1.9 m, inside; centre inside the 1.5 m corridor
    inside = off_road(_straight(-1.0), 0, NORTH, 2.5, 4.0, length=4.4, width=1.8,
                      edge_margin=1.0)
    assert inside == {"off_road_s": 0.0, "edge_excess_m": 0.0, "off_road_centre_s": 0.0}
    # the right edge: centre 3.5 m right, corners at 4.4 m against 4.0
    right = off_road(_straight(3.5), 0, NORTH, 2.5, 4.0, length=4.4, width=1.8,
                     edge_margin=1.0)
    assert right["edge_excess_m"] == pytest.approx(0.4)
    # a car crossing the road sideways (velocity across the lane) is judged by its
    # body axis: its 4.4 m length lies across the lane
    t = np.arange(3) * 0.5
    pos = np.stack([-1.0 + 1.0 * t, 5.0 * t], axis=1)[:, None]
    vel = np.tile([1.0, 0.0], (3, 1))[:, None]
    across = RunTrace(ids=("ego",), dt=0.5, positions=pos, velocities=vel,
                      commands=np.zeros((2, 2)), decisions=[])
    got = off_road(across, 0, NORTH, 2.5, 4.0, length=4.4, width=1.8, edge_margin=1.0)
    assert got["edge_excess_m"] == pytest.approx(1.0 + 2.2 - 2.5)  # at t = 0, x = -1


def test_oncoming_road_edges_are_off_by_default_and_give_both_lanes_the_road():
    plain = load_scenario("oncoming")
    assert plain.config.road_edges is False
    assert plain.lane_paths({"offset": 1.0, "theta2": 1.0}) == {}
    sc = apply_overrides(plain, {"scenario.road_edges": True})
    lanes = sc.lane_paths({"offset": 1.0, "theta2": 1.0})
    # 7 m road about x = 0.5: the ego (x = 0, north) has 3.0 m to its left edge (x =
    # -3.0) and 4.0 m to its right; the other (x = 1, south) 3.0 m to its left (x = 4)
    ego, v2 = lanes["ego"], lanes["v2"]
    assert (float(ego.left[0]), float(ego.right[0])) == (3.0, 4.0)
    assert (float(v2.left[0]), float(v2.right[0])) == (3.0, 4.0)
    assert ego.project(np.array([-3.0, 10.0]))[1] == pytest.approx(3.0)  # on its left
    assert v2.project(np.array([4.0, 10.0]))[1] == pytest.approx(3.0)
    world = sc.build({"offset": 1.0, "theta2": 1.0}, "pcpg",
                     ProblemCache(sc.planner_config.max_iter))
    for agent in world.agents:  # both planners are given both lanes with the road
        assert set(agent.policy.beliefs.lanes) == {"ego", "v2"}
        assert (agent.length, agent.width) == (4.4, 1.8)
        assert agent.standstill is False  # the paper's cars: braking through zero
    still = apply_overrides(sc, {"scenario.standstill": True}).build(
        {"offset": 1.0, "theta2": 1.0}, "pcpg", ProblemCache(sc.planner_config.max_iter))
    assert [a.standstill for a in still.agents] == [True, True]


def test_intersection_road_edges_give_each_lane_its_two_lane_road():
    plain = load_scenario("intersection")
    assert plain.lane_paths() == {}
    sc = apply_overrides(plain, {"scenario.road_edges": True})
    off = sc.config.lane_offset
    lanes = sc.lane_paths()
    assert set(lanes) == set(sc.paths()) and len(lanes) == 5
    for lane in lanes.values():
        assert float(lane.left[0]) == pytest.approx(3.0 * off)
        assert float(lane.right[0]) == pytest.approx(off)
    # every car keeps its straight path: with the edges on, the ego's rectangle is on
    # its road throughout a run (the path model cannot leave it)
    cache = ProblemCache(sc.planner_config.max_iter)
    sample = sc.sample(np.random.default_rng([100, 0]))
    trace, _ = simulate(sc, sample, "pg", cache)
    got = sc.extra_metrics(trace)
    assert got == {"off_road_s": 0.0, "edge_excess_m": 0.0, "off_road_centre_s": 0.0}
