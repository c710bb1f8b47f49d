"""RatePairing: the rate-mode corrector's choice of predictions and its overdue brake."""

from __future__ import annotations

from pcpg_msgs_py.ticks import OVERDUE_PERIODS, RatePairing

NS = 1_000_000_000


def test_predictions_in_order_are_answered_and_repeats_are_not() -> None:
    rp = RatePairing(0.5)
    rp.reset(10.0)
    assert rp.accept(10 * NS, 10.1) is None
    assert rp.accept(10 * NS, 10.2) == "stale_prediction"
    assert rp.accept(int(10.5 * NS), 10.6) is None
    assert rp.accept(10 * NS + 1, 10.7) == "stale_prediction"  # older than the last


def test_old_timelines_are_refused_after_a_reset() -> None:
    rp = RatePairing(0.5)
    rp.reset(100.0)
    assert rp.accept(int(99.5 * NS), 100.1) == "prediction_before_reset"  # a forward jump
    rp.reset(95.0)  # 5 s back
    assert rp.accept(int(100.5 * NS), 95.1) == "future_prediction"
    assert rp.accept(int(95.5 * NS), 95.5) is None
    assert rp.accept(int(95.9 * NS), 95.5) is None  # within a period of now: skew
    assert rp.accept(96 * NS + 1, 95.5) == "future_prediction"


def test_overdue_after_one_and_a_half_periods_without_a_prediction() -> None:
    rp = RatePairing(0.5)
    rp.reset(0.0)  # no time yet: nothing starts
    assert not rp.overdue(1e9)  # the first look starts the clock
    assert not rp.overdue(1e9 + OVERDUE_PERIODS * 0.5)
    assert rp.overdue(1e9 + OVERDUE_PERIODS * 0.5 + 1e-6)
    rp.reset(0.1)
    assert not rp.overdue(0.1 + OVERDUE_PERIODS * 0.5)
    assert rp.overdue(0.1 + OVERDUE_PERIODS * 0.5 + 1e-6)
    assert rp.accept(1 * NS, 1.0) is None
    assert not rp.overdue(1.75) and rp.overdue(1.76)
    assert rp.accept(5 * NS, 5.0) is None and not rp.overdue(5.0)
    assert rp.accept(5 * NS, 5.1) == "stale_prediction" and rp.overdue(5.8)  # not heard


def test_hold_restarts_the_overdue_clock_only() -> None:
    rp = RatePairing(0.5)
    rp.hold(3.0)
    assert not rp.overdue(3.75) and rp.overdue(3.76)
    assert rp.accept(int(2.9 * NS), 3.0) == "prediction_before_reset"
    assert rp.accept(int(3.5 * NS), 3.6) is None
    rp.hold(10.0)
    assert rp.accept(int(3.5 * NS), 10.0) == "stale_prediction"  # the last one stays
