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
    assert list(doc) == ["episodes"] and len(doc["episodes"]) == 1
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
            merge.lane_change_time, merge.line_up) == ("gap", 1.0, 1.0, 3.0, False)
    rendered = subprocess.run([sys.executable, str(ROOT / "tools" / "render_merge_config.py")],
                              capture_output=True, text=True, check=True).stdout
    assert rendered == (ROOT / "config" / "merge.yaml").read_text()


def test_study_merge_is_the_merge_study(capsys, tmp_path):
    """``pcpg study merge`` (the issue's spelling) gives merge-study's strict JSON."""
    argv = ["--episodes", EPISODE, "--json", "--bags", str(ROOT / "bags" / "ngsim")]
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
    with pytest.raises(SystemExit, match="one method"):
        main(["study", "merge", "--methods", "pg,pcpg"])
    with pytest.raises(SystemExit, match="merge' only"):
        main(["study", "oncoming", "--episodes", EPISODE])
