"""Best-response dynamics (Algorithm 1) as a selectable predictor (methods ``pg-br`` and
``pcpg-br``): it reaches the same Nash equilibrium as potential minimisation on a game
with one equilibrium, at a higher count of optimisations."""

from __future__ import annotations

import numpy as np

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.method import Correction, Method, PredictorKind
from pcpg_planner.core.planner import Observation, PCPGPlanner


def _obs(aid, p, v):
    return Observation(id=aid, position=np.array(p, float), velocity=np.array(v, float))


def test_best_response_predictor_matches_the_potential_minimiser():
    cfg = PlannerConfig()
    ego = _obs("ego", [0.0, 0.0], [0.0, 5.0])
    others = [_obs("v2", [0.6, 30.0], [0.0, -5.0]), _obs("v3", [-4.0, 45.0], [0.0, -4.0])]
    pot = PCPGPlanner(cfg, method="pcpg").step(0.0, ego, others)
    br_planner = PCPGPlanner(cfg, method="pcpg-br")
    assert br_planner.method == Method(PredictorKind.BEST_RESPONSE, Correction.SAFE)
    br = br_planner.step(0.0, ego, others)
    assert br.diagnostics.converged and not br.diagnostics.fallback
    for aid in ("ego", "v2", "v3"):
        np.testing.assert_allclose(br.prediction.actions[aid], pot.prediction.actions[aid],
                                   atol=2e-3)
    # the potential values agree: the equilibrium BR found is the potential's minimiser
    assert abs(br.diagnostics.potential - pot.diagnostics.potential) <= \
        1e-5 * max(1.0, abs(pot.diagnostics.potential))
    # Algorithm 1 needs several single-agent optimisations per agent (a sweep and the
    # Nash check): at least 2 N; the potential needs a few local solves in all
    assert br.diagnostics.local_solves >= 2 * 3 > pot.diagnostics.local_solves
    # the corrector is the same: the safe ego commands agree
    np.testing.assert_allclose(br.command, pot.command, atol=5e-3)


def test_pg_br_uses_its_own_prediction_for_the_ego():
    cfg = PlannerConfig()
    ego = _obs("ego", [0.0, 0.0], [0.0, 5.0])
    d = PCPGPlanner(cfg, method="pg-br").step(0.0, ego, [_obs("v2", [0.5, 25.0], [0.0, -5.0])])
    np.testing.assert_allclose(d.ego_action, d.prediction.actions["ego"])
