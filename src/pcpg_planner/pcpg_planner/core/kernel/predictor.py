"""Algorithm 2 on the compiled kernel: the same candidate screen, choice of starts, skip
rule and unilateral (Nash) screen as :class:`~pcpg_planner.core.solver.PotentialSolver`,
with every local solve by the compiled projected Newton method.

What differs from the reference path, and why:

* Nothing in the local solver. Both refine by the projected Newton method at every size
  (the reference above ``SolverOptions.newton_min_vars`` variables, by default 0; with
  12 it used CasADi's SQP below, which ended in other minima than this Newton method in
  2% of the bench's 5-agent planar games), both capped at ``min(max_iter,
  SolverOptions.newton_max_iter)`` iterations, and both count a solve that reaches the
  cap as converged when its projected gradient is within 1e-6 of its scale: near a
  minimum the two F's part in their last bits, so one method's Armijo test can refuse
  the last Newton step the other takes (a stall at the rounding floor), and a solve
  handed to CasADi from its start ends in another minimum. With both, the two reach
  the same minimum in 60 of 60 bench games at N = 50 planar (docs/performance.md,
  "Same minimum"; `pcpg bench` reports ``same_minimum_rate``).
* A Newton solve that does not converge is handed to the reference local problem
  (CasADi SQP, then IPOPT), as the reference hands its own failed Newton solves to IPOPT.
* No wall clock: the work is bounded by the counts of the configuration (seeds, starts,
  iterations, two Nash rounds), so ``budget_exceeded`` is always False and the same
  game gives the same answer at any load.
"""

from __future__ import annotations

import functools
import time
from typing import Any

import numpy as np

from ..config import PlannerConfig
from ..game import FloatArray, Game, Model
from ..nlp import ProblemCache
from ..options import SolverOptions
from ..solver import SolveResult, _glob, _seed_table
from .jit import njit, require
from .potential import (
    GameArrays,
    arrays_of,
    box_newton,
    potential_batch,
    potential_one,
    self_quad,
    unilateral_best,
)

__all__ = ["KernelPotentialSolver"]

#: The kernel Newton method's stopping tolerance on the projected gradient (relative),
#: as :func:`~pcpg_planner.core.newton.box_newton`'s default.
NEWTON_TOL = 1e-9


@njit
def _candidates(pos: FloatArray, heading: FloatArray, start: np.ndarray, path: np.ndarray,
                amax: float, warm: FloatArray, use_warm: bool, table: FloatArray,
                lo: FloatArray, hi: FloatArray) -> FloatArray:
    """The screened starts, in the reference's order (:meth:`PotentialSolver.candidates`):
    the warm start, zero, all-brake, the lateral splits of the ``2 N`` closest planar
    pairs (each passing on either side), then the seed table's points of the box."""
    n = start.size
    na = lo.size
    planar = np.empty(n, dtype=np.int64)
    n_pl = 0
    for i in range(n):
        if not path[i]:
            planar[n_pl] = i
            n_pl += 1
    n_pairs = n_pl * (n_pl - 1) // 2
    pi = np.empty(n_pairs, dtype=np.int64)
    pj = np.empty(n_pairs, dtype=np.int64)
    gap = np.empty(n_pairs)
    q = 0
    for a in range(n_pl):
        for b in range(a + 1, n_pl):
            i, j = planar[a], planar[b]
            pi[q], pj[q] = i, j
            gap[q] = np.hypot(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1])
            q += 1
    cap = 2 * n
    keep = np.argsort(gap, kind="mergesort")[:cap] if n_pairs > cap else np.arange(n_pairs)
    n_split = 0
    for q in keep:
        if gap[q] >= 1e-9:
            n_split += 1
    rows = (1 if use_warm else 0) + 2 + 2 * n_split + table.shape[0]
    out = np.zeros((rows, na))
    r = 0
    if use_warm:
        out[r] = warm
        r += 1
    r += 1  # zero
    for i in range(n):
        s = start[i]
        if path[i]:
            out[r, s] = -amax
        else:
            out[r, s] = -amax * heading[i, 0]
            out[r, s + 1] = -amax * heading[i, 1]
    r += 1
    for q in keep:
        dist = gap[q]
        if dist < 1e-9:
            continue
        i, j = pi[q], pj[q]
        px = -(pos[j, 1] - pos[i, 1]) / dist
        py = (pos[j, 0] - pos[i, 0]) / dist
        for sign in (1.0, -1.0):
            out[r, start[i]] = sign * amax * px
            out[r, start[i] + 1] = sign * amax * py
            out[r, start[j]] = -sign * amax * px
            out[r, start[j] + 1] = -sign * amax * py
            r += 1
    for m in range(table.shape[0]):
        for k in range(na):
            out[r, k] = lo[k] + table[m, k] * (hi[k] - lo[k])
        r += 1
    for m in range(rows):
        for k in range(na):
            out[m, k] = min(max(out[m, k], lo[k]), hi[k])
    return out


@njit
def _starts(cand: FloatArray, order: np.ndarray, count: int, spread: float) -> np.ndarray:
    """Indices of the best ``count`` candidates that are farther than ``spread`` (inf
    norm) from every one chosen before them."""
    chosen = np.empty(count, dtype=np.int64)
    n = 0
    for idx in order:
        far = True
        for c in range(n):
            dmax = 0.0
            for k in range(cand.shape[1]):
                dmax = max(dmax, abs(cand[idx, k] - cand[chosen[c], k]))
            if dmax <= spread:
                far = False
                break
        if far:
            chosen[n] = idx
            n += 1
        if n >= count:
            break
    return chosen[:n]


@njit
def _nash(g: GameArrays, x: FloatArray, fx: float, lo: FloatArray, hi: FloatArray,
          points: int) -> tuple[bool, FloatArray]:
    """:meth:`KernelPotentialSolver._unilateral` compiled: ``(found, start)``."""
    if points < 2:
        return False, x
    val, agent, o0, o1 = unilateral_best(x, fx, g, lo, hi, points)
    if agent >= 0 and val < fx - 1e-9 * max(1.0, abs(fx)):
        out = x.copy()
        s = g.start[agent]
        out[s] = o0
        if not g.path[agent]:
            out[s + 1] = o1
        return True, out
    return False, x


@njit
def _minimise(cand: FloatArray, g: GameArrays, lo: FloatArray, hi: FloatArray,
              local_solves: int, max_iter: int, points: int, fast_path: bool,
              skip_factor: float, skip_abs: float
              ) -> tuple[int, FloatArray, float, bool, int, int]:
    """Algorithm 2 after the candidate screen in one compiled call, step for step
    :meth:`KernelPotentialSolver.solve`'s loop: ``(status, x, F, success, iterations,
    local solves)``; ``status`` 1: a Newton solve did not converge (the caller then runs
    the Python loop, which hands it to the reference's CasADi problem)."""
    values = potential_batch(cand, g)
    order = np.argsort(values, kind="mergesort")
    spread = 0.0
    for k in range(lo.size):
        spread = max(spread, hi[k] - lo[k])
    chosen = _starts(cand, order, local_solves, 0.25 * spread)
    best_x = cand[order[0]].copy()
    best_f = float(values[order[0]])
    f_first = best_f
    iters = solves = rounds = 0
    success = False
    have_gain = False
    first_gain = 0.0
    n_queue = chosen.size
    q = 0
    nash_x = best_x
    while q < n_queue or (rounds < 2 and solves):
        if q >= n_queue:
            rounds += 1
            found, nash_x = _nash(g, best_x, best_f, lo, hi, points)
            if not found:
                break
            x0 = nash_x
            f0 = np.nan
            optional = False
            n_queue += 1
        else:
            x0 = cand[chosen[q]]
            f0 = float(values[chosen[q]])
            optional = q > 0
        q += 1
        if fast_path and have_gain and success and optional \
                and f0 - best_f > (skip_factor * first_gain
                                   + skip_abs * max(1.0, abs(best_f))):
            continue
        x, f, ok, it = box_newton(x0, lo, hi, g, max_iter, NEWTON_TOL)
        solves += 1
        iters += it
        if not ok:
            return 1, best_x, best_f, success, iters, solves
        if not have_gain:
            first_gain = max(0.0, f_first - f)
            have_gain = True
        if f <= best_f + 1e-12:
            best_x, best_f, success = x, float(f), True
        elif not success:
            success = f <= best_f + 1e-9
    return 0, best_x, best_f, success, iters, solves


@njit
def _solve_fused(par: FloatArray, cpos: FloatArray, cvel: FloatArray, pos0: FloatArray,
                 start: np.ndarray, path: np.ndarray, dd2: float, delta: float,
                 amax: float, warm: FloatArray, use_warm: bool, table: FloatArray,
                 lo: FloatArray, hi: FloatArray, local_solves: int, max_iter: int,
                 points: int, fast_path: bool, skip_factor: float, skip_abs: float
                 ) -> tuple[int, FloatArray, float, bool, int, int]:
    """:func:`arrays_of`, :func:`_candidates` and :func:`_minimise` in one compiled call,
    from the game's parameter rows and rollout constants (the same values as the three
    calls from Python: the same functions on the same numbers)."""
    n = par.shape[0]
    u = np.ascontiguousarray(par[:, 4:6])
    nrm = np.empty((n, 2))
    for i in range(n):
        nrm[i, 0] = -u[i, 1]
        nrm[i, 1] = u[i, 0]
    g = GameArrays(start, path, u, nrm, np.ascontiguousarray(par[:, 9]),
                   self_quad(par, cpos, cvel, pos0), cpos, pos0, dd2, delta)
    cand = _candidates(np.ascontiguousarray(par[:, 0:2]), u, start, path, amax, warm,
                       use_warm, table, lo, hi)
    return _minimise(cand, g, lo, hi, local_solves, max_iter, points, fast_path,
                     skip_factor, skip_abs)


@functools.lru_cache(maxsize=64)
def _structure(models: tuple[Model, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Each agent's first action component and whether it moves on its path, per game
    structure (read-only), as :func:`arrays_of` computes them."""
    start = np.cumsum((0, *(m.dim for m in models[:-1]))).astype(np.int64)
    path = np.array([m is Model.PATH for m in models], dtype=np.bool_)
    for arr in (start, path):
        arr.setflags(write=False)
    return start, path


class KernelPotentialSolver:
    """Algorithm 2 with the compiled kernel; the interface of :class:`PotentialSolver`
    (``solve(game, warm_start)`` returns a :class:`SolveResult`). Of ``options`` it reads
    the fast path and its skip rule, and passes them on to a reference fallback solve."""

    def __init__(self, config: PlannerConfig, cache: ProblemCache | None = None,
                 options: SolverOptions | None = None) -> None:
        require()
        self.config = config
        self.options = options if options is not None else SolverOptions()
        self.cache = cache if cache is not None else ProblemCache(config.max_iter,
                                                                   self.options)
        #: run the minimisation after the candidate screen in one compiled call
        self.fused = True
        #: per game structure, the fused call's arguments fixed by the structure, the
        #: configuration and the options (with the config and options they are of)
        self._fixed: dict[tuple[Model, ...], tuple[Any, ...]] = {}

    def candidates(self, game: Game, warm_start: FloatArray | None,
                   g: GameArrays | None = None) -> FloatArray:
        """The screened starts (:func:`_candidates`); ``g`` is ``arrays_of(game)`` if known."""
        cfg = self.config
        use_warm = warm_start is not None and np.shape(warm_start) == (game.n_actions,)
        warm = (np.asarray(warm_start, float) if use_warm else np.zeros(game.n_actions))
        g = arrays_of(game) if g is None else g
        table = _seed_table(game.n_actions, cfg.seeds)
        return _candidates(np.ascontiguousarray(game.params[:, 0:2]), g.u, g.start, g.path,
                           float(cfg.accel_max), warm, use_warm, table,
                           np.ascontiguousarray(game.lower, dtype=float),
                           np.ascontiguousarray(game.upper, dtype=float))

    def solve(self, game: Game, warm_start: FloatArray | None = None,
              deadline: float | None = None) -> SolveResult:
        """Minimise the potential of ``game`` (``deadline`` is ignored: fixed work).
        With :attr:`fused` (the default) everything after the candidate screen runs in
        one compiled call (:func:`_minimise`) unless a Newton solve fails; without, the
        loop below runs compiled call by compiled call (the same answer bit for bit:
        the tests' check of the fused call)."""
        del deadline
        t0 = time.perf_counter()
        cfg, opts = self.config, self.options
        lo = np.ascontiguousarray(game.lower, dtype=float)
        hi = np.ascontiguousarray(game.upper, dtype=float)
        if self.fused:  # all of it in one compiled call, unless a Newton solve fails
            na = game.n_actions
            use_warm = warm_start is not None and (
                warm_start.shape if isinstance(warm_start, np.ndarray)
                else np.shape(warm_start)) == (na,)
            warm = (np.asarray(warm_start, float) if use_warm else np.zeros(na))
            fixed = self._fixed.get(game.models)
            if fixed is None or fixed[0] is not cfg or fixed[1] is not opts:
                start, path = _structure(game.models)
                fixed = self._fixed[game.models] = (
                    cfg, opts, start, path, float(cfg.accel_max), _seed_table(na, cfg.seeds),
                    cfg.local_solves, min(cfg.max_iter, opts.newton_max_iter),
                    cfg.nash_screen_points, opts.potential_fast_path,
                    opts.potential_skip_factor, opts.potential_skip_abs)
            roll = game._roll
            status, x, f, success, iters, solves = _solve_fused(
                game.params, roll.cpos, roll.cvel, roll.pos0, fixed[2], fixed[3],
                float(game.comfort_distance**2), float(game.delta), fixed[4], warm,
                use_warm, fixed[5], lo, hi, fixed[6], fixed[7], fixed[8], fixed[9],
                fixed[10], fixed[11])
            if status == 0:
                return SolveResult(actions=x, value=f, success=success, iterations=iters,
                                   local_solves=solves, fallback_used=False,
                                   budget_exceeded=False,
                                   solve_time=time.perf_counter() - t0)
        g = arrays_of(game)
        cand = self.candidates(game, warm_start, g)
        values = potential_batch(cand, g)
        order = np.argsort(values, kind="stable")
        spread = 0.25 * float(np.max(hi - lo))
        chosen = _starts(cand, order, cfg.local_solves, spread)
        best_x = cand[order[0]].copy()
        best_f = float(values[order[0]])
        iters = solves = rounds = 0
        success = fallback = False
        first_gain: float | None = None
        # (start, screened F or None for a Nash-screen improvement, optional)
        queue = [(cand[k], float(values[k]), n > 0) for n, k in enumerate(chosen)]
        while queue or (rounds < 2 and solves):
            if not queue:
                rounds += 1
                better = self._unilateral(g, best_x, best_f, lo, hi)
                if better is None:
                    break
                queue.append((better, float("nan"), False))
            x0, f0, optional = queue.pop(0)
            if opts.potential_fast_path and first_gain is not None and success and optional \
                    and f0 - best_f > (opts.potential_skip_factor * first_gain
                                       + opts.potential_skip_abs * max(1.0, abs(best_f))):
                continue
            x, f, ok, it = box_newton(x0, lo, hi, g,
                                      min(cfg.max_iter, opts.newton_max_iter), NEWTON_TOL)
            solves += 1
            iters += it
            if not ok:  # as the reference's failed Newton solves: the CasADi local problem
                prob = self.cache.get(("potential", game.models, game.horizon_steps))
                p = np.concatenate([game.params.reshape(-1), _glob(game)])
                xr, _, ok, itr, fb = prob.solve(x0, p, lo, hi, options=opts)
                iters += itr
                fallback = fallback or fb
                x = np.clip(xr, lo, hi)
                f = potential_one(x, g)
            if first_gain is None:
                first_gain = max(0.0, float(values[order[0]]) - f)
            if ok and f <= best_f + 1e-12:
                best_x, best_f, success = x, float(f), True
            elif ok and not success:
                success = f <= best_f + 1e-9
        return SolveResult(actions=best_x, value=best_f, success=success, iterations=iters,
                           local_solves=solves, fallback_used=fallback,
                           budget_exceeded=False, solve_time=time.perf_counter() - t0)

    def _unilateral(self, g: GameArrays, x: FloatArray, fx: float, lo: FloatArray,
                    hi: FloatArray) -> FloatArray | None:
        pts = self.config.nash_screen_points
        if pts < 2:
            return None
        val, agent, o0, o1 = unilateral_best(x, fx, g, lo, hi, pts)
        if agent >= 0 and val < fx - 1e-9 * max(1.0, abs(fx)):
            out = np.array(x, dtype=float)
            s = int(g.start[agent])
            out[s] = o0
            if not g.path[agent]:
                out[s + 1] = o1
            return out
        return None
