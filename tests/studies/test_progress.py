"""The studies' progress bar (tqdm on stderr): runs done, collisions so far and the ETA,
never on stdout, so ``--json`` stays one parseable document."""

from __future__ import annotations

import io
import json
import re

from pcpg_sim.cli import main as pcpg_main
from pcpg_sim.core.study import Progress, StudyRow


def _row(run: int, collision: bool) -> StudyRow:
    return StudyRow(method="pg", run=run, seed=0, sample={}, metrics={"collision": collision})


def test_the_bar_counts_runs_and_collisions_so_far():
    buf = io.StringIO()
    with Progress(4, enabled=True, file=buf) as bar:
        for run, hit in enumerate((True, False, True)):
            bar.update(_row(run, hit))
        bar.bar.refresh()
        assert (bar.done, bar.collisions) == (3, 2)
        frames = buf.getvalue().split("\r")
        assert "3/4" in frames[-1] and "collisions=2" in frames[-1]
        assert re.search(r"\d\d:\d\d<\d\d:\d\d", frames[-1])  # elapsed < ETA
    assert Progress(4, enabled=False, file=(quiet := io.StringIO())).bar.disable
    assert quiet.getvalue() == ""


def test_json_output_parses_and_the_bar_shows_the_collisions(capsys):
    """Three pg runs of the oncoming study (run 2 collides) with the bar forced on:
    stdout is the JSON document, stderr's last frame has 3/3 runs and 1 collision."""
    code = pcpg_main(["study", "oncoming", "--runs", "3", "--methods", "pg", "--workers", "1",
                      "--json", "--progress"])
    assert code == 0
    out, err = capsys.readouterr()
    doc = json.loads(out)
    assert doc["methods"]["pg"]["collisions"] == 1
    last = err.strip().split("\r")[-1]
    assert "3/3" in last and "collisions=1" in last, err
    assert "run/s" not in out  # the bar never writes on stdout


def test_json_without_progress_writes_no_bar(capsys):
    assert pcpg_main(["study", "oncoming", "--runs", "1", "--methods", "pg", "--workers", "1",
                      "--json"]) == 0
    out, err = capsys.readouterr()
    json.loads(out)
    assert "collisions=" not in err
