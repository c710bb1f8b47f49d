"""``pcpg``: the project's command line.

  pcpg study {oncoming,intersection} --runs 500 --methods pg,pcpg,pcca,pcca-clipped
             --seed 0 [--json] [--workers W] [--scheduler tcp://HOST:PORT] [--out DIR]
  pcpg study merge [--episodes ...] [--json] [--out DIR]
                                NGSIM US-101 merges vs the humans, laid out like Table II
  pcpg sim oncoming --seed 0 --run 0 --method pcpg [--plot run.png] [--json]
  pcpg run oncoming [--seed S] [--run R] [--method M] [--record DIR] [--free-run]
                    [--config PATH] [--plot PNG] [--foxglove PORT] [--json]
                                the ROS graph: sim, predictor, corrector in one process
  pcpg demo [--out out]         pcpg run oncoming --record out/demo_bag --plot out/demo.png
  pcpg params oncoming          print the parameter schema (key, default, unit, range, reason)
  pcpg lifecycle NODE {configure,activate,deactivate,cleanup,shutdown,get}
                                drive a managed planner node's lifecycle
"""

from __future__ import annotations

import argparse
import importlib
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pcpg_planner.core.errors import PCPGError
from pcpg_planner.core.method import POTENTIAL_METHODS
from pcpg_planner.core.params import describe

from . import jsonout
from .commands import override
from .core.loader import load_scenario
from .core.runner import simulate
from .core.scenarios import METHODS as STUDY_METHODS
from .core.scenarios import SCENARIOS, Kind, sampled, spec
from .core.study import run_study, summarize, write_csv
from .lockstep import LOCKSTEP_TIMEOUT

#: methods of the ROS graph (``pcpg run``) and of the merge study
METHODS = POTENTIAL_METHODS
TABLE_ROWS = (
    ("Collisions [95% Wilson interval of the rate]",
     lambda s: f"{s['collisions']}/{s['runs']} [{100 * s['collision_rate_ci95'][0]:.1f}%, "
     f"{100 * s['collision_rate_ci95'][1]:.1f}%]"),
    ("Min distance (m)", lambda s: f"{s['min_distance_min']:.2f}"),
    ("Ave/Max longitudinal speed deviation (m/s)",
     lambda s: f"{s['speed_dev_avg']:.2f}/{s['speed_dev_max']:.2f}"),
    ("Ave/Max heading angle deviation (deg)",
     lambda s: f"{s['heading_dev_avg_deg']:.2f}/{s['heading_dev_max_deg']:.2f}"),
    ("Ave/Max time per decision (ms)",
     lambda s: f"{1e3 * s['decision_time_avg_s']:.2f}/{1e3 * s['decision_time_max_s']:.2f}"),
    ("Ticks with no safe strategy", lambda s: str(s["unsafe_ticks"])),
    ("Theorem 2 bound broken (ticks)", lambda s: f"{s['bound_violations']}/{s['bound_ticks']}"),
    ("Empirical C (m/s^3)", lambda s: f"{s['empirical_c_max']:.2f}"),
    ("Theorem 2 bound held (share of ticks)",
     lambda s: "-" if s["bound_ticks"] == 0 else f"{s['bound_held_share']:.3f}"),
    ("Prediction error per horizon step, predicted a+ (m)",
     lambda s: " / ".join(f"{e:.2f}" for e in s["prediction_error_m"])),
    ("Prediction error per horizon step, corrected (m)",
     lambda s: " / ".join(f"{e:.2f}" for e in s["corrected_prediction_error_m"])),
)


#: rows shown when every summary has their first key (a merging scenario's figures)
OPTIONAL_ROWS = (
    ("Merged before the lane end [95% Wilson interval]",
     lambda s: f"{s['merged']}/{s['runs']} [{100 * s['merged_ci95'][0]:.1f}%, "
     f"{100 * s['merged_ci95'][1]:.1f}%]"),
    ("Ave/Max merge time (s)",
     lambda s: f"{s['merge_time_avg_s']:.2f}/{s['merge_time_max_s']:.2f}"),
    ("Rectangles overlapping (runs)", lambda s: str(s["box_collisions"])),
    ("Past the lane end off the road (runs)", lambda s: str(s["off_road_runs"])),
)


def _scenario_name(text: str) -> str:
    """A scenario name as typed: ``highway-merge`` is the module ``highway_merge``."""
    return text.replace("-", "_")


def _methods(text: str) -> list[str]:
    methods = [m.strip() for m in text.split(",") if m.strip()]
    bad = [m for m in methods if m not in STUDY_METHODS]
    if bad:
        raise argparse.ArgumentTypeError(
            f"unknown method {bad[0]!r}; choose from {', '.join(STUDY_METHODS)}")
    return methods


def markdown_table(summary: dict[str, dict], methods: Sequence[str]) -> str:
    cols = [m for m in methods if m in summary]
    lines = ["| | " + " | ".join(cols) + " |", "|---|" + "---|" * len(cols)]
    rows = list(TABLE_ROWS)
    if cols and all(math.isfinite(summary[m].get("min_gap_min", math.nan)) for m in cols):
        rows.insert(2, ("Min gap between the cars' rectangles (m); rectangle overlaps",
                        lambda s: f"{s['min_gap_min']:.2f}; {s['footprint_collisions']}"))
    if cols and all("merged" in summary[m] for m in cols):
        rows += OPTIONAL_ROWS
    for name, fmt in rows:
        lines.append(f"| {name} | " + " | ".join(fmt(summary[m]) for m in cols) + " |")
    return "\n".join(lines)


def cmd_study(args: argparse.Namespace) -> int:
    entry = spec(args.scenario)
    if entry.kind is Kind.RECORDED:
        if args.path != "reference":
            raise SystemExit(f"error: --path {args.path} is for the sampled studies "
                             f"({'|'.join(sampled())}); 'pcpg study {args.scenario}' runs "
                             "the reference path")
        module, _, function = str(entry.study).partition(":")
        return int(getattr(importlib.import_module(module), function)(args))
    if args.episodes or args.bags:
        recorded = "|".join(n for n in SCENARIOS if n not in sampled())
        raise SystemExit(f"error: --episodes and --bags are for 'pcpg study {recorded}' only")
    args.methods = args.methods or ["pg", "pcpg"]
    t0 = time.perf_counter()
    rows = run_study(args.scenario, runs=args.runs, methods=args.methods, seed=args.seed,
                     workers=args.workers, config_path=args.config,
                     progress=(not args.json and sys.stderr.isatty()) or args.progress,
                     scheduler=args.scheduler, overrides=dict(args.set or []),
                     path=args.path)
    summary = summarize(rows, args.methods)
    wall = time.perf_counter() - t0
    doc = {"scenario": args.scenario, "runs": args.runs, "seed": args.seed,
           "methods": summary, "wall_time_s": wall, "solver_path": args.path}
    if args.set:
        doc["overrides"] = dict(args.set)
    if args.out:
        from .plot import plot_study

        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        write_csv(rows, out / "runs.csv")
        (out / "summary.json").write_text(jsonout.dumps(doc, indent=2))
        (out / "table.md").write_text(markdown_table(summary, args.methods) + "\n")
        plot_study(args.scenario, rows, summary, args.methods, out, seed=args.seed,
                   config_path=args.config, run=args.plot_run,
                   overrides=dict(args.set or []))
    if args.json:
        print(jsonout.dumps(doc, indent=2))
    else:
        print(f"{args.scenario}: {args.runs} runs per method, seed {args.seed}, "
              f"{wall:.1f} s wall")
        print(markdown_table(summary, args.methods))
    return 0


def cmd_sim(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario, args.config)
    sample = scenario.sample(np.random.default_rng([args.seed, args.run]))
    trace, metrics = simulate(scenario, sample, args.method)
    doc = {"scenario": args.scenario, "seed": args.seed, "run": args.run,
           "method": args.method, "sample": sample, "metrics": metrics.__dict__}
    if args.plot:
        from .plot import plot_run

        title = f"{args.scenario} {args.method} seed {args.seed} run {args.run}: " + \
            ", ".join(f"{k}={v:.2f}" for k, v in sample.items())
        plot_run(trace, args.plot, title=title,
                 safe_distance=scenario.planner_config.safe_distance,
                 accel_max=scenario.planner_config.accel_max)
    if args.json:
        print(jsonout.dumps(doc, indent=2))
    else:
        print(jsonout.dumps(doc, indent=2))
        if args.plot:
            print(f"plot: {args.plot}")
    return 0


def _run_title(args: argparse.Namespace, sample: dict[str, float]) -> str:
    return (f"{args.scenario} {args.method} seed {args.seed} run {args.run} (ROS): "
            + ", ".join(f"{k}={v:.2f}" for k, v in sample.items()))


def cmd_run(args: argparse.Namespace) -> int:
    from pcpg_planner.nodes.live_view import LiveViewOptions

    from .ros_run import run_ros

    port = getattr(args, "foxglove", None)
    live = None if port is None else LiveViewOptions(port, args.foxglove_host)
    out = run_ros(args.scenario, seed=args.seed, run=args.run, method=args.method,
                  config=args.config, free_run=args.free_run, speed=args.speed,
                  timeout=args.timeout, record=args.record,
                  executor=args.executor, live_view=live)
    doc = dict(out.summary)
    if args.record:
        doc["bag"] = str(out.bag)
    if args.plot:
        from .plot import plot_run

        planner = out.parameters["planner"]
        plot_run(out.trace, args.plot, title=_run_title(args, out.summary["sample"]),
                 safe_distance=planner["safe_distance"], accel_max=planner["accel_max"])
        doc["plot"] = args.plot
    if args.json:
        print(jsonout.dumps(doc, indent=2))
        return 0
    m = out.metrics
    print(f"{args.scenario} {args.method} seed {args.seed} run {args.run}: "
          f"{doc['mode']}, {doc['ticks']} ticks in {doc['wall_time_s']:.2f} s wall "
          f"(ROS graph, one process)")
    hit = f"yes at {m.collision_time:.1f} s" if m.collision else "no"
    print(f"  collision: {hit}, min distance {m.min_distance:.2f} m")
    print(f"  speed deviation avg/max {m.speed_dev_avg:.2f}/{m.speed_dev_max:.2f} m/s, "
          f"heading deviation avg/max {m.heading_dev_avg_deg:.2f}/{m.heading_dev_max_deg:.2f} deg")
    print(f"  decision time avg/max {1e3 * m.decision_time_avg_s:.1f}/"
          f"{1e3 * m.decision_time_max_s:.1f} ms, tick round trip median "
          f"{doc['round_trip_ms_median']:.1f} ms, unanswered ticks {doc['unanswered_ticks']}")
    if args.record:
        print(f"bag: {out.bag}")
    if args.plot:
        print(f"plot: {args.plot}")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    import shutil

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    bag = out / "demo_bag"
    if bag.is_dir() and ((bag / "metadata.yaml").exists() or any(bag.glob("*.mcap"))):
        shutil.rmtree(bag)  # the demo's own bag of an earlier demo
    ns = argparse.Namespace(scenario="oncoming", config=None, seed=0, run=0, method="pcpg",
                            free_run=False, speed=1.0, timeout=LOCKSTEP_TIMEOUT, executor="lean",
                            record=str(bag),
                            plot=str(out / "demo.png"), json=False)
    return cmd_run(ns)


def cmd_params(args: argparse.Namespace) -> int:
    from pcpg_planner.core.config import PlannerConfig

    for section, cls in (("planner", PlannerConfig), ("scenario", spec(args.scenario).config)):
        for info in describe(cls):
            rng = ("one of " + ", ".join(info.choices)) if info.choices else \
                f"[{info.lo}, {info.hi}]"
            print(f"{section}.{info.name} = {info.default!r} [{info.unit}] {rng}: {info.doc}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="pcpg", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("study", help="seeded Monte-Carlo study, laid out like Table I; "
                       "'merge': the NGSIM merges, laid out like Table II")
    s.add_argument("scenario", choices=list(SCENARIOS), type=_scenario_name)
    s.add_argument("--runs", type=int, default=100, help="runs per method (default 100)")
    s.add_argument("--methods", type=_methods, default=None,
                   help=f"comma-separated, from {', '.join(STUDY_METHODS)} (default pg,pcpg; "
                   f"merge: one of {', '.join(METHODS)}, default pcpg)")
    s.add_argument("--seed", type=int, default=0, help="study seed (default 0)")
    s.add_argument("--workers", type=int, default=None,
                   help="worker processes (default: all cores)")
    s.add_argument("--config", default=None, help="parameter file (default config/<scenario>.yaml)")
    s.add_argument("--out", default=None,
                   help="write runs.csv, summary.json, table.md and plots (PNG) here")
    s.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on an existing Dask distributed cluster (tcp://HOST:PORT) "
                   "instead of a local process pool")
    s.add_argument("--set", type=override, action="append", metavar="SECTION.KEY=VALUE",
                   help="override one parameter of the file for this study, e.g. "
                   "scenario.obs_noise_pos=0.3 (repeatable; checked like the file)")
    s.add_argument("--plot-run", type=int, default=None, metavar="R",
                   help="run drawn Fig. 6-style in --out (default: the first pg collision, "
                   "else run 0)")
    s.add_argument("--json", action="store_true", help="print one JSON document")
    s.add_argument("--path", choices=("reference", "kernel"), default="reference",
                   help="solver path of every planner (default reference: NumPy/CasADi; "
                        "kernel: the compiled decision kernel)")
    s.add_argument("--progress", action="store_true",
                   help="draw the progress bar (stderr) also off a terminal or with --json")
    s.add_argument("--episodes", nargs="*", default=None,
                   help="merge only: episode names (default: all in --bags)")
    s.add_argument("--bags", default=None,
                   help="merge only: episode folder (default bags/ngsim)")
    s.set_defaults(func=cmd_study)
    r = sub.add_parser("sim", help="one ROS-free closed-loop run, with a summary and a plot")
    r.add_argument("scenario", choices=sampled(), type=_scenario_name)
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--run", type=int, default=0, help="run index within the seed")
    r.add_argument("--method", choices=STUDY_METHODS, default="pcpg")
    r.add_argument("--config", default=None)
    r.add_argument("--plot", default=None, help="PNG path for the Fig. 6-style plot")
    r.add_argument("--json", action="store_true")
    r.set_defaults(func=cmd_sim)
    rr = sub.add_parser("run", help="one closed-loop run through the ROS nodes, in one "
                        "process (sim, predictor, corrector)")
    rr.add_argument("scenario", choices=sampled(), type=_scenario_name)
    rr.add_argument("--seed", type=int, default=0)
    rr.add_argument("--run", type=int, default=0, help="run index within the seed")
    rr.add_argument("--method", choices=METHODS, default="pcpg")
    rr.add_argument("--config", default=None,
                    help="parameter file (default config/<scenario>.yaml)")
    rr.add_argument("--record", default=None, metavar="DIR",
                    help="write a rosbag2 MCAP of every contract topic and the parameters")
    rr.add_argument("--free-run", action="store_true",
                    help="step on a wall timer (dt / --speed) instead of lockstep")
    rr.add_argument("--speed", type=float, default=1.0, help="free-run speed factor (default 1)")
    rr.add_argument("--timeout", type=float, default=LOCKSTEP_TIMEOUT,
                    help="lockstep: wall seconds to wait for a tick's command before holding "
                    "the last one (a liveness watchdog; the planners' prediction_timeout and "
                    f"ego_timeout are a half and a quarter of it; default {LOCKSTEP_TIMEOUT:g})")
    rr.add_argument("--executor", choices=("lean", "single", "events", "multi"), default="lean",
                    help="rclpy executor of the composed nodes (default lean: the "
                    "SingleThreadedExecutor waiting on the per-tick entities; single: "
                    "as rclpy has it; events: rclpy's EventsExecutor, not with --foxglove; "
                    "see pcpg_sim.ros_run)")
    rr.add_argument("--plot", default=None, help="PNG path for the Fig. 6-style plot")
    rr.add_argument("--foxglove", type=int, default=None, metavar="PORT",
                    help="serve the contract topics live on a Foxglove WebSocket "
                    "(0: any free port; use with --free-run to watch in real time)")
    rr.add_argument("--foxglove-host", default="127.0.0.1", metavar="ADDR",
                    help="address of the live view (default 127.0.0.1, this machine only)")
    rr.add_argument("--json", action="store_true")
    rr.set_defaults(func=cmd_run)
    d = sub.add_parser("demo", help="the main job on the embedded default (make demo): "
                       "pcpg run oncoming --record OUT/demo_bag --plot OUT/demo.png")
    d.add_argument("--out", default="out")
    d.set_defaults(func=cmd_demo)
    pr = sub.add_parser("params", help="print a scenario's parameter schema")
    pr.add_argument("scenario", choices=list(SCENARIOS), type=_scenario_name)
    pr.set_defaults(func=cmd_params)
    from .commands import register_all

    register_all(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except PCPGError as exc:
        print(f"pcpg: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
