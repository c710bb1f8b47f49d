"""Eq. 26 at the intersection: the ego's own cost is safety-conscious.

Theorem 3 assumes that, whenever a safe strategy exists, a global minimiser of the ego's
cost ``J_1(a_1, a_-1)`` (eq. 34: theta_1 J_self + sum_j J_1j) is one of them. With known
costs (``pg-known``) the others do what the game predicts, so the safe set is the nominal
one: every point of the ego's motion over the horizon at least ``d_safe`` from every
other's predicted motion (judged between the samples too, as the collision metric does).

States are sampled around the intersection of ``config/intersection.yaml``: the ego
before its first conflict point, one or two crossing cars near theirs, sampled speeds and
predicted actions; the ego's cost is minimised globally on a fine grid of its 1-D action.
Eq. 26 exactly cannot hold with eq. 36's bounded, continuous J_ij: wherever the best
trade-off of speed against distance lies just inside d_safe, so does the minimiser. What
is tested is how close it comes (``tools/eq26_check.py`` measures it for any parameters);
the remaining unsafe minimisers pass at 2.3-3.97 m, and part of them come from the game's
constant-action model letting a braking car reverse, which prices hard braking at low
speed above what the standstill it really comes to costs.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.corrector import standstill_offsets
from pcpg_planner.core.game import AgentState, CostParams, Game, Model
from pcpg_planner.core.metrics import pairwise_min_distance

GRID = np.linspace(-3.0, 3.0, 241)


def _track(p0, u, v0, a, dt, steps):
    """Positions at steps 0..T of a path agent with constant action ``a`` (standstill)."""
    k = np.arange(0, steps + 1)
    s = k * dt * v0 + dt * dt * k * (k - 1) / 2 * a
    s[1:] += standstill_offsets(v0, np.array([a]), dt, steps)[0]
    return p0[None] + s[:, None] * u[None]


def sample_state(rng, lane):
    """One conflict state: ego, 1-2 crossing cars, their predicted actions."""
    ego = AgentState(id="ego", position=[lane, rng.uniform(-30.0, -2.5 - lane - 1.0)],
                     velocity=[0.0, rng.uniform(1.0, 7.0)], heading=[0.0, 1.0],
                     model=Model.PATH)
    others, actions = [], []
    if rng.random() < 0.8:  # eastbound in the near lane, approaching its conflict point
        others.append(AgentState(id="v2", position=[rng.uniform(-35.0, 0.0), -lane],
                                 velocity=[rng.uniform(3.0, 15.0), 0.0], heading=[1.0, 0.0],
                                 model=Model.PATH))
        actions.append(rng.uniform(-3.0, 3.0))
    if not others or rng.random() < 0.5:  # westbound in the far lane
        others.append(AgentState(id="v3", position=[rng.uniform(5.0, 40.0), lane],
                                 velocity=[-rng.uniform(3.0, 15.0), 0.0],
                                 heading=[-1.0, 0.0], model=Model.PATH))
        actions.append(rng.uniform(-3.0, 3.0))
    return ego, others, np.array(actions)


def check_state(cfg: PlannerConfig, ego, others, actions, *, between: bool = True):
    """``(safe set non-empty, every action safe, global minimiser safe, minimiser's
    clearance)``; with ``between`` False the distance is judged at the steps only (eq.
    25's safe set)."""
    dt, steps = cfg.dt, cfg.horizon_steps
    costs = [CostParams.typical(cfg, theta=cfg.theta_ego, desired_speed=cfg.ego_desired_speed)]
    costs += [CostParams.typical(cfg, theta=1.0, desired_speed=5.0) for _ in others]
    game = Game.build([ego, *others], costs, cfg)
    joint = np.column_stack([GRID, np.tile(actions, (GRID.size, 1))])
    j_ego = game.agent_costs(joint)[:, 0]
    tracks = [_track(o.position, o.heading, o.speed_along, a, dt, steps)
              for o, a in zip(others, actions)]
    clear = np.empty(GRID.size)
    for g, a in enumerate(GRID):
        te = _track(ego.position, ego.heading, ego.speed_along, max(a, -ego.speed_along / dt),
                    dt, steps)
        # from step 1 on: the motion to step 1 does not depend on the action
        clear[g] = min(float(pairwise_min_distance(te[1:], tr[1:]).min()) if between
                       else float(np.linalg.norm(te[1:] - tr[1:], axis=1).min())
                       for tr in tracks)
    safe = clear >= cfg.safe_distance
    best = int(np.argmin(j_ego))
    return bool(safe.any()), bool(safe.all()), bool(safe[best]), float(clear[best])


def eq26_failures(cfg: PlannerConfig, lane: float, n: int, seed: int, *,
                  between: bool = True):
    """The sampled conflicts (states where a safe strategy exists and some action is
    unsafe), and those among them whose cost minimiser is unsafe ``(state, clearance)``."""
    rng = np.random.default_rng(seed)
    conflicts, failures = 0, []
    for i in range(n):
        ego, others, actions = sample_state(rng, lane)
        exists, everything, ok, clear = check_state(cfg, ego, others, actions,
                                                    between=between)
        conflicts += exists and not everything
        if exists and not ok:
            failures.append((i, clear))
    return conflicts, failures


def _intersection():
    from pcpg_sim.core.loader import load_scenario

    return load_scenario("intersection")


def test_ego_cost_minimiser_is_safe_in_nearly_every_sampled_conflict():
    """Measured at d_d = 50 m: 11 of 105 conflicts (10%) have an unsafe minimiser, the
    closest passing at 2.28 m; eq. 26 exactly would be 0 (see the module docstring of
    tools/eq26_check.py for why a bounded J_ij cannot reach it)."""
    sc = _intersection()
    conflicts, failures = eq26_failures(sc.planner_config, sc.config.lane_offset, 300, 26)
    assert conflicts >= 90  # the sample is mostly contested states
    assert len(failures) <= 0.12 * conflicts, failures
    assert min(c for _, c in failures) >= 2.0


def test_the_check_finds_the_weak_comfort_term_of_d_d_15():
    """The same states with the oncoming d_d = 15 m: 40 of 105 conflicts (38%) have an
    unsafe minimiser, down to 0.82 m; the soft term accepts close passes."""
    sc = _intersection()
    weak = dataclasses.replace(sc.planner_config, comfort_distance=15.0)
    conflicts, failures = eq26_failures(weak, sc.config.lane_offset, 300, 26)
    assert len(failures) >= 0.3 * conflicts
    assert min(c for _, c in failures) < 1.0
