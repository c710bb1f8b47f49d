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
``--reference-solver-path sqp`` runs the reference's local solves of up to 12 variables
by CasADi's SQP (``newton_min_vars`` = 12, the default before it became 0); ``newton``
every one by its projected Newton method (IPOPT when it fails), as the kernel does and
as the default does now. ``--dump FILE`` pickles the timed ticks' games, ``--load FILE``
re-runs both solvers on them. ``--trace
TICK,...`` adds, for those ticks, every local solve of either solver: the potential at its
start and at its end, whether it converged, and its iterations.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import pickle
import time
from collections.abc import Iterator

import numpy as np

from pcpg_planner.core.game import FloatArray, Game, Model
from pcpg_planner.core.kernel.predictor import KernelPotentialSolver
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.planner import PCPGPlanner
from pcpg_planner.core.solver import PotentialSolver
from pcpg_sim.bench import RecordingSolver, advance, bench_config, same_minimum, scene


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--agents", type=int, default=5)
    ap.add_argument("--model", choices=("planar", "path"), default="planar")
    ap.add_argument("--decisions", type=int, default=200)
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--kernel-newton-max-iter", type=int, default=None)
    ap.add_argument("--trace", default="", help="ticks whose local solves are listed")
    ap.add_argument("--load", default=None, metavar="FILE",
                    help="the games of a --dump FILE instead of driving the planner")
    ap.add_argument("--dump", default=None, metavar="FILE",
                    help="pickle every timed tick's (tick, game, warm start) to FILE, for "
                    "re-running the two solvers on the same games without the planner")
    ap.add_argument("--reference-solver-path", choices=("default", "sqp", "newton", "ipopt"),
                    default="default", help="the reference's local solves "
                    "(SolverOptions.for_solver_path; default: as in operation; sqp: SQP "
                    "first up to 12 variables, the default before newton_min_vars = 0)")
    args = ap.parse_args()
    trace_ticks = {int(v) for v in args.trace.split(",") if v.strip()}
    log: list[dict[str, object]] = []
    if trace_ticks:
        _trace_local_solves(log)
    n, model = args.agents, Model(args.model)
    cfg = bench_config()
    options = SolverOptions(path="kernel")
    cache = ProblemCache(cfg.max_iter, options)
    planner = PCPGPlanner(cfg, model=model, cache=cache, options=options)
    recorder = RecordingSolver(planner.solver)
    planner.solver = recorder
    kernel_cfg = cfg
    if args.kernel_newton_max_iter is not None:
        kernel_cfg = dataclasses.replace(cfg, max_iter=args.kernel_newton_max_iter)
    kernel = KernelPotentialSolver(kernel_cfg, cache, options)
    # a traced run takes the kernel's step-by-step flow (the same answers bit for bit,
    # tests/core/test_kernel_response.py), whose Newton calls the trace can wrap
    kernel.fused = not trace_ticks
    reference_options = SolverOptions()
    if args.reference_solver_path != "default":
        reference_options = reference_options.for_solver_path(args.reference_solver_path)
    reference = PotentialSolver(cfg, cache, reference_options)
    same, differ, t_k, t_r = 0, [], [], []
    traced: list[dict[str, object]] = []
    dumped: list[tuple[int, object, object]] = []
    if args.load:
        with open(args.load, "rb") as fh:
            ticks = pickle.load(fh)  # a file this tool wrote
    else:
        ticks = _planner_ticks(planner, recorder, args, n, model)
    for done, game, warm in ticks:
        if args.dump:
            dumped.append((done, dataclasses.replace(game, constants=None), warm))
        log.clear()
        c0 = time.process_time()
        fk = kernel.solve(game, warm).value
        c1 = time.process_time()
        fr = reference.solve(game, warm).value
        c2 = time.process_time()
        if done in trace_ticks:
            traced.append({"tick": done, "kernel": fk, "reference": fr,
                           "local_solves": list(log)})
        t_k.append(c1 - c0)
        t_r.append(c2 - c1)
        if same_minimum(fk, fr):
            same += 1
        else:
            differ.append({"tick": done, "kernel": fk, "reference": fr,
                           "lower": "kernel" if fk < fr else "reference"})
    if args.dump:
        with open(args.dump, "wb") as fh:
            pickle.dump(dumped, fh)
    games = same + len(differ)
    print(json.dumps({
        "agents": n, "model": model.value, "games": games, "same": same,
        "same_minimum_rate": same / games if games else math.nan,
        "kernel_lower": sum(d["lower"] == "kernel" for d in differ),
        "kernel_newton_max_iter": min(kernel_cfg.max_iter,
                                      reference_options.newton_max_iter),
        "reference_solver_path": args.reference_solver_path,
        "kernel_cpu_median_ms": 1e3 * float(np.median(t_k)) if t_k else math.nan,
        "reference_cpu_median_ms": 1e3 * float(np.median(t_r)) if t_r else math.nan,
        "differ": differ, **({"trace": traced} if trace_ticks else {})}, indent=1))
    return 0


def _planner_ticks(planner: PCPGPlanner, recorder: RecordingSolver, args: argparse.Namespace,
                   n: int, model: Model) -> Iterator[tuple[int, Game, FloatArray | None]]:
    """``(tick, game, warm start)`` of every timed tick of the kernel planner driven
    through the bench's seeded scenes (episodes of 20 ticks)."""
    cfg = planner.config
    rng = np.random.default_rng([args.seed, n, 0 if model is Model.PLANAR else 1])
    done, tick, agents = 0, 20, []
    while done < args.warmup + args.decisions:
        if tick >= 20:  # bench's episodes of 20 ticks
            agents, tick = scene(rng, n, model), 0
            planner.reset()
        obs = [a.observation() for a in agents]
        dec = planner.step(tick * cfg.dt, obs[0], obs[1:])
        if done >= args.warmup and not math.isnan(dec.diagnostics.potential):
            assert recorder.last_game is not None
            yield done, recorder.last_game, recorder.last_warm_start
        done += 1
        advance(agents, dec.command, rng, model, cfg.dt, cfg.accel_max)
        tick += 1


def _trace_local_solves(log: list[dict[str, object]]) -> None:
    """Record every local solve of both solvers in ``log`` (wrapping, in this process,
    the reference's ``PotentialSolver._local`` and the kernel's Newton entry point)."""
    from pcpg_planner.core import solver as reference_module
    from pcpg_planner.core.kernel import predictor as kernel_module
    from pcpg_planner.core.kernel.potential import potential_one

    local = reference_module.PotentialSolver._local

    def traced_local(self, prob, game, x0, p):  # type: ignore[no-untyped-def]
        x, f, ok, it, fb = local(self, prob, game, x0, p)
        log.append({"solver": "reference", "start": float(game.potential(x0)[0]),
                    "end": float(f), "converged": bool(ok), "iterations": int(it),
                    "ipopt": bool(fb)})
        return x, f, ok, it, fb

    newton = kernel_module.box_newton

    def traced_newton(x0, lo, hi, g, cap, tol):  # type: ignore[no-untyped-def]
        x, f, ok, it = newton(x0, lo, hi, g, cap, tol)
        log.append({"solver": "kernel", "start": float(potential_one(np.clip(x0, lo, hi), g)),
                    "end": float(f), "converged": bool(ok), "iterations": int(it)})
        return x, f, ok, it

    reference_module.PotentialSolver._local = traced_local  # type: ignore[method-assign]
    kernel_module.box_newton = traced_newton


if __name__ == "__main__":
    raise SystemExit(main())
