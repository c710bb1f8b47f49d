"""Solver options: every limit, switch and tolerance of the core's solvers as one value.

A :class:`SolverOptions` is frozen and passed in (to :class:`~.solver.PotentialSolver`,
:class:`~.nlp.ProblemCache`, :func:`~.corrector.safe_best_response` and
:class:`~.planner.PCPGPlanner`); no core module keeps a setting of its own, so two
planners in one process (for example the predictor and corrector nodes on one
multi-threaded executor) can run with different options without touching each other.

The defaults are the options the studies, the golden bags and the nodes run with. The
switches that turn a fast path off (``potential_fast_path``, ``incremental_nash``,
``corrector_fast_path``, ``constraint_subset``, ``buffered``) exist so tests can compare
the fast path with the exhaustive one it must agree with.

Every limit is a count (starts, iterations, screen sizes), never a wall time: the same
inputs give the same answer on any machine and at any load.
"""

from __future__ import annotations

import dataclasses
from typing import Any

__all__ = ["PATHS", "SolverOptions"]

#: The decision paths (core/paths.py): "reference" is the NumPy/CasADi implementation,
#: "kernel" the compiled decision kernel (core/kernel, numba) tested against it.
PATHS: tuple[str, ...] = ("reference", "kernel")


@dataclasses.dataclass(frozen=True)
class SolverOptions:
    """Limits, paths, caps and tolerances of one planner's solvers (see the module notes)."""

    #: which implementation of the decision runs (one of :data:`PATHS`)
    path: str = "reference"

    # -- potential minimisation (Algorithm 2, core/solver.py) --------------------------
    #: Skip local solves whose screened start cannot plausibly beat the best local minimum
    #: found so far (False: every chosen start is refined, the exhaustive behaviour).
    potential_fast_path: bool = True
    #: A start is refined only if ``F(start) - F_best <= skip_factor * gain_1 + skip_abs *
    #: max(1, |F_best|)``, ``gain_1`` being how much the first local solve lowered F.
    potential_skip_factor: float = 4.0
    potential_skip_abs: float = 0.05
    #: Evaluate the unilateral (Nash) screen incrementally (only the deviating agent's
    #: terms); False evaluates every candidate in full. Both agree to rounding.
    incremental_nash: bool = True
    #: Potential local solves of more than ``newton_min_vars`` variables by the projected
    #: Newton method of core/newton.py (IPOPT when it fails); False: IPOPT directly.
    newton: bool = True
    #: Variables above which a potential local solve goes to the projected Newton method
    #: instead of SQP. 0 (every potential local solve by Newton, the kernel's local solver
    #: at every size): with 12, SQP on the indefinite Hessian below 12 variables ended in
    #: another (higher) local minimum than the kernel's Newton in 4 of 200 bench games at
    #: N = 5 planar, from the same start; with 0 in none (docs/performance.md, "Same
    #: minimum"). A curved game (core/frenet.py) is refined by SQP at every size.
    newton_min_vars: int = 0
    #: Iteration cap of a Newton local solve before IPOPT takes over: converged solves took
    #: 5-15 iterations at N = 10-20 (`pcpg bench` scenes); one that has not converged by
    #: 20 is creeping along the box (40 iterations, 84 ms at N = 10) where IPOPT needs
    #: ~6 ms.
    newton_max_iter: int = 20

    # -- CasADi local problems (core/nlp.py) ------------------------------------------
    #: Largest problem (decision variables) that :meth:`~.nlp.LocalProblem.solve` gives to
    #: SQP first; larger ones go to IPOPT directly (0: every solve by IPOPT, as the node
    #: warm-up's "ipopt" path).
    sqp_max_vars: int = 12
    #: Call the packed SQP through CasADi's zero-copy buffer (False: build a DM per call).
    buffered: bool = True
    #: Iteration cap of one qrqp QP subproblem: ``max(qp_max_iter, 4 n_x + 10)`` (0:
    #: qrqp's default, 1000). An active-set QP of n_x variables needs a few times n_x
    #: iterations; on degenerate corrector QPs (2 variables, 48 constraints, 5 agents)
    #: qrqp cycled to its 1000 and one SQP solve took 2.7 s of CPU, with the cap 0.06 s,
    #: and the iterates, the answer and the verdict are the same (docs/performance.md).
    qp_max_iter: int = 20
    #: SQP (CasADi sqpmethod) primal and dual tolerances and smallest step.
    sqp_tol_pr: float = 1e-9
    sqp_tol_du: float = 1e-9
    sqp_min_step_size: float = 1e-12
    #: IPOPT's tolerance and iteration cap (IPOPT is the fallback when SQP fails, and the
    #: solver above ``sqp_max_vars``). The cap bounds a pathological solve by its work,
    #: not by the clock (a cut by the clock would make the answer depend on the load).
    #: Measured (tools/ipopt_iterations.py, the soak's 10 Hz traffic of 50 agents capped
    #: at 4 and 12 others, 1200 decisions, and 30 study runs): at most 174 iterations
    #: (0.065 s, a 2-variable corrector problem), 13 at 10 variables, 12 at 26; 500
    #: leaves room above that and still bounds a runaway solve by its work.
    ipopt_tol: float = 1e-10
    ipopt_max_iter: int = 500

    # -- corrector (Algorithm 3, core/corrector.py) -----------------------------------
    #: Skip polishing later grid starts that cannot plausibly beat the first polished one
    #: (False: polish every start, the exhaustive behaviour).
    corrector_fast_path: bool = True
    #: A later start is polished only if ``J(start) - J_best <= skip_factor * gain_1 +
    #: skip_abs * max(1, |J_best|)``, ``gain_1`` being what the first polish gained.
    corrector_skip_factor: float = 4.0
    corrector_skip_abs: float = 0.02
    #: Weight of the squared constraint violation [1/m^2] in the minimum-loss objective.
    violation_weight: float = 1e4
    #: Polish with the constraints of the others the ego's box can come near only (at
    #: N = 20 the SQP's QP had 2 variables and 228 constraints, ~60 ms per polish). An
    #: answer that breaks a left-out constraint is polished again with all of them, and
    #: every answer is checked against all, so the safety guarantee is unchanged.
    constraint_subset: bool = True
    #: Sizes of the constrained subset (problems are built once per size; the smallest
    #: that holds the near others is used, padded with the next nearest).
    subset_sizes: tuple[int, ...] = (1, 2, 4, 8)
    #: Kernel path only: hand a polish the kernel's SQP does not converge on to the
    #: reference's CasADi problem (SQP, then IPOPT). False (the default) keeps the
    #: kernel's own result (not converged: the grid start stands). In 1200 bench ticks
    #: (N = 2, 5, 20) the reference solved none of the 36 it was handed, at 11-194 ms of
    #: CPU each (means), the kernel's p99 (tools/kernel_decisions.py handoffs); on the 720
    #: recorded ticks of ``tools/kernel_decisions.py record`` (seed 7, N = 2, 5, 20, both
    #: models) True and False differ on the 18 ticks handed over (CasADi solved 0) in the
    #: iteration count only: command, action, potential, margin, verdict and both
    #: predictions bit-identical (docs/performance.md "The corrector's hand-off").
    kernel_reference_polish: bool = False

    # -- process and memory -------------------------------------------------------------
    #: BLAS threads for the planner's process (core/blas.py; 0 leaves the library's).
    blas_threads: int = 1
    #: Agents whose lane reference a planner remembers (least recently used forgotten
    #: first): a vehicle on a road meets new ids without end. 1024 is far above the agents
    #: one ego observes within minutes (the 10-minute soak: 50) and bounds the table to
    #: ~0.2 MB; an agent forgotten and seen again latches its lane anew.
    lane_memory: int = 1024

    def __post_init__(self) -> None:
        if self.path not in PATHS:
            raise ValueError(f"solver path {self.path!r} is not one of "
                             f"{', '.join(repr(p) for p in PATHS)}.")
        counts = {"newton_min_vars": self.newton_min_vars,
                  "newton_max_iter": self.newton_max_iter,
                  "sqp_max_vars": self.sqp_max_vars, "qp_max_iter": self.qp_max_iter,
                  "ipopt_max_iter": self.ipopt_max_iter, "blas_threads": self.blas_threads}
        for name, value in counts.items():
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ValueError(f"{name} must be a whole number >= 0, got {value!r}.")
        if self.ipopt_max_iter < 1 or self.newton_max_iter < 1:
            raise ValueError("ipopt_max_iter and newton_max_iter must be at least 1.")
        if self.lane_memory < 1:
            raise ValueError(f"lane_memory must be at least 1, got {self.lane_memory!r}.")
        sizes = tuple(self.subset_sizes)
        if any(isinstance(s, bool) or not isinstance(s, int) or s < 1 for s in sizes):
            raise ValueError(f"subset_sizes must be whole numbers >= 1, got {sizes!r}.")
        object.__setattr__(self, "subset_sizes", tuple(sorted(sizes)))

    def for_solver_path(self, path: str) -> SolverOptions:
        """These options with every local solve routed to one solver path: ``"sqp"``
        (every potential local solve of up to ``sqp_max_vars`` variables by SQP first, as
        with ``newton_min_vars`` = 12 before it became 0: the path a tick takes when a
        Newton solve fails; the corrector's solves are unchanged), ``"ipopt"`` (every
        :meth:`~.nlp.LocalProblem.solve` by IPOPT, and the potential local solves of up
        to that size too, as with ``newton_min_vars`` = 12) or ``"newton"`` (every
        potential local solve by the projected Newton method, IPOPT when it fails). For
        a start-up warm-up of the paths a tick takes only when another fails."""
        small = max(self.newton_min_vars, self.sqp_max_vars)
        if path == "sqp":
            return self if small == self.newton_min_vars else dataclasses.replace(
                self, newton_min_vars=small)
        if path == "ipopt":
            return dataclasses.replace(self, sqp_max_vars=0, newton_min_vars=small)
        if path == "newton":
            return dataclasses.replace(self, newton_min_vars=0)
        raise ValueError(f"solver path {path!r} is not one of 'sqp', 'ipopt', 'newton'")

    def sqp_options(self, n_x: int, max_iter: int) -> dict[str, Any]:
        """CasADi ``sqpmethod`` options of a problem of ``n_x`` variables."""
        qp: dict[str, Any] = {"print_iter": False, "print_header": False,
                              "error_on_fail": False}
        if self.qp_max_iter:
            qp["max_iter"] = max(self.qp_max_iter, 4 * n_x + 10)
        return {
            "qpsol": "qrqp",
            "qpsol_options": qp,
            "print_header": False,
            "print_iteration": False,
            "print_status": False,
            "print_time": False,
            "error_on_fail": False,
            "hessian_approximation": "exact",
            "tol_pr": self.sqp_tol_pr,
            "tol_du": self.sqp_tol_du,
            "min_step_size": self.sqp_min_step_size,
            "max_iter": max_iter,
        }

    def ipopt_options(self) -> dict[str, Any]:
        """CasADi ``ipopt`` options."""
        return {"print_time": False, "error_on_fail": False,
                "ipopt": {"print_level": 0, "sb": "yes", "tol": self.ipopt_tol,
                          "max_iter": self.ipopt_max_iter}}
