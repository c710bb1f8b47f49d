"""The predictor stage (Algorithm 2): each tick, the joint action ``a+(t)`` that minimises
the potential of the game of the agents in view.

The game's box is the action box, narrowed for every other agent to within ``K2 dt`` of
its last prediction (``enforce_k2``, so eq. 20 holds by construction) and for the
decision maker to its own rate limit (``self_rate_limit``, for simulated drivers). The
last ``a+`` is the warm start. That is the stage's whole memory, so a predictor in one
process and a corrector in another decide as one :class:`~.planner.PCPGPlanner`.

A solve that raises, or whose local solves all fail, gives no prediction (the corrector
then takes the safe fallback) and clears the memory.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence

import numpy as np

from . import paths
from .beliefs import Beliefs
from .config import PlannerConfig
from .decision import Observation, PredictorResult, is_fresh, prediction_of
from .game import ConstantsCache, CostParams, FloatArray, Game, Model
from .method import Method, PredictorKind
from .nlp import ProblemCache
from .options import SolverOptions
from .solver import SolveResult, best_response_dynamics

__all__ = ["Predictor", "PredictorMemory"]

#: A test-only fault hook: called with the stage ("predict" or "correct") once per call;
#: returns None or the fault to simulate ("exception", "nonconvergence", "overrun").
FaultHook = Callable[[str], str | None]


@dataclasses.dataclass
class PredictorMemory:
    """What the predictor carries from one tick to the next."""

    stamp: float | None = None  #: the last tick's stamp
    predicted: dict[str, FloatArray] = dataclasses.field(default_factory=dict)  #: a+(t-1)


class Predictor:
    """Algorithm 2 for one decision maker, tick by tick.

    ``method`` gives the predictor kind (``-br`` methods run best-response dynamics,
    Algorithm 1, from the warm start instead). ``beliefs`` (lanes and costs) may be shared
    with a corrector; by default the stage keeps its own, built from ``model`` and
    ``self_cost``. ``cache`` (default: a new one built with ``options``) holds the built
    solver problems and may be shared.
    """

    def __init__(
        self,
        config: PlannerConfig,
        method: str | Method = "pcpg",
        *,
        model: Model = Model.PLANAR,
        self_cost: CostParams | None = None,
        self_rate_limit: float | None = None,
        cache: ProblemCache | None = None,
        options: SolverOptions | None = None,
        beliefs: Beliefs | None = None,
        constants: ConstantsCache | None = None,
    ) -> None:
        self.config = config
        self.method = Method.parse(method)
        self.options = options if options is not None else SolverOptions()
        self.beliefs = beliefs if beliefs is not None else Beliefs(
            config, model=model, self_cost=self_cost, lane_memory=self.options.lane_memory)
        self.self_rate_limit = self_rate_limit
        self.cache = cache if cache is not None else ProblemCache(config.max_iter,
                                                                   self.options)
        #: the potential solver of ``options.path`` (core/paths.py)
        self.solver = paths.potential_solver(config, self.cache, self.options)
        #: the constants shared by the games of one instant
        self.constants = constants if constants is not None else ConstantsCache()
        self.memory = PredictorMemory()
        #: test-only fault injection (see :data:`FaultHook`); never set in production
        self.inject: FaultHook | None = None
        #: Discard an answer that comes after the tick's deadline (no prediction instead).
        #: Set by the real-time nodes; off for batch studies.
        self.overrun_fallback = False

    @property
    def model(self) -> Model:
        """Every agent's model (the beliefs')."""
        return self.beliefs.model

    def reset(self) -> None:
        """Forget the last tick (the beliefs are the owner's to reset)."""
        self.memory = PredictorMemory()

    def forget(self) -> None:
        """Drop the last ``a+``: the next tick has the full box and a cold start."""
        self.memory.predicted = {}

    def predict(self, stamp: float, ego: Observation, others: Sequence[Observation],
                *, deadline: float | None = None) -> PredictorResult:
        """Algorithm 2 for one tick: the minimiser ``a+(t)`` of the potential over the
        (rate-limited) box."""
        t_start = time.perf_counter()
        cfg = self.config
        if deadline is None:
            deadline = t_start + cfg.time_budget
        states, costs = self.beliefs.game_inputs(ego, others)
        dim = self.model.dim
        pm = self.memory
        fresh = is_fresh(pm.stamp, stamp, cfg.dt)

        # action box, with the K2 rate limit on others and the own rate limit
        lo = np.full(len(states) * dim, -cfg.accel_max)
        hi = np.full(len(states) * dim, cfg.accel_max)
        width = cfg.k2 * cfg.dt / math.sqrt(dim)
        for i, s in enumerate(states):
            prev = pm.predicted.get(s.id) if fresh else None
            if prev is None:
                continue
            if i > 0 and cfg.enforce_k2:
                limit = width
            elif i == 0 and self.self_rate_limit is not None:
                limit = self.self_rate_limit * cfg.dt / math.sqrt(dim)
            else:
                continue
            sl = slice(i * dim, (i + 1) * dim)
            lo[sl] = np.maximum(lo[sl], np.minimum(prev - limit, cfg.accel_max))
            hi[sl] = np.minimum(hi[sl], np.maximum(prev + limit, -cfg.accel_max))
        game = Game.build(states, costs, cfg, lower=lo, upper=hi, constants=self.constants)
        warm = np.concatenate([pm.predicted.get(s.id, np.zeros(dim)) for s in states])

        pm.stamp = stamp
        fault = self.inject("predict") if self.inject is not None else None
        built = len(self.cache)
        try:
            if fault == "exception":
                raise RuntimeError("injected solver exception (test-only fault injection)")
            if fault == "overrun":  # a solve that spends the whole tick budget
                time.sleep(max(0.0, deadline - time.perf_counter()) + 1e-3)
            if self.method.predictor is PredictorKind.BEST_RESPONSE:
                result = self._best_response(game, warm)
            else:
                result = self.solver.solve(game, warm_start=warm,
                                           deadline=t_start + 0.8 * (deadline - t_start))
            if fault == "nonconvergence":
                result = dataclasses.replace(result, success=False)
        except Exception as exc:
            pm.predicted = {}
            return PredictorResult(stamp=stamp, prediction=None, solve=None,
                                   time=time.perf_counter() - t_start,
                                   fallback=f"predictor failed: {type(exc).__name__}: {exc}")
        t_pred = time.perf_counter()
        why = ""
        # a tick that had to build a problem (first use of a game size) is late once by
        # that build, and may have had no time left to converge: its best answer is used
        if len(self.cache) != built:
            pass
        elif t_pred > deadline and self.overrun_fallback:
            why = (f"predictor overran the tick deadline: {t_pred - t_start:.3f} s > "
                   f"{deadline - t_start:.3f} s")
        elif not result.success:
            why = "predictor did not converge: no local solve succeeded"
        if why:  # a stale or unconverged a+ is not used: the corrector brakes
            pm.predicted = {}
            return PredictorResult(stamp=stamp, prediction=None, solve=result,
                                   time=t_pred - t_start, fallback=why)
        a_plus = {s.id: result.actions[i * dim:(i + 1) * dim].copy()
                  for i, s in enumerate(states)}
        pm.predicted = {k: v.copy() for k, v in a_plus.items()}
        prediction = prediction_of(game, tuple(s.id for s in states), a_plus)
        return PredictorResult(stamp=stamp, prediction=prediction, solve=result,
                               time=t_pred - t_start)

    def _best_response(self, game: Game, warm: FloatArray) -> SolveResult:
        """Algorithm 1 from the warm start, reported as a :class:`SolveResult` (its
        ``iterations`` and ``local_solves`` count single-agent optimisations)."""
        br = best_response_dynamics(game, self.solver, start=warm)
        return SolveResult(actions=br.actions, value=float(game.potential(br.actions)[0]),
                           success=br.converged, iterations=br.optimizations,
                           local_solves=br.optimizations, fallback_used=False,
                           budget_exceeded=False, solve_time=br.solve_time)
