"""The tick's inputs, the predictor's tick and the games of a tick, slimmed for the
kernel path.

Around its compiled potential solve, a kernel decision spent most of its predictor
stage in Python both paths share (docs/performance.md, "Glue around the compiled
calls"): the game's construction and its rollout constants (``Game._roll``, computed
through five cached properties, each taking a lock on first use), the action box agent by
agent, the prediction's rollout. On the kernel path (:attr:`Predictor._glue`) they are
computed here instead:

* :func:`kernel_inputs` is :meth:`Beliefs.game_inputs` (the same states, costs and lane
  memory) with the states of straight lanes made without the dataclass's checks of
  arrays that pass them, the others' typical costs kept across ticks (:class:`CostMemo`),
  as :class:`TickStates`, which carry the tick's first game's parts to its second;
* :func:`kernel_game` is :meth:`Game.build` with the game's cached properties filled in
  at once (its parameter rows, its structure, its rollout constants, the zero-action
  rollout in one compiled call), the structural parts (the action map of an all-planar
  game, the step coefficients) built once per game structure, and the tick's second game
  (the corrector's, with the full box) made from the first one's parts;
* :func:`kernel_predict` is :meth:`Predictor.predict` for the potential minimiser (the
  ``pcpg`` predictor kind) without fault injection;
* :func:`kernel_prediction` is :func:`~pcpg_planner.core.decision.prediction_of`, its
  rollout in one compiled call.

Every value is computed by the same floating-point operations on the same operands as
the generic code (the same elementwise expressions, the same NumPy product for the world
accelerations), so the decisions are the same bit for bit (``tools/kernel_decisions.py
compare``; tests/core/test_kernel_glue.py, tests/core/test_kernel_stage.py).
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple, cast

import numpy as np

from ..beliefs import Beliefs, GameInputs
from ..config import PlannerConfig
from ..decision import Observation, Prediction, PredictorResult, is_fresh
from ..game import AgentState, ConstantsCache, CostParams, FloatArray, Game, Model, _Roll
from ..game_structure import steps
from ..lanes import LanePath
from .jit import njit

if TYPE_CHECKING:
    from ..predictor import Predictor

__all__ = ["CostMemo", "TickStates", "corrected", "kernel_game", "kernel_inputs", "kernel_predict",
           "kernel_prediction"]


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


@njit
def _zero_rollout(par: FloatArray, times: FloatArray, amap3: FloatArray, start: np.ndarray,
                  path: np.ndarray, any_path: bool) -> tuple[FloatArray, FloatArray]:
    """``Game._roll_of``'s arrays of one game in one compiled call: the action map
    ``(n_actions, N, 2)`` of a game with a path agent (the planar entries of ``amap3``, a
    path agent's row its heading, ``par[:, 4:6]``; else empty: ``amap3`` is the map), and
    the zero-action positions ``p0 + (k dt) v0`` and velocities ``v0``, ``(2, T, N, 2)``:
    the generic code's elementwise NumPy expressions, operation for operation (a
    product, then a sum: no fused multiply-add)."""
    n = par.shape[0]
    steps_n = times.size
    amap = amap3.copy() if any_path else np.empty((0, 0, 0))
    if any_path:
        for i in range(n):
            if path[i]:
                amap[start[i], i, 0] = par[i, 4]
                amap[start[i], i, 1] = par[i, 5]
    out = np.empty((2, steps_n, n, 2))
    for k in range(steps_n):
        for i in range(n):
            for c in range(2):
                out[0, k, i, c] = par[i, c] + times[k] * par[i, 2 + c]
                out[1, k, i, c] = par[i, 2 + c]
    return amap, out


@njit
def _rollout(pos0: FloatArray, vel0: FloatArray, cpos: FloatArray, cvel: FloatArray,
             acc: FloatArray) -> FloatArray:
    """``Game.rollout_accel``'s positions and velocities ``(2, T, N, 2)`` of one joint
    action of world accelerations ``acc`` ``(N, 2)``: ``pos0 + c_k a`` and
    ``vel0 + e_k a``, elementwise as the generic code's NumPy expressions."""
    steps_n, n = pos0.shape[0], pos0.shape[1]
    out = np.empty((2, steps_n, n, 2))
    for k in range(steps_n):
        for i in range(n):
            for c in range(2):
                out[0, k, i, c] = pos0[k, i, c] + cpos[k] * acc[i, c]
                out[1, k, i, c] = vel0[k, i, c] + cvel[k] * acc[i, c]
    return out


class _Layout(NamedTuple):
    """What the games of one structure, horizon and step share (read-only arrays)."""

    dims: tuple[int, ...]  #: each agent's action components
    n_actions: int
    amap3: FloatArray  #: (n_actions, N, 2): the planar agents' action map entries
    start: np.ndarray  #: (N,) each agent's first action component
    path: np.ndarray  #: (N,) whether it moves on its path
    any_path: bool
    times: FloatArray  #: (T,) k dt
    cpos: FloatArray  #: (T,) c_k
    cvel: FloatArray  #: (T,) e_k


@functools.lru_cache(maxsize=64)
def _layout(models: tuple[Model, ...], count: int, dt: float) -> _Layout:
    """The :class:`_Layout` of ``models`` over ``count`` steps of ``dt``."""
    dims, _, na, amap3 = _structure(models)
    start = np.cumsum([0, *dims[:-1]]).astype(np.int64)
    path = np.array([m is Model.PATH for m in models], dtype=np.bool_)
    for arr in (start, path):
        arr.setflags(write=False)
    _, cpos, cvel = steps(count, dt)
    return _Layout(dims, na, amap3, start, path, bool(path.any()), _times(count, dt), cpos,
                   cvel)


@functools.lru_cache(maxsize=64)
def _full_box(count: int, amax: float) -> tuple[FloatArray, FloatArray]:
    """``np.full(count, -amax)`` and ``np.full(count, amax)`` (read-only: copied per game)."""
    lo, hi = np.full(count, -amax), np.full(count, amax)
    for arr in (lo, hi):
        arr.setflags(write=False)
    return lo, hi


def _roll(lay: _Layout, par: FloatArray) -> _Roll:
    """``game._roll_of`` (the closed-form rollout constants) of the game of ``lay`` and
    parameter rows ``par``, the same operations."""
    amap3, both = _zero_rollout(par, lay.times, lay.amap3, lay.start, lay.path, lay.any_path)
    amap = (amap3 if lay.any_path else lay.amap3).reshape(lay.n_actions, 2 * par.shape[0])
    pos0, vel0 = both[0], both[1]
    for arr in (amap, pos0, vel0):
        arr.setflags(write=False)
    return _Roll(amap, lay.cpos, lay.cvel, pos0, vel0)


class TickStates(list[AgentState]):
    """One tick's states as :func:`kernel_inputs` builds them (a list of
    :class:`AgentState`, the decision maker first), with what the tick's games share:
    the costs list and the configuration of the first game :func:`kernel_game` built of
    them, and that game's fields and constants (``parts``); a later game of the same
    states, costs and configuration (the corrector's, with the full box) is made from
    them instead of built again."""

    __slots__ = ("config", "costs", "parts")

    def __init__(self) -> None:
        super().__init__()
        self.costs: Sequence[CostParams] | None = None
        self.config: PlannerConfig | None = None
        self.parts: dict[str, object] | None = None


def _game(parts: dict[str, object], lower: FloatArray, upper: FloatArray) -> Game:
    """A :class:`Game` of ``parts`` (its fields and cached properties) and the box."""
    game = object.__new__(Game)  # a frozen dataclass: its fields are its __dict__'s
    d = game.__dict__
    d.update(parts)
    d["lower"], d["upper"] = lower, upper
    return game


def kernel_game(agents: Sequence[AgentState], costs: Sequence[CostParams],
                config: PlannerConfig, *, lower: FloatArray | None = None,
                upper: FloatArray | None = None,
                constants: ConstantsCache | None = None) -> Game:
    """:meth:`Game.build` (the same checks and game) with its cached properties filled
    in (see the module notes); of :class:`TickStates`, the tick's second game from the
    first one's parts."""
    tick = agents if type(agents) is TickStates else None
    if tick is not None and tick.parts is not None and tick.costs is costs \
            and tick.config is config and tick.parts["constants"] is constants:
        full = _full_box(cast(int, tick.parts["n_actions"]), config.accel_max)
        return _game(tick.parts,
                     full[0].copy() if lower is None else np.asarray(lower, float),
                     full[1].copy() if upper is None else np.asarray(upper, float))
    n = len(agents)
    if n != len(costs) or not n or len({a.id for a in agents}) != n:
        return Game.build(agents, costs, config)  # (raises: Game.build's message)
    models = tuple(a.model for a in agents)
    lay = _layout(models, config.horizon_steps, config.dt)
    na = lay.n_actions
    curved = any(a.lane is not None for a in agents)
    rows = []
    for a, c in zip(agents, costs):  # Game.params (tolist: the same doubles)
        lane_point = a.position if a.lane_point is None else a.lane_point
        rows.append(a.position.tolist() + a.velocity.tolist() + a.heading.tolist()
                    + lane_point.tolist() + [c.desired_speed, c.theta, c.q_lon, c.q_lat,
                                             c.r_lon, c.r_lat])
    par = np.asarray(rows, dtype=float)
    par.setflags(write=False)
    parts: dict[str, object] = {  # Game.build's fields, then its cached properties
        "agents": tuple(agents), "costs": tuple(costs), "dt": config.dt,
        "horizon_steps": config.horizon_steps, "comfort_distance": config.comfort_distance,
        "delta": config.delta, "constants": constants,
        "footprint_circles": config.footprint_circles,
        "models": models, "dims": lay.dims, "n_actions": na, "curved": curved,
        "params": par}
    full = _full_box(na, config.accel_max)
    game = _game(parts, full[0].copy() if lower is None else np.asarray(lower, float),
                 full[1].copy() if upper is None else np.asarray(upper, float))
    if not curved and config.footprint_circles <= 1:  # else the rest as Game computes it
        # (its `_shared` constants, keyed by the parameters, are looked up on first use:
        # the tick's second game takes the rollout constants from the first)
        parts["_roll"] = game.__dict__["_roll"] = _roll(lay, par)
    if tick is not None:
        tick.costs, tick.config, tick.parts = costs, config, parts
    return game


class CostMemo:
    """The others' typical costs of recent ticks, one object per theta and desired speed
    (a :class:`CostParams` is immutable: a tick may take last tick's), for one
    configuration; kept by the caller of :func:`kernel_inputs` across ticks."""

    __slots__ = ("config", "costs")

    def __init__(self) -> None:
        self.config: PlannerConfig | None = None
        self.costs: dict[tuple[float, float], CostParams] = {}


def _typical(beliefs: Beliefs, state: AgentState, memo: CostMemo) -> CostParams:
    """:meth:`Beliefs.typical_cost` of an agent nothing was told of (the typical cost,
    from ``memo``); of another, the beliefs' own."""
    if state.id in beliefs.settings or state.id in beliefs.known_costs:
        return beliefs.typical_cost(state)
    cfg = beliefs.config
    speed = (cfg.assumed_desired_speed if cfg.assumed_speed_mode == "fixed"
             else max(0.0, state.speed_along))
    key = (cfg.assumed_theta, speed)
    if memo.config is not cfg or len(memo.costs) > 64:
        memo.config, memo.costs = cfg, {}
    cost = memo.costs.get(key)
    if cost is None:
        cost = memo.costs[key] = CostParams.typical(cfg, theta=key[0], desired_speed=speed)
    return cost


def _state(beliefs: Beliefs, obs: Observation, is_self: bool) -> AgentState:
    """:meth:`Beliefs.state` (the same lane memory and state) of an agent on a straight
    lane, without the dataclass's checks of arrays that pass them (an observation they
    would refuse, or a polyline lane, goes to the beliefs' own)."""
    lanes = beliefs.lanes
    lane = lanes.get(obs.id)
    if lane is None or isinstance(lane, LanePath):
        return beliefs.state(obs, is_self=is_self)
    if next(reversed(lanes)) != obs.id:
        beliefs._keep_lane(obs.id, lane)  # most recently used
    point, head = lane
    model = beliefs.model_of(obs.id, is_self=is_self)
    vel = np.asarray(obs.velocity, float)
    if model is Model.PATH:  # a path agent's velocity is along its path
        vel = float(vel @ head) * head
    told = beliefs.settings.get(obs.id)
    length = obs.length if told is None or told.length is None else told.length
    width = obs.width if told is None or told.width is None else told.width
    pos = np.asarray(obs.position, float)
    if pos.shape == vel.shape == head.shape == point.shape == (2,) \
            and head.dtype == point.dtype == np.float64:
        h0, h1 = head.tolist()
        norm = math.hypot(h0, h1)  # AgentState.__post_init__'s checks and heading
        p0, p1 = pos.tolist()
        v0, v1 = vel.tolist()
        if math.isfinite(norm) and norm >= 1e-9 and math.isfinite(p0 + p1 + v0 + v1):
            state = object.__new__(AgentState)
            state.__dict__.update(id=obs.id, position=pos, velocity=vel,
                                  heading=np.array([h0 / norm, h1 / norm]),  # h / norm
                                  lane_point=point, model=model,
                                  length=length, width=width, lane=None)
            return state
    return AgentState(id=obs.id, position=obs.position, velocity=vel, heading=head,
                      lane_point=point, model=model, length=length, width=width, lane=None)


def kernel_inputs(beliefs: Beliefs, ego: Observation, others: Sequence[Observation],
                  memo: CostMemo) -> GameInputs:
    """:meth:`Beliefs.game_inputs` (the same states, costs and lane memory) as
    :class:`TickStates`; ``memo`` (the caller's, kept across ticks) holds the others'
    typical costs."""
    states = TickStates()
    states.append(_state(beliefs, ego, True))
    for o in others:
        states.append(_state(beliefs, o, False))
    costs = [beliefs.own_cost(ego.id)]
    for s in states[1:]:
        costs.append(_typical(beliefs, s, memo))
    return states, costs


#: up to this many agents, :func:`corrected` sums and clips in Python floats (cheaper
#: than NumPy's calls on a few numbers; the same IEEE operations either way)
SMALL_GAME = 4


def corrected(states: Sequence[AgentState], a_plus: dict[str, FloatArray],
              omega: dict[str, FloatArray], amax: float) -> dict[str, FloatArray]:
    """Eq. 18 for the others, ``clip(a+ + omega)`` to the action box, the decision
    maker's ``a+`` as it is (:func:`~pcpg_planner.core.corrector.corrected_actions`
    agent by agent, here in one sum and one clip of the others' joint action, or in
    Python floats for a small game: ``np.clip`` is ``min(max(x, lo), hi)`` with a NaN
    kept, a tie giving the bound, as below)."""
    out = {states[0].id: a_plus[states[0].id]}
    if len(states) <= SMALL_GAME:
        lo = -amax
        for s in states[1:]:
            vals = []
            for a, w in zip(a_plus[s.id].tolist(), omega[s.id].tolist()):
                v = a + w
                v = v if (v > lo or math.isnan(v)) else lo
                vals.append(v if (v < amax or math.isnan(v)) else amax)
            out[s.id] = np.array(vals)
    elif len(states) > 1:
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
                      joint: FloatArray | None = None, *, own: bool = False) -> Prediction:
    """:func:`~pcpg_planner.core.decision.prediction_of` of a straight-lane game;
    ``joint`` is the joint action of ``actions`` where the caller has it; ``own``: the
    prediction may keep ``actions`` (the caller's copies) instead of copying them."""
    if joint is None:
        joint = np.concatenate([actions[i] for i in ids])
    c = game._roll
    acc = (joint[None] @ c.amap).reshape(len(ids), 2)  # Game.world_accel (a NumPy product)
    both = _rollout(c.pos0, c.vel0, c.cpos, c.cvel, acc)
    out = object.__new__(Prediction)  # a frozen dataclass: its fields are its __dict__'s
    out.__dict__.update(ids=ids, actions=actions if own else {k: v.copy() for k, v
                                                              in actions.items()},
                        positions=both[0], velocities=both[1], accelerations=acc)
    return out


def kernel_predict(stage: Predictor, stamp: float, ego: Observation,
                   others: Sequence[Observation], deadline: float | None,
                   inputs: GameInputs | None) -> PredictorResult:
    """:meth:`Predictor.predict` of the potential minimiser on the kernel path (the same
    box, warm start, memory and result)."""
    t_start = time.perf_counter()
    cfg = stage.config
    if deadline is None:
        deadline = t_start + cfg.time_budget
    states, costs = inputs if inputs is not None else stage.inputs(ego, others)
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
    pm.predicted = a_plus = {s.id: x[sl].copy() for s, sl in zip(states, slices)}
    ids = tuple(a_plus)  # (the states' ids, unique: Game.build's check)
    prediction = (kernel_prediction(game, ids, {k: v.copy() for k, v in a_plus.items()},
                                    x, own=True)  # (x: the a_plus joined)
                  if not game.curved else _generic_prediction(game, ids, a_plus))
    return stage._result(stamp, prediction, result, t_start, deadline, "")


def _generic_prediction(game: Game, ids: tuple[str, ...], actions: dict[str, Any]
                        ) -> Prediction:
    from ..decision import prediction_of
    return prediction_of(game, ids, actions)
