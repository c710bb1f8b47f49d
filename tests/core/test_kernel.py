"""The compiled decision kernel against the NumPy/CasADi reference path.

Same math: the kernel's potential, derivatives, candidate screen and unilateral screen
equal the reference's to rounding on random games (planar and path, N = 2..5). Same
answers: the kernel's potential minimiser reaches the reference's minimum (within 1e-6
relative) on at least 99% of random and closed-loop games, and its safe best response
gives the reference's action on the planner's own corrector inputs.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pcpg_planner.core import paths
from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.corrector import safe_best_response
from pcpg_planner.core.game import AgentState, CostParams, Game, Model
from pcpg_planner.core.kernel import jit
from pcpg_planner.core.kernel.corrector import kernel_safe_best_response
from pcpg_planner.core.kernel.potential import (
    arrays_of,
    box_newton,
    derivatives,
    potential_batch,
    unilateral_best,
)
from pcpg_planner.core.kernel.predictor import KernelPotentialSolver
from pcpg_planner.core.newton import box_newton as reference_newton
from pcpg_planner.core.newton import potential_derivatives
from pcpg_planner.core.solver import PotentialSolver, _unilateral_grid

CFG = PlannerConfig()


def random_game(rng: np.random.Generator, n: int, model: Model, *, boxed: bool = False
                ) -> Game:
    """Agents anywhere within 40 m of the origin, any heading, speeds 0-12 m/s, theta
    0.3-3, desired speeds 0-10 m/s; ``boxed``: random sub-boxes of [-3, 3] (K2 boxes)."""
    agents, costs = [], []
    for i in range(n):
        ang = rng.uniform(0.0, 2.0 * np.pi)
        head = np.array([np.cos(ang), np.sin(ang)])
        vel = head * rng.uniform(0.0, 12.0)
        if model is Model.PLANAR:
            vel = vel + rng.normal(0.0, 0.5, 2)
        agents.append(AgentState(f"a{i}", rng.uniform(-40.0, 40.0, 2), vel, heading=head,
                                 lane_point=rng.uniform(-40.0, 40.0, 2), model=model))
        costs.append(CostParams.typical(CFG, theta=rng.uniform(0.3, 3.0),
                                        desired_speed=rng.uniform(0.0, 10.0)))
    na = n * model.dim
    lo = hi = None
    if boxed:
        centre = rng.uniform(-3.0, 3.0, na)
        width = rng.uniform(0.2, 3.0, na)
        lo = np.clip(centre - width, -3.0, 3.0)
        hi = np.clip(centre + width, -3.0, 3.0)
    return Game.build(agents, costs, CFG, lower=lo, upper=hi)


def close_game(rng: np.random.Generator, n: int, model: Model) -> Game:
    """Agents within 15 m of each other (strong interaction, several local minima)."""
    game = random_game(rng, n, model)
    agents = [dataclasses.replace(a, position=rng.uniform(-15.0, 15.0, 2),
                                  lane_point=None) for a in game.agents]
    return Game.build(agents, game.costs, CFG)


game_args = st.tuples(st.integers(0, 2**32 - 1), st.integers(2, 5),
                      st.sampled_from([Model.PLANAR, Model.PATH]), st.booleans())


@settings(max_examples=60, deadline=None)
@given(game_args)
def test_kernel_potential_equals_the_reference(args):
    seed, n, model, boxed = args
    rng = np.random.default_rng(seed)
    game = random_game(rng, n, model, boxed=boxed)
    xs = game.lower + rng.random((40, game.n_actions)) * (game.upper - game.lower)
    ref = game.potential(xs)
    got = potential_batch(xs, arrays_of(game))
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=0.0)


@settings(max_examples=40, deadline=None)
@given(game_args)
def test_kernel_derivatives_equal_the_reference(args):
    seed, n, model, boxed = args
    rng = np.random.default_rng(seed)
    game = random_game(rng, n, model, boxed=boxed)
    x = game.lower + rng.random(game.n_actions) * (game.upper - game.lower)
    f, g, h = derivatives(x, arrays_of(game))
    f_r, g_r, h_r = potential_derivatives(game, x)
    assert f == pytest.approx(f_r, rel=1e-9)
    scale = max(1.0, float(np.abs(g_r).max()))
    np.testing.assert_allclose(g, g_r, rtol=0.0, atol=1e-9 * scale)
    np.testing.assert_allclose(h, h_r, rtol=0.0, atol=1e-9 * max(1.0, float(np.abs(h_r).max())))


@settings(max_examples=40, deadline=None)
@given(game_args)
def test_kernel_candidates_and_nash_screen_equal_the_reference(args):
    seed, n, model, boxed = args
    rng = np.random.default_rng(seed)
    game = random_game(rng, n, model, boxed=boxed)
    warm = game.clip(rng.uniform(-3.0, 3.0, game.n_actions))
    ref, ker = PotentialSolver(CFG), KernelPotentialSolver(CFG)
    np.testing.assert_array_equal(ker.candidates(game, warm), ref.candidates(game, warm))
    x = game.lower + rng.random(game.n_actions) * (game.upper - game.lower)
    fx = float(game.potential(x)[0])
    agent, own = _unilateral_grid(game, CFG.nash_screen_points)
    vals = game.unilateral_potentials(x, agent, own, base=fx)
    best, i, o0, o1 = unilateral_best(x, fx, arrays_of(game), game.lower, game.upper,
                                      CFG.nash_screen_points)
    k = int(np.argmin(vals))
    assert best == pytest.approx(vals[k], rel=1e-9)
    # the same deviation, unless two grid points tie to rounding
    if abs(np.partition(vals, 1)[1] - vals[k]) > 1e-9 * abs(vals[k]):
        assert i == agent[k]
        np.testing.assert_allclose([o0, o1][:game.dims[i]], own[k, :game.dims[i]])


@pytest.mark.parametrize("model", [Model.PLANAR, Model.PATH])
def test_kernel_newton_ends_where_the_reference_newton_ends(model):
    rng = np.random.default_rng(5)
    for _ in range(30):
        game = close_game(rng, int(rng.integers(2, 6)), model)
        x0 = game.lower + rng.random(game.n_actions) * (game.upper - game.lower)
        ref = reference_newton(game, x0, game.lower, game.upper, max_iter=40)
        x, f, ok, _ = box_newton(x0, game.lower, game.upper, arrays_of(game), 40, 1e-9)
        assert ok == ref.success
        assert f == pytest.approx(ref.f, rel=1e-9)
        np.testing.assert_allclose(x, ref.x, atol=1e-6)


def test_kernel_minimiser_reaches_the_reference_minimum():
    """>= 99% of 240 random games (planar and path, N = 2..5, free and K2-like boxes,
    spread out and close together) end at the reference's minimum within 1e-6 relative;
    where they differ, the rate of games where the kernel is worse is reported too."""
    rng = np.random.default_rng(2026)
    ref, ker = PotentialSolver(dataclasses.replace(CFG, time_budget=10.0)), \
        KernelPotentialSolver(CFG)
    same = worse = total = 0
    for model in (Model.PLANAR, Model.PATH):
        for n in (2, 3, 4, 5):
            for k in range(30):
                game = (close_game(rng, n, model) if k % 2 else
                        random_game(rng, n, model, boxed=k % 3 == 0))
                a, b = ker.solve(game), ref.solve(game)
                assert a.success
                assert a.value == pytest.approx(float(game.potential(a.actions)[0]), rel=1e-12)
                total += 1
                same += abs(a.value - b.value) <= 1e-6 * abs(b.value)
                worse += a.value > b.value + 1e-6 * abs(b.value)
    assert total == 240
    assert same / total >= 0.99, (same, worse, total)
    assert worse / total <= 0.01


@pytest.mark.parametrize("model", [Model.PLANAR, Model.PATH])
def test_kernel_safe_response_equals_the_reference_on_planner_inputs(model, monkeypatch):
    """The planner's own corrector calls of closed-loop ticks (N = 2 and 5): the kernel's
    action equals the reference's to 1e-6 and the verdicts agree on >= 99%, its cost is
    never above the reference's by more than 1e-6 relative (the reference may end up to
    1e-7 m inside an active constraint), and it is always safe when
    the reference is."""
    from pcpg_sim import bench

    calls = []

    def record(*args, **kwargs):
        calls.append((args, kwargs))
        return safe_best_response(*args, **kwargs)

    monkeypatch.setattr(paths, "safe_response", lambda options, config=None: record)
    for n in (2, 5):
        bench._decisions(n, model, 40, warmup=0, seed=3, episode_ticks=20,
                         config=bench.bench_config(), keep_games=False)
    assert len(calls) == 80
    agree = 0
    for args, kwargs in calls:
        r = safe_best_response(*args, **kwargs)
        k = kernel_safe_best_response(*args, **kwargs)
        assert k.cost <= r.cost + 1e-6 * max(1.0, abs(r.cost))
        assert k.safe or not r.safe
        agree += (np.max(np.abs(k.action - r.action)) <= 1e-6 and k.safe == r.safe)
    assert agree / len(calls) >= 0.99


@pytest.mark.parametrize("seed", range(6))
def test_kernel_screen_judges_a_stopping_path_ego_as_the_reference(seed):
    """A path ego's action grid at low speed holds actions whose rollout would back it up;
    the compiled screen judges them, as the reference's ``EgoScreen``, on the standstill
    motion: the same costs and margins to rounding, for every action of the grid, with
    capsules, substeps and the ego's lane point off its position."""
    from pcpg_planner.core.corrector import EgoScreen, _ego_grid
    from pcpg_planner.core.kernel.corrector import ego_arrays
    from pcpg_planner.core.kernel.safe import screen

    rng = np.random.default_rng(seed)
    game = random_game(rng, 3, Model.PATH)
    ego = dataclasses.replace(game.agents[0], velocity=game.agents[0].heading
                              * rng.uniform(0.2, 3.0))
    game = Game.build([ego, *game.agents[1:]], game.costs, CFG)
    steps = CFG.horizon_steps
    pos, _ = game.rollout(rng.uniform(-1.0, 1.0, game.n_actions))
    others = np.transpose(pos[0, :, 1:, :], (1, 0, 2))
    radii = rng.uniform(0.0, 2.0, (2, steps))
    halves = rng.uniform(0.0, 3.0, (2, steps))
    axes = np.array([a.heading for a in game.agents[1:]])
    v0 = ego.speed_along
    lo = np.array([max(-CFG.accel_max, -v0 / CFG.dt)])
    grid = np.clip(_ego_grid(Model.PATH, CFG.accel_max, 25), lo, CFG.accel_max)
    backs = v0 + steps * CFG.dt * grid[:, 0] < 0.0
    assert backs.sum() >= 3  # the screen meets such actions
    for n_sub in (1, 4):
        ref = EgoScreen.build(ego, game.costs[0], game.solo(0), others, radii, halves, axes,
                              CFG.safe_distance, n_sub)
        f_ref, m_ref = ref.evaluate(grid, each=True)
        e = ego_arrays(game, others, radii, halves, axes, CFG.safe_distance, n_sub)
        f, m = screen(grid, e)
        np.testing.assert_allclose(f, f_ref, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(m, m_ref, rtol=1e-12, atol=1e-9)


def test_cache_directory_precedence(tmp_path, monkeypatch):
    mine, numba_dir, xdg = tmp_path / "mine", tmp_path / "numba", tmp_path / "xdg"
    monkeypatch.setenv(jit.CACHE_ENV, str(mine))
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(numba_dir))
    monkeypatch.setenv("XDG_CACHE_HOME", str(xdg))
    assert jit._choose_cache_dir() == mine
    monkeypatch.delenv(jit.CACHE_ENV)
    assert jit._choose_cache_dir() == numba_dir
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    assert jit._choose_cache_dir() == xdg / "pcpg" / "numba"
    # an unwritable choice is passed over
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv(jit.CACHE_ENV, str(blocker / "below"))
    assert jit._choose_cache_dir() == xdg / "pcpg" / "numba"
    assert Path(jit.cache_dir()).is_dir()


def test_the_cache_is_keyed_on_every_kernel_source(tmp_path):
    """numba re-validates a cached function against its own file only; the kernel's cache
    directory is named by a hash of all its files, so an edit of a callee in another file
    (safe.py for response.py's respond) never loads the old machine code."""
    package = Path(jit.__file__).parent
    assert jit.cache_dir().name == f"kernel-{jit.sources_fingerprint()}"
    copy = tmp_path / "kernel"
    copy.mkdir()
    for src in package.glob("*.py"):
        (copy / src.name).write_bytes(src.read_bytes())
    before = jit.sources_fingerprint(copy)
    assert before == jit.sources_fingerprint()
    with (copy / "safe.py").open("a") as f:
        f.write("# an edit\n")
    assert jit.sources_fingerprint(copy) != before
    # a child process inherits NUMBA_CACHE_DIR = that subdirectory and keeps it
    assert jit._kernel_dir(jit.cache_dir(), jit.sources_fingerprint()) == jit.cache_dir()
    assert jit._kernel_dir(tmp_path, "0" * 16) == tmp_path / f"kernel-{'0' * 16}"


def test_the_kernel_path_is_chosen_by_the_options_or_the_cache():
    from pcpg_planner.core.nlp import ProblemCache
    from pcpg_planner.core.options import SolverOptions
    from pcpg_planner.core.planner import PCPGPlanner

    kernel = SolverOptions(path="kernel")
    by_options = PCPGPlanner(CFG, options=kernel)
    by_cache = PCPGPlanner(CFG, cache=ProblemCache(CFG.max_iter, kernel))
    for planner in (by_options, by_cache):
        assert isinstance(planner.solver, KernelPotentialSolver)
        assert planner.corrector.safe_response is kernel_safe_best_response
    reference = PCPGPlanner(CFG)
    assert isinstance(reference.solver, PotentialSolver)
    assert reference.corrector.safe_response is safe_best_response
    with pytest.raises(ValueError, match="'compiled' is not one of 'reference', 'kernel'"):
        SolverOptions(path="compiled")


def test_a_recorded_study_refuses_the_kernel_path():
    from pcpg_sim.cli import main as pcpg_main

    with pytest.raises(SystemExit, match="--path kernel is for the sampled studies"):
        pcpg_main(["study", "merge", "--path", "kernel"])


@pytest.mark.parametrize("model", [Model.PLANAR, Model.PATH])
def test_newton_at_its_cap_counts_a_rounding_floor_stall_as_converged(model):
    """Both Newton methods count a solve that reaches its cap as converged exactly when
    its projected gradient is within 1e-6 of the start's gradient scale (tol = 0 here, so
    every solve reaches the cap): a stall at the rounding floor of F is not a failure."""
    rng = np.random.default_rng(7)
    verdicts = []
    for _ in range(12):
        game = close_game(rng, int(rng.integers(2, 6)), model)
        x0 = game.lower + rng.random(game.n_actions) * (game.upper - game.lower)
        _, g0, _ = derivatives(np.clip(x0, game.lower, game.upper), arrays_of(game))
        scale = max(1.0, float(np.max(np.abs(g0))))
        for cap in (1, 40):
            ref = reference_newton(game, x0, game.lower, game.upper, max_iter=cap, tol=0.0)
            x, _, ok, _ = box_newton(x0, game.lower, game.upper, arrays_of(game), cap, 0.0)
            _, g, _ = derivatives(x, arrays_of(game))
            err = float(np.max(np.abs(x - np.clip(x - g, game.lower, game.upper))))
            assert ok == (err <= 1e-6 * scale) == ref.success, (cap, err / scale)
            verdicts.append((cap, ok))
    assert (40, True) in verdicts and (1, False) in verdicts  # both verdicts occur
