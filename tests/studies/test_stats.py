"""95% Wilson intervals of the studies' collision rates."""

from __future__ import annotations

import math

import pytest

from pcpg_sim.cli import markdown_table
from pcpg_sim.core.stats import wilson_interval
from pcpg_sim.core.study import StudyRow, summarize


@pytest.mark.parametrize(("k", "n", "lo", "hi"), [
    (0, 10, 0.0, 0.2775),  # the published Wilson 95% values of small counts
    (1, 10, 0.0179, 0.4042),
    (5, 10, 0.2366, 0.7634),
    (10, 10, 0.7225, 1.0),
    (0, 500, 0.0, 0.0076),  # pcpg's 0/500: at most 0.76% at 95%
    (229, 500, 0.4148, 0.5018),  # oncoming pg, Table I
])
def test_wilson_interval_matches_reference_values(k, n, lo, hi):
    got = wilson_interval(k, n)
    assert got == pytest.approx((lo, hi), abs=5e-5)
    assert got[0] <= k / n <= got[1]


def test_wilson_interval_is_symmetric_and_narrows_with_more_trials():
    for k in range(0, 21):
        lo, hi = wilson_interval(k, 20)
        lo2, hi2 = wilson_interval(20 - k, 20)
        assert (lo, hi) == pytest.approx((1.0 - hi2, 1.0 - lo2), abs=1e-12)
    assert wilson_interval(0, 100)[1] > wilson_interval(0, 500)[1] > wilson_interval(0, 5000)[1]


@pytest.mark.parametrize(("k", "n"), [(1, 0), (-1, 5), (6, 5)])
def test_wilson_interval_refuses_impossible_counts(k, n):
    with pytest.raises(ValueError, match=f"got {k}/{n}"):
        wilson_interval(k, n)


def _row(method: str, run: int, collision: bool) -> StudyRow:
    metrics = dict.fromkeys((
        "min_distance", "speed_dev_avg", "speed_dev_max", "heading_dev_avg_deg",
        "heading_dev_max_deg", "decision_time_avg_s", "decision_time_max_s", "unsafe_ticks",
        "bound_violations", "bound_ticks", "empirical_c", "ticks_over_time_budget"), 0.0)
    return StudyRow(method=method, run=run, seed=0, sample={},
                    metrics={**metrics, "collision": collision})


def test_summary_and_table_carry_the_interval():
    rows = [_row("pg", r, r < 3) for r in range(10)] + [_row("pcpg", r, False) for r in range(10)]
    s = summarize(rows, ["pg", "pcpg"])
    assert s["pg"]["collision_rate"] == 0.3
    assert s["pg"]["collision_rate_ci95"] == pytest.approx([0.1078, 0.6032], abs=5e-5)
    assert s["pcpg"]["collision_rate_ci95"] == pytest.approx([0.0, 0.2775], abs=5e-5)
    table = markdown_table(s, ["pg", "pcpg"])
    assert "| Collisions [95% Wilson interval of the rate] | 3/10 [10.8%, 60.3%] | " \
           "0/10 [0.0%, 27.8%] |" in table


def test_runs_table_summarises_a_runs_csv_per_method(tmp_path):
    from pcpg_sim.core.stats import RunsTable

    (tmp_path / "runs.csv").write_text(
        "method,run,collision,off_road_s,speed_dev_avg,speed_dev_max,min_gap\n"
        "pg,0,True,0.0,1.0,3.0,0.0\n"
        "pg,1,False,1.5,2.0,4.0,\n"
        "pcpg,0,False,0.0,0.5,1.0,1.25\n")
    t = RunsTable.read(tmp_path)
    assert t.methods == ["pg", "pcpg"] and t.runs("pg") == 2
    assert t.col("pg", "collision").tolist() == [1.0, 0.0]
    assert math.isnan(t.col("pg", "min_gap")[1])  # an empty cell
    lo, hi = wilson_interval(1, 2)
    assert t.collisions("pg") == f"1/2 [{100 * lo:.1f}%, {100 * hi:.1f}%]"
    assert t.collisions("pcpg") == "0/1 [0.0%, 79.3%]"
    assert t.off_road("pg") == "1/2; 0.75/1.50"
    assert t.avg_max("pg", "speed_dev_avg", "speed_dev_max") == "1.50/4.00"
    assert t.markdown({"Collisions": t.collisions}).splitlines() == [
        "| | pg | pcpg |", "|---|---|---|",
        f"| Collisions | {t.collisions('pg')} | 0/1 [0.0%, 79.3%] |"]
