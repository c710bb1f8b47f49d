"""``pcpg bench``: the performance benchmark (see :mod:`pcpg_sim.bench`)."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

__all__ = ["register"]


def _sizes(text: str) -> list[int]:
    try:
        sizes = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--agents takes a comma-separated list of integers, got {text!r}.") from None
    if not sizes or any(n < 2 or n > 50 for n in sizes):
        raise argparse.ArgumentTypeError(f"--agents sizes must be in [2, 50], got {text!r}.")
    return sizes


def _executors(text: str) -> tuple[str, ...]:
    from pcpg_planner.nodes.executors import NODE_EXECUTORS

    names = tuple(v.strip() for v in text.split(",") if v.strip())
    if not names or any(n not in NODE_EXECUTORS for n in names) or len(set(names)) < len(names):
        raise argparse.ArgumentTypeError(
            f"--ros-executors takes distinct names of {', '.join(NODE_EXECUTORS)}, "
            f"got {text!r}.")
    return names


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}.") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}.")
    return value


def _ms(v: Any) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{1e3 * v:.2f}"


def _table(result: dict[str, Any]) -> str:
    m = result["machine"]
    lines = [f"machine: {m['cpu']}, {m['cores']} cores, load {m['load_1min']:.2f}; "
             f"{result['decisions_per_size']} decisions per size after {result['warmup']} "
             f"warm-up; solver path {result['solver_path']}, the paths timed "
             f"{result.get('timing', 'interleaved')}", "",
             "| N | model | total med/p90/p99/max (ms) | predictor med (ms) | corrector med (ms)"
             " | step CPU med/p99 (ms) | iters | hit rate | reference total med/p99 (ms) |"
             " speedup | same minimum | BR med (ms) | BR opts | BR/potential |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for n, entry in result["sizes"].items():
        for fig in [entry] + [v for v in entry.values() if isinstance(v, dict) and "model" in v]:
            t = fig["total"]
            hr = fig["global_hit_rate"]
            lines.append(
                f"| {n} | {fig['model']} | {_ms(t['median_s'])}/{_ms(t['p90_s'])}/"
                f"{_ms(t['p99_s'])}/{_ms(t['max_s'])} | {_ms(fig['predictor']['median_s'])} | "
                f"{_ms(fig['corrector']['median_s'])} | "
                f"{_ms(fig['step_cpu']['median_s'])}/{_ms(fig['step_cpu']['p99_s'])} | "
                f"{fig['iterations_avg']:.1f} | "
                f"{'-' if hr is None else f'{100 * hr:.1f}%'} | "
                f"{_reference(fig)} | "
                f"{_ms(fig['best_response']['median_s'])} | "
                f"{fig['best_response']['optimizations_avg']:.1f} | "
                f"{fig['br_to_potential_ratio']:.1f} |")
    mem = result.get("memory")
    if mem:
        lines.append("")
        lines.append(f"memory over {mem['decisions']} decisions: RSS growth "
                     f"{mem['rss_growth_bytes'] / 2**20:.2f} MiB"
                     + (f", traced growth {mem['traced_growth_bytes'] / 2**10:.1f} KiB"
                        if "traced_growth_bytes" in mem else ""))
    ros = result.get("ros")
    if ros:
        lines.extend(["", ros_table(ros)])
    return "\n".join(lines)


def ros_table(ros: dict[str, Any]) -> str:
    """The ``--ros`` figures: per-tick overhead over the solves, one process and three,
    per executor measured."""
    def num(v: Any) -> str:
        return "-" if v is None else f"{v:.2f}"

    lines = [f"ROS graph, lockstep oncoming, load {ros['load_1min'][0]:.2f} -> "
             f"{ros['load_1min'][1]:.2f}: per-tick overhead over the solves (ms)", "",
             "| executor | transport | runs x ticks | overhead med/p90/p99/max (ms) | "
             "over the stages med/p90 (ms) | decision med (ms) | stages med (ms) | "
             "CPU per tick (ms) | unanswered | collisions |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    by = ros.get("by_executor") or {ros.get("executor", "single"): ros}
    for name, figs in by.items():
        for key, label in (("processes", "three processes"), ("in_process", "one process")):
            fig = figs.get(key)
            if not fig or "overhead" not in fig:
                if fig and fig.get("errors"):
                    lines.append(f"| {name} | {label} | {'; '.join(fig['errors'])} "
                                 "| | | | | | | |")
                continue
            o = fig["overhead"]
            st = fig.get("overhead_stages") or {}
            lines.append(f"| {name} | {label} | {fig['runs']} x "
                         f"{fig['ticks'] // max(fig['runs'], 1)} | "
                         f"{num(o['median_ms'])}/{num(o['p90_ms'])}/{num(o['p99_ms'])}/"
                         f"{num(o['max_ms'])} | {num(st.get('median_ms'))}/"
                         f"{num(st.get('p90_ms'))} | {num(fig['decision_ms_median'])} | "
                         f"{num(fig.get('stage_ms_median'))} | "
                         f"{num(fig['cpu_ms_per_tick'])} | {fig['unanswered_ticks']} | "
                         f"{fig['collisions']} |")
    lines.append("")
    for name, figs in by.items():
        if figs.get("one_over_three") is not None:
            lines.append(f"{name}: one process / three processes (median overhead): "
                         f"{figs['one_over_three']:.2f}; over the stages: "
                         f"{num(figs.get('one_over_three_stages'))}")
    first = ros.get("executor", "single")
    for name, ratios in (ros.get("over_first") or {}).items():
        lines.append(f"{name} / {first} (median overhead): three processes "
                     f"{num(ratios.get('processes'))}, one process "
                     f"{num(ratios.get('in_process'))}")
    return "\n".join(lines)


def _reference(fig: dict[str, Any]) -> str:
    """The reference columns of one row ("-" where the run was on the reference path)."""
    if "reference" not in fig:
        return "- | - | -"
    t = fig["reference"]["total"]
    return (f"{_ms(t['median_s'])}/{_ms(t['p99_s'])} | {fig['speedup']:.1f}x "
            f"({fig['speedup_cpu']:.1f}x CPU) | "
            f"{100 * fig['same_minimum_rate']:.1f}%")


def _profile(args: argparse.Namespace) -> int:
    from pcpg_planner.core.game import Model
    from pcpg_sim.bench import profile

    n = args.agents[0]
    rows = profile(n, Model(args.profile), decisions=args.decisions, seed=args.seed,
                   path=args.path)
    if args.json:
        print(json.dumps({"agents": n, "model": args.profile, "decisions": args.decisions,
                          "profile": rows}))
        return 0
    print(f"cProfile (CPU time) of {args.decisions} decisions, {n} {args.profile} agents, "
          f"solver path {args.path}")
    print(f"{'ms/decision':>12} {'own s':>8} {'calls':>8}  function")
    for r in rows:
        print(f"{r['cumulative_per_decision_ms']:12.3f} {r['own_s']:8.3f} {r['calls']:8d}  "
              f"{r['function']}")
    return 0


def _run(args: argparse.Namespace) -> int:
    from pcpg_sim.bench import run_bench

    if args.profile:
        return _profile(args)

    def progress(what: str) -> None:
        if not args.quiet:
            sys.stderr.write(f"pcpg bench: {what}\n")
            sys.stderr.flush()

    if args.ros_only:
        from pcpg_sim.bench import machine
        from pcpg_sim.bench_ros import run_ros_bench

        progress(f"ros ({args.ros_runs} runs per transport and executor)")
        result = {"machine": machine(), "ros": run_ros_bench(
            runs=args.ros_runs, executors=args.ros_executors)}
        print(json.dumps(result, default=float) if args.json else ros_table(result["ros"]))
        return 0
    result = run_bench(args.agents, decisions=args.decisions, warmup=args.warmup,
                       seed=args.seed, br_decisions=args.br_decisions,
                       memory_decisions=args.memory, use_tracemalloc=args.tracemalloc,
                       ros=args.ros, ros_runs=args.ros_runs,
                       ros_executors=args.ros_executors, progress=progress,
                       path=args.path, interleave=args.interleave)
    if args.json:
        print(json.dumps(result, default=float))
    else:
        print(_table(result))
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = subparsers.add_parser(
        "bench", help="benchmark decision time, global optimality, BR dynamics, memory",
        description="Time per decision (predictor, corrector, total: median/p90/p99/max), "
                    "SQP iterations, global-optimum hit rate against the exhaustive-grid "
                    "reference (N <= 3 planar, N <= 5 path), best-response dynamics on the "
                    "same games, and memory growth, on seeded synthetic scenes; with the "
                    "kernel path, the reference path's times on the same ticks. A "
                    "benchmark: it reports, it does not judge.")
    p.add_argument("--agents", type=_sizes, default=[2, 3, 5, 10, 20],
                   help="comma-separated sizes N (default 2,3,5,10,20)")
    p.add_argument("--decisions", type=_positive, default=200,
                   help="timed decisions per size and model after warm-up (default 200)")
    p.add_argument("--warmup", type=int, default=20, help="untimed decisions first (20)")
    p.add_argument("--seed", type=int, default=0, help="scene seed (default 0)")
    p.add_argument("--br-decisions", type=_positive, default=50,
                   help="games per size re-solved by best-response dynamics (default 50)")
    p.add_argument("--memory", type=int, default=None,
                   help="decisions of the 2-agent memory run (default: --decisions; 0 = off)")
    p.add_argument("--tracemalloc", action="store_true",
                   help="also trace Python allocations during the memory run (slower)")
    p.add_argument("--ros", action="store_true",
                   help="also measure the ROS graph's per-tick overhead (in one process "
                        "and as three processes) on the current ROS_DOMAIN_ID")
    p.add_argument("--ros-only", action="store_true",
                   help="only the ROS graph's per-tick overhead (no decision benchmark)")
    p.add_argument("--ros-runs", type=_positive, default=3,
                   help="lockstep oncoming runs per transport for --ros (default 3)")
    p.add_argument("--ros-executors", type=_executors, default=("lean",),
                   help="comma-separated rclpy executors for --ros, measured in turn on "
                        "each run (lean, single, events; default lean, the nodes' default; "
                        "the first one's figures are the top-level ones)")
    p.add_argument("--profile", choices=("planar", "path"), default=None,
                   help="instead of the benchmark, profile --decisions decisions of the first "
                        "--agents size with this model (cProfile, CPU time)")
    p.add_argument("--path", choices=("kernel", "reference"), default="kernel",
                   help="solver path timed (default kernel: the compiled decision kernel, "
                        "with the reference path run on the same ticks for the speed-up "
                        "and same-minimum figures; reference: the NumPy/CasADi path alone)")
    p.add_argument("--interleave", action="store_true",
                   help="time the kernel and the reference tick by tick, alternately (each "
                        "path's call then follows the other's; default: each path's run of "
                        "a size timed whole, over the same ticks, as a node runs one path)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=_run)
