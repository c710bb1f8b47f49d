"""The corrector stage (Algorithm 3): each tick, the ego's command from the predictor's
``a+(t)`` and what the others actually did.

1. observed actions ``a*(t-1) = (v(t) - v(t-1)) / dt`` and deviations
   ``omega = a*(t-1) - a+(t-1)`` (eq. 16; an agent seen for the first time has omega 0);
2. the corrected prediction ``a_hat = clip(a+ + omega)`` (eq. 18);
3. by the method's correction rule: the ego's best response to it, keeping ``d_safe``
   from the others' reachable sets for ``pcpg`` (eq. 17, Theorem 3), without them for
   ``pcpg-nominal``; for ``pg`` the predictor's own ego action. The sets are
   ``reach_set``'s: the paper's balls under ``C = K1 + K2`` (Theorem 2), or the 'jerk'
   sets under eq. 19 alone around each agent's observed ``a*(t-1)`` (core/safety.py);
4. a runtime monitor of the Theorem 2 bound (and, for the 'jerk' sets, of eq. 19), of
   the predictions the theorem speaks of (an agent whose omega(t-1) is not known --
   first seen, or no a+ last tick -- is bounded by the action box alone, and not
   monitored).

The stage remembers the velocities it last observed and the ``a+`` it was last given
(the previous ``pcpg/prediction``), which is all eq. 16 needs. A caller whose inputs are
asynchronous (each track with its own stamps) passes the observed actions instead
(``observed``): each agent's velocity change over its own samples' elapsed time. When
there is no prediction, or it names other agents, or the best response fails, the ego
brakes along its lane (the stated safe command) and the decision says why. The work of a
tick is fixed by counts; a decision that takes longer than ``time_budget`` is reported
(``budget_exceeded``, counted in ``budget_overruns``) and its command used as it is.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence

import numpy as np

from . import frenet, paths
from .beliefs import Beliefs, GameInputs
from .config import PlannerConfig
from .corrector import (
    SafeResponse,
    StopRule,
    corrected_actions,
    cover_others,
    observed_actions,
    standstill_offsets,
)
from .decision import (
    Decision,
    Diagnostics,
    Observation,
    Prediction,
    PredictorResult,
    is_fresh,
    prediction_of,
)
from .footprint import body_axis
from .game import AgentState, ConstantsCache, CostParams, FloatArray, Game, Model
from .method import Method
from .nlp import ProblemCache
from .options import SolverOptions
from .safety import BoundMonitor, braking_capsules, jerk_reach, max_box_error, reach_radii
from .stage import Stage
from .standstill import Lines, floor_motion

__all__ = ["Corrector", "CorrectorMemory"]


@dataclasses.dataclass
class CorrectorMemory:
    """What the corrector carries from one tick to the next."""

    stamp: float | None = None  #: the last corrected tick's stamp
    velocities: dict[str, FloatArray] = dataclasses.field(default_factory=dict)  #: v(t-1)
    predicted: dict[str, FloatArray] = dataclasses.field(default_factory=dict)  #: a+(t-1)
    tick: int = 0  #: ticks corrected so far (the bound monitor's clock)
    omega_filtered: dict[str, FloatArray] = dataclasses.field(default_factory=dict)


class Corrector(Stage):
    """Algorithm 3 for one decision maker, tick by tick.

    ``method`` gives the correction rule. ``beliefs`` (lanes and costs) may be shared with
    a predictor; by default the stage keeps its own, built from ``model`` and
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
        cache: ProblemCache | None = None,
        options: SolverOptions | None = None,
        beliefs: Beliefs | None = None,
        constants: ConstantsCache | None = None,
        others_model: Model | None = None,
    ) -> None:
        super().__init__(config, method, model=model, self_cost=self_cost, cache=cache,
                         options=options, beliefs=beliefs, constants=constants,
                         others_model=others_model)
        #: the safe best response of ``options.path`` (core/paths.py)
        self.safe_response = paths.safe_response(self.options, config)
        #: the kernel path's slim set-up of the response (None on the reference path)
        self._glue = paths.kernel_glue(self.options, config)
        self._stage = paths.kernel_stage(self.options)  #: the kernel's slim games
        self.monitor = self._new_monitor()
        self.memory = CorrectorMemory()

    def reset(self) -> None:
        """Forget the last tick, the monitor's history and the overrun count (the beliefs
        are the owner's)."""
        self.monitor = self._new_monitor()
        self.memory = CorrectorMemory()
        self.overruns = 0

    def _new_monitor(self) -> BoundMonitor:
        """The bound monitor of C, and of eq. 19 (K1) when the sets rest on it alone."""
        cfg = self.config
        return BoundMonitor(cfg.error_bound, cfg.dt, cfg.horizon_steps,
                            jerk=cfg.k1 if cfg.reach_set == "jerk" else None)

    def correct(self, stamp: float, ego: Observation, others: Sequence[Observation],
                predicted: PredictorResult | Prediction | None,
                *, deadline: float | None = None,
                observed: Mapping[str, Sequence[float]] | None = None,
                inputs: GameInputs | None = None) -> Decision:
        """Algorithm 3 for one tick, given the predictor's ``a+(t)`` (``predicted``).

        ``predicted`` is what :meth:`~.predictor.Predictor.predict` returned, or a bare
        :class:`Prediction` (for example decoded from another process's
        ``pcpg/prediction``; its ``actions`` may then be empty: they are read from its
        world accelerations), or None when the predictor has no answer for this tick (the
        ego then takes the safe fallback). The deviations ``omega = a*(t-1) - a+(t-1)``
        use the observed velocities of this and the last corrected tick and the ``a+``
        this corrector was given last tick; ``observed`` (id -> world acceleration
        [m/s^2], an id absent: not observed) replaces the velocity difference with the
        caller's observed actions (the ``a+`` of the last tick is still required, within
        ``is_fresh``). ``deadline`` (a ``time.perf_counter()``
        instant; default: ``time_budget`` from now) is the watchdog's: it changes no
        answer. ``inputs`` are ``self.beliefs.game_inputs(ego, others)`` when the caller
        has them already (:meth:`~.planner.PCPGPlanner.step` computes them once for both
        stages).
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
        states, costs = inputs if inputs is not None else self.beliefs.game_inputs(ego, others)
        ids = tuple(s.id for s in states)
        mem = self.memory

        # observed actions of step t-1 and deviations (eq. 16)
        elapsed = None if mem.stamp is None else stamp - mem.stamp
        fresh = is_fresh(mem.stamp, stamp, cfg.dt)
        actual: dict[str, FloatArray] = {}
        omega: dict[str, FloatArray] = {}
        known: set[str] = set()  # the others whose omega(t-1) is known (Theorem 2)
        for s in states[1:]:
            dim = s.model.dim
            w = np.zeros(dim)
            acc = None
            if observed is not None:
                if fresh and s.id in observed:
                    acc = np.asarray(observed[s.id], float)
            elif elapsed is not None and fresh and s.id in mem.velocities:
                acc = observed_actions(mem.velocities[s.id], s.velocity, float(elapsed))
            if acc is not None:
                act = acc if dim == 2 else np.array([acc @ s.heading])
                actual[s.id] = act
                if s.id in mem.predicted and mem.predicted[s.id].shape == (dim,):
                    w = act - mem.predicted[s.id]
                    known.add(s.id)
            if self.method.correction.filters_omega:  # exponential smoothing of omega
                gain = 1.0 - math.exp(-cfg.dt / cfg.omega_filter_tau)
                prev = mem.omega_filtered.get(s.id) if fresh else None
                w = w if prev is None or prev.shape != (dim,) else prev + gain * (w - prev)
            omega[s.id] = w
        bound_held = self.monitor.check(mem.tick, actual) if actual else True

        build = Game.build if self._stage is None else self._stage.kernel_game
        game = build(states, costs, cfg,  # rollouts, and the ego's full box
                     constants=self.constants)
        if predicted.prediction is None:
            return self._fallback(stamp, states, game, predicted.fallback, t_start,
                                  bound_held, deadline)
        a_plus = self._actions(predicted.prediction, states)
        if a_plus is None:
            why = (f"prediction for {list(predicted.prediction.ids)} does not match the "
                   f"observed agents {list(ids)}")
            return self._fallback(stamp, states, game, why, t_start, bound_held, deadline)
        result = predicted.solve
        t_pred = time.perf_counter()
        fallback = ""
        a_hat = ({s.id: corrected_actions(a_plus[s.id], omega[s.id],
                                          np.full(s.model.dim, -cfg.accel_max),
                                          np.full(s.model.dim, cfg.accel_max))
                  if i > 0 else a_plus[s.id] for i, s in enumerate(states)}
                 if self._stage is None
                 else self._stage.corrected(states, a_plus, omega, cfg.accel_max))
        if not self.method.correction.responds:
            a_hat = {k: (v if k == ids[0] else a_plus[k]) for k, v in a_hat.items()}
        response: SafeResponse | None = None
        if self.method.correction.responds and len(states) > 1:
            try:
                if fault == "exception":
                    raise RuntimeError("injected solver exception (test-only fault injection)")
                if fault == "overrun":  # a tick that takes longer than its budget
                    time.sleep(max(0.0, deadline - time.perf_counter()) + 1e-3)
                response = self._respond(game, states, costs, a_hat,
                                         {k: actual[k] for k in known})
            except Exception as exc:
                fallback = f"corrector failed: {type(exc).__name__}: {exc}"
        if fallback:
            return self._fallback(stamp, states, game, fallback, t_start, bound_held,
                                  deadline)
        ego_action = response.action if response is not None else a_plus[ids[0]]
        a_hat[ids[0]] = np.asarray(ego_action, float)
        t_corr = time.perf_counter()

        # bookkeeping for the next tick
        mem.velocities = {s.id: s.velocity.copy() for s in states}
        mem.predicted = a_plus
        mem.stamp = stamp
        mem.omega_filtered = {k: v.copy() for k, v in omega.items()}
        self.monitor.record(mem.tick, {k: v for k, v in a_hat.items() if k in known},
                            {k: actual[k] for k in known})
        mem.tick += 1

        prediction = (predicted.prediction if predicted.solve is not None
                      else prediction_of(game, ids, a_plus))
        corrected = (prediction_of(game, ids, a_hat) if self._stage is None or game.curved
                     else self._stage.kernel_prediction(game, ids, a_hat))
        command = corrected.accelerations[0].copy()
        over = bool(result and result.budget_exceeded) or time.perf_counter() > deadline
        self.overruns += over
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
            budget_exceeded=over, budget_overruns=self.overruns, bound_held=bound_held,
            bound_violations=self.monitor.violations, bound_ticks=self.monitor.ticks,
            empirical_c=self.monitor.max_ratio)
        return Decision(stamp=stamp, command=command, ego_action=np.asarray(ego_action, float),
                        prediction=prediction, corrected=corrected, diagnostics=diag)

    # -- helpers -------------------------------------------------------------------------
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
        given = prediction.actions
        if all(s.id in given and np.shape(given[s.id]) == (s.model.dim,) for s in states):
            return {k: np.asarray(given[k], float).copy() for k in ids}
        acc = np.asarray(prediction.accelerations, float)
        if acc.shape != (len(ids), 2):
            return None
        return {s.id: acc[j].copy() if s.model.dim == 2
                else np.array([float(acc[j] @ s.heading)]) for j, s in enumerate(states)}

    def _respond(self, game: Game, states: list[AgentState], costs: list[CostParams],
                 a_hat: dict[str, FloatArray], observed: dict[str, FloatArray]
                 ) -> SafeResponse:
        """The ego's safe best response to ``a_hat``; ``observed`` maps each other whose
        omega(t-1) is known to its observed ``a*(t-1)``."""
        cfg = self.config
        glue = self._glue
        if glue is not None and self.safe_response is glue.kernel_safe_best_response \
                and glue.takes(cfg, game):  # the kernel's own set-up: the same, slimmer
            out: SafeResponse = glue.kernel_respond(cfg, game, states, costs, a_hat,
                                                    observed, self.method.correction.safe,
                                                    self.cache, self.options)
            return out
        joint = np.concatenate([a_hat[s.id] for s in states])
        pos, _ = game.rollout(joint)
        others_pos = np.transpose(pos[0, :, 1:, :], (1, 0, 2))  # (M, T, 2)
        # each other's direction along its lane at each step (a curved game's turn)
        along = (np.transpose(game.frames.tan[:, 1:], (1, 0, 2)) if game.curved
                 else np.array([s.heading for s in states[1:]]).reshape(-1, 1, 2))
        # a car on a path brakes to a standstill; it does not back up (nor, with
        # `standstill`, does a planar one along its lane: core/standstill.py)
        for j, s in enumerate(states[1:]):
            if s.model is Model.PATH:
                off = standstill_offsets(max(s.speed_along, 0.0), a_hat[s.id], cfg.dt,
                                         cfg.horizon_steps)[0]
                others_pos[j] += off[:, None] * along[j]
            elif cfg.standstill:
                tangents = np.broadcast_to(along[j], (cfg.horizon_steps, 2))
                others_pos[j] += floor_motion(s.velocity, a_hat[s.id][None], tangents,
                                              cfg.dt)[0][0]
        use = self.method.correction.safe
        reach = np.zeros((len(states) - 1, cfg.horizon_steps))
        if use:
            emax = np.array([max_box_error(a_hat[s.id], np.full(s.model.dim, -cfg.accel_max),
                                           np.full(s.model.dim, cfg.accel_max))
                             for s in states[1:]])
            # Theorem 2 bounds the error of an agent whose omega(t-1) was observed; of
            # any other (first seen, or no a+ last tick) only the action box is known
            bound = np.array([cfg.reach_scale * cfg.error_bound if s.id in observed
                              else math.inf for s in states[1:]])
            reach = reach_radii(bound, cfg.dt, cfg.horizon_steps, emax)
            if cfg.reach_set == "jerk":  # eq. 19 alone, around a*(t-1) (core/safety.py)
                for j, s in enumerate(states[1:]):
                    if s.id in observed:
                        box = np.full(s.model.dim, cfg.accel_max)
                        reach[j] = jerk_reach(observed[s.id], a_hat[s.id], -box, box,
                                              cfg.reach_scale * cfg.k1, cfg.dt,
                                              cfg.horizon_steps)
        # a planar agent can reach a ball of radius r_k; a path agent only the segment of
        # half-length r_k along its path (Theorem 2 bounds its error along the path)
        path = np.array([s.model is Model.PATH for s in states[1:]], bool)[:, None]
        radii = np.where(path, 0.0, reach)
        halves = np.where(path, reach, 0.0)
        axes = along if game.curved else along[:, 0]
        if game.curved:  # a path agent's segment along its tangent, widened to its curve
            for j, s in enumerate(states[1:]):
                if s.model is Model.PATH and s.lane is not None:
                    radii[j] = radii[j] + frenet.bulge(s.lane, game.frames.arc[:, j + 1],
                                                       halves[j])
        stop = None
        if use and cfg.hard_brake > 0.0:  # the others may brake hard (core/safety.py)
            others_pos, radii, halves, axes, stop = self._hard_braking(
                game, states, others_pos, radii, halves, axes)
        safe: float | FloatArray = cfg.safe_distance
        weights = None
        if game.covered:  # every circle pair of the cover is one constrained "other"
            others_pos, radii, halves, axes, safe, weights = cover_others(
                game, others_pos, radii, halves, axes, cfg.footprint_margin)
            if stop is not None:  # a car's stop rule counts on its first circle pair
                stop = stop._replace(rows=stop.rows * game.footprint_circles**2)
        extra: dict[str, object] = {}
        if weights is not None:
            extra["pair_weights"] = weights
        if stop is not None:
            extra["stop"] = stop
        if cfg.standstill:
            extra["standstill"] = True
        if cfg.stop_in_lane:
            extra["stop_in_lane"] = True
            if cfg.stop_aside:  # and the others' observed lines, the room it keeps
                extra["observed_lines"] = self._observed_lines(game, joint)
        # `game` has the ego's full box (no rate limit) and this instant's constants
        respond = paths.safe_response_for(self.safe_response, game)  # curved: reference
        return respond(states[0], costs[0], others_pos, radii, game_like=game,
                       cache=self.cache, safe_distance=safe,
                       use_constraints=use, half_lengths=halves, axes=axes,
                       substeps=cfg.safety_substeps, options=self.options, **extra)

    def _observed_lines(self, game: Game, joint: FloatArray) -> Lines:
        """The others on their observed lines: the game's zero-action rollout of each
        (its speed along its lane kept), a cover's circle pairs as rows, and the safe
        distance(s) of each row (:func:`.standstill.line_clearance`)."""
        pos, _ = game.rollout(np.zeros_like(joint))
        lines = np.transpose(pos[0, :, 1:, :], (1, 0, 2))  # (M, T, 2)
        if not game.covered:
            return lines, self.config.safe_distance
        zeros = np.zeros(lines.shape[:2])
        axes = np.tile([1.0, 0.0], (lines.shape[0], 1))
        rows, _, _, _, need, _ = cover_others(game, lines, zeros, zeros, axes,
                                              self.config.footprint_margin)
        return rows, need

    def _hard_braking(self, game: Game, states: list[AgentState], others_pos: FloatArray,
                      radii: FloatArray, halves: FloatArray, axes: FloatArray
                      ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, StopRule]:
        """The others' reachable capsules widened to hold where braking at ``hard_brake``
        from now puts them (along each one's direction of travel), and the room-to-stop
        rule of the cars ahead of the ego in its way and driving its way: centre ahead
        along the ego's lane, laterally within ``safe_distance`` (the point model) or half
        the two widths plus ``footprint_margin`` (a cover), not oncoming."""
        cfg = self.config
        b = cfg.hard_brake
        ego = states[0]
        u_e = ego.heading
        n_e = np.array([-u_e[1], u_e[0]])
        pos, rad, half, ax = (np.array(a, float) for a in (others_pos, radii, halves, axes))
        n = game.footprint_circles

        def spacing(i: int) -> float:
            """Centre distance along the lane at which the ego's front cover circle and
            agent ``i``'s rear one are ``r_e + r_i + footprint_margin`` apart."""
            if not game.covered:
                return cfg.safe_distance
            r = game.cover[1]
            reach = (0.5 - 0.5 / n) * (ego.length + states[i].length)
            return float(reach + r[0] + r[i] + cfg.footprint_margin)

        rows, stops, need = [], [], []
        for j, s in enumerate(states[1:]):
            u = body_axis(s.velocity, s.heading)
            pos[j], rad[j], half[j] = braking_capsules(
                s.position, s.velocity, u, pos[j], rad[j], half[j], b, cfg.dt,
                floor=s.model is Model.PATH)
            ax[j] = u
            rel = s.position - ego.position
            lateral = (0.5 * (ego.width + s.width) + cfg.footprint_margin if game.covered
                       else cfg.safe_distance)
            if rel @ u_e > 0.0 and abs(rel @ n_e) < lateral and s.velocity @ u_e >= 0.0:
                speed = max(float(s.velocity @ u), 0.0)
                rows.append(j)
                stops.append(float((s.position + u * speed * speed / (2.0 * b)) @ u_e))
                need.append(spacing(j + 1))
        rule = StopRule(u_e.copy(), cfg.accel_max, np.array(stops, float),
                        np.array(need, float), np.array(rows, dtype=np.intp))
        return pos, rad, half, ax, rule

    def _fallback(self, stamp: float, states: list[AgentState], game: Game, why: str,
                  t_start: float, bound_held: bool, deadline: float) -> Decision:
        """Braking along the lane, bounded by the action box: the stated safe command."""
        cfg = self.config
        ids = tuple(s.id for s in states)
        ego = states[0]
        brake = np.zeros(ego.model.dim)
        if ego.model.dim == 2:
            v = ego.velocity
            speed = float(np.linalg.norm(v))
            if speed > 1e-6:
                a = -min(cfg.accel_max, speed / cfg.dt) * v / speed
                brake = np.clip(a, -cfg.accel_max, cfg.accel_max)
        else:
            brake = np.array([-min(cfg.accel_max, max(0.0, ego.speed_along) / cfg.dt)])
        actions = {s.id: np.zeros(s.model.dim) for s in states}
        actions[ids[0]] = brake
        mem = self.memory
        mem.stamp = stamp
        mem.velocities = {s.id: s.velocity.copy() for s in states}
        mem.predicted = {}  # no a+ of a failed tick: the next omega is 0
        mem.tick += 1
        pred = prediction_of(game, ids, actions)
        over = time.perf_counter() > deadline
        self.overruns += over
        diag = Diagnostics(predictor_time=time.perf_counter() - t_start, players=len(states),
                           converged=False, safe=False, fallback=why, budget_exceeded=over,
                           budget_overruns=self.overruns, bound_held=bound_held,
                           bound_violations=self.monitor.violations,
                           bound_ticks=self.monitor.ticks, empirical_c=self.monitor.max_ratio)
        return Decision(stamp=stamp, command=pred.accelerations[0].copy(), ego_action=brake,
                        prediction=pred, corrected=pred, diagnostics=diag)
