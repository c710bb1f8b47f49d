"""Issue 7's cheaper core evaluations equal the plain ones: the vectorised reachable-set
radii, the constants shared by the games of one instant, the single-threaded BLAS."""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_planner.core import blas
from pcpg_planner.core.game import ConstantsCache, Game
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.safety import reach_radii

from .helpers import CFG, planar_game


def _loop_radii(bound, dt, steps, e_max):
    e = np.minimum(bound * dt * np.arange(1, steps + 1), e_max)
    out = np.zeros(steps)
    for k in range(1, steps + 1):
        out[k - 1] = dt * dt * sum((k - 1 - m) * e[m] for m in range(k))
    return out


@pytest.mark.parametrize("steps", [1, 4, 9])
def test_vectorised_radii_equal_the_sum_for_one_and_many_bounds(steps):
    rng = np.random.default_rng(steps)
    caps = rng.uniform(0.1, 8.0, 6)
    many = reach_radii(5.88, 0.5, steps, caps)
    assert many.shape == (6, steps)
    for cap, row in zip(caps, many):
        np.testing.assert_allclose(row, _loop_radii(5.88, 0.5, steps, cap), rtol=1e-14)
        np.testing.assert_allclose(reach_radii(5.88, 0.5, steps, cap), row, rtol=1e-14)
    np.testing.assert_allclose(reach_radii(5.88, 0.5, steps),
                               _loop_radii(5.88, 0.5, steps, np.inf), rtol=1e-14)
    if steps > 2:
        assert many[:, -1].max() > 0.0  # not vacuous


def test_games_of_one_instant_share_their_constants_and_keep_their_boxes():
    shared = ConstantsCache(size=2)
    alone = planar_game([[0.0, 0.0], [1.0, 20.0], [-3.5, 8.0]],
                        [[0.0, 5.0], [0.0, -5.0], [0.0, 4.0]])
    g = Game.build(alone.agents, alone.costs, CFG, constants=shared)
    boxed = Game.build(g.agents, g.costs, CFG, lower=np.full(6, -1.0), upper=np.full(6, 2.0),
                       constants=shared)
    assert alone._roll is not g._roll  # a game without a cache keeps its own
    assert alone._roll.pos0.tobytes() == g._roll.pos0.tobytes()
    assert boxed._roll is g._roll and boxed._selfq is g._selfq and boxed._pairc is g._pairc
    x = np.array([[0.5, -0.2, 1.0, 1.5, -1.0, 0.3]])
    assert float(boxed.potential(x)[0]) == float(g.potential(x)[0])
    assert boxed.upper[0] == 2.0 and g.upper[0] == CFG.accel_max
    with pytest.raises(ValueError):  # shared constants are read-only
        g._roll.pos0[0, 0, 0] = 1.0
    # another state is another set of constants, with its own values
    for k in range(3):
        moved = planar_game([[0.0, 1.0 + k], [1.0, 20.0], [-3.5, 8.0]],
                            [[0.0, 5.0], [0.0, -5.0], [0.0, 4.0]])
        moved = Game.build(moved.agents, moved.costs, CFG, constants=shared)
        assert moved._roll is not g._roll
        assert moved._roll.pos0[0, 0, 1] == pytest.approx(g._roll.pos0[0, 0, 1] + 1.0 + k)
    assert len(shared) == 2  # the least recently used forgotten


def test_blas_is_limited_to_one_thread_when_openblas_is_loaded():
    assert blas.limit_threads()  # NumPy's wheels bring OpenBLAS
    libs = blas.loaded_blas()
    assert libs and all(lib["num_threads"] == SolverOptions().blas_threads for lib in libs)


@pytest.mark.parametrize("agent", [0, 1, 2])
def test_solo_game_equals_a_game_built_for_the_agent_alone(agent):
    from pcpg_planner.core.game import AgentState, CostParams, Model

    agents = [AgentState("e", [0.0, 0.0], [0.0, 5.0]),
              AgentState("p", [1.0, 20.0], [0.0, -5.0], heading=[0.0, -1.0], model=Model.PATH),
              AgentState("q", [-3.5, 8.0], [0.5, 4.0], heading=[0.1, 1.0])]
    costs = [CostParams.typical(CFG, theta=t, desired_speed=v) for t, v in
             ((1.0, 5.0), (2.0, 6.0), (3.0, 4.0))]
    g = Game.build(agents, costs, CFG)
    lo, hi = np.array([-1.0, -2.0]), np.array([2.0, 1.5])
    solo = g.solo(agent, lower=lo, upper=hi)
    plain = Game(agents=(agents[agent],), costs=(costs[agent],), dt=g.dt,
                 horizon_steps=g.horizon_steps, comfort_distance=g.comfort_distance,
                 delta=g.delta, lower=lo, upper=hi)
    for a, b in zip(solo._roll, plain._roll):
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-14)
    for a, b in zip(solo._selfq, plain._selfq):
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-12)
    x = np.random.default_rng(0).uniform(-3, 3, (50, agents[agent].model.dim))
    np.testing.assert_allclose(solo.self_costs(x), plain.self_costs(x), rtol=1e-13)
    np.testing.assert_array_equal(solo.params, plain.params)
    assert np.ptp(plain.self_costs(x)) > 1.0
