"""The corrector's reachable sets as capsules (segments along a path agent's path) and the
safety constraints checked along the motion between horizon steps (``substeps``)."""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_planner.core.corrector import safe_best_response
from pcpg_planner.core.game import AgentState, CostParams, Game, Model
from pcpg_planner.core.metrics import segment_min_distance
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.safety import reach_radii

from .helpers import CFG

DT, T = CFG.dt, CFG.horizon_steps


def _path_agent(aid, pos, direction, speed):
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    return AgentState(id=aid, position=pos, velocity=speed * d, heading=d, model=Model.PATH)


def _positions(agent, accel_along):
    k = np.arange(1, T + 1)[:, None]
    return (agent.position + k * DT * agent.velocity
            + DT * DT * k * (k - 1) / 2 * accel_along * agent.heading)


def _ego_track(ego, cost, action):
    solo = Game.build([ego], [cost], CFG)
    pos, _ = solo.rollout(np.atleast_1d(action))
    return pos[0, :, 0, :]  # (T, 2)


def _segment_distance(points, centre, axis, half):
    """Distance of points (n, 2) to the segment centre + s axis, |s| <= half."""
    q = points - centre
    s = np.clip(q @ axis, -half, half)
    return np.linalg.norm(q - s[:, None] * axis, axis=1)


def test_a_path_agent_in_the_next_lane_does_not_block_the_ego():
    """Oncoming in the next lane, 5 m across: its segment never comes within d_safe = 4 m,
    while a ball of the same reach (up to several metres at 2 s) would."""
    cost = CostParams.typical(CFG, theta=1.0, desired_speed=5.0)
    ego = _path_agent("ego", [0.0, 0.0], [0.0, 1.0], 5.0)
    other = _path_agent("v4", [-5.0, 20.0], [0.0, -1.0], 5.0)
    pos = _positions(other, 0.0)[None]
    r = reach_radii(CFG.error_bound, DT, T, 6.0)[None]
    assert r[0, -1] > 2.0  # a ball of this radius reaches into the ego's lane
    g = Game.build([ego, other], [cost, cost], CFG)
    kw = {"game_like": g, "cache": ProblemCache(40), "safe_distance": 4.0,
          "use_constraints": True, "substeps": 4}
    seg = safe_best_response(ego, cost, pos, np.zeros_like(r), half_lengths=r,
                             axes=other.heading[None], **kw)
    ball = safe_best_response(ego, cost, pos, r, **kw)
    free = safe_best_response(ego, cost, pos, np.zeros_like(r), **{**kw, "use_constraints": False})
    # 5 m - 4 m across, less the chord allowance of 1.25 m sub-steps (10 m/s x 0.125 s):
    # sqrt(25 - 1.25^2 / 4) - 4 = 0.96
    assert seg.safe and seg.margin == pytest.approx(np.sqrt(25 - 1.25**2 / 4) - 4, abs=0.01)
    np.testing.assert_allclose(seg.action, free.action, atol=1e-6)
    assert ball.margin < seg.margin - 1.0  # the ball takes more than a metre of the lane


def test_capsule_margin_is_the_distance_to_the_whole_segment():
    """A crossing path agent: the reported margin is the exact distance from the ego's
    positions k = 2..T to the segment p_k +- h_k u, minus d_safe (steps only)."""
    cost = CostParams.typical(CFG, theta=1.0, desired_speed=5.0)
    ego = _path_agent("ego", [0.0, 0.0], [0.0, 1.0], 5.0)
    other = _path_agent("v2", [-14.0, 12.0], [1.0, 0.0], 6.0)
    pos = _positions(other, 0.5)
    half = reach_radii(CFG.error_bound, DT, T, 3.0)
    g = Game.build([ego, other], [cost, cost], CFG)
    res = safe_best_response(ego, cost, pos[None], np.zeros((1, T)), half_lengths=half[None],
                             axes=other.heading[None], game_like=g, cache=ProblemCache(40),
                             safe_distance=4.0, use_constraints=True, substeps=1)
    track = _ego_track(ego, cost, res.action)
    exact = min(_segment_distance(track[k:k + 1], pos[k], other.heading, half[k])[0]
                for k in range(1, T)) - 4.0
    assert res.margin == pytest.approx(exact, abs=1e-9)
    assert res.safe and res.margin >= -1e-7


@pytest.mark.parametrize("seed", range(3))
def test_substeps_keep_the_distance_along_the_motion(seed):
    """Crossing traffic at 6-12 m/s, ego braking or not: with 4 substeps every safe
    response keeps d_safe along the whole (linearly interpolated) motion of steps 2..T
    against the predicted positions; checking the steps only lets the distance dip below
    d_safe between them in some of the same scenes."""
    rng = np.random.default_rng(seed)
    cost = CostParams.typical(CFG, theta=1.0, desired_speed=5.0)
    kw = {"cache": ProblemCache(40), "safe_distance": 4.0, "use_constraints": True}
    dips_steps_only, checked = [], 0
    for _ in range(40):
        ego = _path_agent("ego", [0.0, 0.0], [0.0, 1.0], rng.uniform(2.0, 6.0))
        speed = rng.uniform(6.0, 12.0)
        other = _path_agent("v2", [-rng.uniform(8.0, 20.0), rng.uniform(5.0, 12.0)],
                            [1.0, 0.0], speed)
        pos = _positions(other, 0.0)
        g = Game.build([ego, other], [cost, cost], CFG)
        zeros = np.zeros((1, T))
        for substeps in (4, 1):
            res = safe_best_response(ego, cost, pos[None], zeros, game_like=g,
                                     substeps=substeps, **kw)
            if not res.safe:
                continue
            track = _ego_track(ego, cost, res.action)
            along = segment_min_distance(track[:-1], track[1:], pos[:-1], pos[1:]).min()
            if substeps == 4:
                checked += 1
                assert along >= 4.0 - 1e-6, (seed, along)
            else:
                dips_steps_only.append(along)
    assert checked >= 20  # most scenes have a safe response
    if seed == 0:  # the steps-only check is not enough (the reason for substeps)
        assert min(dips_steps_only) < 3.9


@pytest.mark.parametrize("model", [Model.PLANAR, Model.PATH])
def test_a_one_step_horizon_is_planned_without_a_fallback(model):
    """horizon_steps = 1 is allowed by the schema: no constraint point depends on the
    action then, and the corrector still answers (it used to index past the horizon)."""
    import dataclasses

    from pcpg_planner.core.config import PlannerConfig
    from pcpg_planner.core.planner import Observation, PCPGPlanner

    planner = PCPGPlanner(dataclasses.replace(PlannerConfig(), horizon_steps=1), model=model)
    d = planner.step(0.0, Observation("ego", np.array([0.0, 0.0]), np.array([0.0, 5.0])),
                     [Observation("v2", np.array([0.5, 20.0]), np.array([0.0, -5.0]))])
    assert not d.diagnostics.fallback and d.diagnostics.safe
    assert np.all(np.isfinite(d.command))
