"""The time line of a rate replay (ROS-free): which time an input carries, when the nodes
decide, and what a log whose time goes back or jumps gives (notes, not a crash)."""

from __future__ import annotations

import itertools

import pytest

from pcpg_sim.replay.timing import JUMP, Feed, rate_schedule, time_axis

MS = 1_000_000


def ego(t_ms: float, log_ms: float | None = None) -> Feed:
    return Feed(round((t_ms if log_ms is None else log_ms) * MS), round(t_ms * MS), "ego", True)


def agent(t_ms: float, log_ms: float | None = None, name: str = "a") -> Feed:
    return Feed(round((t_ms if log_ms is None else log_ms) * MS), round(t_ms * MS),
                f"agents {name}", False)


def test_the_axis_is_the_header_stamps_when_every_input_has_one_else_the_log_times():
    stamped = [ego(10, 12), agent(7, 50)]
    assert time_axis(stamped)[:2] == ("header", [10 * MS, 7 * MS])
    first_tick = [ego(0, 2), agent(0, 3), ego(500, 502)]  # a sim-time log starts at 0
    assert time_axis(first_tick)[:2] == ("header", [0, 0, 500 * MS])
    unstamped = [ego(10, 12), Feed(2 * MS, 0, "agents a", False),
                 Feed(50 * MS, 0, "agents a", False)]
    source, times, why = time_axis(unstamped)
    assert (source, times) == ("log", [12 * MS, 2 * MS, 50 * MS])
    assert why == "agents a stamped 0 more than once: not stamped"
    assert time_axis(stamped, "log")[:2] == ("log", [12 * MS, 50 * MS])
    with pytest.raises(ValueError, match="agents a stamped 0 more than once"):
        time_axis(unstamped, "header")
    with pytest.raises(ValueError, match="Unknown time source 'wall'"):
        time_axis(stamped, "wall")


def test_decisions_are_the_multiples_of_the_period_from_the_first_ego_on():
    # ego at 50 Hz from 13 ms, a tracker at 10 Hz stamped 37 ms later, logged 45 ms late
    feed = sorted([ego(13 + 20 * k, 15 + 20 * k) for k in range(25)]
                  + [agent(50 + 100 * k, 95 + 100 * k) for k in range(5)],
                  key=lambda f: f.log_ns)
    schedule = rate_schedule(feed, 10.0)
    assert schedule.source == "header"
    assert schedule.decisions == [100 * MS * k for k in range(1, 5)]  # 0.1 .. 0.4 s
    for t in schedule.decisions:  # right before the first input (in log order) newer than t
        first_newer = next(i for i, f in enumerate(feed) if f.header_ns > t)
        at = schedule.events.index(("decide", t))
        assert [i for kind, i in schedule.events[:at] if kind == "input"] \
            == list(range(first_newer))
        # so the tracker's message stamped t - 50 ms (logged at t - 5 ms) is in, the ego's
        # stamped t + 13 ms is the one that triggers it, and nothing stamped later is in
        fed = feed[:first_newer]
        assert round(t / MS) - 50 in [round(f.header_ns / MS) for f in fed if not f.ego]
        assert feed[first_newer].ego and feed[first_newer].header_ns == t + 13 * MS
    assert len(schedule.events) == len(feed) + 4


def test_a_step_back_within_the_jump_is_fed_and_counted_not_a_jump():
    feed = [ego(0), ego(20), agent(30), agent(25), ego(40)]
    schedule = rate_schedule(feed, 50.0)
    assert [k for k, _ in schedule.events].count("jump") == 0
    assert schedule.decisions == [0, 20 * MS, 40 * MS]
    assert any("1 input(s) are stamped at or before the previous one" in n
               for n in schedule.notes)


@pytest.mark.parametrize("step_s", [-5.0, 30.0, 1e9])
def test_a_jump_back_or_forth_restarts_the_decisions_with_a_note(step_s):
    step = round(step_s * 1e3)
    before = [ego(20 * k) for k in range(10)]  # 0 .. 180 ms
    base = 180 + step + (0 if step > 0 else 1000)  # a looped log goes back 5 s from 1.18 s
    before += [ego(200 + 20 * k) for k in range(50)] if step < 0 else []
    after = [ego(base + 20 * k + 7) for k in range(10)]
    schedule = rate_schedule([*before, *after], 10.0)
    jumps = [t for k, t in schedule.events if k == "jump"]
    assert jumps == [after[0].header_ns]
    way = "back" if step < 0 else "forward"
    assert sum(f"jumps {way} by" in n for n in schedule.notes) == 1
    # no decision in the gap; after it, from the first ego message on, on the grid
    first_after = -(-after[0].header_ns // (100 * MS)) * 100 * MS
    later = [t for t in schedule.decisions if schedule.events.index(("decide", t))
             > schedule.events.index(("jump", jumps[0]))]
    assert later and later[0] == first_after
    assert all(b - a == 100 * MS for a, b in itertools.pairwise(later))
    assert len(schedule.decisions) <= 2 + (len(before) + len(after)) // 5  # bounded by the inputs


def test_no_ego_no_decision_and_bad_rates_are_refused():
    schedule = rate_schedule([agent(0), agent(100)], 10.0)
    assert schedule.decisions == [] and any("No decision" in n for n in schedule.notes)
    for bad in (0.0, -1.0, float("nan"), float("inf"), 5000.0):
        with pytest.raises(ValueError, match="rate_hz must be in"):
            rate_schedule([ego(0)], bad)



def test_the_replay_jumps_where_the_nodes_do():
    from pcpg_planner.nodes.params import TIMING_PARAMS

    (threshold,) = [p.info.default for p in TIMING_PARAMS if p.info.name == "jump_threshold"]
    assert threshold == JUMP
