"""The corrector's set-up around the compiled response, slimmed for the kernel path.

:meth:`~pcpg_planner.core.correction.Corrector._respond` builds the others' corrected
positions, their reachable sets (Theorem 2) and the ego's problem, then calls the safe
best response; on the kernel path that was the generic flow (per-agent NumPy calls, the
reference's argument handling, :func:`~.corrector.ego_arrays`), about as long as the
compiled response itself at N = 2 (docs/performance.md, "Glue around the compiled
calls"). :func:`kernel_respond` does the same for a straight-lane game with the paper's
ball sets and no footprint cover, hard braking or standstill rule (the only games the
kernel corrector takes), in fewer and batched NumPy operations:

* every value is computed by the same floating-point operations on the same operands as
  the generic flow (the same elementwise expressions, the same NumPy products for the
  reachable radii, the constraint points and the lane offsets, whose BLAS roundings a
  compiled loop need not match), so the decisions are the same bit for bit
  (``tools/kernel_decisions.py compare``; tests/core/test_kernel_glue.py);
* only work whose result is known is skipped: the capsules' half-lengths of an
  all-planar game are zeros (``0 @ interp`` is +0.0), the ego is the game's agent 0.

A response the compiled call hands back (status 1: a polish for the reference's CasADi
problem, with ``SolverOptions.kernel_reference_polish``) is recomputed by the generic
:func:`~.corrector.kernel_safe_best_response` from the same inputs.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Mapping, Sequence

import numpy as np

from ..config import PlannerConfig
from ..corrector import SafeResponse, _ego_grid
from ..game import AgentState, CostParams, FloatArray, Game, Model
from ..nlp import ProblemCache
from ..options import SolverOptions
from ..safety import _reach_weights
from .corrector import _interp, kernel_safe_best_response
from .jit import njit
from .potential import self_quad
from .response import respond

__all__ = ["kernel_respond", "takes"]

#: The grid size and the local solves of the corrector's response (the defaults of
#: :func:`~pcpg_planner.core.corrector.safe_best_response`, which ``_respond`` uses).
GRID_POINTS = 25
LOCAL_SOLVES = 2


def takes(config: PlannerConfig, game: Game) -> bool:
    """Whether :func:`kernel_respond` computes this corrector decision (the kernel
    corrector's games: straight lanes; the ball sets)."""
    return not game.curved and config.reach_set == "ball"


@functools.lru_cache(maxsize=64)
def _layout(models: tuple[Model, ...]) -> tuple[np.ndarray, np.ndarray, bool]:
    """Per game structure, of the others: whether each moves on its path, its first
    action component, and whether any does (read-only)."""
    path = np.array([mo is Model.PATH for mo in models[1:]], dtype=np.bool_)
    dims = [mo.dim for mo in models]
    first = np.cumsum([0, *dims[:-1]])[1:].astype(np.int64)
    for arr in (path, first):
        arr.setflags(write=False)
    return path, first, bool(path.any())


@njit
def _maximum(a: float, b: float) -> float:
    """``np.maximum`` of two floats: a if a > b or a is NaN, else b (a tie of signed
    zeros gives b, as NumPy's loops do)."""
    return a if (a > b or math.isnan(a)) else b


@njit
def _minimum(a: float, b: float) -> float:
    """``np.minimum`` of two floats (see :func:`_maximum`)."""
    return a if (a < b or math.isnan(a)) else b


@njit
def _others(joint: FloatArray, acc: FloatArray, pos0: FloatArray, cpos: FloatArray,
            cvel: FloatArray, ego_par: FloatArray, path: np.ndarray, rows: FloatArray,
            first: np.ndarray, amax: float, dt: float, amap: FloatArray,
            lower: FloatArray, upper: FloatArray, dim: int, path_ego: bool, v_ego: float
            ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray,
                       FloatArray, FloatArray, FloatArray, FloatArray, FloatArray,
                       FloatArray, FloatArray, float]:
    """The others' corrected positions ``(M, T, 2)`` (``Game.rollout``'s, a path car's
    floored at its standstill, ``standstill_offsets``), the ego's zero-action position
    minus them, reach_radii's ``e_m`` ``(M, T)`` (``min(bound dt (m + 1), e_max)``, with
    ``max_box_error``'s ``e_max``), the ego's own-cost quadratic (:func:`self_quad`'s
    column of the ego) and its zero-action offsets from its lane point ``(T, 2)``
    (``ego_arrays``' ``lon0`` before its product with the lane direction), the others'
    axes ``(M, 2)``; then the ego's box ``lo``, ``hi`` and ``lo_polish`` (a path ego's
    floored at its standstill within one step and within the horizon), its ``amap``
    rows ``(dim, 2)``, lane direction and normal, and ``bound_a``, the box's largest
    magnitude (Python's ``max`` of the ``abs``): each the generic flow's elementwise
    NumPy (or Python) expression, operation for operation. ``rows`` holds per other its
    speed along its path (path cars; else 0), its heading and Theorem 2's bound."""
    m = path.size
    steps = cpos.size
    out = np.empty((m, steps, 2))
    rel0 = np.empty((m, steps, 2))
    e_m = np.empty((m, steps))
    off = np.empty(steps)
    axes = np.empty((m, 2))
    for j in range(m):
        axes[j, 0] = rows[j, 1]
        axes[j, 1] = rows[j, 2]
        for k in range(steps):
            for c in range(2):
                out[j, k, c] = pos0[k, j + 1, c] + cpos[k] * acc[j + 1, c]
        a0 = joint[first[j]]
        if path[j]:  # dt * cumsum(max(-(v0 + (m dt) a), 0)): its first term as it is
            tot = 0.0
            for k in range(steps):
                x = -(rows[j, 0] + (k * dt) * a0)
                y = _maximum(x, 0.0)
                tot = y if k == 0 else tot + y
                off[k] = dt * tot
            for k in range(steps):
                for c in range(2):
                    out[j, k, c] = out[j, k, c] + off[k] * axes[j, c]
            lo_d, hi_d = abs(a0 - (-amax)), abs(amax - a0)
            emax = _maximum(lo_d, hi_d)
        else:
            a1 = joint[first[j] + 1]
            f0a, f0b = abs(a0 - (-amax)), abs(amax - a0)
            f1a, f1b = abs(a1 - (-amax)), abs(amax - a1)
            emax = np.hypot(_maximum(f0a, f0b), _maximum(f1a, f1b))
        for k in range(steps):
            x = rows[j, 3] * dt * (k + 1)
            e_m[j, k] = _minimum(x, emax)
            for c in range(2):
                rel0[j, k, c] = pos0[k, 0, c] - out[j, k, c]
    lon_d = np.empty((steps, 2))  # the ego's zero-action offsets from its lane point
    for k in range(steps):
        for c in range(2):
            lon_d[k, c] = pos0[k, 0, c] - ego_par[0, 6 + c]
    lo = lower[:dim].copy()
    hi = upper[:dim].copy()
    lo_polish = lo
    if path_ego:  # np.minimum(np.maximum(lo, -v / dt), hi), then with -v / (T dt)
        floor, floor_t = -v_ego / dt, -v_ego / (steps * dt)
        lo_polish = np.empty(dim)
        for c in range(dim):
            lo[c] = _minimum(_maximum(lo[c], floor), hi[c])
        for c in range(dim):
            lo_polish[c] = _minimum(_maximum(lo[c], floor_t), hi[c])
    # max(abs(v) for v in (*lo, *hi)): Python's max takes a later value only if it is
    # greater (a NaN neither replaces nor is replaced), spelt out for that reason
    bound_a = abs(lo[0])
    for c in range(1, dim):
        if abs(lo[c]) > bound_a:  # noqa: PLR1730
            bound_a = abs(lo[c])
    for c in range(dim):
        if abs(hi[c]) > bound_a:  # noqa: PLR1730
            bound_a = abs(hi[c])
    ego_amap = np.empty((dim, 2))
    for c in range(dim):
        ego_amap[c, 0] = amap[c, 0]
        ego_amap[c, 1] = amap[c, 1]
    u = np.empty(2)
    u[0], u[1] = ego_par[0, 4], ego_par[0, 5]
    nrm = np.empty(2)
    nrm[0], nrm[1] = -u[1], u[0]
    quad = self_quad(ego_par, cpos, cvel, pos0)[:, 0].copy()
    return (out, rel0, e_m, quad, lon_d, axes, lo, hi, lo_polish, ego_amap, u, nrm,
            bound_a)


def kernel_respond(config: PlannerConfig, game: Game, states: Sequence[AgentState],
                   costs: Sequence[CostParams], a_hat: Mapping[str, FloatArray],
                   observed: Mapping[str, FloatArray], use: bool, cache: ProblemCache,
                   options: SolverOptions) -> SafeResponse:
    """``Corrector._respond`` on the kernel path (see the module notes): the ego's safe
    best response to ``a_hat``, keeping ``d_safe`` from the Theorem 2 balls of the others
    (``use``; else unconstrained), ``observed`` naming the others whose omega(t-1) is
    known."""
    t0 = time.perf_counter()
    cfg = config
    steps, dt = cfg.horizon_steps, cfg.dt
    roll = game._roll
    n = len(states)
    m = n - 1
    joint = np.concatenate([a_hat[s.id] for s in states])
    acc = (joint[None] @ roll.amap).reshape(n, 2)  # Game.world_accel (a NumPy product)
    path, first, any_path = _layout(game.models)
    b_obs = cfg.reach_scale * cfg.error_bound
    rows = np.array([(max(s.speed_along, 0.0) if s.model is Model.PATH else 0.0,
                      *s.heading, b_obs if s.id in observed else math.inf)
                     for s in states[1:]]).reshape(m, 4)
    ego, cost = states[0], costs[0]
    dim = ego.model.dim
    path_ego = ego.model is Model.PATH
    # (the ego's speed is read only by a path ego's standstill rule)
    v_ego = max(ego.speed_along, 0.0) if path_ego else 0.0
    params = game.params
    others_pos, rel0, e_m, quad, lon_d, axes, lo, hi, lo_polish, amap, u, nrm, bound_a = \
        _others(joint, acc, roll.pos0, roll.cpos, roll.cvel, params[:1], path, rows,
                first, float(cfg.accel_max), float(dt), roll.amap, game.lower,
                game.upper, dim, path_ego, v_ego)
    # reach_radii: the same NumPy product of the same e_m
    reach = dt * dt * (e_m @ _reach_weights(steps).T) if use else np.zeros((m, steps))
    if any_path:
        col = path[:, None]
        radii = np.where(col, 0.0, reach)
        halves = np.where(col, reach, 0.0)
    else:
        radii, halves = reach, None
    grid = _ego_grid(ego.model, bound_a, GRID_POINTS)

    n_sub = max(1, int(cfg.safety_substeps))
    if m and steps > 1:
        interp, pk, pw = _interp(steps, n_sub)
        need = np.ascontiguousarray(((cfg.safe_distance + radii) @ interp.T)[:, 1:])
        half = (np.zeros((m, interp.shape[0] - 1)) if halves is None
                else np.ascontiguousarray((halves @ interp.T)[:, 1:]))
    else:
        interp = np.zeros((1 if steps else 0, steps))
        pk, pw = np.zeros(interp.shape[0], dtype=np.int64), np.zeros(interp.shape[0])
        need = half = np.zeros((m, 0))
    cell = 2.0 * bound_a / (GRID_POINTS - 1)
    cpos = roll.cpos
    status, x, f, mg, its = respond(  # the fields of EgoArrays, in its order
        grid, lo, lo_polish, hi, amap, u, nrm, quad, float(cost.theta), cpos, rel0,
        interp, pk, pw, need, half, axes,
        bool(halves is not None and (halves > 0.0).any()), n_sub > 1,
        float(game.comfort_distance**2), float(game.delta), path_ego, v_ego, float(dt),
        float(cost.desired_speed), float(cost.r_lon), float(cost.q_lon),
        np.ascontiguousarray(lon_d @ params[0, 4:6]),  # ego_arrays' NumPy product
        use, cache.max_iter, LOCAL_SOLVES,
        2 * bound_a / (GRID_POINTS - 1) * 2, options.corrector_fast_path,
        options.corrector_skip_factor, options.corrector_skip_abs, options.violation_weight,
        2.0 * float(cpos[-1]) * 0.5 * cell * math.sqrt(dim),
        options.kernel_reference_polish)
    if status == 0:
        return SafeResponse(action=x, cost=f, safe=bool(mg >= -1e-7) if m else True,
                            margin=mg, iterations=its, fallback_used=False,
                            solve_time=time.perf_counter() - t0)
    return kernel_safe_best_response(  # a polish for the reference problem: the flow
        ego, cost, others_pos, radii, game_like=game, cache=cache,
        safe_distance=cfg.safe_distance, use_constraints=use,
        half_lengths=np.zeros((m, steps)) if halves is None else halves, axes=axes,
        substeps=cfg.safety_substeps, options=options)
