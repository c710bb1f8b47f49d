"""Contract over the scenario registry: every registered scenario runs a few ticks through
the ROS nodes, records a bag, and that bag replays MATCH; its parameter file is what the
registry renders."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from pcpg_msgs_py import CMD, read_parameters
from pcpg_planner.core.params import load_yaml_sections
from pcpg_sim.core.loader import default_config_path
from pcpg_sim.core.scenarios import SCENARIOS, Kind
from pcpg_sim.replay import BAGS_DIR, GOLDEN_BUDGET, merge_closed_loop, replay

ROOT = Path(__file__).resolve().parents[2]
TICKS = 3


def _few_ticks_config(name: str, directory: Path) -> Path:
    """``config/<name>.yaml`` cut to ``TICKS`` decisions, with the golden time budget (so
    no tick depends on machine load)."""
    sections = load_yaml_sections(default_config_path(name))
    sections["planner"]["time_budget"] = GOLDEN_BUDGET
    sections["scenario"]["duration"] = TICKS * sections["planner"]["dt"]
    path = directory / f"{name}.yaml"
    doc = {"/**": {"ros__parameters": {k: v for k, v in sections.items() if k}}}
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def _record(name: str, bag: Path, tmp_path: Path) -> int:
    """Run scenario ``name`` for a few ticks through the nodes into ``bag``; the ticks."""
    entry = SCENARIOS[name]
    if entry.kind is Kind.SAMPLED:
        from pcpg_sim.ros_run import run_ros

        ran = run_ros(name, seed=0, run=0, method="pcpg",
                      config=_few_ticks_config(name, tmp_path), record=bag, markers=False,
                      timeout=60.0, prediction_timeout=60.0)  # as the golden runs wait
        assert ran.summary["unanswered_ticks"] == 0
        return int(ran.summary["ticks"])
    episodes = sorted(p.parent for p in (BAGS_DIR / str(entry.episodes)).glob("*/metadata.yaml"))
    assert episodes, f"no episode of {name} in bags/{entry.episodes}"
    result = merge_closed_loop(episodes[0], steps=TICKS, out=bag)
    assert result.status == "match", result.report()  # the nodes agree with the study
    return len(result.ticks)


@pytest.mark.ros
@pytest.mark.parametrize("name", list(SCENARIOS))
def test_each_scenario_runs_records_and_replays_to_match(name, tmp_path):
    bag = tmp_path / f"{name}_bag"
    ticks = _record(name, bag, tmp_path)
    assert ticks == TICKS
    assert read_parameters(bag)["planner"]["time_budget"] == GOLDEN_BUDGET
    result = replay(bag)
    assert result.status == "match", result.report()
    assert result.compared[CMD] == TICKS and len(result.ticks) == TICKS


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_each_config_file_is_what_the_registry_renders(name):
    rendered = subprocess.run([sys.executable, str(ROOT / "tools" / "render_config.py"), name],
                              capture_output=True, text=True, check=True).stdout
    assert rendered == (ROOT / "config" / f"{name}.yaml").read_text()


def test_the_registry_holds_every_scenario_module():
    modules = {p.stem for p in (ROOT / "src/pcpg_sim/pcpg_sim/core/scenarios").glob("*.py")}
    assert set(SCENARIOS) == {m for m in modules - {"__init__", "base"}
                              if not m.startswith("_")}  # _name: a scenario's helpers
    assert {n: s.kind for n, s in SCENARIOS.items()} == {
        "highway4": Kind.SAMPLED, "highway_merge": Kind.SAMPLED,
        "intersection": Kind.SAMPLED, "intersection_turns": Kind.SAMPLED,
        "merge": Kind.RECORDED,
        "oncoming": Kind.SAMPLED, "oncoming_arc": Kind.SAMPLED}
