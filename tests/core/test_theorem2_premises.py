"""Theorem 2 is applied only where its premises hold, and a car on a path never backs up.

* The bound ``|e(tau)| <= C (tau - t + 1) dt`` speaks of eq. 18's corrected prediction
  ``a+(t) + omega(t-1)``: an agent seen for the first time has no ``omega(t-1)``, so its
  prediction is bounded by the action box only, and the monitor does not count it.
* A path agent's speed along its path never goes negative: the world cuts a braking
  action at standstill, and the ego's corrector judges its own and the others' motion the
  same way (tools/theorem2_audit.py found the broken ticks; issue 17).
"""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.corrector import safe_best_response, standstill_offsets
from pcpg_planner.core.game import AgentState, CostParams, Game, Model
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.planner import Observation, PCPGPlanner
from pcpg_planner.core.safety import reach_radii
from pcpg_sim.core.world import SimAgent, World

CFG = PlannerConfig()


def test_reach_radii_of_an_unobserved_agent_are_the_box_alone():
    emax = np.array([3.0, 3.0])
    r = reach_radii(np.array([CFG.error_bound, np.inf]), 0.5, 4, emax)
    np.testing.assert_allclose(r[0], reach_radii(CFG.error_bound, 0.5, 4, 3.0))
    # the box alone: e_m = 3 for every m, r_k = dt^2 * 3 * sum_{m<k} (k - 1 - m)
    np.testing.assert_allclose(r[1], 0.25 * 3.0 * np.array([0.0, 1.0, 3.0, 6.0]))
    assert r[1, 3] > r[0, 3]  # e_0 = 3 > C dt = 2.94


def _obs(aid, y, v, heading=(0.0, 1.0)):
    h = np.asarray(heading, float)
    return Observation(id=aid, position=np.array([0.0, y]) if aid == "ego"
                       else np.array([-40.0 + y, 40.0]), velocity=v * h, heading=h)


def test_monitor_skips_a_first_seen_agents_jump_and_counts_a_real_break():
    planner = PCPGPlanner(CFG, method="pcpg", model=Model.PATH)
    east = (1.0, 0.0)
    ego = [_obs("ego", 0.0, 5.0), _obs("ego", 2.5, 5.0), _obs("ego", 5.0, 5.0)]
    # the other is far away; its speed along its path: 5, then +3 m/s^2 (a jump from
    # cruising that nothing before t = 0 bounds), then -3 m/s^2 (6 m/s^3 of jerk)
    other = [_obs("v2", 0.0, 5.0, east), _obs("v2", 2.5, 6.5, east),
             _obs("v2", 5.75, 5.0, east)]
    d0 = planner.step(0.0, ego[0], [other[0]])
    d1 = planner.step(0.5, ego[1], [other[1]])
    assert abs(float(d0.corrected.actions["v2"][0])) < 1.47  # the jump is > C dt away
    assert d1.diagnostics.bound_held and d1.diagnostics.bound_violations == 0
    assert d1.diagnostics.bound_ticks == 0  # nothing the theorem speaks of yet
    d2 = planner.step(1.0, ego[2], [other[2]])
    # a_hat(1) = a+(1) + omega(0) ~ 3; the driver did -3: |e| ~ 6 > C dt = 2.94
    assert not d2.diagnostics.bound_held
    assert d2.diagnostics.bound_violations == 1 and d2.diagnostics.bound_ticks == 1
    assert d2.diagnostics.empirical_c > CFG.error_bound


def test_world_path_agent_brakes_to_a_standstill_and_stays():
    agent = SimAgent(id="ego", position=np.array([0.0, 0.0]), velocity=np.array([0.0, 1.0]),
                     heading=np.array([0.0, 1.0]), model=Model.PATH)
    world = World([agent], 0.5, 3.0)
    speeds, ys = [], []
    for _ in range(4):
        world.step(np.array([0.0, -3.0]), {})
        speeds.append(float(agent.velocity[1]))
        ys.append(float(agent.position[1]))
    assert speeds == [0.0, 0.0, 0.0, 0.0]  # -3 would give -0.5, -2, ...: cut at 0
    assert ys == pytest.approx([0.5, 0.5, 0.5, 0.5])  # eq. 33: moved v dt once, then stood


def test_standstill_offsets_match_a_floored_rollout():
    dt, steps, v0 = 0.5, 6, 2.0
    for a in (-3.0, -1.0, -0.5, 0.0, 1.5):
        v, p_floor, p_affine = v0, [], []
        for k in range(1, steps + 1):
            p_prev = p_floor[-1] if p_floor else 0.0
            p_floor.append(p_prev + v * dt)
            v = max(0.0, v + a * dt)
            p_affine.append(k * dt * v0 + dt * dt * k * (k - 1) / 2 * a)
        off = standstill_offsets(v0, np.array([a]), dt, steps)[0]
        np.testing.assert_allclose(np.array(p_affine) + off, p_floor, atol=1e-12)


def _stopped_ego_scene(gap):
    """The ego stopped ``gap`` m (centre) before a crossing lane; a car crosses in front."""
    cfg = PlannerConfig(horizon_steps=6)
    ego = AgentState(id="ego", position=[2.5, -2.5 - gap], velocity=[0.0, 0.0],
                     heading=[0.0, 1.0], model=Model.PATH)
    cost = CostParams.typical(cfg, theta=1.0, desired_speed=5.0)
    other = AgentState(id="v2", position=[-10.0, -2.5], velocity=[8.0, 0.0],
                       heading=[1.0, 0.0], model=Model.PATH)
    game = Game.build([ego, other], [cost, cost], cfg)
    k = np.arange(1, 7)[:, None]
    pos = (other.position + k * 0.5 * other.velocity)[None]  # (1, T, 2), constant speed
    return ego, cost, game, pos, cfg


@pytest.mark.parametrize("gap", [3.0, 5.0])
def test_a_stopped_ego_cannot_back_away_and_never_commands_reverse(gap):
    ego, cost, game, pos, cfg = _stopped_ego_scene(gap)
    res = safe_best_response(ego, cost, pos, np.zeros((1, 6)), game_like=game,
                             cache=ProblemCache(cfg.max_iter),
                             safe_distance=cfg.safe_distance, use_constraints=True,
                             substeps=4)
    assert float(res.action[0]) >= 0.0  # braking below standstill is not an action
    if gap < cfg.safe_distance:
        # the crossing car passes 3 m from the stopped ego: backing away (the affine
        # rollout of a = -3) is not possible, so no safe strategy exists and it says so
        assert not res.safe and res.margin < 0.0
    else:
        assert res.safe
