"""Issue 7: the incremental unilateral (Nash) screen equals evaluating every candidate in
full, for planar, path and mixed games, and the solver picks the same deviation."""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_planner.core.game import AgentState, CostParams, Game, Model
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.solver import PotentialSolver, _unilateral_batch, _unilateral_grid

from .helpers import CFG, path_game, planar_game


def _games():
    rng = np.random.default_rng(3)
    out = []
    for n in (1, 2, 5, 12):
        pos = rng.uniform(-15, 15, size=(n, 2))
        vel = rng.uniform(-6, 6, size=(n, 2))
        heads = [[np.cos(a), np.sin(a)] for a in rng.uniform(0, 2 * np.pi, n)]
        out.append(planar_game(pos.tolist(), vel.tolist(), headings=heads,
                               thetas=list(rng.uniform(1, 10, n))))
    dirs = [[0, 1], [0, -1], [1, 0], [-1, 0]]
    out.append(path_game([[1.7, -20], [-1.7, 18], [-15, -1.7], [14, 1.7]], dirs,
                         [6.0, 8.0, 5.0, 9.0], thetas=[1.0, 3.0, 7.0, 2.0]))
    mixed = [AgentState("m0", [0.0, 0.0], [0.0, 5.0]),
             AgentState("m1", [1.0, 20.0], [0.0, -5.0], heading=[0.0, -1.0], model=Model.PATH),
             AgentState("m2", [-3.0, 10.0], [1.0, 4.0], heading=[0.2, 1.0])]
    costs = [CostParams.typical(CFG, theta=t, desired_speed=5.0) for t in (1.0, 2.0, 4.0)]
    out.append(Game.build(mixed, costs, CFG))
    return out


@pytest.mark.parametrize("game", _games(), ids=lambda g: f"{g.n_agents}x{g.models[-1].value}")
def test_incremental_unilateral_values_equal_the_full_evaluation(game):
    rng = np.random.default_rng(game.n_actions)
    agent, own = _unilateral_grid(game, 7)
    assert agent.size == sum(7 ** d for d in game.dims)
    for _ in range(3):
        x = game.lower + rng.random(game.n_actions) * (game.upper - game.lower)
        inc = game.unilateral_potentials(x, agent, own)
        full = game.potential(_unilateral_batch(game, x, agent, own))
        assert inc.shape == full.shape
        np.testing.assert_allclose(inc, full, rtol=1e-11, atol=1e-9)
        # not vacuous: the candidates differ from x and from each other
        assert np.ptp(full) > 1e-3


@pytest.mark.parametrize("game", _games()[1:], ids=lambda g: f"{g.n_agents}x{g.models[-1].value}")
def test_incremental_screen_picks_the_same_deviation(game):
    s = PotentialSolver(CFG)
    x = np.zeros(game.n_actions)
    fx = float(game.potential(x)[0])
    inc = s._unilateral_improvement(game, x, fx)
    full = PotentialSolver(CFG, options=SolverOptions(incremental_nash=False)
                           )._unilateral_improvement(game, x, fx)
    assert (inc is None) == (full is None)
    if inc is not None:
        np.testing.assert_array_equal(inc, full)
        assert float(game.potential(inc)[0]) < fx


@pytest.mark.parametrize("game", _games(), ids=lambda g: f"{g.n_agents}x{g.models[-1].value}")
def test_screen_grid_is_each_agents_linspace_grid_of_its_box(game):
    rng = np.random.default_rng(1)
    lo = game.lower + rng.uniform(0.0, 1.0, game.n_actions)  # a rate-limited box
    hi = lo + rng.uniform(0.5, 2.0, game.n_actions)
    boxed = Game(agents=game.agents, costs=game.costs, dt=game.dt,
                 horizon_steps=game.horizon_steps, comfort_distance=game.comfort_distance,
                 delta=game.delta, lower=lo, upper=hi)
    agent, own = _unilateral_grid(boxed, 7)
    start = 0
    for i, sl in enumerate(boxed.slices()):
        axes = [np.linspace(a, b, 7) for a, b in zip(lo[sl], hi[sl])]
        mesh = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))
        rows = own[agent == i][:, :mesh.shape[1]]
        np.testing.assert_allclose(rows, mesh, rtol=0, atol=1e-14)
        assert np.all(rows <= hi[sl]) and np.all(rows >= lo[sl])
        start += mesh.shape[0]
    assert start == agent.size
