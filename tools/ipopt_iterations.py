"""How many iterations IPOPT takes in the planner's local solves (the figures behind
``SolverOptions.ipopt_max_iter``): every IPOPT call of a run of the soak's 10 Hz traffic
(50 agents, the game capped at 4 and at 12 others) and of a few study runs, per problem
size: calls, the largest iteration count, the longest solve.

    .venv/bin/python tools/ipopt_iterations.py [--ticks 600] [--runs 5]
"""

from __future__ import annotations

import argparse
import collections
import time
from typing import Any

from pcpg_planner.core import nlp
from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.planner import PCPGPlanner, nearest_players
from pcpg_sim.core.study import run_one
from pcpg_sim.soak import Traffic


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ticks", type=int, default=600, help="soak ticks per player cap")
    ap.add_argument("--runs", type=int, default=5, help="study runs per scenario and method")
    args = ap.parse_args(argv)
    calls: dict[tuple[str, int], list[tuple[int, float]]] = collections.defaultdict(list)
    source = ["soak"]
    original = nlp.LocalProblem._ipopt

    def counted(prob: nlp.LocalProblem, *a: Any, **k: Any) -> Any:
        t0 = time.perf_counter()
        out = original(prob, *a, **k)
        calls[(source[0], prob.n_x)].append((int(prob.ipopt.stats().get("iter_count", 0)),
                                             time.perf_counter() - t0))
        return out

    nlp.LocalProblem._ipopt = counted  # type: ignore[method-assign]
    for cap in (4, 12):
        planner = PCPGPlanner(PlannerConfig())
        traffic = Traffic(50)
        for k in range(1, args.ticks + 1):
            ego, others = traffic.observations(k / 10)
            planner.step(1e6 + k / 10, ego, nearest_players(ego, others, cap))
    source[0] = "studies"
    for scenario in ("oncoming", "intersection"):
        for method in ("pg", "pcpg", "pcpg-nominal"):
            for run in range(args.runs):
                run_one(scenario, None, method, 0, run)
    for (where, n_x), v in sorted(calls.items()):
        print(f"{where:8s} {n_x:3d} variables: {len(v):4d} calls, at most "
              f"{max(i for i, _ in v)} iterations, longest {max(t for _, t in v):.3f} s")


if __name__ == "__main__":
    main()
