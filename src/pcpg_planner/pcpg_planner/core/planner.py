"""The ROS-free facade: ``PCPGPlanner(config).step(stamp, ego, others) -> Decision``.

A :class:`PCPGPlanner` composes the two stages, :class:`~.predictor.Predictor` and
:class:`~.correction.Corrector`, over one set of :class:`~.beliefs.Beliefs`.

One call runs one tick of the paper's loop for one decision maker:

0. players: with ``max_others`` > 0, only the ``max_others`` others nearest the ego
   (:func:`~.decision.nearest_players`) enter the game;
1. beliefs: each agent's lane reference (direction and lateral reference point) is latched
   the first time it is seen (the paper's agents keep the lateral position they start
   with) unless given (:meth:`PCPGPlanner.set_lane`); the others get the *assumed*
   typical cost (``assumed_theta``, assumed speed) unless told otherwise
   (:meth:`PCPGPlanner.set_agent`);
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

from .beliefs import as_model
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
from .errors import PCPGError
from .game import CostParams, FloatArray, Model
from .lanes import LanePath
from .method import Method
from .nlp import ProblemCache
from .options import SolverOptions
from .predictor import Predictor
from .safety import BoundMonitor
from .solver import PotentialMinimiser
from .stage import FaultHook

__all__ = ["Decision", "Diagnostics", "Model", "Observation", "PCPGPlanner", "Prediction",
           "PredictorResult", "ProblemCache", "nearest_players"]


class PCPGPlanner:
    """Predictor-corrector potential game for one decision maker (by default the ego).

    ``config`` holds every game, cost, safety and solver constant
    (:meth:`PlannerConfig.from_yaml` reads one from a parameter file).
    ``method`` is ``"pcpg"`` (the default) or another :class:`~.method.Method` name.
    ``model`` is the decision maker's agent model (:class:`~.game.Model`: ``"planar"``, a
    2-D acceleration, as in the oncoming and merge studies; ``"path"``, an acceleration
    along its lane, as at the intersection) and ``others_model`` (default: ``model``) the
    others'; :meth:`set_agent` sets any one agent's.
    ``self_cost`` is the decision maker's own (true) cost (default: the typical cost with
    ``theta_ego`` and ``ego_desired_speed``); the others get typical costs.
    ``self_rate_limit`` [m/s^3], if given, limits how fast the decision maker's own action
    may change (used for simulated human drivers). ``options`` set the solvers' limits and
    paths. ``cache`` is the problem/solver cache (:class:`~.nlp.ProblemCache`): the
    CasADi problems, built on first use for each game structure (models and number of
    players; the first tick of a new structure builds its problems, later ticks reuse
    them) and kept for the cache's life; default a new one, built with ``options``
    and ``config.max_iter``. Several planners (for example one per simulated vehicle)
    should share one, ``ProblemCache(config.max_iter, options)``, of the same
    ``max_iter`` and options. ``max_others`` caps the players: each tick only the
    ``max_others`` others nearest the ego enter the game (0, the default: all of them);
    the game's cost grows with the square of its players, so a crowded scene needs it
    (:func:`~.decision.nearest_players`). ``known_costs`` (agent id -> cost) are others'
    true costs the decision maker is told instead of assuming the typical one
    (:class:`~.beliefs.Beliefs`).
    """

    def __init__(
        self,
        config: PlannerConfig,
        *,
        method: str | Method = "pcpg",
        model: Model | str = Model.PLANAR,
        self_cost: CostParams | None = None,
        self_rate_limit: float | None = None,
        cache: ProblemCache | None = None,
        options: SolverOptions | None = None,
        known_costs: Mapping[str, CostParams] | None = None,
        others_model: Model | str | None = None,
        max_others: int = 0,
    ) -> None:
        if isinstance(max_others, bool) or not isinstance(max_others, int) or max_others < 0:
            raise PCPGError(f"max_others must be an integer >= 0 (0: no cap), "
                            f"got {max_others!r}.")
        self.max_others = max_others
        self.predictor = Predictor(
            config, method, model=as_model(model), self_cost=self_cost,
            self_rate_limit=self_rate_limit, cache=cache, options=options,
            others_model=None if others_model is None else as_model(others_model,
                                                                    "others_model"))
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
                          known_costs=self.known_costs, others_model=self.others_model,
                          max_others=self.max_others)
        out.beliefs.settings = dict(self.beliefs.settings)
        out.constants = out.predictor.constants = out.corrector.constants = self.constants
        return out

    # -- the stages' parts, as one planner's ----------------------------------------
    @property
    def model(self) -> Model:
        """The decision maker's default model (the beliefs')."""
        return self.beliefs.model

    @property
    def others_model(self) -> Model:
        """The others' default model (the beliefs')."""
        return self.beliefs.others_model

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
    def lanes(self) -> dict[str, tuple[FloatArray, FloatArray] | LanePath]:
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

    def set_lane(self, agent_id: str, point: Sequence[float] | Sequence[Sequence[float]]
                 | LanePath, heading: Sequence[float] | None = None, *,
                 offset: float = 0.0, left: float | Sequence[float] | None = None,
                 right: float | Sequence[float] | None = None) -> None:
        """Fix an agent's lane reference (the decision maker's included): ``point`` a
        point on its lane centre [m, world frame] and ``heading`` the lane's direction
        (any non-zero length); or, ``heading`` None, ``point`` its centreline as a
        polyline ``(P, 2)`` (or a :class:`~.lanes.LanePath`) with the ``offset`` [m, to
        the left] of the line it keeps and its corridor's road edges, ``left`` and
        ``right`` [m from the centreline, one or one per point; None: no edge]. Without
        it, an agent's lane is latched at its first observation (through its position,
        along ``Observation.heading``, else its velocity) and kept; call this again
        whenever the lane changes (a lane change, a new route segment). The lane is the
        line the agent's cost pulls it back to laterally (``q_lat``, in the lane's
        per-step frame on a polyline), along which its speed is measured
        (``desired_speed``), for a path agent the line it moves on, and its edges bound
        it (a barrier in its cost, a hard constraint on the decision maker's corrected
        action; :mod:`.frenet`). A straight two-point polyline without offset and edges
        is the same as a point and a direction."""
        self.beliefs.set_lane(agent_id, point, heading, offset=offset, left=left,
                              right=right)

    def set_desired_speed(self, speed: float) -> None:
        """Set the decision maker's own desired speed [m/s] (its other cost weights
        unchanged); for any agent's, :meth:`set_agent`."""
        self.beliefs.set_desired_speed(speed)

    def set_agent(self, agent_id: str, *, desired_speed: float | None = None,
                  theta: float | None = None, length: float | None = None,
                  width: float | None = None, model: Model | str | None = None) -> None:
        """Tell the planner what one agent is (the decision maker or another):

        * ``desired_speed`` [m/s] along its lane, in place of the assumed one
          (``assumed_desired_speed`` or, in ``assumed_speed_mode: current``, its speed);
          for the decision maker, in place of its own cost's;
        * ``theta``, its aggressiveness (eq. 34), in place of ``assumed_theta`` (for the
          decision maker, of ``theta_ego``);
        * ``length`` and ``width`` [m], its footprint, in place of the observation's;
        * ``model`` (``"planar"`` or ``"path"``), in place of the default model.

        Fields left None keep what was set before. Settings are kept per id until
        :meth:`clear_agent` (``reset`` keeps them); they override ``known_costs``'
        desired speed and theta. Bad values raise :class:`~.errors.PCPGError` naming the
        agent and the field."""
        self.beliefs.set_agent(agent_id, desired_speed=desired_speed, theta=theta,
                               length=length, width=width, model=model)

    def clear_agent(self, agent_id: str) -> None:
        """Forget what :meth:`set_agent` told of ``agent_id``."""
        self.beliefs.clear_agent(agent_id)

    # -- one tick ----------------------------------------------------------------------
    def step(self, stamp: float, ego: Observation, others: Sequence[Observation],
             *, deadline: float | None = None) -> Decision:
        """Plan one tick. ``ego`` is the decision maker; ``others`` its surroundings.

        The same as :meth:`predict` then :meth:`correct` on this object, with one tick
        budget shared by both.
        """
        if deadline is None:
            deadline = time.perf_counter() + self.config.time_budget
        others = self.players(ego, others)
        # both stages read one set of beliefs and the predictor changes none of it, so the
        # tick's states and costs are built (and validated) once, for both
        inputs = self.predictor.inputs(ego, others)
        predicted = self.predictor.predict(stamp, ego, others, deadline=deadline,
                                           inputs=inputs)
        decision = self.corrector.correct(stamp, ego, others, predicted, deadline=deadline,
                                          inputs=inputs)
        if decision.diagnostics.fallback:  # a failed tick leaves no a+ for the next box
            self.predictor.forget()
        return decision

    def predict(self, stamp: float, ego: Observation, others: Sequence[Observation],
                *, deadline: float | None = None) -> PredictorResult:
        """The predictor stage for one tick (:meth:`.Predictor.predict`), of the
        :meth:`players` of ``others``."""
        return self.predictor.predict(stamp, ego, self.players(ego, others),
                                      deadline=deadline)

    def correct(self, stamp: float, ego: Observation, others: Sequence[Observation],
                predicted: PredictorResult | Prediction | None,
                *, deadline: float | None = None) -> Decision:
        """The corrector stage for one tick (:meth:`.Corrector.correct`), of the
        :meth:`players` of ``others``."""
        return self.corrector.correct(stamp, ego, self.players(ego, others), predicted,
                                      deadline=deadline)

    def players(self, ego: Observation, others: Sequence[Observation]) -> list[Observation]:
        """The others that enter the game: the ``max_others`` nearest the ego (all when
        ``max_others`` is 0), in their given order."""
        return nearest_players(ego, others, self.max_others)
