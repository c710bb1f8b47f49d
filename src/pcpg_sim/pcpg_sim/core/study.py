"""Monte-Carlo studies: independent seeded runs per method, in a process pool.

Each run's random parameters come from ``numpy.random.default_rng([seed, run])`` (and its
observation noise, if any, from ``default_rng([seed, run, 1])``), so a run's result does not
depend on the worker count or on which worker ran it. Runs go to a local process pool by
default, or to an existing Dask distributed cluster (``scheduler="tcp://HOST:PORT"``); the
workers there need this package installed and the parameter file at the same path.
"""

from __future__ import annotations

import dataclasses
import os
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from pcpg_planner.core.errors import ConfigError, PCPGError
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.params import load_section, to_mapping

from .loader import load_scenario
from .runner import prediction_errors, simulate
from .scenarios import Scenario
from .stats import wilson_interval

__all__ = ["StudyRow", "dask_submit", "run_one", "run_study", "study_scenario", "summarize",
           "write_csv"]

#: CSV columns that are wall-clock measurements (they differ between repeats of a run)
TIMING_COLUMNS = ("decision_time_avg_s", "decision_time_max_s", "ticks_over_time_budget")

#: The tick budget studies give every planner [s] (the schema's maximum). The budget is a
#: watchdog only (a decision does its fixed work whatever the clock says, so a run's
#: result depends neither on machine load nor on which worker ran it); the large value
#: keeps the planners' own overrun flags quiet, while the ticks that took longer than the
#: configured budget are counted here (``ticks_over_time_budget``).
STUDY_TIME_BUDGET = 10.0

_CACHE: dict[str, ProblemCache] = {}


@dataclasses.dataclass(frozen=True)
class StudyRow:
    """One run of one method: its sampled parameters and its metrics."""

    method: str
    run: int
    seed: int
    sample: dict[str, float]
    metrics: dict[str, Any]
    tick_times: tuple[float, ...] = ()  #: decision time of every tick [s]


def apply_overrides(scenario: Scenario, overrides: Mapping[str, Any] | None) -> Scenario:
    """``scenario`` with ``{"planner.KEY" | "scenario.KEY": value}`` applied, each checked
    against its schema like a parameter file value."""
    if not overrides:
        return scenario
    sections: dict[str, dict[str, Any]] = {"planner": {}, "scenario": {}}
    for key, value in overrides.items():
        section, _, name = key.partition(".")
        if section not in sections or not name:
            raise ConfigError(f"Override {key!r} must be 'planner.KEY' or 'scenario.KEY'.")
        sections[section][name] = value
    sc: Any = scenario
    planner = load_section(type(sc.planner_config),
                           {**to_mapping(sc.planner_config), **sections["planner"]},
                           where="planner")
    config = load_section(type(sc.config), {**to_mapping(sc.config), **sections["scenario"]},
                          where="scenario")
    replaced: Scenario = dataclasses.replace(sc, planner_config=planner, config=config)
    return replaced


def study_scenario(scenario_name: str, config_path: str | None = None,
                   overrides: Mapping[str, Any] | None = None) -> Scenario:
    """The scenario as studies run it: its parameter file (and ``overrides``) with the
    study tick budget."""
    scenario: Any = apply_overrides(load_scenario(scenario_name, config_path), overrides)
    studied: Scenario = dataclasses.replace(
        scenario, planner_config=dataclasses.replace(scenario.planner_config,
                                                     time_budget=STUDY_TIME_BUDGET))
    return studied


def run_one(scenario_name: str, config_path: str | None, method: str, seed: int,
            run: int, overrides: Mapping[str, Any] | None = None,
            path: str = "reference") -> StudyRow:
    """One seeded run (picklable entry point for worker processes); every planner of the
    run decides on the solver ``path`` (SolverOptions.path, through the run's cache)."""
    budget = apply_overrides(load_scenario(scenario_name, config_path),
                             overrides).planner_config.time_budget
    scenario = study_scenario(scenario_name, config_path, overrides)
    key = f"{scenario_name}:{config_path}:{sorted((overrides or {}).items())}:{path}"
    cache = _CACHE.get(key)
    if cache is None:
        cache = _CACHE[key] = ProblemCache(scenario.planner_config.max_iter,
                                           SolverOptions(path=path))
    sample = scenario.sample(np.random.default_rng([seed, run]))
    trace, metrics = simulate(scenario, sample, method, cache,
                              noise_rng=np.random.default_rng([seed, run, 1]))
    values = dataclasses.asdict(metrics)
    extra = getattr(scenario, "extra_metrics", None)  # a scenario's own figures
    if extra is not None:
        values.update(extra(trace))
    values["ticks_over_time_budget"] = sum(1 for d in trace.decisions
                                      if d.diagnostics.total_time > budget)
    errors = prediction_errors(trace)
    for name, short in (("predicted", "pred_err"), ("corrected", "corr_err")):
        for k, e in enumerate(errors[name], start=1):
            values[f"{short}_{k}"] = float(e)
    return StudyRow(method=method, run=run, seed=seed, sample=sample, metrics=values,
                    tick_times=tuple(d.diagnostics.total_time for d in trace.decisions))


def dask_submit(address: str) -> Callable[[list[tuple[Any, ...]]], Iterable[StudyRow]]:
    """A ``submit`` for :func:`run_study` that runs the jobs on the Dask cluster at ``address``.

    Rows are yielded as they finish (for the progress bar); :func:`run_study` sorts them.
    """
    def submit(jobs: list[tuple[Any, ...]]) -> Iterable[StudyRow]:
        try:
            from dask.distributed import Client, as_completed
        except ImportError as exc:  # pragma: no cover - dask is a declared dependency
            raise PCPGError("--scheduler needs dask.distributed; install the project's "
                            "requirements.txt.") from exc
        try:
            client = Client(address, timeout=30)  # type: ignore[no-untyped-call]
        except OSError as exc:
            raise PCPGError(f"Cannot reach the Dask scheduler at {address!r}: {exc}") from exc
        try:
            futures = [client.submit(run_one, *job, pure=False) for job in jobs]
            for fut in as_completed(futures):  # type: ignore[no-untyped-call]
                yield fut.result()
        finally:
            client.close()  # type: ignore[no-untyped-call]

    return submit


class Progress:
    """The study's progress bar on stderr (tqdm): runs done of the total, collisions so
    far, rate, elapsed time and ETA. Disabled, it draws nothing (``--json`` keeps stdout
    a clean document either way: the bar never writes there)."""

    def __init__(self, total: int, *, enabled: bool, file: TextIO | None = None) -> None:
        from tqdm import tqdm

        self.collisions = 0
        self.bar = tqdm(total=total, desc="runs", unit="run", file=file or sys.stderr,
                        disable=not enabled, dynamic_ncols=True, leave=True,
                        postfix={"collisions": 0})

    @property
    def done(self) -> int:
        return int(self.bar.n)

    def update(self, row: StudyRow) -> None:
        self.collisions += int(row.metrics["collision"])
        self.bar.set_postfix(collisions=self.collisions, refresh=False)
        self.bar.update(1)

    def close(self) -> None:
        self.bar.close()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def run_study(scenario_name: str, *, runs: int, methods: Sequence[str], seed: int,
              workers: int | None = None, config_path: str | None = None,
              progress: bool = True,
              submit: Callable[[list[tuple[Any, ...]]], Iterable[StudyRow]] | None = None,
              scheduler: str | None = None,
              overrides: Mapping[str, Any] | None = None,
              path: str = "reference",
              ) -> list[StudyRow]:
    """All ``runs x methods`` runs; rows sorted by (method order, run).

    ``scheduler`` (a Dask scheduler address) runs them on that cluster instead of a local
    process pool of ``workers`` processes. ``overrides`` (``{"scenario.KEY": value}``)
    change parameters of the file for this study. ``path`` is the planners' solver path.
    """
    if scheduler is not None and submit is None:
        submit = dask_submit(scheduler)
    over = dict(overrides or {})
    jobs = [(scenario_name, config_path, m, seed, r, over, path) for m in methods
            for r in range(runs)]
    rows: list[StudyRow] = []
    with Progress(len(jobs), enabled=progress) as bar:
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

        hits = int(col("collision").sum())
        out[m] = {
            "collisions": hits,
            "runs": len(ms),
            "collision_rate": hits / len(ms),
            "collision_rate_ci95": list(wilson_interval(hits, len(ms))),
            "min_distance_min": float(col("min_distance").min()),
            # the cars' rectangles (nan when a scenario does not record their sizes)
            "min_gap_min": float(np.nanmin(col("min_gap"))) if "min_gap" in ms[0]
            and not np.all(np.isnan(col("min_gap"))) else float("nan"),
            "footprint_collisions": int(col("footprint_collision").sum())
            if "footprint_collision" in ms[0] else 0,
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
            "ticks_over_time_budget": int(col("ticks_over_time_budget").sum()),
        }
        if "merged" in ms[0]:  # a merging scenario: merged before the lane end, and when
            merged = int(col("merged").sum())
            when = col("merge_time")[~np.isnan(col("merge_time"))]
            out[m].update({
                "merged": merged, "merged_ci95": list(wilson_interval(merged, len(ms))),
                "merge_time_avg_s": float(when.mean()) if when.size else float("nan"),
                "merge_time_max_s": float(when.max()) if when.size else float("nan"),
                "box_collisions": int(col("box_collision").sum()),
                "off_road_runs": int((col("off_road_steps") > 0).sum())})
        ticks = int(col("bound_ticks").sum())
        out[m]["bound_held_share"] = (1.0 - int(col("bound_violations").sum()) / ticks
                                      if ticks else float("nan"))
        for short, key in (("pred_err", "prediction_error_m"),
                           ("corr_err", "corrected_prediction_error_m")):
            names = sorted((k for k in ms[0] if k.startswith(short + "_")),
                           key=lambda k: int(k.rsplit("_", 1)[1]))
            out[m][key] = [float(np.nanmean(col(k))) for k in names]
        times = [r.tick_times for r in rows if r.method == m and r.tick_times]
        if times:
            n = min(len(t) for t in times)
            arr = np.array([t[:n] for t in times], dtype=float)
            out[m]["decision_time_per_tick_avg_s"] = [float(x) for x in arr.mean(axis=0)]
            out[m]["decision_time_per_tick_max_s"] = [float(x) for x in arr.max(axis=0)]
    return out


def write_csv(rows: Sequence[StudyRow], path: Path) -> None:
    """One CSV row per run and method."""
    import csv

    if not rows:
        return
    # every row's keys (a scenario's samples may differ in size: the highway merge's
    # vehicle count); a key a row lacks is left empty
    sample_keys = sorted({k for r in rows for k in r.sample})
    metric_keys = list(dict.fromkeys(k for r in rows for k in r.metrics))
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["method", "run", "seed", *sample_keys, *metric_keys])
        for r in rows:
            w.writerow([r.method, r.run, r.seed,
                        *(repr(r.sample[k]) if k in r.sample else "" for k in sample_keys),
                        *(repr(r.metrics[k]) if k in r.metrics else "" for k in metric_keys)])
