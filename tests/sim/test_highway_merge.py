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
