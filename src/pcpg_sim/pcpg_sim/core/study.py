"""Monte-Carlo studies: independent seeded runs per method, in a process pool.

Each run's random parameters come from ``numpy.random.default_rng([seed, run])``, so a
run's result does not depend on the worker count or on which worker ran it.
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from pcpg_planner.core.nlp import ProblemCache

from .loader import load_scenario
from .runner import simulate

__all__ = ["StudyRow", "run_one", "run_study", "summarize"]

_CACHE: dict[str, ProblemCache] = {}


@dataclasses.dataclass(frozen=True)
class StudyRow:
    """One run of one method: its sampled parameters and its metrics."""

    method: str
    run: int
    seed: int
    sample: dict[str, float]
    metrics: dict[str, Any]


def run_one(scenario_name: str, config_path: str | None, method: str, seed: int,
            run: int) -> StudyRow:
    """One seeded run (picklable entry point for worker processes)."""
    scenario = load_scenario(scenario_name, config_path)
    key = f"{scenario_name}:{config_path}"
    cache = _CACHE.setdefault(key, ProblemCache(scenario.planner_config.max_iter))
    sample = scenario.sample(np.random.default_rng([seed, run]))
    _, metrics = simulate(scenario, sample, method, cache)
    return StudyRow(method=method, run=run, seed=seed, sample=sample,
                    metrics=dataclasses.asdict(metrics))


class Progress:
    """A one-line progress bar on stderr: runs done, collisions so far, rate, ETA."""

    def __init__(self, total: int, *, enabled: bool) -> None:
        self.total = total
        self.done = 0
        self.collisions = 0
        self.t0 = time.perf_counter()
        self.enabled = enabled

    def update(self, row: StudyRow) -> None:
        self.done += 1
        self.collisions += int(row.metrics["collision"])
        if not self.enabled:
            return
        el = time.perf_counter() - self.t0
        rate = self.done / el if el > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else math.inf
        width = 30
        fill = int(width * self.done / max(self.total, 1))
        sys.stderr.write(f"\r[{'#' * fill}{'.' * (width - fill)}] {self.done}/{self.total} runs"
                         f"  collisions {self.collisions}  {rate:.1f} runs/s  ETA {eta:.0f} s ")
        if self.done == self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def run_study(scenario_name: str, *, runs: int, methods: Sequence[str], seed: int,
              workers: int | None = None, config_path: str | None = None,
              progress: bool = True,
              submit: Callable[[list[tuple[Any, ...]]], Iterable[StudyRow]] | None = None,
              ) -> list[StudyRow]:
    """All ``runs x methods`` runs; rows sorted by (method order, run)."""
    jobs = [(scenario_name, config_path, m, seed, r) for m in methods for r in range(runs)]
    bar = Progress(len(jobs), enabled=progress)
    rows: list[StudyRow] = []
    if submit is not None:
        for row in submit(jobs):
            bar.update(row)
            rows.append(row)
    elif (workers or os.cpu_count() or 1) <= 1:
        for job in jobs:
            row = run_one(*job)
            bar.update(row)
            rows.append(row)
    else:
        with ProcessPoolExecutor(max_workers=workers or os.cpu_count()) as pool:
            futures = [pool.submit(run_one, *job) for job in jobs]
            for fut in futures:
                row = fut.result()
                bar.update(row)
                rows.append(row)
    order = {m: i for i, m in enumerate(methods)}
    rows.sort(key=lambda r: (order[r.method], r.run))
    return rows


def summarize(rows: Sequence[StudyRow], methods: Sequence[str]) -> dict[str, dict[str, Any]]:
    """Table I figures per method."""
    out: dict[str, dict[str, Any]] = {}
    for m in methods:
        ms = [r.metrics for r in rows if r.method == m]
        if not ms:
            continue

        def col(name: str, ms: list[dict[str, Any]] = ms) -> np.ndarray:
            return np.array([x[name] for x in ms], dtype=float)

        out[m] = {
            "collisions": int(col("collision").sum()),
            "runs": len(ms),
            "min_distance_min": float(col("min_distance").min()),
            "speed_dev_avg": float(col("speed_dev_avg").mean()),
            "speed_dev_max": float(col("speed_dev_max").max()),
            "heading_dev_avg_deg": float(col("heading_dev_avg_deg").mean()),
            "heading_dev_max_deg": float(col("heading_dev_max_deg").max()),
            "decision_time_avg_s": float(col("decision_time_avg_s").mean()),
            "decision_time_max_s": float(col("decision_time_max_s").max()),
            "unsafe_ticks": int(col("unsafe_ticks").sum()),
            "bound_violations": int(col("bound_violations").sum()),
            "bound_ticks": int(col("bound_ticks").sum()),
            "empirical_c_max": float(col("empirical_c").max()),
        }
    return out


def write_csv(rows: Sequence[StudyRow], path: Path) -> None:
    """One CSV row per run and method."""
    import csv

    if not rows:
        return
    sample_keys = sorted(rows[0].sample)
    metric_keys = list(rows[0].metrics)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["method", "run", "seed", *sample_keys, *metric_keys])
        for r in rows:
            w.writerow([r.method, r.run, r.seed, *(repr(r.sample[k]) for k in sample_keys),
                        *(repr(r.metrics[k]) for k in metric_keys)])
