"""Item 3: the potential of Theorem 1 (eq. 10): dJ_i/da_i = dF/da_i for every agent,
on random states and agent counts (hypothesis), and the CasADi and NumPy expressions
of F and J_i agree; the same on curved games (issue 16: every agent on an arc lane with
road edges, the barrier active, core/frenet.py)."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pcpg_planner.core.frenet import cas_frames
from pcpg_planner.core.game import AgentState, CostParams, Game, Model
from pcpg_planner.core.lanes import LanePath
from pcpg_planner.core.nlp import symbolic_costs

from .helpers import CFG

coord = st.floats(-30, 30, allow_nan=False)
speed = st.floats(-10, 10, allow_nan=False)


@st.composite
def games(draw, cover=False):
    """Random games; ``cover``: with 2-4 footprint circles per car of random sizes."""
    n = draw(st.integers(2, 4 if cover else 5))
    model = draw(st.sampled_from([Model.PLANAR, Model.PATH]))
    circles = draw(st.integers(2, 4)) if cover else 1
    agents, costs = [], []
    for i in range(n):
        ang = draw(st.floats(0, 2 * np.pi))
        h = np.array([np.cos(ang), np.sin(ang)])
        v = h * draw(speed) if model is Model.PATH else np.array([draw(speed), draw(speed)])
        size = ({"length": draw(st.floats(2.0, 12.0)), "width": draw(st.floats(1.0, 3.0))}
                if cover else {})
        agents.append(AgentState(id=f"a{i}", position=[draw(coord), draw(coord)], velocity=v,
                                 heading=h, model=model, **size))
        costs.append(CostParams(theta=draw(st.floats(0.1, 100)),
                                desired_speed=draw(st.floats(0, 15)),
                                q_lon=draw(st.floats(0, 1)), q_lat=draw(st.floats(0, 1)),
                                r_lon=draw(st.floats(0.01, 2)), r_lat=draw(st.floats(0.01, 2))))
    cfg = dataclasses.replace(CFG, footprint_circles=circles) if cover else CFG
    return Game.build(agents, costs, cfg)


def arc_through(p, h, radius, left_turn, span=60.0, points=40):
    """A polyline arc through ``p`` tangent to ``h``, ``span`` m of it either side."""
    n = np.array([-h[1], h[0]]) * (1.0 if left_turn else -1.0)
    centre = np.asarray(p, float) + radius * n
    start = np.arctan2(p[1] - centre[1], p[0] - centre[0])
    ang = start + (1.0 if left_turn else -1.0) * np.linspace(-span, span, points) / radius
    return np.stack([centre[0] + radius * np.cos(ang), centre[1] + radius * np.sin(ang)], 1)


@st.composite
def curved_games(draw):
    """Games of agents on arc lanes (radius 20-200 m) with offsets and road edges
    (0.5-4 m from the centreline, margin 0-1 m): the barrier is active often."""
    game = draw(games())
    agents, costs = [], []
    for a, c in zip(game.agents, game.costs):
        lane = LanePath(arc_through(a.position, a.heading, draw(st.floats(20, 200)),
                                    draw(st.booleans())),
                        offset=draw(st.floats(-1, 1)), left=draw(st.floats(0.5, 4)),
                        right=draw(st.floats(0.5, 4)))
        agents.append(AgentState(id=a.id, position=a.position, velocity=a.velocity,
                                 heading=a.heading, model=a.model, lane=lane))
        costs.append(CostParams(**{**c.__dict__, "edge_weight": draw(st.floats(0, 50)),
                                   "edge_margin": draw(st.floats(0, 1))}))
    return Game.build(agents, costs, CFG)


def _params(game):
    frames = [cas_frames(game.frames).reshape(-1)] if game.curved else []
    return np.concatenate([game.params.reshape(-1), *frames,
                           [game.dt, game.comfort_distance**2, game.delta]])


@settings(max_examples=40, deadline=None)
@given(curved_games(), st.data())
def test_potential_property_on_curved_games_with_edges(game, data):
    """The barrier depends on agent i's own trajectory only, so it is part of J_self_i
    and F stays an exact potential: dJ_i/da_i = dF/da_i, and a unilateral change of J_i
    equals that of F."""
    a = np.array([data.draw(st.floats(-3, 3)) for _ in range(game.n_actions)])
    grad_f, grad_j, _, _ = _gradient_functions(game)
    p = _params(game)
    gf = np.asarray(grad_f(a, p)).reshape(-1)
    for i, sl in enumerate(game.slices()):
        gj = np.asarray(grad_j[i](a, p)).reshape(-1)
        scale = 1.0 + np.max(np.abs(gf[sl]))
        assert np.max(np.abs(gj[sl] - gf[sl])) <= 1e-9 * scale
        b = a.copy()
        b[sl] = [data.draw(st.floats(-3, 3)) for _ in range(sl.stop - sl.start)]
        dj = game.agent_costs(b)[0, i] - game.agent_costs(a)[0, i]
        df = game.potential(b)[0] - game.potential(a)[0]
        assert abs(dj - df) <= 1e-9 * (1.0 + abs(df) + abs(game.potential(a)[0]))


@settings(max_examples=30, deadline=None)
@given(curved_games(), st.data())
def test_numpy_and_casadi_expressions_agree_on_curved_games(game, data):
    a = np.array([data.draw(st.floats(-3, 3)) for _ in range(game.n_actions)])
    _, _, fun_f, fun_j = _gradient_functions(game)
    p = _params(game)
    f_np = game.potential(a)[0]
    assert abs(float(fun_f(a, p)) - f_np) <= 1e-9 * (1 + abs(f_np))
    np.testing.assert_allclose(np.asarray(fun_j(a, p)).reshape(-1), game.agent_costs(a)[0],
                               rtol=1e-9, atol=1e-9)


def _gradient_functions(game):
    x, p, f, costs = symbolic_costs(game.models, game.horizon_steps, curved=game.curved)
    grad_f = ca.Function("gf", [x, p], [ca.gradient(f, x)])
    grad_j = [ca.Function(f"gj{i}", [x, p], [ca.gradient(j, x)]) for i, j in enumerate(costs)]
    fun_f = ca.Function("f", [x, p], [f])
    fun_j = ca.Function("j", [x, p], [ca.vertcat(*costs)])
    return grad_f, grad_j, fun_f, fun_j


@settings(max_examples=60, deadline=None)
@given(games(), st.data())
def test_potential_property_on_random_games(game, data):
    a = np.array([data.draw(st.floats(-3, 3)) for _ in range(game.n_actions)])
    grad_f, grad_j, _, _ = _gradient_functions(game)
    p = np.concatenate([game.params.reshape(-1), [game.dt, game.comfort_distance**2, game.delta]])
    gf = np.asarray(grad_f(a, p)).reshape(-1)
    for i, sl in enumerate(game.slices()):
        gj = np.asarray(grad_j[i](a, p)).reshape(-1)
        scale = 1.0 + np.max(np.abs(gf[sl]))
        assert np.max(np.abs(gj[sl] - gf[sl])) <= 1e-9 * scale


def test_the_check_detects_a_cost_with_no_potential():
    """The check is not vacuous: if agent 0 weighs the pair term twice (J_01 != J_10 in
    effect), F of eq. 10 is no longer a potential and the gradients differ."""
    from .helpers import oncoming_game

    g = oncoming_game(offset=0.5, gap=8.0)
    a = np.array([0.5, -0.3, -0.2, 0.1])
    x, p, f, costs = symbolic_costs(g.models, g.horizon_steps)
    pair = costs[0] + costs[1] - f  # J_01 for two agents
    pv = np.concatenate([g.params.reshape(-1), [g.dt, g.comfort_distance**2, g.delta]])
    good = ca.Function("g", [x, p], [ca.gradient(costs[0], x) - ca.gradient(f, x)])
    bad = ca.Function("b", [x, p], [ca.gradient(costs[0] + pair, x) - ca.gradient(f, x)])
    assert np.max(np.abs(np.asarray(good(a, pv))[:2])) < 1e-9
    assert np.max(np.abs(np.asarray(bad(a, pv))[:2])) > 1e-3


@settings(max_examples=40, deadline=None)
@given(games(), st.data())
def test_numpy_and_casadi_expressions_agree(game, data):
    a = np.array([data.draw(st.floats(-3, 3)) for _ in range(game.n_actions)])
    _, _, fun_f, fun_j = _gradient_functions(game)
    p = np.concatenate([game.params.reshape(-1), [game.dt, game.comfort_distance**2, game.delta]])
    f_np = game.potential(a)[0]
    assert abs(float(fun_f(a, p)) - f_np) <= 1e-9 * (1 + abs(f_np))
    np.testing.assert_allclose(np.asarray(fun_j(a, p)).reshape(-1), game.agent_costs(a)[0],
                               rtol=1e-9, atol=1e-9)
