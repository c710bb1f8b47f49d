"""Assemble the per-tick :class:`~pcpg_msgs_py.types.Snapshot` from the two odometry topics.

The sim publishes, per tick t, one ``ego/odom`` message and one ``agents/odom`` message
per surrounding agent, all stamped t. Each topic arrives in order, but the two topics may
interleave arbitrarily. ROS-free: feed it :class:`Observation` values.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable

from .stamps import ns_to_seconds, seconds_to_ns
from .types import Observation, Snapshot
from .validate import DropCounter, check_observation

__all__ = ["SnapshotAssembler"]


@dataclasses.dataclass
class _Pending:
    ego: Observation | None = None
    agents: dict[str, Observation] = dataclasses.field(default_factory=dict)
    agents_done: bool = False  # an agent message with a newer stamp has arrived


class SnapshotAssembler:
    """Group observations by stamp into snapshots.

    Rule: the snapshot for stamp t is *complete* once the ego for t has arrived and one of
    these holds: (a) an agent observation with a stamp newer than t has arrived (the
    agents topic is ordered, so t's agents are all in); (b) the agents of t include every
    *expected* id; (c) ``flush(t)`` (or a flush of a later stamp) is called. The expected
    ids are the agents of the previous emitted snapshot (or ``expected_ids`` before the
    first one; None: unknown, wait for (a) or (c)). So agents that leave are left out (at
    the cost of waiting for (a) or (c)), and new ids join: one that arrives after its
    snapshot went out by rule (b) is dropped as ``stale_stamp`` and expected from the next
    tick on (so is one that comes late for an older snapshot, after a newer one went out:
    the agents topic can fall behind the ego's when a node is busy).

    Snapshots come out in increasing stamp order. Emitting t (or flushing t) first emits
    every older pending stamp that has its ego, as it is, and drops those without one
    (``missing_ego``, one count per agent observation lost; the stamps and agents of such
    ticks are kept for :meth:`pop_missing_ego`, so a node can still answer them). Stamps
    are compared in integer nanoseconds, and every emitted observation carries its
    snapshot's stamp exactly.

    Dropped inputs are counted in :attr:`drops` by reason: the codes of
    :func:`~pcpg_msgs_py.validate.check_observation`; ``stale_stamp`` for stamps not newer
    than the last emitted or flushed one; ``duplicate_id`` for a repeated id (or ego) within
    one stamp, of which the last is kept (an agent with the ego's id is dropped the same
    way); ``missing_ego``; ``too_many_pending`` when more than ``max_pending`` stamps wait.
    The output depends only on the order of the calls.
    """

    def __init__(
        self,
        *,
        expected_ids: Iterable[str] | None = None,
        known_frames: Iterable[str] = ("map", "odom", ""),
        max_abs_position: float = 1e5,
        max_speed: float = 100.0,
        max_pending: int = 32,
    ) -> None:
        self.drops = DropCounter()
        self._expected = None if expected_ids is None else frozenset(expected_ids)
        self._initial_expected = self._expected
        self._frames = tuple(known_frames)
        self._max_abs_position = max_abs_position
        self._max_speed = max_speed
        self._max_pending = max_pending
        self._pending: dict[int, _Pending] = {}
        self._watermark: int | None = None  # ns of the newest stamp emitted or flushed
        self._ready: list[Snapshot] = []
        self._lost: list[Snapshot] = []  # ticks dropped for missing_ego, ego None

    def reset(self) -> None:
        """Forget every pending tick, the stamps emitted and the expected ids (a clock
        jump: stamps start again in another timeline); the drop counts stay."""
        self._expected = self._initial_expected
        self._pending.clear()
        self._watermark = None
        self._ready.clear()
        self._lost.clear()

    @property
    def expected_ids(self) -> frozenset[str] | None:
        """Agent ids that make the next snapshot complete by rule (b)."""
        return self._expected

    def waiting(self) -> float | None:
        """Stamp of the oldest snapshot that has its ego but is not complete yet, if any.

        A node can ``flush`` it after a short grace time, e.g. when an agent has left and
        no newer tick will come before the command (lockstep).
        """
        for ns in sorted(self._pending):
            if self._pending[ns].ego is not None:
                return ns_to_seconds(ns)
        return None

    def waiting_for_ego(self) -> float | None:
        """Stamp of the oldest pending tick that has agents but no ego yet, if any (a
        node can ``flush`` it once the ego is overdue: it is then dropped as
        ``missing_ego`` and comes out of :meth:`pop_missing_ego`)."""
        for ns in sorted(self._pending):
            if self._pending[ns].ego is None:
                return ns_to_seconds(ns)
        return None

    def pop_missing_ego(self) -> list[Snapshot]:
        """The ticks dropped for ``missing_ego`` since the last call, oldest first, as
        snapshots with ``ego`` None and the (checked) agents that came for them."""
        lost, self._lost = self._lost, []
        return lost

    def add_ego(self, obs: Observation) -> str | None:
        """Feed one ``ego/odom`` observation; return the drop reason, or None if kept."""
        ns, reason = self._check(obs)
        if ns is None:
            return reason
        pending = self._slot(ns)
        if pending.ego is not None:
            self.drops.add("duplicate_id")
        pending.ego = obs
        self._update()
        return None

    def add_agent(self, obs: Observation) -> str | None:
        """Feed one ``agents/odom`` observation; return the drop reason, or None if kept."""
        ns, reason = self._check(obs)
        if ns is None:
            # an id that came after its snapshot went out (it joined, or its topic fell
            # behind the ego's under load: then the ego's snapshots must wait for it
            # again, or they would go out without it for ever)
            if reason == "stale_stamp" and self._expected is not None \
                    and obs.agent_id.strip() and obs.agent_id not in self._expected:
                self._expected = self._expected | {obs.agent_id}
            return reason
        for older, pending in self._pending.items():
            if older < ns:
                pending.agents_done = True
        pending = self._slot(ns)
        if obs.agent_id in pending.agents:
            self.drops.add("duplicate_id")
        pending.agents[obs.agent_id] = obs
        self._update()
        return None

    def flush(self, stamp: float) -> None:
        """Declare every stamp up to ``stamp`` [s] done: emit or drop what waits for it."""
        self._flush(seconds_to_ns(stamp))
        self._update()

    def pop_ready(self) -> list[Snapshot]:
        """Return the completed snapshots (oldest first) and forget them."""
        ready, self._ready = self._ready, []
        return ready

    def _check(self, obs: Observation) -> tuple[int | None, str | None]:
        reason = check_observation(
            obs,
            last_stamp=None,
            known_frames=self._frames,
            max_abs_position=self._max_abs_position,
            max_speed=self._max_speed,
        )
        if reason is None:
            ns = seconds_to_ns(obs.stamp)
            if self._watermark is None or ns > self._watermark:
                return ns, None
            reason = "stale_stamp"
        self.drops.add(reason)
        return None, reason

    def _slot(self, ns: int) -> _Pending:
        if ns not in self._pending and len(self._pending) >= self._max_pending:
            oldest = min(self._pending)
            lost = self._pending.pop(oldest)
            self.drops.add("too_many_pending", len(lost.agents) + (lost.ego is not None))
            self._watermark = oldest if self._watermark is None else max(self._watermark, oldest)
        return self._pending.setdefault(ns, _Pending())

    def _complete(self, pending: _Pending) -> bool:
        if pending.ego is None:
            return False
        if pending.agents_done:
            return True
        return self._expected is not None and self._expected.issubset(pending.agents)

    def _update(self) -> None:
        while True:
            done = [ns for ns, pending in self._pending.items() if self._complete(pending)]
            if not done:
                return
            self._flush(max(done))

    def _flush(self, upto: int) -> None:
        for ns in sorted(n for n in self._pending if n <= upto):
            pending = self._pending.pop(ns)
            if pending.ego is None:
                self.drops.add("missing_ego", len(pending.agents))
                stamp = ns_to_seconds(ns)
                self._lost.append(Snapshot(stamp, None, tuple(
                    dataclasses.replace(a, stamp=stamp) for a in pending.agents.values())))
                del self._lost[:-self._max_pending]  # bounded if no one pops them
            else:
                self._emit(ns, pending.ego, pending.agents)
        self._watermark = upto if self._watermark is None else max(self._watermark, upto)

    def _emit(self, ns: int, ego: Observation, agents: dict[str, Observation]) -> None:
        stamp = ns_to_seconds(ns)
        if agents.pop(ego.agent_id, None) is not None:
            self.drops.add("duplicate_id")
        others = tuple(dataclasses.replace(a, stamp=stamp) for a in agents.values())
        self._ready.append(Snapshot(stamp, dataclasses.replace(ego, stamp=stamp), others))
        self._expected = frozenset(agents)
