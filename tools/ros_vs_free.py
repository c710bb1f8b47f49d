"""Per tick, how far the ROS graph's run (``run_ros``: the sim, predictor and corrector
nodes) is from the ROS-free ``simulate()`` of the same scenario, seed and run: the largest
ego/other position difference [m] at each sample, the command difference [m/s^2] at each
tick, and the ticks where the safe flags differ. The golden run's config (its budget; a
cut to ``--duration`` s if given). Use it to find the tick where a translation loss first
enters (0.0 everywhere: the nodes plan on the core's inputs bit for bit).

    ROS_DOMAIN_ID=35 .venv/bin/python tools/ros_vs_free.py oncoming_arc --seed 100 --run 0
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from pcpg_sim.core.loader import load_scenario
from pcpg_sim.core.runner import simulate
from pcpg_sim.replay import golden_config
from pcpg_sim.ros_run import run_ros


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--run", type=int, default=0)
    ap.add_argument("--method", default="pcpg")
    ap.add_argument("--duration", type=float, default=None, help="[s] cut the run")
    args = ap.parse_args()
    config = golden_config(args.scenario, Path(tempfile.mkdtemp()), duration=args.duration)
    ros = run_ros(args.scenario, seed=args.seed, run=args.run, method=args.method,
                  config=config, timeout=60.0)
    scenario = load_scenario(args.scenario, config)
    sample = scenario.sample(np.random.default_rng([args.seed, args.run]))
    trace, metrics = simulate(scenario, sample, args.method)
    pos = np.abs(ros.trace.positions - trace.positions).max(axis=(1, 2))
    cmd = np.abs(ros.trace.commands - trace.commands).max(axis=1)
    print(f"unanswered ticks: {ros.summary['unanswered_ticks']}")
    print("sample  position [m]  command [m/s^2]")
    for k, p in enumerate(pos):
        c = f"{cmd[k]:.3e}" if k < cmd.size else "-"
        print(f"{k:6d}  {p:.3e}     {c}")
    safe = [k for k, (a, b) in enumerate(zip(ros.trace.decisions, trace.decisions))
            if a.diagnostics.safe != b.diagnostics.safe]
    print(f"ticks with other safe flags: {safe}")
    print(f"min gap [m]: ROS {ros.metrics.min_gap:.6f}, ROS-free {metrics.min_gap:.6f}")


if __name__ == "__main__":
    main()
