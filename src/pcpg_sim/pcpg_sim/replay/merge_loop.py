"""Closed loop for an NGSIM merge episode (``bags/ngsim/EPISODE``) through the node classes.

The episode loop is the study's (:func:`pcpg_sim.core.merge.run_loop`); only the decider
differs: :class:`NodeDecider` acts as the AV graph's merge front end around fresh
predictor and corrector nodes. Each tick it publishes each agent's lane reference and
the ego's desired speed on ``pcpg/lane_references``, stamped with the tick, then the
tick's ``/clock`` and odometry in the set-up's lane-aligned frame, and waits for the
corrector's ``ego/cmd_accel`` of that stamp. Every step is a message through the nodes'
own subscriptions (:mod:`.bus`: serialized, no DDS), in lockstep.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from pcpg_msgs_py import (
    AGENTS_ODOM,
    CLOCK,
    CMD,
    CORRECTOR_STATUS,
    DIAGNOSTICS,
    EGO_ODOM,
    LANE_REFERENCES,
    BagMessage,
    CorrectorStatus,
    LaneReference,
    LaneReferences,
    from_accel,
    seconds_to_ns,
    to_clock,
    to_lane_references,
    to_odometry,
)
from pcpg_planner.core.params import to_mapping

from .bag import ReplayError, load_bag, merge_streams, stamp_ns, write_bag
from .bus import TICK_LIMIT, NodeGraph, node_parameters
from .diff import Divergence, Tolerance, close, lookup
from .result import ReplayResult

__all__ = ["MERGE_DISTANCE_TOLERANCE", "NodeDecider", "is_merge_episode",
           "merge_closed_loop"]

MERGE_DISTANCE_TOLERANCE = 0.1
"""[m] how far the closed loop's minimum longitudinal distance may be from the ROS-free
study's on a merge episode. The two pose the same games with the same float64 numbers
(Odometry carries float64), so they agree to solver round-off (measured: ego positions
within 3.2e-11 m over 80 ticks of 9_1 v434); 0.1 m, a fiftieth of a car length, still
flags any decision that lands on another branch."""


def is_merge_episode(parameters: Mapping[str, Any] | None) -> bool:
    """Whether a bag's parameters are those of an NGSIM merge episode (importer)."""
    return bool(parameters) and "episode" in parameters and "lanes" in parameters  # type: ignore[operator]


class NodeDecider:
    """A :class:`pcpg_sim.core.merge.Decider` that asks the nodes of ``graph``.

    :attr:`sent` keeps every input it fed (contract topic, stamp), so the run can be
    written as a bag and replayed open loop."""

    def __init__(self, graph: NodeGraph, episode_id: str) -> None:
        self.graph, self.episode_id = graph, episode_id
        self.sent: list[BagMessage] = []
        self.ticks: list[int] = []

    def _send(self, topic: str, msg: Any, stamp: int) -> None:
        from pcpg_msgs_py import MESSAGE_TYPES

        self.sent.append(BagMessage(topic, MESSAGE_TYPES[topic], stamp, msg))
        self.graph.send(topic, msg)

    def decide(self, t: float, plan: Any) -> Any:
        from pcpg_planner.nodes.adapters import message_observation

        from ..core.merge import TickDecision

        stamp = seconds_to_ns(t)
        self.ticks.append(stamp)
        references = LaneReferences(t, tuple(
            LaneReference.along(line.agent_id, line.point, line.direction, line.speed)
            for line in plan.lines))
        graph = self.graph
        seen = len(graph.bus.published)
        self._send(CLOCK, to_clock(t), stamp)
        self._send(LANE_REFERENCES, to_lane_references(references), stamp)
        for obs in plan.others:
            self._send(AGENTS_ODOM, to_odometry(message_observation(obs, t)), stamp)
        self._send(EGO_ODOM, to_odometry(message_observation(plan.ego, t)), stamp)
        command: list[Any] = []
        cmd_topic = graph.resolved[CMD]

        def answered() -> bool:
            for topic_name, msg in graph.bus.published[seen:]:
                if topic_name == cmd_topic and stamp_ns(msg, -1) == stamp:
                    command.append(from_accel(msg).acceleration)
                    return True
            return False

        if not graph.spin_until(answered):
            raise ReplayError(f"{self.episode_id}: no ego/cmd_accel for t = {t:.1f} s "
                              f"after {TICK_LIMIT:.0f} s of wall time.")
        return TickDecision(command[0], self._safe(seen, stamp))

    def _safe(self, seen: int, stamp: int) -> bool | None:
        """Whether the corrector found a safe strategy at ``stamp``, from its diagnostics
        (published in the callback that sent the command); None if it sent none."""
        topic = self.graph.resolved[DIAGNOSTICS]
        for topic_name, msg in self.graph.bus.published[seen:]:
            if topic_name == topic and stamp_ns(msg, -1) == stamp:
                for status in msg.status:
                    if status.name == CORRECTOR_STATUS:
                        values = {kv.key: kv.value for kv in status.values}
                        return CorrectorStatus.from_values(values).safe
        return None


def run_nodes(episode: Any, planner_cfg: Any, merge_cfg: Any, notes: list[str], *,
              steps: int | None = None, out: str | Path | None = None) -> tuple[Any, list[int]]:
    """The merge episode through fresh PredictorNode and CorrectorNode objects; ``out``
    writes its inputs, outputs and parameters as a bag that replays open loop."""
    from rclpy.parameter import Parameter

    from ..core.merge import MergeSetup, run_loop

    params = {"planner": to_mapping(planner_cfg), "scenario": to_mapping(merge_cfg),
              "run": {"scenario_name": "merge", "episode": episode.id, "method": "pcpg",
                      "model": "planar"}}
    overrides = [*node_parameters(params, False),
                 # lockstep: every input of a tick is in before the nodes spin, so a
                 # snapshot whose player left need not wait the live 0.1 s
                 Parameter("snapshot_grace", value=0.01),
                 # the harness sends at most max_players others (the TTC rule's cap): the
                 # nodes build every game size at start and keep them all
                 Parameter("max_players", value=int(merge_cfg.max_players))]
    corrector = [*overrides, Parameter("method", value="pcpg"),
                 Parameter("prediction_timeout", value=60.0)]
    with NodeGraph(overrides, corrector) as graph:
        decider = NodeDecider(graph, episode.id)
        run = run_loop(episode, MergeSetup(episode, merge_cfg), decider,
                       planner_cfg.accel_max, steps=steps)
        fallbacks = sum(int(n.fallbacks) for n in graph.nodes)
        if out is not None:
            write_bag(out, merge_streams(decider.sent, graph.outputs()), parameters=params)
            notes.append(f"The run through the nodes was recorded to {out}.")
    if fallbacks:
        notes.append(f"The nodes took the braking fallback {fallbacks} time(s).")
    return run, decider.ticks


def merge_closed_loop(bag: str | Path, *, params_file: str | Path | None = None,
                      overrides: Mapping[str, Any] | None = None,
                      distance_tolerance: float | None = None,
                      tolerances: Sequence[tuple[str, Tolerance]] = (),
                      steps: int | None = None, out: str | Path | None = None,
                      ) -> ReplayResult:
    """Replay a merge episode (``bags/ngsim/EPISODE``) in closed loop through the real
    predictor and corrector node classes (:class:`NodeDecider`), and compare its outcome
    with the ROS-free study's (:func:`pcpg_sim.core.merge.run_episode`) run with the same
    parameters; ``steps`` caps the decisions of both, ``out`` records the node run.

    Parameters: ``config/merge.yaml`` (or ``params_file``), with ``overrides``
    (``planner.KEY`` / ``scenario.KEY``); ``planner.time_budget`` is raised to
    :data:`~.golden.GOLDEN_BUDGET` for both runs unless overridden, so a loaded machine
    does not cut a solve short in one of them. Divergences: ``outcome`` fields
    ``merged``, ``collision``, ``unsafe_ticks`` (exact) and ``min_distance`` (within
    ``distance_tolerance`` [m])."""
    import numpy as np

    from ..commands.merge import load_merge_config
    from ..core.merge import run_episode
    from ..importer import read_episode
    from .golden import GOLDEN_BUDGET

    path = Path(bag)
    loaded = load_bag(path)
    if not is_merge_episode(loaded.parameters):
        raise ReplayError(f"The bag {path} is not a merge episode (no episode/lanes "
                          "parameters).")
    if distance_tolerance is None:  # --tolerance outcome:min_distance=VALUE, or the default
        rule = lookup([*tolerances, ("*", Tolerance(MERGE_DISTANCE_TOLERANCE))],
                      "outcome:min_distance")
        distance_tolerance = math.inf if rule.ignore else rule.atol
    episode = read_episode(path)
    planner_cfg, merge_cfg = load_merge_config(
        params_file, {"planner.time_budget": GOLDEN_BUDGET, **(overrides or {})})
    notes = [*loaded.notes, f"Merge episode {episode.id}: {episode.steps} steps; "
             f"parameters {params_file or 'config/merge.yaml'}, planner.time_budget "
             f"{planner_cfg.time_budget} s in both runs."]
    nodes_run, ticks = run_nodes(episode, planner_cfg, merge_cfg, notes, steps=steps,
                                 out=out)
    study = run_episode(episode, planner_cfg, merge_cfg, steps=steps)
    divergences = []
    for field, want, got, tol in (
            ("merged", study.pcpg.merged, nodes_run.pcpg.merged, Tolerance(0.0)),
            ("collision", study.pcpg.collision, nodes_run.pcpg.collision, Tolerance(0.0)),
            ("min_distance", study.pcpg.min_distance, nodes_run.pcpg.min_distance,
             Tolerance(distance_tolerance)),
            ("unsafe_ticks", study.unsafe_ticks, nodes_run.unsafe_ticks, Tolerance(0.0))):
        if not close(want, got, tol):
            divergences.append(Divergence(-1, 0.0, "outcome", field, want, got, tol))
    gap = float(np.max(np.hypot(*(study.positions - nodes_run.positions).T)))
    notes.append(
        f"ROS-free study: merged {study.pcpg.merged} (step {study.pcpg.merge_step}), "
        f"collision {study.pcpg.collision}, min distance {study.pcpg.min_distance:.3f} m; "
        f"through the nodes: merged {nodes_run.pcpg.merged} (step "
        f"{nodes_run.pcpg.merge_step}), collision {nodes_run.pcpg.collision}, min distance "
        f"{nodes_run.pcpg.min_distance:.3f} m (tolerance {distance_tolerance:g} m); lane 5 "
        f"committed at step {study.commit_step} / {nodes_run.commit_step}; ticks without a "
        f"safe strategy {study.unsafe_ticks} / {nodes_run.unsafe_ticks}; largest ego "
        f"position difference {gap:.3g} m.")
    params = {"planner": to_mapping(planner_cfg), "scenario": to_mapping(merge_cfg)}
    return ReplayResult(loaded.path, "closed loop (merge episode, ROS node classes)",
                        ticks, [], {"outcome": 4}, divergences, notes, params,
                        out=None if out is None else Path(out), merge_runs=(study, nodes_run))
