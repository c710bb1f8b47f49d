"""Issue 7's fast path keeps the results: the packed SQP call equals the plain one, the
skipped local solves do not change the minimum found, and large problems go to IPOPT
directly (not reported as a fallback)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from pcpg_planner.core import nlp
from pcpg_planner.core.game import Model
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.solver import PotentialSolver, _glob

from ..core.helpers import CFG, oncoming_game, planar_game


def test_packed_sqp_call_equals_the_keyword_call():
    g = oncoming_game(offset=0.4, gap=14.0)
    prob = nlp.potential_problem(g.models, g.horizon_steps, CFG.max_iter)
    p = np.concatenate([g.params.reshape(-1), _glob(g)])
    for x0 in (np.zeros(4), np.array([1.0, -2.0, 0.5, 2.5])):
        fast = prob.solve(x0, p, g.lower, g.upper)
        dm = prob.solve(x0, p, g.lower, g.upper, options=SolverOptions(buffered=False))
        np.testing.assert_array_equal(fast[0], dm[0])  # buffer == DM call, bit for bit
        assert fast[1:] == dm[1:]
        packed, prob.packed = prob.packed, None
        plain = prob.solve(x0, p, g.lower, g.upper)
        prob.packed = packed
        assert np.allclose(fast[0], plain[0], atol=1e-12) and fast[1:] == pytest.approx(plain[1:])
        assert fast[2] and not fast[4]


def test_packed_constrained_call_equals_the_keyword_call():
    prob = nlp.safe_response_problem(Model.PLANAR, 1, 4, CFG.max_iter)
    g = oncoming_game(offset=0.3, gap=12.0)
    others = np.array([[[1.5, 22.0 - 2.5 * (k + 1)] for k in range(4)]])  # a feasible case
    p = np.concatenate([g.params[0], others.reshape(-1), np.zeros(4), np.zeros(4),
                        [0.0, 1.0], [g.dt, g.comfort_distance**2, g.delta, 4.0, 1.0]])
    assert p.size == prob.n_p  # rho, half-lengths, axis (capsule sets), then globals
    lbg, ubg = np.zeros(prob.n_g), np.full(prob.n_g, np.inf)
    x0 = np.array([0.0, 0.0])
    fast = prob.solve(x0, p, g.lower[:2], g.upper[:2], lbg=lbg, ubg=ubg)
    # the packed call with a DM, not the zero-copy buffer
    dm = prob.solve(x0, p, g.lower[:2], g.upper[:2], lbg=lbg, ubg=ubg,
                    options=SolverOptions(buffered=False))
    prob.packed = None
    plain = prob.solve(x0, p, g.lower[:2], g.upper[:2], lbg=lbg, ubg=ubg)
    assert np.allclose(fast[0], plain[0], atol=1e-10) and fast[2] == plain[2]
    np.testing.assert_array_equal(fast[0], dm[0])
    assert fast[1:] == dm[1:]
    assert fast[2] and np.max(np.abs(fast[0] - x0)) > 1e-3  # it solved, and moved


def test_skipping_dominated_starts_keeps_the_minimum():
    rng = np.random.default_rng(11)
    games = []
    for _ in range(12):
        pos = rng.uniform(-10, 10, size=(3, 2))
        vel = rng.uniform(-6, 6, size=(3, 2))
        heads = [[np.cos(a), np.sin(a)] for a in rng.uniform(0, 2 * np.pi, 3)]
        games.append(planar_game(pos.tolist(), vel.tolist(), headings=heads,
                                 thetas=list(rng.uniform(1, 10, 3))))
    def solve_all(options: SolverOptions) -> list:  # no time budget: a loaded machine
        return [PotentialSolver(CFG, options=options).solve(  # must not cut solves short
            g, deadline=time.perf_counter() + 60) for g in games]

    fast = solve_all(SolverOptions())
    full = solve_all(SolverOptions(potential_fast_path=False))
    for a, b in zip(fast, full):
        assert a.value <= b.value + 1e-6 * abs(b.value)


def test_large_problems_are_solved_by_ipopt_directly():
    n = SolverOptions().sqp_max_vars // 2 + 1  # planar agents: 2 variables each
    rng = np.random.default_rng(5)
    g = planar_game(rng.uniform(-20, 20, size=(n, 2)).tolist(),
                    rng.uniform(-5, 5, size=(n, 2)).tolist())
    assert g.n_actions > SolverOptions().sqp_max_vars
    prob = nlp.potential_problem(g.models, g.horizon_steps, CFG.max_iter)
    p = np.concatenate([g.params.reshape(-1), _glob(g)])
    x, f, ok, iters, used_fallback = prob.solve(np.zeros(g.n_actions), p, g.lower, g.upper)
    assert ok and iters >= 1 and not used_fallback
    assert f == pytest.approx(float(g.potential(x)[0]), rel=1e-9)


def test_newton_rescues_a_start_the_sqp_ends_above():
    """Decision 84 of the bench's 5-path-agent scenes (seed 0): every SQP local solve
    either failed or stopped above its start, so the predictor reported no convergence
    and the planner braked; the projected Newton rescue finds F = 271.772, below the
    exhaustive-grid reference (272.013)."""
    from pcpg_sim import bench

    cfg = bench.bench_config()
    samples = bench._decisions(5, Model.PATH, 85, warmup=0, seed=0, episode_ticks=20,
                               config=cfg, keep_games=True)
    game = samples[84].game
    res = PotentialSolver(cfg).solve(game, deadline=time.perf_counter() + 60)
    assert res.success and res.value == pytest.approx(271.7720004367, rel=1e-8)
    old = PotentialSolver(cfg, options=SolverOptions(newton=False)).solve(
        game, deadline=time.perf_counter() + 60)
    assert not old.success and old.value > res.value + 1.0
