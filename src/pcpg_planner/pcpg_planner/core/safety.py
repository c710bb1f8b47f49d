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
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from .game import FloatArray

__all__ = ["BoundMonitor", "max_box_error", "reach_radii"]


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


@functools.lru_cache(maxsize=32)
def _reach_weights(steps: int) -> FloatArray:
    """``W[k-1, m] = k - 1 - m`` for ``m < k`` (else 0), k = 1..T (read-only)."""
    k = np.arange(1, steps + 1)[:, None]
    m = np.arange(steps)[None, :]
    w = np.where(m < k, (k - 1 - m).astype(float), 0.0)
    w.setflags(write=False)
    return w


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
    """

    bound: float
    dt: float
    steps: int
    ticks: int = 0
    violations: int = 0
    max_ratio: float = 0.0
    max_error: float = 0.0
    _history: list[tuple[int, dict[str, FloatArray]]] = dataclasses.field(default_factory=list)

    def record(self, tick: int, actions: dict[str, FloatArray]) -> None:
        self._history.append((tick, {k: np.asarray(v, float) for k, v in actions.items()}))
        self._history = [(t, a) for t, a in self._history if tick - t < self.steps]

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
        if seen:
            self.ticks += 1
            if not held:
                self.violations += 1
        return held
