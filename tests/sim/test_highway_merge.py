"""The highway merge (the paper's third scenario): a handful of seeded runs of pcpg merge
before the lane ends with no collision, and the merge policy's parts on hand-made
traffic. Seed 7 is neither the calibration seed (100) nor the reported one (0)."""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_sim.cli import main
from pcpg_sim.core.runner import simulate
from pcpg_sim.core.scenarios.highway_merge import MergingEgo
from pcpg_sim.core.study import study_scenario

SEED = 7


@pytest.fixture(scope="module")
def scenario():
    return study_scenario("highway_merge")


@pytest.mark.parametrize("run", [0, 1, 2])
def test_pcpg_merges_before_the_lane_end_without_collision(scenario, run):
    sample = scenario.sample(np.random.default_rng([SEED, run]))
    trace, metrics = simulate(scenario, sample, "pcpg")
    extra = scenario.extra_metrics(trace)
    assert not metrics.collision and not extra["box_collision"]
    assert extra["merged"]
    # the merge step's centre is in the main lane before the lane end, in metres
    k = int(round(extra["merge_time"] / trace.dt))
    x, y = trace.positions[k, 0] * np.array([scenario.config.longitudinal_scale, 1.0])
    assert abs(y) <= 0.5 * scenario.config.lane_width and x <= scenario.config.lane_end
    assert metrics.min_distance == extra["min_gap_m"] > 0.0
    assert 0.0 <= metrics.heading_dev_avg_deg < 10.0
    assert metrics.unsafe_ticks == 0


def test_the_samples_hold_3_to_6_vehicles_behind_one_another(scenario):
    c = scenario.config
    counts = set()
    for run in range(40):
        s = scenario.sample(np.random.default_rng([SEED, run]))
        n = int(s["vehicles"])
        counts.add(n)
        xs = [s[f"s_v{j}"] for j in range(1, n + 1)]
        gaps = -np.diff(xs) - 4.4
        assert np.all(gaps >= c.gap_min) and np.all(gaps <= c.gap_max)
        assert c.lead_min <= xs[0] <= c.lead_max
        assert all(c.theta_min <= s[f"theta_v{j}"] <= c.theta_max for j in range(1, n + 1))
    assert counts == {3, 4, 5, 6}


def test_lining_up_aims_at_the_gap_reached_first_and_drops_back_once_committed(scenario):
    c = scenario.config
    ego = MergingEgo(inner=None, config=c)
    # a 35.6 m gap between a (40 m) and b (0 m), both at 15 m/s; c 10 m behind b
    lane = [("a", 40.0, 15.0), ("b", 0.0, 15.0), ("c", -14.4, 15.0)]
    speed = ego.line_up(10.0, lane)
    assert ego.target == ("a", "b")
    assert speed == pytest.approx(15.0 + (20.0 - 10.0) / c.line_up_time)
    # the gap closes to 16 m (< line_up_keep): committed, the ego drops back behind c
    ego.committed = True
    lane = [("a", 20.4, 15.0), ("b", 0.0, 15.0), ("c", -14.4, 15.0)]
    speed = ego.line_up(10.0, lane)
    assert ego.target == ("c", "")
    behind_c = -14.4 - 0.5 * (c.line_up_gap + 4.4)  # the open road's middle behind c
    assert speed == pytest.approx(15.0 + (behind_c - 10.0) / c.line_up_time)
    assert c.line_up_speed_min <= speed < 15.0


def test_the_ego_races_only_for_a_gap_ahead_it_reaches_before_the_stop_line(scenario):
    """ahead_target: a first car 10 m ahead at 15.5 m/s, four more 20 m apart behind it
    (15.6 m gaps, none to line up with): the open road ahead's point is line_up_gap
    beyond its front, 38.4 m ahead, which at 20 m/s the ego meets at 170.7 m, past the
    119.9 m from which it could no longer keep 15.5 m/s and stop at the stop line; so it
    drops back behind the last car at once. Without it the ego raced for the open road
    ahead (the 9.8 m point, 24.2 m ahead) and gave it up only at the speed cap."""
    import dataclasses

    c = scenario.config
    lane = [("a", 10.0, 15.5)] + [(f"b{j}", -20.0 * j + 10.0, 15.0) for j in range(1, 5)]
    ego = MergingEgo(inner=None, config=c)
    assert ego.reachable(0.0, 20.0, 15.5) and ego.reachable(0.0, -5.0, 15.0)
    assert not ego.reachable(0.0, 38.4, 15.5) and not ego.reachable(0.0, 5.0, 20.0)
    limit = c.lane_end - c.end_margin - 15.5**2 / (2.0 * c.stop_decel)
    assert limit == pytest.approx(119.94, abs=0.01)
    meet = c.line_up_speed_max * 38.4 / (c.line_up_speed_max - 15.5)
    assert meet == pytest.approx(170.67, abs=0.01)
    assert meet > limit
    speed = ego.line_up(0.0, lane)
    assert ego.target == ("b4", "")
    assert speed == pytest.approx(c.line_up_speed_min)  # 84.2 m ahead of its point
    old = MergingEgo(inner=None, config=dataclasses.replace(c, ahead_target=False))
    speed = old.line_up(0.0, lane)
    assert old.target == ("", "a")
    assert speed == pytest.approx(min(15.5 + 24.2 / c.line_up_time, c.line_up_speed_max))
    # once ahead of the first car the open road ahead is given up only when the ego no
    # longer meets the point where the gap rule accepts (bumper 0.5 s x 15.5 m/s ahead
    # of it) before 119.9 m: at 95 m with the car 8 m behind it meets it at 113.4 m
    ego.target = ("", "a")
    assert not ego._out_of_reach(95.0, 0.0, 20.0, [("a", 87.0, 15.5)])
    assert ego._out_of_reach(110.0, 30.0, 0.0, [("a", 102.0, 15.5)])  # at 128.4 m


def test_an_ego_beside_the_first_car_drops_back_and_merges_on_calibration_run_47():
    """Seed 101's run 47 (a calibration run, never reported): the first car 6.4 m ahead
    at 15.5 m/s, five behind it in 8-40 m gaps. Without ahead_target the ego raced for
    the open road ahead, gave it up at 110 m, reached the stop line slow with the
    platoon passing and stopped past the lane end (23 steps off the road, no merge);
    with it, it drops back at once and merges behind the fourth car at 11.5 s."""
    import dataclasses

    sc = study_scenario("highway_merge")
    sample = sc.sample(np.random.default_rng([101, 47]))
    assert sample["s_v1"] == pytest.approx(6.41, abs=0.01)
    for ahead, merged, merge_time, off in ((True, True, 11.5, 0), (False, False, None, 23)):
        run = dataclasses.replace(sc, config=dataclasses.replace(sc.config,
                                                                 ahead_target=ahead))
        trace, metrics = simulate(run, sample, "pcpg",
                                  noise_rng=np.random.default_rng([101, 47, 1]))
        extra = run.extra_metrics(trace)
        assert extra["merged"] is merged and extra["off_road_steps"] == off, ahead
        assert not metrics.collision and not extra["box_collision"]
        if merge_time is not None:
            assert extra["merge_time"] == merge_time
            assert extra["min_gap_m"] > 13.0  # 13.48 m measured


def test_the_command_line_takes_the_hyphenated_name(capsys):
    assert main(["params", "highway-merge"]) == 0
    out = capsys.readouterr().out
    assert "line_up_gap" in out and "accept_lead_headway" in out


def test_the_speed_cap_stops_an_ego_without_a_gap_at_the_stop_line(scenario):
    c = scenario.config
    ego = MergingEgo(inner=None, config=c)
    stop = c.lane_end - c.end_margin
    assert ego.speed_cap(0.0, 2.2) == pytest.approx(np.sqrt(2.0 * c.stop_decel * stop))
    assert ego.speed_cap(stop, 2.2) == 0.0 and ego.speed_cap(stop + 5.0, 2.2) == 0.0
    ego.committed = True  # committed, it may run on until its front reaches the lane end
    assert ego.speed_cap(stop, 2.2) == pytest.approx(
        np.sqrt(2.0 * c.stop_decel * (c.end_margin - 2.2)))


def test_a_closing_gap_is_abandoned_and_there_is_no_forced_merge(scenario):
    c = scenario.config
    halves = {"a": 2.2, "b": 2.2}
    ego = MergingEgo(inner=None, config=c)
    # near the lane end with a car beside: no gap, no commitment (it waits instead)
    ego._decide(10.0, c.lane_end - c.end_margin - 1.0, 2.0, 2.2,
                [("a", c.lane_end - 20.0, 15.0)], halves)
    assert not ego.committed
    # committed, a follower 5.6 m behind closes at 5 m/s: under abort_gap within 1.5 s
    ego.committed, ego.commit_reason = True, "gap accepted"
    lane = [("a", 130.0, 15.0), ("b", 90.0, 15.0)]
    ego._decide(11.0, 100.0, 10.0, 2.2, lane, halves)
    assert not ego.committed and ego.aborts == 1 and ego.commit_reason == "gap abandoned"
    assert ego.target is None
    # at the limit a commitment holds
    ego.committed, ego.aborts = True, c.merge_abort_limit
    ego._decide(11.5, 100.0, 10.0, 2.2, lane, halves)
    assert ego.committed
    # a stopped ego at the stop line takes the open road behind the last car
    ego = MergingEgo(inner=None, config=c)
    ego._decide(20.0, c.lane_end - c.end_margin, 0.0, 2.2,
                [("a", c.lane_end - c.end_margin + 10.0, 15.0)], halves)
    assert ego.committed and ego.commit_reason == "gap accepted after waiting"


def test_a_stopped_ego_pulls_away_in_the_gap_rule():
    """gap_rule's accel: an ego at rest speeds up during the lane change, so the gap it
    needs ahead of a 15 m/s car is 43.5 m at 2 m/s^2 (45 m closed, 9 m travelled, 7.5 m
    headway), not the 52.5 m of an ego that stays at rest; accel 0 is the NGSIM rule."""
    from pcpg_sim.core.merge import gap_rule

    def check(gap: float, accel: float):
        # the ego's rear bumper `gap` ahead of the follower's front bumper, nobody ahead
        lane = [(-(gap + 4.4), 15.0, 2.2)]
        return gap_rule(0.0, 0.0, 2.2, lane, lead_headway=0.5, lag_headway=0.5, tau=3.0,
                        time_left=10.0, accel=accel)

    for accel, need in ((0.0, 52.5), (2.0, 43.5)):
        assert check(need + 0.05, accel).acceptable
        assert not check(need - 0.05, accel).acceptable
    g = check(43.5, 2.0)
    assert g.lag_gap == pytest.approx(7.5) and g.lag_needed == pytest.approx(7.5)
    # the speed-up stops at the follower's speed: 14 m/s, 1 s short of it at 2 m/s^2
    lane = [(-50.0, 15.0, 2.2)]
    g = gap_rule(0.0, 13.0, 2.2, lane, lead_headway=0.5, lag_headway=0.5, tau=3.0,
                 time_left=10.0, accel=2.0)
    travel = 13.0 + 1.0 + 15.0 * 2.0  # 1 s from 13 to 15 m/s, then 2 s at 15
    assert g.lag_gap == pytest.approx(min(50.0 - 4.4, 50.0 - 4.4 + travel - 45.0))
    # a car ahead: the ego's faster end speed asks the lead headway at 15 m/s
    lane = [(30.0, 15.0, 2.2), (-50.0, 15.0, 2.2)]
    g = gap_rule(0.0, 0.0, 2.2, lane, lead_headway=0.5, lag_headway=0.5, tau=3.0,
                 time_left=10.0, accel=2.0)
    assert g.lead_needed == pytest.approx(0.5 * 6.0)
    assert g.lead_gap == pytest.approx(30.0 - 4.4)
    # no car behind: the ego keeps its speed (nothing to match)
    g = gap_rule(0.0, 0.0, 2.2, lane[:1], lead_headway=0.5, lag_headway=0.5, tau=3.0,
                 time_left=10.0, accel=2.0)
    assert g.lead_needed == 0.0


def test_a_merged_ego_speeds_up_to_a_faster_follower(scenario):
    c = scenario.config
    ego = MergingEgo(inner=None, config=c)
    assert ego.flow_speed(100.0, 2.2, []) == c.ego_speed
    # a 17 m/s car 20 m behind (bumper to bumper): the ego takes its speed
    assert ego.flow_speed(100.0, 2.2, [(100.0 - 24.4, 17.0, 2.2)]) == 17.0
    # beyond follow_range, or slower: ego_speed
    far = 100.0 - 4.4 - c.follow_range - 1.0
    assert ego.flow_speed(100.0, 2.2, [(far, 17.0, 2.2)]) == c.ego_speed
    assert ego.flow_speed(100.0, 2.2, [(80.0, 12.0, 2.2)]) == c.ego_speed
    # at most line_up_speed_max; a faster car ahead does not count
    assert ego.flow_speed(100.0, 2.2, [(90.0, 30.0, 2.2)]) == c.line_up_speed_max
    assert ego.flow_speed(100.0, 2.2, [(120.0, 19.0, 2.2)]) == c.ego_speed
    # a slower car ahead within follow_range sets the speed, even with a faster
    # follower (the ego follows rather than passes on the right); beyond it, not
    assert ego.flow_speed(100.0, 2.2, [(120.0, 12.5, 2.2)]) == 12.5
    assert ego.flow_speed(100.0, 2.2, [(120.0, 12.5, 2.2), (80.0, 17.0, 2.2)]) == 12.5
    assert ego.flow_speed(100.0, 2.2, [(100.0 + 4.4 + c.follow_range + 1.0, 12.5, 2.2)]) \
        == c.ego_speed


def test_a_gap_is_abandoned_only_while_the_ego_can_stop_at_the_stop_line(scenario):
    c = scenario.config
    stop = c.lane_end - c.end_margin
    ego = MergingEgo(inner=None, config=c)
    v = 10.0  # stops in 25 m at 2 m/s^2
    assert ego.can_stop(stop - 25.0, v) and not ego.can_stop(stop - 24.0, v)
    assert ego.can_stop(stop, 0.0) and not ego.can_stop(stop + 1.0, 0.5)
    # a closing follower, as in test_a_closing_gap_is_abandoned...: past the point
    # where it could stop, the commitment holds (seed 100's run 23 went back to the
    # merge lane at 194 m, 11 m/s, and ran past the lane end)
    halves = {"a": 2.2, "b": 2.2}
    for s_e, kept in ((stop - 25.0, False), (stop - 24.0, True)):
        ego = MergingEgo(inner=None, config=c)
        ego.committed = True
        lane = [("a", s_e + 30.0, 15.0), ("b", s_e - 10.0, 15.0)]
        ego._decide(11.0, s_e, v, 2.2, lane, halves)
        assert ego.committed is kept


class _Recorder:
    """A stand-in planner that records the desired speeds it is given."""

    method = "pg"

    def __init__(self):
        self.speeds = []

    def set_desired_speed(self, v):
        self.speeds.append(v)

    def step(self, stamp, me, others, **kw):
        return others


def test_a_main_lane_driver_follows_the_slower_car_ahead(scenario):
    from pcpg_planner.core.planner import Observation
    from pcpg_sim.core.scenarios.highway_merge import Attending

    c = scenario.config
    k = c.longitudinal_scale

    def obs(i, s, d, v):  # on the road [m, m/s] -> the planning frame
        return Observation(id=i, position=np.array([s / k, d]),
                           velocity=np.array([v / k, 0.0]), length=4.4, width=1.8)

    rec = _Recorder()
    driver = Attending(rec, c, desired_speed=17.0)
    me = obs("v2", 0.0, 0.0, 16.0)
    # a 12 m/s car 20 m ahead (bumper to bumper) in the lane: 12 m/s
    driver.step(0.0, me, [obs("v1", 24.4, 0.0, 12.0)])
    # the merged ego counts once its centre is in the lane, not from the merge lane
    driver.step(0.5, me, [obs("ego", 24.4, -1.0, 11.0)])
    driver.step(1.0, me, [obs("ego", 24.4, -c.lane_width, 11.0)])
    # beyond follow_range or faster: its own 17 m/s
    driver.step(1.5, me, [obs("v1", 4.4 + c.follow_range + 1.0, 0.0, 12.0)])
    driver.step(2.0, me, [obs("v1", 24.4, 0.0, 19.0)])
    assert np.allclose(np.array(rec.speeds) * k, [12.0, 11.0, 17.0, 17.0, 17.0])


def test_a_slow_platoon_lengthens_the_run(scenario):
    c, dt = scenario.config, scenario.planner_config.dt
    sample = {"vehicles": 2.0, "s_v1": 0.0, "speed_v1": 15.0, "s_v2": -30.0, "speed_v2": 15.0}
    assert scenario.run_steps(sample) == scenario.steps  # it passed long before 22 s
    # the last car 232 m behind at 12 m/s: its rear passes the stop line at 34.7 s
    sample.update({"s_v2": -232.0, "speed_v2": 12.0})
    stop = c.lane_end - c.end_margin
    want = (stop + 232.0 + 4.4) / 12.0 + c.pass_margin
    assert scenario.run_steps(sample) == int(np.ceil(want / dt)) > scenario.steps
    # a faster last car follows the slower one ahead: it passes at 12 m/s, not 16 m/s
    sample.update({"speed_v1": 12.0, "speed_v2": 16.0})
    assert scenario.run_steps(sample) == int(np.ceil(want / dt))
