"""Item 9 and the issue's done-when: the oncoming world, its metrics, and the study."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pcpg_planner.core.metrics import (
    heading_deviation_deg,
    pairwise_min_distance,
    paper_average,
    segment_min_distance,
    speed_deviation,
)
from pcpg_sim.cli import main as pcpg_main
from pcpg_sim.core.loader import load_scenario
from pcpg_sim.core.runner import simulate
from pcpg_sim.core.study import run_study, summarize


def test_collision_between_samples_is_caught():
    # head-on at 10 m/s closing: 2.5 m before and after the crossing at the samples
    a = np.array([[0.0, -2.5], [0.0, 2.5]])
    b = np.array([[0.5, 2.5], [0.5, -2.5]])
    assert np.linalg.norm(a[0] - b[0]) > 4.0 and np.linalg.norm(a[1] - b[1]) > 4.0
    assert pairwise_min_distance(a, b)[0] == pytest.approx(0.5)
    assert segment_min_distance(np.zeros(2), np.zeros(2), np.array([3.0, 4.0]),
                                np.array([3.0, 4.0])) == pytest.approx(5.0)


def test_eq39_41_metrics_on_a_hand_made_trajectory():
    vel = np.array([[0.0, 5.0], [1.0, 4.0], [0.0, 6.0]])
    sd = speed_deviation(vel, np.array([0.0, 1.0]), 5.0)
    np.testing.assert_allclose(sd, [0.0, 1.0, 1.0])
    hd = heading_deviation_deg(vel, np.array([0.0, 1.0]))
    np.testing.assert_allclose(hd, [0.0, math.degrees(math.atan2(1.0, 4.0)), 0.0])
    assert paper_average(sd) == pytest.approx(2.0 / 2)  # sum over t=0..tf divided by tf


def test_sampled_parameters_follow_the_paper():
    sc = load_scenario("oncoming")
    s = [sc.sample(np.random.default_rng([0, r])) for r in range(200)]
    off = np.array([x["offset"] for x in s])
    th = np.array([x["theta2"] for x in s])
    assert off.min() >= 0.2 and off.max() <= 2.0 and th.min() >= 1.0 and th.max() <= 10.0
    assert sc.steps == 30  # 15 s at 0.5 s


def test_other_vehicle_is_a_decision_maker():
    sc = load_scenario("oncoming")
    trace, _ = simulate(sc, {"offset": 0.5, "theta2": 1.0}, "pcpg")
    lateral = trace.positions[:, 1, 0] - 0.5
    assert np.abs(lateral).max() > 0.3  # vehicle 2 swerves too
    assert trace.positions.shape == (31, 2, 2)


def test_same_seed_same_numbers():
    sc = load_scenario("oncoming")
    _, m1 = simulate(sc, {"offset": 0.7, "theta2": 6.0}, "pcpg")
    _, m2 = simulate(sc, {"offset": 0.7, "theta2": 6.0}, "pcpg")
    assert m1.min_distance == m2.min_distance and m1.speed_dev_avg == m2.speed_dev_avg


@pytest.mark.slow
def test_done_when_pcpg_safe_pg_collides_100_runs():
    """Issue 2's acceptance: 100 seeded runs, seed 0."""
    rows = run_study("oncoming", runs=100, methods=["pg", "pcpg"], seed=0, workers=1,
                     progress=False)
    s = summarize(rows, ["pg", "pcpg"])
    assert s["pcpg"]["collisions"] == 0
    assert s["pg"]["collisions"] >= 20
    assert s["pcpg"]["speed_dev_avg"] <= 0.5
    assert s["pcpg"]["heading_dev_avg_deg"] <= 10.0
    assert s["pcpg"]["min_distance_min"] >= 4.0


def test_study_json_document(capsys):
    assert pcpg_main(["study", "oncoming", "--runs", "2", "--methods", "pg,pcpg", "--seed",
                      "3", "--json", "--workers", "1"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["scenario"] == "oncoming" and doc["runs"] == 2 and doc["seed"] == 3
    for m in ("pg", "pcpg"):
        keys = {"collisions", "min_distance_min", "speed_dev_avg", "speed_dev_max",
                "heading_dev_avg_deg", "heading_dev_max_deg", "decision_time_avg_s",
                "decision_time_max_s"}
        assert keys <= set(doc["methods"][m])


def test_worker_count_does_not_change_results():
    one = run_study("oncoming", runs=3, methods=["pcpg"], seed=5, workers=1, progress=False)
    two = run_study("oncoming", runs=3, methods=["pcpg"], seed=5, workers=2, progress=False)
    strip = [{k: v for k, v in r.metrics.items() if "time" not in k} for r in one]
    strip2 = [{k: v for k, v in r.metrics.items() if "time" not in k} for r in two]
    assert strip == strip2
