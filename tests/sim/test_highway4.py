"""The four-lane highway: its road and footprints, its sampling (6-12 cars on distinct
lanes and slots, none overlapping at the start), the IDM traffic's bounds, the ego's lane
change rule, and its metrics (off the road on the rectangle, the front gap)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from pcpg_planner.core.planner import Decision, Observation
from pcpg_sim.core.geometry import car_corners, rects_overlap
from pcpg_sim.core.loader import load_scenario
from pcpg_sim.core.runner import simulate
from pcpg_sim.core.scenarios.highway4 import LaneChangingEgo
from pcpg_sim.core.study import study_scenario
from pcpg_sim.core.traffic import Car, IDMDriver, IDMParams, gap_acceptable
from pcpg_sim.core.world import RunTrace


def _scenario():
    return load_scenario("highway4")


def _obs(aid: str, x: float, y: float, v: float) -> Observation:
    return Observation(aid, position=np.array([x, y]), velocity=np.array([v, 0.0]),
                       heading=np.array([1.0, 0.0]), length=5.0, width=2.0)


def _trace(ego_pos, ego_vel, others=()) -> RunTrace:
    """A trace of the ego along ``ego_pos``; ``others`` (positions (n+1, 2) each, at the
    ego's velocity) or one car parked 900 m away."""
    n1 = ego_pos.shape[0]
    rest = list(others) or [np.tile([900.0, 900.0], (n1, 1))]
    pos = np.stack([ego_pos, *rest], axis=1)
    vel = np.stack([ego_vel] * (1 + len(rest)), axis=1)
    if not others:
        vel[:, 1] = 0.0
    n = pos.shape[1]
    return RunTrace(ids=tuple(f"a{i}" for i in range(n)), dt=0.5, positions=pos,
                    velocities=vel, commands=np.zeros((n1 - 1, 2)),
                    decisions=list[Decision](), sizes=np.tile([5.0, 2.0], (n, 1)),
                    headings=np.tile([1.0, 0.0], (n, 1)))


def test_the_road_has_four_lanes_its_edges_and_5_by_2_m_cars():
    sc = _scenario()
    c = sc.config
    assert (c.lanes, c.lane_width, c.car_length, c.car_width) == (4, 3.7, 5.0, 2.0)
    assert sc.planner_config.footprint_circles == 3
    assert c.edges == pytest.approx((-1.85, 12.95))
    for lane in range(4):
        road = c.road(lane)
        assert road.offset == pytest.approx(3.7 * lane)  # the line kept: the lane's centre
        assert (float(road.left[0]), float(road.right[0])) == pytest.approx((12.95, 1.85))
        assert road.project(np.array([100.0, 3.7 * lane]))[1] == pytest.approx(3.7 * lane)
    world = sc.build(sc.sample(np.random.default_rng([100, 0])), "pcpg", cache=None)
    assert all((a.length, a.width) == (5.0, 2.0) for a in world.agents)
    assert world.agents[0].position.tolist() == [0.0, 3.7]
    assert [a.model.value for a in world.agents[1:]] == ["path"] * (len(world.agents) - 1)


def test_samples_hold_6_to_12_cars_on_lane_centres_none_overlapping():
    sc = _scenario()
    c = sc.config
    counts = set()
    for run in range(200):
        sample = sc.sample(np.random.default_rng([7, run]))
        n = int(sample["vehicles"])
        counts.add(n)
        assert 6 <= n <= 12 and f"x_v{n}" in sample and f"x_v{n + 1}" not in sample
        starts = sc.starts(sample)
        assert len(starts) == n + 1 and starts[0][:3] == ("ego", 1, 0.0)
        assert starts[0][3] <= 30.0
        assert len({(lane, round(x / c.slot_spacing)) for _, lane, x, _ in starts}) == n + 1
        for j in range(1, n + 1):
            assert 25.0 <= sample[f"speed_v{j}"] <= 33.0
            assert 1.0 <= sample[f"theta_v{j}"] <= 10.0
        rects = [car_corners(np.array([x, lane * 3.7]), np.array([1.0, 0.0]), 5.0, 2.0)
                 for _, lane, x, _ in starts]
        for (a, ra), (b, rb) in itertools.combinations(zip(starts, rects), 2):
            assert not rects_overlap(ra, rb)
            if a[1] == b[1]:  # one lane: at least 40 - 2 x 8 - 5 = 19 m bumper to bumper
                assert abs(a[2] - b[2]) - 5.0 >= 19.0 - 1e-9
                ahead, behind = (a, b) if a[2] > b[2] else (b, a)
                assert behind[3] <= ahead[3]  # nobody starts faster than the car ahead
    assert counts == set(range(6, 13))


def test_aggressive_drivers_keep_shorter_headways():
    sc = _scenario()
    assert sc.headway(1.0) == pytest.approx(1.8)
    assert sc.headway(10.0) == pytest.approx(0.8)
    assert sc.headway(5.5) == pytest.approx(1.3)


def test_idm_traffic_stays_in_the_box_and_changes_its_action_by_at_most_k1_dt():
    driver = IDMDriver(IDMParams(30.0, 1.5), lane=0, lane_width=3.7, occupy=2.55,
                       accel_max=3.0, jerk_limit=2.94, dt=0.5)
    stopped = _obs("b", 40.0, 0.2, 0.0)  # a car stopped ahead, in the lane
    cmds = [driver.step(0.0, _obs("a", 0.0, 0.0, 30.0), [stopped]).command[0]
            for _ in range(5)]
    assert cmds[0] == pytest.approx(-1.47)  # from rest of the action: one jerk step
    assert np.all(np.diff(cmds) >= -1.47 - 1e-9) and min(cmds) == pytest.approx(-3.0)
    # a car two lanes away is not followed
    free = IDMDriver(IDMParams(30.0, 1.5), lane=0, lane_width=3.7, occupy=2.55,
                     accel_max=3.0, jerk_limit=2.94, dt=0.5)
    assert free.step(0.0, _obs("a", 0.0, 0.0, 30.0), [_obs("b", 20.0, 7.4, 0.0)]).command[0] \
        == pytest.approx(0.0)


def test_gap_acceptance_looks_ahead_and_behind_now_and_after_the_change():
    me = Car("ego", 0.0, 3.7, 30.0, 5.0)
    rule = {"lead_headway": 1.0, "lag_headway": 1.0, "min_gap": 5.0, "horizon": 3.0}
    assert gap_acceptable(me, [], 0, 3.7, 2.55, **rule)
    assert gap_acceptable(me, [Car("a", 60.0, 0.0, 30.0, 5.0)], 0, 3.7, 2.55, **rule)
    assert not gap_acceptable(me, [Car("a", 30.0, 0.0, 30.0, 5.0)], 0, 3.7, 2.55, **rule)
    # behind: 45 m bumper gap now, but a follower 10 m/s faster closes it in 3 s
    assert not gap_acceptable(me, [Car("f", -50.0, 0.0, 40.0, 5.0)], 0, 3.7, 2.55, **rule)
    assert gap_acceptable(me, [Car("f", -50.0, 0.0, 30.0, 5.0)], 0, 3.7, 2.55, **rule)


def test_the_ego_changes_lanes_past_a_slow_leader_only_into_a_gap():
    c = _scenario().config
    me = Car("ego", 0.0, 3.7, 30.0, 5.0)
    slow = Car("s", 40.0, 3.7, 20.0, 5.0)
    pol = LaneChangingEgo(None, c)
    pol.decide(0.0, me, [slow])
    assert pol.target in (0, 2) and pol.origin == 1  # a free lane beside: change
    blocked = LaneChangingEgo(None, c)
    beside = [slow, Car("r", 2.0, 0.0, 30.0, 5.0), Car("l", -3.0, 7.4, 30.0, 5.0)]
    blocked.decide(0.0, me, beside)
    assert blocked.target == 1  # both neighbours' gaps taken: stay
    assert blocked.desired_speed(me, beside) < 30.0  # and slow down behind the leader
    # abandoned while the centre has not crossed the line and the gap closes
    pol.decide(0.5, Car("ego", 15.0, 3.0 if pol.target == 2 else 4.4, 30.0, 5.0),
               [slow, Car("x", 17.0, 3.7 * pol.target, 30.0, 5.0)])
    assert pol.target == 1 and pol.aborts == 1


def test_the_lane_choice_is_the_reference_and_speed_handed_to_the_planner():
    c = _scenario().config
    pol = LaneChangingEgo(None, c)
    ego, slow = _obs("ego", 0.0, 3.7, 30.0), _obs("s", 40.0, 3.7, 20.0)
    road, speed = pol.references(0.0, ego, [slow])
    assert pol.target in (0, 2)  # past the slow leader: the free lane beside
    assert road.offset == pytest.approx(3.7 * pol.target)  # the target lane's centre
    assert (float(road.left[0]), float(road.right[0])) == pytest.approx((12.95, 1.85))
    assert speed == pytest.approx(30.0 + 1.0 * pol._accel(Car("ego", 0.0, 3.7, 30.0, 5.0),
                                                          [Car("s", 40.0, 3.7, 20.0, 5.0)],
                                                          1))  # the slower of its two lanes
    assert speed < 30.0


def test_off_the_road_is_a_corner_past_an_edge():
    sc = _scenario()
    t = np.arange(11)
    inside = np.stack([30.0 * 0.5 * t, np.full(11, 11.1)], axis=1)  # the left lane's centre
    vel = np.tile([30.0, 0.0], (11, 1))
    m = sc.extra_metrics(_trace(inside, vel))
    assert m["off_road_s"] == 0.0 and m["edge_excess_m"] == 0.0
    assert m["lane_offset_max_m"] == pytest.approx(0.0) and m["lane_changes"] == 0.0
    over = inside + np.array([0.0, 1.0])  # the left side at 13.1 m, 0.15 m past the 12.95 m edge
    m = sc.extra_metrics(_trace(over, vel))
    assert m["off_road_s"] == pytest.approx(5.0) and m["edge_excess_m"] == pytest.approx(0.15)
    assert m["lane_offset_avg_m"] == pytest.approx(1.0)  # 1 m left of the left lane's centre
    assert math.isnan(m["front_gap_p10_m"])  # nobody ahead


def test_the_front_gap_is_the_bumper_gap_to_the_car_ahead_in_the_way():
    sc = _scenario()
    n1 = 11
    ego = np.stack([np.zeros(n1), np.full(n1, 3.7)], axis=1)
    vel = np.tile([30.0, 0.0], (n1, 1))
    lead = np.stack([np.linspace(30.0, 10.0, n1), np.full(n1, 3.7)], axis=1)  # 25 -> 5 m
    beside = np.stack([np.full(n1, 6.0), np.full(n1, 7.4)], axis=1)  # next lane: not ahead
    m = sc.extra_metrics(_trace(ego, vel, [lead, beside]))
    gaps = np.linspace(25.0, 5.0, n1)
    assert m["front_gap_min_m"] == pytest.approx(5.0)
    assert m["front_gap_p10_m"] == pytest.approx(float(np.percentile(gaps, 10)))
    assert m["front_gap_median_m"] == pytest.approx(15.0)


def test_a_short_pcpg_run_keeps_to_the_road_without_collision():
    sc = study_scenario("highway4", overrides={"scenario.duration": 3.0})
    sample = sc.sample(np.random.default_rng([100, 1]))
    trace, m = simulate(sc, sample, "pcpg")
    extra = sc.extra_metrics(trace)
    assert len(trace.decisions) == 6 and not m.collision
    assert extra["off_road_s"] == 0.0 and m.min_gap > 0.0
    # the ego planned with the max_players others nearest to it, as path agents
    assert all(len(d.prediction.ids) == 5 for d in trace.decisions)
    first = trace.positions[0]
    near = sorted(range(1, len(trace.ids)), key=lambda j: float(np.hypot(*(first[j] - first[0]))))
    assert set(trace.decisions[0].prediction.ids) == {"ego", *(trace.ids[j] for j in near[:4])}
