"""Potential minimisation (Algorithm 2), best-response dynamics (Algorithm 1), and the
exhaustive-grid reference minimiser the tests and the benchmark compare against.

``F`` is nonconvex (which side two vehicles pass on is a discrete choice), so a local
solver alone is not enough for the minimiser over the whole box the theory relies on. The fast path:

1. screen a fixed set of candidate joint actions with one vectorised NumPy evaluation of
   ``F``: the warm start (last tick's answer), zero, lateral-split seeds (each pair passing
   on either side) and deterministic pseudo-random points of the box;
2. refine the best ``local_solves`` distinct candidates: the projected Newton method of
   :mod:`.newton` above ``SolverOptions.newton_min_vars`` variables (by default 0: every
   game that is not curved), IPOPT when it does not converge; CasADi SQP (qrqp) up to
   that size and for curved games (with ``newton_min_vars`` > 0 the Newton method
   rescues a start the SQP fails on or ends above);
3. a unilateral (Nash) screen of the best point, evaluated incrementally, and a refine
   from any improving deviation;
4. return the best.

The work is fixed by counts (seeds, ``local_solves``, ``max_iter``, the Nash screen's
points and two rounds of it), never by the clock, and the seeds are deterministic: the
same game always gives the same answer, on any machine and at any load. The time budget
is a watchdog only: a solve that takes longer is flagged (``budget_exceeded``).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import time
from typing import Protocol

import numpy as np

from . import blas
from .config import PlannerConfig
from .frenet import cas_frames
from .game import FloatArray, Game, Model
from .newton import box_newton
from .nlp import LocalProblem, ProblemCache
from .options import SolverOptions

__all__ = [
    "BestResponseResult",
    "PotentialMinimiser",
    "PotentialSolver",
    "SolveResult",
    "best_response",
    "best_response_dynamics",
    "reference_minimum",
]


@dataclasses.dataclass(frozen=True)
class SolveResult:
    """Outcome of one potential minimisation."""

    actions: FloatArray  #: joint action (flat)
    value: float  #: potential F at ``actions``
    success: bool  #: the best local solve converged
    iterations: int  #: SQP iterations summed over local solves
    local_solves: int
    fallback_used: bool  #: IPOPT was needed for some local solve
    budget_exceeded: bool  #: it took longer than the time budget (the answer is the same)
    solve_time: float  #: wall time [s]


class PotentialMinimiser(Protocol):
    """What a predictor needs of a potential solver (:class:`PotentialSolver` or the
    compiled kernel's, core/paths.py): its config, problem cache and options, and
    ``solve``."""

    config: PlannerConfig
    cache: ProblemCache
    options: SolverOptions

    def solve(self, game: Game, warm_start: FloatArray | None = None,
              deadline: float | None = None) -> SolveResult: ...


def _glob(game: Game) -> list[float]:
    """The parameters after the agents' rows: the globals, then a cover's offsets."""
    out = [game.dt, game.comfort_distance**2, game.delta]
    if game.covered:
        out += list(game.cover_params())
    return out


def potential_key(game: Game) -> tuple[object, ...]:
    """The :class:`ProblemCache` key of ``game``'s potential problem."""
    if game.covered:
        return ("potential_cover", game.models, game.horizon_steps, game.footprint_circles)
    return ("potential", game.models, game.horizon_steps)


def best_response_key(game: Game, agent: int) -> tuple[object, ...]:
    """The :class:`ProblemCache` key of agent ``agent``'s best-response problem."""
    if game.covered:
        return ("best_response_cover", game.models, game.horizon_steps, agent,
                game.footprint_circles)
    return ("best_response", game.models, game.horizon_steps, agent)


def problem_of(cache: ProblemCache, kind: str, game: Game, *rest: int
               ) -> tuple[LocalProblem, FloatArray]:
    """The built ``kind`` problem ("potential" or "best_response", ``rest`` its agent) of
    ``game``'s structure and its parameters without the fixed actions: a curved game's
    (:mod:`.frenet`) take its frames after the agent rows."""
    key = potential_key(game) if kind == "potential" else best_response_key(game, *rest)
    prob = cache.get(key + (("curved",) if game.curved else ()))
    parts = [game.params.reshape(-1)]
    if game.curved:
        parts.append(cas_frames(game.frames).reshape(-1))
    return prob, np.concatenate([*parts, _glob(game)])


@functools.lru_cache(maxsize=64)
def _seed_table(n_actions: int, count: int) -> FloatArray:
    """Deterministic points of [0, 1]^n (the same for every call; cached, read-only)."""
    rng = np.random.default_rng(20240613 + n_actions)
    out = rng.random((count, n_actions))
    out.setflags(write=False)
    return out


def _structured_seeds(game: Game, amax: float) -> list[FloatArray]:
    """Zero, all-brake, and lateral splits: pairs passing on either side."""
    seeds = [np.zeros(game.n_actions)]
    brake = np.zeros(game.n_actions)
    for a, sl in zip(game.agents, game.slices()):
        if a.model is Model.PLANAR:
            brake[sl] = -amax * a.heading
        else:
            brake[sl] = -amax
    seeds.append(brake)
    planar = [i for i, a in enumerate(game.agents) if a.model is Model.PLANAR]
    slices = game.slices()
    pairs = list(itertools.combinations(planar, 2))
    cap = 2 * game.n_agents
    if len(pairs) > cap:  # large games: the 2N closest pairs (the others barely interact)
        pos = game.params[:, 0:2]
        idx = np.asarray(pairs, dtype=np.intp)
        rel = pos[idx[:, 1]] - pos[idx[:, 0]]
        gap = np.hypot(rel[:, 0], rel[:, 1])
        pairs = [pairs[k] for k in np.argsort(gap, kind="stable")[:cap]]
    for i, j in pairs:
        ai, aj = game.agents[i], game.agents[j]
        rel = aj.position - ai.position
        dist = float(np.hypot(*rel))
        if dist < 1e-9:
            continue
        perp = np.array([-rel[1], rel[0]]) / dist
        for sign in (1.0, -1.0):
            s = np.zeros(game.n_actions)
            s[slices[i]] = sign * amax * perp
            s[slices[j]] = -sign * amax * perp
            seeds.append(s)
    return seeds


class PotentialSolver:
    """Algorithm 2 searching the whole box; problems are built once per structure.

    ``options`` set the solver's limits and paths; ``cache`` (default: a new one built
    with ``options``) holds the built problems and may be shared."""

    def __init__(self, config: PlannerConfig, cache: ProblemCache | None = None,
                 options: SolverOptions | None = None) -> None:
        self.config = config
        self.options = options if options is not None else SolverOptions()
        self.cache = cache if cache is not None else ProblemCache(config.max_iter,
                                                                   self.options)
        blas.limit_threads(self.options.blas_threads)  # small products (core/blas.py)

    def candidates(self, game: Game, warm_start: FloatArray | None) -> FloatArray:
        cfg = self.config
        seeds = _structured_seeds(game, cfg.accel_max)
        if warm_start is not None and warm_start.shape == (game.n_actions,):
            seeds.insert(0, np.asarray(warm_start, float))
        table = _seed_table(game.n_actions, cfg.seeds)
        rand = game.lower + table * (game.upper - game.lower)
        cand = np.vstack([np.vstack(seeds), rand]) if cfg.seeds else np.vstack(seeds)
        return game.clip(cand)

    def solve(self, game: Game, warm_start: FloatArray | None = None,
              deadline: float | None = None) -> SolveResult:
        """The minimiser of the potential of ``game`` over its box, from ``warm_start``
        and the candidates. ``deadline`` (a ``time.perf_counter()`` instant; default: the
        time budget after the problem is built) is the watchdog's: a solve that ends later
        says so (``budget_exceeded``) and returns the same answer."""
        t0 = time.perf_counter()
        cand = self.candidates(game, warm_start)
        values = game.potential(cand)
        order = np.argsort(values, kind="stable")
        chosen: list[FloatArray] = []
        screened: dict[int, float] = {}  # id of a chosen start -> its screened F
        spread = 0.25 * float(np.max(game.upper - game.lower))
        for idx in order:
            c = cand[idx]
            if all(np.max(np.abs(c - o)) > spread for o in chosen):
                chosen.append(c)
                screened[id(c)] = float(values[idx])
            if len(chosen) >= self.config.local_solves:
                break
        best_x = cand[order[0]].copy()
        best_f = float(values[order[0]])
        prob, p = problem_of(self.cache, "potential", game)
        if deadline is None:  # the watchdog's budget starts once the problem is built
            deadline = time.perf_counter() + self.config.time_budget
        iters = solves = 0
        success = False
        fallback = False
        queue = list(chosen)
        rounds = 0
        opts = self.options
        fast = opts.potential_fast_path
        first_gain = None
        optional = {id(c) for c in chosen[1:]}  # seeds that may be skipped; Nash-screen
        while queue or (rounds < 2 and solves):  # improvements never are
            if not queue:
                # Nash screen: in a potential game an agent that gains by deviating alone
                # lowers F by the same amount, so a unilateral grid search per agent finds
                # a better basin the seeds missed; refine from it.
                rounds += 1
                better = self._unilateral_improvement(game, best_x, best_f)
                if better is None:
                    break
                queue.append(better)
            x0 = queue.pop(0)
            if fast and first_gain is not None and success and id(x0) in optional:
                # skip a start that cannot plausibly end below the best local minimum: its
                # screened F would have to fall by more than skip_factor times what the
                # first local solve gained (measured by the hit rate of `pcpg bench`)
                f0 = screened[id(x0)]
                if f0 - best_f > (opts.potential_skip_factor * first_gain
                                  + opts.potential_skip_abs * max(1.0, abs(best_f))):
                    continue
            x, f, ok, it, fb = self._local(prob, game, x0, p)
            solves += 1
            iters += it
            fallback = fallback or fb
            x = game.clip(x)
            f = float(game.potential(x)[0])
            if opts.newton and not game.curved and game.n_actions <= opts.newton_min_vars and (
                    not ok or f > best_f):
                # SQP on the indefinite Hessian failed, or stopped above the best point
                # known (it may end above its own start, e.g. a 5-path-agent game of the
                # bench: 312.26 from a start at 279.73); the projected Newton method
                # descends monotonically, so it rescues such a start
                f0 = float(game.potential(x0)[0])
                if not ok or f > f0:
                    res = box_newton(game, x0, game.lower, game.upper,
                                     max_iter=self.config.max_iter)
                    iters += res.iterations
                    if res.success and (not ok or res.f < f):
                        x, f, ok = game.clip(res.x), float(game.potential(res.x)[0]), True
            if first_gain is None:
                first_gain = max(0.0, float(values[order[0]]) - f)
            if ok and f <= best_f + 1e-12:
                best_x, best_f, success = x, f, True
            elif ok and not success:
                success = f <= best_f + 1e-9
        return SolveResult(actions=best_x, value=best_f, success=success, iterations=iters,
                           local_solves=solves, fallback_used=fallback,
                           budget_exceeded=time.perf_counter() > deadline,
                           solve_time=time.perf_counter() - t0)


    def _local(self, prob: LocalProblem, game: Game, x0: FloatArray, p: FloatArray
               ) -> tuple[FloatArray, float, bool, int, bool]:
        """One local solve ``(x, f, success, iterations, used_fallback)``: SQP (qrqp) up to
        ``options.newton_min_vars`` variables; above, the projected Newton method of
        :mod:`.newton` with IPOPT as the fallback when it reports failure (``newton``
        off: the local problem's own path, IPOPT above ``sqp_max_vars``)."""
        opts = self.options
        if opts.newton and not game.curved and game.n_actions > opts.newton_min_vars:
            res = box_newton(game, x0, game.lower, game.upper,
                             max_iter=min(self.config.max_iter, opts.newton_max_iter))
            if res.success:
                return res.x, res.f, True, res.iterations, False
            x, f, ok, it, _ = prob.solve(x0, p, game.lower, game.upper, options=opts)
            return x, f, ok, it + res.iterations, True
        return prob.solve(x0, p, game.lower, game.upper, options=opts)

    def _unilateral_improvement(self, game: Game, x: FloatArray, fx: float) -> FloatArray | None:
        """The best single-agent deviation of ``x`` on a coarse grid, if it lowers F.

        Evaluated incrementally (:meth:`Game.unilateral_potentials`: only the deviating
        agent's terms change); with ``options.incremental_nash`` off every candidate is
        evaluated in full (the reference the tests compare with)."""
        pts = self.config.nash_screen_points
        if pts < 2:
            return None
        agent, own = _unilateral_grid(game, pts)
        if self.options.incremental_nash:
            vals = game.unilateral_potentials(x, agent, own, base=fx)
        else:
            vals = game.potential(_unilateral_batch(game, x, agent, own))
        k = int(np.argmin(vals))
        if vals[k] < fx - 1e-9 * max(1.0, abs(fx)):
            out = np.array(x, dtype=float)
            sl = game.slices()[int(agent[k])]
            out[sl] = own[k, :sl.stop - sl.start]
            return out
        return None


def _unilateral_grid(game: Game, points: int) -> tuple[np.ndarray, FloatArray]:
    """Candidates of the unilateral screen: for each agent, a ``points``-per-axis grid of
    its own box; ``(agent index (M,), own action (M, 2))`` (path agents use column 0).
    The grid is the affine image of a unit grid cached per structure."""
    agent, unit, col = _unit_grid(game.dims, points)
    lo = np.append(game.lower, 0.0)  # the last slot: the unused column of path agents
    hi = np.append(game.upper, 0.0)
    own = np.minimum(lo[col] + unit * (hi[col] - lo[col]), hi[col])
    return agent, own


@functools.lru_cache(maxsize=64)
def _unit_grid(dims: tuple[int, ...], points: int
               ) -> tuple[np.ndarray, FloatArray, np.ndarray]:
    """``(agent (M,), unit grid (M, 2) in [0, 1], column of each entry (M, 2))``; a path
    agent's second column points at the extra slot ``n_actions`` (zero)."""
    n_actions = sum(dims)
    axis = np.linspace(0.0, 1.0, points)
    agents, units, cols = [], [], []
    start = 0
    for i, d in enumerate(dims):
        if d == 2:
            mesh = np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1).reshape(-1, 2)
            col = np.tile([start, start + 1], (mesh.shape[0], 1))
        else:
            mesh = np.stack([axis, np.zeros_like(axis)], axis=1)
            col = np.tile([start, n_actions], (mesh.shape[0], 1))
        units.append(mesh)
        cols.append(col)
        agents.append(np.full(mesh.shape[0], i, dtype=np.intp))
        start += d
    out = (np.concatenate(agents), np.vstack(units), np.vstack(cols).astype(np.intp))
    for arr in out:
        arr.setflags(write=False)
    return out


def _unilateral_batch(game: Game, x: FloatArray, agent: np.ndarray,
                      own: FloatArray) -> FloatArray:
    """The full joint actions of the unilateral candidates ``(M, n_actions)``."""
    batch = np.repeat(np.asarray(x, float)[None, :], agent.size, axis=0)
    for i, sl in enumerate(game.slices()):
        rows = agent == i
        batch[rows, sl] = own[rows, :sl.stop - sl.start]
    return batch


def _grid(lower: FloatArray, upper: FloatArray, points: int) -> list[FloatArray]:
    return [np.linspace(lo, hi, points) for lo, hi in zip(lower, upper)]


def reference_minimum(game: Game, solver: PotentialMinimiser, *, points: int = 11,
                      polish: int = 12, chunk: int = 200_000) -> tuple[FloatArray, float]:
    """Exhaustive-grid reference: evaluate ``F`` on a full grid of the box, polish the best
    ``polish`` grid points (distinct local minima of the grid first) with the local solver,
    return the best. Costs ``points ** n_actions`` evaluations: for small games only."""
    axes = _grid(game.lower, game.upper, points)
    n = game.n_actions
    total = points**n
    best_vals: list[tuple[float, FloatArray]] = []
    for start in range(0, total, chunk):
        idx = np.arange(start, min(total, start + chunk))
        digits = np.stack(np.unravel_index(idx, (points,) * n), axis=1)
        pts = np.stack([axes[d][digits[:, d]] for d in range(n)], axis=1)
        vals = game.potential(pts)
        keep = np.argsort(vals)[: polish * 4]
        best_vals.extend((float(vals[k]), pts[k]) for k in keep)
    best_vals.sort(key=lambda t: t[0])
    step = (game.upper - game.lower) / max(points - 1, 1)
    chosen: list[FloatArray] = []
    for _, x in best_vals:
        if all(np.any(np.abs(x - o) > 1.5 * step) for o in chosen):
            chosen.append(x)
        if len(chosen) >= polish:
            break
    bx, bf = best_vals[0][1], best_vals[0][0]
    prob, p = problem_of(solver.cache, "potential", game)
    for x0 in chosen:
        x, _, _ok, _, _ = prob.solve(x0, p, game.lower, game.upper, options=solver.options)
        x = game.clip(x)
        f = float(game.potential(x)[0])
        if f < bf:
            bx, bf = x, f
    return bx, bf


@dataclasses.dataclass(frozen=True)
class BestResponseResult:
    """Outcome of best-response dynamics (Algorithm 1)."""

    actions: FloatArray
    converged: bool  #: the Nash condition held after the last sweep
    sweeps: int
    optimizations: int  #: single-agent optimisations performed
    solve_time: float


def best_response(game: Game, solver: PotentialMinimiser, agent: int, actions: FloatArray,
                  *, points: int = 13) -> tuple[FloatArray, float]:
    """Agent ``agent``'s best response to the others' ``actions`` over its whole box: a
    grid screen of its own (1-D or 2-D) box, then SQP from the best grid point. Returns
    (its action, J_i)."""
    sl = game.slices()[agent]
    axes = _grid(game.lower[sl], game.upper[sl], points)
    mesh = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, sl.stop - sl.start)
    batch = np.repeat(actions[None, :], mesh.shape[0], axis=0)
    batch[:, sl] = mesh
    costs = game.agent_costs(batch)[:, agent]
    # also consider the current action so a best response never makes things worse
    cur = game.agent_costs(actions)[0, agent]
    start = mesh[int(np.argmin(costs))]
    prob, p = problem_of(solver.cache, "best_response", game, agent)
    p = np.concatenate([p, actions])
    x, _, _ok, _, _ = prob.solve(start, p, game.lower[sl], game.upper[sl],
                                 options=solver.options)
    x = np.clip(x, game.lower[sl], game.upper[sl])
    trial = actions.copy()
    trial[sl] = x
    f = float(game.agent_costs(trial)[0, agent])
    best = min([(f, x), (float(costs.min()), start), (float(cur), actions[sl].copy())],
               key=lambda t: t[0])
    return np.asarray(best[1]), best[0]


def best_response_dynamics(game: Game, solver: PotentialMinimiser,
                           start: FloatArray | None = None, *, max_sweeps: int = 50,
                           tol: float = 1e-7) -> BestResponseResult:
    """Algorithm 1: each agent in turn plays its best response until none can improve its
    own cost by more than ``tol`` (the Nash condition), or ``max_sweeps`` is reached."""
    t0 = time.perf_counter()
    a = game.clip(np.zeros(game.n_actions) if start is None else np.asarray(start, float))
    opt = 0
    converged = False
    sweeps = 0
    for sweeps in range(1, max_sweeps + 1):
        for i, sl in enumerate(game.slices()):
            ai, _ = best_response(game, solver, i, a)
            opt += 1
            a = a.copy()
            a[sl] = ai
        # Nash condition: no agent improves its own cost by deviating alone
        costs = game.agent_costs(a)[0]
        gains = []
        for i, sl in enumerate(game.slices()):
            ai, fi = best_response(game, solver, i, a)
            opt += 1
            gains.append(costs[i] - fi)
        if max(gains) <= tol * max(1.0, float(np.abs(costs).max())):
            converged = True
            break
    return BestResponseResult(actions=a, converged=converged, sweeps=sweeps,
                              optimizations=opt, solve_time=time.perf_counter() - t0)
