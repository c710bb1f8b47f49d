"""The sim node's world loop, ROS-free: a tick's observations out, one ego command in,
and what is recorded of the run, turned into the ``RunTrace`` and metrics of ``simulate()``.

The world's states and the applied ego commands are the sim's own; the decisions (the
predictor's and corrector's trajectories and figures) are what the planner nodes
published for each tick, so ``run_metrics`` and ``plot_run`` work on a ROS run as on a
``simulate()`` run. The order of the world's calls is ``simulate()``'s.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
import time
from typing import Any

import numpy as np

from pcpg_msgs_py import (
    CorrectorStatus,
    PredictionData,
    PredictorStatus,
    seconds_to_ns,
)
from pcpg_planner.core.game import FloatArray
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.planner import Decision, Observation, Prediction
from pcpg_planner.nodes.adapters import core_prediction, decision_diagnostics

from ..core.world import RunMetrics, RunTrace, World, run_metrics, stacked

__all__ = ["SimLoop", "TickRecord", "TraceRecorder"]


@dataclasses.dataclass(frozen=True)
class TickRecord:
    """One applied tick: its stamp, the command applied and how it was obtained."""

    stamp: float  #: [s]
    command: FloatArray  #: ego world acceleration applied [m/s^2]
    answered: bool  #: a command answering this tick arrived in time
    round_trip: float  #: wall time from publishing the tick to its command [s] (nan: none)
    others_time: float  #: wall time of the other agents' own decisions [s]


class TraceRecorder:
    """Collects the world's states per tick and the planner nodes' outputs per stamp."""

    def __init__(self, world: World) -> None:
        self.ids = tuple(a.id for a in world.agents)
        self.dt = world.dt
        self.positions = [np.stack([a.position for a in world.agents])]
        self.velocities = [np.stack([a.velocity for a in world.agents])]
        self.sizes = np.array([[a.length, a.width] for a in world.agents])
        self.headings = np.stack([a.heading for a in world.agents])
        #: each car's lane direction at each sample (None: no curved lane), as the runner
        #: records it: a standing car's rectangle is judged along its lane where it stands
        self.orientations = [world.orientations()]
        self.ticks: list[TickRecord] = []
        self.predictions: dict[int, PredictionData] = {}
        self.corrected: dict[int, PredictionData] = {}
        self.predictor_status: dict[int, PredictorStatus] = {}
        self.corrector_status: dict[int, CorrectorStatus] = {}

    def step(self, world: World, record: TickRecord) -> None:
        """Record the state after ``world`` stepped with ``record.command``."""
        self.ticks.append(record)
        self.positions.append(np.stack([a.position for a in world.agents]))
        self.velocities.append(np.stack([a.velocity for a in world.agents]))
        self.headings = np.stack([a.heading for a in world.agents])
        self.orientations.append(world.orientations())

    def add_prediction(self, data: PredictionData, *, corrected: bool) -> None:
        table = self.corrected if corrected else self.predictions
        table[seconds_to_ns(data.stamp)] = data

    def add_status(self, stamp: float, status: PredictorStatus | CorrectorStatus) -> None:
        """Keep a planner node's status of the tick ``stamp``."""
        ns = seconds_to_ns(stamp)
        if isinstance(status, PredictorStatus):
            self.predictor_status[ns] = status
        else:
            self.corrector_status[ns] = status

    def has_outputs(self, stamp: float) -> bool:
        """Whether the corrected prediction and both statuses of ``stamp`` are in."""
        ns = seconds_to_ns(stamp)
        return ns in self.corrected and ns in self.predictor_status \
            and ns in self.corrector_status

    def _decision(self, tick: TickRecord) -> Decision:
        ns = seconds_to_ns(tick.stamp)
        empty = Prediction(ids=self.ids, actions={}, positions=np.full((1, len(self.ids), 2),
                           math.nan), velocities=np.full((1, len(self.ids), 2), math.nan),
                           accelerations=np.full((len(self.ids), 2), math.nan))
        pred = core_prediction(self.predictions[ns]) if ns in self.predictions else empty
        corr = core_prediction(self.corrected[ns]) if ns in self.corrected else empty
        diag = decision_diagnostics(self.predictor_status.get(ns),
                                    self.corrector_status.get(ns))
        return Decision(stamp=tick.stamp, command=tick.command, ego_action=tick.command,
                        prediction=pred, corrected=corr, diagnostics=diag)

    def trace(self) -> RunTrace:
        """The run as a RunTrace (a tick whose statuses never came has the core's default
        diagnostics for what is missing)."""
        return RunTrace(ids=self.ids, dt=self.dt, positions=np.stack(self.positions),
                        velocities=np.stack(self.velocities),
                        commands=np.stack([t.command for t in self.ticks]),
                        decisions=[self._decision(t) for t in self.ticks],
                        sizes=self.sizes, headings=self.headings,
                        orientations=stacked(self.orientations))

    def metrics(self, trace: RunTrace, scenario: Any) -> RunMetrics:
        """The run's metrics as the ROS-free runner judges them (the scenario's own
        ``run_metrics`` if it has one: a ROS run and a study row of one seed agree)."""
        pc = scenario.planner_config
        own = getattr(scenario, "run_metrics", None)
        if own is not None:
            judged: RunMetrics = own(trace)
            return judged
        return run_metrics(trace, heading=scenario.ego_heading,
                           desired_speed=pc.ego_desired_speed, safe_distance=pc.safe_distance,
                           footprint=pc.footprint_circles > 1)

    def timing(self) -> dict[str, Any]:
        """Wall-time figures of the ticks [ms] and how many went unanswered.

        ``decision_ms_median`` is the planner's own time per tick (the predictor's solve
        plus the corrector's, as they report it); the overhead of a tick is its round trip
        minus that: transport, conversions, executor work (the other agents' own
        decisions, ``others_ms``, come after the round trip: :meth:`SimLoop.apply`).
        ``overhead_ms`` holds it per tick (None: unanswered, or a status missing),
        ``overhead_ms_median`` its median.

        ``stage_overhead_ms`` (and ``stage_ms_median``, ``stage_overhead_ms_median``): the
        same over the two nodes' whole stage calls (``stage_time_s``: the corrector's game
        build, omega and rollouts and the predictor's stage glue count as planner work,
        as in a ROS-free run), nan where a status does not tell it."""
        others = [t.others_time for t in self.ticks]
        trips, decided, overhead, staged, stage_overhead = [], [], [], [], []
        for t in self.ticks:
            ns = seconds_to_ns(t.stamp)
            pred, corr = self.predictor_status.get(ns), self.corrector_status.get(ns)
            decision = stages = math.nan
            if pred is not None and corr is not None:
                decision = pred.solve_time_s + corr.corrector_time_s
                decided.append(decision)
                if pred.stage_time_s is not None and corr.stage_time_s is not None:
                    stages = pred.stage_time_s + corr.stage_time_s
                    staged.append(stages)
            if not math.isnan(t.round_trip):
                trips.append(t.round_trip)
            overhead.append(t.round_trip - decision)  # nan unless both are known
            stage_overhead.append(t.round_trip - stages)

        def ms(values: list[float], f: Any) -> float:
            values = [v for v in values if not math.isnan(v)]
            return 1e3 * f(values) if values else math.nan

        return {"ticks": len(self.ticks),
                "unanswered_ticks": sum(1 for t in self.ticks if not t.answered),
                "round_trip_ms_median": ms(trips, statistics.median),
                "round_trip_ms_max": ms(trips, max),
                "decision_ms_median": ms(decided, statistics.median),
                "overhead_ms_median": ms(overhead, statistics.median),
                "stage_ms_median": ms(staged, statistics.median),
                "stage_overhead_ms_median": ms(stage_overhead, statistics.median),
                "others_time_ms_median": ms(others, statistics.median),
                "overhead_ms": [1e3 * v for v in overhead],
                "stage_overhead_ms": [1e3 * v for v in stage_overhead],
                "others_ms": [1e3 * v for v in others]}


class SimLoop:
    """One scenario sample's world, stepped one tick at a time by the sim node."""

    def __init__(self, scenario: Any, sample: dict[str, float]) -> None:
        self.scenario = scenario
        cache = ProblemCache(scenario.planner_config.max_iter)
        self.world = scenario.build(sample, "pcpg", cache)  # the ego's policy is unused
        self.recorder = TraceRecorder(self.world)
        self.last = np.zeros(2)  #: the command held when none answers a tick
        self.sent = 0.0  #: wall time the current tick went out
        self._others: dict[str, FloatArray] = {}
        self._others_time = 0.0

    @property
    def stamp(self) -> float:
        """Sim time of the current tick [s]."""
        return self.world.time

    @property
    def done(self) -> bool:
        return self.world.tick >= self.scenario.steps

    def observations(self) -> list[Observation]:
        """The current tick's observations (ego first); the tick counts as sent now."""
        self.sent = time.perf_counter()
        return self.world.observations()

    def decide_others(self) -> None:
        """The other agents decide at this tick with their own (true) policies."""
        start = time.perf_counter()
        self._others = self.world.others_commands()
        self._others_time = time.perf_counter() - start

    def apply(self, command: FloatArray | None) -> None:
        """Step the world with the ego ``command`` (None: none came, hold the last).

        The other agents decide here, once the ego's command is in (the world's calls keep
        ``simulate()``'s order: observations, the others' commands, the step): their
        decisions are the sim's own work and stay out of the round trip it measures, and
        they do not take the CPU from the planner nodes while those solve the tick."""
        answered = command is not None
        cmd = np.array(command if answered else self.last, float)
        trip = time.perf_counter() - self.sent if answered else math.nan
        stamp = self.world.time
        self.decide_others()
        self.world.step(cmd, self._others)
        self.last = cmd
        self.recorder.step(self.world, TickRecord(stamp, cmd, answered, trip,
                                                  self._others_time))

    def result(self) -> tuple[RunTrace, RunMetrics, dict[str, Any]]:
        """The run's trace, metrics and timing figures."""
        trace = self.recorder.trace()
        return trace, self.recorder.metrics(trace, self.scenario), self.recorder.timing()
