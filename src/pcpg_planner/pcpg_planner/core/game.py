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
* ``J_ij = sum_k d_d^2 / (|p_i,k - p_j,k|^2 + delta)`` (eq. 36) is symmetric, so
  ``F = sum_i theta_i J_self_i + sum_{i<j} J_ij`` is an exact potential (Theorem 1, eq. 10):
  ``J_i - F`` does not depend on agent ``i``'s action.

Everything here is NumPy and vectorised over a leading batch of joint actions; the CasADi
problems in :mod:`.nlp` build the same expressions symbolically.
"""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from .config import PlannerConfig
from .errors import PCPGError

__all__ = [
    "AgentState",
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


def _vec2(value: Sequence[float] | FloatArray, what: str) -> FloatArray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (2,):
        raise PCPGError(f"{what} must have 2 components, got {arr.shape[0]}.")
    return arr


@dataclasses.dataclass(frozen=True)
class AgentState:
    """What the game knows of one agent at one instant.

    ``heading`` is the unit direction of the agent's lane (or path); ``lane_point`` is a
    point on the line the agent wants to keep laterally (its lane centre). ``length`` and
    ``width`` are the vehicle rectangle, used by metrics and markers.
    """

    id: str
    position: FloatArray
    velocity: FloatArray
    heading: FloatArray = dataclasses.field(default_factory=lambda: np.array([0.0, 1.0]))
    lane_point: FloatArray | None = None
    model: Model = Model.PLANAR
    length: float = 4.4
    width: float = 1.8

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vec2(self.position, f"position of {self.id!r}"))
        object.__setattr__(self, "velocity", _vec2(self.velocity, f"velocity of {self.id!r}"))
        h = _vec2(self.heading, f"heading of {self.id!r}")
        norm = float(np.hypot(*h))
        if not np.isfinite(norm) or norm < 1e-9:
            raise PCPGError(f"heading of {self.id!r} must be a non-zero vector, got {h}.")
        object.__setattr__(self, "heading", h / norm)
        lp = self.position if self.lane_point is None else self.lane_point
        object.__setattr__(self, "lane_point", _vec2(lp, f"lane_point of {self.id!r}"))
        if not (np.all(np.isfinite(self.position)) and np.all(np.isfinite(self.velocity))):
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

    @classmethod
    def typical(cls, config: PlannerConfig, *, theta: float, desired_speed: float) -> CostParams:
        """The weights of ``config`` with a given theta and desired speed."""
        return cls(theta=theta, desired_speed=desired_speed, q_lon=config.q_lon,
                   q_lat=config.q_lat, r_lon=config.r_lon, r_lat=config.r_lat)

    def with_theta(self, theta: float) -> CostParams:
        return dataclasses.replace(self, theta=theta)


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

    @classmethod
    def build(
        cls,
        agents: Sequence[AgentState],
        costs: Sequence[CostParams],
        config: PlannerConfig,
        *,
        lower: FloatArray | None = None,
        upper: FloatArray | None = None,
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
                   lower=lo, upper=hi)

    # -- structure ---------------------------------------------------------------------
    @property
    def n_agents(self) -> int:
        return len(self.agents)

    @property
    def models(self) -> tuple[Model, ...]:
        return tuple(a.model for a in self.agents)

    @property
    def dims(self) -> tuple[int, ...]:
        return tuple(a.model.dim for a in self.agents)

    @property
    def n_actions(self) -> int:
        return sum(self.dims)

    def slices(self) -> list[slice]:
        """Slice of each agent's components in a joint action vector."""
        out, start = [], 0
        for d in self.dims:
            out.append(slice(start, start + d))
            start += d
        return out

    @property
    def params(self) -> FloatArray:
        """``(N, N_PARAM)`` numeric parameters in :data:`PARAM_COLUMNS` order."""
        rows = []
        for a, c in zip(self.agents, self.costs):
            rows.append([*a.position, *a.velocity, *a.heading, *a.lane_point,
                         c.desired_speed, c.theta, c.q_lon, c.q_lat, c.r_lon, c.r_lat])
        return np.asarray(rows, dtype=float)

    def action_map(self) -> FloatArray:
        """``(n_actions, N, 2)`` linear map from a joint action to world accelerations."""
        m = np.zeros((self.n_actions, self.n_agents, 2))
        for i, (a, sl) in enumerate(zip(self.agents, self.slices())):
            if a.model is Model.PLANAR:
                m[sl.start, i, 0] = 1.0
                m[sl.start + 1, i, 1] = 1.0
            else:
                m[sl.start, i, :] = a.heading
        return m

    def world_accel(self, actions: FloatArray) -> FloatArray:
        """World accelerations ``(B, N, 2)`` of joint actions ``(B, n_actions)``."""
        x = np.atleast_2d(np.asarray(actions, dtype=float))
        return np.einsum("bn,nid->bid", x, self.action_map())

    def clip(self, actions: FloatArray) -> FloatArray:
        return np.clip(actions, self.lower, self.upper)

    # -- evaluation ----------------------------------------------------------------------
    def rollout(self, actions: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Predicted positions and velocities ``(B, T, N, 2)`` at steps k = 1..T."""
        acc = self.world_accel(actions)  # (B, N, 2)
        par = self.params
        p0, v0 = par[:, 0:2], par[:, 2:4]
        k = np.arange(1, self.horizon_steps + 1, dtype=float)[:, None, None]  # (T,1,1)
        dt = self.dt
        pos = (p0 + k * dt * v0)[None] + (dt * dt * k * (k - 1) / 2)[None] * acc[:, None]
        vel = v0[None, None] + (k * dt)[None] * acc[:, None]
        return pos, vel

    def self_costs(self, actions: FloatArray) -> FloatArray:
        """``J_self`` of eq. 35 for every agent, ``(B, N)`` (without theta)."""
        pos, vel = self.rollout(actions)
        par = self.params
        u = par[:, 4:6]
        n = np.stack([-u[:, 1], u[:, 0]], axis=1)
        dp = pos - par[:, 6:8]
        lon = np.einsum("btnd,nd->btn", dp, u)
        lat = np.einsum("btnd,nd->btn", dp, n)
        vlon = np.einsum("btnd,nd->btn", vel, u) - par[:, 8]
        vlat = np.einsum("btnd,nd->btn", vel, n)
        q_lon, q_lat, r_lon, r_lat = par[:, 10], par[:, 11], par[:, 12], par[:, 13]
        per = q_lon * lon**2 + q_lat * lat**2 + r_lon * vlon**2 + r_lat * vlat**2
        return per.sum(axis=1)

    def pair_costs(self, actions: FloatArray) -> FloatArray:
        """``J_ij`` of eq. 36 for every pair, ``(B, N, N)``, zero on the diagonal."""
        pos, _ = self.rollout(actions)
        diff = pos[:, :, :, None, :] - pos[:, :, None, :, :]
        d2 = np.einsum("btijd,btijd->btij", diff, diff)
        cost = (self.comfort_distance**2 / (d2 + self.delta)).sum(axis=1)
        idx = np.arange(self.n_agents)
        cost[:, idx, idx] = 0.0
        return cost

    def agent_costs(self, actions: FloatArray) -> FloatArray:
        """Each agent's own cost ``J_i`` of eq. 34, ``(B, N)``."""
        theta = self.params[:, 9]
        return theta * self.self_costs(actions) + self.pair_costs(actions).sum(axis=2)

    def potential(self, actions: FloatArray) -> FloatArray:
        """The potential ``F`` of eq. 10 for a batch of joint actions, ``(B,)``."""
        theta = self.params[:, 9]
        pair = self.pair_costs(actions)
        return (theta * self.self_costs(actions)).sum(axis=1) + 0.5 * pair.sum(axis=(1, 2))

    def distances(self, actions: FloatArray) -> FloatArray:
        """Predicted pairwise centre distances ``(B, T, N, N)``."""
        pos, _ = self.rollout(actions)
        diff = pos[:, :, :, None, :] - pos[:, :, None, :, :]
        return np.sqrt(np.einsum("btijd,btijd->btij", diff, diff))
