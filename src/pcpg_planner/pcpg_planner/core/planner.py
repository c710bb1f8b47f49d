"""The ROS-free facade: ``PCPGPlanner(config).step(stamp, ego, others) -> Decision``.

A :class:`PCPGPlanner` composes the two stages, :class:`~.predictor.Predictor` and
:class:`~.correction.Corrector`, over one set of :class:`~.beliefs.Beliefs`.

One call runs one tick of the paper's loop for one decision maker:

1. beliefs: each agent's lane reference (direction and lateral reference point) is latched
   the first time it is seen (the paper's agents keep the lateral position they start
   with); the others get the *assumed* typical cost (``assumed_theta``, assumed speed);
2. observed actions ``a*(t-1) = (v(t) - v(t-1)) / dt`` and deviations
   ``omega = a*(t-1) - a+(t-1)`` (eq. 16); an agent seen for the first time has omega 0;
3. predictor (Algorithm 2): minimiser over the whole box ``a+(t)`` of the potential; with
   ``enforce_k2`` each other agent's prediction stays within ``K2 dt`` of its last one;
4. corrector (Algorithm 3): ``a_hat = clip(a+ + omega)`` (eq. 18), reachable sets from
   ``C = K1 + K2`` (Theorem 2), and the ego's safety-conscious best response (eq. 17,
   Theorem 3) -- or, for method ``pg``, the predictor's own ego action;
5. a runtime monitor of the Theorem 2 bound.

Any exception inside a solve is caught: the ego then brakes along its lane (the stated
safe command) and the decision says why. The same braking fallback is taken when the
predictor's solve did not converge (no local solve succeeded) and when the corrector's
best response fails. ``inject`` is a test-only hook that makes these faults happen on
purpose. The same object is used by the ROS nodes and the batch studies, so both give the
same numbers.

Every decision does fixed work, bounded by counts (seeds, local solves, iterations,
screen sizes), never by the clock: the same inputs give the same decision, bit for bit,
on any machine, at any load and in any process split. ``time_budget`` is a watchdog: a
decision that takes longer is reported (``Diagnostics.budget_exceeded``, counted in
``budget_overruns``) and its command is used as it is.

``step`` is ``predict`` (3) then ``correct`` (2, 4, 5), and the two stages keep separate
memories, so they can run in two processes (the predictor and corrector nodes): the
predictor remembers its own last ``a+`` (warm start, K2 box); the corrector remembers the
velocities it last observed and the ``a+`` it was last given (from the previous
``pcpg/prediction`` message), which is all eq. 16 needs. Split or not, the decision is
the same, with one exception: after a tick whose *corrector* failed, ``step`` also drops
the predictor's last ``a+`` (the next box is the full box), which a predictor in another
process cannot know.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence

from .config import PlannerConfig
from .correction import Corrector
from .decision import (
    Decision,
    Diagnostics,
    Observation,
    Prediction,
    PredictorResult,
    nearest_players,
)
from .game import CostParams, FloatArray, Model
from .method import Method
from .nlp import ProblemCache
from .options import SolverOptions
from .predictor import Predictor
from .safety import BoundMonitor
from .solver import PotentialMinimiser
from .stage import FaultHook

__all__ = ["Decision", "Diagnostics", "Observation", "PCPGPlanner", "Prediction",
           "PredictorResult", "nearest_players"]


class PCPGPlanner:
    """Predictor-corrector potential game for one decision maker (by default the ego).

    ``self_cost`` is the decision maker's own (true) cost; the others get typical costs.
    ``model`` is the agent model of every agent (planar for oncoming and merge, path for
    the intersection). ``self_rate_limit`` [m/s^3], if given, limits how fast the decision
    maker's own action may change (used for simulated human drivers). ``options`` set the
    solvers' limits and paths; ``cache`` (default: a new one built with ``options``)
    holds the built solver problems and may be shared by several planners.
    ``known_costs`` (agent id -> cost) are others' true costs the decision maker is told
    instead of assuming the typical one (:class:`~.beliefs.Beliefs`).
    """

    def __init__(
        self,
        config: PlannerConfig,
        *,
        method: str | Method = "pcpg",
        model: Model = Model.PLANAR,
        self_cost: CostParams | None = None,
        self_rate_limit: float | None = None,
        cache: ProblemCache | None = None,
        options: SolverOptions | None = None,
        known_costs: Mapping[str, CostParams] | None = None,
    ) -> None:
        self.predictor = Predictor(config, method, model=model, self_cost=self_cost,
                                   self_rate_limit=self_rate_limit, cache=cache,
                                   options=options)
        p = self.predictor
        self.corrector = Corrector(config, p.method, cache=p.cache, options=p.options,
                                   beliefs=p.beliefs, constants=p.constants)
        self.config, self.method, self.options = config, p.method, p.options
        self.cache, self.constants = p.cache, p.constants
        #: lanes and costs, read by both stages
        self.beliefs = p.beliefs
        self.beliefs.known_costs = dict(known_costs or {})

    def with_options(self, options: SolverOptions) -> PCPGPlanner:
        """A planner of the same config, method, model, own cost and problem cache, with
        other ``options`` and a fresh memory (for example the node warm-up's forced
        solver paths); this planner is not changed."""
        out = PCPGPlanner(self.config, method=self.method, model=self.model,
                          self_cost=self.self_cost, self_rate_limit=self.self_rate_limit,
                          cache=self.cache, options=options,
                          known_costs=self.known_costs)
        out.constants = out.predictor.constants = out.corrector.constants = self.constants
        return out

    # -- the stages' parts, as one planner's ----------------------------------------
    @property
    def model(self) -> Model:
        """Every agent's model (the beliefs')."""
        return self.beliefs.model

    @property
    def self_cost(self) -> CostParams:
        """The decision maker's own cost (the beliefs')."""
        return self.beliefs.self_cost

    @self_cost.setter
    def self_cost(self, cost: CostParams) -> None:
        self.beliefs.self_cost = cost

    @property
    def known_costs(self) -> dict[str, CostParams]:
        """The others' costs the decision maker is told (the beliefs')."""
        return self.beliefs.known_costs

    @property
    def self_rate_limit(self) -> float | None:
        """The limit on the decision maker's own action change [m/s^3] (the predictor's)."""
        return self.predictor.self_rate_limit

    @property
    def lanes(self) -> dict[str, tuple[FloatArray, FloatArray]]:
        """Each agent's lane reference, least recently used first (the beliefs')."""
        return self.beliefs.lanes

    @property
    def solver(self) -> PotentialMinimiser:
        """The predictor's potential solver."""
        return self.predictor.solver

    @solver.setter
    def solver(self, solver: PotentialMinimiser) -> None:
        self.predictor.solver = solver

    @property
    def monitor(self) -> BoundMonitor:
        """The corrector's monitor of the Theorem 2 bound."""
        return self.corrector.monitor

    @property
    def inject(self) -> FaultHook | None:
        """Test-only fault injection: called with "predict" or "correct" once per call of
        that stage; returns None or a fault to simulate: "exception" (the solve raises),
        "nonconvergence" (predictor: no local solve converged) or "overrun" (the solve
        spends the whole tick budget). Never set in production."""
        return self.predictor.inject

    @inject.setter
    def inject(self, hook: FaultHook | None) -> None:
        self.predictor.inject = self.corrector.inject = hook

    # -- beliefs -----------------------------------------------------------------------
    def reset(self) -> None:
        """Forget all history (lanes, velocities, predictions, monitor)."""
        self.beliefs.reset()
        self.predictor.reset()
        self.corrector.reset()

    def set_lane(self, agent_id: str, point: Sequence[float], heading: Sequence[float]) -> None:
        """Fix an agent's lane reference (a point on its lane centre and its direction)."""
        self.beliefs.set_lane(agent_id, point, heading)

    def set_desired_speed(self, speed: float) -> None:
        """Set the ego's own desired speed [m/s] (its other cost weights unchanged)."""
        self.beliefs.set_desired_speed(speed)

    # -- one tick ----------------------------------------------------------------------
    def step(self, stamp: float, ego: Observation, others: Sequence[Observation],
             *, deadline: float | None = None) -> Decision:
        """Plan one tick. ``ego`` is the decision maker; ``others`` its surroundings.

        The same as :meth:`predict` then :meth:`correct` on this object, with one tick
        budget shared by both.
        """
        if deadline is None:
            deadline = time.perf_counter() + self.config.time_budget
        predicted = self.predict(stamp, ego, others, deadline=deadline)
        decision = self.correct(stamp, ego, others, predicted, deadline=deadline)
        if decision.diagnostics.fallback:  # a failed tick leaves no a+ for the next box
            self.predictor.forget()
        return decision

    def predict(self, stamp: float, ego: Observation, others: Sequence[Observation],
                *, deadline: float | None = None) -> PredictorResult:
        """The predictor stage for one tick (:meth:`.Predictor.predict`)."""
        return self.predictor.predict(stamp, ego, others, deadline=deadline)

    def correct(self, stamp: float, ego: Observation, others: Sequence[Observation],
                predicted: PredictorResult | Prediction | None,
                *, deadline: float | None = None) -> Decision:
        """The corrector stage for one tick (:meth:`.Corrector.correct`)."""
        return self.corrector.correct(stamp, ego, others, predicted, deadline=deadline)
