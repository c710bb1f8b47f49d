"""Write a log as another AV stack records it, with rosbags alone (its own serializer, no
rclpy, none of the message layer's code).

Other topic names (``/localization/odom`` for the ego, ``/perception/tracks`` with one
nav_msgs/Odometry per tracked agent, ``child_frame_id`` the track id), no ``/clock`` and
no parameters, wall-clock (epoch) stamps; the ego's localisation at 50 Hz, the tracker at
10 Hz with its stamps 37 ms after the ego's grid and one agent's 6 ms after the other's,
each message logged at its receive time (2 ms after its stamp for the ego, 45 ms for the
tracker, which is slower), and a topic the planner does not read (``/vehicle/status``).
The scene is ``odom_only_bag``'s: the ego drives straight on at 5 m/s, an oncoming car
comes down the road with a small lateral offset, a slower car drives ahead in its lane.

  python tests/replay/foreign_bag.py OUT_DIR [--seconds S]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import StoragePlugin
from rosbags.typesys import Stores, get_typestore

EGO_TOPIC = "/localization/odom"
TRACKS_TOPIC = "/perception/tracks"
STATUS_TOPIC = "/vehicle/status"
ODOMETRY = "nav_msgs/msg/Odometry"
START_NS = 1_765_000_000_000_000_000  #: an epoch stamp (December 2025)
EGO_PERIOD_NS = 20_000_000  # 50 Hz
TRACK_PERIOD_NS = 100_000_000  # 10 Hz
TRACK_SKEW_NS = (37_000_000, 43_000_000)  #: each agent's stamps after the ego's grid
EGO_DELAY_NS, TRACK_DELAY_NS = 2_000_000, 45_000_000  #: stamp -> log (receive) time
#: id -> (initial position [m], velocity [m/s]) in the world frame
AGENTS = {"base_link": ((0.0, 0.0), (0.0, 5.0)),
          "track_7": ((1.0, 55.0), (0.0, -5.0)),
          "track_12": ((0.0, 25.0), (0.0, 3.0))}
TRACKS = ("track_7", "track_12")


def _odometry(ts, agent: str, stamp_ns: int):
    t = ts.types
    (x, y), (vx, vy) = AGENTS[agent]
    s = (stamp_ns - START_NS) * 1e-9
    yaw = float(np.arctan2(vy, vx))
    header = t["std_msgs/msg/Header"](
        stamp=t["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9),
        frame_id="map")
    pose = t["geometry_msgs/msg/Pose"](
        position=t["geometry_msgs/msg/Point"](x=x + vx * s, y=y + vy * s, z=0.0),
        orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=float(np.sin(yaw / 2)),
                                                      w=float(np.cos(yaw / 2))))
    twist = t["geometry_msgs/msg/Twist"](linear=t["geometry_msgs/msg/Vector3"](x=vx, y=vy, z=0.0),
                                         angular=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0,
                                                                                 z=0.0))
    return t[ODOMETRY](
        header=header, child_frame_id=agent,
        pose=t["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=t["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)))


def foreign_messages(seconds: float) -> list[tuple[int, str, int, str]]:
    """(log ns, topic, stamp ns, agent) of the log, in log-time order."""
    out = []
    span = round(seconds * 1e9)
    for k in range(span // EGO_PERIOD_NS + 1):
        stamp = START_NS + k * EGO_PERIOD_NS
        out.append((stamp + EGO_DELAY_NS, EGO_TOPIC, stamp, "base_link"))
    for k in range(span // TRACK_PERIOD_NS + 1):
        for agent, skew in zip(TRACKS, TRACK_SKEW_NS, strict=True):
            stamp = START_NS - TRACK_PERIOD_NS + skew + k * TRACK_PERIOD_NS
            out.append((stamp + TRACK_DELAY_NS, TRACKS_TOPIC, stamp, agent))
    return sorted(out)


def write_foreign_bag(path: str | Path, seconds: float = 3.0, *, loops: int = 1,
                      stamped: bool = True) -> Path:
    """Write the log (the tracker's first messages come before the ego's first); return
    its folder. ``loops`` > 1: the log played that many times over, as a looped log is
    recorded (the log times go on, the stamps go back ``seconds`` + 0.1 s at each loop);
    ``stamped=False``: every header stamp 0 (a stack that does not stamp)."""
    path = Path(path)
    ts = get_typestore(Stores.ROS2_JAZZY)
    once = foreign_messages(seconds)
    loop_ns = round(seconds * 1e9) + 100_000_000
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {topic: writer.add_connection(topic, ODOMETRY, typestore=ts)
                 for topic in (EGO_TOPIC, TRACKS_TOPIC)}
        status = writer.add_connection(STATUS_TOPIC, "std_msgs/msg/String", typestore=ts)
        for n in range(loops):
            for log, topic, stamp, agent in once:
                msg = _odometry(ts, agent, stamp)
                if not stamped:
                    msg.header.stamp.sec = msg.header.stamp.nanosec = 0
                writer.write(conns[topic], log + n * loop_ns, ts.serialize_cdr(msg, ODOMETRY))
                if topic == EGO_TOPIC and (stamp - START_NS) % 10**9 == 0:
                    text = ts.types["std_msgs/msg/String"](data="engaged")
                    writer.write(status, log + n * loop_ns,
                                 ts.serialize_cdr(text, "std_msgs/msg/String"))
    return path


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out")
    parser.add_argument("--seconds", type=float, default=3.0)
    args = parser.parse_args()
    print(write_foreign_bag(args.out, args.seconds))
