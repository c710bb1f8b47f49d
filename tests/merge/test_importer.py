"""The CommonRoad importer and the committed episode bags."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
BAGS = ROOT / "bags" / "ngsim"
DATA = ROOT.parent / "shared" / "data" / "commonroad_ngsim_us101_merge"
XML_12 = DATA / "USA_US101-12_1_T-1.xml"

#: SOURCE.md's merge table: episode -> (merger, merge step, steps)
DOCUMENTED = {
    "US101-9_1_v434": ("434", 41, 81), "US101-12_1_v284": ("284", 26, 35),
    "US101-12_1_v296": ("296", 41, 51), "US101-13_1_v97": ("97", 14, 41),
    "US101-23_1_v118": ("118", 35, 141), "US101-14_1_v63": ("63", 1, 67),
    "US101-18_1_v352": ("352", 29, 45), "US101-19_1_v452": ("452", 12, 64),
    "US101-28_1_v441": ("441", 39, 81), "US101-22_1_v668": ("668", 9, 143),
    "US101-22_1_v679": ("679", 22, 167), "US101-26_1_v6": ("6", 17, 33),
    "US101-26_1_v42": ("42", 42, 81), "US101-27_1_v340": ("340", 41, 44),
}


@pytest.mark.skipif(not XML_12.exists(), reason=f"{XML_12} is not on this machine")
def test_importer_finds_the_documented_mergers_of_12_1(tmp_path):
    from pcpg_sim.importer import find_mergers, import_files, read_episode

    mergers = find_mergers(XML_12)
    assert [(m.id, m.merge_step, m.start_role) for m in mergers] == [
        ("284", 26, "aux"), ("296", 41, "ramp")]
    done = import_files([XML_12], tmp_path)
    assert [p.name for _, p in done] == ["US101-12_1_v284", "US101-12_1_v296"]
    ep = read_episode(tmp_path / "US101-12_1_v296")
    assert ep.human_id == "296" and ep.merge_step == 41 and ep.steps == 51
    # the human enters lane 5 exactly at the documented step
    inside = [ep.in_target(p) for p in ep.human_positions]
    assert inside.index(True) == 41


def test_committed_bags_are_the_14_documented_episodes():
    from pcpg_sim.importer import read_episode

    names = sorted(p.name for p in BAGS.iterdir() if p.is_dir())
    assert names == sorted(DOCUMENTED)
    for name, (merger, step, steps) in DOCUMENTED.items():
        size = sum(f.stat().st_size for f in (BAGS / name).iterdir())
        assert size < 1_000_000, f"{name} is {size} bytes"
    ep = read_episode(BAGS / "US101-12_1_v284")
    assert (ep.human_id, ep.merge_step, ep.steps) == ("284", 26, 35)
    assert [ep.in_target(p) for p in ep.human_positions].index(True) == 26
    # sizes come from the bag's parameters (Odometry carries none): NGSIM feet in metres
    assert 3.0 < ep.human_size[0] < 6.0 and 1.4 < ep.human_size[1] < 2.5
    assert np.all(ep.sizes[:, 0] > 2.0) and np.all(ep.sizes[:, 1] > 1.0)
    assert {lane.role for lane in ep.lanes} >= {"main1", "main5", "aux"}
    # the human's recorded speed matches the finite difference of its positions
    v_fd = np.diff(ep.human_positions, axis=0) / ep.dt
    assert np.max(np.abs(v_fd - ep.human_velocities[1:])) < 0.5
