"""Items 6-7: observed actions, omega (eq. 16), corrected prediction (eq. 18), the ego best
response (eq. 17), the reachable sets of Theorem 2 and the safety-conscious ego of Theorem 3."""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_planner.core.corrector import corrected_actions, observed_actions, safe_best_response
from pcpg_planner.core.game import AgentState, CostParams, Game
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.safety import BoundMonitor, max_box_error, reach_radii

from .helpers import CFG


def test_observed_actions_invert_the_dynamics():
    v0 = np.array([0.3, 5.0])
    a = np.array([-1.2, 2.5])
    assert np.allclose(observed_actions(v0, v0 + a * 0.5, 0.5), a)


def test_corrected_prediction_adds_omega_and_clips():
    a_plus = np.array([1.0, -2.5])
    omega = np.array([0.5, -1.0])
    out = corrected_actions(a_plus, omega, np.full(2, -3.0), np.full(2, 3.0))
    np.testing.assert_allclose(out, [1.5, -3.0])


def test_reach_radii_formula():
    # C = 5.88, dt = 0.5: e_m = C (m+1) dt = 2.94 (m+1); r_k = dt^2 sum (k-1-m) e_m
    r = reach_radii(5.88, 0.5, 4)
    assert r[0] == 0.0
    assert r[1] == pytest.approx(0.25 * 2.94)
    assert r[2] == pytest.approx(0.25 * (2 * 2.94 + 5.88))
    assert r[3] == pytest.approx(0.25 * (3 * 2.94 + 2 * 5.88 + 8.82))
    # the action box caps the error
    capped = reach_radii(5.88, 0.5, 4, e_max=1.0)
    assert capped[3] == pytest.approx(0.25 * (3 + 2 + 1))
    assert CFG.error_bound == pytest.approx(CFG.k1 + CFG.k2)


def test_max_box_error():
    assert max_box_error(np.array([3.0, 0.0]), np.full(2, -3.0), np.full(2, 3.0)) == \
        pytest.approx(np.hypot(6.0, 3.0))


def _setup(offset=0.3, gap=14.0):
    ego = AgentState(id="ego", position=[0.0, 0.0], velocity=[0.0, 5.0], heading=[0.0, 1.0])
    cost = CostParams.typical(CFG, theta=1.0, desired_speed=5.0)
    other = AgentState(id="v2", position=[offset, gap], velocity=[0.0, -5.0],
                       heading=[0.0, -1.0])
    g = Game.build([ego, other], [cost, cost], CFG)
    return ego, cost, other, g


def _other_positions(other, action, steps=4, dt=0.5):
    k = np.arange(1, steps + 1)[:, None]
    return other.position + k * dt * other.velocity + dt * dt * k * (k - 1) / 2 * action


def test_ego_response_is_a_global_best_response_when_nominal():
    ego, cost, other, g = _setup()
    pos = _other_positions(other, np.array([0.5, 0.0]))[None]
    res = safe_best_response(ego, cost, pos, np.zeros((1, 4)), game_like=g,
                             cache=ProblemCache(40), safe_distance=4.0, use_constraints=False)
    # compare with a fine grid of the ego's own cost
    ax = np.linspace(-3, 3, 121)
    best = np.inf
    for x in ax:
        acts = np.stack([np.full_like(ax, x), ax], axis=1)
        joint = np.hstack([acts, np.tile([0.5, 0.0], (len(ax), 1))])
        best = min(best, g.agent_costs(joint)[:, 0].min())
    assert res.cost <= best + 1e-6


def test_safe_response_keeps_distance_against_every_error_in_the_set():
    ego, cost, other, g = _setup(offset=0.3, gap=24.0)
    a_hat = np.array([0.0, 0.0])
    radii = reach_radii(CFG.error_bound, CFG.dt, 4, max_box_error(a_hat, -3 * np.ones(2),
                                                                   3 * np.ones(2)))[None]
    pos = _other_positions(other, a_hat)[None]
    res = safe_best_response(ego, cost, pos, radii, game_like=g, cache=ProblemCache(40),
                             safe_distance=CFG.safe_distance, use_constraints=True)
    assert res.safe and res.margin >= -1e-7
    # sample error sequences allowed by Theorem 2 and check the ego's distance
    rng = np.random.default_rng(3)
    k = np.arange(1, 5)
    ego_pos = ego.position + k[:, None] * 0.5 * ego.velocity + \
        0.25 * (k * (k - 1) / 2)[:, None] * res.action
    worst = np.inf
    for _ in range(2000):
        errs = []
        for m in range(4):
            d = rng.normal(size=2)
            d /= np.linalg.norm(d)
            errs.append(d * CFG.error_bound * 0.5 * (m + 1) * rng.uniform(0.8, 1.0))
        p = other.position.copy()
        v = other.velocity.copy()
        traj = []
        for m in range(4):
            p = p + v * 0.5
            v = v + np.clip(a_hat + errs[m], -3.0, 3.0) * 0.5  # a real action is in the box
            traj.append(p)
        worst = min(worst, float(np.min(np.linalg.norm(np.array(traj)[1:] - ego_pos[1:],
                                                        axis=1))))
    assert worst >= CFG.safe_distance - 1e-9


def test_no_safe_strategy_gives_minimum_loss_and_says_so():
    ego, cost, other, g = _setup(offset=0.0, gap=9.0)  # head-on, 0.9 s apart
    pos = _other_positions(other, np.zeros(2))[None]
    radii = reach_radii(CFG.error_bound, CFG.dt, 4)[None]
    res = safe_best_response(ego, cost, pos, radii, game_like=g, cache=ProblemCache(40),
                             safe_distance=CFG.safe_distance, use_constraints=True)
    assert not res.safe and res.margin < 0
    assert np.all(np.abs(res.action) <= 3.0)


def test_bound_monitor_counts_violations():
    mon = BoundMonitor(bound=2.0, dt=0.5, steps=4)
    mon.record(0, {"v2": np.array([0.0, 0.0])})
    assert mon.check(1, {"v2": np.array([0.9, 0.0])})  # 0.9 <= 2 * 1 * 0.5
    mon.record(1, {"v2": np.array([0.9, 0.0])})
    assert not mon.check(2, {"v2": np.array([2.5, 0.0])})  # vs the tick-1 prediction: 1.6>1
    assert mon.violations == 1 and mon.ticks == 2
    assert mon.max_ratio == pytest.approx((2.5 - 0.9) / 0.5)
