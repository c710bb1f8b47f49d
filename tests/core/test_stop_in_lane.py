"""The ``stop_in_lane`` fallback with the others' observed lines (``stop_aside``): with no
safe strategy the ego keeps, inside its corridor and with its rectangle on the road, the
most room from where the others really drive, not from where the prediction expects
them (core/standstill.py, docs/results.md, seed 101 run 25 of the oncoming road)."""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_planner.core import frenet
from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.corrector import EgoScreen, safe_best_response
from pcpg_planner.core.game import AgentState, CostParams, Game
from pcpg_planner.core.lanes import LanePath
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.standstill import final_speeds, line_clearance, road_margin

CFG = PlannerConfig()
STEPS = CFG.horizon_steps
K = np.arange(1, STEPS + 1)


def _scene():
    """A straight road, its corridor 2 m either side of the ego's lane centre (the
    edges 1 m further); an oncoming car 0.3 m to the ego's right, 16 m ahead, both at
    5 m/s. Its observed line is straight; the prediction has it swerve 0.6 m per step
    towards the ego's left (x = -2.1 at step 4), into the room the ego would take;
    reachable balls of 0.5 k m leave no safe strategy."""
    lane = LanePath(np.array([[0.0, -50.0], [0.0, 80.0]]), left=CFG.edge_margin + 2.0,
                    right=CFG.edge_margin + 2.0)
    ego = AgentState(id="ego", position=[0.0, 0.0], velocity=[0.0, 5.0],
                     heading=[0.0, 1.0], lane=lane)
    cost = CostParams.typical(CFG, theta=1.0, desired_speed=5.0)
    oncoming = AgentState(id="v2", position=[0.3, 16.0], velocity=[0.0, -5.0],
                          heading=[0.0, -1.0])
    game = Game.build([ego, oncoming], [cost, cost], CFG)
    line = np.stack([np.full(STEPS, 0.3), 16.0 - 5.0 * CFG.dt * K], axis=1)[None]
    predicted = line.copy()
    predicted[0, :, 0] = 0.3 - 0.6 * K
    radii = (0.5 * K)[None].astype(float)
    screen = EgoScreen.build(ego, cost, game.solo(0), predicted, radii, np.zeros((1, STEPS)),
                             np.array([[1.0, 0.0]]), CFG.safe_distance, 4, standstill=True)
    kw = {"game_like": game, "cache": ProblemCache(CFG.max_iter),
          "safe_distance": CFG.safe_distance, "use_constraints": True, "substeps": 4,
          "standstill": True, "stop_in_lane": True}
    return ego, cost, predicted, radii, line, screen, kw


def _end_x(screen: EgoScreen, action) -> float:
    """The ego's lateral position at step T on its standstill motion."""
    a = np.asarray(action, float)[None]
    pos, _ = frenet.rollout(screen.solo.frames, a)
    shift = screen.shifts(a)
    return float((pos[0, -1, 0] + (0.0 if shift is None else shift[0, -1]))[0])


def test_stop_in_lane_moves_aside_from_the_observed_line_inside_the_road():
    ego, cost, predicted, radii, line, screen, kw = _scene()
    lines = (line, CFG.safe_distance)
    slowest = safe_best_response(ego, cost, predicted, radii, **kw)
    aside = safe_best_response(ego, cost, predicted, radii, observed_lines=lines, **kw)
    assert not slowest.safe and not aside.safe
    # without the lines: the slowest action, straight braking, stopped on its own line
    assert slowest.action.tolist() == pytest.approx([0.0, -3.0])
    assert _end_x(screen, slowest.action) == pytest.approx(0.0, abs=1e-9)
    assert float(final_speeds(screen, slowest.action[None])[0]) == 0.0
    # with them: 1.125 m to its left by the horizon's end, away from the oncoming car's
    # line (though the prediction has that car swerve there), 0.6 m more room from it
    assert aside.action.tolist() == pytest.approx([-0.75, -1.0])
    assert _end_x(screen, aside.action) == pytest.approx(-1.125)
    gain = (line_clearance(screen, lines, aside.action[None])
            - line_clearance(screen, lines, slowest.action[None]))
    assert float(gain[0]) == pytest.approx(0.607, abs=1e-3)
    # inside the corridor (0.875 m to spare) and its rectangle on the road, oriented along
    # its velocity (0.086 m to spare: the heading rule bounds how sharply it swerves)
    a = aside.action[None]
    assert float(screen.edge_margin(a, screen.shifts(a))[0]) == pytest.approx(0.875)
    assert float(road_margin(screen, a)[0]) == pytest.approx(0.086, abs=1e-3)


def test_road_margin_counts_a_sideways_slide_as_the_car_turned_across_the_road():
    # the rectangle reaches W / 2 = 0.9 m to either side driving along the lane and
    # L / 2 = 2.2 m sliding sideways above BODY_MIN_SPEED, with 3 m of road each side of
    # the lane centre: driving along it at the centre leaves 2.1 m; sliding sideways at
    # 1 m/s, 2 m off the centre at step 4, leaves 3 - 2 - 2.2 = -1.2 m (off the road)
    _, _, _, _, _, screen, _ = _scene()
    assert float(road_margin(screen, np.array([[0.0, 0.0]]))[0]) == pytest.approx(3.0 - 0.9)
    ego = AgentState(id="ego", position=[0.0, 0.0], velocity=[1.0, 0.0], heading=[0.0, 1.0],
                     lane=screen.ego.lane)
    solo = Game.build([ego], [screen.ego_cost], CFG).solo(0)
    none = np.zeros((0, STEPS))
    slide = EgoScreen.build(ego, screen.ego_cost, solo, np.zeros((0, STEPS, 2)), none, none,
                            np.zeros((0, 2)), CFG.safe_distance, 4, standstill=True)
    assert float(road_margin(slide, np.array([[0.0, 0.0]]))[0]) == pytest.approx(-1.2)


def test_oncoming_road_seed_101_run_25_moves_aside_with_stop_aside_only():
    """The calibration run of docs/results.md (offset 0.28 m, theta2 9.34): on the 7 m
    road with the cover, the slowest-action fallback stops the ego on its line and the
    aggressive driver's rectangle comes within 2 mm of it; with ``stop_aside``
    the ego moves aside (x = -1.31 m at t = 7.5 s), 0.77 m between the rectangles, its
    rectangle never off the road."""
    from pcpg_sim.core.runner import simulate
    from pcpg_sim.core.study import study_scenario

    base = {"scenario.road_edges": True, "planner.footprint_circles": 3,
            "scenario.standstill": True, "planner.standstill": True,
            "planner.stop_in_lane": True}
    out = {}
    for aside in (False, True):
        sc = study_scenario("oncoming", None, {**base, "planner.stop_aside": aside})
        sample = sc.sample(np.random.default_rng([101, 25]))
        trace, metrics = simulate(sc, sample, "pcpg", ProblemCache(sc.planner_config.max_iter),
                                  noise_rng=np.random.default_rng([101, 25, 1]))
        out[aside] = (trace, metrics, sc.extra_metrics(trace))
    trace, metrics, extra = out[False]
    assert metrics.min_gap < 0.005  # measured 0.0019 m (an overlap on the code of 9f2a994)
    assert float(np.abs(trace.positions[:, 0, 0]).max()) < 0.1  # on its own line
    trace, metrics, extra = out[True]
    assert not metrics.collision
    assert metrics.min_gap == pytest.approx(0.767, abs=0.005)
    assert extra["off_road_s"] == 0.0
    assert float(trace.positions[15, 0, 0]) == pytest.approx(-1.31, abs=0.01)
