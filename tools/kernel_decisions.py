"""The kernel planner's decisions on the bench's closed-loop ticks: record them, compare two
records bit for bit, and count the kernel's hand-offs to the reference problems.

    .venv/bin/python tools/kernel_decisions.py record out/a.npz --agents 2,5,20
    .venv/bin/python tools/kernel_decisions.py compare out/a.npz out/b.npz
    .venv/bin/python tools/kernel_decisions.py handoffs --agents 2,5,20 [--no-reference-polish]
    .venv/bin/python tools/kernel_decisions.py timing --agents 2,5,20

``record`` drives a kernel-path ``PCPGPlanner`` through ``--decisions`` ticks per size and
model (the bench's scenes, episodes of 20 ticks, seed ``--seed``) and stores per tick the
command, the ego action, the potential, the margin, the iteration and local-solve counts,
the verdicts, the Theorem 2 monitor's figures (the tick's verdict, the broken and
monitored ticks so far, the empirical C) and both predicted position sets. ``compare`` says, per size and model,
whether two records are identical bit for bit (a change meant to speed the kernel up
without changing its answers records before and after, ``git stash`` between). A record
is deterministic: the same code gives the same file on any load.

``handoffs`` counts, per size and model, the ticks whose corrector polish or predictor
Newton solve the kernel handed to the reference's CasADi problem (``kernel/corrector.py``
``_reference_polish``; the predictor's fused call returning status 1), how many of those
the reference solved, and the CPU time they took; for the predictor's, how often the
reference's answer ended lower or higher than the unconverged Newton point: the kernel's
tail (docs/performance.md).

``timing`` records the kernel's own calls of those ticks (the predictor's potential
solve, the corrector's safe response) and times each, in the same run, fused (one compiled
call per stage, the default) and step by step (the Python flow between compiled calls,
``fused`` off: the flow before the fused calls): each call's least CPU time over the
repeats, the median over the calls (a call handed to CasADi costs the same both ways).
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
from typing import Any

import numpy as np

from pcpg_planner.core.game import Model
from pcpg_planner.core.kernel import corrector as kernel_corrector
from pcpg_planner.core.kernel import predictor as kernel_predictor
from pcpg_planner.core.kernel import warm_up
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.planner import PCPGPlanner
from pcpg_sim import bench

MODELS = (Model.PLANAR, Model.PATH)


def _sizes(text: str) -> list[int]:
    return [int(v) for v in text.split(",") if v.strip()]


def record(out: str, sizes: list[int], decisions: int, seed: int) -> None:
    cfg = bench.bench_config()
    rows_of: dict[str, Any] = {}
    for n in sizes:
        for model in MODELS:
            opts = SolverOptions(path="kernel")
            planner = PCPGPlanner(cfg, method="pcpg", model=model, options=opts,
                                  cache=ProblemCache(cfg.max_iter, opts))
            rng = np.random.default_rng([seed, n, 0 if model is Model.PLANAR else 1])
            rows, tick, agents = [], 20, []
            for _ in range(decisions):
                if tick >= 20:
                    agents, tick = bench.scene(rng, n, model), 0
                    planner.reset()
                obs = [a.observation() for a in agents]
                dec = planner.step(tick * cfg.dt, obs[0], obs[1:])
                d = dec.diagnostics
                rows.append(np.concatenate([
                    dec.command, dec.ego_action,
                    [d.potential, d.margin, d.iterations, d.local_solves, float(d.safe),
                     float(d.converged), float(d.bound_held), d.bound_violations,
                     d.bound_ticks, d.empirical_c],
                    dec.prediction.positions.ravel(), dec.corrected.positions.ravel()]))
                bench.advance(agents, dec.command, rng, model, cfg.dt, cfg.accel_max)
                tick += 1
            rows_of[f"{n}_{model.value}"] = np.array(rows)
    np.savez(out, **rows_of)
    print(f"recorded {out}: " + ", ".join(f"{k} {v.shape[0]} ticks"
                                          for k, v in rows_of.items()))


def compare(a_path: str, b_path: str) -> int:
    a, b = np.load(a_path), np.load(b_path)
    same_all = set(a.files) == set(b.files)
    for key in a.files:
        if key not in b.files:
            print(f"{key}: only in {a_path}")
            continue
        x, y = a[key], b[key]
        if x.shape != y.shape:
            print(f"{key}: shapes differ {x.shape} / {y.shape}")
            same_all = False
            continue
        bad = np.flatnonzero(np.any(x.view(np.uint64) != y.view(np.uint64), axis=1))
        same_all = same_all and bad.size == 0
        print(f"{key}: " + ("bit-identical" if bad.size == 0 else
                            f"{bad.size} ticks differ (first {bad[:10].tolist()})")
              + f", {x.shape[0]} ticks")
    print("ALL BIT-IDENTICAL" if same_all else "DIFFERENT")
    return 0 if same_all else 1


def handoffs(sizes: list[int], decisions: int, seed: int, reference_polish: bool = True
             ) -> None:
    warm_up()
    ev: collections.Counter[str] = collections.Counter()
    polish, fused = kernel_corrector._reference_polish, kernel_predictor._solve_fused

    def counted_polish(*args: Any) -> Any:
        t0 = time.process_time()
        out = polish(*args)
        ev["polish"] += 1
        ev["polish_ok"] += bool(out[1])
        ev["polish_cpu"] += time.process_time() - t0
        return out

    def counted_fused(*args: Any) -> Any:
        out = fused(*args)
        ev["newton"] += out[0] == 1
        return out

    newton, value = kernel_predictor.box_newton, kernel_predictor.potential_one
    last: dict[str, Any] = {}

    def kept_newton(*args: Any) -> Any:  # the step-by-step loop's Newton solves
        last["newton"] = out = newton(*args)
        return out

    def compared_value(x: Any, g: Any) -> float:  # F of the reference's answer
        f = float(value(x, g))
        _, f_newton, ok, _ = last["newton"]
        if not ok:
            tol = 1e-9 * max(1.0, abs(f_newton))
            ev["newton_lower"] += f < f_newton - tol
            ev["newton_higher"] += f > f_newton + tol
        return f

    kernel_corrector._reference_polish = counted_polish  # type: ignore[assignment]
    kernel_predictor._solve_fused = counted_fused
    kernel_predictor.box_newton = kept_newton
    kernel_predictor.potential_one = compared_value
    print("| N | model | ticks | corrector polishes handed over (reference solved) | their "
          "CPU ms (mean) | predictor ticks with a Newton hand-off (reference lower / "
          "higher than the Newton point) | step CPU p99 / max ms |")
    print("|---|---|---|---|---|---|---|")
    for n in sizes:
        for model in MODELS:
            ev.clear()
            s = bench._decisions(n, model, decisions, warmup=20, seed=seed,
                                 episode_ticks=20, config=bench.bench_config(),
                                 keep_games=False, options=SolverOptions(
                                     path="kernel",
                                     kernel_reference_polish=reference_polish))
            cpu = np.array([x.cpu for x in s])
            mean = 1e3 * ev["polish_cpu"] / max(ev["polish"], 1)
            print(f"| {n} | {model.value} | {len(s)} | {ev['polish']} ({ev['polish_ok']}) | "
                  f"{mean:.1f} | {ev['newton']} ({ev['newton_lower']} / "
                  f"{ev['newton_higher']}) | {1e3 * np.percentile(cpu, 99):.2f} / "
                  f"{1e3 * cpu.max():.2f} |")


def timing(sizes: list[int], decisions: int, seed: int, repeats: int) -> None:
    warm_up()
    from pcpg_planner.core import paths

    solves: list[tuple[Any, Any, Any]] = []
    responses: list[tuple[Any, Any]] = []
    solve = kernel_predictor.KernelPotentialSolver.solve
    respond = kernel_corrector.kernel_safe_best_response

    def rec_solve(self: Any, game: Any, warm: Any = None, deadline: Any = None) -> Any:
        solves.append((self, game, warm))
        return solve(self, game, warm, deadline)

    def rec_respond(*args: Any, **kwargs: Any) -> Any:
        responses.append((args, kwargs))
        return respond(*args, **kwargs)

    kernel_predictor.KernelPotentialSolver.solve = rec_solve  # type: ignore[method-assign]
    paths.safe_response = lambda options, config=None: rec_respond  # type: ignore[assignment]
    print("| N | model | calls | predictor solve us (median), step by step / fused (ratio) | "
          "corrector response us (median), step by step / fused (ratio) |")
    print("|---|---|---|---|---|")
    for n in sizes:
        for model in MODELS:
            solves.clear()
            responses.clear()
            bench._decisions(n, model, decisions, warmup=0, seed=seed, episode_ticks=20,
                             config=bench.bench_config(), keep_games=False,
                             options=SolverOptions(path="kernel"))
            out = []
            for fused in (False, True):
                pred = np.full(len(solves), np.inf)
                corr = np.full(len(responses), np.inf)
                for _ in range(repeats):  # each call's least CPU time over the repeats
                    for k, (solver, game, warm) in enumerate(solves):
                        solver.fused = fused
                        t0 = time.process_time()
                        solve(solver, game, warm)
                        pred[k] = min(pred[k], time.process_time() - t0)
                    for k, (args, kwargs) in enumerate(responses):
                        t0 = time.process_time()
                        respond(*args, **kwargs, fused=fused)
                        corr[k] = min(corr[k], time.process_time() - t0)
                out.append((1e6 * float(np.median(pred)), 1e6 * float(np.median(corr))))
            (p0, c0), (p1, c1) = out
            print(f"| {n} | {model.value} | {len(solves)} | {p0:.0f} / {p1:.0f} "
                  f"({p0 / p1:.1f}x) | {c0:.0f} / {c1:.0f} ({c0 / c1:.1f}x) |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    rec = sub.add_parser("record")
    rec.add_argument("out")
    cmp_ = sub.add_parser("compare")
    cmp_.add_argument("a")
    cmp_.add_argument("b")
    hand = sub.add_parser("handoffs")
    hand.add_argument("--no-reference-polish", dest="reference_polish",
                      action="store_false",
                      help="SolverOptions.kernel_reference_polish off")
    tim = sub.add_parser("timing")
    tim.add_argument("--agents", type=_sizes, default=[2, 5, 20])
    tim.add_argument("--decisions", type=int, default=60)
    tim.add_argument("--seed", type=int, default=0)
    tim.add_argument("--repeats", type=int, default=5)
    for p, count in ((rec, 120), (hand, 200)):
        p.add_argument("--agents", type=_sizes, default=[2, 5, 20])
        p.add_argument("--decisions", type=int, default=count)
        p.add_argument("--seed", type=int, default=7 if p is rec else 0)
    args = ap.parse_args(argv)
    if args.cmd == "record":
        record(args.out, args.agents, args.decisions, args.seed)
        return 0
    if args.cmd == "compare":
        return compare(args.a, args.b)
    if args.cmd == "timing":
        timing(args.agents, args.decisions, args.seed, args.repeats)
        return 0
    handoffs(args.agents, args.decisions, args.seed, args.reference_polish)
    return 0


if __name__ == "__main__":
    sys.exit(main())
