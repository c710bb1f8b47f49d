"""The measurements behind the kernel's technology (docs/performance.md, issue 14):
CasADi-generated C of the predictor's local SQP against the interpreted CasADi solver and
the numba kernel's Newton solve, on the same recorded 2-agent bench games.

    .venv/bin/python tools/kernel_choice.py [--games 100]

Prints one JSON document: the C generation and gcc compile time, the per-call median of
each (over the recorded games' best screened starts), and how often each reaches the
interpreted solver's minimum within 1e-6 relative. Needs gcc on PATH.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from pcpg_planner.core.game import Model
from pcpg_planner.core.kernel.potential import arrays_of, box_newton, potential_one
from pcpg_planner.core.kernel.predictor import KernelPotentialSolver
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.solver import _glob
from pcpg_sim import bench


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--games", type=int, default=100)
    args = ap.parse_args()
    if shutil.which("gcc") is None:
        raise SystemExit("error: gcc is not on PATH")
    cfg = bench.bench_config()
    samples = bench._decisions(2, Model.PLANAR, args.games, warmup=0, seed=0,
                               episode_ticks=20, config=cfg, keep_games=True)
    games = [s.game for s in samples if s.game is not None]
    cache = ProblemCache(cfg.max_iter)
    prob = cache.get(("potential", games[0].models, games[0].horizon_steps))
    kernel = KernelPotentialSolver(cfg, cache, SolverOptions(path="kernel"))
    out: dict[str, object] = {"games": len(games)}
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        cg = ca.CodeGenerator("pcpg_sqp.c", {"with_header": False})
        cg.add(prob.sqp)
        cg.generate(tmp + "/")
        t1 = time.perf_counter()
        lib = Path(tmp) / "pcpg_sqp.so"
        subprocess.run(["gcc", "-O2", "-fPIC", "-shared", str(Path(tmp) / "pcpg_sqp.c"),
                        "-o", str(lib), "-lm"], check=True)
        t2 = time.perf_counter()
        compiled = ca.external(prob.sqp.name(), str(lib))
        out["c_generate_s"], out["c_gcc_s"] = t1 - t0, t2 - t1
        times: dict[str, list[float]] = {"casadi": [], "casadi_c": [], "kernel_newton": []}
        same = {"casadi_c": 0, "kernel_newton": 0}
        for game in games:
            g = arrays_of(game)
            cand = kernel.candidates(game, None, g)
            x0 = cand[int(np.argmin([potential_one(c, g) for c in cand]))]
            p = np.concatenate([game.params.reshape(-1), _glob(game)])
            args_ = {"x0": x0, "p": p, "lbx": game.lower, "ubx": game.upper}
            t = time.perf_counter()
            ref = prob.sqp(**args_)
            times["casadi"].append(time.perf_counter() - t)
            t = time.perf_counter()
            cres = compiled(x0, p, game.lower, game.upper, [], [], [], [])
            times["casadi_c"].append(time.perf_counter() - t)
            t = time.perf_counter()
            _, fk, _, _ = box_newton(x0, game.lower, game.upper, g, cfg.max_iter, 1e-9)
            times["kernel_newton"].append(time.perf_counter() - t)
            f_ref = float(ref["f"])
            same["casadi_c"] += abs(float(cres[1]) - f_ref) <= 1e-6 * abs(f_ref)
            same["kernel_newton"] += abs(fk - f_ref) <= 1e-6 * abs(f_ref)
    out["median_us"] = {k: 1e6 * float(np.median(v)) for k, v in times.items()}
    out["same_minimum_as_casadi"] = {k: v / len(games) for k, v in same.items()}
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
