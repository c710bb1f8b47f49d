"""Experiments (not product code) behind two findings of the intersection study.

``segment-reach``: PCPG with *segment* reachable sets for path agents instead of the
corrector's Euclidean balls.

A path agent can only move along its path, so the set of positions it can reach under the
Theorem 2 bound is the segment ``p_k + s u, |s| <= r_k``, not the ball of radius ``r_k``
the corrector uses. The ball makes an oncoming vehicle in the other lane (5 m away) look
able to enter the ego's lane, and a crossing vehicle look 6-7 m wide. This script covers
each segment with ``--balls`` balls of radius ``r_k / n`` (a sound cover: their union
contains the segment) and passes them to the unchanged corrector, with ``d_d`` scaled by
``1/sqrt(n)`` so the n copies of J_ij add up to about one. It monkeypatches
``PCPGPlanner._respond`` in this process only; the proper fix is a segment constraint in
``core/corrector.py`` (``|q - clip(q.u, -r, r) u| >= d_safe`` with ``q = p_e - p_j``).

``no-reverse``: a method (default pcca-clipped) in a world where path vehicles cannot
reverse (each one's speed along its path is floored at 0 after every step), the reading of
the paper's 0/0 heading deviations in the intersection (a reversing vehicle's velocity
turns by 180 deg). Monkeypatches ``World.step`` in this process only.

    .venv/bin/python tools/intersection_experiments.py segment-reach --runs 100 --seed 0 --balls 7
    .venv/bin/python tools/intersection_experiments.py no-reverse --runs 100 --seed 0 \
        --method pcca-clipped
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math

import numpy as np

import pcpg_planner.core.planner as planner_module
import pcpg_sim.core.world as world_module
from pcpg_planner.core.corrector import safe_best_response
from pcpg_planner.core.game import Game
from pcpg_planner.core.safety import max_box_error, reach_radii
from pcpg_sim.core.runner import simulate
from pcpg_sim.core.study import study_scenario


def patched_respond(balls: int):  # type: ignore[no-untyped-def]
    def _respond(self, game, states, costs, a_hat):  # type: ignore[no-untyped-def]
        cfg = self.config
        dim = self.model.dim
        joint = np.concatenate([a_hat[s.id] for s in states])
        pos, _ = game.rollout(joint)
        others = np.transpose(pos[0, :, 1:, :], (1, 0, 2))
        lo, hi = np.full(dim, -cfg.accel_max), np.full(dim, cfg.accel_max)
        cover_p, cover_r = [], []
        for j, s in enumerate(states[1:]):
            r = reach_radii(cfg.error_bound, cfg.dt, cfg.horizon_steps,
                            max_box_error(a_hat[s.id], lo, hi))
            for i in range(balls):
                f = (2 * i + 1 - balls) / balls
                cover_p.append(others[j] + f * r[:, None] * s.heading[None])
                cover_r.append(r / balls)
        scaled = dataclasses.replace(cfg, comfort_distance=cfg.comfort_distance
                                     / math.sqrt(balls))
        return safe_best_response(states[0], costs[0], np.array(cover_p), np.array(cover_r),
                                  game_like=Game.build(states, costs, scaled),
                                  cache=self.cache, safe_distance=cfg.safe_distance,
                                  use_constraints=True)

    return _respond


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
    ap.add_argument("experiment", choices=("segment-reach", "no-reverse"))
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--balls", type=int, default=7)
    ap.add_argument("--method", default="pcca-clipped", help="no-reverse: the ego method")
    args = ap.parse_args()
    method = "pcpg"
    if args.experiment == "segment-reach":
        planner_module.PCPGPlanner._respond = patched_respond(args.balls)  # type: ignore[method-assign]
    else:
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
        "runs": args.runs, "seed": args.seed, "balls": args.balls,
        "collisions": sum(m.collision for m in ms),
        "min_distance_min": min(m.min_distance for m in ms),
        "unsafe_ticks": sum(m.unsafe_ticks for m in ms),
        "speed_dev_avg": float(np.mean([m.speed_dev_avg for m in ms])),
        "speed_dev_max": max(m.speed_dev_max for m in ms),
        "heading_dev_avg_deg": float(np.mean([m.heading_dev_avg_deg for m in ms])),
        "heading_dev_max_deg": max(m.heading_dev_max_deg for m in ms)}, indent=2))


if __name__ == "__main__":
    main()
