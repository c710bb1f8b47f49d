"""Live parameters through a running node's ``set_parameters`` service, from a small rclpy
client (there is no ros2 CLI): the live ones are used at the next decision, the rest are
refused with ``successful=False`` and a reason, and ``--help`` lists the live ones."""

from __future__ import annotations

import time
from typing import Any

import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter

from pcpg_planner.nodes import corrector_node, predictor_node
from pcpg_planner.nodes.live_params import LIVE

from ..reliability.conftest import Graph

pytestmark = pytest.mark.ros

BUDGET = {"planner.time_budget": 10.0}  # no solve is cut short on a loaded machine


def set_remote(g: Graph, node: str, **values: Any) -> list[Any]:
    """Call ``<ns>/<node>/set_parameters`` from the graph's driver; the results."""
    client = g.driver.create_client(SetParameters, f"{g.ns}/{node}/set_parameters")
    try:
        g.spin_until(client.service_is_ready, 15.0, f"{node}'s set_parameters service")
        request = SetParameters.Request(parameters=[
            Parameter(k.replace("__", "."), value=v).to_parameter_msg()
            for k, v in values.items()])
        future = client.call_async(request)
        g.spin_until(future.done, 15.0, f"{node}'s answer")
        return list(future.result().results)
    finally:
        g.driver.destroy_client(client)


def test_live_parameters_apply_at_the_next_decision(graph_factory):
    g = graph_factory(predictor=BUDGET, corrector=BUDGET)
    for node in ("pcpg_predictor", "pcpg_corrector"):
        results = set_remote(g, node, max_age=0.2, publish_markers=True,
                             planner__time_budget=5.0)
        assert [r.successful for r in results] == [True, True, True], results
    assert g.corrector.max_age == g.corrector.input.max_age == 0.2
    assert g.predictor.input.max_age == 0.2
    assert g.predictor.markers and g.corrector.markers
    assert g.predictor.time_budget == g.corrector.time_budget == 5.0
    # a snapshot 0.5 s old: planned under max_age 1 s, braked under the new 0.2 s
    command, (level, text, _) = g.tick(0, stamp=time.time() - 0.5)
    assert level == "ERROR" and "max_age 0.2 s" in text, text
    assert command[1] < 0.0  # brakes along its lane (+y)
    assert g.corrector.input.drops.get("too_old") == 1


def test_the_other_parameters_are_refused_with_a_reason(graph_factory):
    g = graph_factory(predictor=BUDGET, corrector=BUDGET)
    (method,) = set_remote(g, "pcpg_corrector", method="pg")
    assert not method.successful
    assert "method cannot change while pcpg_corrector runs" in method.reason
    assert "live: max_age, publish_markers, planner.time_budget" in method.reason
    assert g.corrector.get_parameter("method").value == "pcpg"
    (dt,) = set_remote(g, "pcpg_predictor", planner__dt=0.25)
    assert not dt.successful and "planner.dt" in dt.reason
    assert g.predictor.get_parameter("planner.dt").value == 0.5
    # SetParameters sets each parameter on its own: the live one is applied
    live, grace = set_remote(g, "pcpg_predictor", max_age=3.0, snapshot_grace=0.2)
    assert live.successful and not grace.successful
    assert "snapshot_grace cannot change" in grace.reason
    assert g.predictor.input.max_age == 3.0
    (bad,) = set_remote(g, "pcpg_predictor", max_age=-1.0)  # the descriptor's range
    assert not bad.successful
    assert g.predictor.input.max_age == 3.0
    _, status = g.tick(0)  # the node still plans
    assert status[0] != "ERROR", status


@pytest.mark.parametrize("module", [predictor_node, corrector_node])
def test_help_lists_the_live_parameters(module, capsys):
    assert module.main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "live parameters (SetParameters on a running node" in out
    for name in LIVE:
        assert f"  {name}: " in out
