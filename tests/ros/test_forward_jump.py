"""A forward clock jump through the real executables: the predictor and the corrector as
two processes (the README's integration command line, the rate trigger), fed by the
stand-in tracker process (tests/ros/standin_tracker.py), which owns /clock (use_sim_time)
and jumps it, and with it every stamp, 20 s FORWARD mid-run (beyond the nodes'
``jump_threshold`` of 2 s: a looped log, a simulator skipping ahead). After the jump the
agents keep other lanes (``--mirror-after-jump``: x -> -x), as in another stretch of a
log. (tests/ros/test_rate_trigger.py jumps back; tests/nodes/test_clock_jumps.py jumps
both ways in one process, lockstep.)

Asserted, with numbers:

- each node logs the jump once, as a WARN naming its direction and size (20 s);
- the memories are reset: the corrector's bound monitor counts again from 0
  (``bound_ticks`` of the first decision after the jump is 0, of the i-th at most i, where
  it had counted >= 5 before), omega of the first decision is 0 (eq. 16's first seen),
  and both stages plan the agents in their new lanes: no predicted or corrected
  trajectory of an agent after the jump moves it laterally by more than 0.5 m or
  accelerates it laterally by more than 0.5 m/s^2 (with the lanes latched before the
  jump the game pulls each agent 8 m across, at the action bound);
- no command is stamped between the two timelines (nothing dead-reckoned across the
  gap) and none of the old timeline arrives later than 1 s after the jump;
- the nodes keep answering: >= 10 commands on the new timeline at >= 95% of rate_hz, no
  period skipped, the first within two periods, no fallback, no missing ego;
- nothing crashes: both processes still run at the end, stop with status 0 on SIGTERM,
  and log no traceback.
"""

from __future__ import annotations

import itertools
import json
import re

import numpy as np
import pytest

from pcpg_msgs_py import (
    CORRECTED,
    PREDICTION,
)

from .av_feed import PERIOD, RATE_HZ, Graph, run_feed
from .conftest import SKIP_GAP

pytestmark = [pytest.mark.ros, pytest.mark.serial, pytest.mark.slow]

GRAPH = Graph.named("fwd")
START, JUMP_AFTER, JUMP, DURATION = 100.0, 7.0, 20.0, 14.0
LATERAL_M, LATERAL_ACCEL = 0.5, 0.5  # [m], [m/s^2]: an agent kept in its new lane
IN_FLIGHT = 1.0  # [s] wall: an old timeline's decision may still land after the jump


def _lateral(data) -> tuple[float, float]:
    """(largest lateral move [m] over the horizon, largest lateral acceleration [m/s^2])
    of the agents (not the ego) in a predicted or corrected trajectory."""
    x = data.positions[:, 1:, 0]
    return (float(np.max(np.abs(x - x[0]))) if x.size else 0.0,
            float(np.max(np.abs(data.accelerations[:, 1:, 0]))) if x.size else 0.0)


def test_a_forward_jump_resets_the_planners_and_they_keep_answering(ros_env, processes,
                                                                   tmp_path):
    feed = run_feed(ros_env, processes, tmp_path, GRAPH,
                    ["--start", str(START), "--jump-after", str(JUMP_AFTER), "--jump", str(JUMP),
                     "--duration", str(DURATION), "--gap-agent", "none",
                     "--mirror-after-jump"],
                    duration=DURATION, trajectories=(PREDICTION, CORRECTED))
    commands, statuses, trajectories, text, record = (
        feed.commands, feed.statuses, feed.trajectories, feed.text, feed.record)
    assert feed.running == [None, None], (feed.running, text)
    assert feed.returncodes == [0, 0], text
    assert not [name for name, log in text.items() if "Traceback" in log], text

    events = [json.loads(line) for line in record.read_text().splitlines()]
    (jump,) = [e for e in events if "jump_wall" in e]
    jump_wall, jump_to = jump["jump_wall"], jump["to"]
    jump_from = jump_to - JUMP  # the old timeline's clock at the jump

    def new(stamp_ns: int) -> bool:
        return stamp_ns * 1e-9 >= jump_to - 1e-3

    # every stamp on one timeline or the other: nothing planned across the gap
    between = [ns * 1e-9 for _, ns in commands if jump_from + 0.05 < ns * 1e-9 < jump_to - 1e-3]
    assert not between, (between, jump_from, jump_to)
    late = [(wall - jump_wall, ns * 1e-9) for wall, ns in commands
            if not new(ns) and wall > jump_wall + IN_FLIGHT]
    assert not late, late

    # one WARN per node, naming the jump forward and its size
    for name in text:
        (size,) = re.findall(r"The clock jumped forward by ([0-9.]+) s", text[name])
        assert abs(float(size) - JUMP) < 0.1, text[name]
        assert "The clock jumped back" not in text[name], text[name]

    # the nodes keep answering on the new timeline
    after = sorted({ns * 1e-9 for _, ns in commands if new(ns)})
    assert len(after) >= 10, after
    rate = (len(after) - 1) / (after[-1] - after[0])
    gap = max(b - a for a, b in itertools.pairwise(after))
    assert rate >= 0.95 * RATE_HZ and gap <= SKIP_GAP * PERIOD, (rate, gap, after)
    assert after[0] - jump_to <= 2 * PERIOD, (after[0], jump_to)
    first_wall = min(wall for wall, ns in commands if new(ns))
    assert first_wall - jump_wall <= 2 * PERIOD, first_wall - jump_wall

    # the memories reset: the bound monitor counts again, omega starts at 0, no fallback
    before = [s for _, ns, s in statuses if not new(ns)]
    newer = [s for _, ns, s in sorted(((w, ns, s) for w, ns, s in statuses if new(ns)),
                                      key=lambda e: e[1])]
    counted = max(s.bound_ticks for s in before)
    assert counted >= 5, [s.bound_ticks for s in before]
    assert newer[0].bound_ticks == 0 and newer[0].omega_norm == 0.0, newer[0]
    ticks = [s.bound_ticks for s in newer]
    assert all(b <= i for i, b in enumerate(ticks)), ticks
    assert not [(s.fallback, s.missing_ego_ticks) for s in newer
                if s.fallback or s.missing_ego_ticks], newer
    assert max(s.players for s in newer) == 3, [s.players for s in newer]

    # both stages plan the agents in their new lanes, none pulled back to a latched one
    lateral = {topic: [_lateral(d) for _, d in table if d.stamp >= jump_to - 1e-3
                       and len(d.ids) > 1] for topic, table in trajectories.items()}
    for topic, moves in lateral.items():
        assert len(moves) >= 10, (topic, len(moves))
        worst = (max(m for m, _ in moves), max(a for _, a in moves))
        assert worst[0] <= LATERAL_M and worst[1] <= LATERAL_ACCEL, (topic, worst)
    after_ticks = ticks[-1]
    print(f"\nforward jump (pytest -s): {len(after)} commands after the {JUMP} s jump at "
          f"{rate:.3f} Hz (longest gap {gap:.3f} s), first {first_wall - jump_wall:.3f} s "
          f"(wall) after it; bound_ticks {counted} before, 0 -> {after_ticks} after; "
          "worst lateral (m, m/s^2) after: " + ", ".join(
              f"{topic} ({max(m for m, _ in v):.3f}, {max(a for _, a in v):.3f})"
              for topic, v in lateral.items()))
