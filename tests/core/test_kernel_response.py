"""The corrector's fused compiled response (:func:`pcpg_planner.core.kernel.response.respond`)
against the kernel's step-by-step flow: the same answer bit for bit (action, cost, margin,
verdict, iterations) on the planner's own corrector calls and on random ones (feasible and
infeasible grids, capsules, substeps, a slow path ego, constraints off)."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from pcpg_planner.core import paths
from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.game import Game, Model
from pcpg_planner.core.kernel import response
from pcpg_planner.core.kernel.corrector import kernel_safe_best_response
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.options import SolverOptions

from .test_kernel import random_game

CFG = PlannerConfig()


def _same(a, b) -> None:
    assert np.array_equal(np.asarray(a.action).view(np.uint64),
                          np.asarray(b.action).view(np.uint64)), (a.action, b.action)
    assert np.float64(a.cost).view(np.uint64) == np.float64(b.cost).view(np.uint64)
    assert np.float64(a.margin).view(np.uint64) == np.float64(b.margin).view(np.uint64)
    assert (a.safe, a.iterations, a.fallback_used) == (b.safe, b.iterations,
                                                       b.fallback_used)


@pytest.mark.parametrize("model", [Model.PLANAR, Model.PATH])
def test_fused_response_is_the_step_by_step_response_on_planner_inputs(model, monkeypatch):
    """80 closed-loop corrector calls of the bench (N = 2 and 5): bit for bit."""
    from pcpg_sim import bench

    calls = []

    def record(*args, **kwargs):
        calls.append((args, kwargs))
        return kernel_safe_best_response(*args, **kwargs)

    monkeypatch.setattr(paths, "safe_response", lambda options, config=None: record)
    for n in (2, 5):
        bench._decisions(n, model, 40, warmup=0, seed=3, episode_ticks=20,
                         config=bench.bench_config(), keep_games=False)
    assert len(calls) == 80
    for args, kwargs in calls:
        _same(kernel_safe_best_response(*args, **kwargs),
              kernel_safe_best_response(*args, **kwargs, fused=False))


@pytest.mark.parametrize("seed", range(24))
def test_fused_response_is_the_step_by_step_response_on_random_calls(seed, monkeypatch):
    """Random others (some on top of the ego: infeasible grids), radii, capsules, substeps,
    a slow path ego (standstill screen), constraints on and off: bit for bit, and the
    fused call answers (status 0) unless a polish needs the reference problem."""
    rng = np.random.default_rng(seed)
    model = Model.PLANAR if seed % 2 else Model.PATH
    game = random_game(rng, 2 + seed % 4, model)
    ego = game.agents[0]
    if model is Model.PATH and seed % 4 == 0:
        ego = dataclasses.replace(ego, velocity=ego.heading * rng.uniform(0.2, 3.0))
    game = Game.build([ego, *game.agents[1:]], game.costs, CFG)
    steps, m = CFG.horizon_steps, game.n_agents - 1
    pos, _ = game.rollout(rng.uniform(-2.0, 2.0, game.n_actions))
    others = np.transpose(pos[0, :, 1:, :], (1, 0, 2)).copy()
    if seed % 3 == 0:  # one other right beside the ego: nothing on the grid is safe
        others[0] = pos[0, :, 0, :] + rng.normal(0.0, 0.5, 2)
    radii = rng.uniform(0.0, 2.0, (m, steps))
    halves = rng.uniform(0.0, 3.0, (m, steps)) if seed % 2 == 0 else None
    axes = np.array([a.heading for a in game.agents[1:]])
    statuses = []
    real = response.respond

    def spy(*args):
        out = real(*args)
        statuses.append(out[0])
        return out

    monkeypatch.setattr("pcpg_planner.core.kernel.corrector.respond", spy)
    cache = ProblemCache(CFG.max_iter)
    for use, hand_off in itertools.product((True, False), (True, False)):
        kw = {"game_like": game, "cache": cache, "safe_distance": CFG.safe_distance,
              "use_constraints": use, "half_lengths": halves, "axes": axes,
              "substeps": 1 + 3 * (seed % 2),
              "options": SolverOptions(path="kernel", kernel_reference_polish=hand_off)}
        _same(kernel_safe_best_response(ego, game.costs[0], others, radii, **kw),
              kernel_safe_best_response(ego, game.costs[0], others, radii, **kw,
                                        fused=False))
    assert len(statuses) == 4 and set(statuses) <= {0, 1}
    assert statuses[1] == statuses[3] == 0  # without the hand-off the fused call answers


@pytest.mark.parametrize("seed", range(12))
def test_grid_screen_is_the_per_action_screen_bit_for_bit(seed):
    """The SIMD-ordered grid screen (actions innermost) gives :func:`~.safe.screen`'s
    costs and margins bit for bit: planar and path egos (a slow one: standstill actions),
    with and without capsules and substeps, 0 to 4 others."""
    from pcpg_planner.core.corrector import _ego_grid
    from pcpg_planner.core.kernel.corrector import ego_arrays
    from pcpg_planner.core.kernel.safe import screen

    rng = np.random.default_rng(100 + seed)
    model = Model.PLANAR if seed % 2 else Model.PATH
    game = random_game(rng, 1 + seed % 5, model)
    ego = game.agents[0]
    if model is Model.PATH:
        ego = dataclasses.replace(ego, velocity=ego.heading * rng.uniform(0.2, 3.0))
    game = Game.build([ego, *game.agents[1:]], game.costs, CFG)
    steps, m = CFG.horizon_steps, game.n_agents - 1
    pos, _ = game.rollout(rng.uniform(-2.0, 2.0, game.n_actions))
    others = np.transpose(pos[0, :, 1:, :], (1, 0, 2)).copy()
    radii = rng.uniform(0.0, 2.0, (m, steps))
    halves = rng.uniform(0.0, 3.0, (m, steps)) * (seed % 3 != 0)
    axes = np.array([a.heading for a in game.agents[1:]]).reshape(m, 2)
    grid = np.clip(_ego_grid(model, CFG.accel_max, 25), -CFG.accel_max, CFG.accel_max)
    for n_sub in (1, 4):
        e = ego_arrays(game, others, radii, halves, axes, CFG.safe_distance, n_sub)
        f, mg = response.screen_grid(grid, e)
        f_ref, mg_ref = screen(grid, e)
        assert np.array_equal(f.view(np.uint64), f_ref.view(np.uint64))
        assert mg.shape == mg_ref.shape == (grid.shape[0], m)
        assert np.array_equal(mg.view(np.uint64), mg_ref.view(np.uint64))


@pytest.mark.parametrize("model", [Model.PLANAR, Model.PATH])
def test_fused_minimiser_is_the_step_by_step_minimiser(model):
    """The predictor's fused compiled call (candidate values, starts, Newton solves, Nash
    rounds, skip rule) against the step-by-step loop on 40 random and close games each of
    N = 2..5, warm-started and K2-boxed: the same result bit for bit."""
    from pcpg_planner.core.kernel.predictor import KernelPotentialSolver

    from .test_kernel import close_game

    rng = np.random.default_rng(7 if model is Model.PLANAR else 8)
    solver = KernelPotentialSolver(CFG, ProblemCache(CFG.max_iter))
    for case in range(40):
        n = 2 + case % 4
        game = (close_game(rng, n, model) if case % 2 else
                random_game(rng, n, model, boxed=case % 4 == 0))
        warm = rng.uniform(-3.0, 3.0, game.n_actions) if case % 3 else None
        solver.fused = True
        a = solver.solve(game, warm)
        solver.fused = False
        b = solver.solve(game, warm)
        assert np.array_equal(a.actions.view(np.uint64), b.actions.view(np.uint64))
        assert np.float64(a.value).view(np.uint64) == np.float64(b.value).view(np.uint64)
        assert (a.success, a.iterations, a.local_solves, a.fallback_used) == (
            b.success, b.iterations, b.local_solves, b.fallback_used)


def test_without_the_reference_polish_the_decisions_stay_and_no_casadi_problem_is_built():
    """N = 2 path, 200 bench ticks (5 of them hand a polish to the reference with the
    option on, tools/kernel_decisions.py handoffs): with ``kernel_reference_polish`` off
    (the default) the commands and the ego actions are the same bit for bit (the
    reference solved none of those polishes) and the kernel builds no CasADi problem
    for the corrector."""
    from pcpg_sim import bench

    out = {}
    for hand_off in (True, False):
        opts = SolverOptions(path="kernel", kernel_reference_polish=hand_off)
        cache = ProblemCache(CFG.max_iter, opts)
        calls = []
        get = cache.get

        def counted(key, *args, _get=get, _calls=calls, **kwargs):
            _calls.append(key[0])
            return _get(key, *args, **kwargs)

        cache.get = counted  # type: ignore[method-assign]
        samples = []
        real = bench._sample

        def keep(dec, *args, _s=samples, _real=real, **kwargs):
            _s.append(np.concatenate([dec.command, dec.ego_action]))
            return _real(dec, *args, **kwargs)

        bench._sample = keep
        try:
            bench._decisions(2, Model.PATH, 200, warmup=20, seed=0, episode_ticks=20,
                             config=bench.bench_config(), keep_games=False, cache=cache,
                             options=opts)
        finally:
            bench._sample = real
        out[hand_off] = (np.array(samples), calls.count("safe"))
    assert out[True][1] >= 1  # on, polishes are handed over (and the problem built)
    assert out[False][1] == 0
    assert np.array_equal(out[True][0].view(np.uint64), out[False][0].view(np.uint64))


def test_fused_response_is_the_step_by_step_response_when_the_cheapest_actions_are_unsafe():
    """The fused call computes the margins of single actions in cost order and the whole
    grid's only after ``PROBES`` of them (:func:`~.response.respond`): on grids whose
    first feasible action in cost order is the cheapest, among the next ``PROBES - 1``,
    or further down (an other a few metres off the ego's own rollout, any radius), its
    answers are the step-by-step flow's (which screens every action and sorts) bit for
    bit, and every class occurs."""
    from pcpg_planner.core.corrector import _ego_grid
    from pcpg_planner.core.kernel.corrector import ego_arrays
    from pcpg_planner.core.kernel.safe import screen

    rng = np.random.default_rng(5)
    cache = ProblemCache(CFG.max_iter)
    ranks = []
    for case in range(120):
        model = Model.PLANAR if case % 2 else Model.PATH
        game = random_game(rng, 2 + case % 3, model)
        steps, m = CFG.horizon_steps, game.n_agents - 1
        pos, _ = game.rollout(np.zeros(game.n_actions))
        others = np.transpose(pos[0, :, 1:, :], (1, 0, 2)).copy()
        others[0] = pos[0, :, 0, :] + rng.uniform(-9.0, 9.0, 2)
        radii = rng.uniform(0.0, 2.0, (m, steps))
        axes = np.array([a.heading for a in game.agents[1:]])
        kw = {"game_like": game, "cache": cache, "safe_distance": CFG.safe_distance,
              "use_constraints": True, "axes": axes, "substeps": 1 + 2 * (case % 2),
              "options": SolverOptions(path="kernel")}
        ego = game.agents[0]
        _same(kernel_safe_best_response(ego, game.costs[0], others, radii, **kw),
              kernel_safe_best_response(ego, game.costs[0], others, radii, **kw,
                                        fused=False))
        e = ego_arrays(game, others, radii, np.zeros((m, steps)), axes, CFG.safe_distance,
                       kw["substeps"])
        grid = np.clip(_ego_grid(model, CFG.accel_max, 25), -CFG.accel_max, CFG.accel_max)
        f, mg = screen(grid, e)
        feasible = (mg.min(axis=1) >= 0.0)[np.argsort(f, kind="stable")]
        ranks.append(int(np.argmax(feasible)) if feasible.any() else -1)
    ranks = np.array(ranks)
    assert (ranks == 0).any() and ((ranks > 0) & (ranks < response.PROBES)).any()
    assert (ranks >= response.PROBES).any() and (ranks == -1).any()


def test_the_least_cost_passes_give_the_stable_sort_order():
    """:func:`~.response._lt` is the sort order of numba's and NumPy's stable argsort
    (NaNs last, ties by index, -0.0 equal to 0.0): repeated passes for the least value
    not yet taken, the lowest index on ties, give ``np.argsort(kind="stable")``."""
    rng = np.random.default_rng(11)
    for case in range(200):
        n = 1 + case % 40
        vals = rng.choice([0.0, -0.0, 1.0, -1.0, np.nan, np.inf, -np.inf, 2.5], n) \
            if case % 2 else rng.normal(0.0, 1.0, n)
        taken = np.zeros(n, dtype=bool)
        order = []
        for _ in range(n):
            best = -1
            for b in range(n):
                if not taken[b] and (best < 0 or response._lt(vals[b], vals[best])):
                    best = b
            taken[best] = True
            order.append(best)
        assert order == list(np.argsort(vals, kind="stable")), vals
