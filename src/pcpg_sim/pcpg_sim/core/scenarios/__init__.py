"""The scenario registry: every scenario, sampled or recorded, as one :class:`ScenarioSpec`.

Each module of this package (but :mod:`.base`) defines ``SPEC``; it is registered under
``SPEC.name`` in :data:`SCENARIOS`, in name order. So a new scenario is one new module
here (its schema, its planner values with their reasons, and for a sampled scenario its
:class:`Scenario` class) and its parameter file ``config/<name>.yaml`` (rendered with
``tools/render_config.py <name>``); the command line, the sim node, the parameter
printer and the contract test (``tests/sim/test_scenario_contract.py``) find it here.
"""

from __future__ import annotations

import importlib
import pkgutil

from pcpg_planner.core.errors import ConfigError

from .base import (
    METHODS,
    Kind,
    PlannerValue,
    Scenario,
    ScenarioSpec,
    ego_policy,
    world_accel_limit,
)
from .intersection import INTERSECTION_OTHERS, IntersectionConfig, IntersectionScenario
from .merge import MergeConfig
from .oncoming import OncomingConfig, OncomingScenario

__all__ = ["INTERSECTION_OTHERS", "METHODS", "SCENARIOS", "IntersectionConfig",
           "IntersectionScenario", "Kind", "MergeConfig", "OncomingConfig",
           "OncomingScenario", "PlannerValue", "Scenario", "ScenarioSpec", "ego_policy",
           "sampled", "spec", "world_accel_limit"]


def _discover() -> dict[str, ScenarioSpec]:
    found: dict[str, ScenarioSpec] = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name == "base" or info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        entry = getattr(module, "SPEC", None)
        if not isinstance(entry, ScenarioSpec):
            raise ConfigError(f"Scenario module {module.__name__} defines no SPEC.")
        if entry.name in found:
            raise ConfigError(f"Two scenario modules register {entry.name!r}.")
        found[entry.name] = entry
    return dict(sorted(found.items()))


SCENARIOS: dict[str, ScenarioSpec] = _discover()
"""Every registered scenario by name."""


def spec(name: str) -> ScenarioSpec:
    """The registered scenario ``name``; a :class:`ConfigError` naming the known ones."""
    if name not in SCENARIOS:
        raise ConfigError(f"Unknown scenario {name!r}; known: {', '.join(SCENARIOS)}.")
    return SCENARIOS[name]


def sampled() -> tuple[str, ...]:
    """The names of the sampled scenarios (those ``pcpg sim``/``run`` and the sim node run)."""
    return tuple(n for n, s in SCENARIOS.items() if s.kind is Kind.SAMPLED)
