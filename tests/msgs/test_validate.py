"""Reason codes of check_observation and the DropCounter."""

from __future__ import annotations

import math

import pytest

from pcpg_msgs_py.validate import (
    ID_CHARACTERS,
    MAX_ID_LENGTH,
    REASONS,
    DropCounter,
    check_id,
    check_observation,
    shown_id,
)

CASES = [
    ({"agent_id": "  "}, "empty_id"),
    ({"agent_id": "v" * 65}, "bad_id"),
    ({"agent_id": "ego "}, "bad_id"),
    ({"agent_id": "v\x00"}, "bad_id"),
    ({"agent_id": "é"}, "bad_id"),
    ({"agent_id": "car:7"}, "bad_id"),
    ({"position": (math.nan, 0.0)}, "non_finite"),
    ({"velocity": (0.0, math.inf)}, "non_finite"),
    ({"yaw": math.nan}, "non_finite"),
    ({"stamp": math.inf}, "non_finite"),
    ({"length": math.nan}, "non_finite"),
    ({"stamp": -0.5}, "absurd_stamp"),
    ({"stamp": 2.0**31}, "absurd_stamp"),
    ({"position": (0.0, -2e5)}, "absurd_position"),
    ({"velocity": (80.0, 80.0)}, "absurd_speed"),
    ({"width": 0.0}, "bad_size"),
    ({"length": -4.0}, "bad_size"),
    ({"frame_id": "base_link"}, "unknown_frame"),
    ({"stamp": 0.4}, "stale_stamp"),
]


@pytest.mark.parametrize(("fields", "reason"), CASES)
def test_each_reason(make_obs, fields: dict[str, object], reason: str) -> None:
    agent_id = str(fields.pop("agent_id", "a1"))
    stamp = float(fields.pop("stamp", 0.5))  # type: ignore[arg-type]
    obs = make_obs(agent_id, stamp, **fields)
    assert check_observation(obs, last_stamp=0.45) == reason
    assert reason in REASONS


def test_every_reason_is_tested() -> None:
    assert {reason for _, reason in CASES} == set(REASONS)


def test_the_id_limit() -> None:
    for good in ("ego", "v2", "284", "car_12", "tracker/obj-7.3", "A" * MAX_ID_LENGTH):
        assert check_id(good) is None, good
    assert MAX_ID_LENGTH == 64 and check_id("A" * (MAX_ID_LENGTH + 1)) == "bad_id"
    assert set("_-./").issubset(ID_CHARACTERS) and " " not in ID_CHARACTERS
    assert shown_id("v2") == "'v2'"
    assert shown_id("x" * 10_000) == repr("x" * 64) + "... (10000 characters)"


def test_valid_observation_passes(make_obs) -> None:
    assert check_observation(make_obs(), last_stamp=None) is None
    assert check_observation(make_obs(stamp=0.5), last_stamp=0.5) is None  # not older
    assert check_observation(make_obs(yaw=None, frame_id=""), last_stamp=None) is None


def test_limits_are_keywords(make_obs) -> None:
    obs = make_obs(position=(50.0, 0.0), velocity=(20.0, 0.0), frame_id="world")
    assert check_observation(obs, last_stamp=None, max_abs_position=10.0) == "absurd_position"
    assert check_observation(obs, last_stamp=None, max_speed=10.0) == "absurd_speed"
    assert check_observation(obs, last_stamp=None, known_frames=("world",)) is None


def test_drop_counter() -> None:
    drops = DropCounter()
    drops.add("non_finite")
    drops.add("stale_stamp", 3)
    drops.add("non_finite")
    assert drops.counts == {"non_finite": 2, "stale_stamp": 3}
    assert list(drops.counts) == sorted(drops.counts)
    assert drops.total == 5 and drops["stale_stamp"] == 3 and drops["other"] == 0
    assert "non_finite" in repr(drops)
    drops.clear()
    assert drops.total == 0 and drops.counts == {}
