"""``pcpg plot RUN_OR_BAG``: the paper's Fig. 6 view of one run or one recorded bag.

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
    """A trace-like object (``ids``, ``positions``, ``decisions``) of a recorded bag, enough
    for :func:`pcpg_sim.plot.plot_run`: positions from ``ego/odom`` and ``agents/odom``,
    each tick's predictions from ``pcpg/prediction`` and ``pcpg/corrected_prediction``."""
    from pcpg_msgs_py.bag import read_bag
    from pcpg_msgs_py.convert import from_odometry, from_trajectory
    from pcpg_msgs_py.topics import AGENTS_ODOM, CORRECTED, EGO_ODOM, PREDICTION

    msgs = read_bag(path, topics=[EGO_ODOM, AGENTS_ODOM, PREDICTION, CORRECTED])
    states: dict[float, dict[str, np.ndarray]] = {}
    preds: dict[str, dict[float, Any]] = {PREDICTION: {}, CORRECTED: {}}
    ego_id = None
    for m in msgs:
        topic = m.topic.lstrip("/")
        if topic in (EGO_ODOM, AGENTS_ODOM):
            obs = from_odometry(m.msg)
            if topic == EGO_ODOM:
                ego_id = obs.agent_id
            states.setdefault(round(obs.stamp, 6), {})[obs.agent_id] = np.asarray(
                obs.position, float)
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
    stamps = [t for t in stamps if set(states[t]) >= set(ids)]
    positions = np.array([[states[t][a] for a in ids] for t in stamps])
    decisions = []
    for t in stamps:
        p, c = preds[PREDICTION].get(t), preds[CORRECTED].get(t)
        if p is None or c is None or tuple(p.ids) != ids or tuple(c.ids) != ids:
            break
        decisions.append(SimpleNamespace(prediction=p, corrected=c))
    return SimpleNamespace(ids=ids, positions=positions, decisions=decisions)


def _parse_run(text: str) -> tuple[str, str, int, int]:
    from ..core.scenarios import METHODS, SCENARIOS

    parts = text.split(":")
    if not 1 <= len(parts) <= 4 or parts[0] not in SCENARIOS:
        raise PCPGError(f"{text!r} is neither a bag nor a run SCENARIO[:METHOD[:SEED[:RUN]]] "
                        f"with a scenario from {', '.join(sorted(SCENARIOS))}.")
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
    from ..plot import plot_run

    doc: dict[str, Any] = {"source": args.run_or_bag}
    if _is_bag(args.run_or_bag):
        trace = trace_from_bag(args.run_or_bag)
        title = f"bag {Path(args.run_or_bag).name}: {len(trace.decisions)} ticks"
        out = args.out or str(Path(args.run_or_bag).with_suffix("")) + ".png"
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
    plot_run(trace, out, title=title)
    doc["plot"] = out
    print(jsonout.dumps(doc, indent=2))
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = subparsers.add_parser(
        "plot", help="Fig. 6-style picture of one run (SCENARIO[:METHOD[:SEED[:RUN]]]) or "
        "one recorded bag")
    p.add_argument("run_or_bag", metavar="RUN_OR_BAG",
                   help="a bag folder / .mcap file, or SCENARIO[:METHOD[:SEED[:RUN]]]")
    p.add_argument("--out", default=None, help="PNG path (default: beside the bag, or "
                   "SCENARIO_METHOD_SEED_RUN.png)")
    p.add_argument("--config", default=None, help="parameter file for a simulated run")
    p.set_defaults(func=cmd_plot)
