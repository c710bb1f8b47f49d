"""Issue 16's API frictions, each documented answer in the README ("Library API", "Issue
16's API frictions, where each is answered") that tests/core/test_library_api.py does not
already hold: a lane latched at first sight and replaced by ``set_lane``, the footprint
read only with the cover on, the paper's point model in the Table I files, and the
merge files' scaled lane frame said in their headings."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pcpg_planner import Observation, PCPGPlanner, PlannerConfig
from pcpg_planner.core.params import load_yaml_sections

ROOT = Path(__file__).resolve().parents[2]


def test_a_lane_is_latched_at_first_sight_and_kept_until_set_lane() -> None:
    planner = PCPGPlanner(PlannerConfig())
    ego = Observation("ego", position=np.zeros(2), velocity=np.array([0.0, 5.0]))
    # along Observation.heading where given (here across its velocity), else the velocity
    told = Observation("told", position=np.array([3.0, 20.0]), velocity=np.array([1.0, -5.0]),
                       heading=np.array([0.0, -2.0]))
    drift = Observation("drift", position=np.array([-3.0, 30.0]), velocity=np.array([3.0, 4.0]))
    planner.step(0.0, ego, [told, drift])
    point, direction = planner.lanes["told"]
    assert np.allclose(point, [3.0, 20.0]) and np.allclose(direction, [0.0, -1.0])
    point, direction = planner.lanes["drift"]
    assert np.allclose(point, [-3.0, 30.0]) and np.allclose(direction, [0.6, 0.8])
    # kept: a later observation elsewhere, heading elsewhere, does not move it
    moved = Observation("drift", position=np.array([0.0, 34.0]), velocity=np.array([-4.0, 0.0]),
                        heading=np.array([1.0, 0.0]))
    planner.step(0.5, ego, [told, moved])
    point, direction = planner.lanes["drift"]
    assert np.allclose(point, [-3.0, 30.0]) and np.allclose(direction, [0.6, 0.8])
    planner.set_lane("drift", (1.0, 0.0), (0.0, 1.0))  # the caller's lane replaces it
    point, direction = planner.lanes["drift"]
    assert np.allclose(point, [1.0, 0.0]) and np.allclose(direction, [0.0, 1.0])


@pytest.mark.parametrize("circles", [1, 3])
def test_the_footprint_is_read_only_with_the_cover_on(circles: int) -> None:
    """Ego and leader 6.5 m apart (centres), both 2 m or both 5 m long: the point model (1
    circle) decides the same whatever the sizes (safe, d_safe 4 m), the cover (3) finds
    the short cars safe and no safe strategy for the long ones (1.3 m circles)."""
    cfg = PlannerConfig().replace(footprint_circles=circles)
    ego = Observation("ego", position=np.zeros(2), velocity=np.array([0.0, 5.0]))
    cmds = []
    for length in (2.0, 5.0):
        planner = PCPGPlanner(cfg)
        lead = Observation("lead", position=np.array([0.0, 6.5]), velocity=np.array([0.0, 5.0]),
                           length=length, width=2.0)
        planner.set_agent("ego", length=length, width=2.0)
        cmds.append(planner.step(0.0, ego, [lead]))
    same = np.array_equal(cmds[0].command, cmds[1].command)
    safe = [d.diagnostics.safe for d in cmds]
    if circles == 1:
        assert same and safe == [True, True]
    else:
        assert not same and safe == [True, False]
        assert cmds[1].diagnostics.margin < -0.5


@pytest.mark.parametrize("name", ["oncoming", "intersection", "merge", "highway_merge"])
def test_the_table_i_files_keep_the_paper_point_model(name: str) -> None:
    cfg = PlannerConfig.from_yaml(ROOT / "config" / f"{name}.yaml")
    assert cfg.footprint_circles == 1
    assert PlannerConfig.from_yaml(ROOT / "config" / "oncoming_arc.yaml").footprint_circles == 3


@pytest.mark.parametrize("name", ["merge", "merge_patient", "highway_merge"])
def test_the_merge_files_say_their_scaled_lane_frame(name: str) -> None:
    text = (ROOT / "config" / f"{name}.yaml").read_text()
    heading = text[:text.index("/**:")]
    assert "scaled lane frame" in heading and "kappa" in heading and "2.5" in heading
    scenario = load_yaml_sections(ROOT / "config" / f"{name}.yaml")["scenario"]
    assert scenario["longitudinal_scale"] == 2.5
