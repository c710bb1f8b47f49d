"""A planar car that brakes to a standstill and does not back up (``standstill``).

Eq. 33 as the paper has it lets a planar car brake through zero and drive backwards
(docs/results.md, "Oncoming road on a 60 m arc": every pcpg run reversed off the road).
With ``SimAgent.standstill`` the world floors the speed along a planar car's lane
direction at 0, its lateral speed kept; with ``PlannerConfig.standstill`` the corrector judges and
costs the ego's actions, and predicts the planar others, on the same floored motion.
"""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.corrector import EgoScreen, safe_best_response, standstill_offsets
from pcpg_planner.core.game import AgentState, CostParams, Game
from pcpg_planner.core.lanes import LanePath
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.paths import safe_response
from pcpg_planner.core.standstill import final_speeds, floor_motion, planar_self
from pcpg_sim.core.world import SimAgent, World

CFG = PlannerConfig()


def _drive(standstill: bool, command, heading=(0.0, 1.0), speed=1.0, ticks=4):
    h = np.asarray(heading, float) / np.hypot(*heading)
    agent = SimAgent(id="ego", position=np.zeros(2), velocity=speed * h,
                     heading=np.array([0.0, 1.0]), standstill=standstill)
    world = World([agent], 0.5, 3.0)
    out = []
    for _ in range(ticks):
        world.step(np.asarray(command, float), {})
        out.append((agent.position.copy(), agent.velocity.copy()))
    return out


def test_world_planar_car_brakes_to_a_standstill_and_stays():
    stops = _drive(True, [0.0, -3.0])
    assert [float(v[1]) for _, v in stops] == [0.0, 0.0, 0.0, 0.0]
    assert [float(p[1]) for p, _ in stops] == pytest.approx([0.5] * 4)
    # eq. 33 without the floor: -0.5, -2, -3.5, -5 m/s, backwards past the start
    backs = _drive(False, [0.0, -3.0])
    assert [float(v[1]) for _, v in backs] == pytest.approx([-0.5, -2.0, -3.5, -5.0])
    assert float(backs[-1][0][1]) < -2.0


def test_world_floor_is_along_the_lane_and_keeps_the_lateral_speed():
    # a sideways component is kept: only the speed along the lane direction is floored
    (_, v1), = _drive(True, [-3.0, -3.0], heading=(0.0, 1.0), ticks=1)
    assert np.allclose(v1, [-1.5, 0.0])
    # crawling north-east (its lane heads north), a push back and to the right cannot
    # turn it round: with a floor along its velocity it would point south-east after one
    # tick and then back up freely; along the lane its speed north stays >= 0
    ne = np.array([1.0, 1.0]) / np.sqrt(2.0)
    ticks = _drive(True, [3.0, -3.0], heading=ne, speed=0.2, ticks=4)
    assert min(float(v[1]) for _, v in ticks) == 0.0
    assert min(float(p[1]) for p, _ in ticks) == pytest.approx(0.5 * 0.2 / np.sqrt(2.0))


def test_world_floor_follows_a_curved_lane():
    # on a lane bending left (a 60 m arc from the origin, heading north), a car 45 deg
    # round it is floored along the arc's tangent there, not along its start heading
    phi = np.linspace(0.0, 1.5, 80)
    lane = LanePath(np.stack([-60.0 + 60.0 * np.cos(phi), 60.0 * np.sin(phi)], axis=1))
    u = np.array([-np.sin(np.pi / 4), np.cos(np.pi / 4)])
    agent = SimAgent(id="ego", position=np.array([-60.0 + 60.0 * np.cos(np.pi / 4),
                                                  60.0 * np.sin(np.pi / 4)]),
                     velocity=0.5 * u, heading=np.array([0.0, 1.0]), standstill=True,
                     lane=lane)
    World([agent], 0.5, 3.0).step(-3.0 * u, {})
    assert float(agent.velocity @ agent.direction()) == pytest.approx(0.0, abs=1e-3)
    assert np.linalg.norm(agent.velocity) < 0.01


def _scene(curved: bool, half_width: float = 3.5):
    """An ego at 1 m/s north on its lane (a corridor ``half_width - edge_margin`` either
    side of its centre when ``curved``), a parked car 5.5 m behind it."""
    lane = (LanePath(np.array([[0.0, -50.0], [0.0, 50.0]]), left=half_width,
                     right=half_width) if curved else None)
    ego = AgentState(id="ego", position=[0.0, 0.0], velocity=[0.0, 1.0],
                     heading=[0.0, 1.0], lane=lane)
    cost = CostParams.typical(CFG, theta=1.0, desired_speed=5.0)
    parked = AgentState(id="v2", position=[0.0, -5.5], velocity=[0.0, 0.0],
                        heading=[0.0, 1.0])
    game = Game.build([ego, parked], [cost, cost], CFG)
    others = np.tile(parked.position, (1, CFG.horizon_steps, 1))  # (1, T, 2)
    return ego, cost, game, others


@pytest.mark.parametrize("curved", [False, True])
def test_screen_judges_and_costs_the_floored_motion(curved):
    ego, cost, game, others = _scene(curved)
    solo = game.solo(0)
    steps = CFG.horizon_steps
    radii = np.zeros((1, steps))
    acts = np.array([[0.0, -3.0], [0.0, -0.2], [1.0, 2.0]])
    floored = EgoScreen.build(ego, cost, solo, others, radii, np.zeros((1, steps)),
                              np.array([[1.0, 0.0]]), CFG.safe_distance, 1,
                              standstill=True)
    affine = EgoScreen.build(ego, cost, solo, others, radii, np.zeros((1, steps)),
                             np.array([[1.0, 0.0]]), CFG.safe_distance, 1)
    # the helper's J_self is the game's own where nothing is floored
    np.testing.assert_allclose(planar_self(solo, acts, 0.0, 0.0),
                               solo._self_costs_from(acts)[:, 0], rtol=1e-12, atol=1e-9)
    assert floored.reverses(acts).tolist() == [True, False, False]
    f_cost, f_margin = floored.evaluate(acts, each=True)
    a_cost, a_margin = affine.evaluate(acts, each=True)
    # rows that do not reverse are eq. 33's, unchanged
    np.testing.assert_allclose(f_cost[1:], a_cost[1:], rtol=1e-12)
    np.testing.assert_allclose(f_margin[1:], a_margin[1:], rtol=1e-12)
    # a = -3 north: 0.5 m in the first step, then standing; eq. 33 backs it 4.5 m up
    # (y_4 = 2 - 1.5 * 3), to 1 m from the parked car
    ys = np.array([0.5, 0.5, 0.5, 0.5])
    assert float(f_margin[0, 0]) == pytest.approx(ys[1:].min() + 5.5 - CFG.safe_distance)
    assert float(a_margin[0, 0]) == pytest.approx(-2.5 + 5.5 - CFG.safe_distance)
    # its cost: eq. 35 on the floored motion (q_lon = 0, on the lane centre, v = 0 from
    # step 1) plus J_ij to the parked car
    j_self = steps * CFG.r_lon * 5.0**2
    d2 = (ys + 5.5) ** 2
    j_pair = float((CFG.comfort_distance**2 / (d2 + CFG.delta)).sum())
    assert float(f_cost[0]) == pytest.approx(j_self + j_pair, rel=1e-9)


def test_floor_motion_is_standstill_offsets_on_a_straight_lane():
    u = np.array([0.6, 0.8])
    acc = np.array([[-3.0 * 0.6 + 0.8, -3.0 * 0.8 - 0.6], [0.0, 0.0]])  # brake, push
    shift, dv = floor_motion(1.0 * u, acc, np.tile(u, (4, 1)), 0.5)
    off = standstill_offsets(1.0, np.array([-3.0, 0.0]), 0.5, 4)
    np.testing.assert_allclose(shift, off[:, :, None] * u, atol=1e-12)
    # the velocity keeps its lateral part, its part along u floored at 0
    np.testing.assert_allclose(dv[0], np.array([0.5, 2.0, 3.5, 5.0])[:, None] * u,
                               atol=1e-12)
    assert not dv[1].any()


def test_planar_response_with_standstill_is_the_reference_corrector():
    # the compiled kernel has no planar standstill: a config with it runs the reference
    opts = SolverOptions(path="kernel")
    assert safe_response(opts, CFG.replace(standstill=True)) is safe_best_response


def test_safe_response_sees_that_braking_to_rest_keeps_clear_of_a_car_behind():
    # a corridor 0.1 m either side of the lane's centre: the ego cannot swerve
    ego, cost, game, _ = _scene(True, half_width=CFG.edge_margin + 0.1)
    cache = ProblemCache(CFG.max_iter)
    kw = {"game_like": game, "cache": cache, "safe_distance": CFG.safe_distance,
              "use_constraints": True, "substeps": 4}
    # parked cars 4.55 m ahead and 4.6 m behind: the ego must stay in y in [-0.6, 0.55]
    # from step 2 on. Stopping does it (y = 0.5 from step 1); eq. 33 needs a <= -1.8
    # to stay short of the car ahead at step 2 and a >= -1.73 to stay clear of the
    # one behind at step 4
    both = np.concatenate([np.tile([0.0, -4.6], (1, CFG.horizon_steps, 1)),
                           np.tile([0.0, 4.55], (1, CFG.horizon_steps, 1))])
    res = safe_best_response(ego, cost, both, np.zeros((2, CFG.horizon_steps)),
                             standstill=True, **kw)
    assert res.safe and res.margin >= -1e-7
    assert float(res.action[1]) <= -1.0  # it brakes
    # eq. 33 (no floor) cannot stop and stay: braking hard enough backs it into the car
    # behind within the horizon, so there it finds no safe strategy
    eq33 = safe_best_response(ego, cost, both, np.zeros((2, CFG.horizon_steps)), **kw)
    assert not eq33.safe


def test_stop_in_lane_brakes_inside_the_corridor_where_min_loss_leaves_it():
    # a corridor 0.5 m either side of the lane centre, a car 14 m ahead closing at 5
    # m/s with reachable balls of 0.5 k m: no strategy is safe
    lane = LanePath(np.array([[0.0, -50.0], [0.0, 80.0]]), left=CFG.edge_margin + 0.5,
                    right=CFG.edge_margin + 0.5)
    ego = AgentState(id="ego", position=[0.0, 0.0], velocity=[0.0, 5.0],
                     heading=[0.0, 1.0], lane=lane)
    cost = CostParams.typical(CFG, theta=1.0, desired_speed=5.0)
    oncoming = AgentState(id="v2", position=[0.0, 14.0], velocity=[0.0, -5.0],
                          heading=[0.0, -1.0])
    game = Game.build([ego, oncoming], [cost, cost], CFG)
    steps = CFG.horizon_steps
    k = np.arange(1, steps + 1)
    others = np.stack([np.zeros(steps), 14.0 - 5.0 * CFG.dt * k], axis=1)[None]
    radii = (0.5 * k)[None].astype(float)
    kw = {"game_like": game, "cache": ProblemCache(CFG.max_iter),
              "safe_distance": CFG.safe_distance, "use_constraints": True, "substeps": 4,
              "standstill": True}
    screen = EgoScreen.build(ego, cost, game.solo(0), others, radii, np.zeros((1, steps)),
                             np.array([[1.0, 0.0]]), CFG.safe_distance, 4, standstill=True)

    def inside(action):
        a = np.asarray(action, float)[None]
        return float(screen.edge_margin(a, screen.shifts(a))[0])

    loss = safe_best_response(ego, cost, others, radii, **kw)
    stop = safe_best_response(ego, cost, others, radii, stop_in_lane=True, **kw)
    assert not loss.safe and not stop.safe
    assert inside(loss.action) == pytest.approx(-3.25)  # swerves 3.25 m past the corridor
    assert inside(stop.action) == pytest.approx(0.5)  # stays on the lane centre
    # and stands still by the horizon's end: 5 m/s - 2 s * 2.75 m/s^2 < 0, floored
    assert stop.action.tolist() == pytest.approx([0.0, -2.75])
    assert float(final_speeds(screen, stop.action[None])[0]) == 0.0
