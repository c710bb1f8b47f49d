"""A straight four-lane highway (issue 16's own world): 5 m x 2 m cars, road edges, 6-12
other vehicles with sampled speeds and aggressiveness, and an ego that changes lanes.

The road runs along +x; lane ``k`` (0 the rightmost) has its centre at ``y = k *
lane_width``, and the road's edges are the outer lane boundaries, ``y = -lane_width / 2``
and ``y = (lanes - 1/2) lane_width``.

* **The others** ``v1..vN`` (``N ~ U{min_vehicles..max_vehicles}``) start on distinct
  slots of a grid (every ``slot_spacing`` m along each lane, the ego's slot excluded,
  jittered by ``U[-slot_jitter, slot_jitter]``), keep their lanes (path agents: they
  move along +x only and do not reverse) and follow the car ahead occupying their lane,
  the ego included, by IDM (:class:`~pcpg_sim.core.traffic.IDMDriver`) with a desired
  speed ``~ U[speed_min, speed_max]`` and an aggressiveness ``theta ~ U[theta_min,
  theta_max]`` that shortens the time gap from ``headway_max`` (theta_min) to
  ``headway_min`` (theta_max); the ego assumes every theta typical. Each starts at its
  desired speed or, if slower, that of the car ahead in its lane (a platoon in its own
  equilibrium, not one about to rear-end).
* **The ego** starts at the origin in lane ``ego_lane`` (at ``ego_speed`` or, if slower,
  its leader's); its lane reference and desired
  speed come from a MOBIL-like rule (:class:`LaneChangingEgo`): it changes to an
  adjacent lane when its IDM acceleration there beats the present lane's by
  ``change_gain`` and the gap passes :func:`~pcpg_sim.core.traffic.gap_acceptable`,
  abandons a change whose gap closes before its centre crosses the lane line, and its
  desired speed is its IDM speed behind the leader of its lane (of both lanes during a
  change). This rule is the sim's behaviour layer, not the planner's: it hands the
  decision maker (pg, pcpg or PCCA) a lane reference (``set_lane``) and a desired speed
  each tick, as the sim node hands the planner nodes ``pcpg/lane_references``. The
  decision maker plays with the ``max_players`` others nearest to the ego (the core's
  :func:`~pcpg_planner.core.planner.nearest_players`, as the nodes' ``max_players``
  does, so a ROS run equals this one), the others as path agents on their lanes; the
  road's edges are its lane's corridor (a barrier in its cost and a hard bound on the
  corrected action).

Why IDM drivers and not PCPG agents for the others: the issue's numbers come from a
third-party simulator's IDM traffic (its 26.6 m front gap is IDM's), so the ego is judged
among the same kind of drivers; IDM with a jerk limit of K1 meets Theorem 2's premise by
construction, so a collision is the ego's and not a premise broken; and up to twelve
PCPG agents would solve twelve more games per tick, beyond what a 200-run study on two
cores allows.

Judged on the rectangles: collisions are rectangle overlaps, ``min_gap`` the least gap
between the ego's rectangle and any other's; ``front_gap_*`` the bumper gap to the car
ahead sharing lateral space, sampled each tick; ``off_road_s`` the time any corner of the
ego's rectangle is outside the road edges.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Sequence
from typing import Any, ClassVar

import numpy as np

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.errors import ConfigError
from pcpg_planner.core.footprint import body_axis
from pcpg_planner.core.game import CostParams, FloatArray, Model
from pcpg_planner.core.lanes import LanePath
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.params import param
from pcpg_planner.core.planner import Decision, Observation, PCPGPlanner, nearest_players

from ..geometry import car_corners, longitudinal_gap
from ..traffic import (
    Car,
    IDMDriver,
    IDMParams,
    cars_of,
    gap_acceptable,
    idm_accel,
    lane_of,
    neighbours,
)
from ..world import RunMetrics, RunTrace, SimAgent, World, run_metrics
from .base import Kind, PlannerValue, ScenarioSpec, ego_policy, ordered, world_accel_limit

__all__ = ["CALIBRATION", "SPEC", "Highway4Config", "Highway4Scenario", "LaneChangingEgo"]

#: the runs this scenario's values were chosen on (never reported)
CALIBRATION = "seed 100, runs 0-19, method pcpg"
#: points per step at which the ego's rectangle is checked against the road edges
EDGE_SUBSTEPS = 4
#: the road's polyline ends [m]: far beyond any run (a straight road)
ROAD_END = 1.0e4


@dataclasses.dataclass(frozen=True)
class Highway4Config:
    """The four-lane highway (section ``scenario`` of highway4.yaml)."""

    duration: float = param(15.0, unit="s", lo=0.5, hi=600.0,
                            doc="Run length: 15 s, 450 m at 30 m/s, time for one or two "
                                "lane changes past slower traffic (a pcpg run is about "
                                "30 ticks of a 5-player game: 200 runs x 3 methods fit "
                                "in an hour on two loaded cores).")
    lanes: int = param(4, lo=2, hi=8, doc="Lanes of the road (issue 16: four).")
    lane_width: float = param(3.7, unit="m", lo=2.5, hi=6.0,
                              doc="Lane width, centre to centre: 3.7 m, a US freeway's; "
                                  "the road is 14.8 m between its edges.")
    car_length: float = param(5.0, unit="m", lo=1.0, hi=20.0,
                              doc="Length of every car (issue 16: 5 m x 2 m cars).")
    car_width: float = param(2.0, unit="m", lo=0.5, hi=5.0, doc="Width of every car.")
    ego_lane: int = param(1, lo=0, hi=7,
                          doc="The ego's starting lane (0 the rightmost): the second, "
                              "with lanes to change to on both sides.")
    ego_speed: float = param(30.0, unit="m/s", lo=0.0, hi=60.0,
                             doc="The ego's initial and desired speed: 30 m/s (108 km/h), "
                                 "inside the others' range, so it meets both slower cars "
                                 "to pass and faster ones to let by.")
    min_vehicles: int = param(6, lo=1, hi=30, doc="Fewest other vehicles (issue 16: 6-12).")
    max_vehicles: int = param(12, lo=1, hi=30, doc="Most other vehicles.")
    slot_spacing: float = param(
        40.0, unit="m", lo=10.0, hi=500.0,
        doc="The start grid's spacing along each lane: 40 m, so two cars of one lane "
            "start at least 40 - 2 slot_jitter - 5 = 19 m bumper to bumper (0.6 s at "
            "30 m/s): dense but not touching.")
    slots_behind: int = param(2, lo=0, hi=20,
                              doc="Grid slots behind the ego's start (to -80 m): cars "
                                  "that come up from behind.")
    slots_ahead: int = param(4, lo=0, hi=20,
                             doc="Grid slots ahead of the ego's start (to +160 m, 5 s at "
                                 "30 m/s): the 4 x 7 - 1 = 27 slots hold up to 12 cars.")
    slot_jitter: float = param(8.0, unit="m", lo=0.0, hi=100.0,
                               doc="Each start ~ U[-8, 8] m about its slot.")
    speed_min: float = param(25.0, unit="m/s", lo=0.0, hi=60.0,
                             doc="An other's desired speed ~ U[25, 33] m/s (90-119 km/h, "
                                 "the issue's highway speeds).")
    speed_max: float = param(33.0, unit="m/s", lo=0.0, hi=60.0,
                             doc="Upper end of the others' desired speeds.")
    theta_min: float = param(1.0, lo=1e-3, hi=1e3,
                             doc="An other's aggressiveness theta ~ U[1, 10] (the "
                                 "oncoming range): theta 1 keeps headway_max.")
    theta_max: float = param(10.0, lo=1e-3, hi=1e3,
                             doc="Upper end of theta: 10 keeps headway_min.")
    headway_min: float = param(
        0.8, unit="s", lo=0.1, hi=10.0,
        doc="IDM time gap of the most aggressive driver: 0.8 s, a tailgater (the "
            "observed short end of freeway headways).")
    headway_max: float = param(
        1.8, unit="s", lo=0.1, hi=10.0,
        doc="IDM time gap of the most cautious driver: 1.8 s, the two-second rule.")
    idm_accel: float = param(1.5, unit="m/s^2", lo=0.1, hi=10.0,
                             doc="IDM's largest acceleration a of every driver, the ego's "
                                 "speed rule's too: 1.5 m/s^2, a car's gentle pick-up.")
    idm_decel: float = param(2.0, unit="m/s^2", lo=0.1, hi=10.0,
                             doc="IDM's comfortable deceleration b: 2 m/s^2.")
    idm_min_gap: float = param(2.0, unit="m", lo=0.0, hi=50.0,
                               doc="IDM's standstill gap s0: 2 m.")
    jerk_limit: float = param(
        2.94, unit="m/s^3", lo=0.0, hi=1e3,
        doc="How fast an other's acceleration may change: K1 (2.94), so Theorem 2's "
            "premise holds by construction; its acceleration stays in the action box.")
    occupy: float = param(
        2.55, unit="m", lo=0.0, hi=10.0,
        doc="A car occupies a lane (its follower sees it, a gap rule counts it) when its "
            "centre is within this of the lane's centre: 3.7 / 2 + 2 / 2 - 0.3, a car "
            "0.3 m into the lane with its side; a car changing lanes occupies both.")
    ego_headway: float = param(
        1.5, unit="s", lo=0.1, hi=10.0,
        doc="The time gap of the ego's speed rule (its IDM behind its lane's leader): "
            "1.5 s, a careful driver's.")
    speed_lookahead: float = param(
        1.0, unit="s", lo=0.1, hi=10.0,
        doc="The ego's desired speed is its speed plus its IDM acceleration times this "
            "(clipped to [0, ego_speed]): 1 s, two ticks, so the game's speed cost "
            f"follows the rule without lagging it ({CALIBRATION}).")
    change_gain: float = param(
        0.3, unit="m/s^2", lo=0.0, hi=10.0,
        doc="MOBIL's threshold: change lanes when the ego's IDM acceleration in the "
            "adjacent lane beats the present one's by this (politeness 0).")
    change_headway: float = param(
        1.0, unit="s", lo=0.0, hi=10.0,
        doc="Gap acceptance of a change: at least this time ahead (at the ego's speed) "
            "and behind (at the follower's) plus change_min_gap, now and after "
            "change_time at the present speeds.")
    change_min_gap: float = param(5.0, unit="m", lo=0.0, hi=100.0,
                                  doc="Gap acceptance: bumper room on top of the headway "
                                      "(one car length).")
    change_time: float = param(3.0, unit="s", lo=0.1, hi=20.0,
                               doc="How long a lane change takes (the gap must hold "
                                   "after it): 3 s, as the highway merge's.")
    abort_headway: float = param(
        0.5, unit="s", lo=0.0, hi=10.0,
        doc="A change is abandoned (back to the lane it left) while the ego's centre has "
            "not crossed the lane line when the gap no longer passes the acceptance rule "
            "with this headway and no horizon: half the acceptance's, so an accepted gap "
            "is not abandoned at once.")
    change_cooldown: float = param(
        4.0, unit="s", lo=0.0, hi=60.0,
        doc="Time after a change is completed or abandoned before the next: no weaving.")
    settle: float = param(0.5, unit="m", lo=0.01, hi=5.0,
                          doc="A change is completed when the ego's centre is this close "
                              "to the new lane's centre.")
    max_players: int = param(
        4, lo=0, hi=30,
        doc="Cap on the ego's players: the nearest to it (the planner nodes' "
            "max_players); 4 (a 5-player game) keeps a tick to tens of ms.")
    road_edges: bool = param(True, doc="Give the ego's lane the road's edges as its "
                                       "corridor; false: a diagnostic without them.")

    def check(self) -> None:
        ordered(self, "speed")
        ordered(self, "theta")
        ordered(self, "headway")
        if self.min_vehicles > self.max_vehicles:
            raise ConfigError(f"scenario.min_vehicles {self.min_vehicles} exceeds "
                              f"max_vehicles {self.max_vehicles}.")
        if self.ego_lane >= self.lanes:
            raise ConfigError(f"scenario.ego_lane {self.ego_lane} is not one of the "
                              f"{self.lanes} lanes.")
        if self.max_vehicles > self.lanes * (self.slots_behind + self.slots_ahead + 1) - 1:
            raise ConfigError("scenario.max_vehicles exceeds the start grid's free slots.")

    # -- the road ----------------------------------------------------------------------
    @property
    def edges(self) -> tuple[float, float]:
        """The road's right and left edges, ``y`` [m]."""
        return -0.5 * self.lane_width, (self.lanes - 0.5) * self.lane_width

    def road(self, lane: int) -> LanePath:
        """The ego's reference in ``lane``: the rightmost lane's centreline, the line
        kept ``lane * lane_width`` to its left, the corridor the road's edges."""
        pts = np.array([[-ROAD_END, 0.0], [ROAD_END, 0.0]])
        right, left = self.edges
        if not self.road_edges:
            return LanePath(pts, lane * self.lane_width)
        return LanePath(pts, lane * self.lane_width, left=left, right=-right)

    def lane_line(self, lane: int) -> LanePath:
        """An other's lane: its centreline (no corridor: it keeps its lane)."""
        y = lane * self.lane_width
        return LanePath(np.array([[-ROAD_END, y], [ROAD_END, y]]))

    def idm(self, desired_speed: float, headway: float) -> IDMParams:
        return IDMParams(desired_speed, headway, self.idm_accel, self.idm_decel,
                         self.idm_min_gap)


class LaneChangingEgo:
    """The ego's lane choice and speed rule around its decision maker (see the module
    notes); ``origin`` is the lane it drives in, ``target`` the one it heads for (equal:
    no change under way)."""

    def __init__(self, inner: Any, config: Highway4Config) -> None:
        self.inner, self.config = inner, config
        self.origin = self.target = config.ego_lane
        self.since = -math.inf  #: when the last change ended (completed or abandoned)
        self.changes = self.aborts = 0
        self._lanes_set: set[str] = set()

    @property
    def method(self) -> Any:
        return self.inner.method

    def _accel(self, me: Car, cars: Sequence[Car], lane: int) -> float:
        c = self.config
        lead, _ = neighbours(me, cars, lane, c.lane_width, c.occupy)
        return idm_accel(c.idm(c.ego_speed, c.ego_headway), me.v,
                         None if lead is None else (lead[0], lead[1].v))

    def _accept(self, me: Car, cars: Sequence[Car], lane: int, headway: float,
                horizon: float) -> bool:
        c = self.config
        return gap_acceptable(me, cars, lane, c.lane_width, c.occupy, lead_headway=headway,
                              lag_headway=headway, min_gap=c.change_min_gap,
                              horizon=horizon)

    def decide(self, stamp: float, me: Car, cars: Sequence[Car]) -> None:
        """Complete, abandon or start a lane change (MOBIL-like, politeness 0)."""
        c = self.config
        w = c.lane_width
        if self.target != self.origin:
            if abs(me.y - self.target * w) <= c.settle:
                self.origin, self.since, self.changes = self.target, stamp, self.changes + 1
            elif (abs(me.y - self.origin * w) < 0.5 * w
                  and not self._accept(me, cars, self.target, c.abort_headway, 0.0)):
                self.target, self.since, self.aborts = self.origin, stamp, self.aborts + 1
            return
        if stamp - self.since < c.change_cooldown:
            return
        here = self._accel(me, cars, self.origin)
        best, gain = None, c.change_gain
        for lane in (self.origin - 1, self.origin + 1):
            if not 0 <= lane < c.lanes:
                continue
            if not self._accept(me, cars, lane, c.change_headway, c.change_time):
                continue
            there = self._accel(me, cars, lane) - here
            if there > gain:
                best, gain = lane, there
        if best is not None:
            self.target = best

    def desired_speed(self, me: Car, cars: Sequence[Car]) -> float:
        """The ego's IDM speed rule behind the leader of its lane (the slower of its two
        lanes during a change)."""
        c = self.config
        acc = min(self._accel(me, cars, lane) for lane in {self.origin, self.target})
        return float(np.clip(me.v + acc * c.speed_lookahead, 0.0, c.ego_speed))

    def references(self, stamp: float, ego: Observation,
                   others: Sequence[Observation]) -> tuple[LanePath, float]:
        """This tick's lane choice (:meth:`decide`): the ego's lane reference (its target
        lane, the road's edges its corridor) and desired speed, what :meth:`step` gives
        its planner; the sim node publishes them on ``pcpg/lane_references`` stamped
        with the tick, so the planner nodes get the same."""
        me, cars = cars_of([ego])[0], cars_of(others)
        self.decide(stamp, me, cars)
        return self.config.road(self.target), self.desired_speed(me, cars)

    def step(self, stamp: float, ego: Observation, others: Sequence[Observation],
             **kw: Any) -> Decision:
        c = self.config
        road, speed = self.references(stamp, ego, others)
        inner = self.inner
        if hasattr(inner, "set_lane"):
            inner.set_lane(ego.id, road)
            inner.set_desired_speed(speed)
            for o in others:  # the others keep their lanes: set once
                if o.id not in self._lanes_set:
                    inner.set_lane(o.id, c.lane_line(lane_of(float(o.position[1]),
                                                             c.lane_width, c.lanes)))
                    self._lanes_set.add(o.id)
        else:  # PCCA: a straight lane per agent, its desired speed in its config
            inner.lanes[ego.id] = (np.array([float(ego.position[0]),
                                             self.target * c.lane_width]),
                                   np.array([1.0, 0.0]))
            inner.config = dataclasses.replace(inner.config, ego_desired_speed=speed)
        players = nearest_players(ego, others, c.max_players)  # as the planner nodes do
        return inner.step(stamp, ego, players, **kw)  # type: ignore[no-any-return]


@dataclasses.dataclass
class Highway4Scenario:
    """The lane-changing ego among N IDM drivers on the four-lane road."""

    config: Highway4Config
    planner_config: PlannerConfig
    name: ClassVar[str] = "highway4"
    model: ClassVar[Model] = Model.PLANAR
    #: what the planner nodes are told beyond the parameter file (``pcpg run``): the
    #: others are path agents, and the ego plays with at most ``max_players`` of them
    others_model: ClassVar[Model] = Model.PATH

    @property
    def node_params(self) -> dict[str, Any]:
        return {"others_model": self.others_model.value,
                "max_players": self.config.max_players}

    @property
    def steps(self) -> int:
        return int(round(self.config.duration / self.planner_config.dt))

    @property
    def ego_heading(self) -> FloatArray:
        return np.array([1.0, 0.0])

    def sample(self, rng: np.random.Generator) -> dict[str, float]:
        """N, then per vehicle slot (lane and x), desired speed and theta; every one of
        the ``max_vehicles`` draws, so the stream is the same for any N."""
        c = self.config
        n = int(rng.integers(c.min_vehicles, c.max_vehicles + 1))
        slots = [(lane, k) for lane in range(c.lanes)
                 for k in range(-c.slots_behind, c.slots_ahead + 1)
                 if (lane, k) != (c.ego_lane, 0)]
        order = rng.permutation(len(slots))
        out: dict[str, float] = {"vehicles": float(n)}
        for j in range(1, c.max_vehicles + 1):
            lane, k = slots[int(order[j - 1])]
            x = k * c.slot_spacing + float(rng.uniform(-c.slot_jitter, c.slot_jitter))
            speed = float(rng.uniform(c.speed_min, c.speed_max))
            theta = float(rng.uniform(c.theta_min, c.theta_max))
            if j <= n:
                out.update({f"lane_v{j}": float(lane), f"x_v{j}": x,
                            f"speed_v{j}": speed, f"theta_v{j}": theta})
        return out

    def headway(self, theta: float) -> float:
        """An other's IDM time gap: headway_max at theta_min, headway_min at theta_max."""
        c = self.config
        span = max(c.theta_max - c.theta_min, 1e-9)
        share = float(np.clip((theta - c.theta_min) / span, 0.0, 1.0))
        return c.headway_max - share * (c.headway_max - c.headway_min)

    def starts(self, sample: dict[str, float]) -> list[tuple[str, int, float, float]]:
        """Every car's start ``(id, lane, x, speed)``, the ego first: each at its desired
        speed or, if slower, the car's ahead of it in its lane (the ego too)."""
        c = self.config
        n = int(sample["vehicles"])
        cars = [("ego", c.ego_lane, 0.0, c.ego_speed)]
        cars += [(f"v{j}", int(sample[f"lane_v{j}"]), sample[f"x_v{j}"],
                  sample[f"speed_v{j}"]) for j in range(1, n + 1)]
        out: dict[str, tuple[str, int, float, float]] = {}
        for lane in range(c.lanes):
            ahead = math.inf
            for i, ln, x, want in sorted((t for t in cars if t[1] == lane),
                                         key=lambda t: -t[2]):
                v = min(want, ahead)
                out[i] = (i, ln, x, v)
                ahead = v
        return [out[t[0]] for t in cars]

    def lane_paths(self, sample: dict[str, float]) -> dict[str, LanePath]:
        """Every agent's lane at the start (published on ``pcpg/lane_references``)."""
        c = self.config
        return {i: c.road(lane) if i == "ego" else c.lane_line(lane)
                for i, lane, _, _ in self.starts(sample)}

    def build(self, sample: dict[str, float], method: str, cache: ProblemCache) -> World:
        c, pc = self.config, self.planner_config
        inner: Any
        if method in ("pcca", "pcca-clipped"):
            inner = ego_policy(pc, method, Model.PLANAR, cache)
        else:  # pg-known is told each driver's desired speed and theta as its cost
            n = int(sample["vehicles"])
            known = {f"v{j}": CostParams.typical(pc, theta=sample[f"theta_v{j}"],
                                                 desired_speed=sample[f"speed_v{j}"])
                     for j in range(1, n + 1)} if method == "pg-known" else None
            inner = PCPGPlanner(pc, method="pg" if method == "pg-known" else method,
                                model=Model.PLANAR, others_model=self.others_model,
                                cache=cache, known_costs=known)
            for i in ["ego", *(f"v{j}" for j in range(1, int(sample["vehicles"]) + 1))]:
                inner.set_agent(i, length=c.car_length, width=c.car_width)
        axis = np.array([1.0, 0.0])
        agents = []
        for i, lane, x, v in self.starts(sample):
            pos, vel = np.array([x, lane * c.lane_width]), v * axis
            if i == "ego":
                agents.append(SimAgent(id=i, position=pos, velocity=vel, heading=axis.copy(),
                                       policy=LaneChangingEgo(inner, c),  # type: ignore[arg-type]
                                       length=c.car_length, width=c.car_width))
                continue
            j = i[1:]
            driver = IDMDriver(c.idm(sample[f"speed_v{j}"], self.headway(sample[f"theta_v{j}"])),
                               lane=lane, lane_width=c.lane_width, occupy=c.occupy,
                               accel_max=pc.accel_max, jerk_limit=c.jerk_limit, dt=pc.dt)
            agents.append(SimAgent(id=i, position=pos, velocity=vel, heading=axis.copy(),
                                   model=Model.PATH, policy=driver,  # type: ignore[arg-type]
                                   length=c.car_length, width=c.car_width))
        return World(agents, pc.dt, world_accel_limit(pc, method))

    # -- metrics -----------------------------------------------------------------------
    def run_metrics(self, trace: RunTrace) -> RunMetrics:
        """The runner's metrics on the rectangles; speed deviation against ego_speed."""
        pc = self.planner_config
        return run_metrics(trace, heading=self.ego_heading, desired_speed=self.config.ego_speed,
                           safe_distance=pc.safe_distance, footprint=True)

    def front_gaps(self, trace: RunTrace) -> FloatArray:
        """Per sample, the bumper gap [m] from the ego's rectangle to the nearest
        rectangle ahead sharing lateral space with it (nan: none within the run)."""
        c = self.config
        axis = self.ego_heading
        out = np.full(trace.positions.shape[0], np.nan)
        for k, (pos, vel) in enumerate(zip(trace.positions, trace.velocities, strict=True)):
            rects = [car_corners(p, body_axis(v, axis), c.car_length, c.car_width)
                     for p, v in zip(pos, vel, strict=True)]
            gaps = [g for j in range(1, len(rects)) if pos[j, 0] > pos[0, 0]
                    and (g := longitudinal_gap(rects[0], rects[j], axis)) is not None]
            if gaps:
                out[k] = min(gaps)
        return out

    def extra_metrics(self, trace: RunTrace) -> dict[str, float]:
        """``off_road_s``: time [s] with a corner of the ego's rectangle outside the road
        edges (``EDGE_SUBSTEPS`` points per step of the linear motion, each standing for
        ``dt / EDGE_SUBSTEPS``); ``edge_excess_m``: the farthest a corner got past an
        edge; ``front_gap_min_m`` / ``front_gap_p10_m`` / ``front_gap_median_m``: the
        front gap's minimum, 10th percentile and median over the run's samples with a
        car ahead; ``lane_changes``: how often the lane nearest the ego's centre
        changed; ``lane_offset_avg_m`` / ``lane_offset_max_m``: the mean and largest
        distance of its centre from the nearest lane centre (a lane change passes 1.85
        m); ``speed_mean``: its mean speed along the road [m/s]."""
        c = self.config
        right, left = c.edges
        pos, vel = trace.positions[:, 0], trace.velocities[:, 0]
        worst, outside = -math.inf, 0
        for k in range(pos.shape[0] - 1):
            axis = body_axis(vel[k], self.ego_heading)
            for q in range(EDGE_SUBSTEPS):
                p = pos[k] + (q / EDGE_SUBSTEPS) * (pos[k + 1] - pos[k])
                ys = car_corners(p, axis, c.car_length, c.car_width)[:, 1]
                excess = max(float(ys.max()) - left, right - float(ys.min()))
                worst = max(worst, excess)
                outside += excess > 0.0
        front = self.front_gaps(trace)
        seen = front[~np.isnan(front)]
        lanes = [lane_of(float(y), c.lane_width, c.lanes) for y in pos[:, 1]]
        offset = np.abs(pos[:, 1] - c.lane_width * np.array(lanes))

        def stat(f: Callable[[FloatArray], Any]) -> float:  # of the front gaps seen [m]
            return float(f(seen)) if seen.size else math.nan

        def p10(gaps: FloatArray) -> Any:
            return np.percentile(gaps, 10)

        return {"off_road_s": outside * trace.dt / EDGE_SUBSTEPS,
                "edge_excess_m": max(worst, 0.0),
                "front_gap_min_m": stat(np.min),
                "front_gap_p10_m": stat(p10),
                "front_gap_median_m": stat(np.median),
                "lane_changes": float(sum(a != b for a, b in itertools.pairwise(lanes))),
                "lane_offset_avg_m": float(offset.mean()),
                "lane_offset_max_m": float(offset.max()),
                "speed_mean": float(np.mean(vel[:, 0]))}


SPEC = ScenarioSpec(
    name="highway4",
    title="Straight four-lane highway, 5 m x 2 m cars, road edges, 6-12 IDM drivers, "
          "ego lane changes (issue 16)",
    kind=Kind.SAMPLED, config=Highway4Config, scenario=Highway4Scenario,
    planner={
        "comfort_distance": PlannerValue(
            6.0, "d_d: 6 m, 1.6 lane widths: a car side by side in the next lane (3.7 m) "
                 "costs 36 / 14.7 = 2.4 per step, not the 15 m default's 15, which pushed "
                 f"the ego 1.7 m off its lane centre and then 4 m into the lane beside, "
                 f"4.5 m behind a car ({CALIBRATION}: 10th-percentile front gap 6.1 m -> "
                 "31.6 m at the worst run; the IDM speed rule keeps the following gap)"),
        "q_lat": PlannerValue(
            1.0, "Q on the lateral offset from the lane reference: 1 (not 0.1), so a car "
                 "exactly alongside (its push 2 d_d^2 d / (d^2 + delta)^2 = 1.2 per m per "
                 "step at 3.7 m, less farther out) is balanced by 2 q_lat dy within "
                 "about 0.45 m of the centre, and a 3.7 m lane change pulls at the box "
                 f"limit ({CALIBRATION}: mean offset from the nearest lane centre 0.11 m, "
                 "heading deviation at most 4.2 deg)"),
        "ego_desired_speed": PlannerValue(
            30.0, "scenario.ego_speed; the lane-change policy sets it every tick (its "
                  "IDM speed behind its lane's leader)"),
        "assumed_speed_mode": PlannerValue(
            "current", "each other is assumed to want the speed it is observed at (the "
                       "ego cannot know the sampled desired speeds); theta typical (1)"),
        "footprint_circles": PlannerValue(
            3, "the cover on: three circles of radius 1.30 m cover each 5 m x 2 m car, "
               "so the game and the corrector see the cars' length (issue 16)"),
        "edge_margin": PlannerValue(
            1.3, "the cover circles' radius: a centre this far inside an edge keeps the "
                 "2 m wide car's corners on the road at a heading error up to 7 deg "
                 "(1.0 + 2.5 sin 7 deg = 1.30 m)"),
        "reach_set": PlannerValue(
            "jerk", "the others are jerk-limited IDM drivers on their lanes (K1 = "
                    "scenario.jerk_limit, inside the action box): eq. 19 alone bounds "
                    "them, and the ball of C = K1 + K2 left no safe strategy between road "
                    "edges on the oncoming arc (docs/results.md)"),
    })
