"""The corrector's tick bookkeeping, without a node: pairing by stamp, skipping, the
prediction timeout, and the dead-reckoned ego of a tick without its ego/odom."""

from __future__ import annotations

import math

import pytest

from pcpg_msgs_py.ticks import TickPairing, dead_reckon
from pcpg_msgs_py.types import Observation

S = 500_000_000  # one 0.5 s tick [ns]


def test_a_tick_is_answered_when_both_halves_came_in_either_order():
    p: TickPairing[str, str] = TickPairing()
    assert p.add_snapshot(0, "s0", now=0.0) and p.complete() == []
    assert p.add_prediction(0, "p0") and p.complete() == [0]
    assert p.take(0) == ("s0", "p0", [])
    assert p.add_prediction(S, "p1") and p.complete() == []
    assert p.add_snapshot(S, "s1", now=1.0) and p.take(S) == ("s1", "p1", [])
    assert p.last == S and p.skipped == 0 and not p.snapshots and not p.predictions


def test_answering_a_tick_skips_the_older_halves_and_later_ones_are_ignored():
    p: TickPairing[str, str] = TickPairing()
    p.add_snapshot(0, "s0", now=0.0)  # its prediction never comes
    p.add_prediction(S, "p1")  # its snapshot never comes
    p.add_snapshot(2 * S, "s2", now=0.1)
    p.add_prediction(2 * S, "p2")
    assert p.complete() == [2 * S]
    assert p.take(2 * S) == ("s2", "p2", [0, S])
    assert p.skipped == 2
    assert not p.add_prediction(0, "late") and not p.add_snapshot(S, "late", now=0.2)
    assert p.done(S) and p.done(2 * S) and not p.done(3 * S)
    assert not p.snapshots and not p.predictions


def test_at_most_max_pending_of_each_wait_the_newest_kept():
    p: TickPairing[int, int] = TickPairing(max_pending=3)
    for k in range(5):
        p.add_snapshot(k * S, k, now=0.0)
    assert sorted(p.snapshots) == [2 * S, 3 * S, 4 * S]


def test_the_oldest_snapshot_is_overdue_after_the_timeout_of_its_arrival():
    p: TickPairing[str, str] = TickPairing()
    p.add_snapshot(S, "s1", now=10.0)
    p.add_snapshot(2 * S, "s2", now=10.4)
    assert p.overdue(now=10.9, timeout=1.0) is None
    assert p.overdue(now=11.0, timeout=1.0) == S
    assert p.close(S) == [] and p.last == S
    assert p.overdue(now=11.3, timeout=1.0) is None
    assert p.overdue(now=11.4, timeout=1.0) == 2 * S
    assert TickPairing().overdue(now=1e9, timeout=0.0) is None


def ego(velocity=(0.0, 5.0)) -> Observation:
    return Observation("ego", 1.0, (2.0, 10.0), velocity, yaw=math.pi / 2, length=5.0)


def test_dead_reckoning_moves_the_ego_on_under_the_last_command():
    got = dead_reckon(ego(), (0.0, -2.0), 1.5)
    assert got.stamp == 1.5 and got.velocity == (0.0, 4.0)
    assert got.position == (2.0, 10.0 + 0.5 * (5.0 + 4.0) * 0.5)
    assert (got.agent_id, got.yaw, got.length) == ("ego", math.pi / 2, 5.0)


def test_a_brake_stops_the_dead_reckoned_ego_instead_of_reversing_it():
    got = dead_reckon(ego((3.0, 4.0)), (-1.8, -2.4), 4.0)  # stops after 5/3 = 1.67 s
    assert got.velocity == (0.0, 0.0)
    travelled = math.hypot(got.position[0] - 2.0, got.position[1] - 10.0)
    assert travelled == pytest.approx(5.0**2 / (2 * 3.0))
    assert (got.position[0] - 2.0) / travelled == pytest.approx(0.6)  # along v
