"""The library API of issue 16: configs from parameter files with overrides, per-agent
settings (desired speed, theta, footprint, model), mixed agent models, the player cap and
the shared problem cache, all through ``pcpg_planner``'s public names."""

from __future__ import annotations

import dataclasses
import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from pcpg_planner import (
    ConfigError,
    CostParams,
    Model,
    Observation,
    PCPGError,
    PCPGPlanner,
    PlannerConfig,
    ProblemCache,
    nearest_players,
)
from pcpg_planner.core.params import load_section, load_yaml_sections

ROOT = Path(__file__).resolve().parents[2]


def _obs(aid: str, p: tuple[float, float], v: tuple[float, float]) -> Observation:
    return Observation(aid, position=np.array(p, float), velocity=np.array(v, float))


# -- PlannerConfig.from_yaml -------------------------------------------------------------
@pytest.mark.parametrize("name", ["oncoming", "intersection", "merge", "highway_merge"])
def test_from_yaml_reads_the_planner_section_as_the_tools_do(name: str) -> None:
    path = ROOT / "config" / f"{name}.yaml"
    got = PlannerConfig.from_yaml(path)
    assert got == load_section(PlannerConfig, load_yaml_sections(path)["planner"],
                               where="planner")


def test_from_yaml_overrides_are_dotted_keys_checked_like_the_file() -> None:
    path = ROOT / "config" / "oncoming.yaml"
    base = PlannerConfig.from_yaml(path)
    got = PlannerConfig.from_yaml(path, {"planner.k1": 2.0, "seeds": 8, "dt": 1})
    assert (got.k1, got.seeds, got.dt) == (2.0, 8, 1.0) and isinstance(got.dt, float)
    assert dataclasses.replace(got, k1=base.k1, seeds=base.seeds, dt=base.dt) == base
    with pytest.raises(ConfigError, match=r"'planner\.k1' = 500\.0 is out of range"):
        PlannerConfig.from_yaml(path, {"planner.k1": 500.0})
    with pytest.raises(ConfigError, match=r"Unknown parameter 'planner\.kone'"):
        PlannerConfig.from_yaml(path, {"planner.kone": 1.0})
    with pytest.raises(ConfigError, match=r"'planner\.seeds' must be an integer"):
        PlannerConfig.from_yaml(path, {"seeds": 2.5})
    with pytest.raises(ConfigError, match=r"'planner\.enforce_k2' must be a bool"):
        PlannerConfig.from_yaml(path, {"enforce_k2": "yes"})
    with pytest.raises(ConfigError, match=r"Override 'scenario\.x' is not a planner"):
        PlannerConfig.from_yaml(path, {"scenario.x": 1})
    with pytest.raises(ConfigError, match=r"'planner\.safety_margin' was removed"):
        PlannerConfig.from_yaml(path, {"safety_margin": 1.0})


def test_from_yaml_refuses_bad_files_naming_the_key(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(textwrap.dedent("""\
        /**:
          ros__parameters:
            planner:
              dt: 0.5
              horizon_step: 4
        """))
    with pytest.raises(ConfigError, match=r"Unknown parameter 'planner\.horizon_step'"):
        PlannerConfig.from_yaml(bad)
    with pytest.raises(ConfigError, match="does not exist"):
        PlannerConfig.from_yaml(tmp_path / "missing.yaml")
    bad.write_text("/**:\n  ros__parameters:\n    planner:\n      accel_max: -1.0\n")
    with pytest.raises(ConfigError, match=r"'planner\.accel_max' = -1\.0 is out of range"):
        PlannerConfig.from_yaml(bad)


def test_from_yaml_reads_a_plain_planner_file(tmp_path: Path) -> None:
    own = tmp_path / "own.yaml"
    own.write_text("planner:\n  k1: 1.5\n  horizon_steps: 3\n")
    got = PlannerConfig.from_yaml(own, {"seeds": 4})
    assert (got.k1, got.horizon_steps, got.seeds) == (1.5, 3, 4)
    assert got.replace(k1=PlannerConfig().k1, horizon_steps=4, seeds=24) == PlannerConfig()
    own.write_text("planner:\n  k_1: 1.5\n")
    with pytest.raises(ConfigError, match=r"Unknown parameter 'planner\.k_1'"):
        PlannerConfig.from_yaml(own)
    own.write_text("k1: 1.5\n")  # not under planner: refused, not silently a default
    with pytest.raises(ConfigError, match=r"Parameter 'k1' of .* is outside any section"):
        PlannerConfig.from_yaml(own)


def test_replace_is_a_checked_copy() -> None:
    c = PlannerConfig().replace(k1=1.0)
    assert c.k1 == 1.0 and c.k2 == PlannerConfig().k2
    with pytest.raises(ConfigError, match=r"'planner\.dt'"):
        PlannerConfig().replace(dt=0.0)


# -- per-agent settings ------------------------------------------------------------------
def test_set_agent_gives_the_others_their_own_desired_speed_and_theta() -> None:
    cfg = PlannerConfig()
    planner = PCPGPlanner(cfg)
    planner.set_agent("v2", desired_speed=12.0, theta=3.0)
    planner.set_agent("v3", theta=0.5)
    planner.set_agent("v2", length=5.0)  # a later call keeps the fields it leaves out
    ego, v2, v3 = _obs("ego", (0, 0), (0, 5)), _obs("v2", (0.5, 40), (0, -5)), \
        _obs("v3", (-3.5, 20), (0, 5))
    states, costs = planner.beliefs.game_inputs(ego, [v2, v3])
    assert (costs[1].desired_speed, costs[1].theta) == (12.0, 3.0)
    assert (costs[2].desired_speed, costs[2].theta) == (cfg.assumed_desired_speed, 0.5)
    assert costs[0] == planner.self_cost  # the ego's own cost: nothing set for "ego"
    assert (states[1].length, states[1].width) == (5.0, v2.width)
    assert (states[2].length, states[2].width) == (v3.length, v3.width)
    # the settings change the decision, and clear_agent restores the assumed cost
    planner.clear_agent("v2")
    assert planner.beliefs.game_inputs(ego, [v2])[1][1] == CostParams.typical(
        cfg, theta=cfg.assumed_theta, desired_speed=cfg.assumed_desired_speed)


def test_set_agent_on_the_ego_sets_its_own_cost_and_footprint() -> None:
    planner = PCPGPlanner(PlannerConfig())
    ego = _obs("ego", (0, 0), (0, 5))
    planner.set_agent("ego", desired_speed=9.0, theta=2.0, length=4.8, width=1.9)
    states, costs = planner.beliefs.game_inputs(ego, [])
    assert (costs[0].desired_speed, costs[0].theta) == (9.0, 2.0)
    assert costs[0].r_lon == planner.self_cost.r_lon
    assert (states[0].length, states[0].width) == (4.8, 1.9)


def test_set_agent_changes_the_command() -> None:
    ego, car = _obs("ego", (0, 0), (0, 5)), _obs("v2", (0.5, 40), (0, -5))
    plain = PCPGPlanner(PlannerConfig()).step(0.0, ego, [car]).command
    told = PCPGPlanner(PlannerConfig())
    told.set_agent("ego", desired_speed=10.0)
    faster = told.step(0.0, ego, [car]).command
    assert faster[1] > plain[1] + 0.1  # wants 10 m/s, not 5: accelerates along its lane


@pytest.mark.parametrize("kwargs, match", [
    ({"desired_speed": -1.0}, r"desired_speed of agent 'v2' must be finite and >= 0"),
    ({"desired_speed": math.nan}, r"desired_speed of agent 'v2' must be finite"),
    ({"theta": 0.0}, r"theta of agent 'v2' must be finite and > 0"),
    ({"length": math.inf}, r"length of agent 'v2' must be finite and > 0"),
    ({"width": "2"}, r"width of agent 'v2' must be a number"),
    ({"model": "bicycle"}, r"model of agent 'v2' must be one of \['planar', 'path'\]"),
])
def test_set_agent_refuses_bad_values(kwargs: dict[str, object], match: str) -> None:
    planner = PCPGPlanner(PlannerConfig())
    with pytest.raises(PCPGError, match=match):
        planner.set_agent("v2", **kwargs)  # type: ignore[arg-type]
    assert "v2" not in planner.beliefs.settings  # nothing half-set


def test_settings_survive_reset_and_with_options() -> None:
    planner = PCPGPlanner(PlannerConfig(), max_others=3, others_model="path")
    planner.set_agent("v2", desired_speed=7.0)
    planner.reset()
    assert planner.beliefs.settings["v2"].desired_speed == 7.0
    other = planner.with_options(planner.options)
    assert other.beliefs.settings == planner.beliefs.settings
    assert (other.max_others, other.others_model) == (3, Model.PATH)


# -- mixed models ------------------------------------------------------------------------
def _crossing() -> tuple[Observation, list[Observation]]:
    ego = Observation("ego", position=np.array([0.0, -20.0]), velocity=np.array([0.0, 6.0]),
                      heading=np.array([0.0, 1.0]))
    cars = [Observation("c1", position=np.array([-25.0, 0.0]), velocity=np.array([6.0, 0.0]),
                        heading=np.array([1.0, 0.0])),
            Observation("c2", position=np.array([3.5, 30.0]), velocity=np.array([0.0, -5.0]),
                        heading=np.array([0.0, -1.0]))]
    return ego, cars


@pytest.mark.parametrize("ego_model, others_model", [("path", "planar"),
                                                     ("planar", "path")])
def test_an_ego_among_agents_of_another_model(ego_model: str, others_model: str) -> None:
    ego, cars = _crossing()
    planner = PCPGPlanner(PlannerConfig(), model=ego_model, others_model=others_model)
    dims = {"path": 1, "planar": 2}
    for k in range(6):  # the ego drives its commands; the cars keep their speed
        t = 0.5 * k
        d = planner.step(t, ego, cars)
        assert not d.diagnostics.fallback and d.diagnostics.converged
        assert d.ego_action.shape == (dims[ego_model],)
        assert [a.shape for k_, a in d.prediction.actions.items() if k_ != "ego"] == \
            [(dims[others_model],)] * 2
        if ego_model == "path":  # the path ego accelerates along its lane only
            assert abs(d.command[0]) < 1e-12
        assert np.all(np.isfinite(d.command))
        ego = dataclasses.replace(ego, position=ego.position + 0.5 * ego.velocity,
                                  velocity=ego.velocity + 0.5 * d.command)
        cars = [dataclasses.replace(c, position=c.position + 0.5 * c.velocity) for c in cars]
    assert d.diagnostics.bound_ticks > 0  # the cars' omega was observed and monitored


def test_one_agent_set_to_another_model_mid_run() -> None:
    ego, cars = _crossing()
    planner = PCPGPlanner(PlannerConfig())
    first = planner.step(0.0, ego, cars)
    assert first.prediction.actions["c1"].shape == (2,)
    planner.set_agent("c1", model="path")
    second = planner.step(0.5, ego, cars)
    assert not second.diagnostics.fallback
    assert second.prediction.actions["c1"].shape == (1,)
    assert second.prediction.actions["c2"].shape == (2,)


def test_a_uniform_model_by_set_agent_is_the_constructor_model() -> None:
    """Setting every agent's model one by one is the same planner as the default model."""
    ego, cars = _crossing()
    a = PCPGPlanner(PlannerConfig(), model="path")
    b = PCPGPlanner(PlannerConfig())
    for aid in ("ego", "c1", "c2"):
        b.set_agent(aid, model=Model.PATH)
    for k in range(3):
        da, db = a.step(0.5 * k, ego, cars), b.step(0.5 * k, ego, cars)
        assert np.array_equal(da.command, db.command)


# -- the player cap and the cache --------------------------------------------------------
def test_max_others_keeps_the_nearest_players() -> None:
    ego = _obs("ego", (0, 0), (0, 5))
    others = [_obs(f"v{i}", (3.5, 10.0 * i), (0, -5)) for i in range(1, 7)]
    planner = PCPGPlanner(PlannerConfig(), max_others=2)
    assert [o.id for o in planner.players(ego, others)] == ["v1", "v2"]
    d = planner.step(0.0, ego, others[::-1])
    assert d.diagnostics.players == 3 and d.prediction.ids == ("ego", "v2", "v1")
    capped = PCPGPlanner(PlannerConfig()).step(0.0, ego, nearest_players(ego, others[::-1], 2))
    assert np.array_equal(d.command, capped.command)
    assert PCPGPlanner(PlannerConfig()).step(0.0, ego, others).diagnostics.players == 7
    with pytest.raises(PCPGError, match="max_others must be an integer >= 0"):
        PCPGPlanner(PlannerConfig(), max_others=-1)


def test_planners_share_one_problem_cache() -> None:
    cfg = PlannerConfig()
    cache = ProblemCache(cfg.max_iter)
    a, b = PCPGPlanner(cfg, cache=cache), PCPGPlanner(cfg, cache=cache)
    ego, car = _obs("ego", (0, 0), (0, 5)), _obs("v2", (0.5, 40), (0, -5))
    a.step(0.0, ego, [car])
    built = len(cache)
    assert built > 0 and a.cache is cache and b.cache is cache
    b.step(0.0, ego, [car])
    assert len(cache) == built  # the second planner built nothing


def test_every_public_name_resolves_and_the_package_import_is_light() -> None:
    import subprocess
    import sys

    import pcpg_planner

    assert all(getattr(pcpg_planner, name) is not None for name in pcpg_planner.__all__)
    with pytest.raises(AttributeError, match="no attribute 'Nope'"):
        pcpg_planner.Nope  # noqa: B018
    code = "import sys, pcpg_planner; print('casadi' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "False"  # importing the package loads no solver


def test_lane_lines_give_every_agent_its_desired_speed() -> None:
    from pcpg_planner import LaneLine, apply_lanes

    planner = PCPGPlanner(PlannerConfig())
    apply_lanes(planner, [LaneLine("ego", (0.0, 0.0), (0.0, 1.0), 8.0),
                          LaneLine("v2", (3.5, 0.0), (0.0, -1.0), 11.0),
                          LaneLine("v3", (0.0, 0.0), (0.0, 1.0))], "ego")  # v3: NaN speed
    assert planner.self_cost.desired_speed == 8.0 and "ego" not in planner.beliefs.settings
    assert planner.beliefs.settings["v2"].desired_speed == 11.0
    assert "v3" not in planner.beliefs.settings
    ego, v2, v3 = _obs("ego", (0, 0), (0, 5)), _obs("v2", (3.5, 40), (0, -5)), \
        _obs("v3", (0, 20), (0, 5))
    costs = planner.beliefs.game_inputs(ego, [v2, v3])[1]
    assert [c.desired_speed for c in costs] == [8.0, 11.0, PlannerConfig().assumed_desired_speed]
