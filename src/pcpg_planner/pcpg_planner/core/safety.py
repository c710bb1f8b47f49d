"""Section V: the error bound of Theorem 2, the reachable sets of eq. 21, and a runtime
monitor of the bound.

Theorem 2 (with the index of eq. 19; DESIGN.md section 7 notes the typo in eq. 20): the
prediction error of step ``tau`` of a horizon planned at ``t`` satisfies
``|e(tau)| <= C (tau - t + 1) dt`` with ``C = K1 + K2``. Per other agent we use the
Euclidean norm of that agent's action error (a ball of that radius).

With constant-action strategies, an error sequence ``e_m`` (m = 0..T-1) moves a predicted
position at step ``k`` by ``dt^2 sum_{m<k} (k - 1 - m) e_m`` (eq. 33), so the set of
positions the agent can reach is a ball around the corrected prediction of radius
``r_k = dt^2 sum_{m<k} (k - 1 - m) min(C (m + 1) dt, e_max)``, where ``e_max`` is the
largest error the action box still allows (the paper's "limit the maximum acceleration to
further narrow the error bounds"). ``r_1 = 0``: the next position does not depend on the
action.

**The 'jerk' sets** (``PlannerConfig.reach_set``). Theorem 2's proof bounds
``e(tau) = (a*(tau) - a*(t-1)) - (a+(tau) - a+(t-1))`` by the triangle inequality, K1 for
the first difference and K2 for the second. With constant-action strategies the second is
``a+(t) - a+(t-1)``, known at t, so the set of eq. 21 can rest on eq. 19 (K1) alone: each
action ``a*(tau)`` is within ``K1 (m + 1) dt`` of the last observed ``a*(t-1)`` (m = tau -
t) and in the action box. Around the corrected prediction that is, per step, the ball of
radius ``K1 (m + 1) dt + |a*(t-1) - a_hat|`` and, per axis, the interval ``[max(-A,
a*_x(t-1) - K1 (m + 1) dt), min(A, a*_x(t-1) + K1 (m + 1) dt)] - a_hat_x``. The positions
then lie within ``r_k = dt^2 sum_{m<k} (k - 1 - m) e_m`` of the prediction with ``e_m``
the lesser of the ball's radius and the norm of the intervals' largest ends
(:func:`jerk_reach`); a path agent's set is the segment of that half-length along its path.
The premise is eq. 19 on observed actions, which :class:`BoundMonitor` checks beside C.

**Hard braking** (``PlannerConfig.hard_brake`` = b > 0). A car ahead may brake harder and
faster than the jerk bound allows (6 m/s^2 within 0.5 s). The ego then assumes of every
other car that, at any instant, it either stays in its Theorem 2 set or brakes at up to b
along its direction of travel (until it stands still), and:

* each other's reachable set at step k is widened to a capsule that also holds the point
  where braking at b from now puts it (:func:`braking_capsules`; the capsule is convex,
  so it holds every point between, where a later start of braking puts it);
* for every car ahead of the ego in its way and driving its way, the ego's action must
  leave room to stop behind it: holding the action for one step (its reaction time: it
  replans every tick) and braking at ``accel_max`` from then on, the ego stops at least
  the spacing behind where that car stops braking at b from now (:func:`stopping_distance`;
  RSS's longitudinal rule with a response time of one step). An action that keeps this
  leaves the next tick an action that keeps it (brake at ``accel_max``: the car ahead can
  only be farther than it was assumed), and while both brake their gap is least at a
  start or at the ego's stop, so a safe strategy keeps existing. The spacing is the
  centre distance at which the cars' nearest cover circles (or the point model's
  ``d_safe``) are as far apart as the corrector's constraints ask.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from .game import FloatArray

__all__ = ["BoundMonitor", "braking_capsules", "jerk_reach", "max_box_error", "reach_radii",
           "stopping_distance"]


def reach_radii(bound: float | FloatArray, dt: float, steps: int,
                e_max: float | FloatArray = np.inf) -> FloatArray:
    """Radii ``r_k`` (k = 1..T) of the reachable-position balls around a prediction [m].

    ``e_max`` and ``bound`` may be arrays of M values (one per agent): the result is then
    ``(M, T)``. A ``bound`` of ``inf`` leaves the box's ``e_max`` alone (an agent whose
    deviation was not observed: Theorem 2 says nothing of it).
    ``r_k = dt^2 sum_{m<k} (k - 1 - m) e_m`` is one product with a cached ``(T, T)``
    weight matrix (tests/core/test_corrector_safety.py checks it against the sum)."""
    e_max_arr = np.asarray(e_max, dtype=float)
    bound_arr = np.asarray(bound, dtype=float)
    e = np.minimum(bound_arr[..., None] * dt * np.arange(1, steps + 1),
                   e_max_arr[..., None])  # e_m
    out: FloatArray = dt * dt * (e @ _reach_weights(steps).T)
    return out


def jerk_reach(last: FloatArray, corrected: FloatArray, lower: FloatArray,
               upper: FloatArray, bound: float, dt: float, steps: int) -> FloatArray:
    """Radii ``r_k`` (k = 1..T) of one agent's reachable positions around its corrected
    prediction under eq. 19 alone (the module's 'jerk' sets) [m].

    ``last`` is its observed action ``a*(t-1)``, ``corrected`` the ``a_hat`` its
    prediction holds, ``lower``/``upper`` the action box, ``bound`` K1: the action of
    step m is in the box and within ``bound (m + 1) dt`` of ``last``. Its error from
    ``corrected`` is then at most ``bound (m + 1) dt + |last - corrected|`` and, axis by
    axis, at most the farther end of the box-clipped interval; ``e_m`` is the lesser of
    the two, and ``r_k = dt^2 sum_{m<k} (k - 1 - m) e_m`` as in :func:`reach_radii`."""
    o = np.asarray(last, float).reshape(-1, 1)
    c = np.asarray(corrected, float).reshape(-1, 1)
    lo = np.asarray(lower, float).reshape(-1, 1)
    hi = np.asarray(upper, float).reshape(-1, 1)
    reach = bound * dt * np.arange(1, steps + 1)[None, :]  # (1, T)
    low = np.maximum(lo, o - reach) - c  # (dim, T): the interval of e_m, axis by axis
    high = np.minimum(hi, o + reach) - c
    ends = np.hypot.reduce(np.maximum(np.abs(low), np.abs(high)), axis=0)  # (T,)
    e = np.minimum(reach[0] + float(np.sqrt(((o - c) ** 2).sum())), ends)
    out: FloatArray = dt * dt * (_reach_weights(steps) @ e)
    return out


@functools.lru_cache(maxsize=32)
def _reach_weights(steps: int) -> FloatArray:
    """``W[k-1, m] = k - 1 - m`` for ``m < k`` (else 0), k = 1..T (read-only)."""
    k = np.arange(1, steps + 1)[:, None]
    m = np.arange(steps)[None, :]
    w = np.where(m < k, (k - 1 - m).astype(float), 0.0)
    w.setflags(write=False)
    return w


def stopping_distance(speed: FloatArray, brake: float, dt: float) -> FloatArray:
    """An upper bound of the distance a car at ``speed`` covers braking at ``brake`` in
    eq. 33's steps until it stands still [m]: ``dt sum_m max(v - m dt b, 0)``, which is
    ``v^2 / (2 b) + v dt / 2 + b dt^2 f (1 - f) / 2`` (``f`` the fractional part of
    ``v / (b dt)``), so at most ``v^2 / (2 b) + v dt / 2 + b dt^2 / 8`` (smooth in ``v``).
    A speed of 0 or less gives 0."""
    v = np.maximum(np.asarray(speed, float), 0.0)
    out: FloatArray = np.where(v > 0.0, v * v / (2.0 * brake) + 0.5 * v * dt
                               + brake * dt * dt / 8.0, 0.0)
    return out


def braking_capsules(start: FloatArray, velocity: FloatArray, direction: FloatArray,
                     centres: FloatArray, radii: FloatArray, half_lengths: FloatArray,
                     brake: float, dt: float, *, floor: bool = False
                     ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """One other car's reachable capsules ``(T,)`` widened to hold where braking at
    ``brake`` from now puts it: returns new ``(centres (T, 2), radii, half_lengths)``
    with the axis ``direction`` (its unit direction of travel).

    The braking point of step k is ``start + d_k direction``, ``d_k`` eq. 33's distance
    at ``-brake`` down to a standstill, ``dt sum_{m<k} max(v - m dt b, 0)``. In
    the frame ``(direction, normal)`` at ``start``, the old capsule (segment at lateral
    ``l`` along ``[s - h, s + h]``, radius ``rho``; ``h = 0`` for a ball) and the braking
    point ``(d_k, 0)`` are both inside the capsule along ``[min(s - h, d_k), max(s + h,
    d_k)]`` at lateral ``l / 2`` with radius ``rho + |l| / 2``. The old capsules' axis
    must be ``direction`` where ``h > 0`` (a path car's path).

    ``floor`` (a path car: it moves along its path only, and never backs up): no car
    brakes harder than ``brake``, so the car is nowhere behind its braking point, and
    the capsule starts there, ``[d_k, max(s + h, d_k)]`` (a stopped car's set does not
    reach back behind it, as the symmetric Theorem 2 segment would)."""
    u = np.asarray(direction, float).reshape(2)
    n = np.array([-u[1], u[0]])
    steps = centres.shape[0]
    speed = max(float(np.asarray(velocity, float) @ u), 0.0)
    d = dt * np.cumsum(np.maximum(speed - np.arange(steps) * dt * brake, 0.0))
    rel = np.asarray(centres, float) - np.asarray(start, float)
    s_c, l_c = rel @ u, rel @ n
    lo = d if floor else np.minimum(s_c - half_lengths, d)
    hi = np.maximum(s_c + half_lengths, d)
    mid = 0.5 * (lo + hi)
    out_c = np.asarray(start, float) + mid[:, None] * u + (0.5 * l_c)[:, None] * n
    return out_c, np.asarray(radii, float) + 0.5 * np.abs(l_c), 0.5 * (hi - lo)


def max_box_error(action: FloatArray, lower: FloatArray, upper: FloatArray) -> float:
    """Largest Euclidean distance from ``action`` to any point of the box [m/s^2]."""
    far = np.maximum(np.abs(action - lower), np.abs(upper - action))
    return float(np.hypot.reduce(far)) if far.size > 1 else float(far[0])


@dataclasses.dataclass
class BoundMonitor:
    """Counts ticks where an observed prediction error broke the Theorem 2 bound.

    Only predictions the theorem speaks of are recorded: eq. 18's ``a+(t) + omega(t-1)``
    of an agent whose ``omega(t-1)`` was observed (its ``a*(t-1)`` and ``a+(t-1)`` known).
    An agent seen for the first time, or after a tick without a prediction, has no
    ``omega(t-1)``; its prediction is not a corrected one, and the corrector bounds its
    error by the action box instead (any action in the box is within ``e_max``).

    Each tick the corrector's corrected actions are recorded (:meth:`record`); when the
    agent's actual action of the previous step is observed (:meth:`check`), it is compared
    with every still-live prediction of that step: the one made ``s`` ticks earlier must be
    within ``C s dt``. The largest ratio ``|e| / (s dt)`` seen is the empirical C.

    With ``jerk`` (K1, the premise of the 'jerk' sets) each record also holds the
    agents' observed ``a*(t-1)`` of that tick (``observed``), and the check also asks eq.
    19 of the actual action: within ``K1 s dt`` of it. A tick breaks the bound when either
    check fails.
    """

    bound: float
    dt: float
    steps: int
    jerk: float | None = None
    ticks: int = 0
    violations: int = 0
    max_ratio: float = 0.0
    max_error: float = 0.0
    _history: list[tuple[int, dict[str, FloatArray]]] = dataclasses.field(default_factory=list)
    _observed: list[tuple[int, dict[str, FloatArray]]] = dataclasses.field(
        default_factory=list)

    def record(self, tick: int, actions: dict[str, FloatArray],
               observed: dict[str, FloatArray] | None = None) -> None:
        self._history.append((tick, {k: np.asarray(v, float) for k, v in actions.items()}))
        self._history = [(t, a) for t, a in self._history if tick - t < self.steps]
        if self.jerk is not None:
            self._observed.append((tick, {k: np.asarray(v, float) for k, v in
                                          (observed or {}).items()}))
            self._observed = [(t, a) for t, a in self._observed if tick - t < self.steps]

    def check(self, tick: int, actual: dict[str, FloatArray]) -> bool:
        """Check the actions of step ``tick - 1``; returns whether the bound held."""
        held = True
        seen = False
        for made, preds in self._history:
            s = tick - made  # the prediction made at `made` covered step tick-1 as its s-th
            if s < 1 or s > self.steps:
                continue
            for aid, act in actual.items():
                if aid not in preds or preds[aid].shape != np.shape(act):
                    continue  # not predicted then, or its model has changed since
                seen = True
                diff = np.asarray(act, dtype=float) - preds[aid]
                err = math.sqrt(float(diff.dot(diff)))  # np.linalg.norm's own formula
                self.max_error = max(self.max_error, err)
                ratio = err / (s * self.dt)
                self.max_ratio = max(self.max_ratio, ratio)
                if err > self.bound * s * self.dt + 1e-9:
                    held = False
        if self.jerk is not None:
            held = self._check_jerk(tick, actual) and held
        if seen:
            self.ticks += 1
            if not held:
                self.violations += 1
        return held

    def _check_jerk(self, tick: int, actual: dict[str, FloatArray]) -> bool:
        """Eq. 19 for the 'jerk' sets: the action of step ``tick - 1`` within ``K1 s dt``
        of the ``a*(made - 1)`` observed ``s = tick - made`` ticks earlier."""
        assert self.jerk is not None
        held = True
        for made, obs in self._observed:
            s = tick - made
            if s < 1 or s > self.steps:
                continue
            for aid, act in actual.items():
                if aid in obs and obs[aid].shape == np.shape(act):
                    diff = np.asarray(act, dtype=float) - obs[aid]
                    if math.sqrt(float(diff.dot(diff))) > self.jerk * s * self.dt + 1e-9:
                        held = False
        return held
