"""Issue 7's corrector fast path: polishing with the constraints of the near others only
(and all of them if the answer breaks a left-out one), and skipping the thin-region polish
when every grid point misses by more than the margin can change, give the exhaustive
corrector's answers on crowded scenes."""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_planner.core.corrector import safe_best_response
from pcpg_planner.core.game import AgentState, CostParams, Game, Model
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.safety import reach_radii

from .helpers import CFG

T = CFG.horizon_steps


def _scene(seed: int, m: int, model: Model):
    rng = np.random.default_rng(seed)
    ego = AgentState("ego", [0.0, 0.0], [0.0, 5.0], model=model)
    cost = CostParams.typical(CFG, theta=1.0, desired_speed=5.0)
    others, axes = [], []
    k = np.arange(1, T + 1)[:, None]
    for _ in range(m):
        pos = np.array([rng.choice([-3.5, 0.0, 3.5]) + rng.uniform(-1, 1), rng.uniform(8, 60)])
        vel = np.array([0.0, -rng.uniform(2, 7)]) if rng.random() < 0.6 else \
            np.array([rng.uniform(-4, 4), rng.uniform(-2, 2)])
        acc = rng.uniform(-1, 1, 2)
        others.append(pos + k * CFG.dt * vel + CFG.dt**2 * k * (k - 1) / 2 * acc)
        axes.append(vel / max(np.linalg.norm(vel), 1e-9))
    reach = reach_radii(CFG.error_bound, CFG.dt, T, rng.uniform(1.0, 6.0, m))
    game = Game.build([ego], [cost], CFG)
    return ego, cost, np.array(others), reach, np.array(axes), game


def _respond(scene, cache, path, options=None):
    ego, cost, others, reach, axes, game = scene
    radii = np.zeros_like(reach) if path else reach
    halves = reach if path else np.zeros_like(reach)
    return safe_best_response(ego, cost, others, radii, game_like=game, cache=cache,
                              safe_distance=CFG.safe_distance, use_constraints=True,
                              half_lengths=halves, axes=axes, substeps=4, options=options)


@pytest.mark.parametrize("model", [Model.PLANAR, Model.PATH])
def test_subset_and_gate_give_the_exhaustive_answers(model):
    path = model is Model.PATH
    scenes = [_scene(s, m, model) for s in range(6) for m in (3, 9)]
    cache = ProblemCache(CFG.max_iter)
    fast = [_respond(sc, cache, path) for sc in scenes]
    exhaustive = SolverOptions(constraint_subset=False, corrector_fast_path=False)
    full = [_respond(sc, cache, path, exhaustive) for sc in scenes]
    for a, b in zip(fast, full):
        assert a.safe == b.safe
        np.testing.assert_allclose(a.action, b.action, atol=1e-6)
        assert a.cost == pytest.approx(b.cost, rel=1e-7, abs=1e-9)
    # not vacuous: subsets were built and used, some answers are safe, some moved
    assert any(len(k) == 6 for k in cache._items if k[0] == "safe")
    assert any(r.safe for r in fast)


def test_an_answer_breaking_a_left_out_constraint_is_polished_with_all():
    # a subset of size 1 where two others are near: the polish may break the second's
    # constraint; the answer must still satisfy every constraint (or be flagged unsafe)
    ones = SolverOptions(subset_sizes=(1,))
    for seed in range(8):
        sc = _scene(100 + seed, 6, Model.PLANAR)
        r = _respond(sc, ProblemCache(CFG.max_iter), False, ones)
        assert r.safe == (r.margin >= -1e-7)
