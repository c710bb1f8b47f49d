"""The predictor stage (Algorithm 2): each tick, the joint action ``a+(t)`` that minimises
the potential of the game of the agents in view.

The game's box is the action box, narrowed for every other agent to within ``K2 dt`` of
its last prediction (``enforce_k2``, so eq. 20 holds by construction) and for the
decision maker to its own rate limit (``self_rate_limit``, for simulated drivers). The
last ``a+`` is the warm start. That is the stage's whole memory, so a predictor in one
process and a corrector in another decide as one :class:`~.planner.PCPGPlanner`.

A solve that raises, or whose local solves all fail, gives no prediction (the corrector
then takes the safe fallback) and clears the memory. The work of a tick is fixed by counts
(core/solver.py); a tick that takes longer than ``time_budget`` is reported
(``budget_exceeded``, counted in :attr:`Predictor.overruns`) and its answer used as it is.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import paths
from .beliefs import Beliefs, GameInputs
from .config import PlannerConfig
from .decision import Observation, Prediction, PredictorResult, is_fresh, prediction_of
from .game import ConstantsCache, CostParams, FloatArray, Game, Model
from .method import Method, PredictorKind
from .nlp import ProblemCache
from .options import SolverOptions
from .solver import SolveResult, best_response_dynamics
from .stage import Stage

__all__ = ["Predictor", "PredictorMemory"]

@dataclasses.dataclass
class PredictorMemory:
    """What the predictor carries from one tick to the next."""

    stamp: float | None = None  #: the last tick's stamp
    predicted: dict[str, FloatArray] = dataclasses.field(default_factory=dict)  #: a+(t-1)


class Predictor(Stage):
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
        others_model: Model | None = None,
    ) -> None:
        super().__init__(config, method, model=model, self_cost=self_cost, cache=cache,
                         options=options, beliefs=beliefs, constants=constants,
                         others_model=others_model)
        self.self_rate_limit = self_rate_limit
        #: the potential solver of ``options.path`` (core/paths.py)
        self.solver = paths.potential_solver(config, self.cache, self.options)
        #: the kernel path's slim tick (core/kernel/stage.py; None on the reference path)
        self._glue = paths.kernel_stage(self.options)
        #: the others' typical costs of recent ticks (the kernel path's tick inputs)
        self._costs: Any = self._glue.CostMemo() if self._glue is not None else None
        self.memory = PredictorMemory()

    def reset(self) -> None:
        """Forget the last tick and the overrun count (the beliefs are the owner's)."""
        self.memory = PredictorMemory()
        self.overruns = 0

    def forget(self) -> None:
        """Drop the last ``a+``: the next tick has the full box and a cold start."""
        self.memory.predicted = {}

    def inputs(self, ego: Observation, others: Sequence[Observation]) -> GameInputs:
        """The tick's states and costs: ``self.beliefs.game_inputs(ego, others)``, on the
        kernel path built slimmer with the same values (core/kernel/stage.py's
        ``kernel_inputs``, whose ``TickStates`` also carry the first game's parts to the
        tick's second)."""
        if self._glue is None:
            return self.beliefs.game_inputs(ego, others)
        out: GameInputs = self._glue.kernel_inputs(self.beliefs, ego, others, self._costs)
        return out

    def predict(self, stamp: float, ego: Observation, others: Sequence[Observation],
                *, deadline: float | None = None,
                inputs: GameInputs | None = None) -> PredictorResult:
        """Algorithm 2 for one tick: the minimiser ``a+(t)`` of the potential over the
        (rate-limited) box. ``deadline`` (a ``time.perf_counter()`` instant; default:
        ``time_budget`` from now) is the watchdog's: it changes no answer. ``inputs`` are
        ``self.beliefs.game_inputs(ego, others)`` when the caller has them already
        (:meth:`~.planner.PCPGPlanner.step` computes them once for both stages)."""
        if self._glue is not None and self.inject is None \
                and self.method.predictor is not PredictorKind.BEST_RESPONSE:
            out: PredictorResult = self._glue.kernel_predict(self, stamp, ego, others,
                                                             deadline, inputs)
            return out  # the same tick, slimmer (core/kernel/stage.py)
        t_start = time.perf_counter()
        cfg = self.config
        if deadline is None:
            deadline = t_start + cfg.time_budget
        states, costs = inputs if inputs is not None else self.beliefs.game_inputs(ego, others)
        pm = self.memory
        fresh = is_fresh(pm.stamp, stamp, cfg.dt)
        # each agent's components in the joint action (its model's: 2 planar, 1 path)
        slices = _slices([s.model.dim for s in states])
        # the last a+ of an agent whose model is the same as then
        last = {s.id: pm.predicted[s.id] for s, sl in zip(states, slices)
                if s.id in pm.predicted and pm.predicted[s.id].shape == (sl.stop - sl.start,)}

        # action box, with the K2 rate limit on others and the own rate limit
        lo = np.full(slices[-1].stop, -cfg.accel_max)
        hi = np.full(slices[-1].stop, cfg.accel_max)
        for i, (s, sl) in enumerate(zip(states, slices)):
            prev = last.get(s.id) if fresh else None
            if prev is None:
                continue
            root = math.sqrt(sl.stop - sl.start)
            if i > 0 and cfg.enforce_k2:
                limit = cfg.k2 * cfg.dt / root
            elif i == 0 and self.self_rate_limit is not None:
                limit = self.self_rate_limit * cfg.dt / root
            else:
                continue
            lo[sl] = np.maximum(lo[sl], np.minimum(prev - limit, cfg.accel_max))
            hi[sl] = np.minimum(hi[sl], np.maximum(prev + limit, -cfg.accel_max))
        game = Game.build(states, costs, cfg, lower=lo, upper=hi, constants=self.constants)
        warm = np.concatenate([last.get(s.id, np.zeros(sl.stop - sl.start))
                               for s, sl in zip(states, slices)])

        pm.stamp = stamp
        fault = self.inject("predict") if self.inject is not None else None
        try:
            if fault == "exception":
                raise RuntimeError("injected solver exception (test-only fault injection)")
            if fault == "overrun":  # a tick that takes longer than its budget
                time.sleep(max(0.0, deadline - time.perf_counter()) + 1e-3)
            if self.method.predictor is PredictorKind.BEST_RESPONSE:
                result = self._best_response(game, warm)
            else:
                result = self.solver.solve(game, warm_start=warm, deadline=deadline)
            if fault == "nonconvergence":
                result = dataclasses.replace(result, success=False)
        except Exception as exc:
            pm.predicted = {}
            return self._result(stamp, None, None, t_start, deadline,
                                f"predictor failed: {type(exc).__name__}: {exc}")
        if not result.success:  # an unconverged a+ is not used: the corrector brakes
            pm.predicted = {}
            return self._result(stamp, None, result, t_start, deadline,
                                "predictor did not converge: no local solve succeeded")
        a_plus = {s.id: result.actions[sl].copy() for s, sl in zip(states, slices)}
        pm.predicted = {k: v.copy() for k, v in a_plus.items()}
        prediction = prediction_of(game, tuple(s.id for s in states), a_plus)
        return self._result(stamp, prediction, result, t_start, deadline, "")

    def _result(self, stamp: float, prediction: Prediction | None,
                solve: SolveResult | None, t_start: float, deadline: float,
                fallback: str) -> PredictorResult:
        """The tick's result, timed against the watchdog's deadline (and counted)."""
        now = time.perf_counter()
        over = now > deadline or bool(solve is not None and solve.budget_exceeded)
        self.overruns += over
        return PredictorResult(stamp=stamp, prediction=prediction, solve=solve,
                               time=now - t_start, fallback=fallback,
                               budget_exceeded=over, overruns=self.overruns)

    def _best_response(self, game: Game, warm: FloatArray) -> SolveResult:
        """Algorithm 1 from the warm start, reported as a :class:`SolveResult` (its
        ``iterations`` and ``local_solves`` count single-agent optimisations)."""
        br = best_response_dynamics(game, self.solver, start=warm)
        return SolveResult(actions=br.actions, value=float(game.potential(br.actions)[0]),
                           success=br.converged, iterations=br.optimizations,
                           local_solves=br.optimizations, fallback_used=False,
                           budget_exceeded=False, solve_time=br.solve_time)


def _slices(dims: Sequence[int]) -> list[slice]:
    """Each agent's slice of a joint action of agents with ``dims`` components."""
    ends = np.cumsum(dims)
    return [slice(int(e) - d, int(e)) for e, d in zip(ends, dims)]
