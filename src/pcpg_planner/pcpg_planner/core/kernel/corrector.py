"""The corrector's safe best response on the compiled kernel: the same grid, feasibility,
choice of starts, skip rule and minimum-loss rule as
:func:`~pcpg_planner.core.corrector.safe_best_response`, with the grid screen and the
polish compiled (:mod:`.safe`).

What differs from the reference path, and why:

* The polish is the kernel's SQP with every other's constraints at once (the reference
  first polishes with the near others' constraints only, a speed-up for CasADi's dense
  QP that the kernel's QP does not need: it drops the constraints that cannot bind in the
  box itself). Both are checked against every constraint by the same screen.
* A polish that does not converge is handed to the reference local problem (CasADi SQP,
  then IPOPT), built at first need; ``fallback_used`` then reports what it reports.
* A path ego's action whose rollout would back up is judged (cost and margins) on its
  standstill motion by the compiled screen itself, as the reference's ``EgoScreen``
  does, to rounding (tests/core/test_kernel.py).
"""

from __future__ import annotations

import functools
import math
import time

import numpy as np

from ..corrector import SafeResponse, _ego_grid
from ..game import AgentState, CostParams, FloatArray, Game, Model
from ..nlp import ProblemCache
from ..options import SolverOptions
from .potential import self_quad
from .response import respond
from .safe import EgoArrays, screen, sqp_polish

__all__ = ["ego_arrays", "kernel_safe_best_response"]


@functools.lru_cache(maxsize=32)
def _interp(steps: int, n_sub: int) -> tuple[FloatArray, np.ndarray, FloatArray]:
    """``(S + 1, T)`` weights of the constraint points (the reference's ``interp``), and
    for each point its earlier step and the later step's weight (structural, cached per
    horizon and substeps, read-only)."""
    k_of = np.concatenate([[1], np.repeat(np.arange(1, steps), n_sub)])
    lam = np.concatenate([[0.0], np.tile(np.arange(1, n_sub + 1) / n_sub, max(steps - 1, 0))])
    interp = np.zeros((k_of.size, steps))
    interp[np.arange(k_of.size), k_of] = lam
    interp[np.arange(k_of.size), k_of - 1] = 1.0 - lam
    out = (interp, (k_of - 1).astype(np.int64), lam.astype(float))
    for arr in out:
        arr.setflags(write=False)
    return out


def ego_arrays(game: Game, others_positions: FloatArray, radii: FloatArray,
               half_lengths: FloatArray, axes: FloatArray, safe_distance: float,
               substeps: int) -> EgoArrays:
    """The kernel's view of one corrector decision; the ego is agent 0 of ``game`` (its
    rollout constants are read from the game's, as :meth:`Game.solo` does; its own-cost
    quadratic is computed by :func:`~.potential.self_quad`)."""
    steps = game.horizon_steps
    m = others_positions.shape[0]
    roll = game._roll
    dim = game.dims[0]
    n_sub = max(1, int(substeps))
    if m and steps > 1:
        interp, pk, pw = _interp(steps, n_sub)
        need = ((safe_distance + radii) @ interp.T)[:, 1:]
        half = (half_lengths @ interp.T)[:, 1:]
    else:
        interp = np.zeros((1 if steps else 0, steps))
        pk, pw = np.zeros(interp.shape[0], dtype=np.int64), np.zeros(interp.shape[0])
        need = half = np.zeros((m, 0))
    u = game.params[0, 4:6]
    cost = game.costs[0]
    quad = self_quad(np.ascontiguousarray(game.params[:1]), roll.cpos, roll.cvel, roll.pos0)
    return EgoArrays(
        amap=np.array(roll.amap[:dim, 0:2]), u=np.array(u),
        nrm=np.array([-u[1], u[0]]), quad=quad[:, 0].copy(),
        theta=float(game.costs[0].theta), cpos=np.ascontiguousarray(roll.cpos),
        rel0=np.ascontiguousarray(roll.pos0[None, :, 0, :] - others_positions),
        interp=interp, pk=pk, pw=pw, need=np.ascontiguousarray(need),
        half=np.ascontiguousarray(half), axes=np.ascontiguousarray(axes, dtype=float),
        capsules=bool((half_lengths > 0.0).any()), chord=n_sub > 1,
        dd2=float(game.comfort_distance**2), delta=float(game.delta),
        standstill=game.agents[0].model is Model.PATH,
        v0=max(float(game.agents[0].speed_along), 0.0),
        dt=float(game.dt), vd=float(cost.desired_speed), r_lon=float(cost.r_lon),
        q_lon=float(cost.q_lon),
        lon0=np.ascontiguousarray((roll.pos0[:, 0, :] - game.params[0, 6:8]) @ u))


def kernel_safe_best_response(
    ego: AgentState,
    ego_cost: CostParams,
    others_positions: FloatArray,
    radii: FloatArray,
    *,
    game_like: Game,
    cache: ProblemCache,
    safe_distance: float,
    use_constraints: bool,
    grid_points: int = 25,
    local_solves: int = 2,
    half_lengths: FloatArray | None = None,
    axes: FloatArray | None = None,
    substeps: int = 1,
    options: SolverOptions | None = None,
    fused: bool = True,
) -> SafeResponse:
    """:func:`~pcpg_planner.core.corrector.safe_best_response` on the kernel (same
    arguments and result). The SQP iterations of one polish are capped by the cache's
    ``max_iter``, as the reference's problems are; of ``options`` it reads the fast path,
    its skip rule and the minimum-loss weight. ``fused`` (the default) runs the response
    in one compiled call (:func:`~.response.respond`) unless a polish needs the reference
    problem; False runs the flow below, compiled call by compiled call (the same answer
    bit for bit: the tests' check of the fused call)."""
    t0 = time.perf_counter()
    opts = options if options is not None else SolverOptions()
    steps = game_like.horizon_steps
    dim = ego.model.dim
    lo = np.ascontiguousarray(game_like.lower[:dim], dtype=float)
    hi = np.ascontiguousarray(game_like.upper[:dim], dtype=float)
    path_ego = ego.model is Model.PATH
    v_ego = max(ego.speed_along, 0.0)
    if path_ego:  # a car on a path cannot brake below standstill within one step
        lo = np.minimum(np.maximum(lo, -v_ego / game_like.dt), hi)
    # the polish works on the affine rollout, so it stays where that one is exact; the
    # screen judges an action that would back a path ego up on its standstill motion
    lo_polish = np.minimum(np.maximum(lo, -v_ego / (steps * game_like.dt)), hi) \
        if path_ego else lo
    if game_like.agents[0] is ego and game_like.costs[0] is ego_cost:
        solo = game_like  # the ego is its agent 0: its constants are the ego's own
    else:
        solo = Game(agents=(ego,), costs=(ego_cost,), dt=game_like.dt, horizon_steps=steps,
                    comfort_distance=game_like.comfort_distance, delta=game_like.delta,
                    lower=lo, upper=hi)
    m = others_positions.shape[0]
    amax = max(abs(v) for v in (*lo.tolist(), *hi.tolist()))  # np.max(np.abs(...))
    grid = _ego_grid(ego.model, amax, grid_points)
    if half_lengths is None:
        half_lengths = np.zeros((m, steps))
    if axes is None:
        axes = np.tile([1.0, 0.0], (m, 1))
    half_lengths = np.asarray(half_lengths, float).reshape(m, steps)
    axes = np.asarray(axes, float).reshape(m, 2)
    radii = np.asarray(radii, float).reshape(m, steps)
    others_positions = np.asarray(others_positions, float).reshape(m, steps, 2)
    e = ego_arrays(solo, others_positions, radii, half_lengths, axes, safe_distance,
                   substeps)
    cell = 2.0 * amax / max(grid_points - 1, 1)
    if fused and grid_points > 1 and local_solves >= 1:  # the whole response, compiled
        status, x, f, mg, its = respond(
            grid, lo, lo_polish, hi, *e, use_constraints, cache.max_iter, local_solves,
            2 * amax / (grid_points - 1) * 2, opts.corrector_fast_path,
            opts.corrector_skip_factor, opts.corrector_skip_abs, opts.violation_weight,
            2.0 * float(e.cpos[-1]) * 0.5 * cell * math.sqrt(dim),
            opts.kernel_reference_polish)
        if status == 0:  # else a polish needs the reference problem: the flow below
            return SafeResponse(action=x, cost=f, safe=bool(mg >= -1e-7) if m else True,
                                margin=mg, iterations=its, fallback_used=False,
                                solve_time=time.perf_counter() - t0)

    def judge(x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Cost ``(B,)`` and each other's margin ``(B, M)`` of a batch of actions."""
        out: tuple[FloatArray, FloatArray] = screen(x, e)
        return out

    cand = np.clip(grid, lo, hi)
    cost, margin_each = judge(cand)
    margin = margin_each.min(axis=1) if m else np.full(cand.shape[0], np.inf)
    feasible = margin >= 0.0 if use_constraints else np.ones_like(cost, dtype=bool)
    iters = 0
    fallback = False
    cpos = e.cpos

    def evaluate(x: FloatArray) -> tuple[float, float]:
        f, mg = judge(x[None])
        return float(f[0]), float(mg[0].min()) if m else math.inf

    def polish(x0: FloatArray) -> tuple[FloatArray, bool, int, bool, float, float]:
        """The kernel SQP from ``x0`` (the reference problem when it does not converge);
        ``(x, ok, iterations, fallback, cost, margin)``."""
        x0 = np.maximum(np.asarray(x0, float), lo_polish)
        x, ok, its = sqp_polish(x0, lo_polish, hi, e, use_constraints, cache.max_iter)
        fb = False
        if not ok and opts.kernel_reference_polish:
            x, ok, it_r, fb = _reference_polish(x0, ego, solo, others_positions, radii,
                                                half_lengths, axes, safe_distance,
                                                use_constraints, substeps, cache,
                                                lo_polish, hi, opts)
            its += it_r
        x = np.clip(x, lo, hi)
        f, mg = evaluate(x)
        return x, ok, its, fb, f, mg

    if feasible.any():
        idx = np.flatnonzero(feasible)
        order = idx[np.argsort(cost[idx], kind="stable")]
        best_x, best_f = cand[order[0]].copy(), float(cost[order[0]])
        # the best, then the next best farther than two grid cells from it (in one
        # vectorised pass: the reference's loop over the grid in cost order)
        far = np.max(np.abs(cand[order[1:]] - cand[order[0]]), axis=1) \
            > 2 * amax / (grid_points - 1) * 2
        starts = [cand[order[0]]] + [cand[k] for k in order[1:][far][:local_solves - 1]]
        if m > 0:
            gain = None
            for x0 in starts:
                if opts.corrector_fast_path and gain is not None:
                    f0, _ = evaluate(x0)
                    if f0 - best_f > (opts.corrector_skip_factor * gain
                                      + opts.corrector_skip_abs * max(1.0, abs(best_f))):
                        continue
                x, ok, it, fb, f, mg = polish(x0)
                iters += it
                fallback = fallback or fb
                ok_x = (mg >= -1e-7) if use_constraints else True
                if gain is None:
                    gain = max(0.0, best_f - f) if ok and ok_x else math.inf
                if ok and ok_x and f < best_f:
                    best_x, best_f = x, f
        f, mg = evaluate(best_x)
        return SafeResponse(action=best_x, cost=f, safe=bool(mg >= -1e-7) if m else True,
                            margin=mg, iterations=iters, fallback_used=fallback,
                            solve_time=time.perf_counter() - t0)
    # no safe strategy on the grid: the minimum-loss strategy, then a polish unless every
    # grid point misses by more than the margin can change between grid points
    loss = cost + opts.violation_weight * np.minimum(margin, 0.0) ** 2
    best_x = cand[int(np.argmin(loss))].copy()
    gate = 2.0 * float(cpos[-1]) * 0.5 * cell * math.sqrt(dim)
    hopeless = opts.corrector_fast_path and use_constraints and float(margin.max()) < -gate
    if m > 0 and not hopeless:
        x, ok, it, fb, _, mg = polish(best_x)
        iters += it
        fallback = fallback or fb
        if ok and mg >= -1e-7:
            best_x = x
    f, mg = evaluate(best_x)
    return SafeResponse(action=best_x, cost=f, safe=bool(mg >= -1e-7), margin=mg,
                        iterations=iters, fallback_used=fallback,
                        solve_time=time.perf_counter() - t0)


def _reference_polish(x0: FloatArray, ego: AgentState, solo: Game, others: FloatArray,
                      radii: FloatArray, halves: FloatArray, axes: FloatArray,
                      safe_distance: float, use_constraints: bool, substeps: int,
                      cache: ProblemCache, lo: FloatArray, hi: FloatArray,
                      options: SolverOptions) -> tuple[FloatArray, bool, int, bool]:
    """The reference's constrained local problem with every constraint (CasADi SQP, then
    IPOPT): ``(x, ok, iterations, used_ipopt)``."""
    m, steps = others.shape[0], solo.horizon_steps
    prob = cache.get(("safe", ego.model, m, steps, max(1, int(substeps))))
    p = np.concatenate([
        solo.params[0], others.reshape(-1), radii.reshape(-1), halves.reshape(-1),
        axes.reshape(-1),
        [solo.dt, solo.comfort_distance**2, solo.delta, safe_distance,
         1.0 if use_constraints else 0.0],
    ])
    x, _, ok, it, fb = prob.solve(np.asarray(x0, float), p, lo, hi, lbg=np.zeros(prob.n_g),
                                  ubg=np.full(prob.n_g, np.inf), options=options)
    return np.asarray(x, float), bool(ok), int(it), bool(fb)

