"""How the merge study's three observations move with one parameter at a time.

Runs ``pcpg study merge`` (the same code: ``pcpg_sim.commands.merge.run_study``) on all
committed episodes for each variant below, the committed ``config/merge.yaml`` first, and
prints one Markdown row per variant: observation 1 (merged without collision), 2 (more
room than the human in the safety-critical episodes, and which are not) and 3 (average
speed within 10% of the human's). Every variant is also one command:
``pcpg study merge --set KEY=VALUE``. Variants run in parallel worker processes.

    .venv/bin/python tools/merge_sensitivity.py --workers 2 > out/merge_sensitivity.md

The variants are the physically motivated alternatives to the committed values (their
reasons are in ``config/merge.yaml``); the committed values were chosen before these runs
and are not changed by them.
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

#: (label, overrides): one idea each, with why it could keep more room.
VARIANTS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("committed config/merge.yaml", {}),
    ("along-lane spacing 9 m (kappa 3)", {"scenario.longitudinal_scale": 3.0}),
    ("along-lane spacing 10.5 m (kappa 3.5)", {"scenario.longitudinal_scale": 3.5}),
    ("comfort distance 10 (25 m along)", {"planner.comfort_distance": 10.0}),
    ("comfort distance 12 (30 m along)", {"planner.comfort_distance": 12.0}),
    ("theta_ego 0.5 (own cost half)", {"planner.theta_ego": 0.5}),
    ("horizon 2 s", {"planner.horizon_steps": 4}),
    ("accept 0.5 s gaps", {"scenario.accept_lead_headway": 0.5,
                           "scenario.accept_lag_headway": 0.5}),
    ("merge at once (merge_policy immediate)", {"scenario.merge_policy": "immediate"}),
    ("desired speed: own initial", {"scenario.desired_speed_mode": "initial"}),
    ("desired speed: traffic ahead", {"scenario.desired_speed_mode": "traffic"}),
)


def run_variant(overrides: dict[str, Any], bags: str) -> dict[str, Any]:
    from pcpg_sim.commands.merge import load_merge_config, observations, run_study

    t0 = time.perf_counter()
    runs = run_study(Path(bags), None, overrides=overrides)
    _, merge_cfg = load_merge_config(None, overrides)
    obs = observations(runs, merge_cfg)
    obs["wall_s"] = time.perf_counter() - t0
    return obs


def row(label: str, overrides: dict[str, Any], obs: dict[str, Any]) -> str:
    sets = " ".join(f"`{k}={v}`" for k, v in overrides.items()) or "-"
    lo, hi = obs["speed_diff_pct"]
    short = ", ".join(e.removeprefix("US101-") for e in obs["critical_worse"])
    return (f"| {label} | {sets} | {obs['merged_safe']}/{obs['episodes']} | "
            f"{obs['critical_not_worse']}/{obs['critical']} "
            f"({obs['critical_window_not_worse']}/{obs['critical_window']} with a window; "
            f"worse: {short or 'none'}) | "
            f"{obs['speed_within_10pct']}/{obs['episodes']} ({lo:+.1f}% to {hi:+.1f}%) |")


def main() -> None:
    from pcpg_sim.commands.merge import default_bags_dir

    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--bags", default=str(default_bags_dir()),
                    help="episode folder (default bags/ngsim)")
    args = ap.parse_args()
    results: dict[int, dict[str, Any]] = {}
    with ProcessPoolExecutor(max_workers=max(1, args.workers)) as pool:
        futures = {pool.submit(run_variant, ov, args.bags): i
                   for i, (_, ov) in enumerate(VARIANTS)}
        for n, fut in enumerate(as_completed(futures), 1):
            i = futures[fut]
            results[i] = fut.result()
            print(f"[{n}/{len(VARIANTS)}] {VARIANTS[i][0]}: "
                  f"{results[i]['wall_s']:.0f} s", file=sys.stderr, flush=True)
    print("| variant | overrides (`pcpg study merge --set`) | obs. 1 merged, no collision "
          "| obs. 2 more room than the human (not: ...) | obs. 3 speed within 10% |")
    print("|---|---|---|---|---|")
    for i, (label, ov) in enumerate(VARIANTS):
        print(row(label, ov, results[i]))


if __name__ == "__main__":
    main()
