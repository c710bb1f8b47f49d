"""Issue 14, "fixed work, same answer": one small study run twice, on a quiet machine and
beside six CPU-bound processes, gives the same outputs bit for bit.

The runs use the scenarios' configured time budget (0.2 s, what the nodes run with), not
the studies' 10 s, so the load may push decisions over the budget: each of those is only
reported (``budget_exceeded``), and every tick of the loaded run does the work of the
quiet one (the same iterations and local solves): no tick is cut by the clock. How many
ticks the load pushes over depends on the machine, so a third run of the same study with
a budget every decision overruns (the schema's 0.1 ms) makes sure the overrun path is
taken: every tick is reported over budget and the outputs are still the quiet run's.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pcpg_planner.core.nlp import ProblemCache
from pcpg_sim.core.loader import load_scenario
from pcpg_sim.core.runner import simulate

pytestmark = [pytest.mark.serial, pytest.mark.slow]

#: (scenario, method, run) of the small study, seed 0: pg collides in oncoming run 3
RUNS = (("oncoming", "pcpg", 0), ("oncoming", "pg", 3), ("intersection", "pcpg", 0),
        ("intersection", "pcpg-nominal", 5))
BUSY = 6
TIMING = ("decision_time_avg_s", "decision_time_max_s")


def _study(budget: float | None = None) -> list[dict[str, object]]:
    out = []
    for name, method, run in RUNS:
        scenario = load_scenario(name)
        assert scenario.planner_config.time_budget == 0.2
        if budget is not None:
            scenario = dataclasses.replace(scenario, planner_config=dataclasses.replace(
                scenario.planner_config, time_budget=budget))
        sample = scenario.sample(np.random.default_rng([0, run]))
        cache = ProblemCache(scenario.planner_config.max_iter)  # built anew by each study
        trace, metrics = simulate(scenario, sample, method, cache,
                                  noise_rng=np.random.default_rng([0, run, 1]))
        ds = [d.diagnostics for d in trace.decisions]
        out.append({
            "trace": (trace.positions.tobytes(), trace.velocities.tobytes(),
                      trace.commands.tobytes()),
            "predictions": [d.prediction.positions.tobytes() + d.corrected.positions.tobytes()
                            for d in trace.decisions],
            "metrics": {k: repr(v) for k, v in dataclasses.asdict(metrics).items()
                        if k not in TIMING},
            "work": [repr((d.iterations, d.local_solves, d.potential, d.converged, d.safe,
                           d.fallback)) for d in ds],  # repr: NaN equals NaN
            "over_budget": sum(d.budget_exceeded for d in ds),
            "ticks": len(ds),
        })
    return out


def _cpu_ticks(pid: int) -> int:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return int(fields[11]) + int(fields[12])  # utime + stime


def test_a_study_beside_six_busy_processes_gives_the_same_outputs():
    quiet = _study()
    busy = [subprocess.Popen([sys.executable, "-c", "while 1: pass"]) for _ in range(BUSY)]
    try:
        end = time.monotonic() + 30.0
        while not all(_cpu_ticks(p.pid) > 0 for p in busy):  # every one is spinning
            assert time.monotonic() < end, "the busy processes did not start"
            time.sleep(0.01)
        loaded = _study()
        assert all(p.poll() is None for p in busy)  # still spinning at the end
    finally:
        for p in busy:
            p.kill()
        for p in busy:
            p.wait(timeout=10)
    overrun = _study(budget=1e-4)  # every decision runs over this budget
    for (name, method, run), q, ld, ov in zip(RUNS, quiet, loaded, overrun, strict=True):
        case = f"{name} {method} run {run}"
        assert ov["over_budget"] == ov["ticks"] == q["ticks"] > 0, case  # all reported
        for other in (ld, ov):
            assert other["trace"] == q["trace"], case
            assert other["predictions"] == q["predictions"], case
            assert other["metrics"] == q["metrics"], case
            # every tick did the quiet run's work: 0 ticks cut by the clock
            cut = sum(a != b for a, b in zip(other["work"], q["work"], strict=True))
            assert cut == 0, case
    print("ticks over the 0.2 s budget, quiet / loaded:",
          sum(r["over_budget"] for r in quiet), "/", sum(r["over_budget"] for r in loaded))
