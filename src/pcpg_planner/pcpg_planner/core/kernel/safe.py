"""Compiled corrector: the grid screen of the ego's safe best response and its SQP polish.

The ego's problem (eq. 17 with the Theorem 3 constraints, as
:func:`~pcpg_planner.core.nlp.safe_response_problem` states it): minimise
``theta J_self(a) + sum_j sum_k d_d^2 / (|p_e,k(a) - p_j,k|^2 + delta)`` over the ego's
box, subject to ``g = |q|^2 - (d_safe + rho)^2 - |chord|^2 / 4 >= 0`` at every constraint
point of every other agent (``q`` the offset from the capsule's axis segment, the chord
term only with substeps). The ego's action has one or two components, so:

* the screen evaluates the cost and each other's margin at every grid action
  (:func:`screen`, the reference's ``evaluate``);
* the polish is an SQP with the exact Hessian of the Lagrangian (its eigenvalues
  reflected and floored, so each QP is strictly convex) and an l1 merit line search. Its QP
  has one or two variables: the minimiser over the polygon (interval) of the linearised
  constraints is among the unconstrained minimiser, the minimisers on each constraint's
  line and the vertices of two lines, so the QP is solved exactly by checking those with
  non-negative multipliers and keeping the feasible one of least value. Linearised
  constraints that hold everywhere in the box are dropped first.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..game import FloatArray
from .jit import njit

__all__ = ["EgoArrays", "polish_points", "screen", "sqp_from", "sqp_polish"]

#: Stationarity tolerance of the SQP polish: the inf-norm of the Lagrangian's gradient
#: (CasADi's ``tol_du`` of the reference problems, SolverOptions.sqp_tol_du default).
KKT_TOL = 1e-9


class EgoArrays(NamedTuple):
    """The ego's problem as flat arrays (one corrector decision)."""

    amap: FloatArray  #: (dim, 2) ego action -> world acceleration
    u: FloatArray  #: (2,) ego lane direction
    nrm: FloatArray  #: (2,) lane normal
    quad: FloatArray  #: (5,) the ego's A_s, B_s, A_l, B_l, C
    theta: float
    cpos: FloatArray  #: (T,)
    rel0: FloatArray  #: (M, T, 2) ego zero-action position minus the others' predictions
    interp: FloatArray  #: (S + 1, T) constraint points as weights of the steps
    pk: np.ndarray  #: (S + 1,) int64: point t lies between steps pk[t] and pk[t] + 1
    pw: FloatArray  #: (S + 1,) the weight of step pk[t] + 1 (interp's two entries)
    need: FloatArray  #: (M, S) d_safe + rho at the points 1..S
    half: FloatArray  #: (M, S) capsule half-lengths at the points 1..S
    axes: FloatArray  #: (M, 2) capsule axes
    capsules: bool  #: some half-length is positive
    chord: bool  #: substeps > 1: the chord term is in the constraints
    dd2: float
    delta: float
    #: a path ego brakes to a standstill, it does not back up (the reference's
    #: ``EgoScreen``): an action with ``v0 + T dt a < 0`` is judged on that motion
    standstill: bool
    v0: float  #: the ego's speed along its path, floored at 0
    dt: float
    vd: float  #: its desired speed
    r_lon: float  #: its cost's r_lon and q_lon (times theta where used)
    q_lon: float
    lon0: FloatArray  #: (T,) zero-action longitudinal offsets from its lane point


@njit
def _acc(a: FloatArray, e: EgoArrays) -> tuple[float, float]:
    ax = ay = 0.0
    for c in range(a.size):
        ax += a[c] * e.amap[c, 0]
        ay += a[c] * e.amap[c, 1]
    return ax, ay


@njit
def _cost(e: EgoArrays, ax: float, ay: float, off: FloatArray, moved: bool) -> float:
    """The ego's cost at the world acceleration ``(ax, ay)``; with ``moved`` its positions
    moved by ``off`` (T,) along its path (without the own-cost change, :func:`_standstill`)."""
    s = ax * e.u[0] + ay * e.u[1]
    lat = ax * e.nrm[0] + ay * e.nrm[1]
    q = e.quad
    f = e.theta * ((q[0] * s + q[1]) * s + (q[2] * lat + q[3]) * lat + q[4])
    for j in range(e.rel0.shape[0]):
        for k in range(e.cpos.size):
            dx = e.rel0[j, k, 0] + e.cpos[k] * ax
            dy = e.rel0[j, k, 1] + e.cpos[k] * ay
            if moved:
                dx += off[k] * e.u[0]
                dy += off[k] * e.u[1]
            f += e.dd2 / (dx * dx + dy * dy + e.delta)
    return float(f)


@njit
def _standstill(e: EgoArrays, a: float, off: FloatArray) -> float:
    """For a path ego's action ``a`` whose rollout would back up: ``off`` (T,) how far
    ahead of the rollout the standstill motion is at steps 1..T
    (``corrector.standstill_offsets``), and the change of its own cost (the reference's
    ``EgoScreen.evaluate``: speeds floored at 0, positions moved by ``off``)."""
    steps = e.cpos.size
    acc_off = 0.0
    dv = dl = 0.0
    for k in range(steps):
        v_m = e.v0 + k * e.dt * a  # the speed at the start of step k + 1
        acc_off += max(-v_m, 0.0)
        off[k] = e.dt * acc_off
        vk = e.v0 + (k + 1) * e.dt * a
        dv += (max(vk, 0.0) - e.vd) ** 2 - (vk - e.vd) ** 2
        lon = e.lon0[k] + e.cpos[k] * a
        dl += (lon + off[k]) ** 2 - lon ** 2
    return e.theta * (e.r_lon * dv + e.q_lon * dl)


@njit
def _margins(e: EgoArrays, ax: float, ay: float, out: FloatArray, dxs: FloatArray,
             dys: FloatArray, off: FloatArray, moved: bool) -> None:
    """Each other's least clearance minus ``d_safe + rho`` over the points 1..S (inf for
    a horizon without such points), as the reference's ``evaluate``: point ``t`` is
    ``(1 - w_t) d[k_t] + w_t d[k_t + 1]`` of the relative positions ``d`` of the steps.
    ``dxs`` and ``dys`` are ``(T + 1,)`` scratch arrays (allocated once per screen);
    with ``moved`` the ego's positions are moved by ``off`` (T,) along its path."""
    m, steps = e.rel0.shape[0], e.cpos.size
    n_pts = e.pk.size
    dxs[steps] = dys[steps] = 0.0  # (weight 0: point 0 reads one step past k = 0 only)
    for j in range(m):
        out[j] = np.inf
        if n_pts < 2:
            continue
        for k in range(steps):
            dxs[k] = e.rel0[j, k, 0] + e.cpos[k] * ax
            dys[k] = e.rel0[j, k, 1] + e.cpos[k] * ay
            if moved:
                dxs[k] += off[k] * e.u[0]
                dys[k] += off[k] * e.u[1]
        px_prev = py_prev = 0.0
        ux, uy = e.axes[j, 0], e.axes[j, 1]
        for t in range(n_pts):
            k, w = e.pk[t], e.pw[t]
            px = dxs[k] * (1.0 - w) + dxs[k + 1] * w
            py = dys[k] * (1.0 - w) + dys[k + 1] * w
            if t > 0:
                dip = 0.0
                if e.chord:
                    dip = 0.25 * ((px - px_prev) ** 2 + (py - py_prev) ** 2)
                dx, dy = px, py
                if e.capsules:
                    h = e.half[j, t - 1]
                    sc = min(max(dx * ux + dy * uy, -h), h)
                    dx = dx - sc * ux
                    dy = dy - sc * uy
                clear = np.sqrt(max(dx * dx + dy * dy - dip, 0.0))
                out[j] = min(out[j], clear - e.need[j, t - 1])
            px_prev, py_prev = px, py


@njit
def screen(actions: FloatArray, e: EgoArrays) -> tuple[FloatArray, FloatArray]:
    """Cost ``(B,)`` and each other's margin ``(B, M)`` of a batch of ego actions (a path
    ego's action that would back up judged on its standstill motion)."""
    b_n = actions.shape[0]
    cost = np.empty(b_n)
    margin = np.empty((b_n, e.rel0.shape[0]))
    steps = e.cpos.size
    dxs = np.empty(steps + 1)
    dys = np.empty(steps + 1)
    off = np.zeros(steps)
    for b in range(b_n):
        ax, ay = _acc(actions[b], e)
        moved = e.standstill and e.v0 + steps * e.dt * actions[b, 0] < 0.0
        if moved:
            change = _standstill(e, actions[b, 0], off)
            cost[b] = _cost(e, ax, ay, off, True) + change
        else:
            cost[b] = _cost(e, ax, ay, off, False)
        _margins(e, ax, ay, margin[b], dxs, dys, off, moved)
    return cost, margin


@njit
def _cost_derivs(e: EgoArrays, ax: float, ay: float) -> tuple[float, FloatArray, FloatArray]:
    """Cost, gradient and Hessian with respect to the world acceleration."""
    ux, uy, nx, ny = e.u[0], e.u[1], e.nrm[0], e.nrm[1]
    s = ax * ux + ay * uy
    lat = ax * nx + ay * ny
    q = e.quad
    th = e.theta
    f = th * ((q[0] * s + q[1]) * s + (q[2] * lat + q[3]) * lat + q[4])
    ds, dl = th * (2.0 * q[0] * s + q[1]), th * (2.0 * q[2] * lat + q[3])
    grad = np.array([ds * ux + dl * nx, ds * uy + dl * ny])
    hs, hl = 2.0 * th * q[0], 2.0 * th * q[2]
    hess = np.array([[hs * ux * ux + hl * nx * nx, hs * ux * uy + hl * nx * ny],
                     [hs * ux * uy + hl * nx * ny, hs * uy * uy + hl * ny * ny]])
    for j in range(e.rel0.shape[0]):
        for k in range(e.cpos.size):
            c = e.cpos[k]
            dx = e.rel0[j, k, 0] + c * ax
            dy = e.rel0[j, k, 1] + c * ay
            inv = 1.0 / (dx * dx + dy * dy + e.delta)
            f += e.dd2 * inv
            w1 = -2.0 * e.dd2 * inv * inv
            w2 = 8.0 * e.dd2 * inv * inv * inv
            grad[0] += c * w1 * dx
            grad[1] += c * w1 * dy
            c2 = c * c
            hess[0, 0] += c2 * (w1 + w2 * dx * dx)
            hess[0, 1] += c2 * w2 * dx * dy
            hess[1, 0] += c2 * w2 * dx * dy
            hess[1, 1] += c2 * (w1 + w2 * dy * dy)
    return f, grad, hess


@njit
def _constraints(e: EgoArrays, pr: FloatArray, cp: FloatArray, ax: float, ay: float,
                 val: FloatArray, grad: FloatArray, hess: FloatArray, want: bool) -> None:
    """Constraint values ``g`` (M * S,), and (``want``) their gradients and Hessians with
    respect to the world acceleration. Point ``t`` of other ``j`` is the affine
    ``pr[j, t] + cp[t] a``."""
    m = e.rel0.shape[0]
    n_pts = cp.size
    r = 0
    for j in range(m):
        for t in range(1, n_pts):
            dx = pr[j, t, 0] + cp[t] * ax
            dy = pr[j, t, 1] + cp[t] * ay
            qx, qy = dx, dy
            inside = False
            if e.capsules:
                h = e.half[j, t - 1]
                s = dx * e.axes[j, 0] + dy * e.axes[j, 1]
                inside = -h < s < h
                sc = min(max(s, -h), h)
                qx = dx - sc * e.axes[j, 0]
                qy = dy - sc * e.axes[j, 1]
            need = e.need[j, t - 1]
            g = qx * qx + qy * qy - need * need
            c = cp[t]
            gx, gy = 2.0 * c * qx, 2.0 * c * qy
            h00 = h11 = 2.0 * c * c
            h01 = 0.0
            if inside:  # q is the offset normal to the axis: the Hessian projects on it
                ux, uy = e.axes[j, 0], e.axes[j, 1]
                h00 = 2.0 * c * c * (1.0 - ux * ux)
                h11 = 2.0 * c * c * (1.0 - uy * uy)
                h01 = -2.0 * c * c * ux * uy
            if e.chord:
                cx = dx - (pr[j, t - 1, 0] + cp[t - 1] * ax)
                cy = dy - (pr[j, t - 1, 1] + cp[t - 1] * ay)
                cd = c - cp[t - 1]
                g -= 0.25 * (cx * cx + cy * cy)
                gx -= 0.5 * cd * cx
                gy -= 0.5 * cd * cy
                h00 -= 0.5 * cd * cd
                h11 -= 0.5 * cd * cd
            val[r] = g
            if want:
                grad[r, 0], grad[r, 1] = gx, gy
                hess[r, 0, 0], hess[r, 0, 1] = h00, h01
                hess[r, 1, 0], hess[r, 1, 1] = h01, h11
            r += 1


@njit
def _to_action(e: EgoArrays, v: FloatArray) -> FloatArray:
    dim = e.amap.shape[0]
    out = np.empty(dim)
    for c in range(dim):
        out[c] = e.amap[c, 0] * v[0] + e.amap[c, 1] * v[1]
    return out


@njit
def _to_action_h(e: EgoArrays, h: FloatArray) -> FloatArray:
    dim = e.amap.shape[0]
    out = np.empty((dim, dim))
    for a in range(dim):
        for b in range(dim):
            s = 0.0
            for p in range(2):
                for q in range(2):
                    s += e.amap[a, p] * h[p, q] * e.amap[b, q]
            out[a, b] = s
    return out


@njit
def _qp(bmat: FloatArray, gvec: FloatArray, rows: FloatArray, rhs: FloatArray,
        n_rows: int) -> tuple[FloatArray, FloatArray, bool]:
    """``min 0.5 d'Bd + g'd`` s.t. ``rows[i] d + rhs[i] >= 0`` (i < n_rows), for one or two
    variables and a positive definite ``B``: ``(d, multipliers, feasible)``."""
    dim = gvec.size
    if dim == 1:
        binv = np.array([[1.0 / bmat[0, 0]]])
    else:
        det = bmat[0, 0] * bmat[1, 1] - bmat[0, 1] * bmat[1, 0]
        binv = np.array([[bmat[1, 1], -bmat[0, 1]], [-bmat[1, 0], bmat[0, 0]]]) / det
    d0 = -(binv @ gvec)
    tol = 1e-10
    best = np.inf
    best_d = np.zeros(dim)
    best_mu = np.zeros(n_rows)
    found = False

    def value(d: FloatArray) -> float:
        return float(0.5 * (d @ (bmat @ d)) + gvec @ d)

    def feasible(d: FloatArray) -> bool:
        for i in range(n_rows):
            s = rhs[i]
            for c in range(dim):
                s += rows[i, c] * d[c]
            if s < -tol * (1.0 + abs(rhs[i])):
                return False
        return True

    if feasible(d0):
        return d0, np.zeros(n_rows), True
    for i in range(n_rows):  # one active constraint
        a = rows[i, :dim]
        ba = binv @ a
        den = a @ ba
        if den <= 1e-300:
            continue
        t = -(rhs[i] + a @ d0) / den
        if t < 0.0:
            continue
        d = d0 + t * ba
        if feasible(d):
            v = value(d)
            if v < best:
                best, best_d, found = v, d, True
                best_mu = np.zeros(n_rows)
                best_mu[i] = t
    if dim == 2:  # two active constraints: a vertex
        for i in range(n_rows):
            for j in range(i + 1, n_rows):
                a0, a1 = rows[i, 0], rows[i, 1]
                b0, b1 = rows[j, 0], rows[j, 1]
                det = a0 * b1 - a1 * b0
                if abs(det) <= 1e-14 * (abs(a0 * b1) + abs(a1 * b0)) or det == 0.0:
                    continue
                d = np.array([(-rhs[i] * b1 + rhs[j] * a1) / det,
                              (-rhs[j] * a0 + rhs[i] * b0) / det])
                r = bmat @ d + gvec  # = mu_i a_i + mu_j a_j
                mu_i = (r[0] * b1 - r[1] * b0) / det
                mu_j = (a0 * r[1] - a1 * r[0]) / det
                if mu_i < -1e-12 or mu_j < -1e-12:
                    continue
                if feasible(d):
                    v = value(d)
                    if v < best:
                        best, best_d, found = v, d, True
                        best_mu = np.zeros(n_rows)
                        best_mu[i], best_mu[j] = max(mu_i, 0.0), max(mu_j, 0.0)
    return best_d, best_mu, found


@njit
def _pd(h: FloatArray) -> FloatArray:
    """``h`` with its eigenvalues reflected and floored (a strictly convex model)."""
    lam, vec = np.linalg.eigh(h)
    big = 0.0
    for a in range(lam.size):
        big = max(big, abs(lam[a]))
    floor = max(1e-8 * big, 1e-10)
    for a in range(lam.size):
        lam[a] = max(abs(lam[a]), floor)
    return np.asarray((vec * lam) @ vec.T)


@njit
def _merit_terms(e: EgoArrays, pr: FloatArray, cp: FloatArray, a: FloatArray,
                 n_con: int, val: FloatArray, dummy_g: FloatArray,
                 dummy_h: FloatArray) -> tuple[float, float]:
    ax, ay = _acc(a, e)
    f = _cost(e, ax, ay, e.cpos, False)  # (the affine rollout: no offsets read)
    viol = 0.0
    if n_con:
        _constraints(e, pr, cp, ax, ay, val, dummy_g, dummy_h, False)
        for r in range(n_con):
            viol += max(0.0, -val[r])
    return f, viol


@njit
def polish_points(e: EgoArrays) -> tuple[FloatArray, FloatArray]:
    """The constraint points as affine functions of the ego's world acceleration, point
    ``t`` of other ``j`` being ``pr[j, t] + cp[t] a``: ``(cp (S + 1,), pr (M, S + 1, 2))``
    (the same for every polish of one decision)."""
    m = e.rel0.shape[0]
    n_pts = e.interp.shape[0]
    cp = e.interp @ e.cpos  # (S + 1,)
    pr = np.empty((m, n_pts, 2))
    for j in range(m):
        for t in range(n_pts):
            for c in range(2):
                s = 0.0
                for k in range(e.cpos.size):
                    s += e.interp[t, k] * e.rel0[j, k, c]
                pr[j, t, c] = s
    return cp, pr


@njit
def sqp_polish(x0: FloatArray, lo: FloatArray, hi: FloatArray, e: EgoArrays,
               constrained: bool, max_iter: int) -> tuple[FloatArray, bool, int]:
    """Local SQP of the ego's safe problem from ``x0``: ``(x, converged, iterations)``.

    Converged: the QP step is below ``1e-10`` (relative) or the Lagrangian's gradient
    below :data:`KKT_TOL`, with every constraint met to ``1e-9``; not converged: an
    infeasible QP, a line search that cannot lower the merit function, or ``max_iter``
    iterations."""
    cp, pr = polish_points(e)
    return sqp_from(x0, lo, hi, e, constrained, max_iter, cp, pr)


@njit
def sqp_from(x0: FloatArray, lo: FloatArray, hi: FloatArray, e: EgoArrays,
             constrained: bool, max_iter: int, cp: FloatArray, pr: FloatArray
             ) -> tuple[FloatArray, bool, int]:
    """:func:`sqp_polish` given the decision's :func:`polish_points`."""
    dim = x0.size
    m = e.rel0.shape[0]
    n_pts = e.interp.shape[0]
    n_con = m * (n_pts - 1) if constrained else 0
    val = np.empty(max(n_con, 1))
    cgrad = np.empty((max(n_con, 1), 2))
    chess = np.empty((max(n_con, 1), 2, 2))
    lam = np.zeros(max(n_con, 1))
    rows = np.empty((n_con + 2 * dim, dim))
    rhs = np.empty(n_con + 2 * dim)
    kept = np.empty(n_con + 2 * dim, dtype=np.int64)
    x = np.empty(dim)
    for c in range(dim):
        x[c] = min(max(x0[c], lo[c]), hi[c])
    # buffers reused across iterations (the same values as fresh arrays each time)
    xn = np.empty(dim)
    grow = np.empty(dim)
    mu_nl = np.zeros(max(n_con, 1))
    penalty = 0.0
    for it in range(max_iter):
        ax, ay = _acc(x, e)
        f, g_acc, h_acc = _cost_derivs(e, ax, ay)
        hl = h_acc.copy()
        if n_con:
            _constraints(e, pr, cp, ax, ay, val, cgrad, chess, True)
            for r in range(n_con):  # hl -= lam[r] * chess[r], element by element
                for a in range(2):
                    for b in range(2):
                        hl[a, b] -= lam[r] * chess[r, a, b]
        gvec = _to_action(e, g_acc)
        bmat = _pd(_to_action_h(e, hl))
        # the QP's rows: linearised constraints that can bind within the box, then the box
        n_rows = 0
        viol = 0.0
        for r in range(n_con):
            viol += max(0.0, -val[r])
            for c in range(dim):  # _to_action(e, cgrad[r])
                grow[c] = e.amap[c, 0] * cgrad[r, 0] + e.amap[c, 1] * cgrad[r, 1]
            least = val[r]
            for c in range(dim):
                least += min(grow[c] * (lo[c] - x[c]), grow[c] * (hi[c] - x[c]))
            if least > 0.0:
                continue
            rows[n_rows, :] = grow
            rhs[n_rows] = val[r]
            kept[n_rows] = r
            n_rows += 1
        n_nl = n_rows
        for c in range(dim):
            rows[n_rows, :] = 0.0
            rows[n_rows, c] = 1.0
            rhs[n_rows] = x[c] - lo[c]
            kept[n_rows] = -1
            n_rows += 1
            rows[n_rows, :] = 0.0
            rows[n_rows, c] = -1.0
            rhs[n_rows] = hi[c] - x[c]
            kept[n_rows] = -1
            n_rows += 1
        d, mu, ok = _qp(bmat, gvec, rows, rhs, n_rows)
        if not ok:
            return x, False, it
        mu_nl[:] = 0.0
        big_mu = 0.0
        for r in range(n_nl):
            mu_nl[kept[r]] = mu[r]
            big_mu = max(big_mu, mu[r])
        step = 0.0
        size = 1.0
        for c in range(dim):
            step = max(step, abs(d[c]))
            size = max(size, abs(x[c]))
        # B d = A'mu - g: the QP step's size in the gradient's units is the Lagrangian's
        # gradient at x (what CasADi's sqpmethod measures against tol_du)
        resid = 0.0
        bd = bmat @ d
        for c in range(dim):
            resid = max(resid, abs(bd[c]))
        if (step <= 1e-10 * size or resid <= KKT_TOL) and viol <= 1e-9:
            return x, True, it
        penalty = max(penalty, 1.5 * big_mu + 1e-8)
        phi = f + penalty * viol
        slope = float(gvec @ d) - penalty * viol
        alpha = 1.0
        accepted = False
        # a decrease the merit function cannot resolve (below its rounding) is not
        # searched for: the full step is taken
        tiny = -slope <= 1e-13 * (1.0 + abs(phi))
        for _ in range(40):
            for c in range(dim):
                xn[c] = min(max(x[c] + alpha * d[c], lo[c]), hi[c])
            fn, vn = _merit_terms(e, pr, cp, xn, n_con, val, cgrad, chess)
            if fn + penalty * vn <= phi + 1e-4 * alpha * min(slope, 0.0) or \
                    (tiny and vn <= max(viol, 1e-9)):
                accepted = True
                break
            alpha *= 0.5
        if not accepted:
            return x, (step <= 1e-7 * size or resid <= KKT_TOL) and viol <= 1e-9, it
        for r in range(n_con):
            lam[r] += alpha * (mu_nl[r] - lam[r])
        x, xn = xn, x  # the accepted point; the old one's buffer takes the next trial
    return x, False, max_iter
