"""The CI soak: ``pcpg soak`` for 30 s as the issue states it -- 50 agents at 10 Hz,
free-run, the nodes as two processes (max_players 4, the soak's default) -- after a 10 s
warm-up: every tick answered by a command, p99 latency without upward drift between the
first and the last 10 s window, memory growth under 5% per planner process. The 10-minute
run is ``pcpg soak`` with its defaults; its last figures are in docs/reliability.md."""

from __future__ import annotations

import pytest

from pcpg_sim.soak import run_soak

# serial: `make test` runs it alone after the parallel suite, so the latency it asserts is
# the stack's, not another test worker's time slices
pytestmark = [pytest.mark.ros, pytest.mark.serial]


def test_thirty_seconds_of_fifty_agents_at_ten_hertz():
    result = run_soak(agents=50, rate=10.0, duration=30.0, max_players=4, warmup=10.0)
    print(result.as_dict())  # the figures, for the log
    assert result.ticks_sent >= 0.9 * 300  # the driver kept its rate
    assert result.dropped_snapshots == 0, result.as_dict()  # every tick got its command
    windows = result.p99_windows_ms
    assert len(windows) == 3
    assert windows[-1] <= 2.0 * windows[0] + 50.0, windows  # no upward drift of p99
    for name, growth in result.memory_growth_pct.items():
        assert growth < 5.0, (name, result.rss_kib[name])
