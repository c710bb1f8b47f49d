"""Stamps: float seconds <-> integer nanoseconds <-> builtin_interfaces/Time.

Integer nanoseconds are the exact representation; float seconds are the carrier the core
uses. ``seconds_to_ns`` rounds the float's exact binary value to the nearest nanosecond,
``ns_to_seconds`` is a correctly rounded division. Hence:

* ``seconds_to_ns(ns_to_seconds(n)) == n`` for every ``|n| < 2**52`` ns (about 52 days):
  sim time and tick stamps round-trip exactly (multiples of 0.1 s, 0.5 s, any dt in ns);
* ``ns_to_seconds(seconds_to_ns(s))`` is the float nearest to a whole nanosecond, so
  ``3 * 0.1`` (0.30000000000000004) comes back as ``0.3``: compare stamps in ns.
* Epoch (wall-clock) stamps near 1.7e9 s keep only ~0.2 us in a float; use ns there.

``builtin_interfaces`` is imported lazily so this module stays importable without ROS.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import TYPE_CHECKING

from .errors import MsgsError

if TYPE_CHECKING:
    from builtin_interfaces.msg import Duration, Time

__all__ = [
    "NS_PER_S",
    "duration_to_ns",
    "from_time",
    "ns_to_duration",
    "ns_to_seconds",
    "ns_to_time",
    "seconds_to_ns",
    "time_to_ns",
    "to_time",
]

NS_PER_S = 1_000_000_000
_INT32_MAX = 2**31 - 1


def seconds_to_ns(seconds: float) -> int:
    """Return ``seconds`` as the nearest whole number of nanoseconds (exact arithmetic,
    ties to even, as ``round(Fraction(seconds) * NS_PER_S)``).

    It is rounded from the exact ratio ``n / d`` of ``seconds`` in integers: the same
    result as the Fraction, about a tenth of its time (every message a node writes or
    pairs takes a few of these per tick)."""
    if not math.isfinite(seconds):
        msg = f"Cannot convert the non-finite stamp {seconds!r} s to nanoseconds."
        raise MsgsError(msg)
    try:
        n, d = seconds.as_integer_ratio()  # exact; d > 0
    except AttributeError:  # a number type without it (e.g. some NumPy integers)
        n, d = Fraction(seconds).as_integer_ratio()
    q, r = divmod(n * NS_PER_S, d)
    if 2 * r > d or (2 * r == d and q & 1):  # past half a nanosecond, or a tie to even
        q += 1
    return q


def ns_to_seconds(ns: int) -> float:
    """Return ``ns`` nanoseconds as float seconds (correctly rounded)."""
    return int(ns) / NS_PER_S


def ns_to_time(ns: int) -> Time:
    """Return ``ns`` (>= 0) as builtin_interfaces/Time."""
    from builtin_interfaces.msg import Time

    sec, nanosec = divmod(int(ns), NS_PER_S)
    if not 0 <= sec <= _INT32_MAX:
        msg = (
            f"The stamp {ns} ns is outside builtin_interfaces/Time's range "
            f"[0, {_INT32_MAX}] s; ROS time cannot be negative."
        )
        raise MsgsError(msg)
    return Time(sec=sec, nanosec=nanosec)


def time_to_ns(stamp: Time | Duration) -> int:
    """Return a builtin_interfaces Time (or Duration) as integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def to_time(seconds: float) -> Time:
    """Return float ``seconds`` as builtin_interfaces/Time (nearest nanosecond)."""
    return ns_to_time(seconds_to_ns(seconds))


def from_time(stamp: Time) -> float:
    """Return builtin_interfaces/Time as float seconds."""
    return ns_to_seconds(time_to_ns(stamp))


def ns_to_duration(ns: int) -> Duration:
    """Return ``ns`` as builtin_interfaces/Duration (negative values allowed)."""
    from builtin_interfaces.msg import Duration

    sec, nanosec = divmod(int(ns), NS_PER_S)
    if not -_INT32_MAX - 1 <= sec <= _INT32_MAX:
        msg = f"The duration {ns} ns is outside builtin_interfaces/Duration's range."
        raise MsgsError(msg)
    return Duration(sec=sec, nanosec=nanosec)


def duration_to_ns(duration: Duration) -> int:
    """Return builtin_interfaces/Duration as integer nanoseconds."""
    return time_to_ns(duration)
