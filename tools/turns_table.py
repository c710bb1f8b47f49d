"""The intersection_turns study's table for docs/results.md, from its ``runs.csv``: the
collisions with their 95% Wilson intervals, the rectangles' least gap, time off the road,
speed and heading deviations against the lane tangent, how many runs got through the
turn, and the ticks with no safe strategy (the off-road, progress and turn figures are
the scenario's own columns, which ``summary.json`` does not carry).

    .venv/bin/python tools/turns_table.py OUT   # OUT: a pcpg study --out folder
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pcpg_sim.core.loader import load_scenario
from pcpg_sim.core.stats import RunsTable


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="the study's --out folder")
    args = ap.parse_args()
    t = RunsTable.read(args.out)
    col, coll, off, pair = t.col, t.collisions, t.off_road, t.avg_max

    runs = {m: t.runs(m) for m in t.methods}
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
    print(t.markdown(table))


if __name__ == "__main__":
    main()
