"""The rate trigger on a foreign feed: the predictor and the corrector as two processes
with the README's integration command line (params file and remaps, no trigger given),
against a stand-in tracker process (tests/ros/standin_tracker.py) that publishes best
effort, the ego at 50 Hz and the agents at 10 Hz stamped 37 ms after it, loses one agent
for 1.5 s, and owns /clock (use_sim_time), which it jumps 5 s back mid-run.

Asserted: commands on the remapped command topic at >= 95% of rate_hz in each stretch of
the clock; every decision planned with every agent whose track is current (diagnostics
``players``); no ``missing ego/odom`` fallback (no fallback at all once planning began);
after the jump, one WARN per node and the first command within two periods.
"""

from __future__ import annotations

import itertools
import json
import re

import pytest

from .av_feed import PERIOD, RATE_HZ, Graph, run_feed
from .conftest import SKIP_GAP

pytestmark = [pytest.mark.ros, pytest.mark.serial, pytest.mark.slow]

#: the README's "Into an existing AV graph" remaps (relative names in a namespace), and
#: /clock inside it: a /clock of another test session on the same domain must not move it
GRAPH = Graph.named("car")
TRACK_TIMEOUT = 1.0  # the default
START, JUMP_AFTER, JUMP, DURATION = 100.0, 9.0, -5.0, 16.0
GAP = ("car_b", 104.0, 105.5)


def _rate(stamps):
    """(decisions per second over the stretch, the longest gap) of sorted stamps [s]."""
    return (len(stamps) - 1) / (stamps[-1] - stamps[0]), max(
        b - a for a, b in itertools.pairwise(stamps))


def test_rate_trigger_plans_a_foreign_feed_through_a_clock_jump(ros_env, processes, tmp_path):
    feed = run_feed(ros_env, processes, tmp_path, GRAPH,
                    ["--start", str(START), "--jump-after", str(JUMP_AFTER), "--jump", str(JUMP),
                     "--duration", str(DURATION), "--gap-agent", GAP[0],
                     "--gap-from", str(GAP[1]), "--gap-to", str(GAP[2])],
                    duration=DURATION)
    commands, statuses, text, record = feed.commands, feed.statuses, feed.text, feed.record

    events = [json.loads(line) for line in record.read_text().splitlines()]
    (jump,) = [e for e in events if "jump_wall" in e]
    jump_wall, jump_to = jump["jump_wall"], jump["to"]
    samples = {0: {}, 1: {}}  # timeline -> agent -> (stamp, clock when published)
    for e in events:
        if "agent" in e:
            samples[int(e["wall"] >= jump_wall)].setdefault(e["agent"], []).append(
                (e["stamp"], e["sim"]))

    def timeline(wall: float, stamp: float) -> int:
        # a decision of the old timeline may still be in flight just after the jump
        return int(wall > jump_wall + 1.0 or (wall > jump_wall and stamp < jump_to + 1.5))

    decisions = {0: [], 1: []}
    for wall, ns, status in statuses:
        decisions[timeline(wall, ns * 1e-9)].append((ns * 1e-9, status))
    planned = {k: [d for d in v if not d[1].fallback] for k, v in decisions.items()}
    assert planned[0] and planned[1], (statuses, text)
    begun = planned[0][0][0]  # the first planned decision: the planners are up
    for k in (0, 1):
        after = [(t, s) for t, s in decisions[k] if k == 1 or t >= begun]
        fallbacks = [(t, s.fallback) for t, s in after if s.fallback]
        assert not fallbacks, fallbacks  # missing ego/odom above all
        assert after[-1][1].missing_ego_ticks == 0

    # >= 95% of rate_hz on each stretch of the clock, no decision period skipped
    stamps = {k: sorted({ns * 1e-9 for wall, ns in commands if timeline(wall, ns * 1e-9) == k
                         and (k == 1 or ns * 1e-9 >= begun)}) for k in (0, 1)}
    for k in (0, 1):
        rate, gap = _rate(stamps[k])
        assert stamps[k][-1] - stamps[k][0] > 3.0, stamps
        assert rate >= 0.95 * RATE_HZ and gap <= SKIP_GAP * PERIOD, (k, rate, gap, stamps[k])
    # after the jump: the first command within two periods, in stamps and in wall time
    assert stamps[1][0] - jump_to <= 2 * PERIOD, (stamps[1][0], jump_to)
    first_wall = min(wall for wall, ns in commands if timeline(wall, ns * 1e-9) == 1)
    assert first_wall - jump_wall <= 2 * PERIOD, first_wall - jump_wall
    for name in text:  # one WARN per node, naming the jump
        (size,) = re.findall(r"The clock jumped back by ([0-9.]+) s", text[name])
        assert abs(float(size) + JUMP) < 0.1, text[name]

    # players: every agent whose track is current at t, and no other. The predictor at t
    # has the samples published up to t, and the corrector plans the agents the
    # prediction names; a decision within 50 ms of a track's timeout, or within 20 ms of
    # a sample's publication, is not judged
    checked, ambiguous, seen = 0, 0, set()
    for k in (0, 1):
        for t, status in planned[k]:
            if k == 0 and t < begun:
                continue
            expect, sure = 1, True
            for stamps_of in samples[k].values():
                current = any(s >= t - TRACK_TIMEOUT + 0.05 and sim <= t - 0.02
                              for s, sim in stamps_of)
                stale = not any(s >= t - TRACK_TIMEOUT - 0.05 and sim <= t + 0.02
                                for s, sim in stamps_of)
                expect += current
                sure = sure and (current or stale)
            if not sure:
                ambiguous += 1
                continue
            checked += 1
            seen.add(expect)
            assert status.players == expect, (k, t, status.players, expect)
    assert checked >= 15 and ambiguous <= 6 and seen == {2, 3}, (checked, ambiguous, seen)
    rates = ", ".join(f"{_rate(stamps[k])[0]:.3f} Hz over {len(stamps[k])} commands"
                      for k in (0, 1))
    print(f"\nrate trigger (pytest -s): {rates} (before, after the jump); first command "
          f"{first_wall - jump_wall:.3f} s (wall) after the jump; {checked} decisions' "
          f"players checked, {ambiguous} at a track's timeout not judged")
