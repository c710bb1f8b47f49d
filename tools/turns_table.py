"""The intersection_turns study's table for docs/results.md, from its ``runs.csv``: the
collisions with their 95% Wilson intervals, the rectangles' least gap, time off the road,
speed and heading deviations against the lane tangent, how many runs got through the
turn, and the ticks with no safe strategy (the off-road, progress and turn figures are
the scenario's own columns, which ``summary.json`` does not carry).

    .venv/bin/python tools/turns_table.py OUT   # OUT: a pcpg study --out folder
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from pcpg_sim.core.loader import load_scenario
from pcpg_sim.core.stats import wilson_interval


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="the study's --out folder")
    args = ap.parse_args()
    with (args.out / "runs.csv").open() as f:
        rows = list(csv.DictReader(f))
    methods = list(dict.fromkeys(r["method"] for r in rows))

    def col(m: str, k: str) -> np.ndarray:
        flags = {"True": 1.0, "False": 0.0}
        return np.array([flags[r[k]] if r[k] in flags else float(r[k])
                         for r in rows if r["method"] == m])

    def coll(m: str) -> str:
        c = col(m, "collision")
        lo, hi = wilson_interval(int(c.sum()), c.size)
        return f"{int(c.sum())}/{c.size} [{100 * lo:.1f}%, {100 * hi:.1f}%]"

    def off(m: str) -> str:
        t = col(m, "off_road_s")
        return f"{int((t > 0).sum())}/{t.size}; {t.mean():.2f}/{t.max():.2f}"

    def pair(m: str, avg: str, top: str) -> str:
        return f"{col(m, avg).mean():.2f}/{col(m, top).max():.2f}"

    runs = {m: sum(1 for r in rows if r["method"] == m) for m in methods}
    steps = load_scenario("intersection_turns").steps  # ticks per run
    table = {
        "Collisions (rectangles overlap) [95% Wilson interval]": coll,
        "Min gap between the rectangles (m)": lambda m: f"{col(m, 'min_gap').min():.2f}",
        "Min centre distance (m)": lambda m: f"{col(m, 'min_distance').min():.2f}",
        "Runs off the road (a corner off the surface); mean/max time off (s)": off,
        "Largest excess of a corner off the surface (m)":
            lambda m: f"{col(m, 'edge_excess_m').max():.2f}",
        "Ave/Max speed deviation along the lane tangent (m/s)":
            lambda m: pair(m, "speed_dev_avg", "speed_dev_max"),
        "Ave/Max heading deviation from the lane tangent (deg)":
            lambda m: pair(m, "heading_dev_avg_deg", "heading_dev_max_deg"),
        "Runs through the turn (centre past the arc's end) by the run's end":
            lambda m: f"{int(col(m, 'turned').sum())}/{runs[m]}",
        "Mean/min progress along the ego's lane (m)":
            lambda m: f"{col(m, 'progress_m').mean():.1f}/{col(m, 'progress_m').min():.1f}",
        "Ticks with no safe strategy":
            lambda m: f"{int(col(m, 'unsafe_ticks').sum())}/{runs[m] * steps}",
    }
    print("| | " + " | ".join(methods) + " |")
    print("|---|" + "---|" * len(methods))
    for name, f in table.items():
        print(f"| {name} | " + " | ".join(f(m) for m in methods) + " |")


if __name__ == "__main__":
    main()
