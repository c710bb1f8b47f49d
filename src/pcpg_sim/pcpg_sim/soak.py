"""``pcpg soak``: a long free-run of the planner nodes under load, measured.

The predictor and the corrector run as two OS processes (``pcpg-predictor``,
``pcpg-corrector``, as ``ros2 run`` would start them) in a namespace of their own. A driver
node in this process publishes, on a wall timer at ``rate`` Hz, one ``agents/odom`` per
surrounding agent and then ``ego/odom``, stamped with the wall time (the nodes run on the
wall clock, so ``max_age`` sees real ages). The scene: the ego drives north at 5 m/s on
x = 0; ``agents`` cars drive north or south at 4-6 m/s on lanes x = -10..10 m, spread
over +-200 m around the ego and wrapped around to stay there (an endless road).

Measured after ``warmup`` s (problem builds, discovery):

* ``dropped_snapshots``: ticks sent that no ``ego/cmd_accel`` answered (after the last
  tick the driver waits until every tick is answered, at most ``drain`` s), plus the
  inputs the nodes report as dropped;
* per-tick latency: wall time from publishing the ego odometry of a tick to receiving the
  command that answers it; percentiles over the run and p99 per 10 s window;
* memory: resident set (VmRSS) of each planner process at the end of warm-up and at the
  end; growth in percent; and VmRSS at the end of every 10 s window (``rss_windows_kib``),
  which tells a step (a one-off first use) from a slope (a leak).

The planner cannot solve a 51-player game at 10 Hz (about 12 s to build its NLP and
0.2 s per solve on this project's machine), so the nodes get ``max_players`` (default 4:
with 8 the corrector's best response alone took 36-92 ms per tick at p50 under this
machine's load, most of the 100 ms tick): the nearest agents to the ego are players, the
rest are not planned for.

The nodes run ``trigger:=lockstep``, which answers every tick it is given, so nothing may
be lost on the way (:func:`lockstep_qos`): every reader and writer between the driver and
the nodes, and between the nodes, is reliable and keeps :data:`HISTORY_TICKS` ticks (a
keep-last history that fills up overwrites its oldest sample, and under load a node can be
seconds of ticks behind). A tick is then dropped only if a node falls more than that far
behind, or if its answer does not come within ``drain``: a load the soak cannot keep
up with shows as latency, not as drops.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from pcpg_msgs_py import (
    AGENTS_ODOM,
    CMD,
    CORRECTOR_STATUS,
    DIAGNOSTICS,
    EGO_ODOM,
    PREDICTION,
    PREDICTOR_STATUS,
    CorrectorStatus,
    Observation,
    PredictorStatus,
    from_accel,
    parse_status,
    qos_profile,
    read_diagnostics,
    seconds_to_ns,
    to_odometry,
)
from pcpg_planner.core.errors import PCPGError
from pcpg_planner.core.planner import Observation as CoreObservation
from pcpg_planner.nodes.inputs import steady_clock

__all__ = ["SoakResult", "Traffic", "cpu_seconds", "percentile", "rss_kib", "run_soak"]

ROAD = 200.0  # [m] half length of the road section around the ego
WINDOW = 10.0  # [s] p99 window
EXTRA = os.environ.get("SOAK_EXTRA", "").split()


@dataclasses.dataclass
class SoakResult:
    """The figures of one soak run (times in ms, memory in KiB)."""

    agents: int
    rate: float
    duration: float
    max_players: int
    ticks_sent: int
    ticks_answered: int
    dropped_snapshots: int  #: ticks sent after warm-up that no command answered
    skipped_ticks: int  #: of those, ticks the corrector skipped (snapshot or prediction
    #: never came: a newer pair was complete first), from its status
    dropped_inputs: dict[str, int]  #: what the nodes report as dropped, node.reason
    fallbacks: dict[str, int]
    fallback_reasons: dict[str, int]  #: why, counted (numbers replaced by #)
    latency_ms: dict[str, float]  #: p50, p90, p99, max over the run
    solve_ms: dict[str, dict[str, float]]  #: the nodes' own solve times: p50, p99, max
    p99_windows_ms: list[float]  #: p99 per 10 s window
    rss_kib: dict[str, tuple[int, int]]  #: (after warm-up, at the end) per process
    memory_growth_pct: dict[str, float]
    rss_windows_kib: dict[str, list[int]] = dataclasses.field(default_factory=dict)
    """VmRSS at the end of each 10 s window of the measured run, per process [KiB]."""
    cpu_share: dict[str, float] = dataclasses.field(default_factory=dict)
    """CPU time (user + system) per wall second of the measured window, per process
    (``soak`` is this process: the driver); 1.0 is one core."""

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def percentile(values: list[float], q: float) -> float:
    """The q-th percentile (0-100) of ``values`` (nan when empty)."""
    return float(np.percentile(values, q)) if values else math.nan


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of process ``pid`` so far [s] (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def rss_kib(pid: int) -> int:
    """Resident set size of process ``pid`` [KiB] (Linux /proc)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise PCPGError(f"No VmRSS for process {pid}.")


DEEP_HISTORY = 1000
"""Depth of the driver's command and diagnostics subscriptions (messages)."""


def _deeper(profile: Any, depth: int) -> Any:
    profile.depth = depth
    return profile


class Traffic:
    """The soak's scene (see the module notes), seeded: the same agents in every run.

    Agent ``ids[i]`` drives on lane ``x = lane_x[i]`` at ``speed[i]`` m/s (north > 0);
    :meth:`at` gives the positions at time ``t`` [s] after the start. Used by the driver
    and by ROS-free replays of the soak's traffic (``tools/rss_probe.py``, tests)."""

    def __init__(self, agents: int) -> None:
        rng = np.random.default_rng(0)
        self.ids = [f"a{i:02d}" for i in range(agents)]
        self.lane_x = rng.uniform(-10.0, 10.0, agents)
        self.offset = rng.uniform(-ROAD, ROAD, agents)
        self.speed = rng.uniform(4.0, 6.0, agents) * rng.choice([-1.0, 1.0], agents)

    def at(self, t: float) -> tuple[float, np.ndarray]:
        """``(ego_y, y)`` at ``t``: the ego's position on x = 0 (5 m/s north) and each
        agent's, wrapped to stay within ``ROAD`` m of the ego."""
        ego_y = 5.0 * t
        rel = (self.offset + self.speed * t + ROAD) % (2 * ROAD) - ROAD
        return ego_y, ego_y + rel

    def observations(self, t: float) -> tuple[CoreObservation, list[CoreObservation]]:
        """The core's (ego, others) at ``t``, as the nodes decode the driver's odometry
        (heading from the yaw: north or south)."""
        ego_y, y = self.at(t)
        others = [CoreObservation(id=a, position=np.array([self.lane_x[i], y[i]]),
                                  velocity=np.array([0.0, self.speed[i]]),
                                  heading=np.array([0.0, 1.0 if self.speed[i] > 0 else -1.0]))
                  for i, a in enumerate(self.ids)]
        ego = CoreObservation(id="ego", position=np.array([0.0, ego_y]),
                              velocity=np.array([0.0, 5.0]), heading=np.array([0.0, 1.0]))
        return ego, others


class _Driver(Node):
    def __init__(self, ns: str, agents: int, rate: float, context: Context) -> None:
        super().__init__("soak_driver", namespace=ns, context=context)
        self.traffic = Traffic(agents)
        self.ids, self.lane_x = self.traffic.ids, self.traffic.lane_x
        self.speed = self.traffic.speed
        self.t_start = time.time()
        self.sent: dict[int, float] = {}  # tick ns -> wall time the ego went out
        self.answered: dict[int, float] = {}
        self.status: dict[str, PredictorStatus | CorrectorStatus] = {}
        self.solve_ms: dict[str, list[float]] = {PREDICTOR_STATUS: [], CORRECTOR_STATUS: []}
        self.reasons: dict[str, int] = {}  # fallback reasons (numbers stripped), counted
        self.running = False
        # the driver's writers keep DEEP_HISTORY messages too: a KEEP_LAST writer drops
        # samples a slow reader has not acknowledged yet, and the soak measures the nodes,
        # not the driver's history (the readers keep the contract's depths)
        self.pub_ego = self.create_publisher(Odometry, EGO_ODOM,
                                             _deeper(qos_profile(EGO_ODOM), DEEP_HISTORY))
        self.pub_agents = self.create_publisher(
            Odometry, AGENTS_ODOM, _deeper(qos_profile(AGENTS_ODOM), 100 * (agents + 1)))
        # deeper than the contract's 10 on the driver's side (compatible: depth is not
        # matched): a driver busy publishing must not lose answers that came in a burst
        deep = DEEP_HISTORY
        self.sub_cmd = self.create_subscription(AccelStamped, CMD, self.on_cmd,
                                                _deeper(qos_profile(CMD), deep))
        self.create_subscription(DiagnosticArray, DIAGNOSTICS, self.on_diag,
                                 _deeper(qos_profile(DIAGNOSTICS), deep))
        self.create_timer(1.0 / rate, self.on_tick, clock=steady_clock())

    def on_tick(self) -> None:
        if not self.running:
            return
        now = time.time()
        stamp = seconds_to_ns(now) * 1e-9
        ego_y, y = self.traffic.at(now - self.t_start)
        for i, agent in enumerate(self.ids):
            self.pub_agents.publish(to_odometry(Observation(
                agent_id=agent, stamp=stamp, position=(float(self.lane_x[i]), float(y[i])),
                velocity=(0.0, float(self.speed[i])),
                yaw=math.pi / 2 if self.speed[i] > 0 else -math.pi / 2)))
        self.pub_ego.publish(to_odometry(Observation(
            agent_id="ego", stamp=stamp, position=(0.0, ego_y), velocity=(0.0, 5.0),
            yaw=math.pi / 2)))
        self.sent[seconds_to_ns(stamp)] = time.perf_counter()

    def on_cmd(self, msg: AccelStamped) -> None:
        ns = seconds_to_ns(from_accel(msg).stamp)
        if ns in self.sent and ns not in self.answered:
            self.answered[ns] = time.perf_counter()

    def on_diag(self, msg: DiagnosticArray) -> None:
        for name, (_, _, values) in read_diagnostics(msg).items():
            if name not in self.solve_ms:
                continue
            status = self.status[name] = parse_status(name, values)
            if self.running:
                self.solve_ms[name].append(1e3 * (
                    status.solve_time_s if isinstance(status, PredictorStatus)
                    else status.corrector_time_s))
            why = status.fallback
            if self.running and why:
                why = f"{name}: " + re.sub(r"[-+]?\d[\d.e+-]*", "#", why)[:120]
                self.reasons[why] = self.reasons.get(why, 0) + 1


HISTORY_TICKS = 100
"""Ticks of history every endpoint of the soak keeps (10 s at 10 Hz)."""


def lockstep_qos(ns: str, agents: int) -> dict[str, str]:
    """The standard QoS override parameters (``qos_overrides.<topic>...``) of both nodes:
    the odometry read reliably (the nodes' default is best effort, for foreign feeds),
    and every endpoint of the soak's topics :data:`HISTORY_TICKS` ticks deep."""
    depth = {EGO_ODOM: HISTORY_TICKS, AGENTS_ODOM: HISTORY_TICKS * (agents + 1),
             PREDICTION: HISTORY_TICKS, CMD: HISTORY_TICKS, DIAGNOSTICS: 2 * HISTORY_TICKS}
    out = {f"qos_overrides.{ns}/{t}.subscription.reliability": "reliable"
           for t in (EGO_ODOM, AGENTS_ODOM)}
    for topic, n in depth.items():
        for endpoint in ("publisher", "subscription"):
            out[f"qos_overrides.{ns}/{topic}.{endpoint}.depth"] = str(n)
    return out


def _node_cmd(name: str, ns: str, max_players: int, agents: int) -> list[str]:
    exe = Path(sys.executable).parent / name
    qos = [arg for k, v in lockstep_qos(ns, agents).items() for arg in ("-p", f"{k}:={v}")]
    return [str(exe), "--ros-args", "-r", f"__ns:={ns}", "-p", "publish_markers:=false",
            "-p", f"max_players:={max_players}", "-p", "trigger:=lockstep", *qos, *EXTRA]


def _check_readers(driver: Node, ns: str) -> None:
    """Refuse a soak whose nodes do not read the odometry reliably, as
    :func:`lockstep_qos` asks (an override that did not apply would make drops a matter
    of the load again; the depth is not seen over discovery)."""
    from rclpy.qos import ReliabilityPolicy

    for topic in (EGO_ODOM, AGENTS_ODOM):
        for info in driver.get_subscriptions_info_by_topic(f"{ns}/{topic}"):
            qos = info.qos_profile
            if qos.reliability != ReliabilityPolicy.RELIABLE:
                raise PCPGError(f"{info.node_name} reads {topic} {qos.reliability.name}; "
                                "the soak needs it RELIABLE.")


def _spin_for(executor: SingleThreadedExecutor, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=min(0.01, max(0.0, end - time.monotonic())))


def run_soak(agents: int = 50, rate: float = 10.0, duration: float = 600.0, *,
             max_players: int = 4, warmup: float = 5.0, drain: float = 30.0) -> SoakResult:
    """Run the soak described in the module notes; return its figures."""
    if agents < 1 or rate <= 0 or duration <= 0:
        raise PCPGError(f"Soak needs agents >= 1, rate > 0 and duration > 0, got {agents}, "
                        f"{rate}, {duration}.")
    ns = f"/soak_{os.getpid()}"
    env = dict(os.environ, PYTHONWARNINGS="ignore::DeprecationWarning")
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    procs: dict[str, subprocess.Popen] = {}
    logs: dict[str, Any] = {}
    with contextlib.ExitStack() as stack:
        for name in ("pcpg-predictor", "pcpg-corrector"):
            # the nodes' logs go to a file, not a pipe: a pipe that no one reads during
            # the run fills up (64 KiB of warnings) and then blocks the node
            logs[name] = stack.enter_context(tempfile.TemporaryFile("w+"))
            procs[name] = subprocess.Popen(_node_cmd(name, ns, max_players, agents),
                                           env=env, stdout=subprocess.DEVNULL,
                                           stderr=logs[name], text=True)
        stack.callback(lambda: [_stop(p) for p in procs.values()])
        context = Context()
        context.init(args=[])
        stack.callback(context.try_shutdown)
        driver = _Driver(ns, agents, rate, context)
        stack.callback(driver.destroy_node)
        executor = SingleThreadedExecutor(context=context)
        stack.callback(executor.shutdown)
        executor.add_node(driver)
        end = time.monotonic() + 60.0
        while not (driver.pub_ego.get_subscription_count() >= 2
                   and driver.sub_cmd.get_publisher_count() >= 1):
            if time.monotonic() > end or any(p.poll() is not None for p in procs.values()):
                raise PCPGError("The planner nodes did not connect within 60 s: " + " ".join(
                    _tail(logs[n]) for n, p in procs.items() if p.poll() is not None))
            executor.spin_once(timeout_sec=0.05)
        _check_readers(driver, ns)
        driver.running = True
        _spin_for(executor, warmup)
        first = seconds_to_ns(time.time())
        rss0 = {n: rss_kib(p.pid) for n, p in procs.items()}
        pids = {**{n: p.pid for n, p in procs.items()}, "soak": os.getpid()}
        cpu0, wall0 = {n: cpu_seconds(pid) for n, pid in pids.items()}, time.monotonic()
        status0 = dict(driver.status)
        rss_windows: dict[str, list[int]] = {n: [] for n in procs}
        end = time.monotonic() + duration
        while (left := end - time.monotonic()) > 0:
            _spin_for(executor, min(WINDOW, left))
            for n, p in procs.items():
                rss_windows[n].append(rss_kib(p.pid))
        driver.running = False
        rss1 = {n: rss_kib(p.pid) for n, p in procs.items()}
        wall = time.monotonic() - wall0
        cpu = {n: (cpu_seconds(pid) - cpu0[n]) / wall for n, pid in pids.items()}
        end = time.monotonic() + drain  # until every tick is answered, at most drain s
        while any(k >= first and k not in driver.answered for k in driver.sent) \
                and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
    ticks = sorted(k for k in driver.sent if k >= first)
    lat = [1e3 * (driver.answered[k] - driver.sent[k]) for k in ticks if k in driver.answered]
    windows: list[float] = []
    per = max(1, int(WINDOW * rate))
    for i in range(0, len(ticks), per):
        chunk = [1e3 * (driver.answered[k] - driver.sent[k]) for k in ticks[i:i + per]
                 if k in driver.answered]
        if len(chunk) >= per // 2:
            windows.append(percentile(chunk, 99))

    def counts(status: PredictorStatus | CorrectorStatus | None) -> dict[str, int]:
        if status is None:
            return {}
        out = {f"dropped.{k}": v for k, v in status.dropped.items()}
        out["fallbacks"] = status.fallbacks
        if isinstance(status, CorrectorStatus):
            out["skipped_ticks"] = status.skipped_ticks
        return out

    def since(key: str) -> dict[str, int]:
        return {n: counts(driver.status.get(n)).get(key, 0) - counts(status0.get(n)).get(key, 0)
                for n in (PREDICTOR_STATUS, CORRECTOR_STATUS)}

    reasons = sorted({k for v in driver.status.values() for k in counts(v)
                      if k.startswith("dropped.")})
    drops = {f"{node}.{key[8:]}": count for key in reasons
             for node, count in since(key).items() if count}

    return SoakResult(
        agents=agents, rate=rate, duration=duration, max_players=max_players,
        ticks_sent=len(ticks), ticks_answered=len(lat),
        dropped_snapshots=len(ticks) - len(lat), dropped_inputs=drops,
        skipped_ticks=since("skipped_ticks")[CORRECTOR_STATUS],
        fallbacks=since("fallbacks"), fallback_reasons=dict(driver.reasons),
        latency_ms={"p50": percentile(lat, 50), "p90": percentile(lat, 90),
                    "p99": percentile(lat, 99), "max": max(lat) if lat else math.nan,
                    "mean": statistics.fmean(lat) if lat else math.nan},
        solve_ms={n: {"p50": percentile(v, 50), "p99": percentile(v, 99),
                      "max": max(v) if v else math.nan} for n, v in driver.solve_ms.items()},
        p99_windows_ms=windows, rss_kib={n: (rss0[n], rss1[n]) for n in procs},
        memory_growth_pct={n: 100.0 * (rss1[n] - rss0[n]) / rss0[n] for n in procs},
        rss_windows_kib=rss_windows, cpu_share=cpu)


def _tail(log: Any, size: int = 500) -> str:
    log.seek(0)
    return log.read()[-size:]


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
