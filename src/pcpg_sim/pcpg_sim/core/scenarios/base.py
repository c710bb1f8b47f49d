"""What every scenario shares: the registry entry's shape, the sampled scenarios' protocol,
the ego's decision maker per method, and the synthetic scenarios' common parts."""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Mapping
from typing import Any, Protocol

import numpy as np

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.errors import ConfigError
from pcpg_planner.core.game import CostParams, FloatArray, Model
from pcpg_planner.core.method import METHODS as PLANNER_METHODS
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.params import param
from pcpg_planner.core.pcca import PCCAController
from pcpg_planner.core.planner import PCPGPlanner

from ..world import World

__all__ = ["METHODS", "EgoNorthbound", "Kind", "PlannerValue", "Scenario", "ScenarioSpec",
           "ego_policy", "noise_params", "ordered", "world_accel_limit"]


class Kind(enum.Enum):
    """How a scenario's runs come about."""

    SAMPLED = "sampled"  #: seeded Monte-Carlo runs of a :class:`Scenario` (pcpg study/sim/run)
    RECORDED = "recorded"  #: recorded episodes (bags) the ego is dropped into (pcpg study)


@dataclasses.dataclass(frozen=True)
class PlannerValue:
    """A planner value a scenario sets instead of the schema's default, and why."""

    value: Any
    reason: str


@dataclasses.dataclass(frozen=True)
class ScenarioSpec:
    """One registered scenario: what the tools need to load, run, study and render it.

    A module of :mod:`pcpg_sim.core.scenarios` that defines ``SPEC = ScenarioSpec(...)``
    is registered under ``SPEC.name``; its parameter file is ``config/<name>.yaml``,
    rendered from ``config`` and ``planner`` by ``tools/render_config.py <name>``."""

    name: str
    title: str  #: one line: what the scenario is and where the paper has it
    kind: Kind
    config: type  #: the schema of the file's ``scenario:`` section (a frozen dataclass)
    planner: Mapping[str, PlannerValue] = dataclasses.field(default_factory=dict)
    """planner values that differ from :class:`PlannerConfig`'s defaults, with reasons"""
    scenario: type | None = None  #: SAMPLED: the :class:`Scenario` class, (config, planner)
    episodes: str | None = None  #: RECORDED: the episodes' folder under ``bags/``
    study: str | None = None
    """RECORDED: ``module:function`` that runs ``pcpg study <name>`` (given the parsed
    arguments; the sampled scenarios share :func:`pcpg_sim.core.study.run_study`)"""
    used_by: str = "pcpg study/sim/run"  #: the tools that read the file (its header says)

    def __post_init__(self) -> None:
        sampled = self.kind is Kind.SAMPLED
        recorded_parts = (self.episodes is not None, self.study is not None)
        if sampled != (self.scenario is not None) or sampled in recorded_parts:
            raise ConfigError(f"Scenario {self.name!r}: a sampled scenario names its "
                              "Scenario class, a recorded one its episodes and study.")
        if sampled and "duration" not in {f.name for f in dataclasses.fields(self.config)}:
            raise ConfigError(f"Scenario {self.name!r}: a sampled scenario's config has a "
                              "duration [s] (the run length).")
        unknown = set(self.planner) - {f.name for f in dataclasses.fields(PlannerConfig)}
        if unknown:
            raise ConfigError(f"Scenario {self.name!r} sets unknown planner values "
                              f"{sorted(unknown)}.")


class Scenario(Protocol):
    """What a sampled scenario provides to the runner.

    Optional: ``run_metrics(trace) -> RunMetrics`` replaces the runner's judging (a
    scenario whose world is not in metres), and ``extra_metrics(trace) -> dict`` adds
    its own figures to every study row (the highway merge's ``merged``, ...)."""

    name: str
    model: Model
    planner_config: PlannerConfig

    def sample(self, rng: np.random.Generator) -> dict[str, float]: ...

    def build(self, sample: dict[str, float], method: str, cache: ProblemCache) -> World: ...

    @property
    def steps(self) -> int: ...

    @property
    def ego_heading(self) -> FloatArray: ...


#: every ego method a scenario can run: the planner's, ``pg-known`` (pg told the others'
#: true costs, which only a simulated scenario knows) and the PCCA baseline's two cases
METHODS = (*PLANNER_METHODS, "pg-known", "pcca", "pcca-clipped")


def ego_policy(config: PlannerConfig, method: str, model: Model, cache: ProblemCache,
               known: Mapping[str, CostParams] | None = None
               ) -> PCPGPlanner | PCCAController:
    """The ego's decision maker for ``method`` (see :data:`METHODS`); ``known`` are the
    others' true costs, which ``pg-known`` is told."""
    if method in ("pcca", "pcca-clipped"):
        return PCCAController(config, clipped=method == "pcca-clipped", model=model)
    if method == "pg-known":
        if known is None:
            raise ConfigError("Method 'pg-known' needs a scenario that knows the other "
                              "agents' true costs (oncoming, intersection).")
        return PCPGPlanner(config, method="pg", model=model, cache=cache, known_costs=known)
    if method not in PLANNER_METHODS:
        raise ConfigError(f"Unknown method {method!r}; use one of {', '.join(METHODS)}.")
    return PCPGPlanner(config, method=method, model=model, cache=cache)


def world_accel_limit(config: PlannerConfig, method: str) -> float:
    """The world's bound on actions: none for unbounded PCCA (the paper's first case).

    The other agents' commands come from their own games, inside the box already.
    """
    return math.inf if method == "pcca" else config.accel_max


def noise_params(what: str) -> tuple[Any, Any]:
    pos = param(0.0, unit="m", lo=0.0, hi=10.0,
                doc=f"Std of the Gaussian noise on every position the ego observes of the "
                    f"{what} (each axis, each tick; 0 = exact, the paper's setting). The "
                    "ego's own state stays exact: noise models the perception of others.")
    vel = param(0.0, unit="m/s", lo=0.0, hi=10.0,
                doc="Std of the Gaussian noise on every velocity the ego observes of the "
                    "others (each axis, each tick; 0 = exact).")
    return pos, vel


def ordered(cfg: object, name: str) -> None:
    """Refuse ``scenario.<name>_min`` above ``scenario.<name>_max``."""
    lo, hi = getattr(cfg, f"{name}_min"), getattr(cfg, f"{name}_max")
    if lo > hi:
        raise ConfigError(f"scenario.{name}_min {lo} exceeds {name}_max {hi}.")


class EgoNorthbound:
    """What the synthetic scenarios share: the ego drives +y at its desired speed, and a
    run lasts ``config.duration``."""

    config: Any  #: the scenario section (with ``duration``)
    planner_config: PlannerConfig

    @property
    def steps(self) -> int:
        return int(round(self.config.duration / self.planner_config.dt))

    @property
    def ego_heading(self) -> FloatArray:
        return np.array([0.0, 1.0])

    @property
    def ego_desired_speed(self) -> float:
        return self.planner_config.ego_desired_speed
