"""The time line of a replay: which time each input carries, and when the nodes decide.

A bag recorded by the stack runs in lockstep: every input of a tick has the tick's header
stamp, and the nodes answer each tick (:func:`~pcpg_sim.replay.open_loop.lockstep_ticks`).
A log of another stack is asynchronous (ego at 50 Hz, a tracker at 10 Hz, stamps that
never coincide) and often has no ``/clock``; it is replayed in the ``rate`` trigger, as
the nodes run on such a feed:

* **Time of an input** (:func:`time_axis`): with ``time="auto"``, its header stamp when
  every input has one, else its log time (the recorder's receive time) for all of them;
  a track (a topic, and an agent's id) stamped 0 more than once is not stamped (one 0 is
  the first tick of a sim-time log). ``"header"`` / ``"log"`` force one. Under log time
  each input's header stamp is set to its log time before it is fed, so the nodes see
  one time line.
* **Order**: the inputs are fed in log-time order (the order a recorder received them),
  each when the replay clock reaches its time.
* **Decisions** (:func:`rate_schedule`): at the multiples of the period
  ``1 / rate_hz`` on that time axis (``t_k = k / rate_hz``), from the first at or after
  the first ego message on. A decision at ``t_k`` is made once an input newer than
  ``t_k`` comes (so it sees every input stamped at or before ``t_k`` that was logged
  before that one), and the last at or before the last input.
* **Jumps**: an input more than ``jump`` s older than the clock (a looped log, a
  restarted simulator) or newer (a gap, a new time line) is a jump: the decisions due
  up to the clock are made (as at the end of a log), the clock is set to the input's
  time (the nodes see a clock jump and reset), no decision is made in the gap, and the
  decisions restart at the next ego message. Each jump is one note. A smaller step back (a
  tracker's stamps lag the ego's) is normal: the clock stays, the input is fed. Inputs
  stamped before the previous one of their own track are counted in a note (the track
  buffer drops them as ``stale_stamp``).

Everything here is ROS-free and depends only on the bag: the same bag gives the same
decision times on any machine.
"""

from __future__ import annotations

import collections
import dataclasses
from collections.abc import Iterable, Sequence

__all__ = ["JUMP", "MAX_RATE_HZ", "TIME_SOURCES", "Feed", "RateSchedule", "rate_schedule",
           "time_axis", "unstamped"]

TIME_SOURCES = ("auto", "header", "log")
MAX_RATE_HZ = 1000.0
"""[Hz] the highest decision rate a schedule takes (the work is one decision per period;
the nodes' own ``rate_hz`` range is narrower)."""
JUMP = 2.0
"""[s] a step of the inputs' time (back or forth) beyond which the replay clock jumps: the
nodes' default ``jump_threshold``, which the replay passes (tests/replay/test_timing.py
holds the two equal)."""


@dataclasses.dataclass(frozen=True)
class Feed:
    """One input as the schedule sees it."""

    log_ns: int  #: the bag's log time
    header_ns: int  #: its header stamp (0: none)
    track: str  #: what orders its stamps: topic and agent id
    ego: bool  #: an ego odometry message


@dataclasses.dataclass(frozen=True)
class RateSchedule:
    """What :func:`rate_schedule` decided: the events in order, and what it noticed."""

    #: ("input", index into the feed) or ("decide", t_ns) or ("jump", t_ns), in order
    events: tuple[tuple[str, int], ...]
    times: tuple[int, ...]  #: [ns] each input's time on the replay's axis
    source: str  #: "header" or "log"
    notes: tuple[str, ...]
    period_ns: int = 0  #: the decision period

    @property
    def decisions(self) -> list[int]:
        return [t for kind, t in self.events if kind == "decide"]


def unstamped(tracks: Iterable[tuple[str, int]]) -> list[str]:
    """The tracks (of ``(track, header_ns)`` pairs) whose publisher does not stamp: a stamp
    of 0 more than once on one track (a single 0 is the first tick of a sim-time log)."""
    zeros = collections.Counter(track for track, ns in tracks if ns == 0)
    return sorted(track for track, n in zeros.items() if n > 1)


def time_axis(feed: Sequence[Feed], time: str = "auto") -> tuple[str, list[int], str]:
    """The axis ("header" or "log"), each input's time on it [ns], and why it was chosen."""
    if time not in TIME_SOURCES:
        raise ValueError(f"Unknown time source {time!r}; use one of {', '.join(TIME_SOURCES)}.")
    bare = unstamped((f.track, f.header_ns) for f in feed)
    if time == "auto":
        time = "log" if bare else "header"
        why = (f"{', '.join(bare)} stamped 0 more than once: not stamped" if bare
               else "every input has a header stamp")
    else:
        why = "as asked"
        if time == "header" and bare:
            raise ValueError(f"{', '.join(bare)} stamped 0 more than once: not stamped; "
                             "replay on the log times (--time log).")
    return time, [f.header_ns if time == "header" else f.log_ns for f in feed], why


def _ceil(t: int, period: int) -> int:
    return -(-t // period) * period


def rate_schedule(feed: Sequence[Feed], rate_hz: float, *, time: str = "auto",
                  jump: float = JUMP) -> RateSchedule:
    """Decision times and input deliveries of a ``rate`` replay (the rules: module text).

    ``feed`` is in log-time order."""
    if not 0.0 < rate_hz <= MAX_RATE_HZ:
        raise ValueError(f"rate_hz must be in (0, {MAX_RATE_HZ:g}] Hz, got {rate_hz!r}.")
    source, times, why = time_axis(feed, time)
    period = max(round(1e9 / rate_hz), 1)
    jump_ns = round(jump * 1e9)
    notes = [f"Asynchronous inputs, replayed in the rate trigger: decisions every "
             f"{period * 1e-9:g} s ({rate_hz:g} Hz) on the inputs' {source} times "
             f"({why}), fed in log-time order."]
    events: list[tuple[str, int]] = []
    clock: int | None = None
    upcoming: int | None = None  # the next decision time (None: waiting for an ego)
    newest: dict[str, int] = {}
    behind = 0
    for i, (f, t) in enumerate(zip(feed, times, strict=True)):
        if clock is not None and abs(t - clock) > jump_ns:
            while upcoming is not None and upcoming <= clock:  # as at the end of a log
                events.append(("decide", upcoming))
                upcoming += period
            way = "back" if t < clock else "forward"
            notes.append(f"The inputs' time jumps {way} by {abs(t - clock) * 1e-9:.3f} s at "
                         f"input {i} ({t * 1e-9:.3f} s): the replay clock jumps with it "
                         "and the decisions restart at the next ego message.")
            events.append(("jump", t))
            clock, upcoming = t, None
            newest.clear()
        elif clock is not None:
            while upcoming is not None and upcoming < t:
                events.append(("decide", upcoming))
                upcoming += period
            clock = max(clock, t)
        else:
            clock = t
        if f.track in newest and t <= newest[f.track]:
            behind += 1
        newest[f.track] = max(t, newest.get(f.track, t))
        events.append(("input", i))
        if upcoming is None and f.ego:
            upcoming = _ceil(t, period)
    while upcoming is not None and clock is not None and upcoming <= clock:
        events.append(("decide", upcoming))
        upcoming += period
    if behind:
        notes.append(f"{behind} input(s) are stamped at or before the previous one of their "
                     "own track: fed as they are, the track buffer drops them "
                     "(stale_stamp).")
    if not any(kind == "decide" for kind, _ in events):
        notes.append("No decision: the inputs hold no ego odometry before their last input.")
    return RateSchedule(tuple(events), tuple(times), source, tuple(notes), period)
