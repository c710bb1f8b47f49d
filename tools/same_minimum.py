"""Where the kernel and the reference potential solvers end in different minima.

    .venv/bin/python tools/same_minimum.py --agents 50 --model planar --decisions 60 \
        --warmup 5 [--kernel-newton-max-iter 20]

Drives the kernel planner closed-loop through `pcpg bench`'s seeded scenes (the same
ticks as ``pcpg bench``) and, at every timed tick, minimises the planner's very game from
the same warm start with the kernel solver and with the reference solver
(:class:`~pcpg_planner.core.solver.PotentialSolver`, default options). Prints one JSON
document: the games with the same minimum (within 1e-6 relative, ``pcpg bench``'s
``same_minimum``), each differing game's two values and which is lower, and the median
CPU time of either solve. ``--kernel-newton-max-iter`` caps the kernel's Newton solves
at that many iterations before the reference's CasADi problem (as the reference caps its
own above 12 variables; default: the configuration's ``max_iter``, the kernel's rule).
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from pcpg_planner.core.game import Model
from pcpg_planner.core.kernel.predictor import KernelPotentialSolver
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.planner import PCPGPlanner
from pcpg_planner.core.solver import PotentialSolver
from pcpg_sim.bench import RecordingSolver, _advance, bench_config, same_minimum, scene


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--agents", type=int, default=5)
    ap.add_argument("--model", choices=("planar", "path"), default="planar")
    ap.add_argument("--decisions", type=int, default=200)
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--kernel-newton-max-iter", type=int, default=None)
    args = ap.parse_args()
    n, model = args.agents, Model(args.model)
    cfg = bench_config()
    options = SolverOptions(path="kernel")
    cache = ProblemCache(cfg.max_iter, options)
    planner = PCPGPlanner(cfg, model=model, cache=cache, options=options)
    recorder = RecordingSolver(planner.solver)
    planner.solver = recorder
    kernel_cfg = cfg
    if args.kernel_newton_max_iter is not None:
        import dataclasses
        kernel_cfg = dataclasses.replace(cfg, max_iter=args.kernel_newton_max_iter)
    kernel = KernelPotentialSolver(kernel_cfg, cache, options)
    reference = PotentialSolver(cfg, cache)
    rng = np.random.default_rng([args.seed, n, 0 if model is Model.PLANAR else 1])
    done, tick, agents = 0, 20, []
    same, differ, t_k, t_r = 0, [], [], []
    while done < args.warmup + args.decisions:
        if tick >= 20:  # bench's episodes of 20 ticks
            agents, tick = scene(rng, n, model), 0
            planner.reset()
        obs = [a.observation() for a in agents]
        dec = planner.step(tick * cfg.dt, obs[0], obs[1:])
        if done >= args.warmup and not math.isnan(dec.diagnostics.potential):
            game, warm = recorder.last_game, recorder.last_warm_start
            c0 = time.process_time()
            fk = kernel.solve(game, warm).value
            c1 = time.process_time()
            fr = reference.solve(game, warm).value
            c2 = time.process_time()
            t_k.append(c1 - c0)
            t_r.append(c2 - c1)
            if same_minimum(fk, fr):
                same += 1
            else:
                differ.append({"tick": done, "kernel": fk, "reference": fr,
                               "lower": "kernel" if fk < fr else "reference"})
        done += 1
        _advance(agents, dec.command, rng, model, cfg.dt, cfg.accel_max)
        tick += 1
    games = same + len(differ)
    print(json.dumps({
        "agents": n, "model": model.value, "games": games, "same": same,
        "same_minimum_rate": same / games if games else math.nan,
        "kernel_lower": sum(d["lower"] == "kernel" for d in differ),
        "kernel_newton_max_iter": kernel_cfg.max_iter,
        "kernel_cpu_median_ms": 1e3 * float(np.median(t_k)) if t_k else math.nan,
        "reference_cpu_median_ms": 1e3 * float(np.median(t_r)) if t_r else math.nan,
        "differ": differ}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
