"""Asynchronous odometry -> the state at a decision time, ROS-free (the ``rate`` trigger).

A feed from a real stack is not the sim's lockstep: the ego's localisation comes at one
rate (50 Hz), a tracker's agents at another (10 Hz), each message with its own stamp, and
a track may vanish for a while. :class:`TrackBuffer` keeps each agent's (and the ego's)
recent samples with their own stamps, and :meth:`TrackBuffer.snapshot_at` gives the
state at a decision time ``t`` of the caller's choosing (a node's timer, a replay's
decision period):

* **The samples used.** The ego's newest sample and each agent's newest sample, whatever
  their stamps (newer information is better information; a skew of tens of ms between
  the ego and the tracker is normal).
* **Extrapolation rule.** Each sample is moved to ``t`` at constant velocity:
  ``p(t) = p + v * g`` with ``g = clamp(t - stamp, -max_extrapolation,
  +max_extrapolation)``; velocity, yaw and size stay; the observation comes out stamped
  ``t``. The cap bounds the error an outdated velocity can make (``|dv| * cap``); a
  sample older than the cap but within ``track_timeout`` is placed where the cap puts
  it. A sample stamped after ``t`` (skew) moves back the same way.
* **Timeouts.** A track whose newest sample is more than ``track_timeout`` from ``t``
  (older, or newer: stamps of another timeline after a clock jump) is dropped at that
  call and forgotten, counted in :attr:`TrackBuffer.drops` once per track as
  ``track_timeout`` (older), ``future_stamp`` (newer) or, for the ego,
  ``ego_timeout``; the snapshot then has no ego (the caller brakes: there is no state
  to plan from). A later sample of that id starts a new track.
* **Eq. 16's observed actions.** The action the game compares with ``a+(t-1)`` is an
  acceleration held over one game step ``dt``. Each track's is read from its *own*
  stamps: with its newest sample n, the older sample m whose span ``s_n - s_m`` is
  closest to ``dt`` (ties: the longer span) among the spans in ``[dt / 2, 3 dt]``, gives
  ``(v_n - v_m) / (s_n - s_m)``: the velocity change over the true elapsed time, the mean
  acceleration over about one game step, whatever the feed's rate. No span in that range
  (a new track, one just restarted, one whose samples are further apart than three
  steps, the corrector's own ``is_fresh`` limit): no observed action (eq. 16's "first
  seen", omega 0).

Input checks are those of the lockstep assembler (:func:`~pcpg_msgs_py.validate.
check_observation`, counted by its codes), plus ``stale_stamp`` for a sample not newer
than its track's newest (out of order, a repeat) and ``duplicate_id`` for an agent with
the ego's id. A sample older than its track's newest by more than ``track_timeout`` is
not stale but a clock that jumped back: the track restarts from it (history dropped,
counted ``track_restarted``). Past ``max_tracks`` agent tracks, the one seen least
recently is forgotten (``too_many_tracks``). Memory is bounded: a track keeps its
samples of the last ``3 dt`` (at most ``history``).

Stable API (other tools feed logs through it): ``TrackBuffer(dt=..., track_timeout=...,
max_extrapolation=..., ...)``, :meth:`~TrackBuffer.add_ego`,
:meth:`~TrackBuffer.add_agent` (each returns the drop reason or None),
:meth:`~TrackBuffer.snapshot_at` -> :class:`TrackedSnapshot`, :meth:`~TrackBuffer.reset`,
:attr:`~TrackBuffer.drops`, :attr:`~TrackBuffer.latest_stamp`. The output depends only
on the order of the calls and their arguments.
"""

from __future__ import annotations

import collections
import dataclasses
from collections.abc import Collection, Iterable, Mapping

from .stamps import ns_to_seconds, seconds_to_ns
from .types import Observation, Snapshot
from .validate import DropCounter, check_observation

__all__ = ["TRACK_REASONS", "TrackBuffer", "TrackedSnapshot"]

TRACK_REASONS = ("track_timeout", "future_stamp", "ego_timeout", "track_restarted",
                 "too_many_tracks")
"""Drop codes of :class:`TrackBuffer` besides :func:`check_observation`'s,
``stale_stamp`` and ``duplicate_id``."""


@dataclasses.dataclass(frozen=True)
class TrackedSnapshot:
    """The state at one decision time, from each track's newest sample."""

    #: stamp ``t``; the ego (None: no current ego) and the current agents (sorted by id),
    #: each extrapolated to ``t`` and stamped ``t``
    snapshot: Snapshot
    #: eq. 16: the observed world acceleration [m/s^2] of each track that has one (the
    #: ego's too), from its own samples
    observed: Mapping[str, tuple[float, float]]
    #: ``t - stamp`` [s] of the sample each id's state comes from (negative: stamped
    #: after ``t``)
    ages: Mapping[str, float]
    #: ids whose tracks timed out at this call (ego included), sorted
    timed_out: tuple[str, ...] = ()


class _Track:
    """One id's recent samples, oldest first, keyed by their stamps [ns]."""

    __slots__ = ("samples",)

    def __init__(self, ns: int, obs: Observation) -> None:
        self.samples: collections.deque[tuple[int, Observation]] = collections.deque([(ns, obs)])

    @property
    def newest(self) -> tuple[int, Observation]:
        return self.samples[-1]


class TrackBuffer:
    """Each agent's and the ego's recent odometry -> :class:`TrackedSnapshot` at any ``t``.

    ``dt`` [s] is the game's step (eq. 16's span); ``track_timeout`` [s] the oldest (or
    newest) a track's newest sample may be at ``t``; ``max_extrapolation`` [s] the
    constant-velocity horizon's cap; ``history`` the samples a track keeps at most (its
    last ``3 dt`` otherwise); the other arguments are :func:`check_observation`'s. See
    the module text for every rule.
    """

    def __init__(self, *, dt: float, track_timeout: float = 1.0,
                 max_extrapolation: float = 0.5, history: int = 256, max_tracks: int = 256,
                 known_frames: Iterable[str] = ("map", "odom", ""),
                 max_abs_position: float = 1e5, max_speed: float = 100.0) -> None:
        if not dt > 0.0 or not track_timeout > 0.0 or not max_extrapolation >= 0.0:
            raise ValueError(f"TrackBuffer needs dt > 0, track_timeout > 0 and "
                             f"max_extrapolation >= 0; got {dt}, {track_timeout}, "
                             f"{max_extrapolation}.")
        self.dt = float(dt)
        self.track_timeout = float(track_timeout)
        self.max_extrapolation = float(max_extrapolation)
        self.history = max(2, int(history))
        self.max_tracks = max(1, int(max_tracks))
        self.drops = DropCounter()
        self._frames = tuple(known_frames)
        self._max_abs_position = max_abs_position
        self._max_speed = max_speed
        self._ego: _Track | None = None
        self._agents: dict[str, _Track] = {}
        self._latest: int | None = None

    @property
    def ego_id(self) -> str | None:
        """The id of the ego's current track (None: none)."""
        return None if self._ego is None else self._ego.newest[1].agent_id

    @property
    def latest_stamp(self) -> float | None:
        """The newest stamp [s] of any sample kept since the last :meth:`reset`."""
        return None if self._latest is None else ns_to_seconds(self._latest)

    @property
    def track_ids(self) -> tuple[str, ...]:
        """The agents that have a track (sorted; the ego's is not among them)."""
        return tuple(sorted(self._agents))

    def reset(self) -> None:
        """Forget every track (a clock jump: the samples belong to another timeline).
        The drop counts stay."""
        self._ego = None
        self._agents.clear()
        self._latest = None

    def add_ego(self, obs: Observation) -> str | None:
        """Keep one ``ego/odom`` sample; return the drop reason, or None if kept."""
        reason = self._check(obs)
        if reason is not None:
            return reason
        if self._ego is not None and self._ego.newest[1].agent_id != obs.agent_id:
            self._ego = None  # another ego id: its history is not this one's
        if self._agents.pop(obs.agent_id, None) is not None:
            self.drops.add("duplicate_id")  # an agent track with the ego's id
        self._ego, reason = self._append(self._ego, obs)
        return reason

    def add_agent(self, obs: Observation) -> str | None:
        """Keep one ``agents/odom`` sample; return the drop reason, or None if kept."""
        reason = self._check(obs)
        if reason is None and obs.agent_id == self.ego_id:
            reason = "duplicate_id"
            self.drops.add(reason)
        if reason is not None:
            return reason
        self._agents[obs.agent_id], reason = self._append(self._agents.get(obs.agent_id), obs)
        while len(self._agents) > self.max_tracks:
            gone = min(self._agents, key=lambda k: (self._agents[k].newest[0], k))
            del self._agents[gone]
            self.drops.add("too_many_tracks")
        return reason

    def snapshot_at(self, t: float, *, only: Collection[str] | None = None
                    ) -> TrackedSnapshot:
        """The state at decision time ``t`` [s] (see the module text for the rules);
        tracks out of ``track_timeout`` are dropped first (counted). ``only``: the agents
        to include (others are kept in the buffer, not in the snapshot); None: all."""
        now = seconds_to_ns(t)
        timed_out: list[str] = []
        if self._ego is not None and self._expired(self._ego, now, ego=True):
            timed_out.append(self._ego.newest[1].agent_id)
            self._ego = None
        for agent_id in sorted(self._agents):
            if self._expired(self._agents[agent_id], now, ego=False):
                timed_out.append(agent_id)
                del self._agents[agent_id]
        observed: dict[str, tuple[float, float]] = {}
        ages: dict[str, float] = {}

        def state(track: _Track) -> Observation:
            ns, obs = track.newest
            age = (now - ns) / 1e9
            ages[obs.agent_id] = age
            action = self._observed_action(track)
            if action is not None:
                observed[obs.agent_id] = action
            gap = min(max(age, -self.max_extrapolation), self.max_extrapolation)
            x, y = obs.position
            vx, vy = obs.velocity
            return dataclasses.replace(obs, stamp=ns_to_seconds(now),
                                       position=(x + vx * gap, y + vy * gap))

        ego = None if self._ego is None else state(self._ego)
        agents = tuple(state(self._agents[k]) for k in sorted(self._agents)
                       if only is None or k in only)
        return TrackedSnapshot(Snapshot(ns_to_seconds(now), ego, agents), observed, ages,
                               tuple(sorted(timed_out)))

    def _check(self, obs: Observation) -> str | None:
        reason = check_observation(obs, last_stamp=None, known_frames=self._frames,
                                   max_abs_position=self._max_abs_position,
                                   max_speed=self._max_speed)
        if reason is not None:
            self.drops.add(reason)
        return reason

    def _append(self, track: _Track | None, obs: Observation) -> tuple[_Track, str | None]:
        """``track`` with ``obs`` appended (or a new track, or a restarted one); the
        drop reason when ``obs`` is not kept."""
        ns = seconds_to_ns(obs.stamp)
        self._latest = ns if self._latest is None else max(self._latest, ns)
        if track is None:
            return _Track(ns, obs), None
        newest = track.newest[0]
        if ns <= newest:
            if (newest - ns) / 1e9 > self.track_timeout:  # the clock jumped back
                self.drops.add("track_restarted")
                return _Track(ns, obs), None
            self.drops.add("stale_stamp")
            return track, "stale_stamp"
        track.samples.append((ns, obs))
        span = seconds_to_ns(3.0 * self.dt)
        while len(track.samples) > self.history or ns - track.samples[0][0] > span:
            track.samples.popleft()
        return track, None

    def _expired(self, track: _Track, now: int, *, ego: bool) -> bool:
        age = (now - track.newest[0]) / 1e9
        if abs(age) <= self.track_timeout:
            return False
        self.drops.add("ego_timeout" if ego else
                       "track_timeout" if age > 0 else "future_stamp")
        return True

    def _observed_action(self, track: _Track) -> tuple[float, float] | None:
        """Eq. 16 from the track's own stamps (module text), None without a usable span."""
        ns, newest = track.newest
        best: tuple[float, int, Observation] | None = None
        for old_ns, old in track.samples:
            span = (ns - old_ns) / 1e9
            if not 0.5 * self.dt <= span <= 3.0 * self.dt:
                continue
            key = abs(span - self.dt)
            if best is None or key < best[0]:  # oldest first: a tie keeps the longer span
                best = (key, old_ns, old)
        if best is None:
            return None
        span = (ns - best[1]) / 1e9
        return ((newest.velocity[0] - best[2].velocity[0]) / span,
                (newest.velocity[1] - best[2].velocity[1]) / span)

