"""Interval estimates for the studies' counts, and a study's ``runs.csv`` per method."""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

__all__ = ["Z95", "RunsTable", "wilson_interval"]

#: the standard normal quantile of 0.975: two-sided 95%
Z95 = 1.959963984540054


def wilson_interval(successes: int, trials: int, *, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``successes / trials``.

    Chosen over the normal (Wald) interval because the studies' rates sit at or near 0
    (pcpg's 0/500), where Wald gives the empty interval [0, 0]; Wilson's stays inside
    [0, 1] and has close to nominal coverage for small counts. 0/500 gives
    [0, 0.0076]."""
    if trials < 1 or not 0 <= successes <= trials:
        raise ValueError(f"A proportion needs 0 <= successes <= trials and trials >= 1; "
                         f"got {successes}/{trials}.")
    p = successes / trials
    z2 = z * z
    denom = 1.0 + z2 / trials
    centre = (p + z2 / (2.0 * trials)) / denom
    half = z * math.sqrt(p * (1.0 - p) / trials + z2 / (4.0 * trials * trials)) / denom
    # at 0 and at trials the bound is exact: the rounding of centre - half is not
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == trials else min(1.0, centre + half)
    return lo, hi


class RunsTable:
    """A study's ``runs.csv`` (``pcpg study --out``, ``tools/study_chunks.py``) by method:
    the columns as float arrays and the summaries the results tables print. A flag column
    reads True/False as 1/0, an empty cell as NaN."""

    def __init__(self, rows: list[dict[str, str]]) -> None:
        self.rows = rows
        self.methods = list(dict.fromkeys(r["method"] for r in rows))

    @classmethod
    def read(cls, out: Path) -> RunsTable:
        """The table of the study folder ``out`` (its ``runs.csv``)."""
        with (out / "runs.csv").open() as f:
            return cls(list(csv.DictReader(f)))

    def runs(self, method: str) -> int:
        return sum(1 for r in self.rows if r["method"] == method)

    def col(self, method: str, key: str) -> np.ndarray:
        flags = {"True": 1.0, "False": 0.0}
        return np.array([flags[r[key]] if r[key] in flags else float(r[key] or "nan")
                         for r in self.rows if r["method"] == method])

    def collisions(self, method: str) -> str:
        """``k/n [lo%, hi%]``, the 95% Wilson interval."""
        c = self.col(method, "collision")
        lo, hi = wilson_interval(int(c.sum()), c.size)
        return f"{int(c.sum())}/{c.size} [{100 * lo:.1f}%, {100 * hi:.1f}%]"

    def off_road(self, method: str) -> str:
        """Runs with time off the road, and its mean/max [s]."""
        t = self.col(method, "off_road_s")
        return f"{int((t > 0).sum())}/{t.size}; {t.mean():.2f}/{t.max():.2f}"

    def avg_max(self, method: str, avg: str, top: str) -> str:
        """The mean of column ``avg`` and the max of column ``top`` over the runs."""
        return f"{self.col(method, avg).mean():.2f}/{self.col(method, top).max():.2f}"

    def markdown(self, table: Mapping[str, Callable[[str], str]]) -> str:
        """A row per entry of ``table`` (its name, its value per method)."""
        lines = ["| | " + " | ".join(self.methods) + " |", "|---|" + "---|" * len(self.methods)]
        lines += [f"| {name} | " + " | ".join(f(m) for m in self.methods) + " |"
                  for name, f in table.items()]
        return "\n".join(lines)
