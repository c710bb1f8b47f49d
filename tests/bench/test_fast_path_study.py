"""Issue 7: the fast path (skipped local solves whose start cannot beat the best) does not
change the Monte-Carlo study's collisions: same seeds, the exhaustive solver as reference."""

from __future__ import annotations

import functools
from pathlib import Path

import pytest

from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.planner import PCPGPlanner
from pcpg_sim.core import scenarios
from pcpg_sim.core.loader import default_config_path
from pcpg_sim.core.study import run_one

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


@pytest.mark.parametrize("method", ["pg", "pcpg"])
def test_fast_path_keeps_the_study_collisions(method, config, monkeypatch):
    fast = _collisions(method, config)
    # every planner of the scenario (the ego's and the simulated drivers') exhaustive
    exhaustive_options = SolverOptions(potential_fast_path=False, corrector_fast_path=False)
    monkeypatch.setattr(scenarios, "PCPGPlanner",
                        functools.partial(PCPGPlanner, options=exhaustive_options))
    exhaustive = _collisions(method, config)
    assert fast == exhaustive
    if method == "pcpg":
        assert not any(fast)  # the paper's claim holds on the fast path too
    else:
        assert any(fast)  # not vacuous: PG collides in some of these runs
