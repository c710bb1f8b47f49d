"""Compare the two solver paths on a seeded study: per run, the collision verdict and the
least ego distance of the reference path (NumPy/CasADi) and of the compiled kernel.

    .venv/bin/python tools/compare_paths.py oncoming --runs 100 --seed 0 [--methods pg,pcpg]

Prints one JSON document: per method, the runs that collided on each path, whether the
two sets are equal, and the largest difference of a run's minimum distance. The runs are
exactly those of ``pcpg study SCENARIO --runs N --seed S [--path kernel]``.
"""

from __future__ import annotations

import argparse
import json
import time

from pcpg_sim.core.study import run_study


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario", choices=("oncoming", "intersection"))
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--methods", default="pg,pcpg")
    ap.add_argument("--workers", type=int, default=None)
    args = ap.parse_args()
    methods = [m for m in args.methods.split(",") if m]
    rows, wall = {}, {}
    for path in ("reference", "kernel"):
        t0 = time.perf_counter()
        rows[path] = run_study(args.scenario, runs=args.runs, methods=methods, seed=args.seed,
                               workers=args.workers, progress=False, path=path)
        wall[path] = time.perf_counter() - t0
    out: dict[str, object] = {"scenario": args.scenario, "runs": args.runs,
                              "seed": args.seed, "wall_time_s": wall, "methods": {}}
    for m in methods:
        ref = {r.run: r.metrics for r in rows["reference"] if r.method == m}
        ker = {r.run: r.metrics for r in rows["kernel"] if r.method == m}
        hit_r = sorted(k for k, v in ref.items() if v["collision"])
        hit_k = sorted(k for k, v in ker.items() if v["collision"])
        diffs = {k: abs(ker[k]["min_distance"] - ref[k]["min_distance"]) for k in ref}
        worst = max(diffs, key=lambda k: diffs[k])
        out["methods"][m] = {  # type: ignore[index]
            "collisions_reference": hit_r, "collisions_kernel": hit_k,
            "same_collision_set": hit_r == hit_k,
            "min_distance_max_abs_diff_m": diffs[worst], "worst_run": worst,
            "runs_with_min_distance_diff_over_1e-6_m": sum(d > 1e-6 for d in diffs.values()),
            "decision_time_avg_s": {
                "reference": sum(v["decision_time_avg_s"] for v in ref.values()) / len(ref),
                "kernel": sum(v["decision_time_avg_s"] for v in ker.values()) / len(ker)},
        }
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
