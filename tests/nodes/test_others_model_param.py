"""``others_model``: the predictor and the corrector nodes plan an ego of one model among
others of another (a path-following ego among planar cars), as the core planner does
with ``PCPGPlanner(model=..., others_model=...)``; empty means as ``model``, and a value
that is not a model is refused naming the key."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rclpy.parameter import Parameter

from pcpg_msgs_py import from_odometry
from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.errors import ConfigError
from pcpg_planner.core.game import Model
from pcpg_planner.core.planner import PCPGPlanner
from pcpg_planner.nodes import corrector_node, predictor_node
from pcpg_planner.nodes.adapters import to_core
from pcpg_planner.nodes.params import CORRECTOR_PARAMS, PREDICTOR_PARAMS, help_text

from ..reliability.conftest import Graph, odom

pytestmark = pytest.mark.ros

NODES = {"predictor": predictor_node.PredictorNode, "corrector": corrector_node.CorrectorNode}
BUDGET = {"planner.time_budget": 10.0}  # no solve is cut short on a loaded machine


@pytest.mark.parametrize("name", sorted(NODES))
@pytest.mark.parametrize(("given", "want"), [(None, Model.PATH), ("planar", Model.PLANAR),
                                             ("", Model.PATH)])
def test_the_node_stage_takes_the_others_model(context, name, given, want) -> None:
    overrides = [Parameter("model", value="path")]
    if given is not None:
        overrides.append(Parameter("others_model", value=given))
    node = NODES[name](context=context, parameter_overrides=overrides)
    try:
        beliefs = node.stage.beliefs
        assert (beliefs.model, beliefs.others_model) == (Model.PATH, want)
    finally:
        node.destroy_node()


@pytest.mark.parametrize("name", sorted(NODES))
def test_a_bad_others_model_is_refused_naming_the_key(context, name) -> None:
    with pytest.raises(ConfigError, match="'others_model' = 'bicycle' is not allowed"):
        NODES[name](context=context,
                    parameter_overrides=[Parameter("others_model", value="bicycle")])


def test_help_lists_the_others_model() -> None:
    for params in (PREDICTOR_PARAMS, CORRECTOR_PARAMS):
        text = help_text([], params)
        assert "others_model" in text and "path-following ego among planar cars" in text


def test_a_path_ego_among_planar_cars_is_the_core_planner() -> None:
    params = {**BUDGET, "model": "path", "others_model": "planar"}
    g = Graph(predictor=params, corrector=params)
    try:
        got = [g.tick(k)[0] for k in range(3)]
    finally:
        g.close()
    assert all(c is not None for c in got)
    config = PlannerConfig().replace(time_budget=BUDGET["planner.time_budget"])
    predictor = PCPGPlanner(config, model="path", others_model="planar")
    corrector = PCPGPlanner(config, model="path", others_model="planar")
    want = []
    for k in range(3):
        t = g.stamp(k)
        ego = to_core(from_odometry(odom("ego", t, (0.0, 2.5 * k), (0.0, 5.0))))
        others = [to_core(from_odometry(odom("v2", t, (0.5, 60.0 - 5.0 * k), (0.0, -5.0))))]
        result = predictor.predict(t, ego, others)
        assert result.prediction is not None
        assert result.prediction.actions["ego"].shape == (1,)  # along its path
        assert result.prediction.actions["v2"].shape == (2,)  # planar
        want.append(tuple(corrector.correct(t, ego, others, result).command))
    assert np.max(np.abs(np.subtract(got, want))) < 1e-9
    assert all(math.isclose(c[0], 0.0, abs_tol=1e-9) for c in got)  # the path runs north
