"""Issue 7: the fast path (skipped local solves whose start cannot beat the best) does not
change the Monte-Carlo study's collisions: same seeds, the exhaustive solver as reference."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.options import SolverOptions
from pcpg_sim.core.loader import default_config_path
from pcpg_sim.core.runner import simulate
from pcpg_sim.core.study import run_one, study_scenario

RUNS = range(5)


@pytest.fixture
def config(tmp_path: Path) -> str:
    """config/oncoming.yaml with a 10 s decision budget: on a loaded machine the default
    0.2 s could cut one variant's solves short and make the comparison about the load."""
    text = default_config_path("oncoming").read_text()
    assert "      time_budget: 0.2\n" in text
    path = tmp_path / "oncoming.yaml"
    path.write_text(text.replace("      time_budget: 0.2\n", "      time_budget: 10.0\n"))
    return str(path)


def _collisions(method: str, config: str) -> list[bool]:
    return [bool(run_one("oncoming", config, method, 0, r).metrics["collision"]) for r in RUNS]


def _exhaustive_collisions(method: str, config: str) -> list[bool]:
    """The runs of :func:`run_one`, every planner of the scenario (the ego's and the
    simulated drivers') on the exhaustive solver: they take their options from the run's
    problem cache."""
    scenario = study_scenario("oncoming", config)
    options = SolverOptions(potential_fast_path=False, corrector_fast_path=False)
    cache = ProblemCache(scenario.planner_config.max_iter, options)
    out = []
    for r in RUNS:
        sample = scenario.sample(np.random.default_rng([0, r]))
        _, metrics = simulate(scenario, sample, method, cache,
                              noise_rng=np.random.default_rng([0, r, 1]))
        out.append(bool(metrics.collision))
    return out


@pytest.mark.parametrize("method", ["pg", "pcpg"])
def test_fast_path_keeps_the_study_collisions(method, config):
    fast = _collisions(method, config)
    assert fast == _exhaustive_collisions(method, config)
    if method == "pcpg":
        assert not any(fast)  # the paper's claim holds on the fast path too
    else:
        assert any(fast)  # not vacuous: PG collides in some of these runs


@pytest.mark.parametrize("scenario", ["oncoming", "intersection"])
def test_kernel_path_keeps_the_study_collisions(scenario):
    """The compiled kernel (SolverOptions.path 'kernel', `pcpg study --path kernel`) gives
    every run the reference path's collision verdict and its least distance to 1 mm (the
    closed loop carries the two paths' answers apart by up to ~1e-4 m: their local
    solvers stop at the same minimum within their tolerances, not at the same bits)."""
    for method in ("pg", "pcpg"):
        for r in range(4):
            ref = run_one(scenario, None, method, 0, r).metrics
            ker = run_one(scenario, None, method, 0, r, path="kernel").metrics
            assert ker["collision"] == ref["collision"], (method, r)
            assert ker["min_distance"] == pytest.approx(ref["min_distance"], abs=1e-3)
