"""Issue 16, curved lanes and road edges (core/frenet.py, core/lanes.py): straight lanes
keep today's numbers, the path model follows an arc, the corrector keeps an ego inside
its corridor, and an ego drives a 60 m-radius arc without leaving the road."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from pcpg_planner.core.corrector import safe_best_response
from pcpg_planner.core.errors import PCPGError
from pcpg_planner.core.frenet import cas_frames
from pcpg_planner.core.game import AgentState, CostParams, Game, Model
from pcpg_planner.core.lanes import LanePath
from pcpg_planner.core.nlp import ProblemCache, potential_problem
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.planner import Observation, PCPGPlanner
from pcpg_planner.core.solver import _glob

from .helpers import CFG

R = 60.0


def arc(radius=R, start=-0.2, stop=2.5, points=100):
    """A counter-clockwise arc about the origin, from angle ``start`` to ``stop``."""
    th = np.linspace(start, stop, points)
    return np.stack([radius * np.cos(th), radius * np.sin(th)], axis=1)


def on_arc(angle, speed, radius=R):
    """Position and velocity of a car driving the arc counter-clockwise."""
    return (radius * np.array([math.cos(angle), math.sin(angle)]),
            speed * np.array([-math.sin(angle), math.cos(angle)]))


def test_lane_path_projects_and_samples_an_arc():
    lane = LanePath(arc(points=400))
    s, lat = lane.project([R - 1.0, 0.0])  # 1 m inside the curve: to the left
    assert s == pytest.approx(0.2 * R, abs=1e-3) and lat == pytest.approx(1.0, abs=1e-3)
    pts, tan = lane.sample([0.2 * R + 0.5 * math.pi * R])  # a quarter turn on
    np.testing.assert_allclose(pts[0], [0.0, R], atol=2e-3)
    np.testing.assert_allclose(tan[0], [-1.0, 0.0], atol=1e-2)
    with pytest.raises(PCPGError, match="two or more"):
        LanePath(np.array([[0.0, 0.0]]))
    with pytest.raises(PCPGError, match="positive distances"):
        LanePath(arc(), left=-1.0)


def test_a_straight_two_point_polyline_is_todays_lane_bit_for_bit():
    """set_lane(point, direction) and set_lane([p, p + d]) give the same decisions, to
    the bit, over a few ticks of an oncoming encounter (both are kept as a line)."""
    out = []
    for polyline in (False, True):
        pl = PCPGPlanner(CFG)
        for aid, p, d in (("ego", [0.0, 0.0], [0.0, 1.0]), ("o", [1.0, 30.0], [0.0, -1.0])):
            if polyline:
                pl.set_lane(aid, [p, np.add(p, d)])
            else:
                pl.set_lane(aid, p, d)
        cmds = []
        for t in range(4):
            d = pl.step(t * CFG.dt, Observation("ego", [0.0, 5.0 * t * CFG.dt], [0.0, 5.0]),
                        [Observation("o", [1.0, 30.0 - 5.0 * t * CFG.dt], [0.0, -5.0])])
            cmds.append(d.command.copy())
        out.append(np.array(cmds))
        assert not isinstance(pl.lanes["ego"], LanePath)
    assert np.array_equal(out[0], out[1])


@pytest.mark.parametrize("model", [Model.PLANAR, Model.PATH])
def test_the_curved_computation_on_a_straight_lane_is_eq_33(model):
    """The per-step machinery on a straight polyline gives the closed form's numbers
    (to rounding): costs, pair terms, potential and rollout."""
    rng = np.random.default_rng(3)
    straight, curved, costs = [], [], []
    for i in range(3):
        p = rng.normal(size=2) * 10
        h = rng.normal(size=2)
        h /= np.linalg.norm(h)
        v = h * 5 + (rng.normal(size=2) if model is Model.PLANAR else 0.0)
        a = AgentState(id=f"a{i}", position=p, velocity=v, heading=h, lane_point=p + 0.5,
                       model=model)
        straight.append(a)
        curved.append(dataclasses.replace(a, lane=LanePath(np.stack([p + 0.5, p + 0.5 + h]))))
        costs.append(CostParams.typical(CFG, theta=1.0 + i, desired_speed=4.0 + i))
    g0, g1 = Game.build(straight, costs, CFG), Game.build(curved, costs, CFG)
    assert g1.curved and not g0.curved
    x = rng.uniform(-3, 3, size=(9, g0.n_actions))
    for name in ("self_costs", "pair_costs", "potential", "agent_costs"):
        np.testing.assert_allclose(getattr(g1, name)(x), getattr(g0, name)(x), rtol=1e-12)
    np.testing.assert_allclose(g1.rollout(x)[0], g0.rollout(x)[0], atol=1e-12)


@pytest.mark.parametrize("speed", [5.0, 10.0, 15.0])
def test_the_path_model_follows_an_arc_of_60_m(speed):
    """A path agent on the 60 m arc, actions -3, 0, 3 m/s^2 over the 2 s horizon: the
    predicted positions against the arc's at the same travelled distance. Tolerance:
    0.02 m at a = 0 (the polyline's chords), 0.85 m at +-3 (the fixed directions);
    measured 0.006 m and 0.61 m at 10 m/s, where the straight model is 3.3 m and 5.0 m
    off (tested: below a quarter of it; the table: tools/frenet_arc.py)."""
    lane = LanePath(arc(start=0.0, stop=2.0, points=400))
    curved = AgentState("a", [R, 0.0], [0.0, speed], heading=[0, 1], model=Model.PATH,
                        lane=lane)
    straight = dataclasses.replace(curved, lane=None)
    cost = [CostParams.typical(CFG, theta=1.0, desired_speed=5.0)]
    k = np.arange(1, CFG.horizon_steps + 1)
    for acc, tol in ((0.0, 0.02), (-3.0, 0.85), (3.0, 0.85)):
        s = k * CFG.dt * speed + CFG.dt**2 * k * (k - 1) / 2 * acc
        true = np.stack([R * np.cos(s / R), R * np.sin(s / R)], axis=1)
        err = [np.max(np.hypot(*(Game.build([a], cost, CFG).rollout(np.array([[acc]]))[0]
                                 [0, :, 0] - true).T)) for a in (curved, straight)]
        assert err[0] <= tol and err[0] <= 0.25 * err[1], (acc, err)


def _ego_on_arc(offset=0.0, left=1.75, right=1.75, edge_weight=CFG.edge_weight):
    lane = LanePath(arc(), offset=offset, left=left, right=right)
    p, v = on_arc(0.0, 5.0)
    ego = AgentState("ego", p, v, heading=[0.0, 1.0], lane=lane)
    cost = dataclasses.replace(CostParams.typical(CFG, theta=1.0, desired_speed=5.0),
                               edge_weight=edge_weight)
    return ego, cost


def _respond(ego, cost):
    other = AgentState("far", [-500.0, 0.0], [0.0, 0.0])  # never near: no capsule binds
    game = Game.build([ego, other], [cost, cost], CFG)
    pos = np.transpose(game.rollout(np.zeros(4))[0][0, :, 1:], (1, 0, 2))
    resp = safe_best_response(ego, cost, pos, np.zeros((1, CFG.horizon_steps)),
                              game_like=game, cache=ProblemCache(CFG.max_iter),
                              safe_distance=CFG.safe_distance, use_constraints=True)
    solo = game.solo(0)
    lat = (solo.rollout(resp.action[None])[0][0, :, 0] - solo.frames.ref[:, 0])
    lat = (lat * solo.frames.nrm[:, 0]).sum(axis=1)
    return resp, lat


def test_the_corrector_keeps_an_ego_asked_to_leave_its_corridor_inside_it():
    """The ego's lane asks for a line 4 m left of the centreline, beyond its left edge
    (1.75 m, margin 1 m), with no barrier in its cost (edge_weight 0): the corrector's
    hard corridor constraint keeps its offset at steps 2..T within 0.75 m, and without
    edges the same ego goes on past it."""
    resp, lat = _respond(*_ego_on_arc(offset=4.0, edge_weight=0.0))
    assert resp.safe and resp.margin >= -1e-7
    centre = lat[1:] + 4.0  # from the centreline
    assert np.all(centre <= 1.75 - 1.0 + 1e-6), centre
    assert centre[-1] == pytest.approx(0.75, abs=1e-3)  # it goes as far as allowed
    _, free = _respond(*_ego_on_arc(offset=4.0, left=None, right=None, edge_weight=0.0))
    assert free[-1] + 4.0 > 1.5


def test_the_kernel_path_hands_curved_games_to_the_reference():
    ego, _ = _ego_on_arc()
    obs = Observation("ego", ego.position, ego.velocity)
    lead = Observation("lead", *on_arc(20.0 / R, 3.0))
    cmds = []
    for opts in (SolverOptions(), SolverOptions(path="kernel")):
        pl = PCPGPlanner(CFG, options=opts)
        for aid in ("ego", "lead"):
            pl.set_lane(aid, arc(), left=1.75, right=1.75)
        cmds.append(pl.step(0.0, obs, [lead]).command)
    assert np.array_equal(cmds[0], cmds[1])


def test_a_curved_game_with_a_footprint_cover_is_the_same_in_numpy_and_casadi():
    cfg = dataclasses.replace(CFG, footprint_circles=3)
    lane = LanePath(arc(), left=1.75, right=1.75)
    p, v = on_arc(0.0, 5.0)
    q, w = on_arc(0.2, 3.0)
    agents = [AgentState("ego", p, v, heading=v / 5.0, lane=lane, length=5.0, width=2.0),
              AgentState("o", q, w, heading=w / 3.0, lane=lane, length=5.0, width=2.0)]
    cost = CostParams.typical(cfg, theta=1.0, desired_speed=5.0)
    game = Game.build(agents, [cost, cost], cfg)
    assert game.curved and game.covered
    prob = potential_problem(game.models, game.horizon_steps, 10, circles=3, curved=True)
    par = np.concatenate([game.params.ravel(), cas_frames(game.frames).ravel(), _glob(game)])
    x = np.random.default_rng(0).uniform(-3, 3, (6, game.n_actions))
    f = np.array([float(prob.objective(xx, par)) for xx in x])
    np.testing.assert_allclose(f, game.potential(x), rtol=1e-12)


@pytest.mark.parametrize("circles", [1, 3])
def test_closed_loop_on_a_60_m_arc_the_ego_follows_its_lane_and_stays_on_the_road(circles):
    """40 ticks (20 s) behind a slower leader (3 m/s, 20 m ahead) on a one-lane road of
    3.5 m on the 60 m arc, the ego planar (eq. 33 in the world), wanting 5 m/s: it turns
    with the road, keeps its centre within the corridor (0.75 m of the centreline, the
    edge 1.75 m less its 1 m margin) so its 1.8 m wide body never crosses an edge, and
    keeps more than d_safe from the leader; with the point model and with a 3-circle
    footprint cover. Alone it keeps within 0.2 m of its line."""
    cfg = dataclasses.replace(CFG, footprint_circles=circles)
    for with_lead in (True, False):
        pl = PCPGPlanner(cfg)
        for aid in ("ego", "lead"):
            pl.set_lane(aid, arc(), left=1.75, right=1.75)
        p, v = on_arc(0.0, 5.0)
        th_lead, worst, gap = 20.0 / R, 0.0, math.inf
        for tick in range(40):
            lp, lv = on_arc(th_lead, 3.0)
            others = [Observation("lead", lp, lv)] if with_lead else []
            d = pl.step(tick * CFG.dt, Observation("ego", p.copy(), v.copy()), others)
            assert not d.diagnostics.fallback
            p, v = p + v * CFG.dt, v + d.command * CFG.dt
            th_lead += 3.0 * CFG.dt / R
            worst = max(worst, abs(math.hypot(*p) - R))
            gap = min(gap, float(np.hypot(*(p - on_arc(th_lead, 3.0)[0]))))
        ang = math.atan2(p[1], p[0])
        if with_lead:
            assert worst <= 0.75 + 0.02 and worst + 0.9 < 1.75
            assert gap > CFG.safe_distance
            assert ang > 20.0 / R + 40 * CFG.dt * 3.0 / R - 15.0 / R  # it kept up
        else:
            assert worst <= 0.2
            assert ang == pytest.approx(40 * CFG.dt * 5.0 / R, abs=0.05)


def test_an_ego_alone_with_a_footprint_cover_plans_on_a_straight_lane_too():
    """One agent has no pair to cover: its game's pair constants are empty, not an
    error (the predictor fell back to braking before)."""
    pl = PCPGPlanner(dataclasses.replace(CFG, footprint_circles=3))
    d = pl.step(0.0, Observation("ego", [0.0, 0.0], [0.0, 5.0]), [])
    assert not d.diagnostics.fallback and abs(d.command[1]) < 0.1


def test_closed_loop_a_path_ego_follows_a_path_leader_round_the_arc():
    """Both cars on the 60 m arc as path agents (they move along the lane: s += v dt,
    v += a dt, a the command along the tangent), the leader 20 m ahead at 3 m/s: every
    tick is safe, the ego settles at the leader's speed and keeps more than d_safe of
    arc behind it (the reachable segments turn with the leader's lane)."""
    pl = PCPGPlanner(CFG, model="path")
    for aid in ("ego", "lead"):
        pl.set_lane(aid, arc(), left=1.75, right=1.75)
    s, v, s_lead, gap = 0.0, 5.0, 20.0, math.inf
    for tick in range(40):
        (p, vel), (q, w) = on_arc(s / R, v), on_arc(s_lead / R, 3.0)
        d = pl.step(tick * CFG.dt, Observation("ego", p, vel), [Observation("lead", q, w)])
        assert not d.diagnostics.fallback and d.diagnostics.safe
        along = float(d.command @ on_arc(s / R, 1.0)[1])
        s, v = s + v * CFG.dt, max(0.0, v + along * CFG.dt)
        s_lead += 3.0 * CFG.dt
        gap = min(gap, s_lead - s)
    assert gap > CFG.safe_distance and v == pytest.approx(3.0, abs=0.1)


def test_the_bulge_widens_a_tangent_segment_to_hold_the_arc():
    """On the 60 m arc a segment of half-length h along the tangent misses the lane by
    h^2 / (2 R) at its ends: the bulge is at least that, and within 3 cm of it (the
    polyline's 0.4 m segments: its tangent is a segment's); on a straight lane, 0."""
    from pcpg_planner.core.frenet import bulge

    lane = LanePath(arc(points=400))
    half = np.array([1.0, 4.0, 8.0])
    got = bulge(lane, np.full(3, 30.0), half)
    assert np.all(got >= half**2 / (2 * R)) and np.all(got <= half**2 / (2 * R) + 0.03)
    line = LanePath(np.array([[0.0, 0.0], [0.0, 100.0]]))
    assert np.all(bulge(line, np.full(3, 30.0), half) < 1e-12)
