"""Algorithm 3, the corrector: action deviations (eq. 16), the corrected prediction
(eq. 18) and the ego's safety-conscious best response (eq. 17 with Theorem 3).

The ego's decision is 2-D (planar) or 1-D (path), so its best response is found globally:
a grid screen of the whole action box in one vectorised evaluation, then a constrained SQP
polish from the best feasible grid points. The safety constraints keep the ego at least
``d_safe`` from every position each other agent can reach under the Theorem 2 bound
(``|p_e,k - p_j,k| >= d_safe + r_j,k``, k = 2..T). When no grid point and no polished
point satisfies them, no safe strategy was found: the ego takes the *minimum-loss*
strategy, the one that minimises ``J_i`` plus a steep penalty on the constraint
violation, and the result says ``safe=False``.

The reachable set of another agent at step k is a *capsule*: the segment
``p_j,k + s u_j, |s| <= h_j,k`` inflated by a radius ``rho_j,k``. A planar agent's set
under the Theorem 2 bound is the ball of radius ``r_k`` (``h = 0, rho = r_k``); a path
agent can only move along its path, so its set is the segment of half-length ``r_k``
along its path (``h = r_k, rho = 0``). A ball around a path agent would make an oncoming
car in the next lane look able to enter the ego's lane and a crossing car look 2 r_k
wider than it can be, which empties the safe set (measured in the intersection study).

With a footprint cover (``footprint_circles`` > 1, :mod:`.footprint`) the constraints are
between circles: every circle ``a`` of the ego (at ``p_e,k + o_e,a``) keeps
``r_e + r_j + footprint_margin`` from every circle ``b`` of other ``j`` moved over its
reachable set (``p_j,k + o_j,b`` plus the capsule: a rigid car's circles move with its
centre). :func:`cover_others` writes each circle pair as one "other" of the point model,
at ``p_j,k + o_j,b - o_e,a``, with its own safe distance and the weight ``1 / n^2`` of its
``J_ij`` term, so the screen and the NLP are the point model's with per-other constants.

In a curved game (:mod:`.frenet`) the ego's rollout and cost are its per-step frames',
each other's capsule axis may turn step by step (``axes`` ``(M, T, 2)``: along a path
agent's polyline, its radius widened by how far the lane bends away from that tangent
over the segment, :func:`.frenet.bulge`), and an ego lane with road edges adds its
corridor as hard constraints, ``lo_k <= l_k(a) <= hi_k`` for k = 2..T (its lateral
offset, linear in the action): the
margin is then also the least distance inside the corridor, and an ego that cannot keep
both takes the minimum-loss strategy like any other unsafe one.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from . import frenet
from . import standstill as ss
from .game import AgentState, CostParams, FloatArray, Game, Model
from .nlp import ProblemCache
from .options import SolverOptions
from .safety import stopping_distance

__all__ = ["SafeResponse", "StopRule", "corrected_actions", "cover_others",
           "observed_actions", "safe_best_response", "standstill_offsets"]


class StopRule(NamedTuple):
    """Room to stop behind the cars ahead (``hard_brake``, core/safety.py): holding its
    action for one step and braking at ``brake`` from then on, the ego's stopping point
    along ``axis`` must stay ``need`` behind each car's worst-case stopping point
    ``stops``; its margin counts as the margin of the other at row ``rows`` of the
    constraint arrays."""

    axis: FloatArray  #: (2,) the ego's lane direction
    brake: float  #: the ego's braking after the horizon [m/s^2]
    stops: FloatArray  #: (J,) the cars' stopping points along ``axis`` [m]
    need: FloatArray  #: (J,) spacing between stopping points [m]
    rows: NDArray[np.intp]  #: (J,) the row of each car in the constraint arrays


def cover_others(game: Game, others_positions: FloatArray, radii: FloatArray,
                 half_lengths: FloatArray, axes: FloatArray, margin: float
                 ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray,
                            FloatArray]:
    """The circle pairs of ``game``'s cover (agent 0 the ego) as point-model others:
    positions ``(M C, T, 2)``, radii and half-lengths ``(M C, T)``, axes ``(M C, 2)``,
    safe distances ``r_e + r_j + margin`` and pair-cost weights ``(M C,)``; other ``j``'s
    ``C = n^2`` pairs are rows ``j C .. j C + C - 1`` (ego circle ``a``, its circle ``b``
    at row ``j C + a n + b``)."""
    offs, rad = game.cover
    n = game.footprint_circles
    m = others_positions.shape[0]
    shift = offs[1:, None, :, :] - offs[0][None, :, None, :]  # (M, n_e, n_j, 2): o_jb - o_ea
    pos = (others_positions[:, None, :, :] + shift.reshape(m, n * n, 1, 2)).reshape(
        m * n * n, -1, 2)
    need = np.repeat(rad[0] + rad[1:] + margin, n * n)
    weight = np.full(m * n * n, 1.0 / (n * n))
    rep = np.repeat
    return (pos, rep(radii, n * n, axis=0), rep(half_lengths, n * n, axis=0),
            rep(axes, n * n, axis=0), need, weight)

def observed_actions(v_prev: FloatArray, v_now: FloatArray, dt: float) -> FloatArray:
    """``a*(t-1) = (v(t) - v(t-1)) / dt``: the action an agent took, from its velocities."""
    out: FloatArray = (np.asarray(v_now, float) - np.asarray(v_prev, float)) / dt
    return out


def standstill_offsets(speed: float | FloatArray, actions: FloatArray, dt: float,
                       steps: int) -> FloatArray:
    """How far ahead of eq. 33's constant-action rollout a path agent really is at steps
    k = 1..T when braking stops it instead of backing it up [m], ``(B, T)``.

    With speed ``v_m = v0 + m dt a`` the rollout moves ``dt v_m`` per step; a car whose
    speed would turn negative stands still instead, so it is ``dt sum_{m<k} max(0, -v_m)``
    ahead (0 while ``v0 + (k-1) dt a >= 0``). ``speed`` is one ``v0`` or one per action.
    The standstill motion is ``c_k``-Lipschitz in ``a`` like the rollout (the floor at 0
    is 1-Lipschitz), so Theorem 2's reachable segments hold around it unchanged."""
    a = np.asarray(actions, float).reshape(-1)
    v0 = np.broadcast_to(np.asarray(speed, float).reshape(-1), a.shape)
    m = np.arange(steps, dtype=float)
    v = v0[:, None] + (m * dt)[None, :] * a[:, None]  # v_m, m = 0..T-1
    return dt * np.cumsum(np.maximum(-v, 0.0), axis=1)


def corrected_actions(predicted: FloatArray, omega: FloatArray, lower: FloatArray,
                      upper: FloatArray) -> FloatArray:
    """Eq. 18 for constant strategies: ``a+(t) + omega(t-1)``, clipped to the action box."""
    out: FloatArray = np.clip(np.asarray(predicted, float) + np.asarray(omega, float),
                              lower, upper)
    return out


@dataclasses.dataclass(frozen=True)
class SafeResponse:
    """The ego's best response to a fixed prediction of the others."""

    action: FloatArray  #: the ego's action (its own components)
    cost: float  #: J_i at the action
    safe: bool  #: the Theorem 3 constraints hold at the action
    margin: float  #: min over others, k >= 2 of |p_e - p_j| - d_safe - r_j,k [m]
    iterations: int
    fallback_used: bool
    solve_time: float


@functools.lru_cache(maxsize=32)
def _ego_grid(model: Model, amax: float, points: int) -> FloatArray:
    """The ego's action grid (cached per model, bound and size; read-only)."""
    axis = np.linspace(-amax, amax, points)
    if model is Model.PATH:
        grid = axis[:, None]
    else:
        grid = np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1).reshape(-1, 2)
    grid.setflags(write=False)
    return grid


@dataclasses.dataclass(frozen=True)
class EgoScreen:
    """The cost and each other's margin of a batch of ego actions in one corrector
    decision (the grid screen and the judge of every answer of :func:`safe_best_response`).

    The ego's positions are affine in its action, ``p_k(a) = p0_k + c_k (a @ amap)``,
    except that a path ego brakes to a standstill and does not back up (the world's
    dynamics): an action whose rollout would reverse is judged, and costed, on the
    standstill motion (:func:`standstill_offsets`). With ``standstill`` a planar ego
    does the same along its lane (:func:`.standstill.floor_motion`)."""

    ego: AgentState
    ego_cost: CostParams
    solo: Game
    rel0: FloatArray  #: (M, T, 2) ego zero-action position minus the others'
    need_s: FloatArray  #: (M, S) d_safe + rho at the constraint points 1..S
    half_s: FloatArray  #: (M, S) capsule half-lengths at the points
    axes: FloatArray  #: (M, 2), or per constraint point (M, S, 2) in a curved game
    interp: FloatArray  #: (S + 1, T) constraint points as weights of the steps
    n_sub: int
    weights: FloatArray | None = None  #: (M,) weights of the J_ij terms (None: all 1)
    stop: StopRule | None = None  #: room to stop behind the cars ahead (None: none)
    standstill: bool = False  #: a planar ego brakes to a standstill (see above)
    rectangle: bool = False  #: its rectangle kept on the road (:func:`.standstill.road_margin`)

    @classmethod
    def build(cls, ego: AgentState, ego_cost: CostParams, solo: Game,
              others_positions: FloatArray, radii: FloatArray, half_lengths: FloatArray,
              axes: FloatArray, safe_distance: float | FloatArray, n_sub: int,
              weights: FloatArray | None = None, stop: StopRule | None = None,
              standstill: bool = False, rectangle: bool = False) -> EgoScreen:
        steps = solo.horizon_steps
        m = others_positions.shape[0]
        pos0 = solo.frames.pos0 if solo.curved else solo._roll.pos0
        rel0 = pos0[:, 0, :][None] - others_positions  # (M, T, 2)
        dsafe = (safe_distance if np.ndim(safe_distance) == 0
                 else np.asarray(safe_distance, float).reshape(m, 1))
        need = dsafe + np.asarray(radii, float).reshape(m, steps)
        # constraint points: lam in (0, 1] between steps k-1 and k, k = 2..T (1-based),
        # after point 0, the step-1 position (fixed: it does not depend on the action)
        k_of = np.concatenate([[1], np.repeat(np.arange(1, steps), n_sub)])  # (S + 1,)
        lam = np.concatenate([[0.0], np.tile(np.arange(1, n_sub + 1) / n_sub,
                                             max(steps - 1, 0))])
        interp = np.zeros((k_of.size, steps))
        if steps > 1:  # (a 1-step horizon has no point that depends on the action)
            interp[np.arange(k_of.size), k_of] = lam
            interp[np.arange(k_of.size), k_of - 1] = 1.0 - lam
        # the reachable set grows continuously: its size is interpolated as well
        need_s, half_s = (need @ interp.T)[:, 1:], (half_lengths @ interp.T)[:, 1:]
        if axes.ndim == 3:  # per step: a point between steps k - 1 and k takes step k's
            axes = axes[:, k_of[1:]]
        return cls(ego, ego_cost, solo, rel0, need_s, half_s, axes, interp, n_sub, weights,
                   stop, standstill, rectangle)

    @property
    def cpos(self) -> FloatArray:
        return self.solo._roll.cpos

    @functools.cached_property
    def tangents(self) -> FloatArray:
        """The ego's lane direction ``(T, 2)`` at steps 1..T (what it stops along)."""
        if self.solo.curved:
            return np.asarray(self.solo.frames.tan[:, 0], float)
        return np.tile(self.ego.heading, (self.solo.horizon_steps, 1))

    def floored(self, actions: FloatArray) -> tuple[FloatArray, FloatArray]:
        """A planar ego's standstill motion: its position and velocity shifts ``(B, T,
        2)`` from eq. 33's rollout (:func:`.standstill.floor_motion`)."""
        acc = actions @ self.solo._roll.amap  # (B, 2)
        return ss.floor_motion(self.ego.velocity, acc, self.tangents, self.solo.dt)

    def reverses(self, actions: FloatArray) -> NDArray[np.bool_]:
        """Which actions' affine rollout would back the ego up within the horizon (a
        path ego, or a planar one with ``standstill``: along its lane)."""
        if self.ego.model is not Model.PATH:
            if not self.standstill:
                return np.zeros(actions.shape[0], dtype=bool)
            out: NDArray[np.bool_] = np.abs(self.floored(actions)[1]).sum(axis=(1, 2)) > 0.0
            return out
        v0 = max(self.ego.speed_along, 0.0)
        back: NDArray[np.bool_] = v0 + self.solo.horizon_steps * self.solo.dt * actions[:, 0] < 0.0
        return back

    def shifts(self, actions: FloatArray) -> FloatArray | None:
        """How far from the affine rollout the standstill motion puts the ego, ``(B, T,
        2)`` (None: no action reverses)."""
        if not self.reverses(actions).any():
            return None
        if self.ego.model is not Model.PATH:
            return self.floored(actions)[0]
        off = standstill_offsets(max(self.ego.speed_along, 0.0), actions[:, 0], self.solo.dt,
                                 self.solo.horizon_steps)
        return off[:, :, None] * self.tangents[None]

    def evaluate(self, actions: FloatArray, each: bool = False
                 ) -> tuple[FloatArray, FloatArray]:
        """Cost ``(B,)`` and margin ``(B,)`` (``each``: ``(B, M)``, per other)."""
        solo, ego, c = self.solo, self.ego, self.ego_cost
        steps, m = solo.horizon_steps, self.rel0.shape[0]
        cpos = self.cpos
        cost = c.theta * solo._self_costs_from(actions)[:, 0]
        shift = None
        fr = solo.frames if solo.curved else None
        along = ego.heading if fr is None else fr.tan[:, 0]  # (2,) or (T, 2)
        if ego.model is not Model.PATH and self.standstill and self.reverses(actions).any():
            rows = np.flatnonzero(self.reverses(actions))
            shift, dv = self.floored(actions)
            cost = cost.copy()
            cost[rows] += c.theta * (
                ss.planar_self(solo, actions[rows], shift[rows], dv[rows])
                - ss.planar_self(solo, actions[rows], 0.0, 0.0))
        elif ego.model is Model.PATH and self.reverses(actions).any():
            v0 = max(ego.speed_along, 0.0)
            a1 = actions[:, 0]
            vk = v0 + np.arange(1, steps + 1)[None, :] * solo.dt * a1[:, None]  # (B, T)
            off = standstill_offsets(v0, a1, solo.dt, steps)  # (B, T)
            shift = off[:, :, None] * self.tangents[None]
            if fr is None:
                lane_point = solo.params[0, 6:8]  # the self cost's reference point p_d
                lon = ((solo._roll.pos0[:, 0, :] - lane_point) @ ego.heading)[None] \
                    + cpos[None] * a1[:, None]
            else:  # the arc length in the per-step frames
                lon = (((fr.pos0[:, 0] - fr.ref[:, 0]) * along).sum(axis=1)[None]
                       + (fr.gdir[:, 0] * along).sum(axis=1)[None] * a1[:, None])
            cost = cost + c.theta * (
                c.r_lon * ((np.maximum(vk, 0.0) - c.desired_speed) ** 2
                           - (vk - c.desired_speed) ** 2).sum(axis=1)
                + c.q_lon * ((lon + off) ** 2 - lon ** 2).sum(axis=1))
        edge = self.edge_margin(actions, shift)
        if m == 0:
            return cost, edge
        if fr is None:
            acc = actions @ solo._roll.amap  # (B, 2)
            d = self.rel0[None] + cpos[None, None, :, None] * acc[:, None, None, :]
        else:  # (B, M, T, 2)
            acc = actions @ solo._roll.amap  # (the stop rule rolls the frames out itself)
            gp = np.einsum("ba,tam->btm", actions, fr.gpos)  # (B, T, 2)
            d = self.rel0[None] + gp[:, None]
        if shift is not None:
            d = d + shift[:, None]
        d2 = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]
        pair = solo.comfort_distance**2 / (d2 + solo.delta)  # (B, M, T)
        if self.weights is not None:  # circle pairs of a cover: J_ij is their mean
            pair = pair * self.weights[None, :, None]
        cost = cost + pair.sum(axis=(1, 2))
        if steps > 1:
            axes, half_s = self.axes, self.half_s
            px = d[..., 0] @ self.interp.T  # (B, M, S + 1): relative positions at the points
            py = d[..., 1] @ self.interp.T
            # D^2 / 4: between two points a distance can dip to sqrt(dist^2 - D^2 / 4)
            dip = (0.25 * (np.diff(px, axis=2) ** 2 + np.diff(py, axis=2) ** 2)
                   if self.n_sub > 1 else 0.0)
            dx, dy = px[..., 1:], py[..., 1:]
            if np.any(half_s > 0.0):  # distance to the segment p_j + s u_j, |s| <= h
                ax = axes[None, :, None] if axes.ndim == 2 else axes[None]  # per point
                s = np.clip(dx * ax[..., 0] + dy * ax[..., 1], -half_s[None], half_s[None])
                dx = dx - s * ax[..., 0]
                dy = dy - s * ax[..., 1]
            clear = np.sqrt(np.maximum(dx * dx + dy * dy - dip, 0.0))
            margin = (clear - self.need_s[None]).min(axis=2)  # (B, M)
        else:
            margin = np.full((actions.shape[0], m), np.inf)
        if self.stop is not None and self.stop.rows.size:
            margin = self._stop_margins(actions, acc, shift, margin)
        return cost, (margin if each else np.minimum(margin.min(axis=1), edge))

    @functools.cached_property
    def edges(self) -> bool:
        """Whether the ego's lane has a road edge (a corridor to keep)."""
        return self.ego.lane is not None and self.ego.lane.has_edges

    def edge_margin(self, actions: FloatArray, shift: FloatArray | None = None
                    ) -> FloatArray:
        """The least distance ``(B,)`` inside the ego's corridor at steps 2..T (inf
        without edges), with ``rectangle`` also its rectangle's inside the road;
        ``shift`` ``(B, T, 2)`` the standstill motion's, if any."""
        if not self.edges or self.solo.horizon_steps < 2:
            return np.full(actions.shape[0], np.inf)
        fr = self.solo.frames
        pos, _ = frenet.rollout(fr, actions)
        if shift is not None:
            pos = pos + shift[:, :, None, :]
        lat = frenet.lateral(fr, pos)[:, 1:, 0]  # (B, T - 1)
        inside = np.minimum(fr.hi[None, 1:, 0] - lat, lat - fr.lo[None, 1:, 0])
        out: FloatArray = inside.min(axis=1)
        return np.minimum(out, ss.road_margin(self, actions)) if self.rectangle else out

    def _stop_margins(self, actions: FloatArray, acc: FloatArray, shift: FloatArray | None,
                      margin: FloatArray) -> FloatArray:
        """``margin`` ``(B, M)`` with each stop rule's margin folded into its car's row:
        the ego's stopping point is its step-1 position (fixed) plus an upper bound of its
        braking distance at ``stop.brake`` from its step-1 speed ``v0 + dt a``
        (:func:`~.safety.stopping_distance`). One step is the ego's reaction time: it
        replans every tick, and braking at ``brake`` is then a strategy of its box."""
        rule, solo = self.stop, self.solo
        assert rule is not None
        r = solo._roll
        del shift  # the first step moves dt v0 whatever the action: no standstill yet
        along_t = self.ego.heading
        if solo.curved:  # the per-step rollout (core/frenet.py)
            pos, vel = frenet.rollout(solo.frames, actions)
            pos_t, vel_t, along_t = pos[:, 0, 0], vel[:, 0, 0], solo.frames.tan[0, 0]
        else:
            pos_t = np.broadcast_to(r.pos0[0, 0], acc.shape)  # (B, 2)
            vel_t = r.vel0[0, 0][None] + r.cvel[0] * acc
        if self.ego.model is Model.PATH:  # a path ego stops; it does not back up
            vel_t = np.where((vel_t @ along_t < 0.0)[:, None], 0.0, vel_t)
        elif self.standstill:  # nor does a planar one along its lane
            u = self.tangents[0]
            vel_t = vel_t - np.minimum(vel_t @ u, 0.0)[:, None] * u
        along = vel_t @ rule.axis
        x_stop = pos_t @ rule.axis + stopping_distance(along, rule.brake, solo.dt)  # (B,)
        room = rule.stops[None, :] - x_stop[:, None] - rule.need[None, :]  # (B, J)
        out = margin.copy()
        out[:, rule.rows] = np.minimum(out[:, rule.rows], room)
        return out


def safe_best_response(
    ego: AgentState,
    ego_cost: CostParams,
    others_positions: FloatArray,
    radii: FloatArray,
    *,
    game_like: Game,
    cache: ProblemCache,
    safe_distance: float | FloatArray,
    use_constraints: bool,
    grid_points: int = 25,
    local_solves: int = 2,
    half_lengths: FloatArray | None = None,
    axes: FloatArray | None = None,
    substeps: int = 1,
    options: SolverOptions | None = None,
    pair_weights: FloatArray | None = None,
    stop: StopRule | None = None,
    standstill: bool = False,
    stop_in_lane: bool = False,
    observed_lines: ss.Lines | None = None,
) -> SafeResponse:
    """Ego best response to others' predicted positions ``(M, T, 2)``.

    ``radii`` are the reachable-set radii ``rho`` ``(M, T)`` (zeros for a nominal
    response); ``half_lengths`` ``(M, T)`` and unit ``axes`` ``(M, 2)`` turn each set
    into a capsule (see the module docstring; default: balls, ``h = 0``). ``substeps``
    n > 1 also checks the constraints at n - 1 points between each pair of steps (linear
    interpolation of the positions and of the sets' sizes, as the collision metric judges
    the motion). Every point keeps ``sqrt(dist^2 - D^2 / 4) >= d_safe + rho``, D the
    relative motion since the previous point: then the distance cannot dip below
    ``d_safe + rho`` in between (a point of a chord of length D lies within D / 2 of an
    end). ``margin`` is this guaranteed clearance minus ``d_safe + rho``. With n = 1 the
    steps alone are checked, as in the paper.
    ``game_like`` supplies dt, horizon, d_d, delta and the ego's action bounds (its first
    ``ego.model.dim`` entries). ``options`` (default :class:`SolverOptions`) set the fast
    path, the constraint subset and the local solves' path. ``safe_distance`` may be one
    per other ``(M,)`` and ``pair_weights`` ``(M,)`` weigh the others' ``J_ij`` terms:
    the circle pairs of a footprint cover (:func:`cover_others`). ``stop`` adds the
    room-to-stop rule of ``hard_brake`` (:class:`StopRule`; the local polish does not
    know it, and an answer that breaks it is not taken). ``standstill``: a planar ego
    brakes to a standstill along its lane and does not back up (:class:`EgoScreen`;
    the local polish works on eq. 33's rollout, every answer is judged on the standstill
    motion). ``stop_in_lane``: with no safe strategy on the grid, the ego stops in its
    corridor (:func:`.standstill.stop_in_lane`) instead of taking the minimum-loss
    strategy, which may leave the road; with ``observed_lines`` it keeps the most room
    from the others on those lines, and every answer keeps the ego's rectangle on the road.
    """
    t0 = time.perf_counter()
    opts = options if options is not None else SolverOptions()
    steps = game_like.horizon_steps
    dim = ego.model.dim
    lo, hi = game_like.lower[:dim], game_like.upper[:dim]
    path_ego = ego.model is Model.PATH
    v_ego = max(ego.speed_along, 0.0)
    if path_ego:  # a car on a path cannot brake below standstill within one step
        lo = np.minimum(np.maximum(lo, -v_ego / game_like.dt), hi)
    if game_like.agents[0] is ego and game_like.costs[0] is ego_cost:  # its constants
        solo = game_like.solo(0, lower=lo, upper=hi)
    else:
        solo = Game(agents=(ego,), costs=(ego_cost,), dt=game_like.dt, horizon_steps=steps,
                    comfort_distance=game_like.comfort_distance, delta=game_like.delta,
                    lower=lo, upper=hi)
    m = others_positions.shape[0]
    amax = float(np.max(np.abs(np.concatenate([lo, hi]))))
    cand = np.clip(_ego_grid(ego.model, amax, grid_points), lo, hi)

    if half_lengths is None:
        half_lengths = np.zeros((m, steps))
    if axes is None:
        axes = np.tile([1.0, 0.0], (m, 1))
    half_lengths = np.asarray(half_lengths, float).reshape(m, steps)
    axes = np.asarray(axes, float)  # (M, 2), or (M, T, 2): an axis per step
    axes = axes.reshape(m, steps, 2) if axes.ndim == 3 else axes.reshape(m, 2)
    if solo.curved and axes.ndim == 2:  # the curved problem takes an axis per step
        axes = np.repeat(axes[:, None], steps, axis=1)
    n_sub = max(1, int(substeps))
    covered = pair_weights is not None
    weights_each = need_each = np.zeros(0)
    if covered:
        weights_each = np.asarray(pair_weights, float).reshape(m)
        need_each = np.broadcast_to(np.asarray(safe_distance, float), (m,))
    scr = EgoScreen.build(ego, ego_cost, solo, others_positions, radii, half_lengths, axes,
                          safe_distance, n_sub, weights_each if covered else None, stop,
                          standstill, observed_lines is not None)
    evaluate = scr.evaluate
    cpos = scr.cpos
    # the local polish works on the affine rollout, so it stays where that one is exact
    # (speeds v_1..v_T >= 0: a >= -v0 / (T dt)); every answer is judged by `evaluate`
    lo_polish = np.maximum(lo, -v_ego / (steps * solo.dt)) if path_ego else lo
    lo_polish = np.minimum(lo_polish, hi)

    def evaluate_each(actions: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``evaluate`` with the margin of each other agent, ``(B, M)``."""
        return evaluate(actions, each=True)

    cost, margin_each = evaluate_each(cand) if m else evaluate(cand)
    margin = np.minimum(margin_each.min(axis=1), scr.edge_margin(cand)) if m else margin_each
    feasible = margin >= 0.0 if use_constraints else np.ones_like(cost, dtype=bool)
    iters = 0
    fallback = False
    if m > 0:
        def problem(order: np.ndarray, n_con: int) -> tuple[Any, FloatArray, FloatArray,
                                                            FloatArray]:
            """The safe problem with the others in ``order``, the first ``n_con``
            constrained (their J_ij terms are all in the objective)."""
            key: tuple[object, ...]
            if solo.curved:
                key = ("safe_curved", ego.model, m, steps, n_sub, n_con, scr.edges, covered)
                head = [solo.params.reshape(-1),
                        frenet.cas_frames(solo.frames).reshape(-1)]
            else:
                key = (kind, ego.model, m, steps, n_sub) + ((n_con,) if n_con < m else ())
                head = [solo.params.reshape(-1)]
            prob = cache.get(key)
            p = np.concatenate([
                *head, others_positions[order].reshape(-1),
                radii[order].reshape(-1), half_lengths[order].reshape(-1),
                axes[order].reshape(-1),
                [solo.dt, solo.comfort_distance**2, solo.delta,
                 0.0 if covered else float(safe_distance), 1.0 if use_constraints else 0.0],
            ] + ([need_each[order], weights_each[order]] if covered else []))
            return prob, p, np.zeros(prob.n_g), np.full(prob.n_g, np.inf)

        kind = "safe_cover" if covered else "safe"
        everyone = np.arange(m)
        prob, p, lbg, ubg = problem(everyone, m)
        sub = None  # (problem, p, lbg, ubg) of the constrained subset, if smaller
        if opts.constraint_subset and use_constraints and m > 1:
            # an other whose reachable set stays farther than `slack` from the ego at
            # every grid action is unlikely to bind anywhere in the box: from any action
            # to its nearest grid point the ego's positions move at most
            # c_T * (cell / 2) * sqrt(dim); `slack` is twice that (the answer is checked
            # against every constraint, and polished again with all if it breaks one)
            cell = 2.0 * amax / max(grid_points - 1, 1)
            slack = float(cpos[-1]) * cell * math.sqrt(dim)
            closest = margin_each.min(axis=0)  # (M,): each other's least grid margin
            near = int(np.count_nonzero(closest < slack))
            size = next((s for s in opts.subset_sizes if near <= s < m), m)
            for s in opts.subset_sizes:  # build every size at first use, not in a later tick
                if s < m:
                    cache.get(("safe_curved", ego.model, m, steps, n_sub, s, scr.edges,
                               covered) if solo.curved
                              else (kind, ego.model, m, steps, n_sub, s))
            if size < m:
                sub = problem(np.argsort(closest, kind="stable"), size)

        def polish(x0: FloatArray) -> tuple[FloatArray, bool, int, bool, FloatArray,
                                            FloatArray]:
            """Constrained SQP from ``x0``: with the near others' constraints when a
            subset is in use, again with all of them if the answer breaks a left-out one;
            ``(x, ok, iterations, fallback, cost, margin)``, checked against all."""
            its, fbs = 0, False
            for pr, pv, lg, ug in ([sub] if sub is not None else []) + [(prob, p, lbg, ubg)]:
                x, _, ok, it, fb = pr.solve(np.maximum(x0, lo_polish), pv, lo_polish, hi,
                                            lbg=lg, ubg=ug, options=opts)
                its, fbs = its + it, fbs or fb
                x = np.clip(x, lo, hi)
                f, mg = evaluate(x[None])
                if not (ok and use_constraints and mg[0] < -1e-7):
                    break  # done, unless it broke a constraint the subset left out
            return x, ok, its, fbs, f, mg

    if feasible.any():
        idx = np.flatnonzero(feasible)
        order = idx[np.argsort(cost[idx], kind="stable")]
        best_x, best_f = cand[order[0]].copy(), float(cost[order[0]])
        starts = [cand[order[0]]]
        for k in order[1:]:
            if len(starts) >= local_solves:
                break
            if np.max(np.abs(cand[k] - starts[0])) > 2 * amax / (grid_points - 1) * 2:
                starts.append(cand[k])
        if m > 0:
            gain = None
            for x0 in starts:
                if opts.corrector_fast_path and gain is not None:
                    # a later start is polished only if it could plausibly end below the
                    # best: its grid cost would have to fall by more than skip_factor
                    # times what the first polish gained (the grid spacing is fine, so a
                    # polish moves little; measured by the collision test and the bench)
                    f0, _ = evaluate(x0[None])
                    if f0[0] - best_f > (opts.corrector_skip_factor * gain
                                         + opts.corrector_skip_abs * max(1.0, abs(best_f))):
                        continue
                x, ok, it, fb, f, mg = polish(x0)
                iters += it
                fallback = fallback or fb
                ok_x = (mg[0] >= -1e-7) if use_constraints else True
                if gain is None:
                    gain = max(0.0, best_f - float(f[0])) if ok and ok_x else math.inf
                if ok and ok_x and f[0] < best_f:
                    best_x, best_f = x, float(f[0])
        f, mg = evaluate(best_x[None])
        safe = bool(mg[0] >= -1e-7) if m > 0 else True
        return SafeResponse(action=best_x, cost=float(f[0]), safe=safe, margin=float(mg[0]),
                            iterations=iters, fallback_used=fallback,
                            solve_time=time.perf_counter() - t0)
    # no safe strategy on the grid: minimum-loss strategy (soft constraints)
    loss = cost + opts.violation_weight * np.minimum(margin, 0.0) ** 2
    if stop_in_lane and scr.edges:  # or the slowest at step T inside the corridor
        k = ss.stop_in_lane(scr, cand, loss, observed_lines)
        f, mg = evaluate(cand[k][None])
        return SafeResponse(action=cand[k].copy(), cost=float(f[0]), safe=bool(mg[0] >= -1e-7),
                            margin=float(mg[0]), iterations=0, fallback_used=True,
                            solve_time=time.perf_counter() - t0)
    k = int(np.argmin(loss))
    best_x = cand[k].copy()
    # the grid may have missed a thin feasible region: try the constrained SQP, unless
    # (fast path) every grid point misses by more than the margin can change between grid
    # points: the ego's step-T position moves c_T * cell / 2 * sqrt(dim) at most to the
    # nearest grid point, doubled for the chord term (measured, `pcpg bench` path scenes:
    # none of 107 such SQP + IPOPT attempts found a safe point, at 15-80 ms each)
    cell = 2.0 * amax / max(grid_points - 1, 1)
    gate = 2.0 * float(cpos[-1]) * 0.5 * cell * math.sqrt(dim)
    hopeless = opts.corrector_fast_path and use_constraints and float(margin.max()) < -gate
    if m > 0 and not hopeless:
        x, ok, it, fb, _, mg = polish(best_x)
        iters += it
        fallback = fallback or fb
        if ok and mg[0] >= -1e-7:
            best_x = x
    f, mg = evaluate(best_x[None])
    return SafeResponse(action=best_x, cost=float(f[0]), safe=bool(mg[0] >= -1e-7),
                        margin=float(mg[0]),
                        iterations=iters, fallback_used=fallback,
                        solve_time=time.perf_counter() - t0)

