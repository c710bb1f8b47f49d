"""Structural constants of games, shared by every game of a size: the pair and
other-agent index tables, the rollout's step coefficients, and the per-planner cache of
recently used games' constants (:attr:`~.game.Game._shared`). Every array is read-only."""

from __future__ import annotations

import collections
import functools
import threading
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

__all__ = ["ConstantsCache", "others", "pairs", "readonly", "steps"]

FloatArray = NDArray[np.float64]
_T = TypeVar("_T")


@functools.lru_cache(maxsize=64)
def steps(count: int, dt: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``k``, ``c_k = dt^2 k (k - 1) / 2`` and ``e_k = k dt`` for k = 1..count."""
    k = np.arange(1, count + 1, dtype=float)
    out = (k, dt * dt * k * (k - 1) / 2, k * dt)
    for arr in out:
        arr.setflags(write=False)
    return out


class ConstantsCache:
    """The shared constants of recently used games (see :attr:`.game.Game._shared`), most
    recent last, at most ``size`` of them; owned by a planner and passed to the games it
    builds. Thread-safe."""

    def __init__(self, size: int = 16) -> None:
        self.size = size
        self._items: collections.OrderedDict[tuple[object, ...], dict[str, object]] = \
            collections.OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: tuple[object, ...]) -> dict[str, object]:
        """The (possibly empty, to be filled) constants of the games of ``key``."""
        with self._lock:
            c = self._items.get(key)
            if c is None:
                c = self._items[key] = {}
                while len(self._items) > self.size:
                    self._items.popitem(last=False)
            else:
                self._items.move_to_end(key)
            return c

    def __len__(self) -> int:
        return len(self._items)


def readonly(consts: _T) -> _T:
    """``consts`` (a tuple of arrays and values) with every array made read-only."""
    for arr in consts:  # type: ignore[attr-defined]
        if isinstance(arr, np.ndarray):
            arr.setflags(write=False)
    return consts


@functools.lru_cache(maxsize=64)
def others(n: int) -> NDArray[np.intp]:
    """``(N, N-1)``: row ``i`` lists the agents other than ``i`` (structural, cached)."""
    out = np.array([[j for j in range(n) if j != i] for i in range(n)], dtype=np.intp)
    out = out.reshape(n, max(n - 1, 0))
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=64)
def pairs(n: int) -> tuple[NDArray[np.intp], NDArray[np.intp], FloatArray]:
    """Pairs ``i < j`` of ``n`` agents and the ``(2N, 2P)`` map from flat world
    accelerations to the pairs' relative accelerations (structural, cached per ``n``)."""
    pi, pj = np.triu_indices(n, 1)
    full = np.zeros((n, 2, pi.size, 2))
    q = np.arange(pi.size)
    for d in range(2):
        full[pi, d, q, d] = 1.0
        full[pj, d, q, d] = -1.0
    diff: FloatArray = full.reshape(2 * n, 2 * pi.size)
    for arr in (pi, pj, diff):
        arr.setflags(write=False)
    return pi, pj, diff
