"""When each car of the intersection with turning paths occupies the others' swept paths
at a constant speed (default 5 m/s, the initial speed): the arrival-time geometry behind
``config/intersection_turns.yaml``'s start distances.

For the ego and each other car it prints the time window over which the ego's rectangle
overlaps any place of that car's path (the car's lane swept by its rectangle), the window
over which the car's rectangle overlaps the ego's swept path, and the window of a real
overlap when both keep the speed: windows that coincide are a simultaneous arrival.

    .venv/bin/python tools/turns_conflicts.py [--speed 5]
"""

from __future__ import annotations

import argparse

import numpy as np

from pcpg_planner.core.lanes import LanePath
from pcpg_sim.core.geometry import car_corners, rects_overlap
from pcpg_sim.core.loader import load_scenario
from pcpg_sim.core.scenarios._turning import turn_polyline
from pcpg_sim.core.scenarios.intersection_turns import geometries


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed", type=float, default=5.0, help="every car's speed [m/s]")
    args = ap.parse_args()
    c = load_scenario("intersection_turns").config
    lanes = {a: LanePath(turn_polyline(g)) for a, g in geometries(c).items()}
    size = (c.car_length, c.car_width)
    times = np.arange(0.0, c.duration, 0.05)
    places = np.arange(0.0, 80.0, 0.5)

    def rect(aid: str, s: float) -> np.ndarray:
        p, t = lanes[aid].sample([s])
        return car_corners(p[0], t[0], *size)

    swept = {a: [rect(a, s) for s in places] for a in lanes}

    def window(hits: list[float]) -> str:
        return f"{min(hits):.2f}-{max(hits):.2f} s" if hits else "none"

    for j in [a for a in lanes if a != "ego"]:
        ego_in = [t for t in times if any(rects_overlap(rect("ego", args.speed * t), r)
                                          for r in swept[j])]
        j_in = [t for t in times if any(rects_overlap(rect(j, args.speed * t), r)
                                        for r in swept["ego"])]
        both = [t for t in times if rects_overlap(rect("ego", args.speed * t),
                                                  rect(j, args.speed * t))]
        print(f"{j}: ego in its path {window(ego_in)}, it in the ego's path "
              f"{window(j_in)}, overlap at {args.speed:g} m/s {window(both)}")


if __name__ == "__main__":
    main()
