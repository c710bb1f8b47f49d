"""An experiment (not product code) behind one finding of the intersection study.

``no-reverse``: a method (default pcca-clipped) in a world where path vehicles cannot
reverse (each one's speed along its path is floored at 0 after every step), the reading of
the paper's 0/0 heading deviations in the intersection (a reversing vehicle's velocity
turns by 180 deg). Monkeypatches ``World.step`` in this process only.

    .venv/bin/python tools/intersection_experiments.py no-reverse --runs 100 --seed 0 \
        --method pcca-clipped

(An earlier ``segment-reach`` experiment, segments instead of balls as a path agent's
reachable set, became the product: ``core/corrector.py``'s capsule sets.)
"""

from __future__ import annotations

import argparse
import json

import numpy as np

import pcpg_sim.core.world as world_module
from pcpg_sim.core.runner import simulate
from pcpg_sim.core.study import study_scenario


def no_reverse_step(step):  # type: ignore[no-untyped-def]
    def _step(self, ego_command, others):  # type: ignore[no-untyped-def]
        step(self, ego_command, others)
        for agent in self.agents:
            along = float(agent.velocity @ agent.heading)
            if along < 0.0:
                agent.velocity = agent.velocity - along * agent.heading

    return _step


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("experiment", choices=("no-reverse",))
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--method", default="pcca-clipped", help="no-reverse: the ego method")
    args = ap.parse_args()
    method = args.method
    world_module.World.step = no_reverse_step(world_module.World.step)  # type: ignore[method-assign]
    sc = study_scenario("intersection")
    ms = []
    for r in range(args.runs):
        _, m = simulate(sc, sc.sample(np.random.default_rng([args.seed, r])), method,
                        noise_rng=np.random.default_rng([args.seed, r, 1]))
        ms.append(m)
    print(json.dumps({
        "experiment": args.experiment, "method": method,
        "runs": args.runs, "seed": args.seed,
        "collisions": sum(m.collision for m in ms),
        "min_distance_min": min(m.min_distance for m in ms),
        "unsafe_ticks": sum(m.unsafe_ticks for m in ms),
        "speed_dev_avg": float(np.mean([m.speed_dev_avg for m in ms])),
        "speed_dev_max": max(m.speed_dev_max for m in ms),
        "heading_dev_avg_deg": float(np.mean([m.heading_dev_avg_deg for m in ms])),
        "heading_dev_max_deg": max(m.heading_dev_max_deg for m in ms)}, indent=2))


if __name__ == "__main__":
    main()
