"""Agents, the double integrator of eq. 33, the costs of eqs. 34-37 and the potential (eq. 10).

Conventions used throughout the core:

* Every agent has a world position ``p`` and velocity ``v`` (2-D, metres and m/s).
* A *planar* agent's action is a world-frame acceleration ``(ax, ay)``; a *path* agent
  moves on a fixed straight path with unit direction ``u`` and its action is the scalar
  acceleration along ``u`` (world acceleration ``a * u``).
* The strategy space of section VI: one constant action over the horizon, in a box.
* The discrete model of eq. 33, ``X(t+1) = X(t) + v(t) dt`` and ``v(t+1) = v(t) + a(t) dt``,
  gives after ``k`` steps of a constant action
  ``p_k = p_0 + k dt v_0 + dt^2 k (k - 1) / 2 a`` and ``v_k = v_0 + k dt a``.
* Costs are evaluated on the predicted states of steps ``t+1 .. t+T`` (k = 1..T): the
  state at ``t`` is fixed and cannot be changed by any action.
* Q and R act in each agent's lane frame (longitudinal ``u``, lateral ``n = rot90(u)``):
  ``J_self = sum_k q_lon (dp.u)^2 + q_lat (dp.n)^2 + r_lon (v.u - v_d)^2 + r_lat (v.n)^2``
  with ``dp = p_k - p_d`` for a reference point ``p_d`` on the desired line.
* A polyline lane or a road edge anywhere makes the game *curved*: every agent's cost is
  then taken in per-step Frenet frames, path agents follow their polylines, and the
  corridor barrier joins ``J_self`` (:mod:`.frenet`, which also says why the game stays
  an exact potential game); straight lanes without edges are computed as here.
* ``J_ij = sum_k d_d^2 / (|p_i,k - p_j,k|^2 + delta)`` (eq. 36) is symmetric, so
  ``F = sum_i theta_i J_self_i + sum_{i<j} J_ij`` is an exact potential (Theorem 1, eq. 10):
  ``J_i - F`` does not depend on agent ``i``'s action.
* With a footprint cover of ``n > 1`` circles per car (:mod:`.footprint`,
  ``footprint_circles``), ``J_ij`` is the mean of eq. 36 over the ``n^2`` circle pairs,
  ``(1 / n^2) sum_{a,b} sum_k d_d^2 / (|p_i,k + o_i,a - p_j,k - o_j,b|^2 + delta)``, with
  constant offsets ``o`` along each car's body axis: still symmetric in ``i, j`` (the
  same sum read from either side), so F stays an exact potential.

Everything here is NumPy and vectorised over a leading batch of joint actions; the CasADi
problems in :mod:`.nlp` build the same expressions symbolically.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from . import frenet
from .config import PlannerConfig
from .errors import PCPGError
from .footprint import agents_cover, cover_pairs
from .game_structure import ConstantsCache
from .game_structure import others as _others
from .game_structure import pairs as _pairs
from .game_structure import readonly as _readonly
from .game_structure import steps as _steps
from .lanes import LanePath

__all__ = [
    "AgentState",
    "ConstantsCache",
    "CostParams",
    "Game",
    "Model",
]

FloatArray = NDArray[np.float64]

#: Columns of :attr:`Game.params`, one row per agent.
PARAM_COLUMNS = ("px", "py", "vx", "vy", "ux", "uy", "pdx", "pdy", "vd",
                 "theta", "q_lon", "q_lat", "r_lon", "r_lat")
N_PARAM = len(PARAM_COLUMNS)


class Model(str, enum.Enum):
    """How an agent may act."""

    PLANAR = "planar"  #: 2-D acceleration in the world frame
    PATH = "path"  #: 1-D acceleration along a fixed straight path

    @property
    def dim(self) -> int:
        """Number of action components."""
        return 2 if self is Model.PLANAR else 1


def _vec2(value: Sequence[float] | FloatArray, what: str, owner: str) -> FloatArray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (2,):
        raise PCPGError(f"{what} of {owner!r} must have 2 components, got {arr.shape[0]}.")
    return arr


@dataclasses.dataclass(frozen=True)
class AgentState:
    """What the game knows of one agent at one instant.

    ``heading`` is the unit direction of the agent's lane (or path); ``lane_point`` is a
    point on the line the agent wants to keep laterally (its lane centre). ``lane``, if
    given, is its lane as a polyline with a corridor (the game is then curved,
    :mod:`.frenet`; ``heading`` is the lane's tangent at the agent's projection).
    ``length`` and ``width`` are the vehicle rectangle, used by metrics and markers.
    """

    id: str
    position: FloatArray
    velocity: FloatArray
    heading: FloatArray = dataclasses.field(default_factory=lambda: np.array([0.0, 1.0]))
    lane_point: FloatArray | None = None
    model: Model = Model.PLANAR
    length: float = 4.4
    width: float = 1.8
    lane: LanePath | None = None

    def __post_init__(self) -> None:
        pos = _vec2(self.position, "position", self.id)
        vel = _vec2(self.velocity, "velocity", self.id)
        object.__setattr__(self, "position", pos)
        object.__setattr__(self, "velocity", vel)
        h = _vec2(self.heading, "heading", self.id)
        norm = math.hypot(float(h[0]), float(h[1]))
        if not math.isfinite(norm) or norm < 1e-9:
            raise PCPGError(f"heading of {self.id!r} must be a non-zero vector, got {h}.")
        object.__setattr__(self, "heading", h / norm)
        lp = pos if self.lane_point is None else self.lane_point
        object.__setattr__(self, "lane_point", _vec2(lp, "lane_point", self.id))
        if not math.isfinite(float(pos[0]) + float(pos[1]) + float(vel[0]) + float(vel[1])):
            raise PCPGError(f"state of {self.id!r} is not finite: p={self.position}, "
                            f"v={self.velocity}.")

    @property
    def speed_along(self) -> float:
        """Speed along the lane direction [m/s]."""
        return float(self.velocity @ self.heading)


@dataclasses.dataclass(frozen=True)
class CostParams:
    """One agent's cost (eqs. 34-35): aggressiveness ``theta`` and tracking targets."""

    theta: float
    desired_speed: float
    q_lon: float
    q_lat: float
    r_lon: float
    r_lat: float
    #: weight [1/m^2] of the corridor barrier and the margin [m] kept from each road edge
    #: (only lanes with edges have a corridor, :mod:`.frenet`)
    edge_weight: float = 0.0
    edge_margin: float = 0.0

    @classmethod
    def typical(cls, config: PlannerConfig, *, theta: float, desired_speed: float) -> CostParams:
        """The weights of ``config`` with a given theta and desired speed."""
        return cls(theta=theta, desired_speed=desired_speed, q_lon=config.q_lon,
                   q_lat=config.q_lat, r_lon=config.r_lon, r_lat=config.r_lat,
                   edge_weight=config.edge_weight, edge_margin=config.edge_margin)


@dataclasses.dataclass(frozen=True)
class Game:
    """One receding-horizon game at one instant: agents, their costs, and constants.

    Agent 0 is the ego by convention. Joint actions are flat vectors (agent after agent,
    :attr:`dims` components each); batches are ``(B, n_actions)`` arrays.
    """

    agents: tuple[AgentState, ...]
    costs: tuple[CostParams, ...]
    dt: float
    horizon_steps: int
    comfort_distance: float
    delta: float
    lower: FloatArray  # (n_actions,) box bounds
    upper: FloatArray
    #: where games of one instant share their constants (None: this game keeps its own)
    constants: ConstantsCache | None = dataclasses.field(default=None, compare=False,
                                                         repr=False)
    #: circles per car of the footprint cover (1: the point model; core/footprint.py)
    footprint_circles: int = 1

    @classmethod
    def build(
        cls,
        agents: Sequence[AgentState],
        costs: Sequence[CostParams],
        config: PlannerConfig,
        *,
        lower: FloatArray | None = None,
        upper: FloatArray | None = None,
        constants: ConstantsCache | None = None,
    ) -> Game:
        agents = tuple(agents)
        costs = tuple(costs)
        if len(agents) != len(costs):
            raise PCPGError(f"{len(agents)} agents but {len(costs)} cost parameter sets.")
        if not agents:
            raise PCPGError("A game needs at least one agent.")
        ids = [a.id for a in agents]
        if len(set(ids)) != len(ids):
            raise PCPGError(f"Agent ids must be unique, got {ids}.")
        n = sum(a.model.dim for a in agents)
        lo = np.full(n, -config.accel_max) if lower is None else np.asarray(lower, float)
        hi = np.full(n, config.accel_max) if upper is None else np.asarray(upper, float)
        return cls(agents=agents, costs=costs, dt=config.dt,
                   horizon_steps=config.horizon_steps,
                   comfort_distance=config.comfort_distance, delta=config.delta,
                   lower=lo, upper=hi, constants=constants,
                   footprint_circles=config.footprint_circles)

    # -- structure ---------------------------------------------------------------------
    @property
    def n_agents(self) -> int:
        return len(self.agents)

    @functools.cached_property
    def models(self) -> tuple[Model, ...]:
        return tuple(a.model for a in self.agents)

    @functools.cached_property
    def dims(self) -> tuple[int, ...]:
        return tuple(a.model.dim for a in self.agents)

    @functools.cached_property
    def n_actions(self) -> int:
        return sum(self.dims)

    def slices(self) -> list[slice]:
        """Slice of each agent's components in a joint action vector."""
        out, start = [], 0
        for d in self.dims:
            out.append(slice(start, start + d))
            start += d
        return out

    @functools.cached_property
    def params(self) -> FloatArray:
        """``(N, N_PARAM)`` numeric parameters in :data:`PARAM_COLUMNS` order (read-only,
        computed once per game)."""
        rows = []
        for a, c in zip(self.agents, self.costs):
            lane_point = a.position if a.lane_point is None else a.lane_point
            rows.append([*a.position, *a.velocity, *a.heading, *lane_point,
                         c.desired_speed, c.theta, c.q_lon, c.q_lat, c.r_lon, c.r_lat])
        out = np.asarray(rows, dtype=float)
        out.setflags(write=False)
        return out

    @functools.cached_property
    def _shared(self) -> dict[str, object]:
        """The constants of every game with these agents, costs and horizon: the planner
        builds several games of one instant (predictor with its box, corrector, the ego's
        solo game), and their rollout and cost constants are the same, so they are
        computed once per :attr:`constants` cache (the box is not part of them)."""
        if self.constants is None:
            return {}
        key: tuple[object, ...] = (self.params.tobytes(), self.models, self.horizon_steps,
                                   self.dt)
        if self.footprint_circles > 1:  # the cover's offsets depend on the cars' sizes
            key += (self.footprint_circles,
                    tuple((a.length, a.width) for a in self.agents))
        return self.constants.get(key)

    @property
    def covered(self) -> bool:
        """Whether the cars are covered by more than one circle each."""
        return self.footprint_circles > 1

    @functools.cached_property
    def cover(self) -> tuple[FloatArray, FloatArray]:
        """The agents' cover circles: offsets ``(N, n, 2)`` and radii ``(N,)``."""
        return agents_cover(self.agents, self.footprint_circles)

    def cover_params(self) -> FloatArray:
        """The offsets as the CasADi problems take them (after the globals; none for
        the point model)."""
        return self.cover[0].reshape(-1) if self.covered else np.zeros(0)

    @functools.cached_property
    def _roll(self) -> _Roll:
        """Per-game constants of the closed-form rollout (computed once, on first use)."""
        c = self._shared
        if "roll" not in c:
            c["roll"] = _readonly(_roll_of(self))
        return c["roll"]  # type: ignore[return-value]

    @functools.cached_property
    def _selfq(self) -> _SelfQuad:
        c = self._shared
        if "selfq" not in c:
            c["selfq"] = _readonly(_self_quad_of(self))
        return c["selfq"]  # type: ignore[return-value]

    @functools.cached_property
    def curved(self) -> bool:
        """Whether an agent has a polyline lane (or edges): see :mod:`.frenet`."""
        return any(a.lane is not None for a in self.agents)

    @functools.cached_property
    def frames(self) -> frenet.Frames:
        """The per-step frames and rollout of a curved game (computed once per game)."""
        return frenet.frames_of(self)

    @functools.cached_property
    def _amap_identity(self) -> bool:
        """Whether every agent is planar (the action map is the identity)."""
        return all(m is Model.PLANAR for m in self.models)

    @functools.cached_property
    def _pairc(self) -> _PairConsts:
        c = self._shared
        if "pairc" not in c:
            c["pairc"] = _readonly(_pair_consts_of(self))
        return c["pairc"]  # type: ignore[return-value]

    def solo(self, agent: int = 0, *, lower: FloatArray | None = None,
             upper: FloatArray | None = None) -> Game:
        """Agent ``agent`` alone (its own box by default), its constants taken from this
        game's instead of recomputed: the rollout and self-cost constants of one agent do
        not depend on the others (each column of them is computed on its own)."""
        sl = self.slices()[agent]
        lo = self.lower[sl] if lower is None else np.asarray(lower, float)
        hi = self.upper[sl] if upper is None else np.asarray(upper, float)
        out = Game(agents=(self.agents[agent],), costs=(self.costs[agent],), dt=self.dt,
                   horizon_steps=self.horizon_steps, comfort_distance=self.comfort_distance,
                   delta=self.delta, lower=lo, upper=hi, constants=self.constants,
                   footprint_circles=self.footprint_circles)
        if self.curved:  # its frames are its own (cheap), the shared constants keyed
            return out  # by the parameters do not know the lanes
        n = self.n_agents
        r, q = self._roll, self._selfq
        cols = [2 * agent, 2 * agent + 1]
        d = out.__dict__  # fill the cached properties (a frozen dataclass's own cache)
        d["params"] = self.params[agent:agent + 1]
        d["_roll"] = _readonly(_Roll(r.amap[sl][:, cols].copy(), r.cpos, r.cvel,
                                     r.pos0[:, agent:agent + 1].copy(),
                                     r.vel0[:, agent:agent + 1].copy()))
        d["_selfq"] = _readonly(_SelfQuad(q.proj[sl][:, [agent, n + agent]].copy(),
                                          q.quad[:, agent:agent + 1].copy()))
        return out

    def world_accel(self, actions: FloatArray) -> FloatArray:
        """World accelerations ``(B, N, 2)`` of joint actions ``(B, n_actions)``."""
        x = np.atleast_2d(np.asarray(actions, dtype=float))
        return (x @ self._roll.amap).reshape(x.shape[0], self.n_agents, 2)

    def clip(self, actions: FloatArray) -> FloatArray:
        return np.clip(actions, self.lower, self.upper)

    # -- evaluation ----------------------------------------------------------------------
    def rollout(self, actions: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Predicted positions and velocities ``(B, T, N, 2)`` at steps k = 1..T."""
        if self.curved:
            return frenet.rollout(self.frames, np.atleast_2d(np.asarray(actions, float)))
        pos, vel, _ = self.rollout_accel(actions)
        return pos, vel

    def rollout_accel(self, actions: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`rollout` and :meth:`world_accel` of ``actions``, the latter once."""
        acc = self.world_accel(actions)
        if self.curved:  # (rollout's own branch: no recursion)
            return (*self.rollout(actions), acc)
        c = self._roll
        pos = c.pos0[None] + c.cpos[None, :, None, None] * acc[:, None]
        vel = c.vel0[None] + c.cvel[None, :, None, None] * acc[:, None]
        return pos, vel, acc

    def _self_costs_from(self, x: FloatArray) -> FloatArray:
        """``J_self`` ``(B, N)``: each agent's is an exact quadratic in the projections
        ``s = a.u`` and ``l = a.n`` of its world acceleration (``quad`` holds, per agent,
        ``A_s, B_s, A_l, B_l, C``: ``J = A_s s^2 + B_s s + A_l l^2 + B_l l + C``);
        a curved game's in its per-step frames (:func:`.frenet.self_costs`)."""
        if self.curved:
            return frenet.self_costs(self, self.frames, x)
        c = self._selfq
        proj = x @ c.proj  # (B, 2N): a.u of every agent, then a.n
        n = self.n_agents
        s, lat = proj[:, :n], proj[:, n:]
        q = c.quad
        out: FloatArray = (q[0] * s + q[1]) * s + (q[2] * lat + q[3]) * lat + q[4]
        return out

    def _pair_terms(self, x: FloatArray) -> FloatArray:
        """``J_ij`` of each unordered pair ``i < j``, ``(B, P)``."""
        if self.curved:
            return frenet.pair_terms(self, self.frames, x)
        c = self._pairc
        if not c.pi.size:
            return np.zeros((x.shape[0], 0))
        acc = x @ self._roll.amap  # (B, 2N)
        rel_a = (acc @ c.pair_diff).reshape(x.shape[0], 1, -1, 2)  # (B, 1, P, 2)
        d = c.rel0[None] + self._roll.cpos[None, :, None, None] * rel_a  # (B, T, P, 2)
        d2 = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]
        out: FloatArray = (self.comfort_distance**2 / (d2 + self.delta)).sum(axis=1)
        if c.combos > 1:  # the mean over each pair's circle pairs
            out = out.reshape(x.shape[0], -1, c.combos).sum(axis=2) * c.weight
        return out

    def self_costs(self, actions: FloatArray) -> FloatArray:
        """``J_self`` of eq. 35 for every agent, ``(B, N)`` (without theta)."""
        return self._self_costs_from(np.atleast_2d(np.asarray(actions, dtype=float)))

    def pair_costs(self, actions: FloatArray) -> FloatArray:
        """``J_ij`` of eq. 36 for every pair, ``(B, N, N)``, zero on the diagonal."""
        x = np.atleast_2d(np.asarray(actions, dtype=float))
        c = self._pairc
        cost = np.zeros((x.shape[0], self.n_agents, self.n_agents))
        if c.pi.size:
            terms = self._pair_terms(x)
            cost[:, c.pi, c.pj] = terms
            cost[:, c.pj, c.pi] = terms
        return cost

    def agent_costs(self, actions: FloatArray) -> FloatArray:
        """Each agent's own cost ``J_i`` of eq. 34, ``(B, N)``."""
        x = np.atleast_2d(np.asarray(actions, dtype=float))
        theta = self.params[:, 9]
        out: FloatArray = theta * self._self_costs_from(x) + self.pair_costs(x).sum(axis=2)
        return out

    def potential(self, actions: FloatArray) -> FloatArray:
        """The potential ``F`` of eq. 10 for a batch of joint actions, ``(B,)``."""
        x = np.atleast_2d(np.asarray(actions, dtype=float))
        theta = self.params[:, 9]
        out: FloatArray = self._self_costs_from(x) @ theta + self._pair_terms(x).sum(axis=1)
        return out

    def unilateral_potentials(self, x: FloatArray, agent: NDArray[np.intp],
                              own: FloatArray, *, base: float | None = None) -> FloatArray:
        """``F`` of the unilateral deviations of ``x``: candidate ``m`` replaces agent
        ``agent[m]``'s action by ``own[m]`` (its first ``dims[agent[m]]`` entries; ``own``
        is ``(M, 2)``) and keeps every other agent's action.

        Computed incrementally, which is exact (a potential game, eq. 10): only agent
        ``i``'s own term and its ``N - 1`` pairs change, so
        ``F(a_i', a_-i) = F(a) - theta_i J_self_i(a_i) - sum_j J_ij(a) + theta_i
        J_self_i(a_i') + sum_j J_ij(a_i', a_-j)``: ``M (N - 1) T`` pair-step terms instead
        of the ``M N (N - 1) T / 2`` of evaluating every candidate in full (equal to
        rounding; tests/core/test_unilateral.py). ``base`` is ``F(x)`` if known."""
        x = np.asarray(x, dtype=float).reshape(-1)
        agent = np.asarray(agent, dtype=np.intp)
        own = np.asarray(own, dtype=float).reshape(agent.size, -1)
        if self.curved:  # evaluated in full (the same values, with more pair terms)
            batch = np.repeat(x[None], agent.size, axis=0)
            sls = self.slices()
            for m, i in enumerate(agent):
                batch[m, sls[i]] = own[m, :sls[i].stop - sls[i].start]
            return self.potential(batch)
        n = self.n_agents
        par = self.params
        r = self._roll
        u = par[:, 4:6]
        path = np.asarray([m is Model.PATH for m in self.models])
        # world acceleration of each candidate's own action
        if own.shape[1] == 1:
            own = np.concatenate([own, np.zeros_like(own)], axis=1)
        ui = u[agent]
        acc_c = np.where(path[agent, None], own[:, :1] * ui, own)  # (M, 2)
        nrm_i = np.stack([-ui[:, 1], ui[:, 0]], axis=1)
        s = (acc_c * ui).sum(axis=1)
        lat = (acc_c * nrm_i).sum(axis=1)
        q = self._selfq.quad[:, agent]  # (5, M)
        theta = par[:, 9]
        own_self = theta[agent] * ((q[0] * s + q[1]) * s + (q[2] * lat + q[3]) * lat + q[4])
        if base is None:
            base = float(self.potential(x)[0])
        if n == 1:
            alone: FloatArray = (base - float(theta[0] * self._self_costs_from(x[None])[0, 0])
                                 + own_self)
            return alone
        acc_x = (x @ r.amap).reshape(n, 2)
        oth = _others(n)  # (N, N-1)
        # current: agent i's own term and its pairs
        cur_self = theta * self._self_costs_from(x[None])[0]  # (N,)
        cur_pair = self.pair_costs(x[None])[0].sum(axis=1)  # (N,)
        rel0 = self._rel0_all  # (T, N, N-1, 2): p_i - p_j at zero action
        da = acc_c[:, None, :] - acc_x[oth[agent]]  # (M, N-1, 2)
        # (T, M, N-1, 2), with a cover (T, M, N-1, C, 2): its circle pairs
        da = da[None, :, :, None] if self.covered else da[None]
        d = rel0[:, agent] + r.cpos.reshape(-1, *([1] * (da.ndim - 1))) * da
        d2 = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]
        pair = (self.comfort_distance**2 / (d2 + self.delta)).reshape(
            d2.shape[0], agent.size, -1).sum(axis=(0, 2)) * self._pairc.weight  # (M,)
        out: FloatArray = (base - cur_self[agent] - cur_pair[agent]) + own_self + pair
        return out

    @functools.cached_property
    def _rel0_all(self) -> FloatArray:
        """``(T, N, N-1, 2)`` zero-action ``p_i - p_j`` for every agent and each other."""
        c = self._shared
        if "rel0_all" not in c:
            pos0 = self._roll.pos0
            oth = _others(self.n_agents)
            out = pos0[:, :, None, :] - pos0[:, oth]
            if self.covered:  # and (T, N, N-1, C, 2) with the circles' offsets
                out = cover_pairs(out, self.cover[0][:, None], self.cover[0][oth])
            out.setflags(write=False)
            c["rel0_all"] = out
        return c["rel0_all"]  # type: ignore[return-value]

    def distances(self, actions: FloatArray) -> FloatArray:
        """Predicted pairwise centre distances ``(B, T, N, N)`` (of the centres, whatever
        the footprint cover)."""
        pos, _ = self.rollout(actions)
        diff = pos[:, :, :, None, :] - pos[:, :, None, :, :]
        out: FloatArray = np.sqrt((diff * diff).sum(axis=-1))
        return out


class _Roll(NamedTuple):
    """Closed-form rollout constants: with ``c_k = dt^2 k (k - 1) / 2`` and ``e_k = k dt``,
    ``p_k = p_0 + k dt v_0 + c_k a`` and ``v_k = v_0 + e_k a`` (k = 1..T)."""

    amap: FloatArray  #: (n_actions, 2N) joint action -> flat world accelerations
    cpos: FloatArray  #: (T,) c_k
    cvel: FloatArray  #: (T,) e_k
    pos0: FloatArray  #: (T, N, 2) positions with zero action
    vel0: FloatArray  #: (T, N, 2) velocities with zero action


class _SelfQuad(NamedTuple):
    """``J_self`` of every agent as an exact quadratic in ``s = a.u`` and ``l = a.n``."""

    proj: FloatArray  #: (n_actions, 2N) action -> (a.u of every agent, a.n of every agent)
    quad: FloatArray  #: (5, N) A_s, B_s, A_l, B_l, C (see Game._self_costs_from)


class _PairConsts(NamedTuple):
    """With a cover, each pair's ``combos = n^2`` circle pairs follow one another."""

    pi: NDArray[np.intp]  #: (P,) first agent of each pair i < j
    pj: NDArray[np.intp]  #: (P,) second agent
    pair_diff: FloatArray  #: (2N, 2P C) flat accelerations -> a_i - a_j of every pair
    rel0: FloatArray  #: (T, P C, 2) zero-action p_i - p_j (+ o_i,a - o_j,b)
    combos: int = 1  #: circle pairs per pair of agents
    weight: float = 1.0  #: 1 / combos


def _roll_of(game: Game) -> _Roll:
    n, na = game.n_agents, game.n_actions
    par = game.params
    amap = np.zeros((na, n, 2))
    start = 0
    for i, a in enumerate(game.agents):
        if a.model is Model.PLANAR:
            amap[start, i, 0] = 1.0
            amap[start + 1, i, 1] = 1.0
            start += 2
        else:
            amap[start, i, :] = a.heading
            start += 1
    k, cpos, cvel = _steps(game.horizon_steps, game.dt)
    v0 = par[:, 2:4]
    pos0 = par[None, :, 0:2] + (k * game.dt)[:, None, None] * v0[None]
    vel0 = np.repeat(v0[None], k.size, axis=0)
    return _Roll(amap.reshape(na, 2 * n), cpos, cvel, pos0, vel0)


def _self_quad_of(game: Game) -> _SelfQuad:
    r = game._roll
    par = game.params
    n = game.n_agents
    amap = r.amap.reshape(-1, n, 2)
    u = par[:, 4:6]
    nrm = np.stack([-u[:, 1], u[:, 0]], axis=1)
    proj = np.concatenate([(amap * u[None]).sum(axis=2), (amap * nrm[None]).sum(axis=2)],
                          axis=1)
    dp0 = r.pos0 - par[None, :, 6:8]
    lon0 = dp0[..., 0] * u[:, 0] + dp0[..., 1] * u[:, 1]  # (T, N) zero-action terms
    lat0 = dp0[..., 0] * nrm[:, 0] + dp0[..., 1] * nrm[:, 1]
    v0 = par[:, 2:4]
    vlon0 = (v0 * u).sum(axis=1) - par[:, 8]  # (N,): constant over the horizon
    vlat0 = (v0 * nrm).sum(axis=1)
    q_lon, q_lat, r_lon, r_lat = par[:, 10], par[:, 11], par[:, 12], par[:, 13]
    cpos, cvel = r.cpos, r.cvel
    s_cp2, s_cv2, s_cv = float(cpos @ cpos), float(cvel @ cvel), float(cvel.sum())
    steps = cpos.size
    # sum_k w (z0_k + c_k s)^2 = s^2 w sum c_k^2 + s 2 w sum c_k z0_k + w sum z0_k^2
    quad = np.stack([
        q_lon * s_cp2 + r_lon * s_cv2,
        2.0 * (q_lon * (cpos @ lon0) + r_lon * s_cv * vlon0),
        q_lat * s_cp2 + r_lat * s_cv2,
        2.0 * (q_lat * (cpos @ lat0) + r_lat * s_cv * vlat0),
        q_lon * (lon0 * lon0).sum(axis=0) + q_lat * (lat0 * lat0).sum(axis=0)
        + steps * (r_lon * vlon0 * vlon0 + r_lat * vlat0 * vlat0),
    ])
    return _SelfQuad(proj, quad)


def _pair_consts_of(game: Game) -> _PairConsts:
    pi, pj, pair_diff = _pairs(game.n_agents)
    pos0 = game._roll.pos0
    if not game.covered or not pi.size:  # (one agent alone has no pair to cover)
        return _PairConsts(pi, pj, pair_diff, pos0[:, pi] - pos0[:, pj])
    combos = game.footprint_circles**2
    offs = game.cover[0]  # (N, n, 2)
    rel0 = cover_pairs(pos0[:, pi] - pos0[:, pj], offs[pi], offs[pj])  # (T, P, C, 2)
    diff = np.repeat(pair_diff.reshape(-1, pi.size, 2), combos, axis=1).reshape(
        pair_diff.shape[0], -1)
    return _PairConsts(pi, pj, diff, rel0.reshape(pos0.shape[0], -1, 2), combos,
                       1.0 / combos)
