"""Injected solver faults (the test-only ``fault_injection`` parameter) in running nodes:
a failed solve falls back within the tick's budget to the braking command, flagged ERROR,
and the next tick recovers; a solve that overruns the time budget is reported and its
command sent as it is (the budget is a watchdog). A predictor that goes away gets the
braking fallback after ``prediction_timeout``."""

from __future__ import annotations

import time

import numpy as np
import pytest

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.errors import ConfigError
from pcpg_planner.testing.faults import FaultPlan

pytestmark = pytest.mark.ros

BUDGET = PlannerConfig().time_budget  # 0.2 s
BRAKE = (0.0, -PlannerConfig().accel_max)  # ego at 5 m/s north: brake at accel_max


def timed_tick(g, k):
    start = time.perf_counter()
    cmd, status = g.tick(k)
    return cmd, status, time.perf_counter() - start


def test_injected_faults_fall_back_flagged_and_the_next_tick_recovers(graph_factory):
    failures = {"predictor": "exception@1,nonconvergence@3", "corrector": "exception@7"}
    g = graph_factory(predictor={"fault_injection": failures["predictor"] + ",overrun@5"},
                      corrector={"fault_injection": failures["corrector"] + ",overrun@9"})
    twin = graph_factory(predictor={"fault_injection": failures["predictor"]},
                         corrector={"fault_injection": failures["corrector"]})
    expected = {1: "injected solver exception", 3: "predictor did not converge",
                7: "corrector failed: RuntimeError"}
    overran = {5, 9}
    g.tick(0)  # builds the solver problems
    twin.tick(0)
    for k in range(1, 11):
        cmd, (level, text, values), wall = timed_tick(g, k)
        twin_cmd, _ = twin.tick(k)
        if k in expected:
            assert level == "ERROR", (k, text)
            assert values["fallback"] and values["safe"] == "false"
            np.testing.assert_allclose(cmd, BRAKE)
            if k < 7:  # a predictor fault: the predictor names it (ERROR), and the
                # corrector, given an empty prediction, says the predictor failed
                plevel, ptext, _ = g.predictor_status(g.stamp(k))
                assert plevel == "ERROR" and expected[k] in ptext
                assert "predictor failed" in text
            else:
                assert expected[k] in text
            # the 30 ms the driver leaves between agents and ego, transport: the brake
            # is out within the tick's budget (+ 0.15 s for transport and this busy
            # machine)
            assert wall < 0.03 + BUDGET + 0.15, (k, wall)
        else:
            assert level in ("OK", "WARN") and values["fallback"] == "", (k, text)
            assert values["players"] == "2"
        if k in overran:  # over the budget, reported, and the command is the same
            assert wall > BUDGET, (k, wall)
            if k == 5:
                plevel, ptext, pvalues = g.predictor_status(g.stamp(k))
                assert pvalues["budget_exceeded"] == "true" and plevel == "WARN", ptext
        # every command, the overrun ticks' included, is the twin's, bit for bit
        assert cmd == twin_cmd, (k, cmd, twin_cmd)
    assert values["fallbacks"] == str(len(expected))  # counted by the corrector
    assert g.predictor.fallbacks == 2


def test_fault_plan_refuses_a_bad_spec_naming_the_key():
    with pytest.raises(ConfigError, match="'fault_injection' = 'boom@1' is not allowed"):
        FaultPlan("boom@1")
    with pytest.raises(ConfigError, match="item 'exception@x'"):
        FaultPlan("exception@x")
    plan = FaultPlan(" exception@0, overrun@2 ")
    assert [plan("predict") for _ in range(4)] == ["exception", None, "overrun", None]


def test_a_predictor_that_goes_away_gives_the_braking_fallback(graph_factory):
    g = graph_factory(corrector={"prediction_timeout": 0.3})
    for k in range(3):
        g.tick(k)
    g.executor.remove_node(g.predictor)
    g.predictor.destroy_node()
    g.nodes.remove(g.predictor)
    del g.taken[id(g.predictor)]
    for k in range(3, 6):
        cmd, (level, text, values), wall = timed_tick(g, k)
        assert level == "ERROR" and "no pcpg/prediction within prediction_timeout 0.3 s" in text
        np.testing.assert_allclose(cmd, BRAKE)
        assert 0.3 <= wall < 0.3 + 0.5
    assert values["fallbacks"] == "3"
