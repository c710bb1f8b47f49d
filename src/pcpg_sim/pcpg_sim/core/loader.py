"""Read a scenario's parameter file into its typed configs (one schema for every tool)."""

from __future__ import annotations

from pathlib import Path

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.errors import ConfigError
from pcpg_planner.core.params import load_section, load_yaml_sections

from .scenarios import SCENARIOS, Scenario

__all__ = ["default_config_path", "load_scenario"]

#: keys ROS itself uses at the top level of ``ros__parameters``
_ROS_KEYS = {"use_sim_time"}


def default_config_path(name: str) -> Path:
    """``config/<name>.yaml`` of the installed checkout (or $PCPG_CONFIG_DIR)."""
    import os

    base = os.environ.get("PCPG_CONFIG_DIR")
    if base:
        return Path(base) / f"{name}.yaml"
    here = Path(__file__).resolve()
    for parent in here.parents:
        cand = parent / "config" / f"{name}.yaml"
        if cand.exists():
            return cand
    raise ConfigError(f"No config/{name}.yaml found above {here}; set PCPG_CONFIG_DIR.")


def load_scenario(name: str, path: str | Path | None = None) -> Scenario:
    """The scenario ``name`` with the parameters of ``path`` (default ``config/<name>.yaml``)."""
    if name not in SCENARIOS:
        raise ConfigError(f"Unknown scenario {name!r}; known: {', '.join(sorted(SCENARIOS))}.")
    cls, cfg_cls = SCENARIOS[name]
    sections = load_yaml_sections(path or default_config_path(name))
    top = set(sections.pop("", {})) - _ROS_KEYS
    if top:
        raise ConfigError(f"Unknown top-level parameter {sorted(top)[0]!r} in {path}; "
                          "parameters live under 'planner:' or 'scenario:'.")
    extra = set(sections) - {"planner", "scenario"}
    if extra:
        raise ConfigError(f"Unknown parameter section {sorted(extra)[0]!r}; use 'planner' "
                          "or 'scenario'.")
    planner = load_section(PlannerConfig, sections.get("planner"), where="planner")
    scenario = load_section(cfg_cls, sections.get("scenario"), where="scenario")
    return cls(scenario, planner)
