"""CasADi problems, built once per structure and reused with the state as parameters.

Three problem families, all SX expressions solved by ``sqpmethod`` with the dense ``qrqp``
QP solver (about 0.1-0.3 ms for these sizes), with IPOPT kept as the fallback when the fast
path reports failure:

* :func:`potential_problem` -- Algorithm 2: minimise ``F`` over the joint action.
* :func:`best_response_problem` -- one agent's ``J_i`` with the others' actions fixed
  (Algorithm 1's inner step).
* :func:`safe_response_problem` -- the corrector's ego best response to a fixed (corrected)
  prediction, with the Theorem 3 constraints ``|p_e,k - p_j,k| >= d_safe + r_j,k``.

The symbolic expressions mirror :class:`~pcpg_planner.core.game.Game` line by line; a test
checks both give the same numbers. A curved game's problems (:mod:`.frenet`: polyline
lanes, road edges) take each agent's per-step frames as parameters too, after the agent
rows (``curved=True``; their cache keys end in ``"curved"``); the corrector's curved
problem adds the ego's corridor as linear constraints.
"""

from __future__ import annotations

import dataclasses
import itertools
import threading
from collections.abc import Sequence
from typing import Any, cast

import casadi as ca
import numpy as np

from . import blas
from .frenet import N_FRAME
from .game import N_PARAM, Model
from .options import SolverOptions

__all__ = [
    "LocalProblem",
    "ProblemCache",
    "best_response_problem",
    "curved_safe_problem",
    "potential_problem",
    "safe_response_problem",
]

#: QP solver of the 1-variable problems (qrqp corrupts the heap on some; see ``_build``)
DENSE_1D_QPSOL = "daqp"


@dataclasses.dataclass
class LocalProblem:
    """A built NLP: the fast SQP solver, its IPOPT fallback, and evaluation functions."""

    n_x: int
    n_p: int
    n_g: int
    sqp: ca.Function
    ipopt: ca.Function
    objective: ca.Function  # (x, p) -> f
    max_iter: int
    #: the options the problem was built with (and the default of each solve's)
    options: SolverOptions = dataclasses.field(default_factory=SolverOptions)
    #: the SQP solver behind one packed input ``[x0; p; lbx; ubx; lbg; ubg]`` and one
    #: packed output ``[x; f]``: converting a NumPy array to a CasADi DM costs tens of
    #: microseconds, so one conversion per call instead of six is most of a fast solve
    packed: ca.Function | None = None
    _buf: tuple[Any, Any, np.ndarray, np.ndarray] | None = dataclasses.field(
        default=None, repr=False)
    _buf_lock: threading.Lock = dataclasses.field(default_factory=threading.Lock, repr=False)
    #: the last statistics dict of each solver, kept alive on purpose: CasADi's binding
    #: makes every ``stats()`` key with ``PyDict_SetItemString``, which interns it; a key
    #: no live object holds is interned and freed again at each solve, and the churn
    #: makes CPython rebuild its interned-string table now and then, each rebuild an RSS
    #: step of 0.6-1.8 MB (docs/reliability.md, "Memory"). Kept, the keys stay interned.
    _stats: dict[str, Any] = dataclasses.field(default_factory=dict, repr=False)

    def solve(
        self,
        x0: np.ndarray,
        p: np.ndarray,
        lbx: np.ndarray,
        ubx: np.ndarray,
        *,
        lbg: np.ndarray | None = None,
        ubg: np.ndarray | None = None,
        fallback: bool = True,
        options: SolverOptions | None = None,
    ) -> tuple[np.ndarray, float, bool, int, bool]:
        """Local solve; returns ``(x, f, success, iterations, used_fallback)``.

        Above ``options.sqp_max_vars`` decision variables IPOPT is the solver (not a
        fallback): there, SQP with qrqp on the indefinite exact Hessian often fails after
        many iterations and IPOPT is faster outright (``pcpg bench``,
        docs/performance.md). ``options`` (default: the build options) choose the path
        and the call; the problem's own solvers are the same for any of them."""
        opts = self.options if options is None else options
        if self.n_x > opts.sqp_max_vars:
            return self._ipopt(x0, p, lbx, ubx, lbg, ubg, 0, used_fallback=False)
        if self.packed is not None:
            parts = [x0, p, lbx, ubx] + ([lbg, ubg] if self.n_g else [])
            z = np.concatenate([np.asarray(v, float).reshape(-1) for v in parts])
            got = self._buffered(z) if opts.buffered else None
            if got is not None:
                out, stats = got
            else:
                out = np.array(self.packed.call([ca.DM(z)])[0].nonzeros())
                stats = self.packed.stats()
            x, f = out[:self.n_x], float(out[self.n_x])
        else:
            bounds: dict[str, Any] = {"lbg": lbg, "ubg": ubg} if self.n_g else {}
            sol = self.sqp(x0=x0, p=p, lbx=lbx, ubx=ubx, **bounds)
            stats = self.sqp.stats()
            x, f = np.asarray(sol["x"]).reshape(-1), float(sol["f"])
        self._stats["sqp"] = stats
        ok = bool(stats.get("success", False))
        iters = int(stats.get("iter_count", 0))
        if ok and np.all(np.isfinite(x)) and np.isfinite(f):
            return x, f, True, iters, False
        if not fallback:
            return x, f, False, iters, False
        return self._ipopt(x0, p, lbx, ubx, lbg, ubg, iters, used_fallback=True)

    def _buffered(self, z: np.ndarray) -> tuple[np.ndarray, dict[str, Any]] | None:
        """The packed solver through CasADi's zero-copy buffer (``Function.buffer``): the
        input and output are NumPy arrays the C code reads and writes in place, so no
        DM is built (the DM of the packed input alone took 55 us of CPU, docs/performance.md).
        One buffer per problem, used under a lock; a concurrent caller (None returned)
        takes the DM call instead."""
        if z.size != self.packed.nnz_in(0):  # type: ignore[union-attr]
            raise ValueError(f"packed input has {z.size} entries, the problem takes "
                             f"{self.packed.nnz_in(0)}")  # type: ignore[union-attr]
        if not self._buf_lock.acquire(blocking=False):
            return None
        try:
            if self._buf is None:
                buf, ev = self.packed.buffer()  # type: ignore[union-attr]
                zin = np.zeros(z.size)
                out = np.zeros(self.n_x + 1)
                # the binding takes (index, buffer); its stubs name a size argument too
                buf.set_arg(0, memoryview(zin))  # type: ignore[call-arg, arg-type]
                buf.set_res(0, memoryview(out))  # type: ignore[call-arg, arg-type]
                self._buf = (buf, ev, zin, out)
            buf, ev, zin, out = self._buf
            zin[:] = z
            ev()
            return out.copy(), buf.stats()
        finally:
            self._buf_lock.release()

    def _ipopt(self, x0: np.ndarray, p: np.ndarray, lbx: np.ndarray, ubx: np.ndarray,
               lbg: np.ndarray | None, ubg: np.ndarray | None, iters: int, *,
               used_fallback: bool) -> tuple[np.ndarray, float, bool, int, bool]:
        args: dict[str, Any] = {"x0": x0, "p": p, "lbx": lbx, "ubx": ubx}
        if self.n_g:
            args["lbg"] = lbg
            args["ubg"] = ubg
        sol = self.ipopt(**args)
        stats = self.ipopt.stats()
        self._stats["ipopt"] = stats
        ok = bool(stats.get("success", False))
        x2 = np.asarray(sol["x"]).reshape(-1)
        f2 = float(sol["f"])
        iters += int(stats.get("iter_count", 0))
        return x2, f2, ok, iters, used_fallback


def _world_accel(model: Model, xs: ca.SX, u: ca.SX) -> ca.SX:
    if model is Model.PLANAR:
        return xs
    return xs[0] * u


def _rollout(p0: ca.SX, v0: ca.SX, acc: ca.SX, dt: ca.SX, steps: int) -> list[tuple[ca.SX, ca.SX]]:
    out = []
    for k in range(1, steps + 1):
        pos = p0 + k * dt * v0 + dt * dt * (k * (k - 1) / 2) * acc
        vel = v0 + k * dt * acc
        out.append((pos, vel))
    return out


def _self_cost(row: ca.SX, traj: list[tuple[ca.SX, ca.SX]]) -> ca.SX:
    u = row[4:6]
    n = ca.vertcat(-u[1], u[0])
    pd, vd = row[6:8], row[8]
    q_lon, q_lat, r_lon, r_lat = row[10], row[11], row[12], row[13]
    total: ca.SX | int = 0
    for pos, vel in traj:
        dp = pos - pd
        lon = ca.dot(dp, u)
        lat = ca.dot(dp, n)
        vlon = ca.dot(vel, u) - vd
        vlat = ca.dot(vel, n)
        total = total + q_lon * lon**2 + q_lat * lat**2 + r_lon * vlon**2 + r_lat * vlat**2
    return cast(ca.SX, total)


def _curved_rollout(model: Model, row: ca.SX, fr: list[ca.SX], xs: ca.SX, dt: ca.SX
                    ) -> list[tuple[ca.SX, ca.SX]]:
    """A curved game's rollout: eq. 33 for a planar agent, the polyline path model of
    :mod:`.frenet` for a path agent (``fr`` its per-step frame rows)."""
    if model is Model.PLANAR:
        return _rollout(row[0:2], row[2:4], xs, dt, len(fr))
    return [(f[0:2] + xs[0] * f[2:4], f[4:6] + xs[0] * f[6:8]) for f in fr]


def _curved_self_cost(row: ca.SX, fr: list[ca.SX], traj: list[tuple[ca.SX, ca.SX]]
                      ) -> ca.SX:
    """:func:`.frenet.self_costs`: eq. 35 in per-step frames plus the corridor barrier."""
    vd = row[8]
    q_lon, q_lat, r_lon, r_lat = row[10], row[11], row[12], row[13]
    total: ca.SX | int = 0
    for f, (pos, vel) in zip(fr, traj):
        u = f[8:10]
        n = ca.vertcat(-u[1], u[0])
        dp = pos - f[10:12]
        lon, lat = ca.dot(dp, u), ca.dot(dp, n)
        vlon, vlat = ca.dot(vel, u) - vd, ca.dot(vel, n)
        over = ca.fmax(lat - f[13], 0) + ca.fmax(f[12] - lat, 0)
        total = (total + q_lon * lon**2 + q_lat * lat**2 + r_lon * vlon**2
                 + r_lat * vlat**2 + f[14] * over**2)
    return cast(ca.SX, total)


def _frame_rows(frames: ca.SX, agent: int, steps: int) -> list[ca.SX]:
    base = agent * steps * N_FRAME
    return [frames[base + k * N_FRAME:base + (k + 1) * N_FRAME] for k in range(steps)]


def _pair_cost(ta: list[tuple[ca.SX, ca.SX]], tb: list[tuple[ca.SX, ca.SX]],
               dd2: ca.SX, delta: ca.SX) -> ca.SX:
    total: ca.SX | int = 0
    for (pa, _), (pb, _) in zip(ta, tb):
        d = pa - pb
        total = total + dd2 / (ca.dot(d, d) + delta)
    return cast(ca.SX, total)


def _cover_pair_cost(ta: list[tuple[ca.SX, ca.SX]], tb: list[tuple[ca.SX, ca.SX]],
                     oa: list[ca.SX], ob: list[ca.SX], dd2: ca.SX, delta: ca.SX) -> ca.SX:
    """``J_ij`` of a footprint cover: the mean of eq. 36 over the circle pairs, circle
    ``a`` of agent i at ``p_i,k + oa[a]`` (Game._pair_terms)."""
    total: ca.SX | int = 0
    for (pa, _), (pb, _) in zip(ta, tb):
        for o1 in oa:
            for o2 in ob:
                d = pa + o1 - pb - o2
                total = total + dd2 / (ca.dot(d, d) + delta)
    return cast(ca.SX, total / (len(oa) * len(ob)))


def _joint(
    models: Sequence[Model], steps: int, circles: int = 1, curved: bool = False
) -> tuple[ca.SX, ca.SX, list[ca.SX], list[Any], ca.SX, ca.SX, list[list[ca.SX]],
           list[list[ca.SX]]]:
    n = len(models)
    n_x = sum(m.dim for m in models)
    x = ca.SX.sym("a", n_x)
    par = ca.SX.sym("P", n * N_PARAM)
    frames = ca.SX.sym("Fr", n * steps * N_FRAME if curved else 0)
    frs = [_frame_rows(frames, i, steps) if curved else [] for i in range(n)]
    glob = ca.SX.sym("g", 3)  # dt, d_d^2, delta
    # a footprint cover: the circles' offsets, agent after agent, after the globals
    offs = ca.SX.sym("o", n * circles * 2) if circles > 1 else ca.SX.sym("o", 0)
    cover = [[offs[(i * circles + a) * 2:(i * circles + a) * 2 + 2] for a in range(circles)]
             for i in range(n)] if circles > 1 else []
    dt, dd2, delta = glob[0], glob[1], glob[2]
    rows = [par[i * N_PARAM:(i + 1) * N_PARAM] for i in range(n)]
    trajs = []
    start = 0
    for m, row, fr in zip(models, rows, frs):
        xs = x[start:start + m.dim]
        start += m.dim
        if curved:
            trajs.append(_curved_rollout(m, row, fr, xs, dt))
            continue
        acc = _world_accel(m, xs, row[4:6])
        trajs.append(_rollout(row[0:2], row[2:4], acc, dt, steps))
    return x, ca.vertcat(par, frames, glob, offs), rows, trajs, dd2, delta, cover, frs


def symbolic_costs(models: Sequence[Model], steps: int, circles: int = 1,
                   curved: bool = False) -> tuple[ca.SX, ca.SX, ca.SX, list[ca.SX]]:
    """``(x, p, F, [J_i])``: the potential and every agent's cost as SX expressions
    (``circles`` > 1: with the footprint cover, its offsets the last ``N n 2``
    parameters, Game.cover_params; ``curved``: in per-step frames, :mod:`.frenet`, the
    frames after the agent rows)."""
    x, p, rows, trajs, dd2, delta, cover, frs = _joint(models, steps, circles, curved)
    n = len(models)
    selfs = [row[9] * (_curved_self_cost(row, fr, tr) if curved else _self_cost(row, tr))
             for row, fr, tr in zip(rows, frs, trajs)]
    pairs = {}
    for i in range(n):
        for j in range(i + 1, n):
            pairs[(i, j)] = (_cover_pair_cost(trajs[i], trajs[j], cover[i], cover[j], dd2,
                                              delta) if cover
                             else _pair_cost(trajs[i], trajs[j], dd2, delta))
    f = sum(selfs) + sum(pairs.values()) if pairs else sum(selfs)
    costs = []
    for i in range(n):
        ji = selfs[i]
        for j in range(n):
            if j != i:
                ji = ji + pairs[(min(i, j), max(i, j))]
        costs.append(ji)
    return x, p, cast(ca.SX, f), costs


def _build(x: ca.SX, p: ca.SX, f: ca.SX, g: ca.SX | None, max_iter: int,
           options: SolverOptions) -> LocalProblem:
    nlp: dict[str, Any] = {"x": x, "p": p, "f": f}
    if g is not None:
        nlp["g"] = g
    opts = options.sqp_options(int(x.numel()), max_iter)
    if int(x.numel()) == 1:
        # CasADi 3.8.2's qrqp corrupts the heap on some 1-D QPs, with the exact and with
        # the convexified Hessian (a path agent's best response from its lower bound:
        # "free(): invalid next size"; the intersection's pcpg-br, seed 0, run 48: the
        # process aborts). 1-D problems therefore use DAQP, a dense active-set QP solver
        # bundled with CasADi, on the convexified Hessian DAQP needs
        # (tests/core/test_qp_1d.py solves the run-48 case in a child process and checks
        # it against a fine grid).
        opts["convexify_strategy"] = "regularize"
        opts["qpsol"] = DENSE_1D_QPSOL
        opts["qpsol_options"] = {"error_on_fail": False}
    sqp = ca.nlpsol("sqp", "sqpmethod", nlp, opts)
    ipopt = ca.nlpsol("ipopt", "ipopt", nlp, options.ipopt_options())
    obj = ca.Function("f", [x, p], [f])
    n_x, n_p = int(x.numel()), int(p.numel())
    n_g = 0 if g is None else int(g.numel())
    z = ca.MX.sym("z", 3 * n_x + n_p + 2 * n_g)
    cut = np.cumsum([0, n_x, n_p, n_x, n_x, n_g, n_g])
    piece = [z[int(a):int(b)] for a, b in itertools.pairwise(cut)]
    call: dict[str, Any] = {"x0": piece[0], "p": piece[1], "lbx": piece[2], "ubx": piece[3]}
    if n_g:
        call["lbg"], call["ubg"] = piece[4], piece[5]
    res = sqp(**call)
    packed = ca.Function("sqp_packed", [z], [ca.vertcat(res["x"], res["f"])])
    return LocalProblem(n_x=n_x, n_p=n_p, n_g=n_g, sqp=sqp, ipopt=ipopt, objective=obj,
                        max_iter=max_iter, options=options, packed=packed)


def potential_problem(models: Sequence[Model], steps: int, max_iter: int,
                      options: SolverOptions | None = None, circles: int = 1,
                      curved: bool = False) -> LocalProblem:
    """Algorithm 2's NLP: ``min_a F(a)`` in a box; p = agent rows (then, ``curved``, their
    frames) then (dt, d_d^2, delta) (then the cover's offsets if ``circles`` > 1)."""
    x, p, f, _ = symbolic_costs(models, steps, circles, curved)
    return _build(x, p, f, None, max_iter, options or SolverOptions())


def best_response_problem(models: Sequence[Model], steps: int, agent: int,
                          max_iter: int, options: SolverOptions | None = None,
                          circles: int = 1, curved: bool = False) -> LocalProblem:
    """Agent ``agent``'s best response: ``min_{a_i} J_i``; p = (joint params, full joint action).

    The decision variable is agent ``agent``'s action; the others' actions are parameters
    (the agent's own entries of that parameter vector are ignored).
    """
    x, p, _, costs = symbolic_costs(models, steps, circles, curved)
    dims = [m.dim for m in models]
    start = sum(dims[:agent])
    xi = ca.SX.sym("ai", dims[agent])
    xfix = ca.SX.sym("afix", x.numel())
    parts = []
    for k in range(x.numel()):
        if start <= k < start + dims[agent]:
            parts.append(xi[k - start])
        else:
            parts.append(xfix[k])
    substituted = ca.substitute(costs[agent], x, ca.vertcat(*parts))
    return _build(xi, ca.vertcat(p, xfix), substituted, None, max_iter,
                  options or SolverOptions())


def safe_response_problem(model: Model, n_others: int, steps: int, max_iter: int,
                          substeps: int = 1, n_constrained: int | None = None,
                          options: SolverOptions | None = None,
                          cover: bool = False) -> LocalProblem:
    """The corrector's ego best response to a fixed prediction (eq. 17) with safety (eq. 25).

    Each other agent's reachable set at step k is a *capsule*: the segment
    ``p_j,k + s u_j, |s| <= h_j,k`` inflated by the radius ``rho_j,k`` (a Euclidean ball
    when ``h = 0``, a segment along a path agent's path when ``rho = 0``).

    Parameters, in order: the ego's parameter row; the others' predicted positions
    ``(M, T, 2)`` flattened row-major; the radii ``rho`` ``(M, T)``; the half-lengths
    ``h`` ``(M, T)``; the axes ``u`` ``(M, 2)``; then ``(dt, d_d^2, delta, d_safe,
    use_constraints)``. Constraints ``g >= 0`` are ``|q - clip(q.u, -h, h) u|^2 -
    (d_safe + rho)^2`` with ``q = p_e,k - p_j,k`` for k = 2..T (the step-1 position does
    not depend on the action), multiplied by ``use_constraints`` (0 turns them off).
    With ``substeps`` n > 1 they are also imposed at ``n - 1`` points between each pair of
    steps (linear interpolation of both positions and of the radii and half-lengths), and
    each point keeps ``|q|^2 - |chord|^2 / 4 >= (d_safe + rho)^2``, the chord being the
    relative motion since the previous point, so the distance cannot dip in between
    (n = 1: the steps alone, as in the paper).

    ``n_constrained`` (default all): only the first ``n_constrained`` others get
    constraints; every other's ``J_ij`` stays in the objective. The corrector orders the
    others so the ones whose reachable set the ego's box can reach come first; an answer
    that violates a left-out constraint is re-solved with all of them (the QP of 2
    variables and 228 constraints at N = 20 costs ~60 ms per solve).

    ``cover``: the "others" are circle pairs of a footprint cover (corrector.cover_others):
    two more parameter vectors follow the globals, each other's own safe distance
    ``need`` ``(M,)`` (replacing ``d_safe``) and the weight ``w`` ``(M,)`` of its
    ``J_ij`` term (the mean over circle pairs).
    """
    n_con = n_others if n_constrained is None else max(0, min(n_others, int(n_constrained)))
    xe = ca.SX.sym("ae", model.dim)
    row = ca.SX.sym("P", N_PARAM)
    others = ca.SX.sym("o", n_others * steps * 2)
    radii = ca.SX.sym("r", n_others * steps)
    halves = ca.SX.sym("h", n_others * steps)
    axes = ca.SX.sym("u", n_others * 2)
    glob = ca.SX.sym("g", 5)
    needs = ca.SX.sym("n", n_others if cover else 0)
    weights = ca.SX.sym("w", n_others if cover else 0)
    acc = _world_accel(model, xe, row[4:6])
    traj = _rollout(row[0:2], row[2:4], acc, glob[0], steps)
    f = row[9] * _self_cost(row, traj)
    f, g = _others_terms(traj, f, (others, radii, halves, needs, weights), cover,
                         lambda j, k: axes[2 * j:2 * j + 2], glob, n_con, substeps)
    p = ca.vertcat(row, others, radii, halves, axes, glob, needs, weights)
    return _build(xe, p, f, ca.vertcat(*g) if g else None, max_iter,
                  options or SolverOptions())


def _others_terms(traj: list[tuple[ca.SX, ca.SX]], f: ca.SX, syms: tuple[ca.SX, ...],
                  cover: bool, axis: Any, glob: ca.SX, n_con: int, substeps: int
                  ) -> tuple[ca.SX, list[ca.SX]]:
    """The safe problem's ``J_ij`` terms (added to ``f``) and capsule constraints; ``syms``
    the others' positions, radii, half-lengths, needs and weights; ``axis(j, k)`` other
    ``j``'s capsule axis at the points between steps ``k - 1`` and ``k`` (0-based)."""
    others, radii, halves, needs, weights = syms
    steps = len(traj)
    n_others = int(radii.numel()) // steps
    dd2, delta, dsafe, use = glob[1], glob[2], glob[3], glob[4]
    g = []
    for j in range(n_others):
        dsafe_j = needs[j] if cover else dsafe
        rel = []
        for k, (pos, _) in enumerate(traj):
            base = (j * steps + k) * 2
            d = pos - others[base:base + 2]
            rel.append(d)
            term = dd2 / (ca.dot(d, d) + delta)
            f = f + (weights[j] * term if cover else term)
        last = rel[0]  # the step-1 point: fixed, not constrained
        for k in range(1, steps if j < n_con else 1):
            at, prev = j * steps + k, j * steps + k - 1
            u = axis(j, k)
            for i in range(1, substeps + 1):
                lam = i / substeps
                d = (1.0 - lam) * rel[k - 1] + lam * rel[k]
                half = (1.0 - lam) * halves[prev] + lam * halves[at]
                rad = dsafe_j + (1.0 - lam) * radii[prev] + lam * radii[at]
                s = ca.fmin(ca.fmax(ca.dot(d, u), -half), half)
                q = d - s * u
                gk = ca.dot(q, q) - rad * rad
                if substeps > 1:  # the distance cannot dip below sqrt(|q|^2 - |chord|^2/4)
                    chord = d - last
                    gk = gk - 0.25 * ca.dot(chord, chord)
                g.append(use * gk)
                last = d
    return f, g


def curved_safe_problem(model: Model, n_others: int, steps: int, max_iter: int,
                        substeps: int, n_constrained: int, edges: bool, cover: bool = False,
                        options: SolverOptions | None = None) -> LocalProblem:
    """:func:`safe_response_problem` for a curved game (:mod:`.frenet`): the ego's rollout
    and cost in its per-step frames, each other's capsule axis per step, and, with
    ``edges``, the ego's corridor ``lo_k <= l_k <= hi_k`` (k = 2..T, its lateral offset,
    linear in the action) as constraints after the capsules'.

    Parameters, in order: the ego's row; its frame rows ``(T, N_FRAME)``; the others'
    positions ``(M, T, 2)``; ``rho`` and ``h`` ``(M, T)``; the axes ``(M, T, 2)``; then
    ``(dt, d_d^2, delta, d_safe, use_constraints)``; with ``cover`` the needs and weights
    of :func:`safe_response_problem`."""
    n_con = max(0, min(n_others, int(n_constrained)))
    xe = ca.SX.sym("ae", model.dim)
    row = ca.SX.sym("P", N_PARAM)
    frames = ca.SX.sym("Fr", steps * N_FRAME)
    others = ca.SX.sym("o", n_others * steps * 2)
    radii = ca.SX.sym("r", n_others * steps)
    halves = ca.SX.sym("h", n_others * steps)
    axes = ca.SX.sym("u", n_others * steps * 2)
    glob = ca.SX.sym("g", 5)
    needs = ca.SX.sym("n", n_others if cover else 0)
    weights = ca.SX.sym("w", n_others if cover else 0)
    fr = _frame_rows(frames, 0, steps)
    traj = _curved_rollout(model, row, fr, xe, glob[0])
    f = row[9] * _curved_self_cost(row, fr, traj)
    f, g = _others_terms(traj, f, (others, radii, halves, needs, weights), cover,
                         lambda j, k: axes[2 * (j * steps + k):2 * (j * steps + k) + 2],
                         glob, n_con, substeps)
    if edges:
        for k in range(1, steps):
            u = fr[k][8:10]
            lat = ca.dot(traj[k][0] - fr[k][10:12], ca.vertcat(-u[1], u[0]))
            g += [glob[4] * (fr[k][13] - lat), glob[4] * (lat - fr[k][12])]
    p = ca.vertcat(row, frames, others, radii, halves, axes, glob, needs, weights)
    return _build(xe, p, f, ca.vertcat(*g) if g else None, max_iter,
                  options or SolverOptions())


class ProblemCache:
    """Built problems keyed by structure; build once, reuse every tick. Thread-safe.

    Every problem is built with ``options`` (its QP and IPOPT caps and tolerances); the
    options that choose a path at solve time are the caller's (``LocalProblem.solve``)."""

    def __init__(self, max_iter: int, options: SolverOptions | None = None) -> None:
        self.max_iter = max_iter
        self.options = options if options is not None else SolverOptions()
        self._items: dict[tuple[Any, ...], LocalProblem] = {}
        self._lock = threading.Lock()

    def get(self, key: tuple[Any, ...]) -> LocalProblem:
        with self._lock:
            prob = self._items.get(key)
            if prob is None:
                kind = key[0]
                opts = self.options
                curved = key[-1] == "curved"  # a curved game's (core/frenet.py)
                if kind == "potential":
                    prob = potential_problem(key[1], key[2], self.max_iter, opts,
                                             curved=curved)
                elif kind == "potential_cover":  # (kind, models, steps, circles)
                    prob = potential_problem(key[1], key[2], self.max_iter, opts, key[3],
                                             curved)
                elif kind == "best_response":
                    prob = best_response_problem(key[1], key[2], key[3], self.max_iter, opts,
                                                 curved=curved)
                elif kind == "best_response_cover":  # (kind, models, steps, agent, circles)
                    prob = best_response_problem(key[1], key[2], key[3], self.max_iter, opts,
                                                 key[4], curved)
                elif kind == "safe_curved":  # (kind, model, M, T, n_sub, n_con, edges, cover)
                    prob = curved_safe_problem(key[1], key[2], key[3], self.max_iter,
                                               key[4], key[5], key[6], key[7], options=opts)
                elif kind in ("safe", "safe_cover"):
                    n_con = key[5] if len(key) > 5 else None
                    prob = safe_response_problem(key[1], key[2], key[3], self.max_iter,
                                                 key[4], n_con, options=opts,
                                                 cover=kind == "safe_cover")
                else:  # pragma: no cover
                    raise KeyError(key)
                self._items[key] = prob
                blas.limit_threads(opts.blas_threads)  # IPOPT's plugin brings its own BLAS
            return prob

    def __len__(self) -> int:
        return len(self._items)
