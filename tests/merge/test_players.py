"""The TTC player-selection rule |T_j1 - T_1j| <= dT on hand-made cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pcpg_planner.core.errors import PCPGError
from pcpg_planner.core.players import Candidate, conflict_times, select_players

A = np.array


def test_crossing_paths_times_to_the_intersection():
    # ego along +x from (0,0) at 10 m/s; j along -y from (50, 30) at 15 m/s:
    # conflict point (50, 0): ego needs 5 s, j needs 2 s
    t1, tj = conflict_times(A([0.0, 0.0]), A([10.0, 0.0]), A([50.0, 30.0]), A([0.0, -15.0]))
    assert t1 == pytest.approx(5.0)
    assert tj == pytest.approx(2.0)


def test_conflict_point_behind_a_vehicle_means_no_conflict():
    # j has already passed the crossing point (it is below the ego's line, moving away)
    t1, tj = conflict_times(A([0.0, 0.0]), A([10.0, 0.0]), A([50.0, -5.0]), A([0.0, -15.0]))
    assert math.isinf(t1) and math.isinf(tj)


def test_same_lane_leader_and_follower_give_the_time_headway():
    ego_p, ego_v = A([0.0, 0.0]), A([15.0, 0.0])
    t1, tj = conflict_times(ego_p, ego_v, A([30.0, 0.5]), A([14.0, 0.0]))
    assert (t1, tj) == (pytest.approx(2.0), 0.0)  # ego needs 30 m / 15 m/s to j's spot
    t1, tj = conflict_times(ego_p, ego_v, A([-20.0, -0.3]), A([10.0, 0.0]))
    assert (t1, tj) == (0.0, pytest.approx(2.0))  # j needs 20 m / 10 m/s to the ego's spot


def test_next_lane_and_oncoming_parallel_paths_do_not_conflict():
    ego_p, ego_v = A([0.0, 0.0]), A([15.0, 0.0])
    assert all(math.isinf(t) for t in conflict_times(ego_p, ego_v, A([5.0, 3.7]),
                                                     A([15.0, 0.0])))
    assert all(math.isinf(t) for t in conflict_times(ego_p, ego_v, A([40.0, 0.0]),
                                                     A([-15.0, 0.0])))


def test_selection_rule_threshold_order_and_cap():
    ego = [(A([0.0, 0.0]), A([15.0, 0.0]))]
    others = [
        Candidate("lead_close", A([15.0, 0.0]), A([15.0, 0.0])),   # headway 1 s
        Candidate("lead_far", A([75.0, 0.0]), A([15.0, 0.0])),     # headway 5 s
        Candidate("beside", A([0.0, 3.7]), A([15.0, 0.0])),        # next lane: no conflict
        Candidate("follower", A([-22.5, 0.0]), A([15.0, 0.0])),    # 1.5 s behind
        Candidate("crossing", A([30.0, 20.0]), A([0.0, -10.0])),   # 2 s vs 2 s: 0 s
    ]
    picks = select_players(ego, others, delta_t=3.0, max_players=10)
    assert [p.id for p in picks] == ["crossing", "lead_close", "follower"]
    assert [p.difference for p in picks] == pytest.approx([0.0, 1.0, 1.5])
    capped = select_players(ego, others, delta_t=3.0, max_players=2)
    assert [p.id for p in capped] == ["crossing", "lead_close"]
    assert select_players(ego, others, delta_t=0.5, max_players=10)[0].id == "crossing"
    assert len(select_players(ego, others, delta_t=0.5, max_players=10)) == 1
    near = select_players(ego, others, delta_t=3.0, max_players=10, max_range=20.0)
    assert [p.id for p in near] == ["lead_close"]


def test_second_ego_path_on_the_target_lane_selects_the_car_beside():
    # a merger in the auxiliary lane at y=-3.7; its path projected onto lane 5 (y=0)
    here = (A([0.0, -3.7]), A([15.0, 0.0]))
    target = (A([0.0, 0.0]), A([15.0, 0.0]))
    beside = [Candidate("lane5", A([2.0, 0.0]), A([14.0, 0.0]))]
    assert select_players([here], beside, delta_t=3.0, max_players=4) == []
    picks = select_players([here, target], beside, delta_t=3.0, max_players=4)
    assert [p.id for p in picks] == ["lane5"]
    assert picks[0].difference == pytest.approx(2.0 / 15.0)


def test_bad_arguments_raise():
    with pytest.raises(PCPGError, match="at least one ego path"):
        select_players([], [], delta_t=1.0, max_players=1)
    with pytest.raises(PCPGError, match="must be >= 0"):
        select_players([(A([0.0, 0.0]), A([1.0, 0.0]))], [], delta_t=-1.0, max_players=1)
