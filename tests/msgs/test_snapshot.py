"""SnapshotAssembler: grouping, joins and leaves, duplicates, stale stamps, determinism."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from pcpg_msgs_py.snapshot import SnapshotAssembler
from pcpg_msgs_py.types import Observation, Snapshot


def ids(snapshot: Snapshot) -> tuple[str, ...]:
    return snapshot.ids


def test_first_tick_completes_on_newer_agent_stamp(make_obs) -> None:
    asm = SnapshotAssembler()
    asm.add_ego(make_obs("ego", 0.0))
    asm.add_agent(make_obs("b", 0.0))
    asm.add_agent(make_obs("a", 0.0))
    assert asm.pop_ready() == [] and asm.waiting() == 0.0
    asm.add_agent(make_obs("a", 0.5))
    (snap,) = asm.pop_ready()
    assert snap.stamp == 0.0 and ids(snap) == ("ego", "a", "b")
    assert asm.expected_ids == {"a", "b"} and asm.waiting() is None


def test_expected_set_completes_without_waiting(make_obs) -> None:
    asm = SnapshotAssembler(expected_ids=["a", "b"])
    asm.add_agent(make_obs("a", 0.1))
    asm.add_ego(make_obs("ego", 0.1))
    assert asm.pop_ready() == []
    asm.add_agent(make_obs("b", 0.1))
    assert [ids(s) for s in asm.pop_ready()] == [("ego", "a", "b")]
    # next tick: ego last
    asm.add_agent(make_obs("a", 0.2))
    asm.add_agent(make_obs("b", 0.2))
    assert asm.pop_ready() == []
    asm.add_ego(make_obs("ego", 0.2))
    (snap,) = asm.pop_ready()
    assert snap.stamp == 0.2 and all(o.stamp == 0.2 for o in (snap.ego, *snap.agents))


def test_ego_only_scenario(make_obs) -> None:
    asm = SnapshotAssembler(expected_ids=())
    for k in range(3):
        asm.add_ego(make_obs("ego", k * 0.5))
    assert [s.stamp for s in asm.pop_ready()] == [0.0, 0.5, 1.0]


def test_join_and_leave(make_obs) -> None:
    asm = SnapshotAssembler(expected_ids=["a", "b"])
    for name in ("ego", "a", "c", "b"):  # c joins before the set is complete: included
        (asm.add_ego if name == "ego" else asm.add_agent)(make_obs(name, 1.0))
    assert [ids(s) for s in asm.pop_ready()] == [("ego", "a", "b", "c")]
    for name in ("ego", "a", "b", "c", "d"):  # d joins after: late for 1.5, expected next
        (asm.add_ego if name == "ego" else asm.add_agent)(make_obs(name, 1.5))
    assert [ids(s) for s in asm.pop_ready()] == [("ego", "a", "b", "c")]
    assert asm.drops.counts == {"stale_stamp": 1}
    assert asm.expected_ids == {"a", "b", "c", "d"}
    for name in ("ego", "a", "b", "c"):  # d on time; b, c ... all present
        (asm.add_ego if name == "ego" else asm.add_agent)(make_obs(name, 2.0))
    asm.add_agent(make_obs("d", 2.0))
    assert [ids(s) for s in asm.pop_ready()] == [("ego", "a", "b", "c", "d")]
    # b leaves at 2.5: the snapshot waits for a newer agent stamp (or flush)
    for name in ("ego", "a", "c", "d"):
        (asm.add_ego if name == "ego" else asm.add_agent)(make_obs(name, 2.5))
    assert asm.pop_ready() == [] and asm.waiting() == 2.5
    asm.flush(2.5)
    assert [ids(s) for s in asm.pop_ready()] == [("ego", "a", "c", "d")]
    assert asm.expected_ids == {"a", "c", "d"}


def test_duplicates_keep_the_last(make_obs) -> None:
    asm = SnapshotAssembler()
    asm.add_ego(make_obs("ego", 0.0, position=(0.0, 0.0)))
    asm.add_ego(make_obs("ego", 0.0, position=(1.0, 0.0)))
    asm.add_agent(make_obs("a", 0.0, position=(5.0, 0.0)))
    asm.add_agent(make_obs("a", 0.0, position=(6.0, 0.0)))
    asm.add_agent(make_obs("ego", 0.0))  # an agent with the ego's id
    asm.flush(0.0)
    (snap,) = asm.pop_ready()
    assert snap.ego is not None and snap.ego.position == (1.0, 0.0)
    assert [a.position for a in snap.agents] == [(6.0, 0.0)]
    assert asm.drops.counts == {"duplicate_id": 3}


def test_stale_and_bad_inputs_are_counted(make_obs) -> None:
    asm = SnapshotAssembler(expected_ids=["a"])
    assert asm.add_ego(make_obs("ego", 1.0)) is None
    assert asm.add_agent(make_obs("a", 1.0)) is None
    assert len(asm.pop_ready()) == 1
    assert asm.add_agent(make_obs("a", 1.0)) == "stale_stamp"
    assert asm.add_ego(make_obs("ego", 0.5)) == "stale_stamp"
    assert asm.add_agent(make_obs("a", 1.5, position=(math.nan, 0.0))) == "non_finite"
    assert asm.add_agent(make_obs("a", 1.5, frame_id="base_link")) == "unknown_frame"
    assert asm.add_ego(make_obs("", 1.5)) == "empty_id"
    assert asm.drops.counts == {
        "empty_id": 1,
        "non_finite": 1,
        "stale_stamp": 2,
        "unknown_frame": 1,
    }
    asm.flush(1.0)  # flushing the past changes nothing
    assert asm.pop_ready() == []


def test_missing_ego_is_dropped_when_a_newer_tick_completes(make_obs) -> None:
    asm = SnapshotAssembler(expected_ids=["a", "b"])
    asm.add_agent(make_obs("a", 0.0))
    asm.add_agent(make_obs("b", 0.0))  # ego of 0.0 is lost
    for name in ("a", "b", "ego"):
        (asm.add_ego if name == "ego" else asm.add_agent)(make_obs(name, 0.5))
    assert [s.stamp for s in asm.pop_ready()] == [0.5]
    assert asm.drops.counts == {"missing_ego": 2}
    assert asm.add_ego(make_obs("ego", 0.0)) == "stale_stamp"


def test_stamps_group_in_nanoseconds(make_obs) -> None:
    asm = SnapshotAssembler(expected_ids=["a"])
    asm.add_ego(make_obs("ego", 3 * 0.1))  # 0.30000000000000004
    asm.add_agent(make_obs("a", 0.3))
    (snap,) = asm.pop_ready()
    assert snap.stamp == 0.3 and snap.ego is not None and snap.ego.stamp == 0.3


def test_too_many_pending(make_obs) -> None:
    asm = SnapshotAssembler(max_pending=3)
    for k in range(5):  # agents only: the ego topic is dead
        asm.add_agent(make_obs("a", k * 0.5))
    assert asm.drops["too_many_pending"] == 2  # stamps 0.0 and 0.5
    assert asm.add_agent(make_obs("a", 0.0)) == "stale_stamp"


def _tick_streams(ticks: int, agents: list[str]) -> tuple[list[Observation], list[Observation]]:
    ego = [Observation("ego", k / 10, (k, 0.0), (1.0, 0.0)) for k in range(ticks)]
    others = [
        Observation(a, k / 10, (k, float(i)), (1.0, 0.0))
        for k in range(ticks)
        for i, a in enumerate(agents)
    ]
    return ego, others


@settings(max_examples=60, deadline=None)
@given(
    ticks=st.integers(min_value=1, max_value=8),
    agents=st.lists(st.sampled_from("abcdefg"), unique=True, max_size=5),
    order=st.randoms(use_true_random=False),
)
def test_any_interleaving_gives_the_same_snapshots(ticks, agents, order) -> None:
    """Each topic is in order; how the two interleave must not matter."""
    ego, others = _tick_streams(ticks, agents)
    results = []
    for interleave in (False, True):
        asm = SnapshotAssembler()
        e, o = list(ego), list(others)
        while e or o:
            take_ego = bool(e) and (not o or (order.random() < 0.5 if interleave else True))
            if take_ego:
                asm.add_ego(e.pop(0))
            else:
                asm.add_agent(o.pop(0))
        asm.flush((ticks - 1) / 10)
        results.append(asm.pop_ready())
        assert asm.drops.total == 0
    assert results[0] == results[1]
    assert [s.stamp for s in results[0]] == [k / 10 for k in range(ticks)]
    assert all(ids(s) == ("ego", *sorted(agents)) for s in results[0])


def test_same_calls_same_output(make_obs) -> None:
    calls = [
        ("ego", 0.0),
        ("b", 0.0),
        ("a", 0.0),
        ("a", 0.5),
        ("c", 0.5),
        ("ego", 0.5),
        ("a", 1.0),
        ("ego", 1.0),
        ("b", 0.5),
        ("c", 1.0),
    ]

    def run() -> list[Snapshot]:
        asm = SnapshotAssembler()
        for name, stamp in calls:
            (asm.add_ego if name == "ego" else asm.add_agent)(make_obs(name, stamp))
        asm.flush(10.0)
        return asm.pop_ready()

    assert run() == run()
    assert [ids(s) for s in run()] == [("ego", "a", "b"), ("ego", "a", "c"), ("ego", "a", "c")]


weird = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, 1.0, -1.0, 1e6, -1e300, 2.0**31]),
)
stamps = st.one_of(st.sampled_from([0.0, 0.1, 0.2, 0.30000000000000004, 0.5, 1.0]), weird)
observations = st.builds(
    Observation,
    agent_id=st.sampled_from(["ego", "a", "b", "c", "", " "]),
    stamp=stamps,
    position=st.tuples(weird, weird),
    velocity=st.tuples(weird, weird),
    yaw=st.one_of(st.none(), weird),
    length=st.one_of(st.just(4.4), weird),
    width=st.one_of(st.just(1.8), weird),
    frame_id=st.sampled_from(["map", "odom", "", "base_link"]),
)
actions = st.lists(
    st.one_of(
        st.tuples(st.just("ego"), observations),
        st.tuples(st.just("agent"), observations),
        st.tuples(st.just("flush"), stamps),
    ),
    max_size=60,
)


def _finite_obs(obs: Observation) -> bool:
    values = [obs.stamp, *obs.position, *obs.velocity, obs.length, obs.width]
    return all(math.isfinite(v) for v in values) and (obs.yaw is None or math.isfinite(obs.yaw))


@settings(max_examples=300, deadline=None)
@given(actions=actions, expected=st.one_of(st.none(), st.just(("a", "b"))))
def test_malformed_input_never_raises_nor_leaks(actions, expected) -> None:
    asm = SnapshotAssembler(expected_ids=expected)
    out: list[Snapshot] = []
    refused = 0
    for kind, value in actions:
        if kind == "flush":
            if not math.isfinite(value):
                continue  # flush takes a stamp the caller owns; non-finite is its bug
            asm.flush(value)
        else:
            reason = (asm.add_ego if kind == "ego" else asm.add_agent)(value)
            refused += reason is not None
        out += asm.pop_ready()
    assert asm.drops.total >= refused
    previous = -math.inf
    for snap in out:
        assert snap.ego is not None and snap.stamp > previous
        previous = snap.stamp
        everyone = (snap.ego, *snap.agents)
        assert all(_finite_obs(o) and o.stamp == snap.stamp for o in everyone)
        names = [a.agent_id for a in snap.agents]
        assert names == sorted(set(names)) and snap.ego.agent_id not in names


def test_reset_starts_a_new_timeline(make_obs) -> None:
    """After a clock jump back the older stamps are planned again, not stale."""
    asm = SnapshotAssembler()
    asm.add_ego(make_obs("ego", 5.0))
    asm.add_agent(make_obs("a", 5.0))
    asm.flush(5.0)
    assert [s.stamp for s in asm.pop_ready()] == [5.0]
    assert asm.add_ego(make_obs("ego", 1.0)) == "stale_stamp"
    asm.add_agent(make_obs("a", 6.0))  # pending when the clock jumps
    asm.reset()
    assert asm.waiting() is None and asm.waiting_for_ego() is None
    assert asm.expected_ids is None and asm.drops["stale_stamp"] == 1
    assert asm.add_ego(make_obs("ego", 1.0)) is None
    asm.add_agent(make_obs("a", 1.0))
    asm.flush(1.0)
    assert [s.ids for s in asm.pop_ready()] == [("ego", "a")]
