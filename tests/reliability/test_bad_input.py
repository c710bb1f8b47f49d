"""Bad input sent over real topics into running predictor + corrector nodes.

For each class: the stated rule (dropped or repaired), the corrector's DiagnosticStatus
naming the reason with its counter, a valid command for the tick (for a tick without its
ego, the brake from the dead-reckoned ego state), and the nodes still answering afterwards.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from pcpg_msgs_py import seconds_to_ns

from .conftest import odom

pytestmark = pytest.mark.ros

AMAX = 3.0  # PlannerConfig().accel_max [m/s^2]


def valid(cmd) -> bool:
    return all(math.isfinite(c) and abs(c) <= AMAX + 1e-9 for c in cmd)


def still_up(g, k: float) -> None:
    """The next normal ticks are answered without fallback; by the second one, an agent
    that was dropped is back (one that returns after its snapshot went out without it is
    expected from the next tick on: the assembler's rule)."""
    for j in (k, k + 1):
        cmd, (level, _, values) = g.tick(j)
        assert valid(cmd)
        assert level in ("OK", "WARN") and values["fallback"] == ""
    assert values["players"] == "2"


@pytest.mark.parametrize(("reason", "position", "velocity"), [
    ("non_finite", (math.nan, 50.0), (0.0, -5.0)),
    ("non_finite", (0.5, 50.0), (0.0, math.inf)),
    ("absurd_position", (0.5, 1e9), (0.0, -5.0)),
    ("absurd_speed", (0.5, 50.0), (0.0, -1e4)),
])
def test_a_bad_agent_value_is_dropped_named_and_counted(graph_factory, reason, position,
                                                        velocity):
    """Rule: an agent message with a non-finite or absurd value is dropped; the tick is
    planned without that agent (after the snapshot grace) and the status says why."""
    g = graph_factory()
    g.tick(0)
    g.tick(1)
    cmd, (level, text, values) = g.tick(2, others={"v2": (position, velocity)})
    assert valid(cmd)
    assert level == "WARN" and f"dropped input: {reason} x1" in text
    assert values[f"dropped.{reason}"] == "1" and values["players"] == "1"
    assert reason in g.predictor_status(g.stamp(2))[1]  # the predictor says so too
    still_up(g, 3)


def test_empty_id_is_dropped_and_the_tick_goes_on(graph_factory):
    g = graph_factory()
    g.tick(0)
    cmd, (level, text, values) = g.tick(1, extra=[odom("", g.stamp(1), (3.0, 30.0),
                                                       (0.0, -5.0))])
    assert valid(cmd) and values["players"] == "2"
    assert level == "WARN" and "empty_id x1" in text and values["dropped.empty_id"] == "1"
    still_up(g, 2)


@pytest.mark.parametrize("agent_id", ["x" * 10_000, "v2 ", "car\n7"])
def test_an_id_beyond_the_limit_is_dropped_and_the_tick_goes_on(graph_factory, agent_id):
    """Rule: an id longer than 64 characters, or with a character outside letters,
    digits and _ - . /, is dropped as bad_id; its tick is planned without it, in time
    (no prediction_timeout fallback, as a 10 000-character id once caused)."""
    g = graph_factory()
    g.tick(0)
    cmd, (level, text, values) = g.tick(1, extra=[odom(agent_id, g.stamp(1), (3.0, 30.0),
                                                       (0.0, -5.0))])
    assert valid(cmd) and values["players"] == "2" and values["fallback"] == ""
    assert level == "WARN" and "bad_id x1" in text and values["dropped.bad_id"] == "1"
    assert len(text) < 200  # the id is not echoed into the status
    still_up(g, 2)


def test_duplicate_id_keeps_the_last_message(graph_factory):
    """Rule: two agents with one id in one snapshot: the last one is kept, counted."""
    g = graph_factory()
    g.tick(0)
    first = odom("v2", g.stamp(1), (0.5, 55.0), (0.0, -5.0))
    cmd, (_, text, values) = g.tick(1, others={"v2": ((-4.0, 40.0), (0.0, -5.0))},
                                    extra=[first])
    assert valid(cmd) and values["players"] == "2"
    assert "duplicate_id x1" in text and values["dropped.duplicate_id"] == "1"
    pred = g.predictions[seconds_to_ns(g.stamp(1))]
    # the kept v2 is the later message (at x = -4 m, not 0.5 m): its step-1 state
    assert pred.positions[0][1][0] == pytest.approx(-4.0, abs=0.5)
    still_up(g, 2)


def test_a_stamp_that_goes_back_or_repeats_is_dropped(graph_factory):
    g = graph_factory()
    for k in range(3):
        g.tick(k)
    answered = dict(g.commands)
    g.tick(2, wait=False)  # a repeat of tick 2
    g.tick(1, wait=False)  # backwards
    cmd, (level, text, values) = g.tick(3)
    assert valid(cmd)
    assert values["dropped.stale_stamp"] == "4"  # 2 messages (ego + v2) each, both dropped
    assert "stale_stamp x4" in text and level == "WARN"
    assert {k: v for k, v in g.commands.items() if k in answered} == answered  # not re-answered
    assert len(g.commands) == 4
    still_up(g, 4)


def test_missing_ego_is_answered_with_the_brake_and_the_next_tick_is_normal(graph_factory):
    """Rule: a tick whose agents come without ego/odom cannot be planned; once the ego is
    ``ego_timeout`` (0.5 s) overdue its agents are dropped as missing_ego and the corrector
    answers the tick with the braking fallback on the ego state dead-reckoned from the
    last tick (ego at 5 m/s north, command ~0: brake at accel_max), ERROR, counted; two
    such ticks in a row are both answered; the next tick with its ego is normal again."""
    g = graph_factory()
    g.tick(0)
    g.tick(1)
    sent = time.monotonic()
    cmd, (level, text, values) = g.tick(2, ego=False)
    waited = time.monotonic() - sent
    assert 0.5 <= waited < 0.5 + 1.0, waited  # ego_timeout, then at once
    np.testing.assert_allclose(cmd, (0.0, -AMAX), atol=1e-2)
    assert level == "ERROR" and "missing ego/odom" in text and "dead-reckoned" in text
    assert values["missing_ego_ticks"] == "1" and values["dropped.missing_ego"] == "1"
    assert values["fallbacks"] == "1" and "missing_ego x1" in text
    assert seconds_to_ns(g.stamp(2)) not in g.pstatus  # the predictor did not plan it
    cmd, (level, text, values) = g.tick(3, ego=False)  # again: braking on from t=2
    assert level == "ERROR" and values["missing_ego_ticks"] == "2" and valid(cmd)
    np.testing.assert_allclose(cmd, (0.0, -AMAX), atol=1e-2)  # 5 - 3*0.5 = 3.5 m/s left
    cmd, (level, text, values) = g.tick(4)
    assert valid(cmd) and values["fallback"] == "" and level in ("OK", "WARN")
    assert values["missing_ego_ticks"] == "2" and values["fallbacks"] == "2"
    still_up(g, 5)


def test_missing_ego_before_any_ego_gives_error_and_no_command(graph_factory):
    """No ego state seen yet: nothing to brake from; ERROR, counted, and the first tick
    with its ego is answered normally."""
    g = graph_factory()
    g.tick(0, ego=False, wait=False)
    ns = seconds_to_ns(g.stamp(0))
    g.spin_until(lambda: ns in g.status, 10.0, "the status of the ego-less tick")
    level, text, values = g.status[ns]
    assert level == "ERROR" and "no earlier ego state" in text
    assert values["missing_ego_ticks"] == "1" and ns not in g.commands
    cmd, (level, _, values) = g.tick(1)
    assert valid(cmd) and values["fallback"] == ""


def test_a_snapshot_older_than_max_age_gets_the_braking_fallback(graph_factory):
    """Rule: a complete snapshot older than max_age (1 s) on the node's clock is not
    planned; the corrector answers its tick with the braking fallback, flagged ERROR.
    (The next tick is the predictor's first solve, with its problem build: a longer
    prediction_timeout keeps a slow machine from braking it too.)"""
    g = graph_factory(corrector={"prediction_timeout": 10.0})
    old = time.time() - 5.0
    cmd, (level, text, values) = g.tick(0, stamp=old)
    assert level == "ERROR" and "snapshot too old" in text and "max_age 1.0 s" in text
    assert values["dropped.too_old"] == "1" and values["fallbacks"] == "1"
    np.testing.assert_allclose(cmd, (0.0, -AMAX))  # braking along the ego's velocity
    assert seconds_to_ns(old) not in g.pstatus  # the predictor did not plan it either
    still_up(g, 1)


def test_agents_join_and_leave_mid_run(graph_factory):
    """The game resizes with the snapshot; an agent seen for the first time has omega 0
    (its corrected action is the predicted one); one that leaves is planned without
    after the snapshot grace."""
    g = graph_factory()
    two = {"v2": ((0.5, 60.0), (0.0, -5.0))}
    g.tick(0, others=two)
    g.tick(1, others={"v2": ((0.5, 57.5), (0.0, -4.0))})  # v2 brakes: omega != 0 next
    three = {"v2": ((0.5, 55.5), (0.0, -4.0)), "v3": ((-3.0, 40.0), (0.0, -5.0))}
    cmd, (_, _, values) = g.tick(2, others=three)
    assert valid(cmd) and values["players"] == "3", values
    assert values["fallback"] == "", g.pstatus[seconds_to_ns(g.stamp(2))]
    ns = seconds_to_ns(g.stamp(2))
    pred, corr = g.predictions[ns], g.corrected[ns]
    assert pred.ids == corr.ids == ("ego", "v2", "v3")
    np.testing.assert_allclose(corr.accelerations[0][2], pred.accelerations[0][2],
                               atol=1e-12)  # v3 is new: omega = 0
    cmd, (_, _, values) = g.tick(3, others={"v3": ((-3.0, 37.5), (0.0, -5.0))})
    assert valid(cmd) and values["players"] == "2"  # v2 left
    assert g.corrected[seconds_to_ns(g.stamp(3))].ids == ("ego", "v3")
    still_up(g, 4)
