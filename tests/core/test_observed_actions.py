"""Eq. 16 from the caller's observed actions (asynchronous inputs, the rate trigger)."""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.planner import Observation, PCPGPlanner


def _obs(aid, p, v):
    return Observation(id=aid, position=np.array(p, float), velocity=np.array(v, float))


def _two_ticks(observed):
    planner = PCPGPlanner(PlannerConfig())
    ego0, ego1 = _obs("ego", [0, 0], [0, 5]), _obs("ego", [0, 2.5], [0, 5])
    v1 = np.array([0.0, -5.0]) + np.array([0.4, 1.0]) * 0.5
    others0, others1 = [_obs("v2", [0.5, 30], [0, -5])], [_obs("v2", [0.5, 27.5], v1)]
    p0 = planner.predict(0.0, ego0, others0)
    d0 = planner.corrector.correct(0.0, ego0, others0, p0,
                                   observed=None if observed is None else {})
    p1 = planner.predict(0.5, ego1, others1)
    d1 = planner.corrector.correct(0.5, ego1, others1, p1, observed=observed)
    return d0, d1


def test_given_observed_actions_equal_to_the_difference_decide_the_same():
    _, by_memory = _two_ticks(None)
    _, given = _two_ticks({"v2": (0.4, 1.0)})
    assert given.diagnostics.omega_norm == pytest.approx(by_memory.diagnostics.omega_norm,
                                                         abs=1e-12)
    np.testing.assert_allclose(given.command, by_memory.command, atol=1e-9)


def test_given_observed_actions_are_used_and_absent_ids_are_not_observed():
    d0, given = _two_ticks({"v2": (-1.0, 2.0)})
    predicted = d0.prediction.actions["v2"]
    assert given.diagnostics.omega_norm == pytest.approx(
        np.linalg.norm(np.array([-1.0, 2.0]) - predicted))
    _, absent = _two_ticks({})
    assert absent.diagnostics.omega_norm == 0.0
    np.testing.assert_allclose(absent.corrected.actions["v2"],
                               absent.prediction.actions["v2"])
