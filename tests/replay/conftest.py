"""Fixtures of the replay tests: the golden bags of bags/ and an oracle that plans a bag's
ticks with the ROS-free core (no nodes, no harness)."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

with warnings.catch_warnings():  # lark's DeprecationWarning, once, outside any test
    warnings.simplefilter("ignore", DeprecationWarning)
    import rosidl_generator_py  # noqa: F401

from pcpg_msgs_py import AGENTS_ODOM, CMD, EGO_ODOM, from_odometry
from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.params import drop_retired, load_section
from pcpg_planner.core.planner import PCPGPlanner
from pcpg_planner.nodes.adapters import to_core
from pcpg_sim.replay import load_bag

ROOT = Path(__file__).resolve().parents[2]
BAGS = ROOT / "bags"
GOLDEN_BAGS = sorted(p.parent for p in BAGS.glob("*/metadata.yaml")
                     if p.parent.name != "ngsim")  # bags/ngsim/ is another issue's


@pytest.fixture(scope="session")
def golden() -> Path:
    """The oncoming PCPG golden run (read only: copy it before changing it)."""
    path = BAGS / "oncoming_pcpg"
    assert (path / "metadata.yaml").exists(), "bags/oncoming_pcpg is missing: make bags"
    return path


def core_commands(bag: Path, config: PlannerConfig | None = None, method: str = "pcpg"):
    """Plan every tick of ``bag``'s odometry with a core predictor and corrector (two
    PCPGPlanner objects, as the two nodes hold); return (stamps ns, commands, the bag's
    recorded commands)."""
    loaded = load_bag(bag)
    if config is None:
        recorded, _ = drop_retired(PlannerConfig, loaded.parameters["planner"])
        config = load_section(PlannerConfig, recorded, where="planner")
    predictor, corrector = PCPGPlanner(config), PCPGPlanner(config, method=method)
    ticks = loaded.ticks
    ours = []
    for stamp in ticks:
        ego = next(to_core(from_odometry(m.msg)) for m in loaded.topic(EGO_ODOM)
               if m.stamp_ns == stamp)
        others = [to_core(from_odometry(m.msg)) for m in loaded.topic(AGENTS_ODOM)
                  if m.stamp_ns == stamp]
        t = stamp * 1e-9
        result = predictor.predict(t, ego, others)
        ours.append(corrector.correct(t, ego, others, result).command)
    recorded = {m.stamp_ns: (m.msg.accel.linear.x, m.msg.accel.linear.y)
                for m in loaded.topic(CMD)}
    return ticks, np.array(ours), np.array([recorded[t] for t in ticks])
