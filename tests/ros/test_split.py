"""The core's predictor/corrector split (ROS-free): ``predict`` in one planner object and
``correct`` in another, fed only what crosses the wire, decide exactly as ``step``."""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.planner import PCPGPlanner, Prediction
from pcpg_sim.core.loader import load_scenario


def _wire(pred: Prediction | None) -> Prediction | None:
    """What the corrector node rebuilds from pcpg/prediction: no actions, world accels."""
    if pred is None:
        return None
    return Prediction(ids=pred.ids, actions={}, positions=pred.positions.copy(),
                      velocities=pred.velocities.copy(), accelerations=pred.accelerations.copy())


def _run(method: str, seed: int, split: bool):
    scenario = load_scenario("oncoming")
    sample = scenario.sample(np.random.default_rng([seed, 0]))
    cache = ProblemCache(scenario.planner_config.max_iter)
    world = scenario.build(sample, method, cache)
    cfg = scenario.planner_config
    predictor = PCPGPlanner(cfg, method=method, cache=cache)
    corrector = PCPGPlanner(cfg, method=method, cache=cache)
    commands, corrected = [], []
    for _ in range(scenario.steps):
        obs = world.observations()
        if split:
            result = predictor.predict(world.time, obs[0], obs[1:])
            decision = corrector.correct(world.time, obs[0], obs[1:], _wire(result.prediction))
        else:
            decision = world.ego.policy.step(world.time, obs[0], obs[1:])
        world.step(decision.command, world.others_commands())
        commands.append(decision.command)
        corrected.append(decision.corrected.positions)
    return np.array(commands), np.array(corrected)


@pytest.mark.parametrize("method", ["pcpg", "pg", "pcpg-nominal"])
@pytest.mark.parametrize("seed", [0, 1])
def test_split_predictor_and_corrector_decide_exactly_as_step(method, seed):
    whole = _run(method, seed, split=False)
    split = _run(method, seed, split=True)
    np.testing.assert_array_equal(split[0], whole[0])
    np.testing.assert_array_equal(split[1], whole[1])


def test_no_prediction_gives_the_safe_fallback():
    scenario = load_scenario("oncoming")
    world = scenario.build({"offset": 1.0, "theta2": 2.0}, "pcpg",
                           ProblemCache(scenario.planner_config.max_iter))
    obs = world.observations()
    corrector = PCPGPlanner(scenario.planner_config)
    decision = corrector.correct(0.0, obs[0], obs[1:], None)
    assert "no prediction" in decision.diagnostics.fallback
    assert decision.command[1] < 0.0  # brakes along its lane (+y)


def test_a_prediction_for_other_agents_gives_the_safe_fallback():
    scenario = load_scenario("oncoming")
    world = scenario.build({"offset": 1.0, "theta2": 2.0}, "pcpg",
                           ProblemCache(scenario.planner_config.max_iter))
    obs = world.observations()
    predictor = PCPGPlanner(scenario.planner_config)
    pred = predictor.predict(0.0, obs[0], obs[1:]).prediction
    assert pred is not None
    decision = PCPGPlanner(scenario.planner_config).correct(0.0, obs[0], [], _wire(pred))
    assert "does not match the observed agents" in decision.diagnostics.fallback
