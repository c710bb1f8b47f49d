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
from .safe import EgoArrays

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
            cvel: FloatArray, ego_par: FloatArray, path: np.ndarray, speeds: FloatArray,
            axes: FloatArray, first: np.ndarray, bound: FloatArray, amax: float, dt: float
            ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """The others' corrected positions ``(M, T, 2)`` (``Game.rollout``'s, a path car's
    floored at its standstill, ``standstill_offsets``), the ego's zero-action position
    minus them, reach_radii's ``e_m`` ``(M, T)`` (``min(bound dt (m + 1), e_max)``, with
    ``max_box_error``'s ``e_max``), the ego's own-cost quadratic (:func:`self_quad`) and
    its zero-action offsets from its lane point ``(T, 2)`` (``ego_arrays``' ``lon0``
    before its product with the lane direction):
    each the generic flow's elementwise NumPy expression, operation for operation."""
    m = path.size
    steps = cpos.size
    out = np.empty((m, steps, 2))
    rel0 = np.empty((m, steps, 2))
    e_m = np.empty((m, steps))
    off = np.empty(steps)
    for j in range(m):
        for k in range(steps):
            for c in range(2):
                out[j, k, c] = pos0[k, j + 1, c] + cpos[k] * acc[j + 1, c]
        a0 = joint[first[j]]
        if path[j]:  # dt * cumsum(max(-(v0 + (m dt) a), 0)): its first term as it is
            tot = 0.0
            for k in range(steps):
                x = -(speeds[j] + (k * dt) * a0)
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
            x = bound[j] * dt * (k + 1)
            e_m[j, k] = _minimum(x, emax)
            for c in range(2):
                rel0[j, k, c] = pos0[k, 0, c] - out[j, k, c]
    lon_d = np.empty((steps, 2))  # the ego's zero-action offsets from its lane point
    for k in range(steps):
        for c in range(2):
            lon_d[k, c] = pos0[k, 0, c] - ego_par[0, 6 + c]
    return out, rel0, e_m, self_quad(ego_par, cpos, cvel, pos0), lon_d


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
    steps, dt, amax = cfg.horizon_steps, cfg.dt, cfg.accel_max
    roll = game._roll
    n = len(states)
    m = n - 1
    others = states[1:]
    joint = np.concatenate([a_hat[s.id] for s in states])
    acc = (joint[None] @ roll.amap).reshape(n, 2)  # Game.world_accel (a NumPy product)
    path, first, any_path = _layout(game.models)
    speeds = (np.array([max(s.speed_along, 0.0) if s.model is Model.PATH else 0.0
                        for s in others]) if any_path else np.zeros(m))
    axes = np.array([s.heading for s in others]).reshape(m, 2)
    b_obs = cfg.reach_scale * cfg.error_bound
    bound = np.array([b_obs if s.id in observed else math.inf for s in others])
    ego, cost = states[0], costs[0]
    params = game.params
    others_pos, rel0, e_m, quad, lon_d = _others(
        joint, acc, roll.pos0, roll.cpos, roll.cvel, params[:1], path, speeds, axes,
        first, bound, float(amax), float(dt))
    # reach_radii: the same NumPy product of the same e_m
    reach = dt * dt * (e_m @ _reach_weights(steps).T) if use else np.zeros((m, steps))
    if any_path:
        col = path[:, None]
        radii = np.where(col, 0.0, reach)
        halves = np.where(col, reach, 0.0)
    else:
        radii, halves = reach, None

    dim = ego.model.dim
    lo = np.array(game.lower[:dim])
    hi = np.array(game.upper[:dim])
    path_ego = ego.model is Model.PATH
    v_ego = max(ego.speed_along, 0.0)
    if path_ego:  # a car on a path cannot brake below standstill within one step
        lo = np.minimum(np.maximum(lo, -v_ego / dt), hi)
    lo_polish = np.minimum(np.maximum(lo, -v_ego / (steps * dt)), hi) if path_ego else lo
    bound_a = max(abs(v) for v in (*lo.tolist(), *hi.tolist()))
    grid = _ego_grid(ego.model, bound_a, GRID_POINTS)

    n_sub = max(1, int(cfg.safety_substeps))
    if m and steps > 1:
        interp, pk, pw = _interp(steps, n_sub)
        need = ((cfg.safe_distance + radii) @ interp.T)[:, 1:]
        half = (np.zeros((m, interp.shape[0] - 1)) if halves is None
                else (halves @ interp.T)[:, 1:])
    else:
        interp = np.zeros((1 if steps else 0, steps))
        pk, pw = np.zeros(interp.shape[0], dtype=np.int64), np.zeros(interp.shape[0])
        need = half = np.zeros((m, 0))
    u = params[0, 4:6]
    e = EgoArrays(
        amap=np.array(roll.amap[:dim, 0:2]), u=np.array(u), nrm=np.array([-u[1], u[0]]),
        quad=quad[:, 0].copy(), theta=float(cost.theta), cpos=roll.cpos,
        rel0=rel0,
        interp=interp, pk=pk, pw=pw, need=np.ascontiguousarray(need),
        half=np.ascontiguousarray(half), axes=axes,
        capsules=bool(halves is not None and (halves > 0.0).any()), chord=n_sub > 1,
        dd2=float(game.comfort_distance**2), delta=float(game.delta),
        standstill=path_ego, v0=v_ego, dt=float(dt), vd=float(cost.desired_speed),
        r_lon=float(cost.r_lon), q_lon=float(cost.q_lon),
        lon0=np.ascontiguousarray(lon_d @ u))  # the same NumPy product as ego_arrays
    cell = 2.0 * bound_a / (GRID_POINTS - 1)
    status, x, f, mg, its = respond(
        grid, lo, lo_polish, hi, *e, use, cache.max_iter, LOCAL_SOLVES,
        2 * bound_a / (GRID_POINTS - 1) * 2, options.corrector_fast_path,
        options.corrector_skip_factor, options.corrector_skip_abs, options.violation_weight,
        2.0 * float(e.cpos[-1]) * 0.5 * cell * math.sqrt(dim),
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
