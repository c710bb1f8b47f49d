"""A stand-in for a real AV stack's localisation and tracker, as its own process.

It owns sim time: it publishes ``/clock`` (``--clock-topic``) at 100 Hz, running at the
wall clock's rate from ``--start`` s, and jumps it by ``--jump`` s once ``--jump-after`` s
of wall time have passed (a looped log, a restarted simulator). From that clock it
publishes, best effort (``qos_profile_sensor_data``), the ego's odometry at ``--ego-hz`` stamped on
the ego's grid (k / ego_hz) and the tracked agents' at ``--agent-hz`` stamped
``--skew`` s after their grid (k / agent_hz + skew); agent ``--gap-agent`` is not
published while its stamp is in [``--gap-from``, ``--gap-to``) (a track lost). Every
agent moves at constant velocity from sim time 0, so a jump moves the scene back too;
with ``--mirror-after-jump`` the agents' lateral positions are mirrored (x -> -x) from
the jump on: another stretch of a looped log, whose agents keep other lanes than the
lanes the planners latched before it.
It ignores the planner (open loop) and stops after ``--duration`` s of wall time. Its
clock starts once both odometry publishers have ``--subscribers`` matched readers
(best-effort samples sent before a reader matched are lost, not retransmitted).

Each published agent sample and the jump are written to ``--log`` as JSON lines
(``{"agent": id, "stamp": s, "sim": clock when published, "wall": w}``,
``{"jump_wall": w, "to": s}``), for the test to know which tracks were current at each
decision.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import rclpy
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock

from pcpg_msgs_py import Observation, to_odometry
from pcpg_msgs_py.stamps import ns_to_time, seconds_to_ns

#: id -> (position at sim time 0, velocity): the ego northbound at 10 m/s, one car
#: oncoming in the next lane far ahead, one ahead in the other lane going the same way
SCENE = {
    "ego": ((0.0, 0.0), (0.0, 10.0)),
    "car_a": ((4.0, 1500.0), (0.0, -8.0)),
    "car_b": ((-4.0, 60.0), (0.0, 10.0)),
}


def odometry(agent_id: str, stamp: float, *, mirror: bool = False) -> Odometry:
    (x, y), (vx, vy) = SCENE[agent_id]
    if mirror and agent_id != "ego":
        x, vx = -x, -vx
    obs = Observation(agent_id, stamp, (x + vx * stamp, y + vy * stamp), (vx, vy),
                      yaw=math.atan2(vy, vx))
    return to_odometry(obs)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--ego-topic", required=True)
    ap.add_argument("--agents-topic", required=True)
    ap.add_argument("--clock-topic", default="/clock")
    ap.add_argument("--start", type=float, default=100.0)
    ap.add_argument("--jump-after", type=float, default=6.0)
    ap.add_argument("--jump", type=float, default=-5.0)
    ap.add_argument("--duration", type=float, default=13.0)
    ap.add_argument("--ego-hz", type=float, default=50.0)
    ap.add_argument("--agent-hz", type=float, default=10.0)
    ap.add_argument("--skew", type=float, default=0.037)
    ap.add_argument("--gap-agent", default="car_b")
    ap.add_argument("--gap-from", type=float, default=102.0)
    ap.add_argument("--gap-to", type=float, default=103.5)
    ap.add_argument("--subscribers", type=int, default=2)
    ap.add_argument("--mirror-after-jump", action="store_true")
    ap.add_argument("--log", required=True)
    args = ap.parse_args()

    rclpy.init()
    node = Node("standin_tracker")
    pub_clock = node.create_publisher(Clock, args.clock_topic, 10)
    pub_ego = node.create_publisher(Odometry, args.ego_topic, qos_profile_sensor_data)
    pub_agents = node.create_publisher(Odometry, args.agents_topic, qos_profile_sensor_data)
    log = open(args.log, "w", buffering=1)  # noqa: SIM115 (closed below)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    limit = time.monotonic() + 60.0
    while min(pub_ego.get_subscription_count(), pub_agents.get_subscription_count()) \
            < args.subscribers:
        if time.monotonic() > limit:
            raise SystemExit("the planners' odometry subscriptions never matched")
        executor.spin_once(timeout_sec=0.05)
    began = time.monotonic()
    last = {"ego": None, "agents": None}
    jumped = False

    def tick() -> None:
        nonlocal jumped
        elapsed = time.monotonic() - began
        if elapsed > args.duration:
            raise SystemExit(0)
        sim = args.start + elapsed + (args.jump if jumped else 0.0)
        if not jumped and elapsed >= args.jump_after:
            jumped = True
            sim += args.jump
            log.write(json.dumps({"jump_wall": time.time(), "to": sim}) + "\n")
        pub_clock.publish(Clock(clock=ns_to_time(seconds_to_ns(sim))))
        k = math.floor(sim * args.ego_hz)
        if k != last["ego"]:
            last["ego"] = k
            pub_ego.publish(odometry("ego", k / args.ego_hz))
        k = math.floor((sim - args.skew) * args.agent_hz)
        if k != last["agents"]:
            last["agents"] = k
            stamp = k / args.agent_hz + args.skew
            for agent in ("car_a", "car_b"):
                if agent == args.gap_agent and args.gap_from <= stamp < args.gap_to:
                    continue
                pub_agents.publish(odometry(agent, stamp,
                                            mirror=jumped and args.mirror_after_jump))
                log.write(json.dumps({"agent": agent, "stamp": stamp, "sim": sim,
                                      "wall": time.time()}) + "\n")

    node.create_timer(0.01, tick)
    try:
        executor.spin()
    except SystemExit:
        pass
    finally:
        log.close()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
