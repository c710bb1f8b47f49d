"""Foreign logs: a bag written by another stack (rosbags alone, other topic names, no
/clock, ego odometry at 50 Hz, a tracker at 10 Hz with skewed stamps) replays through
``pcpg replay --remap``, deciding once per period on the bag's time axis with every agent;
bad remaps are one clear error that lists the bag's topics."""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_msgs_py import read_bag, read_parameters
from pcpg_msgs_py.stamps import time_to_ns
from pcpg_planner.core.config import PlannerConfig
from pcpg_sim.cli import main as cli_main
from pcpg_sim.replay import ReplayError, load_bag, replay
from pcpg_sim.replay.bag import Remap
from pcpg_sim.replay.open_loop import choose_trigger

from .foreign_bag import EGO_TOPIC, START_NS, STATUS_TOPIC, TRACKS_TOPIC, write_foreign_bag

pytestmark = pytest.mark.ros

REMAPS = [f"{EGO_TOPIC}:=ego/odom", f"{TRACKS_TOPIC}:=agents/odom"]


@pytest.fixture(scope="module")
def foreign(tmp_path_factory):
    return write_foreign_bag(tmp_path_factory.mktemp("foreign") / "log", seconds=3.0)


def test_remaps_name_the_contract_topics_and_the_log_is_asynchronous(foreign):
    with pytest.raises(ReplayError, match="holds no ego/odom message") as err:
        load_bag(foreign)
    assert f"{EGO_TOPIC} (nav_msgs/msg/Odometry)" in str(err.value)
    assert "--remap FROM:=ego/odom" in str(err.value)
    bag = load_bag(foreign, [Remap.parse(r) for r in REMAPS])
    assert bag.namespace == ""
    assert len(bag.topic("ego/odom")) == 151 and len(bag.topic("agents/odom")) == 62
    assert any(f"{STATUS_TOPIC} (std_msgs/msg/String)" in n and "Skipped 4 message(s)" in n
               for n in bag.notes)
    assert f"Read the bag's {EGO_TOPIC} as ego/odom." in bag.notes
    # log times are the receive times: 2 ms after the ego's stamps, 45 ms after the tracker's
    delays = {m.topic: log - m.stamp_ns for m, log in zip(bag.messages, bag.log_ns,
                                                          strict=True)}
    assert delays == {"ego/odom": 2_000_000, "agents/odom": 45_000_000}
    trigger, why = choose_trigger(bag)
    assert trigger == "rate" and "62 of 62 agent odometry messages" in why
    assert choose_trigger(bag, "lockstep") == ("lockstep", "as asked")


@pytest.mark.parametrize(("remap", "message"), [
    ("/localization/odom", "is not FROM:=TO"),
    (":=ego/odom", "is not FROM:=TO"),
    ("/localization/odom:=", "is not FROM:=TO"),
    ("/a:=b:=c", "is not FROM:=TO"),
    ("/localization/odom:=ego/odometry", "not a topic of the contract; remap onto one of"),
])
def test_a_malformed_remap_is_refused_with_an_example(remap, message):
    with pytest.raises(ReplayError, match=message):
        Remap.parse(remap)


@pytest.mark.parametrize(("remaps", "message"), [
    (["/perception/objects:=agents/odom"],
     "has no topic '/perception/objects' to remap; its topics: "
     "/localization/odom (nav_msgs/msg/Odometry), /perception/tracks "
     "(nav_msgs/msg/Odometry), /vehicle/status (std_msgs/msg/String)"),
    (["/vehicle/status:=ego/odom"],
     "/vehicle/status carries std_msgs/msg/String; ego/odom is nav_msgs/msg/Odometry"),
    ([f"{EGO_TOPIC}:=ego/odom", f"{EGO_TOPIC}:=agents/odom"], "is remapped twice"),
    ([f"{EGO_TOPIC}:=ego/odom", f"{TRACKS_TOPIC}:=ego/odom"], "Two ego odometry feeds"),
])
def test_a_remap_the_bag_cannot_take_lists_its_topics(foreign, remaps, message):
    with pytest.raises(ReplayError) as err:
        load_bag(foreign, [Remap.parse(r) for r in remaps])
    assert message in str(err.value)


def test_the_command_line_refuses_a_bad_remap_with_exit_2(foreign, capsys):
    assert cli_main(["replay", str(foreign), "--remap", "/localization/odom"]) == 2
    err = capsys.readouterr().err
    assert "pcpg replay: error: The remap '/localization/odom' is not FROM:=TO" in err
    assert cli_main(["replay", str(foreign), "--remap", "/nope:=ego/odom"]) == 2
    err = capsys.readouterr().err
    assert "its topics: /localization/odom (nav_msgs/msg/Odometry)" in err
    assert "Traceback" not in err
    assert cli_main(["replay", str(foreign), *(a for r in REMAPS for a in ("--remap", r)),
                     "--rate-hz", "0"]) == 2
    assert "A rate of 0 Hz is outside the nodes' rate_hz range [0.1, 100] Hz; choose " \
        "--rate-hz in it." in capsys.readouterr().err


def _status(msg, name: str) -> dict[str, str] | None:
    for s in msg.status:
        if s.name == name:
            return {kv.key: kv.value for kv in s.values}
    return None


def test_a_foreign_log_is_planned_once_per_period_with_both_agents(foreign, tmp_path, capsys):
    """The done-when of issue 15: ``pcpg replay --remap ... --out`` on the foreign log
    gives one command per decision period of the bag's time axis, each planned with the
    ego and both tracked agents (the recorded diagnostics' players), none a fallback; and
    the written bag replays to itself (same inputs, same outputs)."""
    out = tmp_path / "planned"
    args = ["replay", str(foreign), *(a for r in REMAPS for a in ("--remap", r)),
            "--rate-hz", "5", "--out", str(out)]
    assert cli_main(args) == 0
    report = capsys.readouterr().out
    assert "(open loop (predictor,corrector, rate)): 16 ticks, 112 messages" in report
    assert "decisions every 0.2 s (5 Hz) on the inputs' header times (every input has a " \
           "header stamp), fed in log-time order" in report
    assert "nothing to diff" in report and f"(written to {out})" in report
    written = read_bag(out)
    by_topic: dict[str, list] = {}
    for m in written:
        by_topic.setdefault(m.topic, []).append(m)
    # the inputs under their contract names, logged at their receive times
    assert len(by_topic["/ego/odom"]) == 151 and len(by_topic["/agents/odom"]) == 62
    assert all(m.stamp_ns - time_to_ns(m.msg.header.stamp) == 45_000_000
               for m in by_topic["/agents/odom"])
    # one command per period, from the first ego message (START_NS) to the last (3 s on)
    periods = [START_NS + k * 200_000_000 for k in range(16)]
    cmds = by_topic["/ego/cmd_accel"]
    assert len(cmds) == len(periods)
    assert all(abs(time_to_ns(m.msg.header.stamp) - t) <= 1000
               for m, t in zip(cmds, periods, strict=True))
    # each planned with the ego and both agents, by the predictor and the corrector
    for name in ("pcpg_predictor", "pcpg_corrector"):
        figures = [f for m in by_topic["/diagnostics"] if (f := _status(m.msg, name))]
        assert len(figures) == len(periods), name
        assert [int(f["players"]) for f in figures] == [3] * len(periods), name
        assert all(f["fallback"] == "" for f in figures), name
    predictions = by_topic["/pcpg/prediction"]
    assert all(list(m.msg.joint_names) == ["base_link", "track_12", "track_7"]
               for m in predictions)
    acc = np.array([[m.msg.accel.linear.x, m.msg.accel.linear.y] for m in cmds])
    assert np.isfinite(acc).all() and np.abs(acc).max() <= PlannerConfig().accel_max + 1e-9
    params = read_parameters(out)
    assert {k: params["run"][k] for k in ("trigger", "rate_hz", "time")} \
        == {"trigger": "rate", "rate_hz": 5.0, "time": "header"}
    # the written bag replays to itself: the same decisions from the same inputs
    again = replay(out)
    assert again.status == "match", again.report()
    assert len(again.ticks) == 16 and again.compared["ego/cmd_accel"] == 16
    assert [m.stamp_ns for m in again.outputs if m.topic == "ego/cmd_accel"] == again.ticks
    assert again.ticks == periods


def _commands(result) -> list[tuple[int, float, float]]:
    return [(time_to_ns(m.msg.header.stamp), m.msg.accel.linear.x, m.msg.accel.linear.y)
            for m in result.outputs if m.topic == "ego/cmd_accel"]


def test_a_looped_log_jumps_back_with_a_note_and_plans_each_loop_alike(tmp_path):
    """Stamps that go back 3.1 s (the log played twice, as a looped log is recorded) are a
    clock jump: one note, the nodes reset (their clock-jump WARN), and the second loop is
    planned as the first was, decision for decision."""
    bag = write_foreign_bag(tmp_path / "looped", seconds=3.0, loops=2)
    result = replay(bag, remaps=[Remap.parse(r) for r in REMAPS], rate_hz=5.0)
    jumps = [n for n in result.notes if "time jumps back by 3.063 s" in n]
    assert len(jumps) == 1, result.report()
    cmds = _commands(result)
    assert len(cmds) == 32 and len(result.ticks) == 32
    assert cmds[:16] == cmds[16:]  # the same stamps and the same commands, to the bit
    players = [int(f["players"]) for m in result.outputs if m.topic == "diagnostics"
               if (f := _status(m.msg, "pcpg_corrector"))]
    assert players == [3] * 32


def test_a_log_without_stamps_is_timed_by_its_log_times(tmp_path):
    """Header stamps all 0: the log (receive) times are the time axis, and the inputs are
    fed stamped with them (the tracker's then 45 ms behind its true time, as received)."""
    bag = write_foreign_bag(tmp_path / "unstamped", seconds=2.0, stamped=False)
    result = replay(bag, remaps=[Remap.parse(r) for r in REMAPS], rate_hz=5.0)
    assert any("on the inputs' log times (agents/odom of track_12, agents/odom of track_7, "
               "ego/odom of base_link stamped 0 more than once: not stamped)" in n
               for n in result.notes), result.report()
    assert result.parameters["run"]["time"] == "log"
    cmds = _commands(result)
    first = START_NS + 200_000_000  # the first ego is logged 2 ms after START_NS
    assert len(cmds) == 10  # float seconds at an epoch keep ~0.2 us: compared to 1 us
    assert all(abs(t - (first + k * 200_000_000)) <= 1000 for k, (t, *_) in enumerate(cmds))
    players = [int(f["players"]) for m in result.outputs if m.topic == "diagnostics"
               if (f := _status(m.msg, "pcpg_corrector"))]
    assert players == [3] * len(cmds)
