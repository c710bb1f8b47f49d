"""Compiled potential: ``F`` of a batch, its derivatives, the unilateral (Nash) screen and
the projected Newton method, over the flat constants of :class:`GameArrays`.

The math is that of :class:`~pcpg_planner.core.game.Game` (eqs. 33-37 and 10) and
:mod:`~pcpg_planner.core.newton`, written as loops over agents, pairs and steps: an agent
``i``'s world acceleration is ``(x[s_i], x[s_i + 1])`` (planar) or ``x[s_i] u_i`` (path);
its own cost is the exact quadratic ``(A_s s + B_s) s + (A_l l + B_l) l + C`` in
``s = a.u_i`` and ``l = a.n_i`` (``quad``); each pair adds
``sum_k d_d^2 / (|p_i,k - p_j,k|^2 + delta)`` with
``p_i,k - p_j,k = (p0_i,k - p0_j,k) + c_k (a_i - a_j)``. Only the order of the sums
differs from the NumPy reference, so values agree to rounding (tests/core/test_kernel.py).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..game import FloatArray, Game, Model
from .jit import njit

__all__ = ["GameArrays", "arrays_of", "box_newton", "derivatives", "potential_batch",
           "potential_one", "self_quad", "unilateral_best"]


class GameArrays(NamedTuple):
    """One game's constants as flat arrays (what every kernel function reads)."""

    start: np.ndarray  #: (N,) int64: first action component of each agent
    path: np.ndarray  #: (N,) bool: the agent moves on its path (one component)
    u: FloatArray  #: (N, 2) lane direction
    nrm: FloatArray  #: (N, 2) lane normal rot90(u)
    theta: FloatArray  #: (N,)
    quad: FloatArray  #: (5, N) A_s, B_s, A_l, B_l, C of each agent's own cost
    cpos: FloatArray  #: (T,) c_k = dt^2 k (k - 1) / 2
    pos0: FloatArray  #: (T, N, 2) positions with zero action
    dd2: float  #: d_d^2
    delta: float


def arrays_of(game: Game) -> GameArrays:
    """The kernel's view of ``game``: its parameter rows and its rollout constants, and
    the own-cost quadratics computed here (:func:`self_quad`, compiled) rather than by
    the game's NumPy constants."""
    par = game.params
    roll = game._roll
    start = np.cumsum((0, *game.dims[:-1])).astype(np.int64)
    path = np.array([m is Model.PATH for m in game.models], dtype=np.bool_)
    u = np.ascontiguousarray(par[:, 4:6])
    nrm = np.ascontiguousarray(np.stack([-u[:, 1], u[:, 0]], axis=1))
    return GameArrays(start, path, u, nrm, np.ascontiguousarray(par[:, 9]),
                      self_quad(np.ascontiguousarray(par), roll.cpos, roll.cvel, roll.pos0),
                      roll.cpos, roll.pos0, float(game.comfort_distance**2),
                      float(game.delta))


@njit
def self_quad(par: FloatArray, cpos: FloatArray, cvel: FloatArray, pos0: FloatArray
              ) -> FloatArray:
    """``(5, N)`` coefficients ``A_s, B_s, A_l, B_l, C`` of each agent's own cost (eq. 35)
    as a quadratic in ``s = a.u`` and ``l = a.n`` (the math of ``game._self_quad_of``):
    ``sum_k w (z0_k + c_k s)^2 = s^2 w sum c_k^2 + s 2 w sum c_k z0_k + w sum z0_k^2``."""
    n, steps = par.shape[0], cpos.size
    s_cp2 = s_cv2 = s_cv = 0.0
    for k in range(steps):
        s_cp2 += cpos[k] * cpos[k]
        s_cv2 += cvel[k] * cvel[k]
        s_cv += cvel[k]
    out = np.empty((5, n))
    for i in range(n):
        ux, uy = par[i, 4], par[i, 5]
        nx, ny = -uy, ux
        vlon0 = (par[i, 2] * ux + par[i, 3] * uy) - par[i, 8]
        vlat0 = par[i, 2] * nx + par[i, 3] * ny
        q_lon, q_lat, r_lon, r_lat = par[i, 10], par[i, 11], par[i, 12], par[i, 13]
        c_lon = c_lat = z_lon = z_lat = 0.0
        for k in range(steps):
            dx, dy = pos0[k, i, 0] - par[i, 6], pos0[k, i, 1] - par[i, 7]
            lon0 = dx * ux + dy * uy
            lat0 = dx * nx + dy * ny
            c_lon += cpos[k] * lon0
            c_lat += cpos[k] * lat0
            z_lon += lon0 * lon0
            z_lat += lat0 * lat0
        out[0, i] = q_lon * s_cp2 + r_lon * s_cv2
        out[1, i] = 2.0 * (q_lon * c_lon + r_lon * s_cv * vlon0)
        out[2, i] = q_lat * s_cp2 + r_lat * s_cv2
        out[3, i] = 2.0 * (q_lat * c_lat + r_lat * s_cv * vlat0)
        out[4, i] = q_lon * z_lon + q_lat * z_lat + steps * (r_lon * vlon0 * vlon0
                                                            + r_lat * vlat0 * vlat0)
    return out


@njit
def _accel(x: FloatArray, g: GameArrays, acc: FloatArray) -> None:
    """World accelerations ``acc`` (N, 2) of the joint action ``x``."""
    for i in range(g.start.size):
        s = g.start[i]
        if g.path[i]:
            acc[i, 0] = x[s] * g.u[i, 0]
            acc[i, 1] = x[s] * g.u[i, 1]
        else:
            acc[i, 0] = x[s]
            acc[i, 1] = x[s + 1]


@njit
def _self_term(g: GameArrays, i: int, ax: float, ay: float) -> float:
    s = ax * g.u[i, 0] + ay * g.u[i, 1]
    lat = ax * g.nrm[i, 0] + ay * g.nrm[i, 1]
    q = g.quad
    return float(g.theta[i] * ((q[0, i] * s + q[1, i]) * s
                               + (q[2, i] * lat + q[3, i]) * lat + q[4, i]))


@njit
def _pair_term(g: GameArrays, i: int, j: int, rx: float, ry: float) -> float:
    """``J_ij`` for the relative acceleration ``a_i - a_j = (rx, ry)``."""
    out = 0.0
    for k in range(g.cpos.size):
        c = g.cpos[k]
        dx = (g.pos0[k, i, 0] - g.pos0[k, j, 0]) + c * rx
        dy = (g.pos0[k, i, 1] - g.pos0[k, j, 1]) + c * ry
        out += g.dd2 / (dx * dx + dy * dy + g.delta)
    return out


@njit
def _potential_acc(g: GameArrays, acc: FloatArray) -> float:
    n = g.start.size
    f = 0.0
    for i in range(n):
        f += _self_term(g, i, acc[i, 0], acc[i, 1])
    for i in range(n):
        for j in range(i + 1, n):
            f += _pair_term(g, i, j, acc[i, 0] - acc[j, 0], acc[i, 1] - acc[j, 1])
    return f


@njit
def potential_one(x: FloatArray, g: GameArrays) -> float:
    """``F(x)`` of one joint action."""
    acc = np.empty((g.start.size, 2))
    _accel(x, g, acc)
    return _potential_acc(g, acc)


@njit
def potential_batch(xs: FloatArray, g: GameArrays) -> FloatArray:
    """``F`` of a batch of joint actions ``(B, n_actions)``."""
    out = np.empty(xs.shape[0])
    acc = np.empty((g.start.size, 2))
    for b in range(xs.shape[0]):
        _accel(xs[b], g, acc)
        out[b] = _potential_acc(g, acc)
    return out


@njit
def derivatives(x: FloatArray, g: GameArrays) -> tuple[float, FloatArray, FloatArray]:
    """``F(x)``, its gradient and its exact Hessian (as :func:`newton.potential_derivatives`)."""
    n = g.start.size
    na = x.size
    grad = np.empty(na)
    hess = np.empty((na, na))
    f = _derivatives_into(x, g, np.empty((n, 2)), np.empty((n, 2)),
                          np.empty((2 * n, 2 * n)), grad, hess)
    return f, grad, hess


@njit
def _derivatives_into(x: FloatArray, g: GameArrays, acc: FloatArray, ga: FloatArray,
                      ha: FloatArray, grad: FloatArray, hess: FloatArray) -> float:
    """:func:`derivatives` into the caller's buffers: ``acc`` and ``ga`` ``(N, 2)``, ``ha``
    ``(2N, 2N)`` (scratch), ``grad`` and ``hess`` (every entry written); returns F."""
    n = g.start.size
    _accel(x, g, acc)
    ga[:] = 0.0  # gradient with respect to the world accelerations
    ha[:] = 0.0  # Hessian with respect to them
    f = 0.0
    q = g.quad
    for i in range(n):
        ux, uy, nx, ny = g.u[i, 0], g.u[i, 1], g.nrm[i, 0], g.nrm[i, 1]
        s = acc[i, 0] * ux + acc[i, 1] * uy
        lat = acc[i, 0] * nx + acc[i, 1] * ny
        th = g.theta[i]
        f += th * ((q[0, i] * s + q[1, i]) * s + (q[2, i] * lat + q[3, i]) * lat + q[4, i])
        ds = th * (2.0 * q[0, i] * s + q[1, i])
        dl = th * (2.0 * q[2, i] * lat + q[3, i])
        ga[i, 0] += ds * ux + dl * nx
        ga[i, 1] += ds * uy + dl * ny
        hs, hl = 2.0 * th * q[0, i], 2.0 * th * q[2, i]
        ha[2 * i, 2 * i] += hs * ux * ux + hl * nx * nx
        ha[2 * i, 2 * i + 1] += hs * ux * uy + hl * nx * ny
        ha[2 * i + 1, 2 * i] += hs * ux * uy + hl * nx * ny
        ha[2 * i + 1, 2 * i + 1] += hs * uy * uy + hl * ny * ny
    for i in range(n):
        for j in range(i + 1, n):
            rx, ry = acc[i, 0] - acc[j, 0], acc[i, 1] - acc[j, 1]
            gx = gy = h00 = h01 = h11 = 0.0
            for k in range(g.cpos.size):
                c = g.cpos[k]
                dx = (g.pos0[k, i, 0] - g.pos0[k, j, 0]) + c * rx
                dy = (g.pos0[k, i, 1] - g.pos0[k, j, 1]) + c * ry
                inv = 1.0 / (dx * dx + dy * dy + g.delta)
                f += g.dd2 * inv
                w1 = -2.0 * g.dd2 * inv * inv
                w2 = 8.0 * g.dd2 * inv * inv * inv
                gx += c * w1 * dx
                gy += c * w1 * dy
                c2 = c * c
                h00 += c2 * (w1 + w2 * dx * dx)
                h01 += c2 * w2 * dx * dy
                h11 += c2 * (w1 + w2 * dy * dy)
            ga[i, 0] += gx
            ga[i, 1] += gy
            ga[j, 0] -= gx
            ga[j, 1] -= gy
            for a, b, sg in ((i, i, 1.0), (j, j, 1.0), (i, j, -1.0), (j, i, -1.0)):
                ha[2 * a, 2 * b] += sg * h00
                ha[2 * a, 2 * b + 1] += sg * h01
                ha[2 * a + 1, 2 * b] += sg * h01
                ha[2 * a + 1, 2 * b + 1] += sg * h11
    # chain rule through the action map: rows of agent i are e_x, e_y (planar) or u_i
    for i in range(n):
        si = g.start[i]
        if g.path[i]:
            grad[si] = ga[i, 0] * g.u[i, 0] + ga[i, 1] * g.u[i, 1]
        else:
            grad[si] = ga[i, 0]
            grad[si + 1] = ga[i, 1]
    for i in range(n):
        si = g.start[i]
        for j in range(n):
            sj = g.start[j]
            b00, b01 = ha[2 * i, 2 * j], ha[2 * i, 2 * j + 1]
            b10, b11 = ha[2 * i + 1, 2 * j], ha[2 * i + 1, 2 * j + 1]
            if g.path[i] and g.path[j]:
                ui0, ui1, uj0, uj1 = g.u[i, 0], g.u[i, 1], g.u[j, 0], g.u[j, 1]
                hess[si, sj] = (ui0 * (b00 * uj0 + b01 * uj1)
                                + ui1 * (b10 * uj0 + b11 * uj1))
            elif g.path[i]:
                ui0, ui1 = g.u[i, 0], g.u[i, 1]
                hess[si, sj] = ui0 * b00 + ui1 * b10
                hess[si, sj + 1] = ui0 * b01 + ui1 * b11
            elif g.path[j]:
                uj0, uj1 = g.u[j, 0], g.u[j, 1]
                hess[si, sj] = b00 * uj0 + b01 * uj1
                hess[si + 1, sj] = b10 * uj0 + b11 * uj1
            else:
                hess[si, sj] = b00
                hess[si, sj + 1] = b01
                hess[si + 1, sj] = b10
                hess[si + 1, sj + 1] = b11
    return f


@njit
def unilateral_best(x: FloatArray, fx: float, g: GameArrays, lo: FloatArray,
                    hi: FloatArray, points: int) -> tuple[float, int, float, float]:
    """The best single-agent deviation of ``x`` on each agent's ``points``-per-axis grid of
    its own box: ``(F, agent, own_0, own_1)`` of the lowest (the first in the reference's
    order on a tie). Incremental, as :meth:`Game.unilateral_potentials`: only agent ``i``'s
    own term and its ``N - 1`` pairs change."""
    n = g.start.size
    acc = np.empty((n, 2))
    _accel(x, g, acc)
    axis = np.linspace(0.0, 1.0, points)
    best, best_i, best_0, best_1 = np.inf, -1, 0.0, 0.0
    for i in range(n):
        cur = _self_term(g, i, acc[i, 0], acc[i, 1])
        for j in range(n):
            if j != i:
                cur += _pair_term(g, i, j, acc[i, 0] - acc[j, 0], acc[i, 1] - acc[j, 1])
        base = fx - cur
        si = g.start[i]
        rows = points if g.path[i] else points * points
        for m in range(rows):
            if g.path[i]:
                o0 = min(lo[si] + axis[m] * (hi[si] - lo[si]), hi[si])
                o1 = 0.0
                ax, ay = o0 * g.u[i, 0], o0 * g.u[i, 1]
            else:
                a, b = m // points, m % points
                o0 = min(lo[si] + axis[a] * (hi[si] - lo[si]), hi[si])
                o1 = min(lo[si + 1] + axis[b] * (hi[si + 1] - lo[si + 1]), hi[si + 1])
                ax, ay = o0, o1
            val = _self_term(g, i, ax, ay)
            for j in range(n):
                if j != i:
                    val += _pair_term(g, i, j, ax - acc[j, 0], ay - acc[j, 1])
            val += base
            if val < best:
                best, best_i, best_0, best_1 = val, i, o0, o1
    return best, best_i, best_0, best_1


@njit
def _clip(x: FloatArray, lo: FloatArray, hi: FloatArray) -> FloatArray:
    out = np.empty(x.size)
    for k in range(x.size):
        out[k] = min(max(x[k], lo[k]), hi[k])
    return out


@njit
def _cholesky_solve(h: FloatArray, g: FloatArray) -> tuple[FloatArray, bool]:
    """``h^-1 g`` by Cholesky, and whether ``h`` is clearly positive definite (every
    pivot above ``1e-6`` of the largest diagonal entry)."""
    n = g.size
    low = np.zeros((n, n))
    big = 0.0
    for a in range(n):
        big = max(big, abs(h[a, a]))
    for j in range(n):
        s = h[j, j]
        for k in range(j):
            s -= low[j, k] * low[j, k]
        if not s > 1e-6 * big:
            return g, False
        low[j, j] = np.sqrt(s)
        for i in range(j + 1, n):
            t = h[i, j]
            for k in range(j):
                t -= low[i, k] * low[j, k]
            low[i, j] = t / low[j, j]
    y = np.empty(n)
    for i in range(n):
        t = g[i]
        for k in range(i):
            t -= low[i, k] * y[k]
        y[i] = t / low[i, i]
    x = np.empty(n)
    for i in range(n - 1, -1, -1):
        t = y[i]
        for k in range(i + 1, n):
            t -= low[k, i] * x[k]
        x[i] = t / low[i, i]
    return x, True


@njit
def _newton_step(h: FloatArray, g: FloatArray) -> FloatArray:
    """``H^-1 g`` with ``H``'s eigenvalues reflected and floored at ``1e-8`` of the
    largest (:func:`newton.box_newton`'s descent direction on a nonconvex ``F``). A
    clearly positive definite ``H`` is solved by Cholesky instead, about ten times cheaper
    than the eigendecomposition at 100 variables: the step is the plain Newton step both
    ways unless an eigenvalue is below the floor, which such pivots make rare;
    tests/core/test_kernel.py holds the two methods to the same minima."""
    x, ok = _cholesky_solve(h, g)
    if ok:
        return x
    lam, vec = np.linalg.eigh(h)
    big = 0.0
    for a in range(lam.size):
        big = max(big, abs(lam[a]))
    floor = max(1e-8 * big, 1e-12)
    proj = vec.T @ g
    for a in range(lam.size):
        proj[a] = proj[a] / max(abs(lam[a]), floor)
    return vec @ proj


@njit
def box_newton(x0: FloatArray, lo: FloatArray, hi: FloatArray, g: GameArrays,
               max_iter: int, tol: float) -> tuple[FloatArray, float, bool, int]:
    """Projected Newton on the box, step for step :func:`newton.box_newton`:
    ``(x, F(x), success, iterations)``. The iterates, the derivatives and the line
    search's trial points are kept in buffers allocated once per solve (the same
    operations on the same numbers as with an array per step: tests/core/test_kernel.py)."""
    na = x0.size
    n = g.start.size
    acc, ga, ha = np.empty((n, 2)), np.empty((n, 2)), np.empty((2 * n, 2 * n))
    grad, hess = np.empty(na), np.empty((na, na))
    x, xn, d = np.empty(na), np.empty(na), np.empty(na)
    free = np.empty(na, dtype=np.int64)
    for k in range(na):  # _clip(x0, lo, hi)
        x[k] = min(max(x0[k], lo[k]), hi[k])
    _derivatives_into(x, g, acc, ga, ha, grad, hess)
    _accel(x, g, acc)  # potential_one(x, g)
    f = _potential_acc(g, acc)
    scale = 1.0
    eps0 = 0.0
    for k in range(na):
        scale = max(scale, abs(grad[k]))
        eps0 = max(eps0, 1e-3 * (hi[k] - lo[k]))
    sigma = 1e-4
    err = 0.0
    for it in range(max_iter + 1):
        finite = np.isfinite(f)
        for k in range(na):
            finite = finite and np.isfinite(grad[k])
        if not finite:
            return x, f, False, it
        err = 0.0
        for k in range(na):
            err = max(err, abs(x[k] - min(max(x[k] - grad[k], lo[k]), hi[k])))
        if err <= tol * scale:
            return x, f, True, it
        if it == max_iter:
            break
        eps = min(eps0, err)
        nf = 0
        for k in range(na):
            active = ((x[k] <= lo[k] + eps and grad[k] > 0.0)
                      or (x[k] >= hi[k] - eps and grad[k] < 0.0))
            if not active:
                free[nf] = k
                nf += 1
        for k in range(na):
            d[k] = -grad[k]
        if nf:
            hf = np.empty((nf, nf))
            gf = np.empty(nf)
            for a in range(nf):
                gf[a] = grad[free[a]]
                for b in range(nf):
                    hf[a, b] = hess[free[a], free[b]]
            step = _newton_step(hf, gf)
            for a in range(nf):
                d[free[a]] = -step[a]
        alpha = 1.0
        found = False
        fn = f
        for _ in range(40):
            for k in range(na):  # _clip(x + alpha * d, lo, hi)
                xn[k] = min(max(x[k] + alpha * d[k], lo[k]), hi[k])
            _accel(xn, g, acc)  # potential_one(xn, g)
            fn = _potential_acc(g, acc)
            slope = 0.0
            for k in range(na):
                slope += grad[k] * (xn[k] - x[k])
            if fn <= f + sigma * slope:
                found = True
                break
            alpha *= 0.5
        if not found:
            return x, f, err <= 1e-6 * scale, it
        same = True
        for k in range(na):
            same = same and xn[k] == x[k]
        if same:
            return x, f, err <= 1e-6 * scale, it
        x, xn = xn, x  # (the old iterate's buffer takes the next trial points)
        f = fn
        _derivatives_into(x, g, acc, ga, ha, grad, hess)
    return x, f, err <= 1e-6 * scale, max_iter
