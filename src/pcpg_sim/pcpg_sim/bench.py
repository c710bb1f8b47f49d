"""``pcpg bench``: time per decision, global-optimum hit rate, best-response dynamics and
memory on seeded synthetic scenes; with ``ros``, the ROS graph's per-tick overhead.

A benchmark, not a test: it measures and reports, it asserts nothing about time.

Scenes: :mod:`pcpg_sim.bench_scenes` (seeded, one generator per size and model).

Each episode runs ``episode_ticks`` closed-loop ticks: the ego is a ``pcpg`` planner, the
others drift with a random jerk-limited acceleration (so the corrector's omega is not zero).
The first ``warmup`` decisions of a size are not timed (problem construction). For every
timed decision the predictor's game is kept, so the global-optimum reference
(:func:`~pcpg_planner.core.solver.reference_minimum`, exhaustive grid + polish) and
best-response dynamics (Algorithm 1) are computed on exactly the games the planner solved.
"""

from __future__ import annotations

import dataclasses
import gc
import math
import os
import platform
import time
import tracemalloc
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.game import FloatArray, Game, Model
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.planner import Decision, Observation, PCPGPlanner
from pcpg_planner.core.solver import (
    PotentialSolver,
    SolveResult,
    best_response_dynamics,
    reference_minimum,
)
from pcpg_planner.nodes.warmup import warm_sizes
from pcpg_sim.bench_scenes import Agent, advance, scene

__all__ = [
    "HIT_TOLERANCE",
    "RecordingSolver",
    "bench_config",
    "hit_rate",
    "is_hit",
    "machine",
    "memory_run",
    "profile",
    "reference_affordable",
    "run_bench",
    "run_size",
    "same_minimum",
    "scene",
    "source_commit",
    "summary_stats",
]

#: A decision hits the global optimum when ``F_fast <= F_ref + HIT_TOLERANCE * |F_ref|``
#: (the fast solver may beat the reference, whose grid is coarse).
HIT_TOLERANCE = 1e-6
#: Largest sizes whose exhaustive-grid reference is computed.
REFERENCE_MAX = {Model.PLANAR: 3, Model.PATH: 5}


def summary_stats(values: Sequence[float]) -> dict[str, float]:
    """Median, p90, p99 and max of ``values`` [s] (NaN for an empty list)."""
    if not values:
        return {"median_s": math.nan, "p90_s": math.nan, "p99_s": math.nan, "max_s": math.nan}
    arr = np.asarray(values, float)
    return {"median_s": float(np.median(arr)), "p90_s": float(np.percentile(arr, 90)),
            "p99_s": float(np.percentile(arr, 99)), "max_s": float(arr.max())}


def is_hit(fast: float, ref: float) -> bool:
    """Whether a fast potential value ``fast`` is the global minimum ``ref`` (relative)."""
    return bool(fast <= ref + HIT_TOLERANCE * abs(ref))


def hit_rate(pairs: Sequence[tuple[float, float]]) -> float:
    """Fraction of ``(fast, ref)`` pairs that are hits (NaN for none)."""
    if not pairs:
        return math.nan
    return sum(is_hit(f, r) for f, r in pairs) / len(pairs)


def reference_affordable(model: Model, n: int) -> bool:
    return n <= REFERENCE_MAX[model]


def machine() -> dict[str, Any]:
    """What the figures were measured on."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        load = os.getloadavg()[0]
    except OSError:
        load = math.nan
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "platform": platform.platform(), "load_1min": load}


def source_commit() -> str:
    """The git commit of the code measured (``+dirty`` with uncommitted changes; "" when
    it is not a git checkout), for the record of a benchmark run."""
    import subprocess

    here = os.path.dirname(os.path.abspath(__file__))
    try:
        head = subprocess.run(["git", "-C", here, "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, timeout=10, check=True)
        dirty = subprocess.run(["git", "-C", here, "status", "--porcelain", "--", "."],
                               capture_output=True, text=True, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return ""
    return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


def rss_bytes() -> int:
    """Resident set size of this process [bytes] (0 where /proc is missing)."""
    try:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):
        return 0


class RecordingSolver:
    """A potential solver of either path (``inner``) that keeps the last game it solved
    (for the global-optimum reference); every other attribute is the inner solver's."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.last_game: Game | None = None
        self.last_warm_start: FloatArray | None = None

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def solve(self, game: Game, warm_start: FloatArray | None = None,
              deadline: float | None = None) -> SolveResult:
        self.last_game, self.last_warm_start = game, warm_start
        return self.inner.solve(game, warm_start, deadline)  # type: ignore[no-any-return]


@dataclasses.dataclass
class _Sample:
    predictor: float
    corrector: float
    iterations: int
    potential: float
    game: Game | None
    fallback: bool = False  #: the planner's safe fallback command was used
    budget_exceeded: bool = False
    cpu: float = math.nan  #: CPU time of the whole step (this process) [s]
    #: wall time of the whole step [s]: ``predictor + corrector`` leaves out the step's
    #: inputs, the corrector's game and a+, the monitor and the result objects
    wall: float = math.nan
    #: CPU time of the whole predictor and corrector stages of the step [s]
    predictor_cpu: float = math.nan
    corrector_cpu: float = math.nan
    #: the reference planner's figures of the same tick (see :func:`_decisions`)
    ref: _Sample | None = None
    solver_path: str = "reference"  #: the path of the planner that decided
    #: the reference solver's minimum of this tick's very game and warm start (compare)
    same_game_reference: float = math.nan


#: The benchmark's planner budget [s]: the watchdog's (a decision's work never depends
#: on it); large, so ``budget_exceeded`` counts only decisions slower than 10 s.
BENCH_TIME_BUDGET = 10.0


def bench_config() -> PlannerConfig:
    """The default planner configuration with :data:`BENCH_TIME_BUDGET`."""
    return dataclasses.replace(PlannerConfig(), time_budget=BENCH_TIME_BUDGET)


class _StageClock:
    """The CPU time (``time.process_time``) of the last call of a planner's predictor and
    corrector stages, read by wrapping the two stages' entry points on that planner."""

    def __init__(self, planner: PCPGPlanner) -> None:
        self.cpu = {"predict": math.nan, "correct": math.nan}
        for stage, name in ((planner.predictor, "predict"), (planner.corrector, "correct")):
            setattr(stage, name, self._timed(getattr(stage, name), name))

    def _timed(self, call: Callable[..., Any], name: str) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            cpu0 = time.process_time()
            try:
                return call(*args, **kwargs)
            finally:
                self.cpu[name] = time.process_time() - cpu0
        return timed


def _sample(dec: Decision, cpu: float, game: Game | None, path: str,
            clock: _StageClock, wall: float) -> _Sample:
    d = dec.diagnostics
    return _Sample(d.predictor_time, d.corrector_time, d.iterations, d.potential, game,
                   fallback=bool(d.fallback), budget_exceeded=d.budget_exceeded, cpu=cpu,
                   wall=wall,
                   solver_path=path, predictor_cpu=clock.cpu["predict"],
                   corrector_cpu=clock.cpu["correct"])


@dataclasses.dataclass
class _Tick:
    """One tick of the driving planner, kept for the reference planner's pass."""
    fresh: bool  #: the first tick of an episode (the planners are reset before it)
    t: float
    obs: list[Observation]
    sample: _Sample | None  #: the timed sample it belongs to (None: warm-up or not stored)
    game: Game | None
    warm_start: FloatArray | None


def _decisions(n: int, model: Model, count: int, *, warmup: int, seed: int,
               episode_ticks: int, config: PlannerConfig, keep_games: bool,
               on_tick: Callable[[int], None] | None = None,
               cache: ProblemCache | None = None, store: bool = True,
               options: SolverOptions | None = None, compare: bool = False,
               interleave: bool = False, prebuild: bool = True) -> list[_Sample]:
    """``count`` closed-loop decisions after ``warmup``; with ``store=False`` nothing is
    kept (the memory run must not measure its own list of samples).

    ``options`` choose the planner's solver path (default: the reference). With
    ``compare``, a second planner on the reference path decides every tick too, on the
    same observations (it is not driving: the scene follows the first planner's
    commands), and its figures are the samples' ``ref``; and the reference potential
    solver solves the first planner's very game of each tick from the same warm start
    (``same_game_reference``: the two planners' own games differ once their answers
    have, through the warm start and the K2 box).

    The two planners are timed in blocks by default: the driving planner's whole run
    first (its ticks kept), then the reference planner's over the same ticks, resets
    and warm-up, then the same-game solves; a node runs one path alone, so each path is
    timed with only its own code and data in the caches. ``interleave`` times them
    alternately, tick by tick, as before (each path's call then follows the other's).
    The outputs are the same either way; only the times differ.

    ``prebuild`` first builds and solves the predictor's problems of this game size on
    every solver path (:func:`~pcpg_planner.nodes.warmup.warm_sizes`, into the problem
    cache both planners share), as a node does at start for every size up to its
    player cap; without it a path's first fallback to SQP builds the problem inside a
    timed decision (5.7 s of CPU at N = 50 planar), or inside the other path's ticks
    when they are interleaved."""
    rng = np.random.default_rng([seed, n, 0 if model is Model.PLANAR else 1])
    opts = options if options is not None else SolverOptions()
    cache = cache if cache is not None else ProblemCache(config.max_iter, opts)
    planner = PCPGPlanner(config, method="pcpg", model=model, cache=cache, options=opts)
    solver = RecordingSolver(planner.solver)
    planner.solver = solver
    clock = _StageClock(planner)
    if prebuild:  # as a node does at start for its capped sizes (nodes/warmup.py)
        warm_sizes(planner.predictor, [n - 1])
    reference = (PCPGPlanner(config, method="pcpg", model=model, cache=cache,
                             options=SolverOptions()) if compare else None)
    ref_clock = _StageClock(reference) if reference is not None else None
    same_game = PotentialSolver(config, cache) if compare else None
    out: list[_Sample] = []
    ticks: list[_Tick] = []
    done = 0
    agents: list[Agent] = []
    tick = episode_ticks
    while done < warmup + count:
        fresh = tick >= episode_ticks
        if fresh:
            agents, tick = scene(rng, n, model), 0
            planner.reset()
        obs = [a.observation() for a in agents]
        cpu0, wall0 = time.process_time(), time.perf_counter()
        dec = planner.step(tick * config.dt, obs[0], obs[1:])
        cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
        sample = None
        if done >= warmup and store:
            sample = _sample(dec, cpu, solver.last_game if keep_games else None,
                             planner.options.path, clock, wall)
            out.append(sample)
        if reference is not None and ref_clock is not None:
            keep = sample is not None and not math.isnan(dec.diagnostics.potential)
            warm = solver.last_warm_start
            ticks.append(_Tick(fresh, tick * config.dt, obs, sample,
                               solver.last_game if keep else None,
                               None if warm is None or not keep else np.array(warm)))
            if interleave:
                _reference_pass(reference, ref_clock, ticks[-1:], same_game)
                ticks.clear()
        done += 1
        if on_tick is not None:
            on_tick(done)
        advance(agents, dec.command, rng, model, config.dt, config.accel_max)
        tick += 1
    if reference is not None and ref_clock is not None and ticks:
        _reference_pass(reference, ref_clock, ticks, same_game)
    return out


def _reference_pass(reference: PCPGPlanner, clock: _StageClock, ticks: Sequence[_Tick],
                    same_game: PotentialSolver | None) -> None:
    """The reference planner over ``ticks`` (timed into each sample's ``ref``), then the
    reference solver on each kept tick's very game and warm start."""
    for tk in ticks:
        if tk.fresh:
            reference.reset()
        cpu0, wall0 = time.process_time(), time.perf_counter()
        ref = reference.step(tk.t, tk.obs[0], tk.obs[1:])
        cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
        if tk.sample is not None:
            tk.sample.ref = _sample(ref, cpu, None, reference.options.path, clock, wall)
    if same_game is not None:
        for tk in ticks:
            if tk.sample is not None and tk.game is not None:
                tk.sample.same_game_reference = same_game.solve(tk.game, tk.warm_start).value


def _timings(samples: Sequence[_Sample]) -> dict[str, Any]:
    return {
        "total": summary_stats([s.predictor + s.corrector for s in samples]),
        "predictor": summary_stats([s.predictor for s in samples]),
        "corrector": summary_stats([s.corrector for s in samples]),
        # wall time of the whole planner.step (total is the two stages' timed parts)
        "step": summary_stats([s.wall for s in samples]),
        # CPU time of the whole step (process time, so other processes' load inflates it
        # far less than the wall times above; BLAS is single-threaded, core/blas.py)
        "step_cpu": summary_stats([s.cpu for s in samples]),
        # CPU time of each whole stage (the wall times above are the solves': the
        # corrector's starts after its inputs and game are built)
        "predictor_cpu": summary_stats([s.predictor_cpu for s in samples]),
        "corrector_cpu": summary_stats([s.corrector_cpu for s in samples]),
        "iterations_avg": float(np.mean([s.iterations for s in samples])),
        "fallbacks": sum(s.fallback for s in samples),
        "budget_exceeded": sum(s.budget_exceeded for s in samples),
    }


def same_minimum(a: float, b: float) -> bool:
    """Whether two potential values are the same minimum (within :data:`HIT_TOLERANCE`
    relative; two failed decisions, NaN, count as the same)."""
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= HIT_TOLERANCE * max(abs(a), abs(b))


def _comparison(samples: Sequence[_Sample]) -> dict[str, Any]:
    """The reference planner's figures of the same ticks, the speed-ups (reference median
    over this path's median) and the rate of ticks where both found the same minimum."""
    refs = [s.ref for s in samples if s.ref is not None]
    out: dict[str, Any] = {"reference": _timings(refs)}
    mine = _timings(samples)
    for part in ("total", "predictor", "corrector", "step"):
        ref_med, med = out["reference"][part]["median_s"], mine[part]["median_s"]
        key = "speedup" if part == "total" else f"speedup_{part}"
        out[key] = ref_med / med if med > 0 else math.nan
    # CPU time of the whole step: on a loaded machine the wall-time ratio mixes in the
    # other processes' share of the cores
    for part, key in (("step_cpu", "speedup_cpu"), ("predictor_cpu", "speedup_cpu_predictor"),
                      ("corrector_cpu", "speedup_cpu_corrector")):
        ref_cpu, cpu = out["reference"][part]["median_s"], mine[part]["median_s"]
        out[key] = ref_cpu / cpu if cpu > 0 else math.nan
    same = [(s.potential, s.same_game_reference) for s in samples
            if not math.isnan(s.same_game_reference)]
    out["same_minimum_rate"] = (sum(same_minimum(a, b) for a, b in same) / len(same)
                                if same else math.nan)
    out["same_minimum_games"] = len(same)
    # where they differ, the share of those games where this path found the lower F
    lower = [a < b for a, b in same if not same_minimum(a, b)]
    out["lower_when_different"] = sum(lower) / len(lower) if lower else math.nan
    # the two planners' own potentials of each tick (their games drift apart)
    out["same_potential_rate_own_games"] = (
        sum(same_minimum(s.potential, s.ref.potential) for s in samples
            if s.ref is not None) / len(refs) if refs else math.nan)
    return out


def run_size(n: int, model: Model, *, decisions: int = 200, warmup: int = 20, seed: int = 0,
             episode_ticks: int = 20, config: PlannerConfig | None = None,
             reference: bool | None = None, br_decisions: int = 50,
             br_budget: float = 30.0, path: str = "reference",
             compare: bool | None = None, interleave: bool = False) -> dict[str, Any]:
    """Figures of one size and model (see :func:`run_bench` for the keys).

    ``path`` is the planner's solver path; ``compare`` (default: when the path is not the
    reference) also runs the reference planner on the same ticks (:func:`_comparison`),
    timed in blocks or, with ``interleave``, tick by tick (:func:`_decisions`).
    Best-response dynamics runs on up to ``br_decisions`` of the timed games, evenly
    spaced, and stops taking new games after ``br_budget`` s (at least one game)."""
    cfg = config or bench_config()
    if reference is None:
        reference = reference_affordable(model, n)
    if compare is None:
        compare = path != "reference"
    load = machine()["load_1min"]
    samples = _decisions(n, model, decisions, warmup=warmup, seed=seed,
                         episode_ticks=episode_ticks, config=cfg, keep_games=True,
                         options=SolverOptions(path=path), compare=compare,
                         interleave=interleave)
    out: dict[str, Any] = {"model": model.value, "solver_path": path,
                           "decisions": len(samples), **_timings(samples),
                           "global_hit_rate": None, "reference_decisions": 0,
                           "load_1min": load}
    if compare:
        out.update(_comparison(samples))
    solver = PotentialSolver(cfg)
    games = [s.game for s in samples if s.game is not None]
    if reference and games:
        pairs: list[tuple[float, float]] = []
        ref_pairs: list[tuple[float, float]] = []
        for s in samples:
            if s.game is None:
                continue
            _, ref = reference_minimum(s.game, solver, points=11 if s.game.n_actions <= 4 else 7)
            pairs.append((s.potential, ref))
            if compare and not math.isnan(s.same_game_reference):
                ref_pairs.append((s.same_game_reference, ref))
        out["global_hit_rate"] = hit_rate(pairs)
        if compare:  # the reference solver on the same games
            out["reference"]["global_hit_rate"] = hit_rate(ref_pairs)
        out["reference_decisions"] = len(pairs)
        out["misses"] = [{"fast": f, "reference": r} for f, r in pairs if not is_hit(f, r)][:5]
    # best-response dynamics and the potential solver on the same games, timed alike
    step = max(1, len(games) // max(1, br_decisions))
    picked = games[::step][:br_decisions]
    br_t, br_opt, pot_t, br_conv = [], [], [], 0
    br_start = time.perf_counter()
    for g in picked:
        if br_t and time.perf_counter() - br_start > br_budget:
            break
        t0 = time.perf_counter()
        solver.solve(g)
        pot_t.append(time.perf_counter() - t0)
        br = best_response_dynamics(g, solver)
        br_t.append(br.solve_time)
        br_opt.append(br.optimizations)
        br_conv += int(br.converged)
    br_med = float(np.median(br_t)) if br_t else math.nan
    pot_med = float(np.median(pot_t)) if pot_t else math.nan
    out["best_response"] = {"median_s": br_med,
                            "optimizations_avg": float(np.mean(br_opt)) if br_opt else math.nan,
                            "converged": br_conv, "games": len(br_t)}
    out["potential_same_games"] = {"median_s": pot_med}
    out["br_to_potential_ratio"] = br_med / pot_med if pot_med > 0 else math.nan
    return out


def profile(n: int, model: Model, *, decisions: int = 200, seed: int = 0, top: int = 25,
            config: PlannerConfig | None = None, path: str = "reference"
            ) -> list[dict[str, Any]]:
    """cProfile of ``decisions`` closed-loop decisions on the solver ``path`` (after a
    20-decision warm-up): the ``top`` functions by cumulative time, CPU-timed
    (``time.process_time``) so other load on the machine distorts it less. Profiling
    itself slows small calls down."""
    import cProfile
    import pstats

    cfg = config or bench_config()
    opts = SolverOptions(path=path)
    cache = ProblemCache(cfg.max_iter, opts)  # built during the warm-up, not profiled
    _decisions(n, model, 1, warmup=20, seed=seed, episode_ticks=20, config=cfg,
               keep_games=False, cache=cache, options=opts)
    prof = cProfile.Profile(time.process_time)
    prof.enable()
    _decisions(n, model, decisions, warmup=0, seed=seed + 1, episode_ticks=20, config=cfg,
               keep_games=False, cache=cache, options=opts)
    prof.disable()
    stats = pstats.Stats(prof)
    rows = []
    for (where_file, line, name), (_cc, calls, own, cum, _callers) in stats.stats.items():  # type: ignore[attr-defined]
        where = f"{os.path.basename(where_file)}:{line}" if line else where_file
        rows.append({"function": f"{where}({name})", "calls": calls,
                     "cumulative_s": cum, "own_s": own,
                     "cumulative_per_decision_ms": 1e3 * cum / decisions})
    rows.sort(key=lambda r: -r["cumulative_s"])
    return rows[:top]


def memory_run(decisions: int, *, seed: int = 0, config: PlannerConfig | None = None,
               use_tracemalloc: bool = False, checkpoints: int = 10) -> dict[str, Any]:
    """Steady-state memory of a long 2-agent planar run: RSS (and, optionally, traced
    Python allocations) at evenly spaced checkpoints after the first tenth."""
    cfg = config or bench_config()
    marks = sorted({max(1, decisions * k // checkpoints) for k in range(1, checkpoints + 1)})
    rss: list[int] = []
    traced: list[int] = []

    def on_tick(done: int) -> None:
        if done in marks:
            gc.collect()
            rss.append(rss_bytes())
            if use_tracemalloc:
                traced.append(tracemalloc.get_traced_memory()[0])

    if use_tracemalloc:
        tracemalloc.start()
    try:
        _decisions(2, Model.PLANAR, decisions, warmup=0, seed=seed, episode_ticks=20,
                   config=cfg, keep_games=False, on_tick=on_tick, store=False)
    finally:
        if use_tracemalloc:
            tracemalloc.stop()
    out: dict[str, Any] = {"decisions": decisions, "rss_bytes": rss,
                           "rss_growth_bytes": (rss[-1] - rss[0]) if len(rss) > 1 else 0}
    if use_tracemalloc:
        out["traced_bytes"] = traced
        out["traced_growth_bytes"] = (traced[-1] - traced[0]) if len(traced) > 1 else 0
    return out


def run_bench(agents: Sequence[int] = (2, 3, 5, 10, 20), *, decisions: int = 200,
              warmup: int = 20, seed: int = 0, models: Sequence[Model] = (Model.PLANAR,
                                                                        Model.PATH),
              br_decisions: int = 50, memory_decisions: int | None = None,
              use_tracemalloc: bool = False, ros: bool = False, ros_runs: int = 3,
              ros_executors: Sequence[str] = ("lean",),
              progress: Callable[[str], None] | None = None,
              path: str = "kernel", interleave: bool = False) -> dict[str, Any]:
    """The whole benchmark as a JSON-ready dict.

    ``sizes[str(N)]`` holds the planar figures (``total``, ``predictor``, ``corrector``
    with ``median_s``, ``p90_s``, ``p99_s``, ``max_s``; ``iterations_avg``;
    ``global_hit_rate`` (None where the reference is not computed); ``best_response``
    with ``median_s`` and ``optimizations_avg``; ``br_to_potential_ratio``) and, under
    ``"path"``, the same figures for path agents. The figures are of the solver ``path``
    (``solver_path``); for a path other than the reference, ``reference`` holds the
    reference planner's ``total``, ``predictor``, ``corrector`` and ``step_cpu`` on the
    same ticks, ``speedup`` (and ``speedup_predictor``, ``speedup_corrector``) the
    reference median over this path's (``speedup_step``: of the whole step's wall time,
    ``step``, where ``total`` is the two stages' timed parts; ``speedup_cpu``: of the
    step's CPU time;
    ``speedup_cpu_predictor``, ``speedup_cpu_corrector``: of each whole stage's,
    ``predictor_cpu`` and ``corrector_cpu``; ``reference.global_hit_rate``: the reference
    solver's on the same games), and
    ``same_minimum_rate`` the fraction of ticks
    whose very game (and warm start) the reference solver minimises to the same potential
    within 1e-6 relative (``same_minimum_games`` of them; ``lower_when_different``: the
    share of the others where this path's is lower; ``same_potential_rate_own_games``:
    the same rate for the two planners' own games, which drift apart). ``timing`` says
    how the two paths were timed: ``"blocks"`` (each path's run of a size whole, the
    default) or ``"interleaved"`` (tick by tick, ``interleave``).
    """
    out: dict[str, Any] = {"machine": machine(), "decisions_per_size": decisions,
                           "warmup": warmup, "seed": seed, "solver_path": path,
                           "timing": "interleaved" if interleave else "blocks",
                           "commit": source_commit(),
                           "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                           "sizes": {}}
    if path == "kernel":
        from pcpg_planner.core.kernel import warm_up

        if progress:
            progress("kernel warm-up (compiles on the first run, then loads the cache)")
        out["kernel_warm_up_s"] = warm_up()
    for n in agents:
        entry: dict[str, Any] = {}
        for model in models:
            if progress:
                progress(f"size {n} {model.value}")
            fig = run_size(n, model, decisions=decisions, warmup=warmup, seed=seed,
                           br_decisions=br_decisions, path=path, interleave=interleave)
            if model is models[0]:
                entry.update(fig)
            else:
                entry[model.value] = fig
        out["sizes"][str(n)] = entry
    mem_n = decisions if memory_decisions is None else memory_decisions
    if mem_n > 0:
        if progress:
            progress(f"memory ({mem_n} decisions)")
        out["memory"] = memory_run(mem_n, seed=seed, use_tracemalloc=use_tracemalloc)
    if ros:
        if progress:
            progress("ros")
        from .bench_ros import run_ros_bench

        out["ros"] = run_ros_bench(runs=ros_runs, executors=ros_executors)
    out["machine"]["load_1min_end"] = machine()["load_1min"]
    out["ended_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    return out
