"""Where a kernel-path decision's time goes: the median wall time per decision of the
planner's stages and of the glue around the compiled calls, on the bench's closed-loop
ticks (each function wrapped with a ``time.perf_counter`` timer; the wrappers add
about a microsecond per call).

    .venv/bin/python tools/kernel_glue.py --agents 2,5 [--decisions 200]
    .venv/bin/python tools/kernel_glue.py --micro --agents 2,5,20

``--micro`` times single glue calls on one bench tick per size and model instead (least
CPU time of 15 x 500 calls): ``prediction_of`` against the rollout plus a second
``world_accel`` it replaced, ``ego_arrays``, the dispatch of a compiled call given an
``EgoArrays`` argument, and the whole ``kernel_safe_best_response``.

Indented rows are parts of the row above them (``Game.build``, ``kernel_game``,
``prediction_of`` and ``kernel_prediction`` count both stages' calls; on the kernel path
the slim set-up, core/kernel/glue.py and stage.py, replaces ``kernel_safe_best_response``
with its ``ego_arrays`` and ``prediction_of``, which then run only on a hand-off). A
measurement on a loaded machine: compare rows of one run.
"""

from __future__ import annotations

import argparse
import collections
import functools
import math
import sys
import time
from typing import Any

import numpy as np

from pcpg_planner.core import correction, planner, predictor, safety
from pcpg_planner.core.game import Game, Model
from pcpg_planner.core.kernel import corrector as kernel_corrector
from pcpg_planner.core.kernel import glue, stage, warm_up
from pcpg_planner.core.kernel import predictor as kernel_predictor
from pcpg_planner.core.options import SolverOptions
from pcpg_sim import bench

ROWS = ("step", "predictor.predict", " kernel potential solve", "corrector.correct",
        " corrector._respond", "  kernel_respond (slim set-up)", "   _others (compiled)",
        "   respond (compiled)", "  kernel_safe_best_response", "   ego_arrays",
        " monitor.check", " Game.build (both)", " kernel_game (both)",
        " prediction_of (both)", " kernel_prediction (both)")


def _least_cpu(f: Any) -> float:
    """The least CPU time [us] of one call of ``f`` over 15 rounds of 500 calls."""
    best = math.inf
    for _ in range(15):
        t0 = time.process_time()
        for _ in range(500):
            f()
        best = min(best, (time.process_time() - t0) / 500)
    return 1e6 * best


def micro(sizes: list[int], seed: int) -> None:
    from numba import njit

    from pcpg_planner.core import paths
    from pcpg_planner.core.decision import Prediction, prediction_of

    @njit
    def touch(e: Any) -> float:  # a compiled call given one EgoArrays
        return float(e.dt)

    def two_products(game: Game, ids: tuple[str, ...], actions: dict[str, Any]) -> Any:
        joint = np.concatenate([actions[i] for i in ids])  # prediction_of before 4bd7237
        pos, vel = game.rollout(joint)
        acc = game.world_accel(joint)[0]
        return Prediction(ids=ids, actions={k: v.copy() for k, v in actions.items()},
                          positions=pos[0], velocities=vel[0], accelerations=acc)

    calls: list[tuple[Any, Any]] = []
    respond = kernel_corrector.kernel_safe_best_response

    def keep(*a: Any, **k: Any) -> Any:
        calls.append((a, k))
        return respond(*a, **k)

    paths.safe_response = lambda options, config=None: keep
    print("| N | model | prediction_of us, two products / one | ego_arrays us | dispatch "
          "with EgoArrays us | kernel_safe_best_response us |")
    print("|---|---|---|---|---|---|")
    for n in sizes:
        for model in (Model.PLANAR, Model.PATH):
            calls.clear()
            bench._decisions(n, model, 4, warmup=0, seed=seed, episode_ticks=20,
                             config=bench.bench_config(), keep_games=False,
                             options=SolverOptions(path="kernel"))
            a, k = calls[-1]
            g = k["game_like"]
            m, steps = a[2].shape[0], g.horizon_steps
            args = (g, a[2].reshape(m, steps, 2), np.asarray(a[3]).reshape(m, steps),
                    np.asarray(k["half_lengths"]).reshape(m, steps),
                    np.asarray(k["axes"]).reshape(m, 2), k["safe_distance"], k["substeps"])
            e = kernel_corrector.ego_arrays(*args)
            touch(e)
            ids = tuple(s.id for s in g.agents)
            rng = np.random.default_rng(seed)
            acts = {s.id: rng.uniform(-1.0, 1.0, s.model.dim) for s in g.agents}
            old = _least_cpu(functools.partial(two_products, g, ids, acts))
            new = _least_cpu(functools.partial(prediction_of, g, ids, acts))
            print(f"| {n} | {model.value} | {old:.1f} / {new:.1f} | "
                  f"{_least_cpu(functools.partial(kernel_corrector.ego_arrays, *args)):.1f} | "
                  f"{_least_cpu(functools.partial(touch, e)):.1f} | "
                  f"{_least_cpu(functools.partial(respond, *a, **k)):.1f} |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--agents", default="2,5")
    ap.add_argument("--decisions", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--micro", action="store_true", help="single glue calls, CPU time")
    args = ap.parse_args(argv)
    warm_up()
    if args.micro:
        micro([int(v) for v in args.agents.split(",") if v.strip()], args.seed)
        return 0
    acc: collections.defaultdict[str, float] = collections.defaultdict(float)
    per: collections.defaultdict[str, list[float]] = collections.defaultdict(list)

    def timed(f: Any, label: str) -> Any:
        def w(*a: Any, **k: Any) -> Any:
            t0 = time.perf_counter()
            out = f(*a, **k)
            acc[label] += time.perf_counter() - t0
            return out
        return w

    predictor.Predictor.predict = timed(  # type: ignore[method-assign]
        predictor.Predictor.predict, "predictor.predict")
    kp = kernel_predictor.KernelPotentialSolver
    kp.solve = timed(kp.solve, " kernel potential solve")  # type: ignore[method-assign]
    cc = correction.Corrector
    cc.correct = timed(cc.correct, "corrector.correct")  # type: ignore[method-assign]
    cc._respond = timed(cc._respond, " corrector._respond")  # type: ignore[method-assign]
    kc = kernel_corrector
    kc.kernel_safe_best_response = timed(kc.kernel_safe_best_response,
                                         "  kernel_safe_best_response")
    # (the corrector takes the slim set-up only with the kernel's own response)
    glue.kernel_safe_best_response = kc.kernel_safe_best_response  # type: ignore[attr-defined]
    kc.ego_arrays = timed(kc.ego_arrays, "   ego_arrays")
    kc.respond = timed(kc.respond,  # type: ignore[attr-defined]
                       "   respond (compiled)")
    glue.respond = timed(glue.respond,  # type: ignore[attr-defined]
                         "   respond (compiled)")
    glue._others = timed(glue._others, "   _others (compiled)")
    glue.kernel_respond = timed(glue.kernel_respond, "  kernel_respond (slim set-up)")
    stage.kernel_game = timed(stage.kernel_game, " kernel_game (both)")
    stage.kernel_prediction = timed(stage.kernel_prediction, " kernel_prediction (both)")
    bm = safety.BoundMonitor
    bm.check = timed(bm.check, " monitor.check")  # type: ignore[method-assign]
    build = Game.build.__func__  # type: ignore[attr-defined]
    Game.build = classmethod(timed(build, " Game.build (both)"))  # type: ignore[assignment]
    for mod in (predictor, correction):
        mod.prediction_of = timed(mod.prediction_of,  # type: ignore[attr-defined]
                                  " prediction_of (both)")
    step = planner.PCPGPlanner.step

    def timed_step(self: Any, *a: Any, **k: Any) -> Any:
        acc.clear()
        t0 = time.perf_counter()
        out = step(self, *a, **k)
        acc["step"] = time.perf_counter() - t0
        for key in ROWS:
            per[key].append(acc.get(key, 0.0))
        return out

    planner.PCPGPlanner.step = timed_step  # type: ignore[method-assign]
    sizes = [int(v) for v in args.agents.split(",") if v.strip()]
    models = (Model.PLANAR, Model.PATH)
    cols = [(n, m) for n in sizes for m in models]
    table: dict[tuple[int, Model], list[float]] = {}
    for n, model in cols:
        per.clear()
        bench._decisions(n, model, args.decisions, warmup=20, seed=args.seed,
                         episode_ticks=20, config=bench.bench_config(), keep_games=False,
                         options=SolverOptions(path="kernel"))
        table[(n, model)] = [1e6 * float(np.median(per[key])) for key in ROWS]
    print("| us per decision (median) | " + " | ".join(f"N = {n} {m.value}" for n, m in cols)
          + " |")
    print("|---" * (len(cols) + 1) + "|")
    for r, key in enumerate(ROWS):
        name = key.strip()
        indent = "&nbsp;&nbsp;" * (len(key) - len(name))
        print(f"| {indent}{name} | " + " | ".join(f"{table[c][r]:.0f}" for c in cols) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
