"""Where a planner node's resident memory goes during a soak, without ROS.

Replays the traffic of ``pcpg soak`` (``pcpg_sim.soak.Traffic``: the same seeded agents,
the ego north at 5 m/s, the nearest ``max_players`` agents as players) through the
stage a planner node runs: the predictor node's ``Predictor`` (``predict``) or the
corrector node's ``Corrector`` (``correct`` given the bare prediction of a second,
``Predictor``, as the node decodes it), after the node's start-up ``warm_up``. Every
``--every`` ticks it samples VmRSS and glibc's ``mallinfo2`` and says what was new since
the last sample: problems built in the ProblemCache (keys), IPOPT calls (first IPOPT call
of a problem, counted), projected-Newton calls, the traced Python heap (``--tracemalloc``).
``--trim`` calls ``malloc_trim(0)`` after each sample and prints what it gave back (then
the RSS after a trim is the live data plus what glibc cannot return).

    .venv/bin/python tools/rss_probe.py --role predictor --ticks 6000 --every 100 --json
    .venv/bin/python tools/rss_probe.py --warm-up sqp-only ...   # the warm-up before the fix

Prints one line per sample and, with ``--json``, a summary object at the end.
"""

from __future__ import annotations

import argparse
import ctypes
import ctypes.util
import gc
import json
import math
import sys
import time
import tracemalloc
from pathlib import Path
from typing import Any

import numpy as np

from pcpg_planner.core import nlp, solver
from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.correction import Corrector
from pcpg_planner.core.decision import Observation, nearest_players
from pcpg_planner.core.game import Model
from pcpg_planner.core.predictor import Predictor
from pcpg_planner.nodes.warmup import warm_tick, warm_up
from pcpg_sim.soak import Traffic


class _MallInfo2(ctypes.Structure):
    _fields_ = [(name, ctypes.c_size_t) for name in (
        "arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks", "fsmblks", "uordblks",
        "fordblks", "keepcost")]


_libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
_libc.mallinfo2.restype = _MallInfo2
_libc.malloc_trim.argtypes = [ctypes.c_size_t]
_libc.malloc_trim.restype = ctypes.c_int


def rss_kib() -> int:
    """This process's VmRSS [KiB]."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError("no VmRSS in /proc/self/status")


def mallinfo() -> dict[str, int]:
    """glibc's allocator figures [KiB]: ``arena`` (main-arena heap), ``mmap`` (chunks in
    their own mappings), ``in_use`` and ``free`` (allocated / free bytes in the arenas,
    all threads' arenas included)."""
    m = _libc.mallinfo2()
    return {"arena": m.arena // 1024, "mmap": m.hblkhd // 1024,
            "in_use": m.uordblks // 1024, "free": m.fordblks // 1024}


def malloc_trim() -> int:
    """``malloc_trim(0)``; returns the KiB of RSS it gave back."""
    before = rss_kib()
    _libc.malloc_trim(0)
    return before - rss_kib()


class Counters:
    """Counts the solver paths taken (IPOPT calls per problem, Newton calls)."""

    def __init__(self) -> None:
        self.ipopt: dict[int, int] = {}  # id(problem) -> IPOPT calls
        self.ipopt_rss: list[tuple[int, int, int]] = []  # (n_x, call of it, RSS delta KiB)
        self.newton = 0
        orig_ipopt = nlp.LocalProblem._ipopt
        orig_newton = solver.box_newton
        counters = self

        def ipopt(prob: nlp.LocalProblem, *args: Any, **kwargs: Any) -> Any:
            counters.ipopt[id(prob)] = counters.ipopt.get(id(prob), 0) + 1
            before = rss_kib()
            out = orig_ipopt(prob, *args, **kwargs)
            grown = rss_kib() - before
            if grown or counters.ipopt[id(prob)] == 1:
                counters.ipopt_rss.append((prob.n_x, counters.ipopt[id(prob)], grown))
            return out

        def newton(*args: Any, **kwargs: Any) -> Any:
            counters.newton += 1
            return orig_newton(*args, **kwargs)

        nlp.LocalProblem._ipopt = ipopt  # type: ignore[method-assign]
        solver.box_newton = newton  # type: ignore[assignment]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--role", choices=("predictor", "corrector"), default="predictor")
    ap.add_argument("--agents", type=int, default=50)
    ap.add_argument("--rate", type=float, default=10.0)
    ap.add_argument("--max-players", type=int, default=4)
    ap.add_argument("--ticks", type=int, default=6000)
    ap.add_argument("--every", type=int, default=100)
    ap.add_argument("--warm-up", choices=("node", "sqp-only", "none"), default="node",
                    help="node: the nodes' warm_up; sqp-only: the warm-up before "
                    "2026-12-13 20:30 UTC (one SQP tick per game size, no IPOPT, no "
                    "Newton, no near-others scenes, no stats pin); none: no warm-up")
    ap.add_argument("--trim", action="store_true", help="malloc_trim(0) after each sample")
    ap.add_argument("--tracemalloc", action="store_true")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    counters = Counters()
    cfg = PlannerConfig()
    # the stage the node runs; the corrector node gets a+ from another process
    planner: Predictor | Corrector = (Corrector if args.role == "corrector" else Predictor)(
        cfg, model=Model.PLANAR)
    pred = None
    if args.role == "corrector":
        pred = Predictor(cfg, model=Model.PLANAR)
    t0 = time.perf_counter()
    rss_start = rss_kib()
    for sub in [planner] + ([pred] if pred is not None else []):
        if args.warm_up == "node":
            warm_up(sub, args.max_players)
        elif args.warm_up == "sqp-only":
            ego0 = Observation(id="ego", position=np.zeros(2), velocity=np.array([0.0, 5.0]))
            for n in range(args.max_players + 1):
                warm_tick(sub, ego0, n, 0, source=Predictor(cfg, model=Model.PLANAR))
    warm_s = time.perf_counter() - t0
    traffic = Traffic(args.agents)
    # the probe's own first uses (np.median pages in ~1 MB of NumPy code, json, /proc
    # reads) happen before the first sample, so they are not counted as the planner's
    json.dumps({"median": float(np.median([0.0, 1.0])), **mallinfo(), "rss": rss_kib()})
    if args.tracemalloc:
        tracemalloc.start(10)
    gc.collect()
    keys = set(planner.cache._items)
    ipopt_seen = dict(counters.ipopt)
    newton_seen = counters.newton
    snap = tracemalloc.take_snapshot() if args.tracemalloc else None
    samples: list[dict[str, Any]] = []
    first = {"tick": 0, "rss": rss_kib(), **mallinfo(), "warm_up_s": warm_s,
             "rss_before_warm_up": rss_start, "cache": len(planner.cache)}
    print(json.dumps(first), file=sys.stderr)
    stamp0 = 1.7e9
    fallbacks = 0
    solve_s: list[float] = []
    for k in range(1, args.ticks + 1):
        t = k / args.rate
        ego, others = traffic.observations(t)
        others = nearest_players(ego, others, args.max_players)
        s0 = time.perf_counter()
        if isinstance(planner, Predictor):
            res = planner.predict(stamp0 + t, ego, others)
            fallbacks += bool(res.fallback)
        else:
            assert pred is not None
            res = pred.predict(stamp0 + t, ego, others)
            dec = planner.correct(stamp0 + t, ego, others,
                                  None if res.prediction is None else
                                  type(res.prediction)(ids=res.prediction.ids, actions={},
                                                       positions=res.prediction.positions,
                                                       velocities=res.prediction.velocities,
                                                       accelerations=res.prediction
                                                       .accelerations))
            fallbacks += bool(dec.diagnostics.fallback)
        solve_s.append(time.perf_counter() - s0)
        if k % args.every:
            continue
        gc.collect()
        rss = rss_kib()
        new_keys = set(planner.cache._items) - keys
        keys |= new_keys
        new_ipopt = {pid: n - ipopt_seen.get(pid, 0) for pid, n in counters.ipopt.items()
                     if n != ipopt_seen.get(pid, 0)}
        first_ipopt = sum(1 for pid in new_ipopt if pid not in ipopt_seen)
        ipopt_seen = dict(counters.ipopt)
        row: dict[str, Any] = {
            "tick": k, "rss": rss,
            "d_rss": rss - (samples[-1]["rss_after"] if samples else first["rss"]),
            **mallinfo(), "new_problems": sorted(str(key) for key in new_keys),
            "ipopt_calls": sum(new_ipopt.values()), "ipopt_first_calls": first_ipopt,
            "newton_calls": counters.newton - newton_seen, "fallbacks": fallbacks,
            "p50_ms": 1e3 * float(np.median(solve_s)), "max_ms": 1e3 * max(solve_s)}
        newton_seen = counters.newton
        solve_s = []
        if snap is not None:
            now = tracemalloc.take_snapshot()
            diff = now.compare_to(snap, "lineno")
            row["py_heap_kib"] = sum(s.size for s in now.statistics("filename")) // 1024
            row["py_top"] = [f"{d.traceback[0].filename.rsplit('/', 1)[-1]}:"
                             f"{d.traceback[0].lineno} {d.size_diff // 1024:+d} KiB"
                             for d in diff[:3] if abs(d.size_diff) >= 16 * 1024]
            snap = now
        row["trimmed"] = malloc_trim() if args.trim else 0
        row["rss_after"] = rss_kib()
        samples.append(row)
        print(json.dumps(row), file=sys.stderr)
    if args.json:
        rss = [first["rss"]] + [s["rss"] for s in samples]
        print(json.dumps({
            "role": args.role, "ticks": args.ticks, "warm_up_s": warm_s,
            "rss_start_kib": first["rss"], "rss_end_kib": rss[-1],
            "growth_pct": 100.0 * (rss[-1] - rss[0]) / rss[0],
            "steps": [(s["tick"], s["d_rss"], s["ipopt_first_calls"], s["new_problems"])
                      for s in samples if s["d_rss"] >= 256],
            "ipopt_calls": sum(counters.ipopt.values()),
            "ipopt_rss_growth": counters.ipopt_rss,
            "problems_with_ipopt_calls": len(counters.ipopt), "cache": len(planner.cache),
            "fallbacks": fallbacks, "trimmed_kib": sum(s["trimmed"] for s in samples),
            "load": " ".join(Path("/proc/loadavg").read_text().split()[:3]),
            "p50_ms": math.nan if not samples else samples[-1]["p50_ms"]}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
