"""``pcpg merge-study`` on one committed episode: JSON shape and the outcome."""

from __future__ import annotations

import json
from pathlib import Path

from pcpg_sim.cli import main

ROOT = Path(__file__).resolve().parents[2]
EPISODE = "US101-26_1_v6"  # the shortest episode (3.2 s)


def test_merge_study_json_on_one_episode(capsys, tmp_path):
    status = main(["merge-study", "--episodes", EPISODE, "--json", "--out", str(tmp_path),
                   "--bags", str(ROOT / "bags" / "ngsim")])
    assert status == 0
    doc = json.loads(capsys.readouterr().out)
    assert list(doc) == ["episodes", "observations"] and len(doc["episodes"]) == 1
    row = doc["episodes"][0]
    assert {"id", "merged", "collision", "min_distance", "avg_speed", "human_min_distance",
            "human_avg_speed"} <= set(row)
    assert row["id"] == EPISODE
    assert row["merged"] is True and row["collision"] is False
    assert row["human_collision"] is False and row["human_merge_step"] == 17
    assert abs(row["avg_speed"] - row["human_avg_speed"]) <= 0.1 * row["human_avg_speed"]
    assert row["min_distance"] > 0.0
    assert (tmp_path / f"merge_{EPISODE}.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "merge.json").read_text()) == doc


def test_merge_study_refuses_an_unknown_episode(tmp_path):
    import pytest

    with pytest.raises(SystemExit, match="no episode 'nope'"):
        main(["merge-study", "--episodes", "nope", "--bags", str(ROOT / "bags" / "ngsim")])


def test_merge_config_is_the_rendered_schema():
    import subprocess
    import sys

    from pcpg_sim.commands.merge import load_merge_config

    planner, merge = load_merge_config()
    assert (planner.horizon_steps, planner.safe_distance, planner.assumed_speed_mode) == (
        3, 3.0, "current")
    assert (merge.longitudinal_scale, merge.max_players, merge.delta_t) == (2.5, 4, 3.0)
    assert (merge.merge_policy, merge.accept_lead_headway, merge.accept_lag_headway,
            merge.lane_change_time) == ("gap", 1.0, 1.0, 3.0)
    rendered = subprocess.run([sys.executable, str(ROOT / "tools" / "render_config.py"),
                               "merge"], capture_output=True, text=True, check=True).stdout
    assert rendered == (ROOT / "config" / "merge.yaml").read_text()


def test_study_merge_is_the_merge_study(capsys, tmp_path):
    """``pcpg study merge`` (the issue's spelling) gives merge-study's strict JSON."""
    # the golden budget: with merge.yaml's 0.2 s a loaded machine cuts solves short
    # differently in the two runs compared below
    argv = ["--episodes", EPISODE, "--json", "--bags", str(ROOT / "bags" / "ngsim"),
            "--set", "planner.time_budget=10"]
    assert main(["study", "merge", *argv, "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    doc = json.loads(text, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))
    row = doc["episodes"][0]
    for key, kind in (("id", str), ("merged", bool), ("collision", bool),
                      ("min_distance", float), ("avg_speed", float),
                      ("human_min_distance", float), ("human_avg_speed", float)):
        assert isinstance(row[key], kind), key
    assert row["id"] == EPISODE and row["merged"] is True and row["collision"] is False
    assert row["commit_reason"] in ("gap accepted", "deadline", "already in lane 5")
    assert (tmp_path / f"merge_{EPISODE}.png").stat().st_size > 10_000
    assert main(["merge-study", *argv]) == 0  # the alias: the same rows (but timing)
    again = json.loads(capsys.readouterr().out)["episodes"][0]
    timing = {"decision_time_avg_ms", "decision_time_max_ms"}
    assert {k: v for k, v in again.items() if k not in timing} == {
        k: v for k, v in row.items() if k not in timing}


def test_study_merge_refuses_what_does_not_apply():
    import pytest

    with pytest.raises(SystemExit, match="--runs"):
        main(["study", "merge", "--runs", "5"])
    with pytest.raises(SystemExit, match="--seed"):
        main(["study", "merge", "--seed", "3"])
    with pytest.raises(SystemExit, match="one method"):
        main(["study", "merge", "--methods", "pg,pcpg"])
    with pytest.raises(SystemExit, match="merge' only"):
        main(["study", "oncoming", "--episodes", EPISODE])


def test_study_merge_set_overrides_a_parameter(capsys):
    """``--set`` reaches the merge set-up (a variant is one command) and is recorded."""
    argv = ["study", "merge", "--episodes", EPISODE, "--json", "--bags",
            str(ROOT / "bags" / "ngsim")]
    assert main([*argv, "--set", "scenario.merge_policy=immediate"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["overrides"] == {"scenario.merge_policy": "immediate"}
    row = doc["episodes"][0]
    assert (row["commit_step"], row["commit_reason"]) == (0, "policy immediate")
    assert main(argv) == 0  # the file's policy: 'gap', committing later for a reason
    row = json.loads(capsys.readouterr().out)["episodes"][0]
    assert row["commit_step"] > 0 and row["commit_reason"] != "policy immediate"


def test_study_merge_set_refuses_a_bad_value(capsys):
    argv = ["study", "merge", "--episodes", EPISODE, "--bags", str(ROOT / "bags" / "ngsim")]
    assert main([*argv, "--set", "scenario.longitudinal_scale=30"]) == 2
    err = capsys.readouterr().err
    assert "scenario.longitudinal_scale" in err and "[1, 10]" in err
    assert main([*argv, "--set", "scenario.nope=1"]) == 2
    assert "Unknown parameter 'scenario.nope'" in capsys.readouterr().err
    assert main([*argv, "--set", "nope.key=1"]) == 2
    assert "'planner.KEY' or 'scenario.KEY'" in capsys.readouterr().err


def _run(name: str, *, human: float, pcpg: float, merged: bool = True,
         collision: bool = False, speed: tuple[float, float] = (15.0, 15.0),
         merge_step: int = 30, human_all: float | None = None,
         pcpg_all: float | None = None):
    """A hand-made run: ``human``/``pcpg`` the minimum distances after step 0, ``*_all``
    those over every step (default the same)."""
    from types import SimpleNamespace as Ns

    return Ns(episode=Ns(id=name, merge_step=merge_step, dt=0.1),
              human=Ns(min_distance=human if human_all is None else human_all,
                       min_distance_judged=human, avg_speed=speed[0]),
              pcpg=Ns(min_distance=pcpg if pcpg_all is None else pcpg_all,
                      min_distance_judged=pcpg, merged=merged, collision=collision,
                      avg_speed=speed[1]))


def test_observations_count_the_done_when_items():
    """Hand-made runs: larger or within 0.05 m counts as not worse (observation 2, over
    the critical episodes and those of them with a window); 10% is the speed line."""
    from pcpg_sim.commands.merge import load_merge_config, observations, observations_text

    _, mc = load_merge_config()  # critical_gap 15 m, min_window 1.5 s, distance_tie 0.05
    runs = [_run("a", human=5.0, pcpg=6.0),
            # equal over every step (the shared step 0); after it, 0.04 m short: a tie
            _run("tie", human=12.00, pcpg=11.96, human_all=11.55, pcpg_all=11.55),
            _run("b", human=7.0, pcpg=4.6, speed=(10.0, 11.2)),  # +12%
            _run("open", human=22.0, pcpg=15.0),  # not safety-critical
            _run("late", human=3.0, pcpg=9.0, merged=False, merge_step=5),  # no window
            _run("hit", human=4.0, pcpg=4.5, collision=True, speed=(15.0, 13.6)),  # -9.3%
            _run("short", human=8.0, pcpg=7.94)]  # 0.06 m short: worse
    obs = observations(runs, mc)
    assert (obs["episodes"], obs["merged_safe"]) == (7, 5)
    assert (obs["real_window"], obs["real_window_merged_safe"]) == (6, 5)
    assert (obs["critical"], obs["critical_not_worse"]) == (6, 4)
    assert (obs["critical_wins"], obs["critical_ties"]) == (3, 1)
    assert obs["critical_worse"] == ["b", "short"]
    assert (obs["critical_window"], obs["critical_window_not_worse"]) == (5, 3)
    # the old wording: strictly larger over every step; the tie is not
    assert (obs["critical_larger_all_steps"], obs["critical_window_larger_all_steps"]) \
        == (3, 2)
    assert obs["speed_within_10pct"] == 6
    assert obs["speed_diff_pct"] == [-9.3, 12.0]
    text = observations_text(obs, mc)
    assert "in 4 of 6 safety-critical" in text and "in 3 of the 5 of them" in text
    assert "worse: b, short" in text
