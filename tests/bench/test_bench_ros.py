"""``pcpg bench --ros``'s statistics (:func:`pcpg_sim.bench_ros.overhead_figures`) on
hand-made summaries; the runs themselves are measured, not tested."""

from __future__ import annotations

import math

import pytest

from pcpg_sim.bench_ros import overhead_figures
from pcpg_sim.commands.bench import ros_table


def _summary(overhead, others, *, cpu=0.3, collision=False):
    return {"overhead_ms": overhead, "others_ms": others, "ticks": len(overhead),
            "unanswered_ticks": sum(v is None for v in overhead), "cpu_time_s": cpu,
            "decision_ms_median": 2.0, "wall_time_s": 0.5,
            "metrics": {"collision": collision}}


def test_the_first_tick_and_unknown_ticks_are_left_out_of_the_statistics():
    runs = [_summary([50.0, 3.0, 5.0, None, math.nan], [1.0, 1.0, 2.0, 1.0, 1.0]),
            _summary([40.0, 4.0, 6.0], [9.0, 0.5, 0.5], collision=True)]
    fig = overhead_figures(runs)
    assert fig["first_tick_ms"] == [50.0, 40.0]
    assert fig["overhead"]["n"] == 4  # unanswered and unknown ticks are not counted
    assert fig["overhead"]["median_ms"] == pytest.approx(4.5)  # 3, 4, 5, 6
    assert fig["overhead"]["max_ms"] == 6.0
    assert fig["overhead"]["p90_ms"] == pytest.approx(5.7)
    assert fig["others_ms_median"] == 1.0  # reported, not subtracted: not in the trip
    assert fig["ticks"] == 8 and fig["unanswered_ticks"] == 1 and fig["collisions"] == 1
    assert fig["cpu_ms_per_tick"] == pytest.approx(1e3 * 0.6 / 8)


def test_the_overhead_over_the_stages_is_pooled_as_the_overhead_is():
    one = {**_summary([50.0, 3.0, 5.0], [1.0] * 3), "stage_overhead_ms": [45.0, 2.0, math.nan],
           "stage_ms_median": 3.0}
    two = {**_summary([40.0, 4.0, 6.0], [1.0] * 3), "stage_overhead_ms": [30.0, 2.5, 3.5],
           "stage_ms_median": 5.0}
    fig = overhead_figures([one, two])
    assert fig["overhead"]["median_ms"] == pytest.approx(4.5)  # unchanged: 3, 4, 5, 6
    assert fig["overhead_stages"]["n"] == 3  # first ticks and unknown ones left out
    assert fig["overhead_stages"]["median_ms"] == 2.5  # 2, 2.5, 3.5
    assert fig["stage_ms_median"] == 4.0
    text = ros_table({"load_1min": [1.0, 2.0], "in_process": fig, "processes": fig,
                      "one_over_three": 1.0, "one_over_three_stages": 1.0})
    assert "| one process | 2 x 3 | 4.50/5.70/5.97/6.00 | 2.50/3.30 | 2.00 | 4.00 |" in text
    assert "over the stages: 1.00" in text
    # summaries from before the key existed: no figure, not an error
    old = overhead_figures([_summary([50.0, 3.0], [1.0, 1.0])])
    assert old["overhead_stages"]["n"] == 0 and old["stage_ms_median"] is None


def test_no_known_tick_gives_empty_statistics_and_a_table_still_prints():
    fig = overhead_figures([_summary([None, None], [1.0, 1.0])])
    assert fig["overhead"] == {"n": 0, "median_ms": None, "p90_ms": None, "p99_ms": None,
                               "max_ms": None}
    text = ros_table({"load_1min": [1.0, 2.0], "in_process": fig, "processes": {
        "errors": ["pcpg-sim exited with 1 after 3.0 s"]}, "one_over_three": None})
    assert "| one process | 1 x 2 | -/-/-/- |" in text
    assert "pcpg-sim exited with 1" in text
