"""PCCA, the paper's CBF baseline (Study 3, eq. 38; Santillo and Jankovic, ACC 2021).

Every tick the ego solves one quadratic program over its own action ``a_1`` and one
*cooperative share* ``a_j`` per other agent:

    min  |a_1 - a_10|^2 + sum_j |a_j|^2
    s.t. b_j + c_j (a_1 - a_j - omega_j) >= 0          for every other agent j

with the relative-degree-two robust CBF of ``h_j = |X_1j|^2 - d_safe^2``:
``b_j = 2 |v_1j|^2 + 2 l1 X_1j.v_1j + l0 h_j`` and ``c_j = 2 X_1j`` (so the constraint is
``h'' + l1 h' + l0 h >= 0`` with the other's action ``a_j + omega_j``). The deviation
``omega_j = a*_j(t-1) - a~_j(t-1)`` is taken from PCCA's *own* previous share ``a~_j``, not
from a game. ``a_10`` is an LQR on the ego's double integrator: lateral offset and speed
to the lane reference, speed along the lane to the desired speed.

Accelerations in the constraint are world vectors: a planar agent's action is one, a path
agent's scalar action ``a`` acts as ``a u`` (its path direction).

Two variants (the paper's two cases): ``clipped=False`` executes the QP's ``a_1`` as it is
(unbounded actions), ``clipped=True`` clips it to the box ``[-accel_max, accel_max]``
afterwards, as the paper does. Either way the QP itself is unbounded, so it is feasible
whenever no two centres coincide (each constraint has its own free ``a_j``).

The QP is solved by CasADi's ``conic`` interface (``qrqp`` by default, ``osqp`` on
request), built once per problem size and reused.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from typing import Any

import casadi as ca
import numpy as np

from .beliefs import first_lane
from .config import PlannerConfig
from .corrector import observed_actions
from .decision import Decision, Diagnostics, Observation, Prediction
from .errors import SolverError
from .game import AgentState, CostParams, FloatArray, Game, Model

__all__ = ["PCCAController", "PCCASolution", "QPCache", "cbf_terms", "lqr_gain",
           "solve_pcca_qp"]

#: Built QP solvers by (variables, constraints, plugin); a controller owns one.
QPCache = dict[tuple[int, int, str], ca.Function]


def lqr_gain(dt: float, q_pos: float, q_vel: float, r: float) -> FloatArray:
    """Discrete LQR gain ``K`` (1x2) of the sampled double integrator ``(pos, vel)``.

    ``a = -K [e_pos, e_vel]``; the Riccati equation is iterated to convergence.
    """
    a = np.array([[1.0, dt], [0.0, 1.0]])
    b = np.array([[0.5 * dt * dt], [dt]])
    q = np.diag([q_pos, q_vel])
    p = q.copy()
    for _ in range(10000):
        s = r + float((b.T @ p @ b)[0, 0])
        k = (b.T @ p @ a) / s
        p_new = q + a.T @ p @ a - a.T @ p @ b @ k
        if np.max(np.abs(p_new - p)) < 1e-12 * max(1.0, float(np.max(np.abs(p)))):
            p = p_new
            break
        p = p_new
    gain: FloatArray = ((b.T @ p @ a) / (r + float((b.T @ p @ b)[0, 0]))).reshape(2)
    return gain


def cbf_terms(x_ego: FloatArray, v_ego: FloatArray, x_other: FloatArray,
              v_other: FloatArray, *, l0: float, l1: float,
              safe_distance: float) -> tuple[float, FloatArray]:
    """``b`` and ``c`` of eq. 38 for one pair (the constraint is ``b + c.(a_1 - a_j) >= 0``)."""
    x12 = np.asarray(x_ego, float) - np.asarray(x_other, float)
    v12 = np.asarray(v_ego, float) - np.asarray(v_other, float)
    b = 2.0 * float(v12 @ v12) + 2.0 * l1 * float(x12 @ v12) \
        + l0 * (float(x12 @ x12) - safe_distance**2)
    return b, 2.0 * x12


@dataclasses.dataclass(frozen=True)
class PCCASolution:
    """One QP solve."""

    ego: FloatArray  #: the QP's ego action (unclipped)
    shares: FloatArray  #: (M, d) the others' cooperative shares a_j
    success: bool
    slack: FloatArray  #: (M,) constraint values b + c.(a_1 - a_j - omega_j) at the solution
    iterations: int
    time: float


def _qp(nv: int, nc: int, plugin: str, cache: QPCache) -> ca.Function:
    key = (nv, nc, plugin)
    fn = cache.get(key)
    if fn is None:
        opts: dict[str, Any] = {"error_on_fail": False}
        if plugin == "qrqp":
            opts.update(print_iter=False, print_header=False, print_info=False)
        else:
            opts["osqp"] = {"verbose": False, "eps_abs": 1e-9, "eps_rel": 1e-9,
                            "polish": True, "max_iter": 20000}
        fn = ca.conic("pcca", plugin, {"h": ca.Sparsity.dense(nv, nv),
                                       "a": ca.Sparsity.dense(nc, nv)}, opts)
        cache[key] = fn
    return fn


def solve_pcca_qp(nominal: FloatArray, ego_map: FloatArray, other_maps: Sequence[FloatArray],
                  b: FloatArray, c: FloatArray, omega_world: FloatArray, *,
                  plugin: str = "qrqp", cache: QPCache | None = None) -> PCCASolution:
    """Solve eq. 38.

    ``nominal`` is ``a_10`` (d,), ``ego_map`` (2, d) and ``other_maps[j]`` (2, d) map action
    components to world accelerations, ``b`` (M,), ``c`` (M, 2), ``omega_world`` (M, 2).
    ``cache`` keeps the built QP solvers for the next call (default: built anew).
    """
    t0 = time.perf_counter()
    nominal = np.asarray(nominal, float).reshape(-1)
    d = nominal.size
    m = len(other_maps)
    nv = d * (1 + m)
    h = 2.0 * np.eye(nv)
    g = np.zeros(nv)
    g[:d] = -2.0 * nominal
    a = np.zeros((m, nv))
    lba = np.zeros(m)
    for j in range(m):
        a[j, :d] = c[j] @ ego_map
        a[j, d * (j + 1):d * (j + 2)] = -(c[j] @ other_maps[j])
        lba[j] = float(c[j] @ omega_world[j]) - float(b[j])
    if m == 0:
        return PCCASolution(ego=nominal.copy(), shares=np.zeros((0, d)), success=True,
                            slack=np.zeros(0), iterations=0, time=time.perf_counter() - t0)
    fn = _qp(nv, m, plugin, {} if cache is None else cache)
    res = fn(h=h, g=g, a=a, lba=lba, uba=np.full(m, np.inf),
             lbx=np.full(nv, -np.inf), ubx=np.full(nv, np.inf))
    stats = fn.stats()
    x = np.asarray(res["x"], float).reshape(-1)
    if not np.all(np.isfinite(x)):
        raise SolverError(f"PCCA QP ({plugin}) returned a non-finite solution: {x}.")
    slack = a @ x - lba
    return PCCASolution(ego=x[:d].copy(), shares=x[d:].reshape(m, d).copy(),
                        success=bool(stats.get("success", False)), slack=slack,
                        iterations=int(stats.get("iter_count", 0) or 0),
                        time=time.perf_counter() - t0)


class PCCAController:
    """The ego's PCCA decision maker, with :class:`PCPGPlanner`'s ``step`` interface.

    ``clipped`` selects the paper's bounded case (actions clipped to the box after the QP).
    """

    def __init__(self, config: PlannerConfig, *, clipped: bool = False,
                 model: Model = Model.PLANAR) -> None:
        self.config = config
        self.clipped = clipped
        self.model = model
        self.method = "pcca-clipped" if clipped else "pcca"
        self.gain_lat = lqr_gain(config.dt, config.pcca_q_pos, config.pcca_q_speed,
                                 config.pcca_r_accel)
        self.gain_lon = lqr_gain(config.dt, 0.0, config.pcca_q_speed, config.pcca_r_accel)
        self.lanes: dict[str, tuple[FloatArray, FloatArray]] = {}
        self._stamp: float | None = None
        self._velocities: dict[str, FloatArray] = {}
        self._shares: dict[str, FloatArray] = {}
        self._qps: QPCache = {}

    def reset(self) -> None:
        self.lanes.clear()
        self._stamp = None
        self._velocities = {}
        self._shares = {}

    def _lane(self, obs: Observation) -> tuple[FloatArray, FloatArray]:
        lane = self.lanes.get(obs.id)
        if lane is None:
            lane = self.lanes[obs.id] = first_lane(obs)
        return lane

    def _map(self, heading: FloatArray) -> FloatArray:
        return np.eye(2) if self.model is Model.PLANAR else heading.reshape(2, 1)

    def _velocity(self, obs: Observation, heading: FloatArray) -> FloatArray:
        v = np.asarray(obs.velocity, float)
        return float(v @ heading) * heading if self.model is Model.PATH else v

    def nominal(self, ego: Observation) -> FloatArray:
        """The LQR nominal action ``a_10`` (the ego's action components)."""
        point, u = self._lane(ego)
        v = self._velocity(ego, u)
        n = np.array([-u[1], u[0]])
        lon = -self.gain_lon[1] * (float(v @ u) - self.config.ego_desired_speed)
        if self.model is Model.PATH:
            return np.array([lon])
        lat = -(self.gain_lat[0] * float((ego.position - point) @ n)
                + self.gain_lat[1] * float(v @ n))
        out: FloatArray = lon * u + lat * n
        return out

    def step(self, stamp: float, ego: Observation, others: Sequence[Observation],
             *, deadline: float | None = None) -> Decision:
        """One tick of eq. 38."""
        t0 = time.perf_counter()
        cfg = self.config
        d = self.model.dim
        _, u_ego = self._lane(ego)
        v_ego = self._velocity(ego, u_ego)
        elapsed = None if self._stamp is None else stamp - self._stamp
        fresh = elapsed is not None and 0.0 < elapsed <= 3.0 * cfg.dt + 1e-9
        b = np.zeros(len(others))
        c = np.zeros((len(others), 2))
        omega_w = np.zeros((len(others), 2))
        maps, omegas, vels, headings = [], [], [], []
        for j, o in enumerate(others):
            _, u_j = self._lane(o)
            v_j = self._velocity(o, u_j)
            mj = self._map(u_j)
            w = np.zeros(d)
            if elapsed is not None and fresh and o.id in self._velocities \
                    and o.id in self._shares:
                acc = observed_actions(self._velocities[o.id], v_j, float(elapsed))
                act = acc if d == 2 else np.array([acc @ u_j])
                w = act - self._shares[o.id]
            b[j], c[j] = cbf_terms(ego.position, v_ego, o.position, v_j, l0=cfg.pcca_l0,
                                   l1=cfg.pcca_l1, safe_distance=cfg.safe_distance)
            omega_w[j] = mj @ w
            maps.append(mj)
            omegas.append(w)
            vels.append(v_j)
            headings.append(u_j)
        a10 = self.nominal(ego)
        fallback = ""
        try:
            sol = solve_pcca_qp(a10, self._map(u_ego), maps, b, c, omega_w,
                                plugin=cfg.pcca_qp_solver, cache=self._qps)
            action = sol.ego
        except Exception as exc:  # the stated safe command: brake along the lane
            fallback = f"PCCA QP failed: {type(exc).__name__}: {exc}"
            sol = None
            speed = float(v_ego @ u_ego)
            brake = -min(cfg.accel_max, max(0.0, speed) / cfg.dt)
            action = brake * u_ego if d == 2 else np.array([brake])
        if self.clipped:
            action = np.clip(action, -cfg.accel_max, cfg.accel_max)
        shares = sol.shares if sol is not None else np.zeros((len(others), d))
        self._stamp = stamp
        self._velocities = {o.id: vel.copy() for o, vel in zip(others, vels)}
        self._shares = {o.id: shares[j].copy() for j, o in enumerate(others)}

        # predictions for plots and prediction-error metrics: the QP's shares (predicted)
        # and the shares plus the deviation (corrected), constant over the horizon
        states = [AgentState(id=ego.id, position=ego.position, velocity=v_ego,
                             heading=u_ego, model=self.model)]
        states += [AgentState(id=o.id, position=o.position, velocity=vel, heading=h,
                              model=self.model) for o, vel, h in zip(others, vels, headings)]
        costs = [CostParams.typical(cfg, theta=1.0, desired_speed=cfg.ego_desired_speed)
                 for _ in states]
        game = Game.build(states, costs, cfg)
        ids = tuple(s.id for s in states)
        pred = self._prediction(game, ids, [action, *list(shares)])
        corr = self._prediction(game, ids, [action] + [s + w for s, w in zip(shares, omegas)])
        dist = [float(np.linalg.norm(ego.position - o.position)) for o in others]
        elapsed_s = time.perf_counter() - t0
        diag = Diagnostics(
            predictor_time=elapsed_s, players=len(states),
            iterations=sol.iterations if sol is not None else 0,
            converged=bool(sol is not None and sol.success),
            omega_norm=max((float(np.linalg.norm(w)) for w in omegas), default=0.0),
            safe=bool(sol is not None and sol.success),
            margin=(min(dist) - cfg.safe_distance) if dist else math.inf,
            fallback=fallback)
        return Decision(stamp=stamp, command=pred.accelerations[0].copy(),
                        ego_action=np.asarray(action, float), prediction=pred,
                        corrected=corr, diagnostics=diag)

    @staticmethod
    def _prediction(game: Game, ids: tuple[str, ...], actions: list[FloatArray]) -> Prediction:
        joint = np.concatenate([np.asarray(a, float).reshape(-1) for a in actions])
        pos, vel = game.rollout(joint)
        acc = game.world_accel(joint)[0]
        return Prediction(ids=ids, actions={k: np.asarray(a, float).reshape(-1).copy()
                                            for k, a in zip(ids, actions)},
                          positions=pos[0], velocities=vel[0], accelerations=acc)
