"""The corrector's per-tick bookkeeping, ROS-free: pairing each tick's snapshot with its
prediction by stamp (:class:`TickPairing`, the lockstep trigger), which predictions to
answer and when to brake without one (:class:`RatePairing`, the rate trigger), and the
ego state of a tick whose ``ego/odom`` never came (:func:`dead_reckon`).

Time is passed in (``now``, any monotonic clock in seconds), so the rules are tested
without a node or a clock.
"""

from __future__ import annotations

import dataclasses
from typing import Generic, TypeVar

import numpy as np

from .types import Observation

__all__ = ["OVERDUE_PERIODS", "RatePairing", "TickPairing", "dead_reckon"]

S = TypeVar("S")
P = TypeVar("P")
T = TypeVar("T")


def _keep(table: dict[int, T], ns: int, item: T, most: int) -> None:
    table[ns] = item
    for old in sorted(table)[:-most]:
        del table[old]


class TickPairing(Generic[S, P]):
    """Pairs each tick's snapshot (``S``) with its prediction (``P``) by stamp [ns].

    Each waits until its partner comes (at most ``max_pending`` of each; the newest are
    kept). A tick is *answered* either with its pair (:meth:`take`) or without one
    (:meth:`close`: the caller answers it with a fallback). Answering tick t skips every
    older tick still waiting: its partner never came and a newer tick is answered; each
    waiting snapshot or prediction of those ticks counts once in :attr:`skipped`. An item
    for a tick at or before the last one answered is ignored (a repeat, or the late
    partner of a tick already answered or skipped).
    """

    def __init__(self, *, max_pending: int = 32) -> None:
        self.max_pending = max_pending
        self.snapshots: dict[int, S] = {}
        self.predictions: dict[int, P] = {}
        self._arrived: dict[int, float] = {}  # ns -> when its snapshot came
        self.last: int | None = None  #: ns of the last tick answered
        self.skipped = 0  #: waiting snapshots and predictions of ticks skipped so far

    def done(self, ns: int) -> bool:
        """Whether the tick ``ns`` is answered or skipped already."""
        return self.last is not None and ns <= self.last

    def add_snapshot(self, ns: int, snapshot: S, now: float) -> bool:
        """Keep the complete snapshot of tick ``ns`` that came at ``now`` [s]; False if the
        tick is done (ignored)."""
        if self.done(ns):
            return False
        self._arrived.setdefault(ns, now)
        _keep(self.snapshots, ns, snapshot, self.max_pending)
        return True

    def add_prediction(self, ns: int, prediction: P) -> bool:
        """Keep the prediction of tick ``ns``; False if the tick is done (ignored)."""
        if self.done(ns):
            return False
        _keep(self.predictions, ns, prediction, self.max_pending)
        return True

    def complete(self) -> list[int]:
        """The ticks that have both their snapshot and their prediction, oldest first."""
        return sorted(set(self.snapshots) & set(self.predictions))

    def take(self, ns: int) -> tuple[S, P, list[int]]:
        """Answer tick ``ns`` with its pair: (snapshot, prediction, stamps of the ticks
        skipped by it)."""
        snapshot, prediction = self.snapshots[ns], self.predictions[ns]
        return snapshot, prediction, self.close(ns)

    def close(self, ns: int) -> list[int]:
        """Answer tick ``ns`` (with or without its pair); return the stamps [ns] of the
        waiting items of older ticks it skips (one entry per item, oldest first)."""
        skipped = sorted(k for table in (self.snapshots, self.predictions)
                         for k in table if k < ns)
        for table in (self.snapshots, self.predictions, self._arrived):
            for k in [k for k in table if k <= ns]:
                del table[k]
        self.skipped += len(skipped)
        self.last = ns
        return skipped

    def overdue(self, now: float, timeout: float) -> int | None:
        """The oldest waiting snapshot's tick if its prediction has not come within
        ``timeout`` [s] of it (None: none is overdue)."""
        if not self.snapshots:
            return None
        ns = min(self.snapshots)
        if ns not in self.predictions and now - self._arrived.get(ns, now) >= timeout:
            return ns
        return None


OVERDUE_PERIODS = 1.5
"""Periods without a prediction after which the rate-mode corrector brakes: one period,
plus half of one for the predictor's solve and the transport's jitter."""


class RatePairing:
    """The rate-mode corrector's rules (times [s] on the node's clock, passed in).

    A prediction stamped ``t`` is answered when it arrives, for ``t`` (the corrector's
    state at ``t`` comes from its own track buffer, by the rule the predictor used), unless
    :meth:`accept` gives a reason: ``stale_prediction`` (not newer than the last one
    answered), ``prediction_before_reset`` (stamped before the last clock reset: the old
    timeline of a forward jump) or ``future_prediction`` (stamped more than a period after
    ``now``: the old timeline of a backward jump, or another clock). The node's own timer
    brakes (:meth:`overdue`) while no prediction has been accepted for
    :data:`OVERDUE_PERIODS` periods since the last one or the start: :meth:`reset` at a
    time > 0, :meth:`hold` (nothing to command yet) or else the first :meth:`overdue`
    (a clock that had no time yet, 0 before the first ``/clock``, starts nothing).
    """

    def __init__(self, period: float) -> None:
        self.period = float(period)
        self._heard: float | None = None  # when the last prediction was accepted, or reset
        self._floor: float | None = None  # the last reset's time
        self._last: int | None = None  # ns of the last prediction accepted

    def reset(self, now: float) -> None:
        """Start (or start again after a clock jump) at ``now`` (<= 0: no time yet)."""
        self._heard = self._floor = now if now > 0.0 else None
        self._last = None

    def hold(self, now: float) -> None:
        """Nothing to command yet (no ego since the start): the overdue clock starts
        again at ``now``."""
        self._heard = now
        if self._floor is None:
            self._floor = now

    def accept(self, stamp_ns: int, now: float) -> str | None:
        """Whether to answer the prediction stamped ``stamp_ns`` arriving at ``now``:
        None (and it counts as heard) or the reason to ignore it."""
        stamp = stamp_ns * 1e-9
        if self._last is not None and stamp_ns <= self._last:
            return "stale_prediction"
        if self._floor is not None and stamp < self._floor:
            return "prediction_before_reset"
        if stamp > now + self.period:
            return "future_prediction"
        self._last, self._heard = stamp_ns, now
        return None

    def overdue(self, now: float) -> bool:
        """Whether no prediction has come for :data:`OVERDUE_PERIODS` periods (the first
        call without a start starts the clock at ``now``: False)."""
        if self._heard is None:
            self._heard = now
            if self._floor is None:
                self._floor = now
        return now - self._heard > OVERDUE_PERIODS * self.period


def dead_reckon(ego: Observation, command: tuple[float, float], stamp: float) -> Observation:
    """The ego at ``stamp`` [s], moved on from ``ego`` (at ``ego.stamp``) under the
    constant world acceleration ``command`` [m/s^2]: velocity ``v + a t`` and position by
    the trapezoid rule, except that a speed the command would reverse stops at 0 (a
    brake stops a car; it does not drive it backwards), after travelling ``|v|^2 / (2|a|)``
    along ``v``. Heading, size and frame stay."""
    v0 = np.array(ego.velocity, float)
    p0 = np.array(ego.position, float)
    a = np.array(command, float)
    gap = stamp - ego.stamp
    velocity = v0 + a * gap
    if float(velocity @ v0) < 0.0:
        velocity = np.zeros(2)
        gap_stop = float(np.linalg.norm(v0)) / max(float(np.linalg.norm(a)), 1e-9)
        position = p0 + 0.5 * v0 * gap_stop
    else:
        position = p0 + 0.5 * (v0 + velocity) * gap
    return dataclasses.replace(ego, stamp=stamp, position=(float(position[0]),
                                                           float(position[1])),
                               velocity=(float(velocity[0]), float(velocity[1])))
