"""Injected solver faults (the test-only ``fault_injection`` parameter) in running nodes:
each falls back within the tick's budget to the braking command, flagged ERROR, and the
next tick recovers. A predictor that goes away gets the same fallback after
``prediction_timeout``."""

from __future__ import annotations

import time

import numpy as np
import pytest

from pcpg_msgs_py import seconds_to_ns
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
    g = graph_factory(predictor={"fault_injection": "exception@1,nonconvergence@3,overrun@5"},
                      corrector={"fault_injection": "exception@7,overrun@9"})
    expected = {1: "injected solver exception", 3: "predictor did not converge",
                5: "predictor overran the tick deadline", 7: "corrector failed: RuntimeError",
                9: "corrector overran the tick deadline"}
    g.tick(0)  # builds the solver problems
    for k in range(1, 11):
        cmd, (level, text, values), wall = timed_tick(g, k)
        if k in expected:
            assert level == "ERROR", (k, text)
            assert values["fallback"] and values["safe"] == "false"
            np.testing.assert_allclose(cmd, BRAKE)
            if k < 7:  # a predictor fault: the predictor names it (ERROR), and the
                # corrector, given an empty prediction, says the predictor failed
                plevel, ptext, _ = g.pstatus[seconds_to_ns(g.stamp(k))]
                assert plevel == "ERROR" and expected[k] in ptext
                assert "predictor failed" in text
            else:
                assert expected[k] in text
            # the 30 ms the driver leaves between agents and ego, transport, and for an
            # overrun the budget it spent: the brake is out within the tick's budget
            # (+ 0.15 s for transport and this busy machine)
            assert wall < 0.03 + BUDGET + 0.15, (k, wall)
        else:
            assert level in ("OK", "WARN") and values["fallback"] == "", (k, text)
            assert values["players"] == "2"
    assert values["fallbacks"] == str(len(expected))  # counted by the corrector
    assert g.predictor.fallbacks == 3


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
