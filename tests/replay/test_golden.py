"""Every golden run of bags/ replays, open loop through fresh nodes, to what it recorded.

A failure prints the harness's divergence report (first tick and field, expected, got).
After a deliberate behaviour change, re-record them: ``make bags``.
"""

from __future__ import annotations

import pytest

from pcpg_sim.replay import GOLDEN, replay

from .conftest import GOLDEN_BAGS

pytestmark = pytest.mark.ros


def test_every_golden_run_is_in_bags():
    names = {p.name for p in GOLDEN_BAGS}
    assert {g.name for g in GOLDEN} <= names
    for path in GOLDEN_BAGS:
        size = sum(f.stat().st_size for f in path.iterdir())
        assert size < 512 * 1024, f"{path} is {size} bytes"


@pytest.mark.parametrize("bag", GOLDEN_BAGS, ids=[p.name for p in GOLDEN_BAGS])
def test_golden_bag_replays_to_its_recording(bag):
    result = replay(bag)
    if result.divergences:
        pytest.fail(result.report(), pytrace=False)
    assert result.status == "match"
    # the scenario's whole run: 15 s oncoming, 12 s intersection, at dt = 0.5 s; the arc's
    # golden is cut to its first 3 s and the highway's to its first 5 s (GOLDEN's
    # duration), the turns' is whole (12 s)
    n = {"oncoming_arc_pcpg": 6, "intersection_turns_pcpg": 24, "highway4_pcpg": 10}.get(
        bag.name) or {"oncoming": 30, "intersection": 24}[bag.name.split("_")[0]]
    assert len(result.ticks) == n
    # every output the bag recorded was compared: n ticks x (prediction, corrected,
    # command) and one diagnostics array per node per tick
    assert result.compared == {"pcpg/prediction": n, "pcpg/corrected_prediction": n,
                               "ego/cmd_accel": n, "diagnostics": 2 * n}
