"""``pcpg replay bags/ngsim/EPISODE --closed-loop``: a merge episode through the real
predictor and corrector node classes gives the ROS-free study's outcome, and the
comparison reports a divergence when the two disagree."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from pcpg_sim.cli import main as cli_main
from pcpg_sim.core import merge as merge_core
from pcpg_sim.replay import MERGE_DISTANCE_TOLERANCE, merge_closed_loop

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parents[2]
EPISODE = ROOT / "bags" / "ngsim" / "US101-26_1_v6"  # the shortest episode: 33 steps


def test_merge_episode_through_the_nodes_matches_the_study():
    result = merge_closed_loop(EPISODE)
    study, nodes = result.merge_runs
    assert result.exit_code == 0 and result.divergences == []
    assert len(result.ticks) == study.episode.steps - 1 == 32
    # the nodes pose and solve the very games of the study: same trajectory
    assert np.max(np.hypot(*(study.positions - nodes.positions).T)) < 1e-6
    assert nodes.pcpg.merged is study.pcpg.merged is True
    assert nodes.pcpg.collision is study.pcpg.collision is False
    assert abs(nodes.pcpg.min_distance - study.pcpg.min_distance) <= MERGE_DISTANCE_TOLERANCE
    assert nodes.commit_step == study.commit_step is not None
    assert nodes.pcpg.merge_step == study.pcpg.merge_step
    assert any(len(p) > 0 for p in nodes.players)  # the TTC rule chose players


def test_a_disagreeing_study_is_a_divergence(monkeypatch, capsys):
    """The comparison can fail: against a study whose minimum distance is 1 m larger
    (everything else as it is) the command reports the field and exits 1."""
    real = merge_core.run_episode

    def other(*args, **kwargs):
        run = real(*args, **kwargs)
        pcpg = dataclasses.replace(run.pcpg, min_distance=run.pcpg.min_distance + 1.0)
        return dataclasses.replace(run, pcpg=pcpg)

    monkeypatch.setattr(merge_core, "run_episode", other)
    status = cli_main(["replay", str(EPISODE), "--closed-loop"])
    out = capsys.readouterr().out
    assert status == 1, out
    assert "FIRST DIVERGENCE" in out and "outcome, field min_distance" in out
    # a looser tolerance given on the command line accepts it
    status = cli_main(["replay", str(EPISODE), "--closed-loop",
                       "--tolerance", "outcome:min_distance=1.5"])
    assert status == 0, capsys.readouterr().out


def test_the_lane_references_reach_the_nodes_as_messages(monkeypatch):
    """The merge decision travels on pcpg/lane_references only: with the nodes' handling
    of that topic switched off, the nodes' ego keeps the lane it started in and does not
    merge, while the study (which sets the references itself) does."""
    from pcpg_planner.nodes import adapters

    monkeypatch.setattr(adapters, "apply_lane_references", lambda *args, **kwargs: None)
    result = merge_closed_loop(EPISODE)
    study, nodes = result.merge_runs
    assert study.pcpg.merged is True and nodes.pcpg.merged is False
    assert result.exit_code == 1
    assert result.divergences[0].field == "merged"


def test_ticks_without_a_safe_strategy_are_counted_through_the_nodes():
    """12_1 v296 has ticks where the corrector finds no safe strategy: the node run reads
    them from the corrector's diagnostics, and they are the study's."""
    result = merge_closed_loop(ROOT / "bags" / "ngsim" / "US101-12_1_v296")
    study, nodes = result.merge_runs
    assert result.exit_code == 0, result.report()
    assert nodes.unsafe_ticks == study.unsafe_ticks > 0
