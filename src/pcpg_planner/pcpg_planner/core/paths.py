"""The decision paths: which implementation runs a planner's predictor and corrector.

``SolverOptions.path`` chooses it:

* ``"reference"`` -- the NumPy/CasADi implementation (:class:`~.solver.PotentialSolver`,
  :func:`~.corrector.safe_best_response`): the oracle every other path is tested against;
* ``"kernel"`` -- the compiled decision kernel (:mod:`.kernel`, numba): the same
  algorithms over flat per-game arrays, compiled once and cached on disk. The kernel has
  the point model's costs and the paper's reachable sets only: a configuration with a
  footprint cover (``footprint_circles`` > 1) runs the reference path whatever ``path``
  says, and one with ``hard_brake`` > 0, ``standstill`` or ``stop_in_lane`` the reference
  corrector.

Both take the same arguments and return the same result types, so a planner asks this
module once, at construction, and calls what it gets. The kernel computes straight lanes
only: a curved game (:mod:`.frenet`: a polyline lane or a road edge) is handed to the
reference path by the kernel path's entries here.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

from .config import PlannerConfig
from .corrector import SafeResponse, safe_best_response
from .game import FloatArray, Game
from .nlp import ProblemCache
from .options import SolverOptions
from .solver import PotentialMinimiser, PotentialSolver, SolveResult

__all__ = ["kernel_glue", "kernel_stage", "potential_solver", "safe_response", "safe_response_for"]


def potential_solver(config: PlannerConfig, cache: ProblemCache,
                     options: SolverOptions) -> PotentialMinimiser:
    """The potential solver of ``options.path`` (``solve(game, warm_start)`` returns a
    :class:`~.solver.SolveResult` on either path)."""
    if options.path == "kernel" and not _covered(config):
        kernel: PotentialMinimiser = _kernel_solver_class()(config, cache, options)
        return kernel
    return PotentialSolver(config, cache, options)


@functools.cache
def _kernel_solver_class() -> Any:
    """The kernel's potential solver, with curved games solved by the reference one."""
    from .kernel.predictor import KernelPotentialSolver

    class KernelOrReference(KernelPotentialSolver):
        def solve(self, game: Game, warm_start: FloatArray | None = None,
                  deadline: float | None = None) -> SolveResult:
            if game.curved:
                ref = self.__dict__.get("_reference")
                if ref is None:
                    ref = self.__dict__["_reference"] = PotentialSolver(
                        self.config, self.cache, self.options)
                out: SolveResult = ref.solve(game, warm_start, deadline)
                return out
            return super().solve(game, warm_start, deadline)

    return KernelOrReference


def _covered(config: PlannerConfig | None) -> bool:
    return config is not None and config.footprint_circles > 1


def _reference_corrector(config: PlannerConfig | None) -> bool:
    return _covered(config) or (config is not None and (config.hard_brake > 0.0
                                                        or config.standstill
                                                        or config.stop_in_lane))


def safe_response(options: SolverOptions, config: PlannerConfig | None = None
                  ) -> Callable[..., SafeResponse]:
    """The corrector's safe best response of ``options.path`` (the arguments of
    :func:`~.corrector.safe_best_response`); the reference one for a ``config`` with a
    footprint cover or hard braking."""
    if options.path == "kernel" and not _reference_corrector(config):
        from .kernel.corrector import kernel_safe_best_response
        return kernel_safe_best_response
    return safe_best_response


def kernel_glue(options: SolverOptions, config: PlannerConfig | None = None) -> Any:
    """The kernel corrector's slim set-up (:mod:`.kernel.glue`) when ``options.path`` is
    the kernel and the kernel corrector takes ``config`` (else None): the corrector then
    hands each game :func:`.kernel.glue.takes` to :func:`.kernel.glue.kernel_respond`."""
    if options.path == "kernel" and not _reference_corrector(config):
        from .kernel import glue
        return glue
    return None


def kernel_stage(options: SolverOptions) -> Any:
    """The kernel path's slim games and predictor tick (:mod:`.kernel.stage`) when
    ``options.path`` is the kernel (else None)."""
    if options.path == "kernel":
        from .kernel import stage
        return stage
    return None


def safe_response_for(chosen: Callable[..., SafeResponse], game: Game
                      ) -> Callable[..., SafeResponse]:
    """The safe best response that computes ``game``: ``chosen`` (of :func:`safe_response`)
    for straight lanes, the reference one for a curved game."""
    return safe_best_response if game.curved else chosen
