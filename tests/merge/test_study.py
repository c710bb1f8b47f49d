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
    rendered = subprocess.run([sys.executable, str(ROOT / "tools" / "render_merge_config.py")],
                              capture_output=True, text=True, check=True).stdout
    assert rendered == (ROOT / "config" / "merge.yaml").read_text()
