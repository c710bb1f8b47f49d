"""Read a scenario's parameter file into its typed configs (one schema for every tool)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.errors import ConfigError
from pcpg_planner.core.params import load_section, load_yaml_sections

from .scenarios import Kind, Scenario, spec

__all__ = ["default_config_path", "load_configs", "load_scenario"]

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


def load_configs(name: str, path: str | Path | None = None,
                 overrides: Mapping[str, Any] | None = None) -> tuple[PlannerConfig, Any]:
    """The planner config and the scenario-section config of scenario ``name`` from
    ``path`` (default ``config/<name>.yaml``), with ``{"planner.KEY" | "scenario.KEY":
    value}`` overrides checked like file values."""
    entry = spec(name)
    sections = load_yaml_sections(path or default_config_path(name))
    top = set(sections.pop("", {})) - _ROS_KEYS
    if top:
        raise ConfigError(f"Unknown top-level parameter {sorted(top)[0]!r} in {path}; "
                          "parameters live under 'planner:' or 'scenario:'.")
    extra = set(sections) - {"planner", "scenario"}
    if extra:
        raise ConfigError(f"Unknown parameter section {sorted(extra)[0]!r}; use 'planner' "
                          "or 'scenario'.")
    merged = {key: dict(sections.get(key) or {}) for key in ("planner", "scenario")}
    for key, value in (overrides or {}).items():
        section, _, field = key.partition(".")
        if section not in merged or not field:
            raise ConfigError(f"Override {key!r} must be 'planner.KEY' or 'scenario.KEY'.")
        merged[section][field] = value
    return (load_section(PlannerConfig, merged["planner"], where="planner"),
            load_section(entry.config, merged["scenario"], where="scenario"))


def load_scenario(name: str, path: str | Path | None = None) -> Scenario:
    """The sampled scenario ``name`` with the parameters of ``path`` (default
    ``config/<name>.yaml``)."""
    entry = spec(name)
    if entry.kind is not Kind.SAMPLED or entry.scenario is None:
        raise ConfigError(f"Scenario {name!r} is {entry.kind.value}, not sampled: it runs "
                          f"with {entry.used_by}.")
    planner, scenario = load_configs(name, path)
    return entry.scenario(scenario, planner)  # type: ignore[no-any-return]
