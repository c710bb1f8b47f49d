"""TrackBuffer: asynchronous rates and skews, extrapolation and its cap, timeouts, eq. 16's
observed actions from each track's own stamps, clock jumps, bounds."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

from pcpg_msgs_py.tracks import TrackBuffer
from pcpg_msgs_py.types import Observation

from .test_package import ROOT

DT = 0.5


def sample(agent_id: str, stamp: float, a: tuple[float, float] = (0.0, 0.0),
           v0: tuple[float, float] = (10.0, -2.0), p0: tuple[float, float] = (0.0, 5.0)
           ) -> Observation:
    """The state at ``stamp`` of an agent under constant acceleration ``a`` from t = 0."""
    t = stamp
    return Observation(agent_id, stamp,
                       (p0[0] + v0[0] * t + 0.5 * a[0] * t * t,
                        p0[1] + v0[1] * t + 0.5 * a[1] * t * t),
                       (v0[0] + a[0] * t, v0[1] + a[1] * t), yaw=0.0)


def feed(buf: TrackBuffer, until: float, *, ego_hz: float = 50.0, agent_hz: float = 10.0,
         skew: float = 0.037, agents: tuple[str, ...] = ("a", "b"),
         a: tuple[float, float] = (0.0, 0.0), gap: tuple[str, float, float] | None = None,
         since: float = -1.0) -> None:
    """Ego samples at ``ego_hz`` and agents at ``agent_hz`` stamped ``skew`` after them,
    from 0 s, those stamped in (``since``, ``until``] in stamp order (agent ``gap[0]``
    silent in [gap[1], gap[2]))."""
    events = [(n / ego_hz, "ego") for n in range(int(until * ego_hz) + 2)]
    events += [(n / agent_hz + skew, k) for n in range(int(until * agent_hz) + 2)
               for k in agents]
    for t, k in sorted(events):
        if not since < t <= until + 1e-12 or (gap and k == gap[0] and gap[1] <= t < gap[2]):
            continue
        if k == "ego":
            assert buf.add_ego(sample("ego", t, a)) is None
        else:
            assert buf.add_agent(sample(k, t, a, p0=(3.0 * (k == "b"), 5.0))) is None


def test_different_rates_and_skew_plan_every_agent() -> None:
    buf = TrackBuffer(dt=DT, track_timeout=1.0, max_extrapolation=0.5)
    feed(buf, 2.0)  # agents' newest stamped 1.937 s, ego's 2.0 s
    for t in (2.0, 2.02, 2.3):
        got = buf.snapshot_at(t)
        assert got.snapshot.stamp == t and got.snapshot.ids == ("ego", "a", "b")
        assert all(o.stamp == t for o in (got.snapshot.ego, *got.snapshot.agents))
        # constant velocity from the newest sample's own stamp
        a = got.snapshot.agents[0]
        assert a.position == pytest.approx((0.0 + 10.0 * t, 5.0 - 2.0 * t), abs=1e-9)
        assert got.ages["a"] == pytest.approx(t - 1.937, abs=1e-12)
        assert got.ages["ego"] == pytest.approx(t - 2.0, abs=1e-12)
    assert buf.drops.counts == {}


def test_sample_after_the_decision_time_moves_back() -> None:
    buf = TrackBuffer(dt=DT)
    buf.add_agent(sample("a", 1.037))
    buf.add_ego(sample("ego", 1.0))
    got = buf.snapshot_at(1.0)
    assert got.ages["a"] == pytest.approx(-0.037)
    assert got.snapshot.agents[0].position == pytest.approx((10.0, 3.0), abs=1e-9)


def test_extrapolation_is_capped() -> None:
    buf = TrackBuffer(dt=DT, track_timeout=2.0, max_extrapolation=0.3)
    buf.add_ego(sample("ego", 1.0))
    got = buf.snapshot_at(1.8)
    assert got.snapshot.ego is not None and got.ages["ego"] == pytest.approx(0.8)
    assert got.snapshot.ego.position == pytest.approx((10.0 * 1.3, 5.0 - 2.0 * 1.3))
    assert got.snapshot.ego.velocity == (10.0, -2.0)


def test_track_lost_then_back() -> None:
    """An agent silent for 1.5 s: in view while within track_timeout, then dropped
    (counted once), then a new track from its next sample."""
    buf = TrackBuffer(dt=DT, track_timeout=1.0, max_extrapolation=0.5)
    seen = {}
    for k in range(1, 9):  # b's last sample before the gap: 0.937 s, next 2.537 s
        t = 0.5 * k
        feed(buf, t, gap=("b", 1.0, 2.5), since=t - 0.5)
        got = buf.snapshot_at(t)
        seen[t] = got.snapshot.ids
        assert got.snapshot.ego is not None
    assert seen[1.5] == ("ego", "a", "b")  # 0.563 s old: current
    assert seen[2.0] == ("ego", "a") and seen[2.5] == ("ego", "a")  # 1.063 s, gone
    assert seen[3.0] == ("ego", "a", "b")
    assert buf.drops.counts == {"track_timeout": 1}


def test_ego_timeout_and_future_stamps() -> None:
    buf = TrackBuffer(dt=DT, track_timeout=0.5)
    buf.add_ego(sample("ego", 1.0))
    buf.add_agent(sample("a", 10.0))
    got = buf.snapshot_at(1.2)
    assert got.snapshot.ego is not None and got.snapshot.agents == ()
    assert got.timed_out == ("a",)
    got = buf.snapshot_at(1.6)
    assert got.snapshot.ego is None and got.timed_out == ("ego",)
    assert buf.drops.counts == {"ego_timeout": 1, "future_stamp": 1}
    assert buf.snapshot_at(1.7).timed_out == ()  # counted once


@pytest.mark.parametrize("agent_hz", [10.0, 7.3, 50.0])
def test_observed_actions_from_own_stamps(agent_hz: float) -> None:
    """Constant accelerations are read back exactly whatever the rate and the skew."""
    acc = (0.8, -1.3)
    buf = TrackBuffer(dt=DT)
    feed(buf, 3.0, agent_hz=agent_hz, a=acc)
    got = buf.snapshot_at(3.0)
    for k in ("ego", "a", "b"):
        assert got.observed[k] == pytest.approx(acc, rel=1e-8)  # stamps in whole ns


def test_observed_action_span_closest_to_dt() -> None:
    """The pair spans about dt: a velocity step older than 3 dt does not count, a step
    inside the last dt does, over the true elapsed time."""
    buf = TrackBuffer(dt=DT)
    stamps = [0.0, 0.1, 0.33, 0.61, 0.7]
    speeds = [0.0, 0.0, 1.0, 2.0, 2.0]
    for t, v in zip(stamps, speeds, strict=True):
        buf.add_agent(Observation("a", t, (0.0, 0.0), (v, 0.0)))
    got = buf.snapshot_at(0.7)
    # span closest to 0.5 from 0.7: 0.33 (span 0.37) vs 0.1 (span 0.6): 0.1 wins
    assert got.observed["a"] == pytest.approx((2.0 / 0.6, 0.0))


def test_no_observed_action_without_a_span() -> None:
    buf = TrackBuffer(dt=DT)
    for t in (0.0, 0.1, 0.2):
        buf.add_agent(Observation("a", t, (0.0, 0.0), (t, 0.0)))
    assert "a" not in buf.snapshot_at(0.2).observed  # 0.2 s < dt / 2
    buf.add_agent(Observation("b", 0.0, (0.0, 0.0), (0.0, 0.0)))
    buf.add_agent(Observation("b", 1.6, (0.0, 0.0), (1.0, 0.0)))
    assert "b" not in buf.snapshot_at(1.6).observed  # 1.6 s > 3 dt


def test_input_checks_and_stale_samples() -> None:
    buf = TrackBuffer(dt=DT)
    assert buf.add_ego(sample("ego", 1.0)) is None
    assert buf.add_agent(sample("ego", 1.0)) == "duplicate_id"
    assert buf.add_agent(sample("a", 1.0)) is None
    assert buf.add_agent(sample("a", 1.0)) == "stale_stamp"
    assert buf.add_agent(sample("a", 0.9)) == "stale_stamp"
    assert buf.add_agent(Observation("a", math.nan, (0, 0), (0, 0))) == "non_finite"
    assert buf.add_agent(Observation("", 1.0, (0, 0), (0, 0))) == "empty_id"
    assert buf.drops.counts == {"duplicate_id": 1, "empty_id": 1, "non_finite": 1,
                                "stale_stamp": 2}


def test_backward_jump_restarts_the_track_and_reset_forgets() -> None:
    buf = TrackBuffer(dt=DT, track_timeout=1.0)
    feed(buf, 6.0)
    assert buf.add_agent(sample("a", 1.0)) is None  # 5 s back: a new timeline
    assert buf.drops["track_restarted"] == 1
    assert buf.latest_stamp == 6.0
    buf.reset()
    assert buf.latest_stamp is None and buf.track_ids == () and buf.ego_id is None
    got = buf.snapshot_at(1.0)
    assert got.snapshot.ego is None and got.snapshot.agents == () and got.timed_out == ()


def test_only_and_max_tracks() -> None:
    buf = TrackBuffer(dt=DT, max_tracks=2)
    buf.add_ego(sample("ego", 1.0))
    for k, t in (("a", 1.0), ("b", 1.1), ("c", 1.2)):
        buf.add_agent(sample(k, t))
    assert buf.track_ids == ("b", "c") and buf.drops.counts == {"too_many_tracks": 1}
    assert buf.snapshot_at(1.2, only={"c", "zz"}).snapshot.ids == ("ego", "c")
    assert buf.track_ids == ("b", "c")


def test_history_is_bounded() -> None:
    buf = TrackBuffer(dt=DT, history=10)
    for n in range(1000):
        buf.add_ego(sample("ego", n * 0.001))
    assert len(buf._ego.samples) == 10  # type: ignore[union-attr]
    buf = TrackBuffer(dt=DT)
    for n in range(1000):
        buf.add_ego(sample("ego", n * 0.01))
    assert len(buf._ego.samples) == 151  # type: ignore[union-attr]  # the last 3 dt


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="dt > 0"):
        TrackBuffer(dt=0.0)


def test_imports_without_ros() -> None:
    code = ("import sys\n"
            "for name in ('rclpy', 'builtin_interfaces', 'nav_msgs', 'rosbags'):\n"
            "    sys.modules[name] = None\n"
            f"sys.path.insert(0, {str(ROOT)!r})\n"
            "from pcpg_msgs_py import Observation, TrackBuffer\n"
            "b = TrackBuffer(dt=0.5)\n"
            "b.add_ego(Observation('ego', 0.5, (0, 0), (1, 0)))\n"
            "assert b.snapshot_at(0.6).snapshot.ego.position == (0.1, 0.0)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=False)
    assert proc.returncode == 0, proc.stderr


def test_wall_clock_stamps_keep_their_precision() -> None:
    """Epoch stamps (1.7e9 s) are compared in whole ns: a 37 ms skew stays 37 ms."""
    epoch = 1_765_000_000.0
    buf = TrackBuffer(dt=DT)
    for n in range(10):
        s = 0.1 * n + 0.037
        assert buf.add_agent(Observation("a", epoch + s, (0.0, 0.0), (10.0 + 0.5 * s, 0.0))) \
            is None
    got = buf.snapshot_at(epoch + 1.0)
    assert got.ages["a"] == pytest.approx(1.0 - 0.937, abs=1e-6)
    assert got.observed["a"] == pytest.approx((0.5, 0.0), abs=1e-6)
