"""How far the path model is from a 60 m-radius arc over the horizon (core/frenet.py),
against the straight model of eq. 33, at a few speeds and constant actions:

    .venv/bin/python tools/frenet_arc.py [--radius 60] [--points 400]

For a path agent starting on the arc, the largest distance over steps 1..T between its
predicted position and the arc's point at the same travelled distance
(``s_k = k dt v + c_k a``), with the lane as a polyline of ``--points`` vertices
(tests/core/test_frenet.py asserts the bounds).
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.game import AgentState, CostParams, Game, Model
from pcpg_planner.core.lanes import LanePath


def errors(radius: float, points: int, speed: float, accel: float,
           cfg: PlannerConfig) -> tuple[float, float]:
    """(curved, straight) largest distance to the arc [m]."""
    th = np.linspace(0.0, 2.0, points)
    lane = LanePath(np.stack([radius * np.cos(th), radius * np.sin(th)], axis=1))
    curved = AgentState("a", [radius, 0.0], [0.0, speed], heading=[0.0, 1.0],
                        model=Model.PATH, lane=lane)
    cost = [CostParams.typical(cfg, theta=1.0, desired_speed=5.0)]
    k = np.arange(1, cfg.horizon_steps + 1)
    s = k * cfg.dt * speed + cfg.dt**2 * k * (k - 1) / 2 * accel
    true = np.stack([radius * np.cos(s / radius), radius * np.sin(s / radius)], axis=1)
    out = []
    for agent in (curved, dataclasses.replace(curved, lane=None)):
        pos = Game.build([agent], cost, cfg).rollout(np.array([[accel]]))[0][0, :, 0]
        out.append(float(np.max(np.hypot(*(pos - true).T))))
    return out[0], out[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--radius", type=float, default=60.0)
    ap.add_argument("--points", type=int, default=400)
    args = ap.parse_args()
    cfg = PlannerConfig()
    print(f"radius {args.radius} m, horizon {cfg.horizon_steps} x {cfg.dt} s")
    print("speed [m/s]  accel [m/s^2]  polyline path model [m]  straight model [m]")
    for speed in (5.0, 10.0, 15.0):
        for accel in (-cfg.accel_max, 0.0, cfg.accel_max):
            c, s = errors(args.radius, args.points, speed, accel, cfg)
            print(f"{speed:11.1f}  {accel:13.1f}  {c:23.3f}  {s:18.3f}")


if __name__ == "__main__":
    main()
