"""PCPG planning: the predictor-corrector potential game of Liu et al. as a library.

The public API (README, "Use as a library"), importable from here::

    from pcpg_planner import PCPGPlanner, PlannerConfig, Observation

    config = PlannerConfig.from_yaml("config/oncoming.yaml", {"planner.k1": 2.0})
    planner = PCPGPlanner(config, max_others=8)
    planner.set_agent("car1", desired_speed=12.0, theta=2.0, length=5.0, width=2.0)
    decision = planner.step(stamp, ego, others)   # decision.command: (ax, ay) [m/s^2]

The names are loaded on first use, so importing this package (for example by a ROS node
module of it) does not load the solvers until a name is asked for. Everything here is
free of ROS.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .core.beliefs import AgentSettings
    from .core.config import PlannerConfig
    from .core.decision import Decision, Diagnostics, Observation, nearest_players
    from .core.errors import ConfigError, PCPGError
    from .core.game import CostParams, Model
    from .core.lanes import LaneLine, apply_lanes
    from .core.method import Method
    from .core.nlp import ProblemCache
    from .core.options import SolverOptions
    from .core.planner import PCPGPlanner

#: public name -> the module that defines it
_WHERE = {
    "AgentSettings": ".core.beliefs",
    "ConfigError": ".core.errors",
    "CostParams": ".core.game",
    "Decision": ".core.decision",
    "Diagnostics": ".core.decision",
    "LaneLine": ".core.lanes",
    "Method": ".core.method",
    "Model": ".core.game",
    "Observation": ".core.decision",
    "PCPGError": ".core.errors",
    "PCPGPlanner": ".core.planner",
    "PlannerConfig": ".core.config",
    "ProblemCache": ".core.nlp",
    "SolverOptions": ".core.options",
    "apply_lanes": ".core.lanes",
    "nearest_players": ".core.decision",
}

__all__ = ["AgentSettings", "ConfigError", "CostParams", "Decision", "Diagnostics", "LaneLine",
           "Method", "Model", "Observation", "PCPGError", "PCPGPlanner", "PlannerConfig",
           "ProblemCache", "SolverOptions", "apply_lanes", "nearest_players"]


def __getattr__(name: str) -> Any:
    """The public name ``name``, imported from its module on first use."""
    where = _WHERE.get(name)
    if where is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(where, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))
