"""The compiled decision kernel (numba): the predictor's potential minimisation and the
corrector's safe best response over flat per-game arrays, behind the reference API.

* :class:`KernelPotentialSolver` -- Algorithm 2 (:mod:`.predictor`, math in :mod:`.potential`);
* :func:`kernel_safe_best_response` -- Algorithm 3's ego response (:mod:`.corrector`,
  math in :mod:`.safe`);
* :func:`warm_up` -- compile (or load from the cache, :func:`cache_dir`) every kernel
  function, for a node to call at start.

The NumPy/CasADi path (:mod:`..solver`, :mod:`..corrector`) stays the reference oracle;
tests/core/test_kernel.py holds the two to the same numbers.
"""

from __future__ import annotations

import itertools
import time

from .jit import CACHE_ENV, KernelUnavailableError, cache_dir, require

__all__ = ["CACHE_ENV", "KernelPotentialSolver", "KernelUnavailableError", "cache_dir",
           "kernel_safe_best_response", "require", "warm_up"]


def __getattr__(name: str) -> object:
    # the compiled modules are imported on first use (importing them defines the numba
    # functions; compiling happens at their first call or in warm_up)
    if name == "KernelPotentialSolver":
        from .predictor import KernelPotentialSolver
        return KernelPotentialSolver
    if name == "kernel_safe_best_response":
        from .corrector import kernel_safe_best_response
        return kernel_safe_best_response
    raise AttributeError(name)


def warm_up() -> float:
    """Compile every kernel function for both agent models (or load them from the
    cache) by solving two tiny decisions; returns the wall time it took [s]."""
    require()
    import numpy as np

    from ..config import PlannerConfig
    from ..game import AgentState, CostParams, Game, Model
    from ..nlp import ProblemCache
    from ..options import SolverOptions
    from .corrector import kernel_safe_best_response
    from .glue import kernel_respond
    from .potential import arrays_of, potential_one
    from .predictor import KernelPotentialSolver

    t0 = time.perf_counter()
    cfg = PlannerConfig()
    cache = ProblemCache(cfg.max_iter)  # built only if a polish needed the reference
    # the fused calls, and the step-by-step ones that run when a local solve needs the
    # reference problem (compiled now, not at the first such tick)
    for model, fused in itertools.product((Model.PLANAR, Model.PATH), (True, False)):
        agents = [AgentState("ego", np.zeros(2), np.array([0.0, 5.0]), model=model),
                  AgentState("other", np.array([0.5, 12.0]), np.array([0.0, -5.0]),
                             heading=np.array([0.0, -1.0]), model=model)]
        costs = [CostParams.typical(cfg, theta=1.0, desired_speed=5.0)] * 2
        game = Game.build(agents, costs, cfg)
        solver = KernelPotentialSolver(cfg, cache)
        solver.fused = fused
        res = solver.solve(game)
        pos, _ = game.rollout(res.actions)
        others = np.transpose(pos[0, :, 1:, :], (1, 0, 2))
        ones = np.ones((1, cfg.horizon_steps))
        potential_one(res.actions, arrays_of(game))  # (after a reference solve)
        if fused:  # the kernel path's slim corrector set-up (core/kernel/glue.py)
            a_hat = {a.id: res.actions[sl] for a, sl in zip(agents, game.slices())}
            kernel_respond(cfg, game, agents, costs, a_hat, {"other": a_hat["other"]},
                           True, cache, SolverOptions())
        for halves, radii, use in ((None, ones, True), (ones, 0.0 * ones, True),
                                   (None, ones, False)):
            kernel_safe_best_response(agents[0], costs[0], others, radii, game_like=game,
                                      cache=cache, safe_distance=cfg.safe_distance,
                                      use_constraints=use, half_lengths=halves,
                                      substeps=cfg.safety_substeps, fused=fused)
    return time.perf_counter() - t0
