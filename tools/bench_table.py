"""The Markdown table of docs/performance.md's kernel section from a ``pcpg bench --json``
output (kernel path, the reference planner on the same ticks).

    .venv/bin/pcpg bench --json --agents 2,5,20,50 > out/bench.json
    .venv/bin/python tools/bench_table.py out/bench.json

Prints the run's record (command inputs, commit, machine, load at start and end, times)
and one row per size and model: kernel and reference wall times (median / p90 / p99 /
max of the decision's total, medians of the predictor and corrector solves), the wall
medians of the whole ``planner.step`` (``total`` leaves out its inputs, the corrector's
game and a+, the monitor and the result objects), the CPU medians of the whole step and
of each stage, the speed-ups (wall of the total and of the step, and CPU of the step and
of each stage), the same-minimum rate and the global hit rates. A figure the run did
not compute is "-". Several JSON files are tabled one after the other.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

COLUMNS = ("N", "model", "load", "kernel total ms", "kernel pred. / corr. ms",
           "reference total ms", "ref. pred. / corr. ms", "speedup (wall)",
           "step wall kernel / ref. ms", "speedup (step wall)",
           "step CPU kernel / ref. ms", "speedup (CPU)", "pred. / corr. CPU speedup",
           "same minimum", "global hit kernel / ref.")


def _ms(v: Any) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{1e3 * v:.2f}"


def _rate(v: Any) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{100 * v:.1f}%"


def _x(v: Any) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.1f}x"


def _stats(fig: dict[str, Any] | None, part: str) -> str:
    if not fig or part not in fig:
        return "-"
    t = fig[part]
    return "/".join(_ms(t[k]) for k in ("median_s", "p90_s", "p99_s", "max_s"))


def _med(fig: dict[str, Any] | None, part: str) -> str:
    return _ms(fig[part]["median_s"]) if fig and part in fig else "-"


def rows(result: dict[str, Any]) -> list[list[str]]:
    """One table row per size and model of a ``pcpg bench --json`` result."""
    out = []
    for n, entry in result["sizes"].items():
        figs = [entry] + [v for v in entry.values() if isinstance(v, dict) and "model" in v]
        for fig in figs:
            ref = fig.get("reference")
            load = fig.get("load_1min")
            out.append([
                n, fig["model"], "-" if load is None else f"{load:.1f}",
                _stats(fig, "total"),
                f"{_med(fig, 'predictor')} / {_med(fig, 'corrector')}",
                _stats(ref, "total"),
                f"{_med(ref, 'predictor')} / {_med(ref, 'corrector')}",
                _x(fig.get("speedup")),
                f"{_med(fig, 'step')} / {_med(ref, 'step')}",
                _x(fig.get("speedup_step")),
                f"{_med(fig, 'step_cpu')} / {_med(ref, 'step_cpu')}",
                _x(fig.get("speedup_cpu")),
                f"{_x(fig.get('speedup_cpu_predictor'))} / "
                f"{_x(fig.get('speedup_cpu_corrector'))}",
                _rate(fig.get("same_minimum_rate")),
                f"{_rate(fig.get('global_hit_rate'))} / "
                f"{_rate(ref.get('global_hit_rate') if ref else None)}",
            ])
    return out


def table(result: dict[str, Any]) -> str:
    """The record lines and the Markdown table of one result."""
    m = result["machine"]
    head = [
        f"commit {result.get('commit') or '?'}, solver path {result['solver_path']}, "
        f"{result['decisions_per_size']} timed decisions per size and model after "
        f"{result['warmup']} warm-up, seed {result['seed']}, the paths timed "
        f"{result.get('timing', 'interleaved')}",
        f"machine: {m['cpu']}, {m['cores']} cores; load (1 min) {m['load_1min']:.2f} at "
        f"the start, {m.get('load_1min_end', math.nan):.2f} at the end; "
        f"{result.get('started_utc', '?')} to {result.get('ended_utc', '?')}",
    ]
    if "kernel_warm_up_s" in result:
        head.append(f"kernel warm-up (compile or cache load): "
                    f"{result['kernel_warm_up_s']:.2f} s")
    head += ["", "Times in ms; total: median/p90/p99/max of the decision's wall time (the "
                 "two stages' timed parts); step wall: median wall time of the whole "
                 "planner.step; CPU: median process time of the whole step or stage.", ""]
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(r) + " |" for r in rows(result)]
    return "\n".join(head + lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("json", nargs="+", help="pcpg bench --json output file(s)")
    args = ap.parse_args(argv)
    parts = []
    for path in args.json:
        with open(path) as fh:
            parts.append(table(json.load(fh)))
    sys.stdout.write("\n\n".join(parts) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
