"""The predictor's tick and the games of a tick, slimmed for the kernel path.

Around its compiled potential solve, a kernel decision spent most of its predictor
stage in Python both paths share (docs/performance.md, "Glue around the compiled
calls"): the game's construction and its rollout constants (``Game._roll``, computed
through five cached properties, each taking a lock on first use), the action box agent by
agent, the prediction's rollout. On the kernel path (:attr:`Predictor._glue`) they are
computed here instead:

* :func:`kernel_game` is :meth:`Game.build` with the game's cached properties filled in
  at once (its parameter rows, its structure, its rollout constants, the constants cache
  entry the tick's other games share), the structural parts (the action map of an
  all-planar game, the step coefficients) built once per game structure;
* :func:`kernel_predict` is :meth:`Predictor.predict` for the potential minimiser (the
  ``pcpg`` predictor kind) without fault injection;
* :func:`kernel_prediction` is :func:`~pcpg_planner.core.decision.prediction_of`.

Every value is computed by the same floating-point operations on the same operands as
the generic code (the same elementwise expressions, the same NumPy product for the world
accelerations), so the decisions are the same bit for bit (``tools/kernel_decisions.py
compare``; tests/core/test_kernel_glue.py).
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..config import PlannerConfig
from ..decision import Observation, Prediction, PredictorResult, is_fresh
from ..game import AgentState, ConstantsCache, CostParams, FloatArray, Game, Model, _Roll
from ..game_structure import readonly, steps

if TYPE_CHECKING:
    from ..beliefs import GameInputs
    from ..predictor import Predictor

__all__ = ["corrected", "kernel_game", "kernel_predict", "kernel_prediction"]


@functools.lru_cache(maxsize=64)
def _structure(models: tuple[Model, ...]) -> tuple[tuple[int, ...], list[slice], int,
                                                   FloatArray]:
    """Per game structure: the agents' action dimensions, their slices of a joint
    action, the number of action components, and the action map ``(n_actions, N, 2)``
    with the planar agents' entries (a path agent's rows are its heading, per game)."""
    dims = tuple(m.dim for m in models)
    slices, start = [], 0
    for d in dims:
        slices.append(slice(start, start + d))
        start += d
    amap = np.zeros((start, len(models), 2))
    s = 0
    for i, m in enumerate(models):
        if m is Model.PLANAR:
            amap[s, i, 0] = 1.0
            amap[s + 1, i, 1] = 1.0
        s += m.dim
    amap.setflags(write=False)
    return dims, slices, start, amap


@functools.lru_cache(maxsize=64)
def _times(count: int, dt: float) -> FloatArray:
    """``k dt`` for k = 1..count (the factor of the zero-action positions; read-only)."""
    out = steps(count, dt)[0] * dt
    out.setflags(write=False)
    return out


def _roll(game: Game, par: FloatArray) -> _Roll:
    """``game._roll_of`` (the closed-form rollout constants), the same operations."""
    models = game.models
    dims, _, na, amap_planar = _structure(models)
    n = len(models)
    if all(m is Model.PLANAR for m in models):
        amap = amap_planar.reshape(na, 2 * n)
    else:
        amap3 = amap_planar.copy()
        s = 0
        for i, a in enumerate(game.agents):
            if a.model is Model.PATH:
                amap3[s, i, :] = a.heading
            s += dims[i]
        amap = amap3.reshape(na, 2 * n)
    _, cpos, cvel = steps(game.horizon_steps, game.dt)
    v0 = par[:, 2:4]
    pos0 = par[None, :, 0:2] + _times(game.horizon_steps, game.dt)[:, None, None] * v0[None]
    vel0 = np.repeat(v0[None], cpos.size, axis=0)
    return readonly(_Roll(amap, cpos, cvel, pos0, vel0))


def kernel_game(agents: Sequence[AgentState], costs: Sequence[CostParams],
                config: PlannerConfig, *, lower: FloatArray | None = None,
                upper: FloatArray | None = None,
                constants: ConstantsCache | None = None) -> Game:
    """:meth:`Game.build` (the same checks and game) with its cached properties filled
    in (see the module notes)."""
    game = Game.build(agents, costs, config, lower=lower, upper=upper, constants=constants)
    d = game.__dict__  # a frozen dataclass's own cache, as Game.solo fills it
    models = tuple(a.model for a in game.agents)
    dims, _, na, _ = _structure(models)
    d["models"], d["dims"], d["n_actions"] = models, dims, na
    d["curved"] = curved = any(a.lane is not None for a in game.agents)
    rows = []
    for a, c in zip(game.agents, game.costs):  # Game.params (tolist: the same doubles)
        lane_point = a.position if a.lane_point is None else a.lane_point
        rows.append(a.position.tolist() + a.velocity.tolist() + a.heading.tolist()
                    + lane_point.tolist() + [c.desired_speed, c.theta, c.q_lon, c.q_lat,
                                             c.r_lon, c.r_lat])
    par = np.asarray(rows, dtype=float)
    par.setflags(write=False)
    d["params"] = par
    if curved or game.covered:  # the rest as Game computes it
        return game
    shared: dict[str, object] = {}
    if constants is not None:  # Game._shared's key
        shared = constants.get((par.tobytes(), models, game.horizon_steps, game.dt))
    d["_shared"] = shared
    roll = shared.get("roll")
    if roll is None:
        roll = shared["roll"] = _roll(game, par)
    d["_roll"] = roll
    return game


def corrected(states: Sequence[AgentState], a_plus: dict[str, FloatArray],
              omega: dict[str, FloatArray], amax: float) -> dict[str, FloatArray]:
    """Eq. 18 for the others, ``clip(a+ + omega)`` to the action box, the decision
    maker's ``a+`` as it is (:func:`~pcpg_planner.core.corrector.corrected_actions`
    agent by agent, here in one sum and one clip of the others' joint action)."""
    out = {states[0].id: a_plus[states[0].id]}
    if len(states) > 1:
        ids = [s.id for s in states[1:]]
        x = np.clip(np.concatenate([a_plus[k] for k in ids])
                    + np.concatenate([omega[k] for k in ids]), -amax, amax)
        start = 0
        for k in ids:
            d = a_plus[k].size
            out[k] = x[start:start + d]
            start += d
    return out


def kernel_prediction(game: Game, ids: tuple[str, ...], actions: dict[str, FloatArray],
                      joint: FloatArray | None = None) -> Prediction:
    """:func:`~pcpg_planner.core.decision.prediction_of` of a straight-lane game;
    ``joint`` is the joint action of ``actions`` where the caller has it."""
    if joint is None:
        joint = np.concatenate([actions[i] for i in ids])
    c = game._roll
    acc = (joint[None] @ c.amap).reshape(1, len(ids), 2)  # Game.world_accel
    pos = c.pos0[None] + c.cpos[None, :, None, None] * acc[:, None]
    vel = c.vel0[None] + c.cvel[None, :, None, None] * acc[:, None]
    return Prediction(ids=ids, actions={k: v.copy() for k, v in actions.items()},
                      positions=pos[0], velocities=vel[0], accelerations=acc[0])


def kernel_predict(stage: Predictor, stamp: float, ego: Observation,
                   others: Sequence[Observation], deadline: float | None,
                   inputs: GameInputs | None) -> PredictorResult:
    """:meth:`Predictor.predict` of the potential minimiser on the kernel path (the same
    box, warm start, memory and result)."""
    t_start = time.perf_counter()
    cfg = stage.config
    if deadline is None:
        deadline = t_start + cfg.time_budget
    states, costs = inputs if inputs is not None else stage.beliefs.game_inputs(ego, others)
    pm = stage.memory
    fresh = is_fresh(pm.stamp, stamp, cfg.dt)
    dims, slices, na, _ = _structure(tuple(s.model for s in states))
    amax = cfg.accel_max
    # the box and the warm start in Python floats: the same IEEE operations as the
    # generic code's NumPy ones (np.maximum(a, b) is a if a > b, else b: a tie of signed
    # zeros gives b; NaN aside, which a converged a+ has not)
    lo_l, hi_l, warm_l = [-amax] * na, [amax] * na, [0.0] * na
    last = pm.predicted
    for i, (s, sl) in enumerate(zip(states, slices)):
        prev = last.get(s.id)
        if prev is None or prev.shape != (dims[i],):
            continue
        pv = prev.tolist()
        warm_l[sl] = pv
        if not fresh:
            continue
        root = math.sqrt(dims[i])
        if i > 0 and cfg.enforce_k2:
            limit = cfg.k2 * cfg.dt / root
        elif i == 0 and stage.self_rate_limit is not None:
            limit = stage.self_rate_limit * cfg.dt / root
        else:
            continue
        for c, p in enumerate(pv, sl.start):
            low = p - limit
            low = low if low < amax else amax  # np.minimum(prev - limit, amax)
            lo_l[c] = lo_l[c] if lo_l[c] > low else low  # np.maximum(lo, .)
            high = p + limit
            high = high if high > -amax else -amax
            hi_l[c] = hi_l[c] if hi_l[c] < high else high
    lo, hi, warm = np.array(lo_l), np.array(hi_l), np.array(warm_l)
    game = kernel_game(states, costs, cfg, lower=lo, upper=hi, constants=stage.constants)
    pm.stamp = stamp
    try:
        result = stage.solver.solve(game, warm_start=warm, deadline=deadline)
    except Exception as exc:
        pm.predicted = {}
        return stage._result(stamp, None, None, t_start, deadline,
                             f"predictor failed: {type(exc).__name__}: {exc}")
    if not result.success:  # an unconverged a+ is not used: the corrector brakes
        pm.predicted = {}
        return stage._result(stamp, None, result, t_start, deadline,
                             "predictor did not converge: no local solve succeeded")
    x = result.actions
    a_plus = {s.id: x[sl].copy() for s, sl in zip(states, slices)}
    pm.predicted = {k: v.copy() for k, v in a_plus.items()}
    ids = tuple(s.id for s in states)
    prediction = (kernel_prediction(game, ids, a_plus, np.concatenate(list(a_plus.values())))
                  if not game.curved else _generic_prediction(game, ids, a_plus))
    return stage._result(stamp, prediction, result, t_start, deadline, "")


def _generic_prediction(game: Game, ids: tuple[str, ...], actions: dict[str, Any]
                        ) -> Prediction:
    from ..decision import prediction_of
    return prediction_of(game, ids, actions)
