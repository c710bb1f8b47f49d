"""Closed loop for a scenario bag: re-run the scenario through the ROS graph from the bag's
``run`` parameters (scenario_name, seed, run, method) and compare the trajectory, tick by
tick, with the bag's odometry and commands."""

from __future__ import annotations

import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from pcpg_msgs_py import AGENTS_ODOM, CMD, EGO_ODOM, BagMessage, seconds_to_ns

from .bag import RecordedBag, ReplayError, effective_parameters, load_bag, param_file
from .diff import Tolerance, diff_messages
from .merge_loop import is_merge_episode
from .result import ReplayResult

__all__ = ["Record", "closed_loop", "trajectory"]
def trajectory(bag: RecordedBag, ticks: Sequence[int]) -> list[BagMessage]:
    """Per tick, one flat record of every agent's position and velocity and the ego
    command (topic ``trajectory``)."""
    records: dict[int, dict[str, float]] = {t: {} for t in ticks}
    for m in bag.messages:
        if m.topic in (EGO_ODOM, AGENTS_ODOM) and m.stamp_ns in records:
            name = "ego" if m.topic == EGO_ODOM else m.msg.child_frame_id
            p, v = m.msg.pose.pose.position, m.msg.twist.twist.linear
            records[m.stamp_ns].update({
                f"{name}.position.x": p.x, f"{name}.position.y": p.y,
                f"{name}.velocity.x": v.x, f"{name}.velocity.y": v.y})
        elif m.topic == CMD and m.stamp_ns in records:
            a = m.msg.accel.linear
            records[m.stamp_ns].update({"command.x": a.x, "command.y": a.y})
    return [BagMessage("trajectory", "dict", t, Record(r)) for t, r in records.items()]


class Record:
    """A flat record that :func:`flatten` reads like a message."""

    def __init__(self, values: dict[str, float]) -> None:
        self._values = values

    def get_fields_and_field_types(self) -> dict[str, str]:
        return dict.fromkeys(self._values, "double")

    def __getattr__(self, name: str) -> Any:
        try:
            return self.__dict__["_values"][name]
        except KeyError:
            raise AttributeError(name) from None


def closed_loop(bag: str | Path, *, tolerances: Sequence[tuple[str, Tolerance]] = (),
                 params_file: str | Path | None = None,
                 overrides: Mapping[str, Any] | None = None,
                 out: str | Path | None = None) -> ReplayResult:
    """Re-run a bag in closed loop and compare: a merge episode (``bags/ngsim/``) through
    the node classes (:func:`merge_closed_loop`), any other bag through the ROS graph
    from its ``run`` parameters."""
    from ..ros_run import run_ros

    loaded = load_bag(bag)
    if is_merge_episode(loaded.parameters):
        from .merge_loop import merge_closed_loop

        return merge_closed_loop(bag, params_file=params_file, overrides=overrides,
                                 tolerances=tolerances, out=out)
    params, notes = effective_parameters(loaded.parameters, params_file, overrides)
    notes = [*loaded.notes, *notes]
    run = params.get("run", {})
    missing = [k for k in ("scenario_name", "seed", "run", "method") if k not in run]
    if missing:
        raise ReplayError(f"The bag {loaded.path} has no run.{missing[0]} in its parameters: "
                          "a closed loop needs scenario_name, seed, run and method (bags of "
                          "pcpg run --record have them).")
    ticks = loaded.ticks
    with tempfile.TemporaryDirectory(prefix="pcpg_replay_") as tmp:
        config = param_file(params, Path(tmp))
        ran = run_ros(str(run["scenario_name"]), seed=int(run["seed"]), run=int(run["run"]),
                      method=str(run["method"]), config=config, markers=False,
                      timeout=max(float(run.get("timeout", 2.0)), 30.0), record=out)
    if ran.summary.get("unanswered_ticks"):
        notes.append(f"{ran.summary['unanswered_ticks']} tick(s) of the re-run went "
                     "unanswered in time: the sim held the last command.")
    trace = ran.trace
    reference = trajectory(loaded, ticks)
    produced = []
    for k in range(min(len(trace.commands), len(ticks) if loaded.truncated else 10**9)):
        record: dict[str, float] = {}
        for j, name in enumerate(trace.ids):
            p, v = trace.positions[k, j], trace.velocities[k, j]
            record.update({f"{name}.position.x": float(p[0]), f"{name}.position.y": float(p[1]),
                           f"{name}.velocity.x": float(v[0]), f"{name}.velocity.y": float(v[1])})
        record.update({"command.x": float(trace.commands[k, 0]),
                       "command.y": float(trace.commands[k, 1])})
        stamp = seconds_to_ns(k * trace.dt)
        produced.append(BagMessage("trajectory", "dict", stamp, Record(record)))
    if not loaded.topic(CMD):  # an odometry-only bag: the ego's own commands are unknown
        for m in produced:
            m.msg.__dict__["_values"].pop("command.x")
            m.msg.__dict__["_values"].pop("command.y")
    last = ticks[-1] if loaded.truncated and ticks else None
    divergences = diff_messages(reference, produced, ticks, tolerances=tolerances,
                                compare_extra_after=last)
    if divergences and divergences[0].tick == 0:
        notes.append("The re-simulated initial state differs from the bag's: the scenario "
                     "or its sampling changed.")
    if out is not None:
        notes.append(f"The re-run was recorded to {out}.")
    return ReplayResult(loaded.path, "closed loop", ticks, produced,
                        {"trajectory": len(reference)}, divergences, notes, params,
                        out=None if out is None else Path(out))
