"""Where a tick's time goes in the three-process ROS graph: one timeline per tick.

Runs ``pcpg bench --ros``'s three-process lockstep oncoming run (``pcpg-predictor``,
``pcpg-corrector``, ``pcpg-sim``) with a probe in each process (a ``sitecustomize`` put
on ``PYTHONPATH``, active only with ``PCPG_PROBE`` set) that stamps, with the system-wide
monotonic clock, the entry and exit of the callbacks on a tick's critical path and the
call and return of every ``publish``; then prints, per step of the path, the median over
the ticks (the first and the last left out) [ms], and the round trip outside the two
stages in three segments (the sim's first publish to the predictor's stage, that stage to
the corrector's, that one to the sim's command callback), whose sum per tick is the
overhead over the stages ``pcpg bench --ros`` reports; the probe adds a few microseconds
per stamp.

    ROS_DOMAIN_ID=17 .venv/bin/python tools/ros_timeline.py [--run 0] [--executor events]
    ROS_DOMAIN_ID=17 .venv/bin/python tools/ros_timeline.py --fine   # the steps of hop 2
    .venv/bin/python tools/ros_timeline.py --codecs   # per-message write/read cost [us]

``--codecs`` instead times, per message of the oncoming graph (2 agents, 4 steps), the
way the nodes write and read it now (:mod:`pcpg_msgs_py.cdr`) against building the rclpy
message (:mod:`pcpg_msgs_py.convert`) and serializing it, or deserializing and converting.
"""

from __future__ import annotations

import argparse
import collections
import itertools
import math
import os
import statistics
import sys
import tempfile
from pathlib import Path

PROBE = '''
import atexit, functools, os, time
_log, _pc = [], time.perf_counter

def _wrap(cls, name, tag):
    f = getattr(cls, name)
    @functools.wraps(f)
    def w(*a, **k):
        _log.append((tag + ">", _pc()))
        try:
            return f(*a, **k)
        finally:
            _log.append((tag + "<", _pc()))
    setattr(cls, name, w)

def _install():
    import rclpy.publisher as P
    publish = P.Publisher.publish
    def pub(self, msg):
        topic = self.topic_name.rsplit("/", 1)[-1]
        _log.append(("pub>:" + topic, _pc()))
        publish(self, msg)
        _log.append(("pub:" + topic, _pc()))
    P.Publisher.publish = pub
    import rclpy.time_source as ts
    _wrap(ts.TimeSource, "clock_callback", "clock")
    from pcpg_planner.nodes import corrector_node, inputs, predictor_node
    from pcpg_planner.core import correction, predictor
    from pcpg_sim.nodes import sim_node
    _wrap(inputs.OdometryInput, "_ego", "ego")
    _wrap(inputs.OdometryInput, "_agent", "agent")
    _wrap(predictor.Predictor, "predict", "predict")
    _wrap(correction.Corrector, "correct", "correct")
    _wrap(predictor_node.PredictorNode, "on_snapshot", "on_snapshot")
    _wrap(corrector_node.CorrectorNode, "on_prediction", "on_prediction")
    _wrap(sim_node.SimNode, "publish_tick", "publish_tick")
    _wrap(sim_node.SimNode, "on_cmd", "on_cmd")
    if os.environ.get("PCPG_PROBE_FINE"):  # --fine: the glue on either side of hop 2
        _wrap(predictor_node, "prediction_data", "pdata")
        _wrap(predictor_node, "trajectory_cdr", "pcdr")
        _wrap(corrector_node, "trajectory_from_cdr", "cread")
        _wrap(corrector_node.CorrectorNode, "_decide", "cdecide")
        _wrap(corrector_node, "accel_cdr", "cacc")

if os.environ.get("PCPG_PROBE"):
    _install()
    import gc
    gc.callbacks.append(lambda phase, info: _log.append((f"gc{phase}", _pc())))
    @atexit.register
    def _dump():
        with open(os.path.join(os.environ["PCPG_PROBE"], f"{os.getpid()}.txt"), "w") as fh:
            fh.writelines(f"{name} {t!r}\\n" for name, t in _log)
'''

#: the critical path of a tick: (process, event), in order
PATH = (("sim", "publish_tick>"), ("sim", "pub:odom"), ("pred", "clock>"), ("pred", "ego>"),
        ("pred", "agent>"), ("pred", "on_snapshot>"), ("pred", "predict>"),
        ("pred", "predict<"), ("pred", "pub:prediction"), ("corr", "on_prediction>"),
        ("corr", "correct>"), ("corr", "correct<"), ("corr", "pub:cmd_accel"),
        ("sim", "on_cmd>"))


#: ``--fine``: the predictor's prediction written, the corrector's read and glue
FINE_PATH = (("pred", "predict<"), ("pred", "pdata>"), ("pred", "pcdr<"),
             ("pred", "pub>:prediction"), ("corr", "on_prediction>"), ("corr", "cdecide>"),
             ("corr", "cread>"), ("corr", "cread<"), ("corr", "correct>"),
             ("corr", "correct<"), ("corr", "cacc<"), ("corr", "pub>:cmd_accel"),
             ("sim", "on_cmd>"))

#: the three parts of a tick outside the two stages: (from, to) of each, per tick
SEGMENTS = {
    "sim's first publish -> predictor's stage (hop 1)": (("sim", "pub>:clock"),
                                                         ("pred", "predict>")),
    "predictor's stage -> corrector's stage (hop 2)": (("pred", "predict<"),
                                                       ("corr", "correct>")),
    "corrector's stage -> sim's command callback (hop 3)": (("corr", "correct<"),
                                                            ("sim", "on_cmd>")),
}


def _collections(folder: Path) -> dict[str, list[float]]:
    """Per process, the garbage collections [ms] between the sim's second tick out and its
    last (the ticks the figures are taken over)."""
    rows = {f.stem: [line.split() for line in f.read_text().splitlines()]
            for f in folder.glob("*.txt")}
    ticks = sorted(float(t) for r in rows.values() for name, t in r if name == "publish_tick>")
    out: dict[str, list[float]] = {}
    for pid, r in rows.items():
        names = {name for name, _ in r}
        role = ("sim" if "publish_tick>" in names else "pred" if "on_snapshot>" in names
                else "corr" if "on_prediction>" in names else None)
        if role is None or len(ticks) < 3:
            continue
        start, took = None, []
        for name, t in r:
            if name == "gcstart":
                start = float(t)
            elif name == "gcstop" and start is not None:
                if ticks[1] <= start <= ticks[-1]:
                    took.append(1e3 * (float(t) - start))
                start = None
        out[role] = took
    return out


def _ticks(folder: Path) -> list[dict[tuple[str, str], float]]:
    """Per tick, the first time of each (process, event) after the sim's publish_tick."""
    events: list[tuple[float, str, str]] = []
    roles: dict[str, str] = {}
    for f in folder.glob("*.txt"):
        rows = [line.split() for line in f.read_text().splitlines()]
        names = {name for name, _ in rows}
        role = ("sim" if "publish_tick>" in names else "pred" if "on_snapshot>" in names
                else "corr" if "on_prediction>" in names else None)
        if role is not None:
            roles[f.stem] = role
            events.extend((float(t), role, name) for name, t in rows)
    ticks: list[dict[tuple[str, str], float]] = []
    for t, role, name in sorted(events):
        if role == "sim" and name == "publish_tick>":
            ticks.append({})
        if ticks and (role, name) == ("sim", "pub:odom"):
            ticks[-1][(role, name)] = t  # the last odometry out (the ego's)
        elif ticks:
            ticks[-1].setdefault((role, name), t)
    return ticks


def codecs(number: int = 2000) -> None:
    """Print the median of 5 x ``number`` calls [us] of each writer and reader, old and new."""
    import timeit

    import numpy as np
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import AccelStamped
    from rclpy.serialization import deserialize_message, serialize_message
    from trajectory_msgs.msg import MultiDOFJointTrajectory

    from pcpg_msgs_py import EgoCommand, Observation, PredictionData, cdr, convert
    from pcpg_msgs_py.diagnostics import make_diagnostics, read_diagnostics

    pred = PredictionData(1.0, ("ego", "a01"), 0.5, *(np.ones((4, 2, 2)),) * 3)
    obs = Observation("a01", 1.0, (1.0, 2.0), (3.0, 4.0), yaw=0.3)
    cmd = EgoCommand(1.0, (1.0, -2.0))
    status = [("pcpg_corrector", "OK", "command sent", {f"key{i}": 1.5 for i in range(20)})]
    traj, accel = serialize_message(convert.to_trajectory(pred)), cdr.accel_cdr(cmd)
    diag = cdr.diagnostics_cdr(1.0, status)
    cases = {
        "trajectory write": (lambda: serialize_message(convert.to_trajectory(pred)),
                             lambda: cdr.trajectory_cdr(pred)),
        "trajectory read": (lambda: convert.from_trajectory(deserialize_message(
            traj, MultiDOFJointTrajectory)), lambda: cdr.trajectory_from_cdr(traj)),
        "odometry write": (lambda: serialize_message(convert.to_odometry(obs)),
                           lambda: cdr.odometry_cdr(obs)),
        "status write (20 keys)": (lambda: serialize_message(make_diagnostics(1.0, status)),
                                   lambda: cdr.diagnostics_cdr(1.0, status)),
        "status read (20 keys)": (lambda: read_diagnostics(deserialize_message(
            diag, DiagnosticArray)), lambda: cdr.diagnostics_from_cdr(diag)),
        "command write": (lambda: serialize_message(convert.to_accel(cmd)),
                          lambda: cdr.accel_cdr(cmd)),
        "command read": (lambda: convert.from_accel(deserialize_message(accel, AccelStamped)),
                         lambda: cdr.accel_from_cdr(accel))}
    print(f"{'message':24} {'rclpy (us)':>11} {'cdr (us)':>9}")
    for name, (old, new) in cases.items():
        t = [statistics.median(timeit.repeat(f, number=number, repeat=5)) / number * 1e6
             for f in (old, new)]
        print(f"{name:24} {t[0]:11.1f} {t[1]:9.1f}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--run", type=int, default=0, help="run index of seed 0 (default 0)")
    p.add_argument("--executor", choices=("lean", "single", "events"), default="lean",
                   help="the nodes' --executor (default lean)")
    p.add_argument("--codecs", action="store_true", help="time the message codecs instead")
    p.add_argument("--fine", action="store_true",
                   help="the steps around hop 2 instead (the prediction's write, the "
                        "corrector's read and glue; a few more stamps)")
    args = p.parse_args(argv)
    if args.codecs:
        codecs()
        return 0
    from pcpg_sim.bench_ros import _three_processes

    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "sitecustomize.py").write_text(PROBE)
        logs = Path(tmp) / "logs"
        logs.mkdir()
        os.environ["PCPG_PROBE"] = str(logs)
        if args.fine:
            os.environ["PCPG_PROBE_FINE"] = "1"
        os.environ["PYTHONPATH"] = os.pathsep.join(
            [tmp, *filter(None, [os.environ.get("PYTHONPATH")])])
        summary = _three_processes(seed=0, run=args.run, timeout=120.0,
                                   executor=args.executor)
        if "error" in summary:
            print(summary["error"], file=sys.stderr)
            return 1
        ticks = _ticks(logs)[1:-1]
        collected = _collections(logs)
    path = FINE_PATH if args.fine else PATH
    steps = collections.defaultdict(list)
    for tick in ticks:
        for a, b in itertools.pairwise(path):
            if a in tick and b in tick:
                steps[(a, b)].append(1e3 * (tick[b] - tick[a]))
    print(f"{len(ticks)} ticks; median [ms] of each step of the critical path")
    for a, b in itertools.pairwise(path):
        values = steps[(a, b)]
        if values:
            print(f"  {a[0]}:{a[1]:<15} -> {b[0]}:{b[1]:<15} {statistics.median(values):7.3f}")
    print("the round trip outside the two stages, in three segments (their sum is the "
          "overhead over the stages):")
    total = []
    for label, (a, b) in SEGMENTS.items():
        values = [1e3 * (t[b] - t[a]) for t in ticks if a in t and b in t]
        if values:
            print(f"  {label:<52} {statistics.median(values):7.3f}")
    for t in ticks:
        if all(a in t and b in t for a, b in SEGMENTS.values()):
            total.append(sum(1e3 * (t[b] - t[a]) for a, b in SEGMENTS.values()))
    if total:
        print(f"  {'sum':<52} {statistics.median(total):7.3f}")
    print("garbage collections during these ticks: " + ", ".join(
        f"{role} {len(took)} ({sum(took):.3f} ms)" for role, took in sorted(collected.items())))
    over = [v for v in summary["overhead_ms"][1:] if v is not None]
    print(f"overhead median (round trip minus the reported solves): "
          f"{statistics.median(over):.3f} ms")
    staged = [v for v in summary.get("stage_overhead_ms", [])[1:] if not math.isnan(v)]
    if staged:
        print(f"overhead median over the stages (round trip minus stage_time_s): "
              f"{statistics.median(staged):.3f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
