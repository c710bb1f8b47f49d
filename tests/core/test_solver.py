"""Items 4-5: Algorithm 2 finds the global minimiser (checked against an exhaustive grid),
problems are built once, the minimiser is a PSNE, and best-response dynamics (Algorithm 1)
reaches a PSNE too."""

from __future__ import annotations

import time

import numpy as np
import pytest

from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.solver import (
    PotentialSolver,
    best_response,
    best_response_dynamics,
    reference_minimum,
)

from .helpers import CFG, oncoming_game, path_game, planar_game


def _random_planar(rng, n):
    pos = rng.uniform(-8, 8, size=(n, 2))
    vel = rng.uniform(-6, 6, size=(n, 2))
    ang = rng.uniform(0, 2 * np.pi, size=n)
    heads = [[np.cos(a), np.sin(a)] for a in ang]
    thetas = list(rng.uniform(1, 10, size=n))
    return planar_game(pos.tolist(), vel.tolist(), headings=heads, thetas=thetas)


def _random_intersection(rng, n):
    dirs = [[0, 1], [0, -1], [1, 0], [-1, 0], [0, 1]][:n]
    starts = []
    for direction in dirs:
        d = np.asarray(direction, float)
        starts.append((-d * rng.uniform(8, 25) + rng.uniform(-1, 1, 2) * np.abs(d[::-1])).tolist())
    speeds = list(rng.uniform(4, 12, size=n))
    return path_game(starts, dirs, speeds, thetas=list(rng.uniform(1, 30, n)))


@pytest.mark.parametrize("kind,n,count", [("planar", 2, 25), ("path", 3, 15), ("path", 5, 4)])
def test_fast_solver_matches_the_exhaustive_grid_reference(kind, n, count):
    rng = np.random.default_rng(7)
    solver = PotentialSolver(CFG)
    misses = []
    for _ in range(count):
        g = _random_planar(rng, n) if kind == "planar" else _random_intersection(rng, n)
        fast = solver.solve(g)
        _, ref = reference_minimum(g, solver, points=11 if g.n_actions <= 4 else 7)
        assert fast.value <= ref + 1e-6 * max(1.0, abs(ref)) or misses.append((fast.value, ref))
    assert not misses, f"fast solver above the grid reference: {misses}"


def test_problems_are_built_once_and_reused():
    cache = ProblemCache(CFG.max_iter)
    solver = PotentialSolver(CFG, cache)
    for off in (0.3, 1.0, 1.7):
        solver.solve(oncoming_game(offset=off))
    assert len(cache) == 1
    solver.solve(path_game([[0, -10]], [[0, 1]], [5.0]))
    assert len(cache) == 2


def test_solution_stays_in_the_box_and_reports_its_work():
    g = oncoming_game(offset=0.2, gap=9.0)
    r = PotentialSolver(CFG).solve(g)
    assert np.all(r.actions >= g.lower - 1e-12) and np.all(r.actions <= g.upper + 1e-12)
    assert r.success and r.local_solves >= 1 and r.iterations >= 1
    assert r.value == pytest.approx(float(g.potential(r.actions)[0]))


def test_an_expired_deadline_is_flagged_and_changes_no_work():
    g = oncoming_game()
    late = PotentialSolver(CFG).solve(g, deadline=0.0)  # expired before it started
    free = PotentialSolver(CFG).solve(g, deadline=time.perf_counter() + 60.0)
    assert late.budget_exceeded and not free.budget_exceeded
    assert late.local_solves == free.local_solves >= 1 and late.iterations == free.iterations
    assert late.actions.tobytes() == free.actions.tobytes() and late.value == free.value


def _nash_gaps(g, solver, a):
    costs = g.agent_costs(a)[0]
    return [costs[i] - best_response(g, solver, i, a)[1] for i in range(g.n_agents)]


@pytest.mark.parametrize("seed", range(6))
def test_potential_minimiser_is_a_psne(seed):
    rng = np.random.default_rng(100 + seed)
    g = _random_planar(rng, 2) if seed % 2 else _random_intersection(rng, 4)
    solver = PotentialSolver(CFG)
    a = solver.solve(g).actions
    gaps = _nash_gaps(g, solver, a)
    assert max(gaps) <= 1e-6, f"an agent gains {max(gaps)} by deviating alone"


def test_nash_check_is_not_vacuous():
    g = oncoming_game(offset=0.3, gap=10.0)
    solver = PotentialSolver(CFG)
    a = np.zeros(4)  # nobody reacts: not an equilibrium
    assert max(_nash_gaps(g, solver, a)) > 1e-2


@pytest.mark.parametrize("seed", range(4))
def test_best_response_dynamics_reaches_a_psne(seed):
    rng = np.random.default_rng(200 + seed)
    g = _random_planar(rng, 2) if seed % 2 else _random_intersection(rng, 3)
    solver = PotentialSolver(CFG)
    br = best_response_dynamics(g, solver)
    assert br.converged
    assert br.optimizations >= 2 * g.n_agents
    scale = max(1.0, float(np.abs(g.agent_costs(br.actions)).max()))
    assert max(_nash_gaps(g, solver, br.actions)) <= 1e-6 * scale
    # a PSNE of a potential game is at least a stationary point of F: never below the
    # global minimum
    assert g.potential(br.actions)[0] >= solver.solve(g).value - 1e-6
