"""``pcpg bench --ros``: the ROS graph's per-tick overhead over the solves, in one process
and as three OS processes (the ``ros2 run`` way); see :func:`run_ros_bench`."""

from __future__ import annotations

import os
import time
from typing import Any

__all__ = ["run_ros_bench"]


def _ros_figures(summary: dict[str, Any]) -> dict[str, Any]:
    keys = ("wall_time_s", "ticks", "unanswered_ticks", "round_trip_ms_median",
            "round_trip_ms_max", "decision_ms_median", "overhead_ms_median",
            "others_time_ms_median")
    out = {k: summary.get(k) for k in keys}
    return out


def run_ros_bench(*, seed: int = 0, run: int = 0, repeats: int = 2,
                  processes: bool = True, timeout: float = 120.0) -> dict[str, Any]:
    """The ROS graph's per-tick overhead and a lockstep oncoming run's wall time.

    ``in_process``: :func:`pcpg_sim.ros_run.run_ros` (the three nodes on one executor in
    this process, ``repeats`` times). ``processes``: ``pcpg-predictor``, ``pcpg-corrector``
    and ``pcpg-sim`` as three OS processes (the ``ros2 run`` way). Per tick, the sim
    measures the round trip from publishing tick t to receiving its command; the overhead
    is that minus the predictor's and corrector's own solve times (as they report them);
    in one process the other agent's own decision is also on that thread
    (``others_time_ms_median``), so ``overhead_ms_median_net`` subtracts it. The wall
    time is counted from the moment the sim sees the graph connected (after discovery).
    The run uses this process's ``ROS_DOMAIN_ID``.
    """
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from .ros_run import run_ros
    runs = []
    for _ in range(repeats):
        res = run_ros("oncoming", seed=seed, run=run, markers=True)
        fig = _ros_figures(res.summary)
        fig["collision"] = bool(res.metrics.collision)
        if fig["overhead_ms_median"] is not None and fig["others_time_ms_median"] is not None:
            fig["overhead_ms_median_net"] = (fig["overhead_ms_median"]
                                             - fig["others_time_ms_median"])
        runs.append(fig)
    out: dict[str, Any] = {"domain_id": os.environ.get("ROS_DOMAIN_ID", "0"),
                           "in_process": runs}
    if processes:
        out["processes"] = _three_processes(seed=seed, run=run, timeout=timeout)
    return out


def _three_processes(*, seed: int, run: int, timeout: float) -> dict[str, Any]:
    import json
    import shutil
    import signal
    import subprocess
    import sys
    from pathlib import Path

    from .core.loader import default_config_path

    def exe(name: str) -> str:
        here = Path(sys.executable).parent / name
        found = str(here) if here.exists() else shutil.which(name)
        if found is None:
            raise FileNotFoundError(f"{name} is not installed (pip install -e src/pcpg_sim).")
        return found

    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONWARNINGS"] = "ignore::DeprecationWarning"
    common = ["--ros-args", "--params-file", str(default_config_path("oncoming")),
              "-r", "__ns:=/pcpg_bench"]
    procs = []
    t0 = time.perf_counter()
    try:
        for name in ("pcpg-predictor", "pcpg-corrector"):
            procs.append(subprocess.Popen([exe(name), *common, "-p", "use_sim_time:=true"],
                                          env=env, stdout=subprocess.DEVNULL,
                                          stderr=subprocess.DEVNULL))
        sim = subprocess.Popen([exe("pcpg-sim"), *common, "-p", f"seed:={seed}", "-p",
                                f"run:={run}"], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.DEVNULL, text=True)
        procs.append(sim)
        stdout, _ = sim.communicate(timeout=timeout)
        total = time.perf_counter() - t0
        if sim.returncode != 0:
            return {"error": f"pcpg-sim exited with {sim.returncode}"}
        summary = json.loads(stdout.strip().splitlines()[-1])
        fig = _ros_figures(summary)
        fig["collision"] = bool(summary["metrics"]["collision"])
        fig["start_to_end_s"] = total  # process start-up and discovery included
        return fig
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
