"""Items 8 and 10: the facade, the parameter schema, and a core free of ROS."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.errors import ConfigError
from pcpg_planner.core.params import describe, load_section, load_yaml_sections
from pcpg_planner.core.planner import Observation, PCPGPlanner

ROOT = Path(__file__).resolve().parents[2]


def _obs(aid, p, v):
    return Observation(id=aid, position=np.array(p, float), velocity=np.array(v, float))


def test_facade_step_returns_a_full_decision():
    planner = PCPGPlanner(PlannerConfig())
    ego = _obs("ego", [0, 0], [0, 5])
    other = _obs("v2", [0.5, 40], [0, -5])
    d = planner.step(0.0, ego, [other])
    assert d.command.shape == (2,) and np.all(np.abs(d.command) <= 3.0)
    assert d.prediction.ids == ("ego", "v2")
    assert d.prediction.positions.shape == (4, 2, 2)
    assert d.corrected.positions.shape == (4, 2, 2)
    diag = d.diagnostics
    assert diag.converged and diag.players == 2 and diag.iterations > 0
    assert diag.safe and np.isfinite(diag.margin) and diag.total_time > 0


def test_omega_is_measured_from_observed_velocities():
    planner = PCPGPlanner(PlannerConfig())
    d0 = planner.step(0.0, _obs("ego", [0, 0], [0, 5]), [_obs("v2", [0.5, 30], [0, -5])])
    predicted = d0.prediction.actions["v2"]
    actual = np.array([0.4, 1.0])
    v1 = np.array([0, -5]) + actual * 0.5
    d1 = planner.step(0.5, _obs("ego", [0, 2.5], [0, 5]),
                      [_obs("v2", [0.5, 27.5], v1)])
    assert d1.diagnostics.omega_norm == pytest.approx(np.linalg.norm(actual - predicted))
    # eq. 18: corrected = a+(t) + omega, in the box
    expect = np.clip(d1.prediction.actions["v2"] + (actual - predicted), -3, 3)
    np.testing.assert_allclose(d1.corrected.actions["v2"], expect)


def test_new_agent_starts_with_zero_omega():
    planner = PCPGPlanner(PlannerConfig())
    planner.step(0.0, _obs("ego", [0, 0], [0, 5]), [])
    d = planner.step(0.5, _obs("ego", [0, 2.5], [0, 5]), [_obs("new", [1, 30], [0, -5])])
    assert d.diagnostics.omega_norm == 0.0
    np.testing.assert_allclose(d.corrected.actions["new"], d.prediction.actions["new"])


def test_solver_exception_gives_the_braking_fallback(monkeypatch):
    planner = PCPGPlanner(PlannerConfig())

    def boom(*a, **k):
        raise RuntimeError("injected")

    monkeypatch.setattr(planner.solver, "solve", boom)
    d = planner.step(0.0, _obs("ego", [0, 0], [0, 5]), [_obs("v2", [0, 20], [0, -5])])
    assert "injected" in d.diagnostics.fallback and not d.diagnostics.safe
    np.testing.assert_allclose(d.command, [0.0, -3.0])  # brake along the velocity


def test_methods_differ_as_named():
    for m in ("pg", "pcpg", "pcpg-nominal"):
        PCPGPlanner(PlannerConfig(), method=m)
    with pytest.raises(ValueError, match=r"Unknown method 'foo'"):
        PCPGPlanner(PlannerConfig(), method="foo")


@pytest.mark.parametrize("key,value,match", [
    ("dt", -1.0, r"'planner.dt' = -1.0 is out of range; allowed \[0.01, 2\] s"),
    ("dt", "fast", r"'planner.dt' must be a number"),
    ("horizon_steps", 2.5, r"'planner.horizon_steps' must be an integer"),
    ("enforce_k2", 1, r"'planner.enforce_k2' must be a bool"),
    ("assumed_speed_mode", "random", r"'planner.assumed_speed_mode' = 'random' is not allowed"),
    ("bogus", 1.0, r"Unknown parameter 'planner.bogus'"),
])
def test_bad_values_are_refused_naming_key_value_and_range(key, value, match):
    with pytest.raises(ConfigError, match=match):
        load_section(PlannerConfig, {key: value}, where="planner")


def test_every_parameter_has_unit_range_and_reason():
    for info in describe(PlannerConfig):
        assert info.doc and len(info.doc) > 10, info.name
        if info.type in (int, float):
            assert info.lo is not None and info.hi is not None, info.name


def test_config_file_lists_every_key_with_its_default():
    sections = load_yaml_sections(ROOT / "config" / "oncoming.yaml")
    assert set(sections["planner"]) == {i.name for i in describe(PlannerConfig)}
    cfg = load_section(PlannerConfig, sections["planner"], where="planner")
    # Every value is the schema default except the ones the scenario chooses on purpose:
    # oncoming's reachable sets are the jerk sets (docs/results.md), the default the
    # ball; its d_d is 16 m (calibrated on seeds 100-101 for pg-known), the default 15.
    assert cfg == dataclasses.replace(PlannerConfig(), reach_set="jerk",
                                      comfort_distance=16.0)


def test_bad_yaml_file_is_refused(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    planner: {dt: 9.0}\n")
    from pcpg_sim.core.loader import load_scenario

    with pytest.raises(ConfigError, match=r"planner\.dt"):
        load_scenario("oncoming", bad)
    bad.write_text("just: [a list\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_yaml_sections(bad)


def test_core_imports_without_ros():
    code = textwrap.dedent("""
        import sys
        class Block:
            def find_spec(self, name, path=None, target=None):
                if name.split('.')[0] in ('rclpy', 'nav_msgs', 'geometry_msgs', 'std_msgs',
                                          'trajectory_msgs', 'rosidl_runtime_py'):
                    raise ImportError('ROS is blocked in this test: ' + name)
        sys.meta_path.insert(0, Block())
        import pcpg_planner.core.planner, pcpg_planner.core.solver, pcpg_planner.core.metrics
        import pcpg_sim.core.study, pcpg_sim.core.runner
        print('ok')
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_the_retired_safety_margin_is_refused_with_its_reason():
    from pcpg_planner.core.params import drop_retired

    assert "safety_margin" not in {f.name for f in dataclasses.fields(PlannerConfig)}
    with pytest.raises(ConfigError, match=r"'planner.safety_margin' was removed: .*'pcpg' "
                                          r"does, 'pcpg-nominal' does not"):
        load_section(PlannerConfig, {"safety_margin": True}, where="planner")
    # a bag's recorded parameters keep it: read without it, the rest unchanged
    kept, dropped = drop_retired(PlannerConfig, {"safety_margin": True, "dt": 0.25})
    assert dropped == ["safety_margin"] and kept == {"dt": 0.25}
    assert load_section(PlannerConfig, kept).dt == 0.25
