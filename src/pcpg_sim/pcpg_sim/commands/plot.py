"""``pcpg plot RUN_OR_BAG``: the paper's Fig. 6 view of one run or one recorded bag,
beside the ego-to-agent distance (against d_safe) and the ego's commands (against the
action box) over time.

``RUN_OR_BAG`` is either a rosbag2 folder (or ``.mcap`` file) written by ``pcpg run
--record`` / ``pcpg demo``, or a run named ``SCENARIO[:METHOD[:SEED[:RUN]]]`` (for example
``intersection:pcpg:0:3``), which is simulated ROS-free first, exactly as a study runs it.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from pcpg_planner.core.errors import PCPGError

from .. import jsonout

__all__ = ["register", "trace_from_bag"]


def _is_bag(text: str) -> bool:
    p = Path(text)
    return (p.is_dir() and ((p / "metadata.yaml").exists() or any(p.glob("*.mcap")))) or (
        p.is_file() and p.suffix == ".mcap")


def trace_from_bag(path: str | Path) -> Any:
    """A trace-like object of a recorded bag, enough for :func:`pcpg_sim.plot.plot_run`:
    ``ids``, ``positions`` (NaN where an agent is not in view) and their ``times`` (the
    ego's stamps) from ``ego/odom`` and ``agents/odom``, each
    tick's predictions (``decisions``) from ``pcpg/prediction`` and
    ``pcpg/corrected_prediction``, the ego ``commands`` and their ``command_times`` from
    ``ego/cmd_accel``, ``dt`` from the predictions (else the stamps), and the recorded
    ``planner`` parameters (``pcpg/parameters``; empty if the bag has none)."""
    from pcpg_msgs_py.bag import read_bag, read_parameters
    from pcpg_msgs_py.convert import from_accel, from_odometry, from_trajectory
    from pcpg_msgs_py.topics import AGENTS_ODOM, CMD, CORRECTED, EGO_ODOM, PREDICTION

    msgs = read_bag(path, topics=[EGO_ODOM, AGENTS_ODOM, PREDICTION, CORRECTED, CMD])
    states: dict[float, dict[str, np.ndarray]] = {}
    preds: dict[str, dict[float, Any]] = {PREDICTION: {}, CORRECTED: {}}
    commands: dict[float, tuple[float, float]] = {}
    ego_id = None
    for m in msgs:
        topic = m.topic.lstrip("/")
        if topic in (EGO_ODOM, AGENTS_ODOM):
            obs = from_odometry(m.msg)
            if topic == EGO_ODOM:
                ego_id = obs.agent_id
            states.setdefault(round(obs.stamp, 6), {})[obs.agent_id] = np.asarray(
                obs.position, float)
        elif topic == CMD:
            cmd = from_accel(m.msg)
            commands[round(cmd.stamp, 6)] = cmd.acceleration
        else:
            data = from_trajectory(m.msg)
            preds[topic][round(data.stamp, 6)] = data
    if not states or ego_id is None:
        raise PCPGError(f"The bag {str(path)!r} has no ego/odom and agents/odom messages "
                        "to draw.")
    stamps = sorted(states)
    others = sorted({a for s in states.values() for a in s} - {ego_id})
    ids = (ego_id, *others)
    if preds[PREDICTION]:
        first = preds[PREDICTION][min(preds[PREDICTION])]
        if set(first.ids) == set(ids):
            ids = tuple(first.ids)
    stamps = [t for t in stamps if ego_id in states[t]]
    gone = np.full(2, np.nan)  # an agent not in view at a stamp (it came later, or left)
    positions = np.array([[states[t].get(a, gone) for a in ids] for t in stamps])
    decisions = []
    for t in stamps:
        p, c = preds[PREDICTION].get(t), preds[CORRECTED].get(t)
        if p is None or c is None or tuple(p.ids) != ids or tuple(c.ids) != ids:
            break
        decisions.append(SimpleNamespace(prediction=p, corrected=c))
    if decisions:
        dt = float(decisions[0].prediction.dt)
    else:
        dt = float(np.median(np.diff(stamps))) if len(stamps) > 1 else 1.0
    ticks = [t for t in sorted(commands) if stamps[0] <= t <= stamps[-1]]
    parameters = read_parameters(path) or {}
    planner = parameters.get("planner") if isinstance(parameters.get("planner"), dict) else {}
    return SimpleNamespace(ids=ids, positions=positions, times=np.array(stamps), dt=dt,
                           decisions=decisions,
                           commands=np.array([commands[t] for t in ticks], float).reshape(-1, 2),
                           command_times=np.array(ticks, float), planner=planner)


def _parse_run(text: str) -> tuple[str, str, int, int]:
    from ..core.scenarios import METHODS, sampled

    parts = text.split(":")
    if not 1 <= len(parts) <= 4 or parts[0] not in sampled():
        raise PCPGError(f"{text!r} is neither a bag nor a run SCENARIO[:METHOD[:SEED[:RUN]]] "
                        f"with a scenario from {', '.join(sampled())}.")
    method = parts[1] if len(parts) > 1 and parts[1] else "pcpg"
    if method not in METHODS:
        raise PCPGError(f"Unknown method {method!r} in {text!r}; use one of "
                        f"{', '.join(METHODS)}.")
    try:
        seed = int(parts[2]) if len(parts) > 2 else 0
        run = int(parts[3]) if len(parts) > 3 else 0
    except ValueError as exc:
        raise PCPGError(f"Seed and run of {text!r} must be integers.") from exc
    return parts[0], method, seed, run


def cmd_plot(args: argparse.Namespace) -> int:
    from pcpg_planner.core.config import PlannerConfig

    from ..plot import plot_run

    doc: dict[str, Any] = {"source": args.run_or_bag}
    if _is_bag(args.run_or_bag):
        trace = trace_from_bag(args.run_or_bag)
        title = (f"bag {Path(args.run_or_bag).name}: {len(trace.positions)} samples, "
                 f"{len(trace.decisions)} planned ticks")
        out = args.out or str(Path(args.run_or_bag).with_suffix("")) + ".png"
        # the limits the run was planned with; the schema's defaults for a bag without them
        limits = {key: float(trace.planner.get(key, getattr(PlannerConfig(), key)))
                  for key in ("safe_distance", "accel_max")}
    else:
        from ..core.runner import simulate
        from ..core.study import study_scenario

        name, method, seed, run = _parse_run(args.run_or_bag)
        scenario = study_scenario(name, args.config)  # the run exactly as a study runs it
        sample = scenario.sample(np.random.default_rng([seed, run]))
        trace, metrics = simulate(scenario, sample, method,
                                  noise_rng=np.random.default_rng([seed, run, 1]))
        title = (f"{name} {method} seed {seed} run {run}: "
                 + ", ".join(f"{k}={v:.2f}" for k, v in sample.items()))
        out = args.out or f"{name}_{method}_{seed}_{run}.png"
        doc.update(sample=sample, metrics=metrics.__dict__)
        limits = {"safe_distance": scenario.planner_config.safe_distance,
                  "accel_max": scenario.planner_config.accel_max}
    plot_run(trace, out, title=title, **limits)
    doc["plot"] = out
    print(jsonout.dumps(doc, indent=2))
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = subparsers.add_parser(
        "plot", help="Fig. 6-style picture of one run (SCENARIO[:METHOD[:SEED[:RUN]]]) or "
        "one recorded bag, with the ego-to-agent distance and the ego's commands over time")
    p.add_argument("run_or_bag", metavar="RUN_OR_BAG",
                   help="a bag folder / .mcap file, or SCENARIO[:METHOD[:SEED[:RUN]]]")
    p.add_argument("--out", default=None, help="PNG path (default: beside the bag, or "
                   "SCENARIO_METHOD_SEED_RUN.png)")
    p.add_argument("--config", default=None, help="parameter file for a simulated run")
    p.set_defaults(func=cmd_plot)
