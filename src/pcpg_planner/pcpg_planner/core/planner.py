"""The ROS-free facade: ``PCPGPlanner(config).step(stamp, ego, others) -> Decision``.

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
predictor's solve did not converge (no local solve succeeded) or returned after the tick's
deadline (its answer is stale; only with ``overrun_fallback``, which the real-time nodes
set, and not on a tick that had to build a solver problem, the one-off cost of a new game
size), and when the corrector's best response fails or overruns.
``inject`` is a test-only hook that makes these faults happen on purpose. The same object
is used by the ROS nodes and the batch studies, so both give the same numbers.

``step`` is ``predict`` (3) then ``correct`` (2, 4, 5), and the two halves keep separate
memories, so they can run in two processes (the predictor and corrector nodes): the
predictor remembers its own last ``a+`` (warm start, K2 box); the corrector remembers the
velocities it last observed and the ``a+`` it was last given (from the previous
``pcpg/prediction`` message), which is all eq. 16 needs. Split or not, the decision is
the same, with one exception: after a tick whose *corrector* failed, ``step`` also drops
the predictor's last ``a+`` (the next box is the full box), which a predictor in another
process cannot know.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence

import numpy as np

from .config import PlannerConfig
from .corrector import SafeResponse, corrected_actions, observed_actions, safe_best_response
from .game import AgentState, ConstantsCache, CostParams, FloatArray, Game, Model
from .method import Method, PredictorKind
from .nlp import ProblemCache
from .options import SolverOptions
from .safety import BoundMonitor, max_box_error, reach_radii
from .solver import PotentialSolver, SolveResult, best_response_dynamics

__all__ = ["Decision", "Diagnostics", "Observation", "PCPGPlanner", "Prediction",
           "PredictorResult", "nearest_players"]

@dataclasses.dataclass(frozen=True)
class Observation:
    """What is observed of one agent at one instant (world frame, SI units).

    ``heading`` is the agent's lane direction where known (for example from its
    odometry orientation); otherwise the direction of its velocity is latched.
    """

    id: str
    position: FloatArray
    velocity: FloatArray
    heading: FloatArray | None = None
    length: float = 4.4
    width: float = 1.8


def nearest_players(ego: Observation, others: Sequence[Observation],
                    max_others: int) -> list[Observation]:
    """The ``max_others`` agents nearest to the ego (all when ``max_others`` <= 0), in
    their given order; ties in distance go to the smaller id, so the predictor and the
    corrector, given one snapshot, choose the same players. A cap for crowded scenes: the
    game's cost grows with the square of its players (51 players: ~12 s to build the NLP
    and ~0.2 s per solve here, against ~20 ms for 9)."""
    if max_others <= 0 or len(others) <= max_others:
        return list(others)
    ranked = sorted(others, key=lambda o: (float(np.linalg.norm(
        np.asarray(o.position, float) - np.asarray(ego.position, float))), o.id))
    keep = {id(o) for o in ranked[:max_others]}
    return [o for o in others if id(o) in keep]


@dataclasses.dataclass(frozen=True)
class Prediction:
    """A joint prediction: per agent constant action and the states of steps 1..T."""

    ids: tuple[str, ...]
    actions: dict[str, FloatArray]  #: each agent's action components
    positions: FloatArray  #: (T, N, 2)
    velocities: FloatArray  #: (T, N, 2)
    accelerations: FloatArray  #: (N, 2) world accelerations (constant over the horizon)


@dataclasses.dataclass(frozen=True)
class Diagnostics:
    """Per-decision figures for ``diagnostics`` and the studies."""

    predictor_time: float = 0.0
    corrector_time: float = 0.0
    iterations: int = 0
    local_solves: int = 0
    potential: float = math.nan
    converged: bool = False
    players: int = 0
    omega_norm: float = 0.0
    safe: bool = True
    margin: float = math.inf
    fallback: str = ""  #: "" or why the safe fallback command was used
    solver_fallback: bool = False  #: IPOPT was needed
    budget_exceeded: bool = False
    bound_held: bool = True
    bound_violations: int = 0
    bound_ticks: int = 0
    empirical_c: float = 0.0

    @property
    def total_time(self) -> float:
        return self.predictor_time + self.corrector_time


@dataclasses.dataclass(frozen=True)
class Decision:
    """One tick's output: the ego command and what it was based on."""

    stamp: float
    command: FloatArray  #: ego world acceleration (ax, ay) [m/s^2]
    ego_action: FloatArray  #: the ego's action components
    prediction: Prediction  #: the predictor's PSNE a+(t)
    corrected: Prediction  #: corrected prediction of others + ego response
    diagnostics: Diagnostics


@dataclasses.dataclass(frozen=True)
class PredictorResult:
    """What :meth:`PCPGPlanner.predict` returns: the predictor's ``a+(t)`` and its solve."""

    stamp: float
    prediction: Prediction | None  #: a+(t); None when the predictor failed
    solve: SolveResult | None  #: the potential minimisation (None: failed or not known)
    time: float  #: predictor wall time [s]
    fallback: str = ""  #: why the predictor failed ("" when it did not)


@dataclasses.dataclass
class _PredictorMemory:
    stamp: float | None = None
    predicted: dict[str, FloatArray] = dataclasses.field(default_factory=dict)  #: a+(t-1)


@dataclasses.dataclass
class _Memory:
    """The corrector's memory: last tick's observed velocities and the a+ it was given."""

    stamp: float | None = None
    velocities: dict[str, FloatArray] = dataclasses.field(default_factory=dict)
    predicted: dict[str, FloatArray] = dataclasses.field(default_factory=dict)
    tick: int = 0
    omega_filtered: dict[str, FloatArray] = dataclasses.field(default_factory=dict)


class PCPGPlanner:
    """Predictor-corrector potential game for one decision maker (by default the ego).

    ``self_cost`` is the decision maker's own (true) cost; the others get typical costs.
    ``model`` is the agent model of every agent (planar for oncoming and merge, path for
    the intersection). ``self_rate_limit`` [m/s^3], if given, limits how fast the decision
    maker's own action may change (used for simulated human drivers). ``options`` set the
    solvers' limits and paths; ``cache`` (default: a new one built with ``options``)
    holds the built solver problems and may be shared by several planners.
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
    ) -> None:
        self.config = config
        #: the predictor kind and the correction rule (a name is parsed: Method.parse)
        self.method = Method.parse(method)
        self.model = model
        self.self_cost = self_cost or CostParams.typical(
            config, theta=config.theta_ego, desired_speed=config.ego_desired_speed)
        self.self_rate_limit = self_rate_limit
        self.options = options if options is not None else SolverOptions()
        self.cache = cache if cache is not None else ProblemCache(config.max_iter,
                                                                   self.options)
        self.solver = PotentialSolver(config, self.cache, self.options)
        #: the constants shared by the games of one instant (predictor, corrector, solo)
        self.constants = ConstantsCache()
        self.lanes: dict[str, tuple[FloatArray, FloatArray]] = {}
        self.monitor = BoundMonitor(config.error_bound, config.dt, config.horizon_steps)
        self._mem = _Memory()
        self._pmem = _PredictorMemory()
        #: Test-only fault injection: called with "predict" or "correct" once per call of
        #: that half; returns None or a fault to simulate: "exception" (the solve raises),
        #: "nonconvergence" (predictor: no local solve converged) or "overrun" (the solve
        #: spends the whole tick budget). Never set in production.
        self.inject: Callable[[str], str | None] | None = None
        #: Discard an answer that comes after the tick's deadline (brake instead). Set by
        #: the real-time nodes; off for batch studies, whose results must not depend on
        #: the machine's load.
        self.overrun_fallback = False

    def with_options(self, options: SolverOptions) -> PCPGPlanner:
        """A planner of the same config, method, model, own cost and problem cache, with
        other ``options`` and a fresh memory (for example the node warm-up's forced
        solver paths); this planner is not changed."""
        out = PCPGPlanner(self.config, method=self.method, model=self.model,
                          self_cost=self.self_cost, self_rate_limit=self.self_rate_limit,
                          cache=self.cache, options=options)
        out.constants = self.constants
        return out

    # -- beliefs -----------------------------------------------------------------------
    def reset(self) -> None:
        """Forget all history (lanes, velocities, predictions, monitor)."""
        self.lanes.clear()
        self.monitor = BoundMonitor(self.config.error_bound, self.config.dt,
                                    self.config.horizon_steps)
        self._mem = _Memory()
        self._pmem = _PredictorMemory()

    def set_lane(self, agent_id: str, point: Sequence[float], heading: Sequence[float]) -> None:
        """Fix an agent's lane reference (a point on its lane centre and its direction)."""
        h = np.asarray(heading, float)
        self._keep_lane(agent_id, (np.asarray(point, float), h / np.linalg.norm(h)))

    def _keep_lane(self, agent_id: str, lane: tuple[FloatArray, FloatArray]) -> None:
        """Store ``agent_id``'s lane as the most recently used one; past
        ``options.lane_memory`` ids, forget the least recently used (a deployment meets
        new ids without end, and each id's lane is otherwise kept for the process's
        life)."""
        self.lanes.pop(agent_id, None)
        self.lanes[agent_id] = lane
        while len(self.lanes) > self.options.lane_memory:
            del self.lanes[next(iter(self.lanes))]

    def set_desired_speed(self, speed: float) -> None:
        """Set the ego's own desired speed [m/s] (its other cost weights unchanged)."""
        self.self_cost = dataclasses.replace(self.self_cost, desired_speed=float(speed))

    def _state(self, obs: Observation) -> AgentState:
        lane = self.lanes.get(obs.id)
        if lane is not None and next(reversed(self.lanes)) != obs.id:
            self._keep_lane(obs.id, lane)  # most recently used
        if lane is None:
            if obs.heading is not None and np.linalg.norm(obs.heading) > 1e-9:
                h = np.asarray(obs.heading, float)
            elif np.linalg.norm(obs.velocity) > 0.1:
                h = np.asarray(obs.velocity, float)
            else:
                h = np.array([0.0, 1.0])
            lane = (np.asarray(obs.position, float).copy(), h / np.linalg.norm(h))
            self._keep_lane(obs.id, lane)
        vel = np.asarray(obs.velocity, float)
        if self.model is Model.PATH:  # a path agent's velocity is along its path
            vel = float(vel @ lane[1]) * lane[1]
        return AgentState(id=obs.id, position=obs.position, velocity=vel, heading=lane[1],
                          lane_point=lane[0], model=self.model, length=obs.length,
                          width=obs.width)

    def _typical_cost(self, state: AgentState) -> CostParams:
        cfg = self.config
        speed = (cfg.assumed_desired_speed if cfg.assumed_speed_mode == "fixed"
                 else max(0.0, state.speed_along))
        return CostParams.typical(cfg, theta=cfg.assumed_theta, desired_speed=speed)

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
            self._pmem.predicted = {}
        return decision

    def predict(self, stamp: float, ego: Observation, others: Sequence[Observation],
                *, deadline: float | None = None) -> PredictorResult:
        """Algorithm 2 for one tick: the minimiser over the whole box ``a+(t)`` of the potential.

        Uses only the predictor's own memory (its last ``a+`` for the warm start and the
        K2 and own rate limits), so a predictor in one process and a corrector in another
        give the same decision as :meth:`step`.
        """
        t_start = time.perf_counter()
        cfg = self.config
        if deadline is None:
            deadline = t_start + cfg.time_budget
        states = [self._state(ego)] + [self._state(o) for o in others]
        costs = [self.self_cost] + [self._typical_cost(s) for s in states[1:]]
        dim = self.model.dim
        pm = self._pmem
        fresh = self._fresh(pm.stamp, stamp)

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
        prediction = self._prediction(game, tuple(s.id for s in states), a_plus)
        return PredictorResult(stamp=stamp, prediction=prediction, solve=result,
                               time=t_pred - t_start)

    def correct(self, stamp: float, ego: Observation, others: Sequence[Observation],
                predicted: PredictorResult | Prediction | None,
                *, deadline: float | None = None) -> Decision:
        """Algorithm 3 for one tick, given the predictor's ``a+(t)`` (``predicted``).

        ``predicted`` is what :meth:`predict` returned, or a bare :class:`Prediction`
        (for example decoded from another process's ``pcpg/prediction``; its ``actions``
        may then be empty: they are read from its world accelerations), or None when the
        predictor has no answer for this tick (the ego then takes the safe fallback).
        The deviations ``omega = a*(t-1) - a+(t-1)`` use the observed velocities of this
        and the last corrected tick and the ``a+`` this corrector was given last tick.
        """
        t_start = time.perf_counter()
        cfg = self.config
        if deadline is None:
            deadline = t_start + cfg.time_budget
        fault = self.inject("correct") if self.inject is not None else None
        if predicted is None:
            predicted = PredictorResult(stamp=stamp, prediction=None, solve=None, time=0.0,
                                        fallback="predictor failed: no prediction for this tick")
        elif isinstance(predicted, Prediction):
            predicted = PredictorResult(stamp=stamp, prediction=predicted, solve=None,
                                        time=0.0)
        states = [self._state(ego)] + [self._state(o) for o in others]
        costs = [self.self_cost] + [self._typical_cost(s) for s in states[1:]]
        ids = tuple(s.id for s in states)
        dim = self.model.dim
        mem = self._mem

        # observed actions of step t-1 and deviations (eq. 16)
        elapsed = None if mem.stamp is None else stamp - mem.stamp
        fresh = self._fresh(mem.stamp, stamp)
        actual: dict[str, FloatArray] = {}
        omega: dict[str, FloatArray] = {}
        for s in states[1:]:
            w = np.zeros(dim)
            if fresh and s.id in mem.velocities:
                acc = observed_actions(mem.velocities[s.id], s.velocity, float(elapsed))
                act = acc if dim == 2 else np.array([acc @ s.heading])
                actual[s.id] = act
                if s.id in mem.predicted:
                    w = act - mem.predicted[s.id]
            if self.method.correction.filters_omega:  # exponential smoothing of omega
                gain = 1.0 - math.exp(-cfg.dt / cfg.omega_filter_tau)
                prev = mem.omega_filtered.get(s.id) if fresh else None
                w = w if prev is None else prev + gain * (w - prev)
            omega[s.id] = w
        bound_held = self.monitor.check(mem.tick, actual) if actual else True

        game = Game.build(states, costs, cfg,  # rollouts, and the ego's full box
                          constants=self.constants)
        if predicted.prediction is None:
            return self._fallback(stamp, states, game, predicted.fallback, t_start,
                                  bound_held)
        a_plus = self._actions(predicted.prediction, states)
        if a_plus is None:
            why = (f"prediction for {list(predicted.prediction.ids)} does not match the "
                   f"observed agents {list(ids)}")
            return self._fallback(stamp, states, game, why, t_start, bound_held)
        result = predicted.solve
        t_pred = time.perf_counter()
        fallback = ""
        box_lo, box_hi = np.full(dim, -cfg.accel_max), np.full(dim, cfg.accel_max)
        a_hat = {s.id: corrected_actions(a_plus[s.id], omega[s.id], box_lo, box_hi)
                 if i > 0 else a_plus[s.id] for i, s in enumerate(states)}
        if not self.method.correction.responds:
            a_hat = {k: (v if k == ids[0] else a_plus[k]) for k, v in a_hat.items()}
        response: SafeResponse | None = None
        if self.method.correction.responds and len(states) > 1:
            built = len(self.cache)
            try:
                if fault == "exception":
                    raise RuntimeError("injected solver exception (test-only fault injection)")
                if fault == "overrun":
                    time.sleep(max(0.0, deadline - time.perf_counter()) + 1e-3)
                response = self._respond(game, states, costs, a_hat)
            except Exception as exc:
                fallback = f"corrector failed: {type(exc).__name__}: {exc}"
            if not fallback and self.overrun_fallback and time.perf_counter() > deadline \
                    and len(self.cache) == built:
                fallback = (f"corrector overran the tick deadline: "
                            f"{time.perf_counter() - t_start:.3f} s")
        if fallback:
            return self._fallback(stamp, states, game, fallback, t_start, bound_held)
        ego_action = response.action if response is not None else a_plus[ids[0]]
        a_hat[ids[0]] = np.asarray(ego_action, float)
        t_corr = time.perf_counter()

        # bookkeeping for the next tick
        mem.velocities = {s.id: s.velocity.copy() for s in states}
        mem.predicted = a_plus
        mem.stamp = stamp
        mem.omega_filtered = {k: v.copy() for k, v in omega.items()}
        self.monitor.record(mem.tick, {k: v for k, v in a_hat.items() if k != ids[0]})
        mem.tick += 1

        prediction = (predicted.prediction if predicted.solve is not None
                      else self._prediction(game, ids, a_plus))
        corrected = self._prediction(game, ids, a_hat)
        command = corrected.accelerations[0].copy()
        diag = Diagnostics(
            predictor_time=predicted.time, corrector_time=t_corr - t_pred,
            iterations=(result.iterations if result else 0)
            + (response.iterations if response else 0),
            local_solves=result.local_solves if result else 0,
            potential=result.value if result else math.nan,
            converged=result.success if result else False, players=len(states),
            omega_norm=max((float(np.linalg.norm(w)) for w in omega.values()), default=0.0),
            safe=response.safe if response else True,
            margin=response.margin if response else math.inf,
            solver_fallback=bool(result and result.fallback_used)
            or bool(response and response.fallback_used),
            budget_exceeded=bool(result and result.budget_exceeded)
            or time.perf_counter() > deadline,
            bound_held=bound_held, bound_violations=self.monitor.violations,
            bound_ticks=self.monitor.ticks, empirical_c=self.monitor.max_ratio)
        return Decision(stamp=stamp, command=command, ego_action=np.asarray(ego_action, float),
                        prediction=prediction, corrected=corrected, diagnostics=diag)

    # -- helpers -------------------------------------------------------------------------
    def _fresh(self, last: float | None, stamp: float) -> bool:
        """Whether the last tick (at ``last``) is recent enough to carry its memory over."""
        elapsed = None if last is None else stamp - last
        return elapsed is not None and 0.0 < elapsed <= 3.0 * self.config.dt + 1e-9

    def _actions(self, prediction: Prediction,
                 states: list[AgentState]) -> dict[str, FloatArray] | None:
        """Each agent's action components in ``prediction`` (None: other agents).

        Its ``actions`` are used as they are when complete; otherwise (a prediction read
        from a message) they are read from its world accelerations: as they are for a
        planar agent (exact), along the lane for a path agent.
        """
        ids = tuple(s.id for s in states)
        if tuple(prediction.ids) != ids:
            return None
        dim = self.model.dim
        given = prediction.actions
        if all(k in given and np.shape(given[k]) == (dim,) for k in ids):
            return {k: np.asarray(given[k], float).copy() for k in ids}
        acc = np.asarray(prediction.accelerations, float)
        if acc.shape != (len(ids), 2):
            return None
        if dim == 2:
            return {k: acc[j].copy() for j, k in enumerate(ids)}
        return {s.id: np.array([float(acc[j] @ s.heading)]) for j, s in enumerate(states)}

    def _best_response(self, game: Game, warm: FloatArray) -> SolveResult:
        """Algorithm 1 from the warm start, reported as a :class:`SolveResult` (its
        ``iterations`` and ``local_solves`` count single-agent optimisations)."""
        br = best_response_dynamics(game, self.solver, start=warm)
        return SolveResult(actions=br.actions, value=float(game.potential(br.actions)[0]),
                           success=br.converged, iterations=br.optimizations,
                           local_solves=br.optimizations, fallback_used=False,
                           budget_exceeded=False, solve_time=br.solve_time)

    def _respond(self, game: Game, states: list[AgentState], costs: list[CostParams],
                 a_hat: dict[str, FloatArray]) -> SafeResponse:
        cfg = self.config
        dim = self.model.dim
        joint = np.concatenate([a_hat[s.id] for s in states])
        pos, _ = game.rollout(joint)
        others_pos = np.transpose(pos[0, :, 1:, :], (1, 0, 2))  # (M, T, 2)
        use = self.method.correction.safe
        reach = np.zeros((len(states) - 1, cfg.horizon_steps))
        if use:
            box_lo = np.full(dim, -cfg.accel_max)
            box_hi = np.full(dim, cfg.accel_max)
            emax = np.array([max_box_error(a_hat[s.id], box_lo, box_hi) for s in states[1:]])
            reach = reach_radii(cfg.error_bound, cfg.dt, cfg.horizon_steps, emax)
        # a planar agent can reach a ball of radius r_k; a path agent only the segment of
        # half-length r_k along its path (Theorem 2 bounds its error along the path)
        path = self.model is Model.PATH
        radii = np.zeros_like(reach) if path else reach
        halves = reach if path else np.zeros_like(reach)
        axes = np.array([s.heading for s in states[1:]]).reshape(-1, 2)
        # `game` has the ego's full box (no rate limit) and this instant's constants
        return safe_best_response(states[0], costs[0], others_pos, radii, game_like=game,
                                  cache=self.cache, safe_distance=cfg.safe_distance,
                                  use_constraints=use, half_lengths=halves, axes=axes,
                                  substeps=cfg.safety_substeps, options=self.options)

    def _prediction(self, game: Game, ids: tuple[str, ...],
                    actions: dict[str, FloatArray]) -> Prediction:
        joint = np.concatenate([actions[i] for i in ids])
        pos, vel = game.rollout(joint)
        acc = game.world_accel(joint)[0]
        return Prediction(ids=ids, actions={k: v.copy() for k, v in actions.items()},
                          positions=pos[0], velocities=vel[0], accelerations=acc)

    def _fallback(self, stamp: float, states: list[AgentState], game: Game, why: str,
                  t_start: float, bound_held: bool) -> Decision:
        """Braking along the lane, bounded by the action box: the stated safe command."""
        cfg = self.config
        dim = self.model.dim
        ids = tuple(s.id for s in states)
        ego = states[0]
        brake = np.zeros(dim)
        if dim == 2:
            v = ego.velocity
            speed = float(np.linalg.norm(v))
            if speed > 1e-6:
                a = -min(cfg.accel_max, speed / cfg.dt) * v / speed
                brake = np.clip(a, -cfg.accel_max, cfg.accel_max)
        else:
            brake = np.array([-min(cfg.accel_max, max(0.0, ego.speed_along) / cfg.dt)])
        actions = {s.id: np.zeros(dim) for s in states}
        actions[ids[0]] = brake
        self._mem.stamp = stamp
        self._mem.velocities = {s.id: s.velocity.copy() for s in states}
        self._mem.predicted = {}  # no a+ of a failed tick: the next omega is 0
        self._mem.tick += 1
        pred = self._prediction(game, ids, actions)
        diag = Diagnostics(predictor_time=time.perf_counter() - t_start, players=len(states),
                           converged=False, safe=False, fallback=why, bound_held=bound_held,
                           bound_violations=self.monitor.violations,
                           bound_ticks=self.monitor.ticks, empirical_c=self.monitor.max_ratio)
        return Decision(stamp=stamp, command=pred.accelerations[0].copy(), ego_action=brake,
                        prediction=pred, corrected=pred, diagnostics=diag)
