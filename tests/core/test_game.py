"""Items 1-2: the double integrator of eq. 33, the costs of eqs. 34-36, the strategy space."""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_planner.core.errors import PCPGError
from pcpg_planner.core.game import AgentState

from .helpers import CFG, oncoming_game, path_game, planar_game


def _step_by_step(p, v, a, dt, steps):
    ps, vs = [], []
    for _ in range(steps):
        p = p + v * dt  # eq. 33: position first uses the old velocity
        v = v + a * dt
        ps.append(p)
        vs.append(v)
    return np.array(ps), np.array(vs)


def test_planar_rollout_matches_eq33_step_by_step():
    g = planar_game([[1.0, 2.0], [3.0, -1.0]], [[0.5, 4.0], [-1.0, 0.0]])
    a = np.array([0.7, -1.2, 2.0, 0.3])
    pos, vel = g.rollout(a)
    for i, (p0, v0) in enumerate([([1.0, 2.0], [0.5, 4.0]), ([3.0, -1.0], [-1.0, 0.0])]):
        ps, vs = _step_by_step(np.array(p0), np.array(v0), a[2 * i:2 * i + 2], CFG.dt, 4)
        np.testing.assert_allclose(pos[0, :, i], ps, atol=1e-12)
        np.testing.assert_allclose(vel[0, :, i], vs, atol=1e-12)


def test_path_agent_moves_only_along_its_path():
    g = path_game([[0.0, -20.0]], [[0.0, 1.0]], [8.0])
    pos, vel = g.rollout(np.array([-2.0]))
    assert np.allclose(pos[0, :, 0, 0], 0.0)
    ps, vs = _step_by_step(np.array([0.0, -20.0]), np.array([0.0, 8.0]), np.array([0.0, -2.0]),
                           CFG.dt, 4)
    np.testing.assert_allclose(pos[0, :, 0], ps, atol=1e-12)
    np.testing.assert_allclose(vel[0, :, 0], vs, atol=1e-12)
    assert g.dims == (1,)


def test_dt_is_a_parameter():
    import dataclasses

    cfg = dataclasses.replace(CFG, dt=0.1, horizon_steps=20)
    g = planar_game([[0.0, 0.0]], [[0.0, 1.0]], cfg=cfg)
    pos, _ = g.rollout(np.array([0.0, 1.0]))
    # after 2 s: p = v0 t + a dt^2 k(k-1)/2 = 2 + 0.01 * 190 = 3.9
    assert pos[0, -1, 0, 1] == pytest.approx(2.0 + 0.01 * 190)


def test_self_cost_by_hand():
    # one agent heading +y at 5 m/s on its lane, zero action: zero cost
    g = planar_game([[0.0, 0.0]], [[0.0, 5.0]])
    assert g.self_costs(np.zeros(2))[0, 0] == pytest.approx(0.0)
    # lateral offset 1 m from its lane point, lateral speed 1 m/s, speed 4 m/s
    g = planar_game([[0.0, 0.0]], [[1.0, 4.0]])
    object.__setattr__(g.agents[0], "lane_point", np.array([-1.0, 0.0]))
    cost = g.self_costs(np.zeros(2))[0, 0]
    expected = 0.0
    for k in range(1, 5):
        lat = 1.0 + k * CFG.dt * 1.0
        expected += CFG.q_lat * lat**2 + CFG.r_lat * 1.0 + CFG.r_lon * 1.0
    assert cost == pytest.approx(expected)


def test_pair_cost_by_hand_and_symmetric():
    g = oncoming_game(offset=1.0, gap=20.0)
    a = np.zeros(4)
    pair = g.pair_costs(a)[0]
    expected = 0.0
    for k in range(1, 5):
        dy = 20.0 - 10.0 * k * CFG.dt
        expected += CFG.comfort_distance**2 / (1.0 + dy**2 + CFG.delta)
    assert pair[0, 1] == pytest.approx(expected)
    assert pair[1, 0] == pytest.approx(pair[0, 1])
    assert pair[0, 0] == 0.0


def test_agent_cost_is_theta_self_plus_pairs():
    g = oncoming_game(theta2=7.0)
    a = np.array([0.3, -0.2, -1.0, 0.5])
    j = g.agent_costs(a)[0]
    s = g.self_costs(a)[0]
    p = g.pair_costs(a)[0]
    assert j[1] == pytest.approx(7.0 * s[1] + p[1, 0])
    assert j[0] == pytest.approx(1.0 * s[0] + p[0, 1])


def test_strategy_space_is_the_box():
    g = oncoming_game()
    assert np.all(g.lower == -CFG.accel_max) and np.all(g.upper == CFG.accel_max)
    np.testing.assert_array_equal(g.clip(np.array([5.0, -9.0, 1.0, 0.0])), [3.0, -3.0, 1.0, 0.0])


def test_bad_agent_state_is_refused_with_its_value():
    with pytest.raises(PCPGError, match="not finite"):
        AgentState(id="x", position=[np.nan, 0.0], velocity=[0.0, 0.0])
    with pytest.raises(PCPGError, match="2 components"):
        AgentState(id="x", position=[0.0, 0.0, 1.0], velocity=[0.0, 0.0])
