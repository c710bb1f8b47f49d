"""Stamps: exact float <-> ns <-> builtin_interfaces/Time."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pcpg_msgs_py.errors import MsgsError
from pcpg_msgs_py.stamps import (
    from_time,
    ns_to_duration,
    ns_to_seconds,
    ns_to_time,
    seconds_to_ns,
    time_to_ns,
    to_time,
)


@pytest.mark.parametrize("step_ns", [100_000_000, 500_000_000])
def test_tick_multiples_round_trip_exactly(step_ns: int) -> None:
    for k in range(0, 200_000, 7):
        seconds = k * step_ns / 1e9
        msg = to_time(seconds)
        assert time_to_ns(msg) == k * step_ns
        assert from_time(msg) == seconds


def test_decimal_literals_and_accumulated_floats() -> None:
    assert seconds_to_ns(0.1) == 100_000_000
    assert seconds_to_ns(3 * 0.1) == 300_000_000  # 0.30000000000000004
    assert from_time(to_time(3 * 0.1)) == 0.3
    assert to_time(12.5).sec == 12 and to_time(12.5).nanosec == 500_000_000


@given(st.integers(min_value=0, max_value=2**52))
def test_ns_round_trip_is_exact(ns: int) -> None:
    assert seconds_to_ns(ns_to_seconds(ns)) == ns
    assert time_to_ns(ns_to_time(ns)) == ns


@given(st.one_of(st.floats(allow_nan=False, allow_infinity=False),
                 st.integers(min_value=-(2**70), max_value=2**70),
                 st.integers(min_value=-(2**40), max_value=2**40).map(lambda k: (k + 0.5) / 1e9)))
def test_seconds_to_ns_is_the_exact_nearest_nanosecond_ties_to_even(seconds: float) -> None:
    """The integer path gives what the exact rational gives, on any float (ties included:
    half-nanosecond values) and int."""
    assert seconds_to_ns(seconds) == round(Fraction(seconds) * 1_000_000_000)


def test_seconds_to_ns_ties_go_to_even() -> None:
    # 2**-10 s is exactly 976562.5 ns and 3 * 2**-10 s exactly 2929687.5 ns: both ties
    assert seconds_to_ns(2.0**-10) == 976_562 and seconds_to_ns(3 * 2.0**-10) == 2_929_688
    assert seconds_to_ns(-(2.0**-10)) == -976_562
    assert seconds_to_ns(np.float64(0.1)) == 100_000_000 and seconds_to_ns(7) == 7 * 10**9


@given(st.integers(min_value=-(2**60), max_value=2**60))
def test_duration_round_trip(ns: int) -> None:
    assert time_to_ns(ns_to_duration(ns)) == ns
    assert 0 <= ns_to_duration(ns).nanosec < 1_000_000_000


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_refused(bad: float) -> None:
    with pytest.raises(MsgsError, match="non-finite stamp"):
        seconds_to_ns(bad)


def test_negative_time_refused() -> None:
    with pytest.raises(MsgsError, match=r"-1000000000 ns is outside"):
        to_time(-1.0)
