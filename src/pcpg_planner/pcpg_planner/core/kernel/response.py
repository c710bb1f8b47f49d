"""The corrector's whole safe best response in one compiled call: the grid screen, the
choice of starts, the polishes, the skip rule and the minimum-loss rule of
:func:`~.corrector.kernel_safe_best_response`, step for step, without a return to Python
between them (each call from Python into numba costs a few microseconds of argument
unboxing, and the response made six or more of them, besides the NumPy glue between).

:func:`respond` returns ``status`` 0 with the answer, or 1 when a polish did not converge:
the caller then runs the Python flow (:func:`~.corrector.kernel_safe_best_response`'s),
which hands that polish to the reference's CasADi problem. Both flows evaluate the same
compiled functions in the same order on the same arrays, so their answers are the same
bit for bit (tests/core/test_kernel_response.py).

(numba keys a function's cache on its own source file only: a change to a function of
:mod:`.safe` that these call must come with a change to this file, or the cached
:func:`respond` keeps the old code.)
"""

from __future__ import annotations

import math

import numpy as np

from ..game import FloatArray
from .jit import njit, njit_ieee
from .safe import (
    EgoArrays,
    _acc,
    _cost,
    _margins,
    _standstill,
    polish_points,
    screen,
    sqp_from,
)

__all__ = ["PROBES", "respond", "screen_grid"]

#: How many single actions' margins :func:`respond` computes, in cost order, before it
#: computes the whole grid's (SIMD) instead: on the bench's N = 2 and 5 grids the
#: cheapest action is feasible in most calls (its margin is the only one needed), and
#: where it is not, the feasible ones are often tens of actions further down the order.
PROBES = 4


@njit_ieee
def _grid_costs(actions: FloatArray, e: EgoArrays
                ) -> tuple[FloatArray, FloatArray, FloatArray, np.ndarray]:
    """:func:`screen_grid`'s costs ``(B,)``, with each action's world acceleration
    ``(B,)`` x2 and whether a path ego's action would back it up (its cost is then
    :func:`~.safe.screen`'s own per-action code). NumPy's error model (:func:`njit_ieee`)
    lets the loop over the actions divide in SIMD lanes; its divisors
    ``|d|^2 + delta`` are never zero (``PlannerConfig.delta`` >= 1e-6)."""
    b_n = actions.shape[0]
    m, steps = e.rel0.shape[0], e.cpos.size
    cost = np.empty(b_n)
    ax = np.empty(b_n)
    ay = np.empty(b_n)
    moved = np.zeros(b_n, dtype=np.bool_)
    q = e.quad
    for b in range(b_n):
        ax[b], ay[b] = _acc(actions[b], e)
        moved[b] = e.standstill and e.v0 + steps * e.dt * actions[b, 0] < 0.0
        s = ax[b] * e.u[0] + ay[b] * e.u[1]
        lat = ax[b] * e.nrm[0] + ay[b] * e.nrm[1]
        cost[b] = e.theta * ((q[0] * s + q[1]) * s + (q[2] * lat + q[3]) * lat + q[4])
    for j in range(m):
        for k in range(steps):
            r0, r1, c = e.rel0[j, k, 0], e.rel0[j, k, 1], e.cpos[k]
            for b in range(b_n):
                dx = r0 + c * ax[b]
                dy = r1 + c * ay[b]
                cost[b] += e.dd2 / (dx * dx + dy * dy + e.delta)
    if e.standstill:
        off = np.zeros(steps)
        for b in range(b_n):
            if moved[b]:
                change = _standstill(e, actions[b, 0], off)
                cost[b] = _cost(e, ax[b], ay[b], off, True) + change
    return cost, ax, ay, moved


@njit
def _grid_margins(actions: FloatArray, e: EgoArrays, ax: FloatArray, ay: FloatArray,
                  moved: np.ndarray) -> FloatArray:
    """:func:`screen_grid`'s margins ``(B, M)``, the actions in the innermost loop."""
    b_n = actions.shape[0]
    m, steps = e.rel0.shape[0], e.cpos.size
    n_pts = e.pk.size
    margin = np.empty((b_n, m))
    dxs = np.zeros((steps + 1, b_n))  # (row T: weight 0, as in _margins)
    dys = np.zeros((steps + 1, b_n))
    out = np.empty(b_n)
    px_prev = np.empty(b_n)
    py_prev = np.empty(b_n)
    for j in range(m):
        out[:] = np.inf
        if n_pts >= 2:
            for k in range(steps):
                r0, r1, c = e.rel0[j, k, 0], e.rel0[j, k, 1], e.cpos[k]
                for b in range(b_n):
                    dxs[k, b] = r0 + c * ax[b]
                    dys[k, b] = r1 + c * ay[b]
            ux, uy = e.axes[j, 0], e.axes[j, 1]
            for t in range(n_pts):
                k, w = e.pk[t], e.pw[t]
                w1 = 1.0 - w
                need = e.need[j, t - 1]
                h = e.half[j, t - 1] if e.capsules else 0.0
                for b in range(b_n):
                    px = dxs[k, b] * w1 + dxs[k + 1, b] * w
                    py = dys[k, b] * w1 + dys[k + 1, b] * w
                    if t > 0:
                        dip = 0.0
                        if e.chord:
                            dip = 0.25 * ((px - px_prev[b]) ** 2 + (py - py_prev[b]) ** 2)
                        dx, dy = px, py
                        if e.capsules:
                            sc = min(max(dx * ux + dy * uy, -h), h)
                            dx = dx - sc * ux
                            dy = dy - sc * uy
                        clear = np.sqrt(max(dx * dx + dy * dy - dip, 0.0))
                        out[b] = min(out[b], clear - need)
                    px_prev[b] = px
                    py_prev[b] = py
        for b in range(b_n):
            margin[b, j] = out[b]
    if e.standstill:  # the actions that would back the ego up: screen's own code
        off = np.zeros(steps)
        row = np.empty(m)
        sx = np.empty(steps + 1)
        sy = np.empty(steps + 1)
        for b in range(b_n):
            if moved[b]:
                _standstill(e, actions[b, 0], off)
                _margins(e, ax[b], ay[b], row, sx, sy, off, True)
                margin[b, :] = row
    return margin


@njit
def screen_grid(actions: FloatArray, e: EgoArrays) -> tuple[FloatArray, FloatArray]:
    """:func:`~.safe.screen` of a batch, the actions in the innermost loop: every action's
    sums run in :func:`~.safe.screen`'s order (over the others, then the steps or the
    points), so its values are the same bit for bit, while the loop over the actions
    runs in SIMD lanes. A path ego's actions that would back it up take
    :func:`~.safe.screen`'s own per-action code."""
    cost, ax, ay, moved = _grid_costs(actions, e)
    return cost, _grid_margins(actions, e, ax, ay, moved)


@njit
def _lt(a: float, b: float) -> bool:
    """numba's (and NumPy's) sort order of floats: NaNs last."""
    return a < b or (math.isnan(b) and not math.isnan(a))


@njit
def _probe(actions: FloatArray, e: EgoArrays, b: int, ax: FloatArray, ay: FloatArray,
           moved: np.ndarray, row: FloatArray, sx: FloatArray, sy: FloatArray,
           off: FloatArray) -> float:
    """Action ``b``'s least margin, :func:`~.safe.screen`'s per-action code (the same
    bits as :func:`_grid_margins`' row of it, then :func:`_min_row`)."""
    if moved[b]:
        _standstill(e, actions[b, 0], off)
    _margins(e, ax[b], ay[b], row, sx, sy, off, moved[b])
    return _min_row(row) if row.size else math.inf


@njit
def _min_row(row: FloatArray) -> float:
    """``row.min()`` as NumPy computes it (a NaN anywhere gives NaN)."""
    out = row[0]
    for v in row[1:]:
        if v < out or math.isnan(v):
            out = v
            if math.isnan(v):
                break
    return float(out)


@njit
def _evaluate(x: FloatArray, e: EgoArrays) -> tuple[float, float]:
    """Cost and least margin of one action (the Python flow's ``evaluate``)."""
    f, mg = screen(x.reshape(1, x.size), e)
    return float(f[0]), (_min_row(mg[0]) if mg.shape[1] else math.inf)


@njit
def _polish(x0: FloatArray, lo: FloatArray, lo_polish: FloatArray, hi: FloatArray,
            e: EgoArrays, constrained: bool, max_iter: int, cp: FloatArray,
            pr: FloatArray) -> tuple[FloatArray, bool, int, float, float]:
    """The Python flow's ``polish`` without the reference problem: ``(x, ok, iterations,
    cost, margin)`` (``ok`` False: the kernel SQP did not converge); ``cp``, ``pr`` are
    the decision's :func:`~.safe.polish_points` (``sqp_polish`` computes them per call)."""
    start = np.empty(x0.size)
    for c in range(x0.size):
        start[c] = max(x0[c], lo_polish[c])
    x, ok, its = sqp_from(start, lo_polish, hi, e, constrained, max_iter, cp, pr)
    for c in range(x.size):
        x[c] = min(max(x[c], lo[c]), hi[c])
    f, mg = _evaluate(x, e)
    return x, ok, its, f, mg


@njit
def respond(grid: FloatArray, lo: FloatArray, lo_polish: FloatArray, hi: FloatArray,
            amap: FloatArray, u: FloatArray, nrm: FloatArray, quad: FloatArray,
            theta: float, cpos: FloatArray, rel0: FloatArray, interp: FloatArray,
            pk: np.ndarray, pw: FloatArray, need: FloatArray, half: FloatArray,
            axes: FloatArray, capsules: bool, chord: bool, dd2: float, delta: float,
            standstill: bool, v0: float, dt: float, vd: float, r_lon: float, q_lon: float,
            lon0: FloatArray, use_constraints: bool, max_iter: int, local_solves: int,
            far_cells: float, fast_path: bool, skip_factor: float, skip_abs: float,
            violation_weight: float, gate: float, hand_off: bool
            ) -> tuple[int, FloatArray, float, float, int]:
    """The safe best response over the screened ``grid`` (clipped here to the box,
    as ``np.clip``), the ego's problem given as :class:`~.safe.EgoArrays`' fields in
    their order (``respond(grid, lo, lo_polish, hi, *e, use_constraints, ...)``: a call
    from Python unboxes plain arrays and numbers much faster than one tuple of 24
    fields, by about 2 us warm and 20 us with cold caches, as in the bench, where the
    reference planner runs between two kernel decisions):
    ``(status, action, cost, margin, iterations)``; ``status`` 1: a polish needs the
    reference problem (with ``hand_off``; the rest is then meaningless; without, a
    polish that does not converge is not used, as the Python flow with
    ``SolverOptions.kernel_reference_polish`` off). ``far_cells`` is the distance
    (inf norm) beyond which a second start counts as another basin; ``gate`` the miss
    beyond which the minimum-loss strategy is not polished; ``local_solves`` >= 1."""
    e = EgoArrays(amap, u, nrm, quad, theta, cpos, rel0, interp, pk, pw, need, half,
                  axes, capsules, chord, dd2, delta, standstill, v0, dt, vd, r_lon, q_lon,
                  lon0)
    return _respond(grid, lo, lo_polish, hi, e, use_constraints, max_iter, local_solves,
                    far_cells, fast_path, skip_factor, skip_abs, violation_weight, gate,
                    hand_off)


@njit
def _respond(grid: FloatArray, lo: FloatArray, lo_polish: FloatArray, hi: FloatArray,
             e: EgoArrays, use_constraints: bool, max_iter: int, local_solves: int,
             far_cells: float, fast_path: bool, skip_factor: float, skip_abs: float,
             violation_weight: float, gate: float, hand_off: bool
             ) -> tuple[int, FloatArray, float, float, int]:
    """:func:`respond` of the ego's problem ``e``."""
    m = e.rel0.shape[0]
    b_n = grid.shape[0]
    dim = grid.shape[1]
    cand = np.empty((b_n, dim))
    for b in range(b_n):
        for c in range(dim):
            cand[b, c] = min(max(grid[b, c], lo[c]), hi[c])
    cost, ax, ay, moved = _grid_costs(cand, e)
    # The starts: the feasible actions in the (stable) order of their costs, the first
    # and then the next ones farther than ``far_cells`` from it, as a stable argsort of
    # the feasible costs gives them; each found by a pass for the least cost (ties: the
    # lowest index) among the actions not known to be infeasible, whose margin is then
    # computed if it is not known yet (``state``: 0 not known, 1 feasible, 2 not). Most
    # grids' cheapest actions are feasible, so most margins are never needed; after
    # PROBES margins of single actions every margin is computed. Without a start (no
    # action is feasible) every margin is known: each action was probed or computed.
    margin = np.empty(b_n)
    state = np.zeros(b_n, dtype=np.int8)
    if not use_constraints:
        state[:] = 1
    row = np.empty(m)
    sx = np.empty(e.cpos.size + 1)
    sy = np.empty(e.cpos.size + 1)
    off = np.zeros(e.cpos.size)
    chosen = np.zeros(b_n, dtype=np.bool_)
    pick = np.empty(max(local_solves, 1), dtype=np.int64)
    n_starts = 0
    probes = 0
    while n_starts < local_solves:
        best = -1
        for b in range(b_n):
            if state[b] == 2 or chosen[b]:
                continue
            if n_starts:
                dmax = 0.0
                for c in range(dim):
                    dmax = max(dmax, abs(cand[b, c] - cand[pick[0], c]))
                if not dmax > far_cells:
                    continue
            if best < 0 or _lt(cost[b], cost[best]):
                best = b
        if best < 0:
            break
        if state[best] == 0:
            if probes < PROBES:
                margin[best] = _probe(cand, e, best, ax, ay, moved, row, sx, sy, off)
                state[best] = 1 if margin[best] >= 0.0 else 2
                probes += 1
            else:  # every margin (none is unknown after this)
                margin_each = _grid_margins(cand, e, ax, ay, moved)
                for q in range(b_n):
                    margin[q] = _min_row(margin_each[q]) if m else math.inf
                    state[q] = 1 if margin[q] >= 0.0 else 2
            continue
        chosen[best] = True
        pick[n_starts] = best
        n_starts += 1
    iters = 0
    if n_starts:
        first = pick[0]
        best_x = cand[first].copy()
        best_f = float(cost[first])
        # best_x's cost and margin as _evaluate gives them, where known: the grid's
        # (screen's bits, tests/core/test_kernel_response.py), or the polish's own
        best_mg = margin[first]
        known = use_constraints  # (without constraints no margin was computed)
        starts = np.empty((local_solves, dim))
        for q in range(n_starts):
            starts[q] = cand[pick[q]]
        if m > 0:
            cp, pr = polish_points(e)
            have_gain = False
            gain = 0.0
            for s in range(n_starts):
                x0 = starts[s]
                if fast_path and have_gain:
                    f0 = cost[pick[s]]  # _evaluate(x0)'s cost
                    if f0 - best_f > (skip_factor * gain
                                      + skip_abs * max(1.0, abs(best_f))):
                        continue
                x, ok, it, f, mg = _polish(x0, lo, lo_polish, hi, e, use_constraints,
                                           max_iter, cp, pr)
                if not ok and hand_off:
                    return 1, best_x, 0.0, 0.0, iters
                iters += it
                ok_x = (mg >= -1e-7) if use_constraints else True
                if not have_gain:
                    gain = max(0.0, best_f - f) if ok and ok_x else math.inf
                    have_gain = True
                if ok and ok_x and f < best_f:
                    best_x, best_f, best_mg, known = x, f, mg, True
        if known:
            return 0, best_x, best_f, best_mg, iters
        f, mg = _evaluate(best_x, e)
        return 0, best_x, f, mg, iters
    best = 0
    best_loss = 0.0
    for b in range(b_n):
        low = min(margin[b], 0.0)
        loss = cost[b] + violation_weight * (low * low)
        if b == 0 or loss < best_loss or (math.isnan(loss) and not math.isnan(best_loss)):
            best, best_loss = b, loss
    best_x = cand[best].copy()
    top = margin[0]
    for b in range(1, b_n):
        if margin[b] > top or math.isnan(margin[b]):
            top = margin[b]
            if math.isnan(top):
                break
    hopeless = fast_path and use_constraints and top < -gate
    if m > 0 and not hopeless:
        cp, pr = polish_points(e)
        x, ok, it, _, mg = _polish(best_x, lo, lo_polish, hi, e, use_constraints, max_iter,
                                   cp, pr)
        if not ok and hand_off:
            return 1, best_x, 0.0, 0.0, iters
        iters += it
        if ok and mg >= -1e-7:
            best_x = x
    f, mg = _evaluate(best_x, e)
    return 0, best_x, f, mg, iters
