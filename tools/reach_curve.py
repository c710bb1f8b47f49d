"""The safety / human-likeness trade-off of the corrector's reachable sets against the
bound they rest on (docs/results.md, "The C trade-off, measured"; issue 17).

For each set shape (``planner.reach_set``: the paper's C ball, the eq. 19 'jerk' sets) and
each factor on its bound (``planner.reach_scale``: C = K1 + K2 for the ball, K1 for the
jerk sets; 1 is the stated premise, below 1 the ego assumes less of the other driver than
it can do) one ``pcpg study`` of one method, and one markdown row: collisions with the
95% Wilson interval, the least distance, average and largest speed and heading deviation,
ticks with no safe strategy and the monitor's broken ticks (the unscaled premise).

    .venv/bin/python tools/reach_curve.py oncoming --runs 100 --seed 0 --workers 2 \
        --shapes ball,jerk --scales 0.5,0.75,1,1.25
"""

from __future__ import annotations

import argparse
import json
import time

from pcpg_sim.core.study import run_study, summarize


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario", nargs="?", default="oncoming")
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--method", default="pcpg")
    ap.add_argument("--shapes", default="ball,jerk")
    ap.add_argument("--scales", default="0.5,0.75,1,1.25")
    ap.add_argument("--json", action="store_true", help="one JSON line per point as well")
    args = ap.parse_args()
    print("| set | scale | bound (m/s^3) | collisions [95% Wilson] | min distance (m) | "
          "ave/max speed dev (m/s) | ave/max heading dev (deg) | no safe strategy "
          "(ticks) | bound broken (ticks) | wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for shape in args.shapes.split(","):
        for scale in (float(x) for x in args.scales.split(",")):
            over = {"planner.reach_set": shape, "planner.reach_scale": scale}
            t0 = time.monotonic()
            rows = run_study(args.scenario, runs=args.runs, methods=[args.method],
                             seed=args.seed, workers=args.workers, progress=False,
                             overrides=over)
            s = summarize(rows, [args.method])[args.method]
            wall = time.monotonic() - t0
            bound = scale * (2.94 if shape == "jerk" else 5.88)
            lo, hi = s["collision_rate_ci95"]
            print(f"| {shape} | {scale:g} | {bound:.2f} | {s['collisions']}/{s['runs']} "
                  f"[{100 * lo:.1f}%, {100 * hi:.1f}%] | {s['min_distance_min']:.2f} | "
                  f"{s['speed_dev_avg']:.3f}/{s['speed_dev_max']:.2f} | "
                  f"{s['heading_dev_avg_deg']:.2f}/{s['heading_dev_max_deg']:.2f} | "
                  f"{s['unsafe_ticks']} | {s['bound_violations']}/{s['bound_ticks']} | "
                  f"{wall:.0f} |", flush=True)
            if args.json:
                print(json.dumps({"shape": shape, "scale": scale, **{
                    k: s[k] for k in ("collisions", "runs", "collision_rate_ci95",
                                      "min_distance_min", "speed_dev_avg",
                                      "heading_dev_avg_deg", "unsafe_ticks",
                                      "bound_violations", "bound_ticks")}}), flush=True)


if __name__ == "__main__":
    main()
