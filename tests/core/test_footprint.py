"""Issue 16, footprints: the circle cover of a car's rectangle (core/footprint.py), the
cover's pair cost (still an exact potential game), and the corrector's circle-pair
safety, so a 5 m car is never "safe" at 4.9 m centre distance behind another."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pcpg_planner.core import paths
from pcpg_planner.core.corrector import safe_best_response
from pcpg_planner.core.footprint import body_axis, circle_offsets, circle_radius
from pcpg_planner.core.game import AgentState, CostParams, Game, Model
from pcpg_planner.core.newton import potential_derivatives
from pcpg_planner.core.nlp import symbolic_costs
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.planner import Observation, PCPGPlanner

from .helpers import CFG
from .test_potential import games

COVER = dataclasses.replace(CFG, footprint_circles=3)


def _p(game):
    return np.concatenate([game.params.reshape(-1),
                           [game.dt, game.comfort_distance**2, game.delta],
                           game.cover_params()])


def test_the_circles_cover_the_rectangle_and_no_more_than_needed():
    length, width, n = 5.0, 2.0, 3
    axis = np.array([np.cos(0.4), np.sin(0.4)])
    nrm = np.array([-axis[1], axis[0]])
    offs, r = circle_offsets(length, axis, n), circle_radius(length, width, n)
    assert r == np.hypot(5.0 / 6.0, 1.0)
    np.testing.assert_allclose(offs, np.outer([-5.0 / 3.0, 0.0, 5.0 / 3.0], axis), atol=1e-12)
    g = np.linspace(-0.5, 0.5, 41)
    pts = (g[:, None, None] * length * axis + g[None, :, None] * width * nrm).reshape(-1, 2)
    near = np.min(np.linalg.norm(pts[:, None] - offs[None], axis=2), axis=1)
    assert near.max() <= r + 1e-12  # every point of the rectangle is in a circle
    assert near.max() >= r - 1e-9  # and the corners touch the circles' edges: r is tight


def test_body_axis_is_the_velocity_direction_when_moving_else_the_lane():
    np.testing.assert_allclose(body_axis([3.0, 4.0], [0.0, 1.0]), [0.6, 0.8])
    np.testing.assert_allclose(body_axis([0.1, 0.2], [1.0, 0.0]), [1.0, 0.0])


@settings(max_examples=40, deadline=None)
@given(games(cover=True), st.data())
def test_the_cover_keeps_an_exact_potential_game(game, data):
    """dJ_i/da_i = dF/da_i for every agent with the circle-pair J_ij (Theorem 1)."""
    a = np.array([data.draw(st.floats(-3, 3)) for _ in range(game.n_actions)])
    x, p, f, costs = symbolic_costs(game.models, game.horizon_steps, game.footprint_circles)
    pv = _p(game)
    gf = np.asarray(ca.Function("gf", [x, p], [ca.gradient(f, x)])(a, pv)).reshape(-1)
    for i, sl in enumerate(game.slices()):
        gj = np.asarray(ca.Function("gj", [x, p], [ca.gradient(costs[i], x)])(a, pv))
        scale = 1.0 + np.max(np.abs(gf[sl]))
        assert np.max(np.abs(gj.reshape(-1)[sl] - gf[sl])) <= 1e-9 * scale
    # the NumPy potential, the agents' costs, Newton's derivatives and the incremental
    # unilateral potentials all compute the same cover expression as CasADi
    fn = ca.Function("f", [x, p], [f, ca.vertcat(*costs)])
    f_ca, j_ca = (np.asarray(v).reshape(-1) for v in fn(a, pv))
    np.testing.assert_allclose(game.potential(a)[0], f_ca[0], rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(game.agent_costs(a)[0], j_ca, rtol=1e-10, atol=1e-9)
    fv, g, _ = potential_derivatives(game, a, hessian=False)
    np.testing.assert_allclose(fv, f_ca[0], rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(g, gf, rtol=1e-8, atol=1e-8)
    agent = np.arange(game.n_agents)
    own = np.full((game.n_agents, 2), 0.7)
    batch = np.repeat(a[None], game.n_agents, axis=0)
    for i, sl in enumerate(game.slices()):
        batch[i, sl] = own[i, :sl.stop - sl.start]
    np.testing.assert_allclose(game.unilateral_potentials(a, agent, own),
                               game.potential(batch), rtol=1e-10, atol=1e-9)


def test_newton_hessian_of_the_cover_matches_casadi():
    agents = [AgentState(id=f"a{i}", position=p, velocity=v, heading=[0.0, 1.0],
                         length=5.0, width=2.0)
              for i, (p, v) in enumerate([([0, 0], [0, 5]), ([1.5, 8], [0, -4]),
                                          ([-3, 4], [2, 1])])]
    costs = [CostParams.typical(COVER, theta=1.0, desired_speed=5.0)] * 3
    game = Game.build(agents, costs, COVER)
    a = np.array([0.3, -1.0, 0.5, 0.2, -0.4, 1.1])
    x, p, f, _ = symbolic_costs(game.models, game.horizon_steps, 3)
    h_ca = np.asarray(ca.Function("h", [x, p], [ca.hessian(f, x)[0]])(a, _p(game)))
    _, _, h = potential_derivatives(game, a)
    np.testing.assert_allclose(h, h_ca, rtol=1e-8, atol=1e-8)


def test_the_check_detects_an_asymmetric_cover_cost():
    """Not vacuous: weighing agent 0's circle pairs unlike agent 1's breaks the potential."""
    agents = [AgentState(id="a", position=[0, 0], velocity=[0, 5], length=5.0, width=2.0),
              AgentState(id="b", position=[1, 6], velocity=[0, -5], length=5.0, width=2.0)]
    costs = [CostParams.typical(COVER, theta=1.0, desired_speed=5.0)] * 2
    g = Game.build(agents, costs, COVER)
    x, p, f, costs_sx = symbolic_costs(g.models, g.horizon_steps, 3)
    pair = costs_sx[0] + costs_sx[1] - f
    a = np.array([0.5, -0.3, -0.2, 0.1])
    bad = ca.Function("b", [x, p], [ca.gradient(costs_sx[0] + 0.5 * pair, x)
                                    - ca.gradient(f, x)])
    assert np.max(np.abs(np.asarray(bad(a, _p(g)))[:2])) > 1e-3


def _follow(gap: float, cfg):
    """A path ego right behind a 5 m leader at the same 10 m/s, centres ``gap`` apart."""
    h = np.array([1.0, 0.0])
    ego = AgentState(id="ego", position=[0.0, 0.0], velocity=10 * h, heading=h,
                     model=Model.PATH, length=5.0, width=2.0)
    lead = AgentState(id="lead", position=[gap, 0.0], velocity=10 * h, heading=h,
                      model=Model.PATH, length=5.0, width=2.0)
    cost = CostParams.typical(cfg, theta=1.0, desired_speed=10.0)
    return Game.build([ego, lead], [cost, cost], cfg), ego, cost


def _respond(gap, cfg):
    """The ego's safe response to a leader known to hold its speed (radii 0)."""
    from pcpg_planner.core.corrector import cover_others
    from pcpg_planner.core.nlp import ProblemCache
    game, ego, cost = _follow(gap, cfg)
    others = game.rollout(np.zeros(2))[0][0, :, 1:, :].transpose(1, 0, 2)
    zeros = np.zeros((1, cfg.horizon_steps))
    axes = np.array([[1.0, 0.0]])
    kw = {"safe_distance": cfg.safe_distance}
    if game.covered:
        others, zeros, _, axes, need, w = cover_others(game, others, zeros, zeros, axes,
                                                       cfg.footprint_margin)
        kw = {"safe_distance": need, "pair_weights": w}
    return safe_best_response(ego, cost, others, np.zeros_like(zeros), game_like=game,
                              cache=ProblemCache(cfg.max_iter), use_constraints=True,
                              half_lengths=np.zeros_like(zeros), axes=axes,
                              substeps=cfg.safety_substeps, **kw)


def test_a_5m_car_is_not_safe_at_4_9m_centre_distance_with_the_cover():
    """The issue's rear-end: the point model calls 4.9 m between centres safe (more than
    d_safe = 4 m) while the 5 m cars overlap; the cover does not, whatever the ego does
    (braking at 3 m/s^2 opens 0.25 m by step 2, the circles need 3.10 m and have 1.57)."""
    point = _respond(4.9, CFG)
    cover = _respond(4.9, COVER)
    assert point.safe  # the point model's blind spot, measured
    assert not cover.safe
    assert cover.margin < -1.0
    np.testing.assert_allclose(cover.action, [-3.0])  # the least loss: brake
    # 14 m between the centres, 9 m between the bumpers: safe again with the cover
    far = _respond(14.0, COVER)
    assert far.safe and far.margin > 0.0


def test_the_planner_with_the_cover_is_not_safe_at_4_9m():
    """The same through the planner (the leader bounded by the action box at a first
    tick): the cover's answer is reported unsafe, and the ego slows."""
    cfg = COVER
    planner = PCPGPlanner(cfg, method="pcpg", model=Model.PATH,
                          self_cost=CostParams.typical(cfg, theta=1.0, desired_speed=10.0))
    h = np.array([1.0, 0.0])
    ego = Observation(id="ego", position=np.zeros(2), velocity=10 * h, heading=h,
                      length=5.0, width=2.0)
    lead = Observation(id="lead", position=np.array([4.9, 0.0]), velocity=10 * h,
                       heading=h, length=5.0, width=2.0)
    dec = planner.step(0.0, ego, [lead])
    assert not dec.diagnostics.safe and dec.diagnostics.margin < -1.0
    assert dec.command[0] < 0.0


def test_the_cover_constraint_is_the_circle_pair_distance():
    """At a first tick (others bounded by the action box) the margin of a command is the
    least circle-pair clearance minus r_e + r_j + footprint_margin + rho, to rounding."""
    game, ego, cost = _follow(20.0, COVER)
    others = game.rollout(np.zeros(2))[0][0, :, 1:, :].transpose(1, 0, 2)
    from pcpg_planner.core.corrector import cover_others
    from pcpg_planner.core.nlp import ProblemCache
    zeros = np.zeros((1, COVER.horizon_steps))
    pos, rad, half, axes, need, w = cover_others(game, others, zeros, zeros,
                                                 np.array([[1.0, 0.0]]), 0.5)
    assert pos.shape == (9, COVER.horizon_steps, 2) and np.allclose(w, 1 / 9)
    np.testing.assert_allclose(need, 2 * np.hypot(5 / 6, 1.0) + 0.5)
    res = safe_best_response(ego, cost, pos, rad, game_like=game,
                             cache=ProblemCache(COVER.max_iter), safe_distance=need,
                             use_constraints=True, half_lengths=half, axes=axes,
                             pair_weights=w)
    ego_pos = game.solo(0).rollout(res.action[None])[0][0, :, 0, :]  # (T, 2)
    # the closest circle pair: the ego's front circle, the leader's rear one
    front = np.array([5 / 3, 0.0])
    gaps = np.linalg.norm(ego_pos[1:] + front - (others[0, 1:] - front), axis=1)
    assert res.safe
    np.testing.assert_allclose(res.margin, gaps.min() - need[0], atol=1e-9)


def test_a_covered_config_runs_the_reference_path_on_the_kernel_option():
    """The compiled kernel has the point model's costs only (core/paths.py)."""
    from pcpg_planner.core.corrector import safe_best_response as reference
    from pcpg_planner.core.nlp import ProblemCache
    from pcpg_planner.core.solver import PotentialSolver
    opts = SolverOptions(path="kernel")
    assert paths.safe_response(opts, COVER) is reference
    # the hard-braking rule is the reference corrector's too; the point model's kernel
    # keeps serving a configuration without either
    assert paths.safe_response(opts, dataclasses.replace(CFG, hard_brake=6.0)) is reference
    assert paths.safe_response(opts, CFG) is not reference
    solver = paths.potential_solver(COVER, ProblemCache(COVER.max_iter, opts), opts)
    assert type(solver) is PotentialSolver
