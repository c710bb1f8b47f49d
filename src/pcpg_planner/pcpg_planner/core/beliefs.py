"""What a decision maker believes of the agents it observes: lanes and costs.

Each agent's lane reference (a point on the line it keeps laterally, and its direction) is
latched the first time it is seen (the paper's agents keep the lateral position they start
with) or set from outside (:meth:`Beliefs.set_lane`, e.g. the ``pcpg/lane_references``
topic), as a straight line or as a centreline polyline with an offset and a corridor
(:class:`~.lanes.LanePath`; a plain straight two-point one is kept as a line); the
decision maker's own cost is its true one, the others get the *assumed* typical cost
(``assumed_theta`` and the assumed desired speed), unless the decision maker is told an
agent's true cost (``known_costs``: the studies' ``pg-known``, J-hat = J, the premise
under which the paper's PG does well). The predictor and the corrector read the same
beliefs (:class:`~.planner.PCPGPlanner` gives both stages one object); a stage built alone
keeps its own.

What a decision maker is *told* of an agent (:meth:`Beliefs.set_agent`: its desired
speed, aggressiveness theta, footprint and model) replaces what it would assume: the
configured typical values, the observation's footprint and the default models (``model``
for the decision maker, ``others_model`` for the rest). Settings are kept per agent id
until :meth:`Beliefs.clear_agent` (not by :meth:`Beliefs.reset`, which forgets history).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np

from .config import PlannerConfig
from .decision import Observation
from .errors import PCPGError
from .game import AgentState, CostParams, FloatArray, Model
from .lanes import LanePath

__all__ = ["AgentSettings", "Beliefs", "GameInputs", "Lane", "agent_settings", "as_model",
           "first_lane"]

#: (point on the lane centre, unit direction), or a polyline lane with its corridor
Lane = tuple[FloatArray, FloatArray] | LanePath
GameInputs = tuple[list[AgentState], list[CostParams]]  #: one tick's states and costs


def first_lane(obs: Observation) -> tuple[FloatArray, FloatArray]:
    """The lane latched from an agent's first observation: through its position, along
    its heading where known, else its velocity (above 0.1 m/s), else north."""
    if obs.heading is not None and np.linalg.norm(obs.heading) > 1e-9:
        h = np.asarray(obs.heading, float)
    elif np.linalg.norm(obs.velocity) > 0.1:
        h = np.asarray(obs.velocity, float)
    else:
        h = np.array([0.0, 1.0])
    return np.asarray(obs.position, float).copy(), h / np.linalg.norm(h)


@dataclasses.dataclass(frozen=True)
class AgentSettings:
    """What a decision maker is told of one agent; None: not told (assumed instead).

    ``desired_speed`` [m/s] along its lane and ``theta`` (aggressiveness, eq. 34) replace
    those of its cost; ``length`` and ``width`` [m] its observed footprint; ``model`` its
    default model."""

    desired_speed: float | None = None
    theta: float | None = None
    length: float | None = None
    width: float | None = None
    model: Model | None = None

    def merged(self, other: AgentSettings) -> AgentSettings:
        """These settings with every field ``other`` gives (not None) replaced."""
        given = {f.name: getattr(other, f.name) for f in dataclasses.fields(other)
                 if getattr(other, f.name) is not None}
        return dataclasses.replace(self, **given)

    def cost(self, cost: CostParams) -> CostParams:
        """``cost`` with the desired speed and theta these settings give."""
        given = {k: v for k, v in (("desired_speed", self.desired_speed),
                                   ("theta", self.theta)) if v is not None}
        return dataclasses.replace(cost, **given) if given else cost


def agent_settings(agent_id: str, *, desired_speed: float | None = None,
                   theta: float | None = None, length: float | None = None,
                   width: float | None = None,
                   model: Model | str | None = None) -> AgentSettings:
    """Checked :class:`AgentSettings`: a speed finite and >= 0, theta, length and width
    finite and > 0, a model ``"planar"`` or ``"path"``; anything else raises
    :class:`~.errors.PCPGError` naming the agent and the field."""
    def number(name: str, value: float | None, positive: bool) -> float | None:
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise PCPGError(f"{name} of agent {agent_id!r} must be a number, got {value!r}.")
        x = float(value)
        if not math.isfinite(x) or (x <= 0.0 if positive else x < 0.0):
            bound = "> 0" if positive else ">= 0"
            raise PCPGError(f"{name} of agent {agent_id!r} must be finite and {bound}, "
                            f"got {value!r}.")
        return x

    return AgentSettings(desired_speed=number("desired_speed", desired_speed, False),
                         theta=number("theta", theta, True),
                         length=number("length", length, True),
                         width=number("width", width, True),
                         model=None if model is None else as_model(
                             model, f"model of agent {agent_id!r}"))


def as_model(value: Model | str, what: str = "model") -> Model:
    """``value`` as a :class:`~.game.Model` (``"planar"`` or ``"path"``); anything else
    raises :class:`~.errors.PCPGError` naming ``what``."""
    try:
        return Model(value)
    except ValueError:
        raise PCPGError(f"{what} must be one of {[m.value for m in Model]}, "
                        f"got {value!r}.") from None


class Beliefs:
    """Lane references (bounded: the ``lane_memory`` most recently used ids), costs and
    per-agent settings (bounded alike).

    ``self_cost`` is the decision maker's own (true) cost, by default the typical cost
    with ``theta_ego`` and ``ego_desired_speed``; ``model`` is the decision maker's model
    and ``others_model`` (default: ``model``) the others'; ``known_costs`` (agent id ->
    cost) are the others' costs it is told; :meth:`set_agent` tells it more of one agent.
    """

    def __init__(self, config: PlannerConfig, *, model: Model = Model.PLANAR,
                 self_cost: CostParams | None = None, lane_memory: int = 1024,
                 known_costs: Mapping[str, CostParams] | None = None,
                 others_model: Model | None = None) -> None:
        self.config = config
        self.model = model
        self.others_model = model if others_model is None else others_model
        #: agent id -> what the decision maker is told of it, least recently set first
        self.settings: dict[str, AgentSettings] = {}
        self.self_cost = self_cost or CostParams.typical(
            config, theta=config.theta_ego, desired_speed=config.ego_desired_speed)
        self.known_costs = dict(known_costs or {})
        self.lane_memory = lane_memory
        #: agent id -> lane, least recently used first
        self.lanes: dict[str, Lane] = {}

    def reset(self) -> None:
        """Forget every latched or given lane (the own cost is kept)."""
        self.lanes.clear()

    def set_lane(self, agent_id: str, point: Sequence[float] | Sequence[Sequence[float]]
                 | LanePath, heading: Sequence[float] | None = None, *,
                 offset: float = 0.0, left: float | Sequence[float] | None = None,
                 right: float | Sequence[float] | None = None) -> None:
        """Fix an agent's lane reference: a point on its lane centre and its direction
        (``heading``), or (``heading`` None) its centreline polyline ``(P, 2)`` or a
        :class:`~.lanes.LanePath`, with the ``offset`` of the line it keeps (to the left)
        and the corridor's ``left`` / ``right`` edge distances from the centreline [m]
        (one, or one per point; None: no edge). A straight two-point polyline without
        offset and edges is the same as a point and direction."""
        if heading is not None:
            h = np.asarray(heading, float)
            norm = float(np.linalg.norm(h)) if h.shape == (2,) else 0.0
            if not np.isfinite(norm) or norm < 1e-9:
                raise PCPGError(f"the lane direction of {agent_id!r} must be a non-zero "
                                f"2-vector, got {heading!r}.")
            self._keep_lane(agent_id, (np.asarray(point, float), h / norm))
            return
        lane = point if isinstance(point, LanePath) else LanePath(
            np.asarray(point, float), offset=offset, left=left, right=right)
        line = lane.straight_line
        self._keep_lane(agent_id, lane if line is None else line)

    def set_desired_speed(self, speed: float) -> None:
        """Set the decision maker's own desired speed [m/s] (other weights unchanged)."""
        self.self_cost = dataclasses.replace(self.self_cost, desired_speed=float(speed))

    def set_agent(self, agent_id: str, *, desired_speed: float | None = None,
                  theta: float | None = None, length: float | None = None,
                  width: float | None = None, model: Model | str | None = None) -> None:
        """Tell the decision maker what one agent (the decision maker itself included) is:
        its desired speed [m/s] and ``theta`` (its cost's, in place of the assumed ones,
        or of the own cost's for the decision maker's id), its ``length`` and ``width``
        [m] (in place of the observation's) and its ``model`` (in place of the default
        one). Fields left None keep what was set before; bad values raise
        :class:`~.errors.PCPGError` naming the agent and the field."""
        given = agent_settings(agent_id, desired_speed=desired_speed, theta=theta,
                               length=length, width=width, model=model)
        now = self.settings.pop(agent_id, AgentSettings()).merged(given)
        self.settings[agent_id] = now
        while len(self.settings) > self.lane_memory:
            del self.settings[next(iter(self.settings))]

    def clear_agent(self, agent_id: str) -> None:
        """Forget what :meth:`set_agent` told of ``agent_id`` (its lane is kept)."""
        self.settings.pop(agent_id, None)

    def model_of(self, agent_id: str, *, is_self: bool = False) -> Model:
        """The model of an agent: as set for it, else the default of its role."""
        told = self.settings.get(agent_id)
        if told is not None and told.model is not None:
            return told.model
        return self.model if is_self else self.others_model

    def _keep_lane(self, agent_id: str, lane: Lane) -> None:
        """Store ``agent_id``'s lane as the most recently used one; past ``lane_memory``
        ids, forget the least recently used (a deployment meets new ids without end, and
        each id's lane is otherwise kept for the process's life)."""
        self.lanes.pop(agent_id, None)
        self.lanes[agent_id] = lane
        while len(self.lanes) > self.lane_memory:
            del self.lanes[next(iter(self.lanes))]

    def state(self, obs: Observation, *, is_self: bool = False) -> AgentState:
        """The game state of an observation: its lane latched (or refreshed as used), its
        model (:meth:`model_of`) and footprint (as set, else as observed), and for a path
        model its velocity projected on the path."""
        lane = self.lanes.get(obs.id)
        if lane is not None and next(reversed(self.lanes)) != obs.id:
            self._keep_lane(obs.id, lane)  # most recently used
        if lane is None:
            lane = first_lane(obs)
            self._keep_lane(obs.id, lane)
        vel = np.asarray(obs.velocity, float)
        path = None
        if isinstance(lane, LanePath):  # the tangent and centre point where it is
            path = lane
            s0, _ = lane.project(obs.position)
            pts, tan = lane.sample([s0])
            lane = (pts[0], tan[0])
        model = self.model_of(obs.id, is_self=is_self)
        if model is Model.PATH:  # a path agent's velocity is along its path
            vel = float(vel @ lane[1]) * lane[1]
        told = self.settings.get(obs.id, _NOTHING)
        return AgentState(id=obs.id, position=obs.position, velocity=vel, heading=lane[1],
                          lane_point=lane[0], model=model,
                          length=obs.length if told.length is None else told.length,
                          width=obs.width if told.width is None else told.width, lane=path)

    def typical_cost(self, state: AgentState) -> CostParams:
        """The cost assumed for another agent (its true one if told), with the desired
        speed and theta :meth:`set_agent` gave it."""
        told = self.settings.get(state.id, _NOTHING)
        known = self.known_costs.get(state.id)
        if known is not None:
            return told.cost(known)
        cfg = self.config
        if told.desired_speed is not None:
            speed = told.desired_speed
        else:
            speed = (cfg.assumed_desired_speed if cfg.assumed_speed_mode == "fixed"
                     else max(0.0, state.speed_along))
        theta = cfg.assumed_theta if told.theta is None else told.theta
        return CostParams.typical(cfg, theta=theta, desired_speed=speed)

    def own_cost(self, agent_id: str) -> CostParams:
        """The decision maker's own cost, with what :meth:`set_agent` gave its id."""
        return self.settings.get(agent_id, _NOTHING).cost(self.self_cost)

    def game_inputs(self, ego: Observation, others: Sequence[Observation]) -> GameInputs:
        """The states and costs of one tick, the decision maker first."""
        states = [self.state(ego, is_self=True)] + [self.state(o) for o in others]
        return states, [self.own_cost(ego.id)] + [self.typical_cost(s) for s in states[1:]]


_NOTHING = AgentSettings()  #: the settings of an agent nothing was told of
