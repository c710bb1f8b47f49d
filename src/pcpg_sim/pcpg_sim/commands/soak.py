"""``pcpg soak``: the planner nodes under load in free-run (see :mod:`pcpg_sim.soak`)."""

from __future__ import annotations

import argparse
import platform
import time

__all__ = ["register"]


def cmd_soak(args: argparse.Namespace) -> int:
    from .. import jsonout
    from ..soak import run_soak

    result = run_soak(args.agents, args.rate, args.duration, max_players=args.max_players,
                      warmup=args.warmup)
    doc = {**result.as_dict(), "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
           "machine": f"{platform.node()} {platform.machine()} {platform.processor()}".strip()}
    if args.json:
        print(jsonout.dumps(doc))
        return 0
    lat = result.latency_ms
    print(f"soak: {result.agents} agents at {result.rate:g} Hz for {result.duration:g} s "
          f"(max_players {result.max_players}), {doc['date']}")
    print(f"  ticks sent {result.ticks_sent}, answered {result.ticks_answered}, "
          f"dropped snapshots {result.dropped_snapshots} (corrector skipped "
          f"{result.skipped_ticks})")
    print(f"  dropped inputs {result.dropped_inputs}, fallbacks {result.fallbacks}")
    for why, count in sorted(result.fallback_reasons.items(), key=lambda x: -x[1])[:5]:
        print(f"    {count} x {why}")
    print(f"  latency ms p50 {lat['p50']:.1f} p90 {lat['p90']:.1f} p99 {lat['p99']:.1f} "
          f"max {lat['max']:.1f}; p99 per 10 s window "
          f"{', '.join(f'{x:.0f}' for x in result.p99_windows_ms)}")
    for name, times in result.solve_ms.items():
        print(f"  {name} solve ms p50 {times['p50']:.1f} p99 {times['p99']:.1f} "
              f"max {times['max']:.1f}")
    for name, (start, end) in result.rss_kib.items():
        print(f"  {name} RSS {start / 1024:.1f} -> {end / 1024:.1f} MiB "
              f"({result.memory_growth_pct[name]:+.2f}%)")
    return 0


def _positive(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = subparsers.add_parser(
        "soak", help="free-run the planner nodes under load; drops, latency, memory",
        description="Predictor and corrector as two processes, fed AGENTS agents at RATE Hz "
                    "for DURATION s of wall time; reports dropped snapshots, per-tick "
                    "latency percentiles and memory growth.")
    p.add_argument("--agents", type=int, default=50, help="surrounding agents (default 50)")
    p.add_argument("--rate", type=_positive, default=10.0, help="ticks per second (10)")
    p.add_argument("--duration", type=_positive, default=600.0,
                   help="measured wall time [s] after warm-up (default 600)")
    p.add_argument("--warmup", type=float, default=5.0, help="unmeasured start [s] (5)")
    p.add_argument("--max-players", type=int, default=4,
                   help="nearest agents planned as players (default 4; 0: all); see "
                        "docs/reliability.md for why not more at 10 Hz")
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.set_defaults(func=cmd_soak)
