"""A/B of the three-process lockstep graph: variants alternating run by run, one table.

Runs ``pcpg bench --ros``'s three-process oncoming run (``pcpg-predictor``,
``pcpg-corrector``, ``pcpg-sim``, seed 0, run indices 0-4 in turn) ``--rounds`` times per
variant, the variants taking turns within each round so they see the same load, and
prints per variant the median/p90 of the per-tick overhead over the stages (the first
tick of each run left out, as the bench does), the median overhead over the solves, round
trip and stages [ms], the unanswered ticks and the runs whose first tick has no figure.

A variant is ``NAME[,KEY=VALUE]...``: ``reliable`` (the planners read the odometry
reliably: the qos_overrides ``pcpg run`` passes), ``env:VAR=VALUE`` (an environment
variable of the three processes), ``sim:NAME=VALUE`` (a parameter of the sim),
``executor=lean|single|events``.

    ROS_DOMAIN_ID=17 .venv/bin/python tools/ros_ab.py --rounds 8 base base,reliable
    ROS_DOMAIN_ID=17 .venv/bin/python tools/ros_ab.py base base2   # the noise: one code twice

The sim's lockstep ``timeout`` is ``--timeout`` s (default 3: a lost tick costs 3 s, not
the bench's 30).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time
from typing import Any

NS = "/pcpg_bench"


def _variant(spec: str) -> dict[str, Any]:
    _, *opts = spec.split(",")
    out: dict[str, Any] = {"name": spec, "env": {}, "sim": [], "reliable": False,
                           "executor": "lean"}
    for opt in opts:
        if opt == "reliable":
            out["reliable"] = True
        elif opt.startswith("env:"):
            key, _, value = opt[4:].partition("=")
            out["env"][key] = value
        elif opt.startswith("sim:"):
            out["sim"] += ["-p", opt[4:].replace("=", ":=", 1)]
        elif opt.startswith("executor="):
            out["executor"] = opt.partition("=")[2]
        else:
            raise SystemExit(f"unknown option {opt!r} in {spec!r}")
    return out


def _run(v: dict[str, Any], run: int, timeout: float) -> dict[str, Any]:
    from pcpg_sim.bench_ros import _exe, _stopped_at_exit
    from pcpg_sim.core.loader import default_config_path

    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONWARNINGS="ignore::DeprecationWarning", **v["env"])
    qos = [arg for topic in ("ego/odom", "agents/odom") for arg in (
        "-p", f"qos_overrides.{NS}/{topic}.subscription.reliability:=reliable")] \
        if v["reliable"] else []
    common = ["--executor", v["executor"], "--ros-args", "--params-file",
              str(default_config_path("oncoming")), "-r", f"__ns:={NS}"]
    procs: list[subprocess.Popen[Any]] = []
    with _stopped_at_exit(procs):
        for name in ("pcpg-predictor", "pcpg-corrector"):
            procs.append(subprocess.Popen(
                [_exe(name), *common, "-p", "use_sim_time:=true", "-p", "trigger:=lockstep",
                 *qos], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        sim = subprocess.Popen([_exe("pcpg-sim"), *common, "-p", "seed:=0", "-p",
                                f"run:={run}", "-p", f"timeout:={timeout}", *v["sim"]],
                               env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        procs.append(sim)
        out, _ = sim.communicate(timeout=120 + 30 * timeout)
    summary: dict[str, Any] = json.loads(out.strip().splitlines()[-1])
    return summary


def _known(values: list[float | None]) -> list[float]:
    return [x for x in values if x is not None and not math.isnan(x)]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("variants", nargs="+", help="NAME[,reliable][,env:VAR=VALUE][,executor=E]")
    p.add_argument("--rounds", type=int, default=8, help="runs per variant (default 8)")
    p.add_argument("--timeout", type=float, default=3.0,
                   help="[s] the sim's lockstep timeout (default 3)")
    p.add_argument("--json", action="store_true", help="one JSON line instead of the table")
    args = p.parse_args(argv)
    variants = [_variant(s) for s in args.variants]
    figures: dict[str, dict[str, Any]] = {
        v["name"]: {"staged": [], "over": [], "trip": [], "stage": [], "unanswered": 0,
                    "no_first": 0} for v in variants}
    load, start = os.getloadavg()[0], time.strftime("%H:%M:%S", time.gmtime())
    for k in range(args.rounds):
        for v in variants:
            s, f = _run(v, k % 5, args.timeout), figures[v["name"]]
            f["staged"] += _known(s["stage_overhead_ms"][1:])
            f["over"] += _known(s["overhead_ms"][1:])
            f["trip"].append(s["round_trip_ms_median"])
            f["stage"].append(s["stage_ms_median"])
            f["unanswered"] += s["unanswered_ticks"]
            f["no_first"] += not _known(s["overhead_ms"][:1])
    rows = {}
    for name, f in figures.items():
        staged = sorted(f["staged"])
        rows[name] = {"staged_median_ms": statistics.median(staged),
                      "staged_p90_ms": staged[int(0.9 * (len(staged) - 1))],
                      "overhead_median_ms": statistics.median(f["over"]),
                      "round_trip_median_ms": statistics.median(f["trip"]),
                      "stage_median_ms": statistics.median(f["stage"]),
                      "ticks": len(staged), "unanswered_ticks": f["unanswered"],
                      "runs_without_first_tick": f["no_first"]}
    if args.json:
        print(json.dumps({"start_utc": start, "load_1min": [load, os.getloadavg()[0]],
                          "rounds": args.rounds, "variants": rows}))
        return 0
    print(f"{start}-{time.strftime('%H:%M:%S', time.gmtime())} UTC, load "
          f"{load:.2f} -> {os.getloadavg()[0]:.2f}, {args.rounds} rounds")
    print(f"{'variant':28} {'over stages med/p90':>20} {'over solves':>11} {'trip':>7} "
          f"{'stages':>7} {'ticks':>5} {'unanswered':>10} {'no 1st':>6}")
    for name, r in rows.items():
        print(f"{name:28} {r['staged_median_ms']:9.3f}/{r['staged_p90_ms']:<10.3f} "
              f"{r['overhead_median_ms']:11.3f} {r['round_trip_median_ms']:7.3f} "
              f"{r['stage_median_ms']:7.3f} {r['ticks']:5d} {r['unanswered_ticks']:10d} "
              f"{r['runs_without_first_tick']:6d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
