"""Write a bag as an existing AV graph would record it: only ``ego/odom`` and
``agents/odom`` (no parameters, no planner outputs), with the message layer's BagWriter.

Not made by ``pcpg run``: the ego drives its own logged path (straight on at 5 m/s, as a
human driver did), an oncoming car comes down the road with a small lateral offset, and a
slower car drives ahead in the ego's lane. Topics sit under a vehicle namespace, and the
log time of each message is its receive time (3 ms after its header stamp), as a
recorder on a live graph writes it.

  python tests/replay/odom_only_bag.py OUT_DIR [--ticks N]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from pcpg_msgs_py import BagWriter, Observation, seconds_to_ns, to_odometry

NAMESPACE = "/car1"
DT = 0.5  # [s]
RECEIVE_DELAY_NS = 3_000_000
#: id -> (initial position [m], velocity [m/s]) in the world frame
AGENTS = {"ego": ((0.0, 0.0), (0.0, 5.0)),
          "oncoming": ((1.0, 55.0), (0.0, -5.0)),
          "ahead": ((0.0, 25.0), (0.0, 3.0))}


def observation(agent: str, k: int) -> Observation:
    (x, y), (vx, vy) = AGENTS[agent]
    t = k * DT
    return Observation(agent_id=agent, stamp=t, position=(x + vx * t, y + vy * t),
                       velocity=(vx, vy), yaw=math.atan2(vy, vx))


def write_odom_only_bag(path: str | Path, ticks: int = 20) -> Path:
    """Write the bag; return its folder. Per tick: the agents first, then the ego."""
    path = Path(path)
    with BagWriter(path) as writer:
        for k in range(ticks):
            receive = seconds_to_ns(k * DT) + RECEIVE_DELAY_NS
            for agent in ("oncoming", "ahead"):
                writer.write(f"{NAMESPACE}/agents/odom", to_odometry(observation(agent, k)),
                             receive)
            writer.write(f"{NAMESPACE}/ego/odom", to_odometry(observation("ego", k)), receive)
    return path


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out")
    parser.add_argument("--ticks", type=int, default=20)
    args = parser.parse_args()
    print(write_odom_only_bag(args.out, args.ticks))
