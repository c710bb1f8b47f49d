"""A projected Newton method for the potential on its action box (large games).

Above ``SolverOptions.newton_min_vars`` decision variables (by default 0: every game
that is not curved) the local solves of Algorithm 2 are this module's. Above 12 they were
IPOPT's (about 22 ms of CPU for 40 variables, 22 iterations, half of it
IPOPT's own per-iteration work and half the SX virtual machine evaluating the dense
Hessian). ``F`` has closed-form derivatives in the game's constants, so this module
evaluates ``F``, its gradient and its exact Hessian with a few vectorised NumPy
operations and runs Bertsekas' projected Newton method (1982) on the box:

* the *active* set is the components on a bound whose gradient points out of the box
  (within ``eps``, the size of the projected gradient); they take a projected gradient
  step; the *free* ones a Newton step on the free block of the Hessian, made positive
  definite by reflecting and flooring its eigenvalues (so every step is a descent step
  of the nonconvex ``F``);
* an Armijo search along the projected arc ``clip(x + alpha d)``;
* convergence when the projected gradient ``|x - clip(x - grad)|_inf`` is below ``tol``
  (a first-order KKT point of the box problem, the condition IPOPT stops on).

It reports failure (no convergence within ``max_iter``, a line search that cannot
descend, a non-finite value) instead of guessing, and the caller then runs IPOPT, the
robust fallback; except that a solve whose projected gradient is within 1e-6 of its
scale when the line search cannot descend, or when it reaches ``max_iter``, has converged
to the rounding floor of ``F``: near a minimum the full Newton step can raise ``F`` by a
few ulps, the Armijo test refuses it and rounding-favoured short steps follow (the
compiled kernel's copy of this method stalled so in 3 of 60 bench games at N = 50, from
9-13 iterations to its cap, where IPOPT from the start ended in another minimum).
tests/core/test_newton.py checks the derivatives against CasADi's and the minima against
IPOPT's.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from .game import FloatArray, Game

__all__ = ["NewtonResult", "box_newton", "potential_derivatives"]


@dataclasses.dataclass(frozen=True)
class NewtonResult:
    x: FloatArray
    f: float
    success: bool
    iterations: int


def _hess_self(game: Game) -> FloatArray:
    """Constant Hessian of ``sum_i theta_i J_self_i`` (J_self is quadratic)."""
    c = game._selfq
    n = game.n_agents
    theta = game.params[:, 9]
    ps, pl = c.proj[:, :n], c.proj[:, n:]
    out: FloatArray = ((ps * (2.0 * theta * c.quad[0])) @ ps.T
                       + (pl * (2.0 * theta * c.quad[2])) @ pl.T)
    return out


def potential_derivatives(game: Game, x: FloatArray, *, hessian: bool = True
                          ) -> tuple[float, FloatArray, FloatArray | None]:
    """``F(x)``, its gradient ``(n,)`` and (optionally) its exact Hessian ``(n, n)``."""
    x = np.asarray(x, dtype=float).reshape(-1)
    n = game.n_agents
    c = game._selfq
    theta = game.params[:, 9]
    proj = x @ c.proj
    s, lat = proj[:n], proj[n:]
    q = c.quad
    f = float(theta @ ((q[0] * s + q[1]) * s + (q[2] * lat + q[3]) * lat + q[4]))
    g = c.proj @ np.concatenate([theta * (2.0 * q[0] * s + q[1]),
                                 theta * (2.0 * q[2] * lat + q[3])])
    h = _hess_self(game) if hessian else None
    pc = game._pairc
    if pc.pi.size:
        r = game._roll
        dd2 = game.comfort_distance**2
        acc = x @ r.amap  # (2N,)
        rel = (acc @ pc.pair_diff).reshape(-1, 2)  # (P, 2)
        cpos = r.cpos
        d = pc.rel0 + cpos[:, None, None] * rel[None]  # (T, P, 2)
        ss = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + game.delta  # (T, P)
        inv = 1.0 / ss
        if pc.combos > 1:  # a footprint cover: J_ij is the mean over circle pairs
            dd2 = dd2 * pc.weight
        f += float(dd2 * inv.sum())
        w1 = -2.0 * dd2 * inv * inv  # (T, P): dg/dd = w1 d
        grad_rel = np.einsum("t,tp,tpk->pk", cpos, w1, d)
        g = g + r.amap @ (pc.pair_diff @ grad_rel.reshape(-1))
        if hessian:
            # d2g/dd2 = w1 I + w2 d d^T, summed over steps with weight c_k^2
            w2 = 8.0 * dd2 * inv * inv * inv
            c2 = cpos * cpos
            hr = np.einsum("t,tp,tpk,tpl->pkl", c2, w2, d, d)
            diag = c2 @ w1  # (P,)
            if pc.combos > 1:  # the circle pairs of one pair of agents add up
                hr = hr.reshape(-1, pc.combos, 2, 2).sum(axis=1)
                diag = diag.reshape(-1, pc.combos).sum(axis=1)
            hr[:, 0, 0] += diag
            hr[:, 1, 1] += diag
            idx, sign = _pair_scatter(n)
            h_acc = np.bincount(idx, weights=np.tile(hr.reshape(-1), 4) * sign,
                                minlength=4 * n * n).reshape(2 * n, 2 * n)
            if h is not None:
                h = h + (h_acc if game._amap_identity else r.amap @ h_acc @ r.amap.T)
    return f, g, h


@functools.lru_cache(maxsize=64)
def _pair_scatter(n: int) -> tuple[np.ndarray, FloatArray]:
    """Flat indices into the ``(2N, 2N)`` Hessian of the world accelerations and signs:
    a pair ``(i, j)``'s 2x2 block ``H_p`` adds to blocks ``(i, i)`` and ``(j, j)`` and
    subtracts from ``(i, j)`` and ``(j, i)`` (``J_ij`` depends on ``a_i - a_j``)."""
    pi, pj = np.triu_indices(n, 1)
    k = np.arange(2)
    rows, cols, signs = [], [], []
    for a, b, sg in ((pi, pi, 1.0), (pj, pj, 1.0), (pi, pj, -1.0), (pj, pi, -1.0)):
        r = 2 * a[:, None, None] + k[None, :, None]  # (P, 2, 1)
        c = 2 * b[:, None, None] + k[None, None, :]  # (P, 1, 2)
        r, c = np.broadcast_arrays(r, c)
        rows.append(r.reshape(-1))
        cols.append(c.reshape(-1))
        signs.append(np.full(r.size, sg))
    idx = np.concatenate(rows) * (2 * n) + np.concatenate(cols)
    sign = np.concatenate(signs)
    idx.setflags(write=False)
    sign.setflags(write=False)
    return idx, sign


def _potential(game: Game, x: FloatArray) -> float:
    return float(game.potential(x[None])[0])


def box_newton(game: Game, x0: FloatArray, lower: FloatArray, upper: FloatArray, *,
               max_iter: int = 100, tol: float = 1e-9) -> NewtonResult:
    """Projected Newton from ``x0`` on ``[lower, upper]`` (see the module notes).

    ``tol`` is on the projected gradient, relative to ``max(1, |grad(x0)|_inf)``."""
    lo = np.asarray(lower, float)
    hi = np.asarray(upper, float)
    x = np.clip(np.asarray(x0, float).reshape(-1), lo, hi)
    _, g, h = potential_derivatives(game, x)
    f = _potential(game, x)  # the line search compares values of one function
    scale = max(1.0, float(np.max(np.abs(g)))) if g.size else 1.0
    eps0 = 1e-3 * float(np.max(hi - lo)) if x.size else 0.0
    sigma = 1e-4
    for it in range(max_iter + 1):
        if not (np.isfinite(f) and np.all(np.isfinite(g))):
            return NewtonResult(x, f, False, it)
        pg = x - np.clip(x - g, lo, hi)
        err = float(np.max(np.abs(pg))) if pg.size else 0.0
        if err <= tol * scale:
            return NewtonResult(x, f, True, it)
        if it == max_iter:
            break
        eps = min(eps0, err)
        active = ((x <= lo + eps) & (g > 0)) | ((x >= hi - eps) & (g < 0))
        free = ~active
        d = -g.copy()
        if free.any():
            hf = h[np.ix_(free, free)]  # type: ignore[index]
            lam, vec = np.linalg.eigh(hf)
            big = float(np.max(np.abs(lam)))
            lam = np.maximum(np.abs(lam), max(1e-8 * big, 1e-12))
            d[free] = -(vec @ ((vec.T @ g[free]) / lam))
        alpha = 1.0
        for _ in range(40):
            xn = np.clip(x + alpha * d, lo, hi)
            fn = _potential(game, xn)
            if fn <= f + sigma * float(g @ (xn - x)):
                break
            alpha *= 0.5
        else:
            # no descent along the arc: converged to rounding, or a failure
            return NewtonResult(x, f, err <= 1e-6 * scale, it)
        if np.array_equal(xn, x):
            return NewtonResult(x, f, err <= 1e-6 * scale, it)
        x, f = xn, fn
        _, g, h = potential_derivatives(game, x)
    return NewtonResult(x, f, err <= 1e-6 * scale, max_iter)
