"""The highway4 study's table for docs/results.md, from its ``runs.csv``: the collisions
with their 95% Wilson intervals, the rectangles' least gap, time off the road, the front
gaps (the issue compares the 10th percentile with IDM's 26.6 m), speed and heading
deviations, lane changes and the offset from the lane centre, and the ticks with no safe
strategy (the scenario's own columns, which ``summary.json`` does not carry).

    .venv/bin/python tools/highway4_table.py OUT   # OUT: a pcpg study --out folder

The front gap is sampled once per tick (the bumper gap to the nearest car ahead sharing
lateral space with the ego; ticks with nobody ahead left out). "Per run" figures are a
run's own 10th percentile (``front_gap_p10_m``) or minimum, summarized over the runs.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from pcpg_sim.core.loader import load_scenario
from pcpg_sim.core.stats import RunsTable


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="the study's --out folder")
    args = ap.parse_args()
    t = RunsTable.read(args.out)
    col, coll, off, pair = t.col, t.collisions, t.off_road, t.avg_max

    def p10(m: str) -> str:
        v = col(m, "front_gap_p10_m")
        v = v[~np.isnan(v)]
        return (f"{np.median(v):.1f} / {np.percentile(v, 10):.1f} / {v.min():.1f} "
                f"({v.size} runs)")

    def lanes(m: str) -> str:
        v = col(m, "lane_changes")
        return f"{v.mean():.2f} / {int(v.max())} / {int((v > 0).sum())}"

    runs = {m: t.runs(m) for m in t.methods}
    steps = load_scenario("highway4").steps  # ticks per run
    table = {
        "Collisions (rectangles overlap) [95% Wilson interval]": coll,
        "Min gap between the rectangles (m)": lambda m: f"{np.nanmin(col(m, 'min_gap')):.2f}",
        "Min centre distance (m)": lambda m: f"{col(m, 'min_distance').min():.2f}",
        "Runs off the road (a corner past an edge); mean/max time off (s)": off,
        "Largest excess of a corner past an edge (m)":
            lambda m: f"{col(m, 'edge_excess_m').max():.2f}",
        "Front gap, a run's 10th percentile: median / 10th percentile / min over runs (m)":
            p10,
        "Front gap, least of a run: median / min over runs (m)":
            lambda m: f"{np.nanmedian(col(m, 'front_gap_min_m')):.1f} / "
                      f"{np.nanmin(col(m, 'front_gap_min_m')):.2f}",
        "Ave/Max speed deviation from scenario.ego_speed 30 m/s (m/s)":
            lambda m: pair(m, "speed_dev_avg", "speed_dev_max"),
        "Mean speed along the road (m/s)": lambda m: f"{col(m, 'speed_mean').mean():.2f}",
        "Ave/Max heading deviation from the road (deg)":
            lambda m: pair(m, "heading_dev_avg_deg", "heading_dev_max_deg"),
        "Lane changes (nearest lane centre changed): mean / max / runs with one": lanes,
        "Offset from the nearest lane centre, ave / max (m)":
            lambda m: pair(m, "lane_offset_avg_m", "lane_offset_max_m"),
        "Ticks with no safe strategy":
            lambda m: f"{int(col(m, 'unsafe_ticks').sum())}/{runs[m] * steps}",
    }
    print(t.markdown(table))


if __name__ == "__main__":
    main()
