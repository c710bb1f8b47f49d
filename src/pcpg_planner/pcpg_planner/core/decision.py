"""The values of one decision: what is observed, what is predicted, what is decided.

These are the inputs and results of the two stages (:class:`~.predictor.Predictor`,
:class:`~.correction.Corrector`) and of :class:`~.planner.PCPGPlanner`, which composes
them; the message layer converts them to and from ROS messages.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from .game import FloatArray, Game
from .solver import SolveResult

__all__ = ["Decision", "Diagnostics", "Observation", "Prediction", "PredictorResult",
           "is_fresh", "nearest_players", "prediction_of"]


@dataclasses.dataclass(frozen=True)
class Observation:
    """What is observed of one agent at one instant (world frame, SI units).

    ``heading`` is the agent's lane direction where known (for example from its
    odometry orientation); otherwise the direction of its velocity is latched.
    """

    id: str
    position: FloatArray
    velocity: FloatArray
    heading: FloatArray | None = None
    length: float = 4.4
    width: float = 1.8


def nearest_players(ego: Observation, others: Sequence[Observation],
                    max_others: int) -> list[Observation]:
    """The ``max_others`` agents nearest to the ego (all when ``max_others`` <= 0), in
    their given order; ties in distance go to the smaller id, so the predictor and the
    corrector, given one snapshot, choose the same players. A cap for crowded scenes: the
    game's cost grows with the square of its players (51 players: ~12 s to build the NLP
    and ~0.2 s per solve here, against ~20 ms for 9)."""
    if max_others <= 0 or len(others) <= max_others:
        return list(others)
    ranked = sorted(others, key=lambda o: (float(np.linalg.norm(
        np.asarray(o.position, float) - np.asarray(ego.position, float))), o.id))
    keep = {id(o) for o in ranked[:max_others]}
    return [o for o in others if id(o) in keep]


@dataclasses.dataclass(frozen=True)
class Prediction:
    """A joint prediction: per agent constant action and the states of steps 1..T."""

    ids: tuple[str, ...]
    actions: dict[str, FloatArray]  #: each agent's action components
    positions: FloatArray  #: (T, N, 2)
    velocities: FloatArray  #: (T, N, 2)
    accelerations: FloatArray  #: (N, 2) world accelerations (constant over the horizon)


@dataclasses.dataclass(frozen=True)
class Diagnostics:
    """Per-decision figures for ``diagnostics`` and the studies."""

    predictor_time: float = 0.0
    corrector_time: float = 0.0
    iterations: int = 0
    local_solves: int = 0
    potential: float = math.nan
    converged: bool = False
    players: int = 0
    omega_norm: float = 0.0
    safe: bool = True
    margin: float = math.inf
    fallback: str = ""  #: "" or why the safe fallback command was used
    solver_fallback: bool = False  #: IPOPT was needed
    budget_exceeded: bool = False  #: the decision took longer than time_budget (same answer)
    budget_overruns: int = 0  #: the corrector's decisions over time_budget so far
    bound_held: bool = True
    bound_violations: int = 0
    bound_ticks: int = 0
    empirical_c: float = 0.0

    @property
    def total_time(self) -> float:
        return self.predictor_time + self.corrector_time


@dataclasses.dataclass(frozen=True)
class Decision:
    """One tick's output: the ego command and what it was based on."""

    stamp: float
    command: FloatArray  #: ego world acceleration (ax, ay) [m/s^2]
    ego_action: FloatArray  #: the ego's action components
    prediction: Prediction  #: the predictor's PSNE a+(t)
    corrected: Prediction  #: corrected prediction of others + ego response
    diagnostics: Diagnostics


@dataclasses.dataclass(frozen=True)
class PredictorResult:
    """What the predictor returns (:meth:`~.predictor.Predictor.predict`): its ``a+(t)``
    and its solve."""

    stamp: float
    prediction: Prediction | None  #: a+(t); None when the predictor failed
    solve: SolveResult | None  #: the potential minimisation (None: failed or not known)
    time: float  #: predictor wall time [s]
    fallback: str = ""  #: why the predictor failed ("" when it did not)
    budget_exceeded: bool = False  #: it took longer than time_budget (same answer)
    overruns: int = 0  #: the predictor's ticks over time_budget so far, this one included


def prediction_of(game: Game, ids: tuple[str, ...],
                  actions: dict[str, FloatArray]) -> Prediction:
    """The :class:`Prediction` of constant ``actions`` (by agent id, in ``ids`` order)."""
    joint = np.concatenate([actions[i] for i in ids])
    pos, vel, acc = game.rollout_accel(joint)  # world_accel once, not twice
    return Prediction(ids=ids, actions={k: v.copy() for k, v in actions.items()},
                      positions=pos[0], velocities=vel[0], accelerations=acc[0])


def is_fresh(last: float | None, stamp: float, dt: float) -> bool:
    """Whether the tick at ``last`` is recent enough to carry its memory over to the tick
    at ``stamp``: later, and at most three steps ``dt`` before it."""
    elapsed = None if last is None else stamp - last
    return elapsed is not None and 0.0 < elapsed <= 3.0 * dt + 1e-9
