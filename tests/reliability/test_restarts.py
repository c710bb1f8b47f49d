"""Killing planner processes mid-run (three OS processes, as ``ros2 run`` would start
them): a killed and restarted corrector leaves the oncoming run without a collision (the
sim's lockstep timeout holds the last command meanwhile; the new corrector rebuilds its
history from the next ticks); a killed predictor makes the corrector brake, flagged."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess

import numpy as np
import pytest

from .conftest import CONFIG, executable

pytestmark = pytest.mark.ros

AMAX = 3.0
DT = 0.5
STEP_NS = int(DT * 1e9)
LAST_TICK_NS = 29 * STEP_NS  # oncoming: 30 ticks of 0.5 s


def start(name, ns, env, *extra):
    args = [executable(name), "--ros-args", "--params-file", str(CONFIG), "-r", f"__ns:={ns}"]
    if name != "pcpg-sim":
        args += ["-p", "use_sim_time:=true", "-p", "publish_markers:=false",
                 "-p", "trigger:=lockstep"]
    return subprocess.Popen([*args, *extra], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def start_sim(ns, env, listen, *extra):
    """The sim, once the listener hears the corrector's commands, waiting for the
    listener's odometry subscriptions too (subscribers 3), so the listener misses nothing."""
    listen.spin_until(lambda: listen.sub_cmd.get_publisher_count() >= 1, 60,
                      "the corrector's ego/cmd_accel")
    return start("pcpg-sim", ns, env, "-p", "seed:=0", "-p", "run:=1", "-p",
                 "subscribers:=3", *extra)


def summary_of(sim, listen):
    listen.spin_until(lambda: sim.poll() is not None, 120, "the end of the run")
    out, err = sim.communicate(timeout=10)
    assert sim.returncode == 0, err
    return json.loads(out.strip().splitlines()[-1]), err


def test_a_killed_and_restarted_corrector_leaves_no_collision(ros_env, processes,
                                                              listener_factory):
    ns = f"/rel_restart_{os.getpid()}"
    listen = listener_factory(ns)
    processes.append(start("pcpg-predictor", ns, ros_env))
    corrector = start("pcpg-corrector", ns, ros_env)
    processes.append(corrector)
    sim = start_sim(ns, ros_env, listen, "-p", "timeout:=3.0")
    processes.append(sim)
    listen.spin_until(lambda: len(listen.commands) >= 8, 60, "8 commands")  # t = 3.5 s
    corrector.send_signal(signal.SIGKILL)
    corrector.wait(timeout=10)
    killed_at = max(listen.commands)
    restarted = start("pcpg-corrector", ns, ros_env)
    processes.append(restarted)
    summary, err = summary_of(sim, listen)
    assert summary["ticks"] == 30
    assert summary["metrics"]["collision"] is False
    assert summary["metrics"]["min_distance"] > 4.0  # safety circles never overlapped
    held = summary["unanswered_ticks"]  # while no corrector ran (~1 per 3 s of restart)
    assert held <= 6
    assert held == 0 or "holding the last command" in err
    # the sim counts a tick answered only by a command stamped for it: all but the held
    # ones, so the restarted corrector answered every tick from its first on
    answered_after = 30 - held - (killed_at // STEP_NS + 1)
    assert answered_after >= 10
    # planning normally again: the last status the listener heard from the restarted
    # corrector. The sim's count above is the proof that it answered; the listener, a
    # fourth participant, may discover the new process only after the run (beside two busy
    # processes at d045f25 it heard none of its commands, while the sim counted >= 10),
    # and a lost best-effort odometry message can leave the run's last tick held.
    after = [k for k in listen.status if k > killed_at]
    if after:
        assert listen.status[max(after)][0] in ("OK", "WARN")


def test_a_killed_predictor_makes_the_corrector_brake_flagged(ros_env, processes,
                                                             listener_factory):
    ns = f"/rel_predkill_{os.getpid()}"
    listen = listener_factory(ns)
    predictor = start("pcpg-predictor", ns, ros_env)
    processes.append(predictor)
    processes.append(start("pcpg-corrector", ns, ros_env, "-p", "prediction_timeout:=0.2"))
    sim = start_sim(ns, ros_env, listen, "-p", "timeout:=1.0")
    processes.append(sim)
    listen.spin_until(lambda: len(listen.commands) >= 6, 60, "6 commands")
    predictor.send_signal(signal.SIGKILL)
    predictor.wait(timeout=10)
    killed_at = max(listen.commands)  # a lower bound of the tick at the kill
    summary, _ = summary_of(sim, listen)
    assert summary["ticks"] == 30
    assert summary["unanswered_ticks"] <= 1  # at most the tick in flight at the kill
    listen.spin_until(lambda: LAST_TICK_NS in listen.status and LAST_TICK_NS in
                      listen.commands, 10, "the last tick's status")
    # lockstep runs as fast as the planner: the kill lands some ticks after the 6th;
    # from the first tick without a prediction on, every tick is braked, flagged ERROR
    # (a tick before the kill may have braked too: the first ones build the problems,
    # which can take longer than this test's short prediction_timeout)
    ticks = sorted(k for k in listen.status if k >= killed_at)
    first = next(i for i, k in enumerate(ticks) if listen.status[k][0] == "ERROR")
    braked = 0
    for ns_ in ticks[first:]:
        level, text, values = listen.status[ns_]
        assert level == "ERROR"
        if text.startswith("missing ego/odom"):
            # the ego's odometry is best effort: under load a tick's message can be lost
            # (seen once beside two busy processes at d045f25); the corrector then brakes
            # from the dead-reckoned state, flagged ERROR too, which ego/odom does not carry
            continue
        assert "no pcpg/prediction within prediction_timeout" in text
        vx, vy = listen.ego[ns_]
        speed = math.hypot(vx, vy)
        want = (0.0, 0.0) if speed < 1e-6 else tuple(
            -min(AMAX, speed / DT) * np.array([vx, vy]) / speed)
        np.testing.assert_allclose(listen.commands[ns_], want, atol=1e-9)
        braked += 1
    assert braked >= 5 and ticks[-1] == LAST_TICK_NS
    assert int(values["fallbacks"]) >= braked
