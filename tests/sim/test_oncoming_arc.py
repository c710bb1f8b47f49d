"""The oncoming road on a 60 m arc: its geometry, its metrics against the lane tangent and
the road edges, and both cars following the curve in a short closed loop."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from pcpg_planner.core.planner import Decision
from pcpg_sim.core.loader import load_scenario
from pcpg_sim.core.runner import simulate
from pcpg_sim.core.world import RunTrace


def _scenario():
    return load_scenario("oncoming_arc")


def _trace(ego_pos, ego_vel, dt=0.5) -> RunTrace:
    """A trace of the ego along ``ego_pos`` with the other car parked 500 m away."""
    n1 = ego_pos.shape[0]
    other = np.tile([500.0, 500.0], (n1, 1))
    pos = np.stack([ego_pos, other], axis=1)
    vel = np.stack([ego_vel, np.zeros((n1, 2))], axis=1)
    return RunTrace(ids=("ego", "v2"), dt=dt, positions=pos, velocities=vel,
                    commands=np.zeros((n1 - 1, 2)), decisions=list[Decision](),
                    sizes=np.array([[5.0, 2.0], [5.0, 2.0]]),
                    headings=np.array([[0.0, 1.0], [0.0, 1.0]]))


def test_the_lanes_are_the_arc_and_the_other_starts_on_its_line():
    sc = _scenario()
    assert sc.planner_config.footprint_circles == 3
    lanes = sc.lanes(1.5)
    ego, other = lanes["ego"], lanes["v2"]
    radius = np.hypot(ego.points[:, 0] + 60.0, ego.points[:, 1])
    assert np.allclose(radius, 60.0)
    # the ego keeps to its own lane (scenario.ego_keeps_lane), the other has the road
    assert (ego.left[0], ego.right[0]) == (1.75, 1.75)
    road = dataclasses.replace(sc, config=dataclasses.replace(sc.config,
                                                              ego_keeps_lane=False))
    assert (road.lanes(1.5)["ego"].left[0], road.lanes(1.5)["ego"].right[0]) == (5.25, 1.75)
    assert (other.left[0], other.right[0], other.offset) == (1.75, 5.25, -1.5)
    world = sc.build({"offset": 1.5, "theta2": 3.0}, "pg", cache=None)
    s0, _ = ego.project(world.agents[0].position)  # the polyline starts 40 m behind
    s, lat = ego.project(world.agents[1].position)
    assert math.isclose(s - s0, 60.0, abs_tol=0.05) and math.isclose(lat, 1.5, abs_tol=0.01)
    # the other's lane, seen from its own side, has it on its line heading along it
    s2, lat2 = other.project(world.agents[1].position)
    _, tangent = other.sample([s2])
    assert math.isclose(lat2, -1.5, abs_tol=0.01)
    assert float(tangent[0] @ world.agents[1].heading) > 0.999


def test_on_the_arc_no_deviation_and_on_the_road_straight_ahead_off_it():
    sc = _scenario()
    t = np.arange(31) * 0.5
    phi = 5.0 * t / 60.0
    on_arc = np.stack([-60.0 + 60.0 * np.cos(phi), 60.0 * np.sin(phi)], axis=1)
    tangent = np.stack([-np.sin(phi), np.cos(phi)], axis=1)
    trace = _trace(on_arc, 5.0 * tangent)
    m = sc.run_metrics(trace)
    extra = sc.extra_metrics(trace)
    assert extra["off_road_s"] == 0.0 and extra["off_road_centre_s"] == 0.0
    assert extra["edge_excess_m"] == 0.0
    assert m.speed_dev_max < 0.01
    assert m.heading_dev_max_deg < 1.0  # the 2 m chords' direction against the tangent
    assert not m.collision

    # straight on along +y the road bends away to the left: the right edge (1.75 m) is
    # crossed once s^2 / 2R + 1 m (half the width) + the yaw's share of the length passes
    # it, about 6-7 m in, and the heading error against the tangent grows with it
    straight = np.stack([np.zeros_like(t), 5.0 * t], axis=1)
    trace = _trace(straight, np.tile([0.0, 5.0], (t.size, 1)))
    m = sc.run_metrics(trace)
    extra = sc.extra_metrics(trace)
    assert 13.0 <= extra["off_road_s"] <= 14.0
    assert extra["off_road_centre_s"] >= extra["off_road_s"]
    assert extra["edge_excess_m"] > 10.0
    # at (0, 75) the nearest point of the arc is atan(75 / 60) = 51.3 deg round it
    assert 51.0 < m.heading_dev_max_deg < 53.0


def test_both_cars_follow_the_curve_in_a_short_closed_loop():
    sc = _scenario()
    sc = dataclasses.replace(sc, config=dataclasses.replace(sc.config, duration=3.0))
    trace, metrics = simulate(sc, {"offset": 1.5, "theta2": 3.0}, "pg")
    lanes = sc.lanes(1.5)
    for k in range(trace.positions.shape[0]):
        _, lat = lanes["ego"].project(trace.positions[k, 0])
        _, lat2 = lanes["v2"].project(trace.positions[k, 1])
        assert abs(lat) < 0.5 and abs(lat2 + 1.5) < 0.5, (k, lat, lat2)
    assert metrics.heading_dev_max_deg < 10.0
    assert sc.extra_metrics(trace)["off_road_s"] == 0.0


def test_pcca_given_the_lane_chords_follows_the_curve_before_the_encounter():
    """PCCA's LQR tracks a straight line: given each tick the chord one horizon ahead it
    stays near its lane on the arc (on the tangent line it sees no error and drives
    straight on, off the arc)."""
    sc = _scenario()
    sc = dataclasses.replace(sc, config=dataclasses.replace(sc.config, duration=3.0))
    trace, _ = simulate(sc, {"offset": 1.5, "theta2": 3.0}, "pcca-clipped")
    lane = sc.lanes(1.5)["ego"]
    lats = [lane.project(p)[1] for p in trace.positions[:, 0]]
    assert max(abs(v) for v in lats) < 0.4, lats
