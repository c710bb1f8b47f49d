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


#: Decision 84 of the bench's 5-path-agent scenes (seed 0) as main drew them at 2809c83:
#: (id, position, velocity, heading, lane point); the scenes follow the planner's own
#: commands, so a behaviour change of the planner draws other scenes: the game is kept here.
_RESCUE_AGENTS = (
    ("ego", (1.75, -8.594132511506574), (0.0, 8.556737960720273), (0.0, 1.0),
     (1.75, -20.991739452586984)),
    ("v1", (-1.75, -3.2367965053584715), (0.0, -9.423878247917733), (0.0, -1.0),
     (-1.75, 14.920480446361545)),
    ("v2", (-11.063331144554045, -1.75), (7.832671114259134, 0.0), (1.0, 0.0),
     (-26.142188450189927, -1.75)),
    ("v3", (7.947805898915556, 1.75), (-12.338659849400386, 0.0), (-1.0, 0.0),
     (30.968257754189473, 1.75)),
    ("v4", (1.75, -16.42917929000707), (0.0, 8.55506918322754), (0.0, 1.0),
     (1.75, -35.233956235504834)),
)
_RESCUE_UPPER = (3.0, -0.9383958713749145, -0.6710555151526199, -1.53, -1.2500742111260916)


def test_newton_rescues_a_start_the_sqp_ends_above():
    """Decision 84 of the bench's 5-path-agent scenes (seed 0, as drawn at 2809c83): every
    SQP local solve either failed or stopped above its start, so the predictor reported no
    convergence and the planner braked; the projected Newton rescue finds F = 271.772,
    below the exhaustive-grid reference (272.013)."""
    from pcpg_planner.core.game import AgentState, CostParams, Game
    from pcpg_sim import bench

    cfg = bench.bench_config()
    agents = [AgentState(id=i, position=p, velocity=v, heading=h, lane_point=lp,
                         model=Model.PATH) for i, p, v, h, lp in _RESCUE_AGENTS]
    costs = [CostParams.typical(cfg, theta=1.0, desired_speed=5.0)] * len(agents)
    game = Game.build(agents, costs, cfg, lower=np.full(5, -3.0),
                      upper=np.array(_RESCUE_UPPER))
    res = PotentialSolver(cfg).solve(game, deadline=time.perf_counter() + 60)
    assert res.success and res.value == pytest.approx(271.7720004367, rel=1e-8)
    old = PotentialSolver(cfg, options=SolverOptions(newton=False)).solve(
        game, deadline=time.perf_counter() + 60)
    assert not old.success and old.value > res.value + 1.0
