"""``pcpg bench --ros``: the ROS graph's per-tick overhead over the solves, in one process
and as three OS processes (the ``ros2 run`` way), in one run; see :func:`run_ros_bench`."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["overhead_figures", "run_ros_bench"]

_MS_KEYS = ("median_ms", "p90_ms", "p99_ms", "max_ms")


def _stats(values: Sequence[float | None]) -> dict[str, float | int | None]:
    """Median, p90, p99 and max [ms] of the known per-tick values (``n``: how many)."""
    known = np.array([v for v in values if v is not None and np.isfinite(v)], float)
    if known.size == 0:
        return {"n": 0, **dict.fromkeys(_MS_KEYS)}
    return {"n": int(known.size), "median_ms": float(np.median(known)),
            "p90_ms": float(np.percentile(known, 90)),
            "p99_ms": float(np.percentile(known, 99)), "max_ms": float(known.max())}


def _median(values: Sequence[float | None]) -> float | None:
    """The median of the known values (None: none known)."""
    known = [v for v in values if v is not None and np.isfinite(v)]
    return float(np.median(known)) if known else None


def overhead_figures(runs: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The per-tick figures of one transport pooled over its ``runs`` (the sim summaries,
    each with ``cpu_time_s`` the CPU time of the graph's processes over its ticks).

    ``overhead``: per tick, the round trip (the sim publishing the tick's odometry to it
    receiving the command) minus the predictor's and corrector's solve times as their
    statuses report them (the sim's own work, the other agents' decisions and the
    reading of the planner's outputs, comes after the round trip). The first tick of
    each run (the graph's first message on each topic) is left out of the statistics and
    reported as ``first_tick_ms``.

    ``overhead_stages``: the same over the two nodes' whole stage calls (their statuses'
    ``stage_time_s``), so the planner work that a ROS-free run does too (the corrector's
    game build, omega and rollouts, the predictor's stage glue) is not counted as ROS
    overhead; ``stage_ms_median`` is their sum's median. ``overhead`` subtracts only the
    reported solve times (the figure of the earlier passes, kept)."""
    overhead: list[float | None] = []
    staged: list[float | None] = []
    first: list[float | None] = []
    ticks = unanswered = 0
    cpu = 0.0
    for r in runs:
        first.append(r["overhead_ms"][0] if r["overhead_ms"] else None)
        overhead.extend(r["overhead_ms"][1:])
        staged.extend(r.get("stage_overhead_ms", [])[1:])
        ticks += r["ticks"]
        unanswered += r["unanswered_ticks"]
        cpu += r["cpu_time_s"]
    return {
        "runs": len(runs), "ticks": ticks, "unanswered_ticks": unanswered,
        "overhead": _stats(overhead), "first_tick_ms": first,
        "overhead_stages": _stats(staged),
        "decision_ms_median": float(np.median([r["decision_ms_median"] for r in runs])),
        "stage_ms_median": _median([r.get("stage_ms_median") for r in runs]),
        "others_ms_median": float(np.median([x for r in runs for x in r["others_ms"]])),
        "cpu_ms_per_tick": 1e3 * cpu / ticks if ticks else None,
        "wall_time_s": [r["wall_time_s"] for r in runs],
        "collisions": sum(bool(r["metrics"]["collision"]) for r in runs)}


def run_ros_bench(*, seed: int = 0, runs: int = 3, processes: bool = True,
                  timeout: float = 120.0, executors: Sequence[str] = ("lean",)
                  ) -> dict[str, Any]:
    """The ROS graph's per-tick overhead, in one process and as three, in one run.

    ``in_process``: :func:`pcpg_sim.ros_run.run_ros` (the three nodes on one executor in
    this process). ``processes``: ``pcpg-predictor``, ``pcpg-corrector`` and ``pcpg-sim``
    as three OS processes (the ``ros2 run`` way). Both run the lockstep oncoming scenario,
    ``runs`` runs each (run indices 0 .. runs-1 of ``seed``), alternating, so both see
    the same machine load; the figures are :func:`overhead_figures` pooled over the runs,
    ``one_over_three`` the ratio of the median overheads, and ``load_1min`` the load
    average before and after. CPU time: in one process that of the process over the
    ticks; as three, the sim's over its ticks plus the planners' over the same interval
    (read from /proc, 10 ms resolution). The run uses this process's ``ROS_DOMAIN_ID``.

    ``executors``: the rclpy executors measured (:mod:`pcpg_planner.nodes.executors`),
    each run index going through all of them in turn, so they too see the same load. The
    top-level figures are the first one's (``executor``); with more than one,
    ``by_executor`` has each one's and ``over_first`` each one's median overheads over
    the first's (one process and three).
    """
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from .ros_run import run_ros
    load_start = os.getloadavg()[0]
    one: dict[str, list[dict[str, Any]]] = {e: [] for e in executors}
    three: dict[str, list[dict[str, Any]]] = {e: [] for e in executors}
    errors: dict[str, list[str]] = {e: [] for e in executors}
    for run in range(runs):
        for name in executors:
            one[name].append(run_ros("oncoming", seed=seed, run=run, markers=True,
                                     executor=name).summary)
            if processes:
                summary = _three_processes(seed=seed, run=run, timeout=timeout,
                                           executor=name)
                if "error" in summary:
                    errors[name].append(summary["error"])
                else:
                    three[name].append(summary)
    by: dict[str, dict[str, Any]] = {}
    for name in executors:
        fig: dict[str, Any] = {"in_process": overhead_figures(one[name])}
        if processes:
            fig["processes"] = overhead_figures(three[name]) if three[name] else {}
            if errors[name]:
                fig["processes"]["errors"] = errors[name]
            fig["one_over_three"] = _ratio(fig["in_process"], fig["processes"])
            fig["one_over_three_stages"] = _ratio(fig["in_process"], fig["processes"],
                                                  "overhead_stages")
        by[name] = fig
    first = executors[0]
    out: dict[str, Any] = {"domain_id": os.environ.get("ROS_DOMAIN_ID", "0"), "seed": seed,
                           "scenario": "oncoming", "load_1min": [load_start,
                                                                 os.getloadavg()[0]],
                           "executor": first, **by[first]}
    if len(executors) > 1:
        out["by_executor"] = by
        out["over_first"] = {name: {key: _ratio(by[name].get(key, {}), by[first].get(key, {}))
                                    for key in ("in_process", "processes")}
                             for name in executors[1:]}
    return out


def _ratio(a: dict[str, Any], b: dict[str, Any], key: str = "overhead") -> float | None:
    """The median ``key`` of figures ``a`` over that of ``b`` (None: either unknown)."""
    x = a.get(key, {}).get("median_ms")
    y = b.get(key, {}).get("median_ms")
    return x / y if x is not None and y else None


def _exe(name: str) -> str:
    here = Path(sys.executable).parent / name
    found = str(here) if here.exists() else shutil.which(name)
    if found is None:
        raise FileNotFoundError(f"{name} is not installed (pip install -e src/pcpg_sim).")
    return found


def _cpu_s(pid: int) -> float:
    """User + system CPU time [s] of a live process (0 once it is gone)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


@contextlib.contextmanager
def _stopped_at_exit(procs: list[subprocess.Popen[Any]]) -> Iterator[None]:
    try:
        yield
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        for proc in procs:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=10)


def _three_processes(*, seed: int, run: int, timeout: float,
                     executor: str = "lean") -> dict[str, Any]:
    """One lockstep run with the sim and the two planners as three processes, each on
    ``executor`` (``--executor``): the sim's summary, with ``cpu_time_s`` the three
    processes' CPU time over the ticks and ``start_to_end_s`` the wall time from starting
    the processes to the sim's end."""
    from .core.loader import default_config_path

    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONWARNINGS"] = "ignore::DeprecationWarning"
    common = ["--executor", executor, "--ros-args", "--params-file",
              str(default_config_path("oncoming")),
              "-r", "__ns:=/pcpg_bench"]
    procs: list[subprocess.Popen[Any]] = []
    t0 = time.perf_counter()
    with _stopped_at_exit(procs):
        planners = [subprocess.Popen([_exe(name), *common, "-p", "use_sim_time:=true",
                                      "-p", "trigger:=lockstep"],
                                     env=env, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
                    for name in ("pcpg-predictor", "pcpg-corrector")]
        procs.extend(planners)
        sim = subprocess.Popen([_exe("pcpg-sim"), *common, "-p", f"seed:={seed}", "-p",
                                f"run:={run}"], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
        procs.append(sim)
        at_start: list[float] = []

        def watch() -> None:  # the planners' CPU time when the sim's first tick goes out
            assert sim.stderr is not None
            for line in sim.stderr:
                if not at_start and "Graph connected" in line:
                    at_start.extend(_cpu_s(p.pid) for p in planners)

        watcher = threading.Thread(target=watch, daemon=True)
        watcher.start()
        killer = threading.Timer(timeout, sim.kill)  # a run that hangs ends as an error
        killer.start()
        assert sim.stdout is not None
        stdout = sim.stdout.read()
        sim.wait()
        killer.cancel()
        planners_cpu = sum(_cpu_s(p.pid) for p in planners) - sum(at_start)
        total = time.perf_counter() - t0
        watcher.join(timeout=5)
        if sim.returncode != 0 or not at_start:
            return {"error": f"pcpg-sim exited with {sim.returncode} after {total:.1f} s"}
        summary = json.loads(stdout.strip().splitlines()[-1])
        summary["cpu_time_s"] += planners_cpu
        summary["start_to_end_s"] = total  # process start-up and discovery included
        return summary
