"""The replay harness: it catches a real change at its first tick, replays odometry-only
and truncated bags, skips what it does not know with a note, and its command exits
0 / 1 / 2 on match / divergence / unusable bag."""

from __future__ import annotations

import dataclasses
import math
import shutil

import numpy as np
import pytest
from std_msgs.msg import String

from pcpg_msgs_py import BagWarning, BagWriter, read_bag, read_parameters
from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.errors import ConfigError
from pcpg_planner.core.params import drop_retired, load_section
from pcpg_sim.cli import main as cli_main
from pcpg_sim.replay import (
    ReplayError,
    Tolerance,
    closed_loop,
    flatten,
    load_bag,
    parse_tolerance,
    replay,
    update,
)

from .conftest import core_commands
from .odom_only_bag import NAMESPACE, write_odom_only_bag

pytestmark = pytest.mark.ros

K1 = 2.0  # the altered planner parameter (the bags have 2.94 m/s^3)


@pytest.fixture(scope="module")
def first_changed_tick(golden) -> int:
    """The first tick whose command changes with planner.k1 = K1, found by the ROS-free
    core alone (no nodes, no harness) on the golden bag's odometry."""
    _ticks, ours, recorded = core_commands(golden)
    np.testing.assert_allclose(ours, recorded, rtol=0, atol=1e-9)  # the core = the nodes
    params, _ = drop_retired(PlannerConfig, load_bag(golden).parameters["planner"])
    altered = dataclasses.replace(load_section(PlannerConfig, params), k1=K1)
    _, changed, _ = core_commands(golden, altered)
    differs = np.flatnonzero(np.abs(changed - recorded).max(axis=1) > 1e-6)
    assert differs.size, "k1 must change the golden run's commands"
    return int(differs[0])


def test_a_changed_parameter_is_caught_at_its_first_divergent_tick(golden,
                                                                   first_changed_tick):
    assert first_changed_tick > 0  # a later tick: the margin binds from there
    result = replay(golden, overrides={"planner.k1": K1})
    assert result.exit_code == 1
    report = result.report()
    assert "planner.k1 2.94 -> 2.0" in report
    # K1 changes the reachable sets from the first tick with an observed omega (tick 1;
    # at tick 0 the other is bounded by the action box alone): the margin the corrector
    # reports changes there...
    assert (result.first.tick, result.first.field) == (
        1, "status[pcpg_corrector].values.margin_m")
    assert "FIRST DIVERGENCE at tick 1 (t = 0.500 s), topic diagnostics" in report
    # ...and the ego's command at the tick the oracle says
    cmd = [d for d in result.divergences if d.topic == "ego/cmd_accel"]
    assert cmd[0].tick == first_changed_tick
    assert f"ego/cmd_accel: {len(cmd)} field(s) differ over" in report
    assert f"from tick {first_changed_tick}" in report
    # with the margin figure ignored, the first divergence is that tick
    quiet = replay(golden, overrides={"planner.k1": K1},
                   tolerances=[parse_tolerance("diagnostics:*.margin_m=ignore")])
    first = quiet.first
    assert first.tick == first_changed_tick
    assert first.topic == "pcpg/corrected_prediction"
    assert abs(first.expected - first.got) > 1e-6
    assert f"FIRST DIVERGENCE at tick {first_changed_tick} " in quiet.report()
    assert f"expected {first.expected!r}, got {first.got!r}" in quiet.report()


def test_odometry_only_bag_gives_a_command_for_every_tick(tmp_path):
    bag = write_odom_only_bag(tmp_path / "av", ticks=20)
    assert {m.topic for m in read_bag(bag)} == {f"{NAMESPACE}/ego/odom",
                                                 f"{NAMESPACE}/agents/odom"}
    # the bag has no parameters: schema defaults, except the 0.2 s time budget, which on a
    # loaded machine cuts a tick short and makes it depend on timing (bags/README.md);
    # the self-replay below needs outputs that depend on the code alone
    result = replay(bag, out=tmp_path / "out", overrides={"planner.time_budget": 10.0})
    assert result.exit_code == 0 and result.status == "nothing to diff"
    assert any("holds no parameters" in n for n in result.notes)
    assert any("planner.time_budget 0.2 -> 10.0" in n for n in result.notes)
    cmds = [m for m in result.outputs if m.topic == "ego/cmd_accel"]
    assert [m.stamp_ns for m in cmds] == result.ticks and len(cmds) == 20
    acc = np.array([[m.msg.accel.linear.x, m.msg.accel.linear.y] for m in cmds])
    assert np.isfinite(acc).all() and np.abs(acc).max() <= PlannerConfig().accel_max + 1e-9
    assert np.abs(acc).max() > 0.1  # the planner reacts to the two cars
    # the written bag holds the inputs, parameters and outputs under the bag's namespace
    out = read_bag(tmp_path / "out", topics=[f"{NAMESPACE}/ego/cmd_accel"])
    assert [m.msg.accel.linear.x for m in out] == acc[:, 0].tolist()
    assert read_parameters(tmp_path / "out")["planner"]["dt"] == 0.5
    # and it replays to itself, as the core alone plans it
    again = replay(tmp_path / "out")
    assert again.status == "match", again.report()
    _, ours, recorded = core_commands(tmp_path / "out")
    np.testing.assert_allclose(ours, recorded, rtol=0, atol=1e-9)



def test_the_nothing_to_diff_line_names_the_out_folder_when_given(tmp_path, capsys):
    """Issue 18: with --out the report says where the outputs went, not to use --out."""
    bag = write_odom_only_bag(tmp_path / "av", ticks=3)
    assert cli_main(["replay", str(bag)]) == 0
    without = capsys.readouterr().out
    assert "nothing to diff" in without and "(write them with --out)" in without
    out = tmp_path / "replayed"
    assert cli_main(["replay", str(bag), "--out", str(out)]) == 0
    given = capsys.readouterr().out
    assert "nothing to diff" in given and "write them with --out" not in given
    assert f"(written to {out})" in given
    assert (out / "metadata.yaml").exists()

def _copy_bag(src, dst, *, chunk_size=4096, extra=()):
    """Rewrite ``src`` message by message (small chunks), adding ``extra`` messages."""
    with BagWriter(dst, chunk_size=chunk_size) as writer:
        writer.write_parameters(read_parameters(src))
        for m in read_bag(src):
            if m.topic != "/pcpg/parameters":
                writer.write(m.topic, m.msg, m.stamp_ns)
        for topic, msg, stamp in extra:
            writer.write(topic, msg, stamp)
    return dst


def test_a_bag_logged_at_receive_times_replays_as_one_logged_at_its_stamps(golden, tmp_path):
    """The recorder logs at receive times (ros_run.Recorder); the golden bags were logged
    at their stamps. The replay reads the header stamps, so the log times change nothing:
    here the inputs are logged a tick early (a recorder whose clock lags) and the outputs
    a tick late, which interleaves the ticks in log order, and the bag still MATCHes."""
    dt = 500_000_000
    moved = tmp_path / "receive_times"
    with BagWriter(moved) as writer:
        writer.write_parameters(read_parameters(golden))
        for m in read_bag(golden):
            if m.topic == "/pcpg/parameters":
                continue
            inputs = ("/clock", "/ego/odom", "/agents/odom")
            writer.write(m.topic, m.msg, max(0, m.stamp_ns + (-dt if m.topic in inputs
                                                            else dt)))
    order = [m.topic for m in read_bag(moved)][:8]
    assert order != [m.topic for m in read_bag(golden)][:8]  # the log order did change
    result = replay(moved)
    assert result.status == "match", result.report()
    assert result.compared["ego/cmd_accel"] == 30


def test_truncated_bag_replays_up_to_its_last_complete_message(golden, tmp_path):
    bag = _copy_bag(golden, tmp_path / "killed")
    (bag / "metadata.yaml").unlink()  # the recorder was killed: no metadata, file cut
    (mcap,) = bag.glob("*.mcap")
    mcap.write_bytes(mcap.read_bytes()[: int(0.55 * mcap.stat().st_size)])
    with pytest.warns(BagWarning, match="read in part"):
        result = replay(bag)
    assert result.exit_code == 0, result.report()
    assert 5 < len(result.ticks) < 30
    assert any("truncated" in n for n in result.notes)
    with pytest.warns(BagWarning, match="read in part"):
        kept = load_bag(bag)
        changed = replay(bag, overrides={"planner.k1": K1})
    assert result.compared["ego/cmd_accel"] == len(kept.topic("ego/cmd_accel")) > 5
    assert changed.exit_code == 1  # comparing is live on a truncated bag too


def test_unknown_topics_and_types_are_skipped_with_a_note(golden, tmp_path):
    bag = _copy_bag(golden, tmp_path / "extra", chunk_size=64 * 1024,
                    extra=[("/chatter", String(data="hi"), k * 500_000_000) for k in range(3)])
    result = replay(bag)
    assert result.status == "match", result.report()
    assert "Skipped 3 message(s) on /chatter (std_msgs/msg/String): not a contract topic." \
        in result.notes


def test_a_type_rclpy_does_not_know_is_skipped_with_a_note(golden, tmp_path):
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    tf = store.types["tf2_msgs/msg/TFMessage"](transforms=[])
    bag = tmp_path / "tf"
    with BagWriter(bag) as writer:
        for m in read_bag(golden):
            writer.write(m.topic, m.msg, m.stamp_ns)
        writer.add_connection("/tf", "tf2_msgs/msg/TFMessage")
        # BagWriter takes rclpy messages only; write the CDR bytes the rosbags way
        writer._writer.write(writer._connections["/tf"], 0,
                             store.serialize_cdr(tf, "tf2_msgs/msg/TFMessage"))
    with pytest.warns(BagWarning, match="unknown type 'tf2_msgs/msg/TFMessage'"):
        result = replay(bag)
    assert result.status == "match", result.report()
    assert any("tf2_msgs/msg/TFMessage" in n for n in result.notes)


@pytest.mark.parametrize(("nodes", "compared"), [
    (("corrector",), {"pcpg/corrected_prediction": 30, "ego/cmd_accel": 30, "diagnostics": 30}),
    (("predictor",), {"pcpg/prediction": 30, "diagnostics": 30}),
])
def test_one_node_alone_replays(golden, nodes, compared):
    result = replay(golden, nodes=nodes)
    assert result.status == "match", result.report()
    assert result.compared == compared


def test_update_rewrites_a_golden_on_purpose(golden, tmp_path):
    bag = tmp_path / "oncoming_pcpg"
    shutil.copytree(golden, bag)
    changed = update(bag, overrides={"planner.k1": K1})
    assert changed.divergences  # what changed
    assert read_parameters(bag)["planner"]["k1"] == K1
    assert [p.name for p in bag.glob("*.mcap")] == ["oncoming_pcpg.mcap"]
    assert replay(bag).status == "match"
    assert replay(bag, overrides={"planner.k1": 2.94}).exit_code == 1


def test_closed_loop_re_simulates_the_run(golden, first_changed_tick):
    same = closed_loop(golden)
    assert same.status == "match", same.report()
    assert same.compared == {"trajectory": 30}
    changed = closed_loop(golden, overrides={"planner.k1": K1})
    assert changed.first.tick == first_changed_tick
    assert changed.first.field.startswith("command.")


def test_cli_exit_codes(golden, tmp_path, capsys):
    assert cli_main(["replay", str(golden)]) == 0
    assert "MATCH" in capsys.readouterr().out
    params = tmp_path / "k1.yaml"
    params.write_text(f"/**:\n  ros__parameters:\n    planner:\n      k1: {K1}\n")
    assert cli_main(["replay", str(golden), "--params", str(params)]) == 1
    assert "FIRST DIVERGENCE at tick 1" in capsys.readouterr().out  # K1 acts from tick 1
    assert cli_main(["replay", str(tmp_path / "nowhere")]) == 2
    assert "does not exist" in capsys.readouterr().err
    with BagWriter(tmp_path / "chatter") as writer:
        writer.write("/chatter", String(data="hi"), 0)
    assert cli_main(["replay", str(tmp_path / "chatter")]) == 2
    assert "holds no ego/odom message" in capsys.readouterr().err
    assert cli_main(["replay", str(golden), "--nodes", "planner"]) == 2
    assert cli_main(["replay", str(golden), "--tolerance", "oops"]) == 2


def test_bag_without_ego_odometry_is_unusable(tmp_path):
    with BagWriter(tmp_path / "empty") as writer:
        writer.write("/chatter", String(data="hi"), 0)
    with pytest.raises(ReplayError, match="holds no ego/odom message"):
        replay(tmp_path / "empty")


def test_tolerances_parse_and_refuse():
    assert parse_tolerance("ego/cmd_accel:*=1e-4") == ("ego/cmd_accel:*", Tolerance(1e-4))
    assert parse_tolerance("diagnostics:*.potential=ignore")[1].ignore
    assert parse_tolerance("*=exact")[1] == Tolerance(0.0)
    for bad in ("1e-6", "x=-1", "x=big", "x=nan"):
        with pytest.raises(ConfigError, match="Tolerance"):
            parse_tolerance(bad)


def test_fields_are_named_by_what_they_are(golden):
    loaded = load_bag(golden)
    pred = flatten(loaded.topic("pcpg/prediction")[3].msg)
    assert "points[0].transforms[v2].translation.x" in pred
    assert pred["points.len"] == 4
    diag = flatten(loaded.topic("diagnostics")[1].msg)
    names = {k.split("]")[0] for k in diag if k.startswith("status[")}
    assert names <= {"status[pcpg_predictor", "status[pcpg_corrector"}
    margin = [v for k, v in diag.items() if k.endswith(".values.margin_m")]
    assert all(isinstance(v, float) and not math.isnan(v) for v in margin)
