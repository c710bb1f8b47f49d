"""Fixed work, same answer (issue 14): a decision does the same work whatever its time
budget, so a decision over the budget is reported and never changes; the budget is a
watchdog."""

from __future__ import annotations

import dataclasses

import numpy as np

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.planner import PCPGPlanner, nearest_players
from pcpg_sim.soak import Traffic

TICKS = 30
RATE = 10.0


def _run(planner: PCPGPlanner) -> list:
    traffic = Traffic(50)  # the soak's traffic: SQP fails and IPOPT answers on some ticks
    out = []
    for k in range(1, TICKS + 1):
        ego, others = traffic.observations(k / RATE)
        out.append(planner.step(1e6 + k / RATE, ego, nearest_players(ego, others, 4)))
    return out


def _same(a, b) -> None:
    for k, (x, y) in enumerate(zip(a, b)):
        assert x.command.tobytes() == y.command.tobytes(), k
        assert x.prediction.positions.tobytes() == y.prediction.positions.tobytes(), k
        assert x.corrected.positions.tobytes() == y.corrected.positions.tobytes(), k
        dx, dy = x.diagnostics, y.diagnostics
        assert (dx.iterations, dx.local_solves, dx.potential, dx.fallback, dx.safe) == (
            dy.iterations, dy.local_solves, dy.potential, dy.fallback, dy.safe), k


def test_a_budget_every_decision_overruns_changes_no_decision():
    roomy = _run(PCPGPlanner(dataclasses.replace(PlannerConfig(), time_budget=10.0)))
    tiny = PCPGPlanner(dataclasses.replace(PlannerConfig(), time_budget=1e-4))
    tight = _run(tiny)
    _same(roomy, tight)
    assert not any(d.diagnostics.budget_exceeded for d in roomy)
    # every decision took longer than 0.1 ms: each is reported, and counted
    assert all(d.diagnostics.budget_exceeded for d in tight)
    assert [d.diagnostics.budget_overruns for d in tight] == list(range(1, TICKS + 1))
    assert tiny.predictor.overruns == TICKS
    # not vacuous: the ticks solved something (players in view, local solves done)
    assert all(d.diagnostics.players == 5 and d.diagnostics.local_solves >= 1 for d in roomy)


def test_an_injected_overrun_is_reported_and_the_command_kept():
    plain = _run(PCPGPlanner(PlannerConfig()))
    late = PCPGPlanner(PlannerConfig())
    calls = iter(range(10**6))
    overrun = {3, 8, 15}  # call indices: predict and correct alternate (predict first)
    late.inject = lambda stage: "overrun" if next(calls) in overrun else None
    slow = _run(late)
    _same(plain, slow)
    flagged = {k for k, d in enumerate(slow) if d.diagnostics.budget_exceeded}
    assert flagged >= {1, 4, 7}  # the ticks of calls 3 (correct), 8 (predict), 15 (correct)
    assert all(not d.diagnostics.fallback for d in slow)
    assert np.all(np.isfinite([d.command for d in slow]))
