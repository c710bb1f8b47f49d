"""IPOPT (the fallback, and the solver above ``sqp_max_vars``) is bounded by its iteration
cap, not by the clock: a runaway solve stops at the cap and reports "not converged",
after the same work on any machine (``SolverOptions.ipopt_max_iter``)."""

from __future__ import annotations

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


def _solve(options: SolverOptions, n: int = 40):
    x, p, f = _chain(n)
    assert x.numel() > options.sqp_max_vars  # IPOPT is the solver here
    problem = nlp._build(x, p, f, None, 40, options)
    lb, ub = np.full(n, -5.0), np.full(n, 5.0)
    return problem.solve(np.full(n, -1.0), np.array([100.0]), lb, ub)


def test_the_default_cap_does_not_cut_a_normal_solve():
    xs, fs, ok, iters, _ = _solve(SolverOptions())
    assert ok and 5 < iters < SolverOptions().ipopt_max_iter
    np.testing.assert_allclose(xs, 1.0, atol=1e-6)
    assert fs < 1e-10


def test_a_runaway_solve_stops_at_the_cap_after_the_same_work():
    capped = SolverOptions(ipopt_max_iter=3)
    first = _solve(capped)
    xs, fs, ok, iters, _ = first
    assert not ok  # Maximum_Iterations_Exceeded: a failed local solve, not an exception
    assert iters == 3
    assert xs.shape == (40,) and np.all(np.isfinite(xs)) and np.isfinite(fs)
    again = _solve(capped)  # the same work, so the same iterate, bit for bit
    assert again[0].tobytes() == xs.tobytes() and again[1:] == first[1:]
