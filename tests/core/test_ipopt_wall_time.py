"""IPOPT (the fallback, and the solver above SQP_MAX_VARS) stops at its wall-time cap and
reports "not converged" instead of holding the decision (nlp.IPOPT_MAX_WALL_TIME)."""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from pcpg_planner.core import nlp
from pcpg_planner.core.options import SolverOptions


def _chain(n: int = 40):
    """A Rosenbrock chain of ``n`` variables: IPOPT needs tens of iterations from -1."""
    x = ca.SX.sym("x", n)
    p = ca.SX.sym("p", 1)
    f = ca.sum1(p[0] * (x[1:] - x[:-1] ** 2) ** 2 + (1 - x[:-1]) ** 2)
    return x, p, f


def _solve(problem: nlp.LocalProblem, n: int):
    lb, ub = np.full(n, -5.0), np.full(n, 5.0)
    t0 = time.perf_counter()
    out = problem.solve(np.full(n, -1.0), np.array([100.0]), lb, ub)
    return out, time.perf_counter() - t0


def test_the_cap_is_set_and_does_not_cut_a_normal_solve():
    assert 0.2 < SolverOptions().ipopt_max_wall_time <= 10.0
    x, p, f = _chain()
    assert x.numel() > SolverOptions().sqp_max_vars  # IPOPT is the solver here
    (xs, fs, ok, iters, _), _ = _solve(nlp._build(x, p, f, None, 40, SolverOptions()),
                                       x.numel())
    assert ok and iters > 5
    np.testing.assert_allclose(xs, 1.0, atol=1e-6)
    assert fs < 1e-10


def test_a_runaway_solve_stops_at_the_cap():
    x, p, f = _chain()
    capped = SolverOptions(ipopt_max_wall_time=1e-4)
    (xs, fs, ok, iters, _), _ = _solve(nlp._build(x, p, f, None, 40, capped), x.numel())
    assert not ok  # Maximum_WallTime_Exceeded: a failed local solve, not an exception
    assert iters < 5  # stopped by the cap (the full solve above takes more than 5)
    assert xs.shape == (x.numel(),) and np.all(np.isfinite(xs)) and np.isfinite(fs)
