"""Issue 7: the projected Newton method of large games -- its derivatives equal CasADi's
automatic ones, it stops at a KKT point of the box, and its minima are IPOPT's."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from pcpg_planner.core import nlp
from pcpg_planner.core.newton import box_newton, potential_derivatives
from pcpg_planner.core.solver import _glob

from .helpers import CFG, path_game, planar_game


def _planar(n, seed):
    rng = np.random.default_rng(seed)
    heads = [[np.cos(a), np.sin(a)] for a in rng.uniform(0, 2 * np.pi, n)]
    return planar_game(rng.uniform(-20, 20, (n, 2)).tolist(), rng.uniform(-6, 6, (n, 2)).tolist(),
                       headings=heads, thetas=list(rng.uniform(1, 10, n)))


def _path(seed):
    rng = np.random.default_rng(seed)
    dirs = [[0, 1], [0, -1], [1, 0], [-1, 0]] * 2
    starts = [(-np.asarray(d, float) * rng.uniform(8, 40)).tolist() for d in dirs]
    return path_game(starts, dirs, list(rng.uniform(4, 12, 8)), thetas=list(rng.uniform(1, 20, 8)))


GAMES = [_planar(2, 1), _planar(7, 2), _planar(12, 3), _path(4)]


@pytest.mark.parametrize("game", GAMES, ids=lambda g: f"{g.n_agents}{g.models[0].value}")
def test_derivatives_equal_casadi(game):
    x, p, f, _ = nlp.symbolic_costs(game.models, game.horizon_steps)
    h, gsym = ca.hessian(f, x)
    fun = ca.Function("d", [x, p], [f, gsym, h])
    pv = np.concatenate([game.params.reshape(-1), _glob(game)])
    rng = np.random.default_rng(0)
    for _ in range(3):
        xv = game.lower + rng.random(game.n_actions) * (game.upper - game.lower)
        fr, gr, hr = (np.asarray(v, float) for v in fun(xv, pv))
        fv, gv, hv = potential_derivatives(game, xv)
        assert fv == pytest.approx(float(fr.item()), rel=1e-12)
        np.testing.assert_allclose(gv, gr.reshape(-1), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(hv, hr, rtol=1e-9, atol=1e-9)
        assert np.abs(hv).max() > 1e-3  # not vacuous


@pytest.mark.parametrize("game", GAMES[1:], ids=lambda g: f"{g.n_agents}{g.models[0].value}")
def test_newton_reaches_a_kkt_point_no_worse_than_ipopt_from_zero(game):
    prob = nlp.potential_problem(game.models, game.horizon_steps, CFG.max_iter)
    pv = np.concatenate([game.params.reshape(-1), _glob(game)])
    x0 = np.zeros(game.n_actions)
    res = box_newton(game, x0, game.lower, game.upper)
    assert res.success and res.iterations >= 1
    _, g, _ = potential_derivatives(game, res.x)
    pg = res.x - np.clip(res.x - g, game.lower, game.upper)
    assert np.abs(pg).max() <= 1e-6 * max(1.0, np.abs(g).max())
    assert res.f == pytest.approx(float(game.potential(res.x)[0]), rel=1e-12)
    xi = prob._ipopt(x0, pv, game.lower, game.upper, None, None, 0, used_fallback=False)[0]
    fi = float(game.potential(np.clip(xi, game.lower, game.upper))[0])
    assert res.f <= fi + 1e-7 * max(1.0, abs(fi))


def test_solver_uses_newton_above_the_sqp_size_and_ipopt_when_it_fails(monkeypatch):
    from pcpg_planner.core import solver
    from pcpg_planner.core.newton import NewtonResult
    from pcpg_planner.core.options import SolverOptions
    from pcpg_planner.core.solver import PotentialSolver

    game = GAMES[2]  # 12 planar agents: 24 variables
    assert game.n_actions > SolverOptions().newton_min_vars
    fast = PotentialSolver(CFG).solve(game)
    assert fast.success and not fast.fallback_used and fast.local_solves >= 1

    def failing(game, x0, lower, upper, **kw):
        return NewtonResult(np.asarray(x0, float), float("nan"), False, 3)

    monkeypatch.setattr(solver, "box_newton", failing)
    robust = PotentialSolver(CFG).solve(game)
    assert robust.success and robust.fallback_used  # IPOPT answered, flagged
    assert robust.value == pytest.approx(float(game.potential(robust.actions)[0]), rel=1e-12)
    ipopt = PotentialSolver(CFG, options=SolverOptions(newton=False)).solve(game)
    assert not ipopt.fallback_used  # IPOPT as the solver, not as a fallback
    assert robust.value == pytest.approx(ipopt.value, rel=1e-9)
