"""The predictor and corrector as managed nodes, driven through their lifecycle services
(``<node>/change_state``, ``<node>/get_state``) from a client node (the graph's driver):
unconfigured -> configure -> inactive (nothing out, inputs flowing) -> activate (commands
and predictions) -> deactivate (nothing out) -> cleanup -> shutdown, with each trigger
(lockstep ticks; the rate timer fed by a free-running feed); a configure with a bad
parameter fails cleanly and a good value set while unconfigured then configures; an
inactive corrector (configured, and deactivated) beside an active predictor and a running
feed advertises ``ego/cmd_accel`` (as a managed node's publishers are, from configure) and
publishes nothing on it or on any of its other topics."""

from __future__ import annotations

import collections
import time
from typing import Any

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from nav_msgs.msg import Odometry
from rcl_interfaces.srv import SetParameters
from rclpy.context import Context
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from pcpg_msgs_py import (
    CMD,
    CORRECTED,
    CORRECTOR_STATUS,
    DIAGNOSTICS,
    EGO_ODOM,
    MARKERS,
    PREDICTION,
    qos_profile,
    seconds_to_ns,
)
from pcpg_planner.core.errors import ConfigError
from pcpg_planner.nodes.corrector_node import CorrectorNode

from ..reliability.conftest import Graph, odom

pytestmark = pytest.mark.ros

# no solve cut short under load; no age check: the quiet windows take wall time, the
# ticks are stamped dt apart from the start
MANUAL = {"autostart": False, "planner.time_budget": 10.0, "max_age": 0.0}
NODES = ("pcpg_predictor", "pcpg_corrector")


def call(g: Graph, srv: Any, name: str, request: Any) -> Any:
    """``request`` on ``<ns>/<name>`` from the driver; the response."""
    client = g.driver.create_client(srv, f"{g.ns}/{name}")
    try:
        g.spin_until(client.service_is_ready, 15.0, f"the service {name}")
        future = client.call_async(request)
        g.spin_until(future.done, 30.0, f"the answer of {name}")
        return future.result()
    finally:
        g.driver.destroy_client(client)


def state(g: Graph, node: str) -> str:
    return str(call(g, GetState, f"{node}/get_state", GetState.Request()).current_state.label)


def change(g: Graph, node: str, transition: str) -> bool:
    request = ChangeState.Request(transition=Transition(label=transition))
    return bool(call(g, ChangeState, f"{node}/change_state", request).success)


def set_remote(g: Graph, node: str, **values: Any) -> list[Any]:
    request = SetParameters.Request(parameters=[
        Parameter(k.replace("__", "."), value=v).to_parameter_msg() for k, v in values.items()])
    return list(call(g, SetParameters, f"{node}/set_parameters", request).results)


def quiet_window(g: Graph, seconds: float) -> None:
    """Spin the graph for ``seconds`` (the bound within which an active node answers a
    tick here: the prediction timeout is 1 s) so that an output would have come."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        g.executor.spin_once(timeout_sec=0.01)


def settle(g: Graph, quiet: float = 0.5, timeout: float = 10.0) -> int:
    """Spin until no output came for ``quiet`` s (what was in flight at a deactivation
    has landed); the output count then."""
    end = time.monotonic() + timeout
    count, since = outputs(g), time.monotonic()
    while time.monotonic() - since < quiet:
        if time.monotonic() > end:
            pytest.fail(f"outputs still coming {timeout} s after the deactivation")
        g.executor.spin_once(timeout_sec=0.01)
        if outputs(g) != count:
            count, since = outputs(g), time.monotonic()
    return count


def outputs(g: Graph) -> int:
    return len(g.commands) + len(g.predictions) + len(g.corrected) + len(g.status) \
        + len(g.pstatus)


def test_transitions_through_the_lifecycle_services(graph_factory):
    g = graph_factory(predictor=MANUAL, corrector=MANUAL, wait_for_matching=False)
    heard: list[int] = []  # the driver's own listener: odometry does flow on the topic
    g.driver.create_subscription(Odometry, EGO_ODOM, lambda m: heard.append(
        seconds_to_ns(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec)),
        qos_profile(EGO_ODOM))
    assert [state(g, n) for n in NODES] == ["unconfigured", "unconfigured"]
    assert not hasattr(g.predictor, "stage") and not hasattr(g.corrector, "stage")
    assert not change(g, "pcpg_predictor", "activate")  # not from unconfigured
    assert state(g, "pcpg_predictor") == "unconfigured"

    for node in NODES:
        assert change(g, node, "configure")
    assert [state(g, n) for n in NODES] == ["inactive", "inactive"]
    assert g.predictor.stage is not None and g.corrector.stage is not None
    # inactive: no odometry subscription; the ticks reach the topic and nothing comes out
    assert g.pub_ego.get_subscription_count() == 1  # the driver's listener alone
    for k in (0, 1):
        g.tick(k, wait=False)
        g.spin_until(lambda k=k: seconds_to_ns(g.stamp(k)) in heard, 10.0, "the odometry")
    quiet_window(g, 1.5)
    assert outputs(g) == 0

    # the predictor alone active: predictions flow into the inactive corrector, which
    # neither pairs nor answers them
    assert change(g, "pcpg_predictor", "activate")
    g.spin_until(lambda: g.pub_ego.get_subscription_count() == 2
                 and g.pub_agents.get_subscription_count() == 1, 10.0, "the predictor's inputs")
    g.count_inputs()
    g.tick(2, wait=False)
    g.spin_until(lambda: seconds_to_ns(g.stamp(2)) in g.predictions, 15.0, "a prediction")
    quiet_window(g, 1.5)
    assert not g.commands and not g.corrected and not g.status

    assert change(g, "pcpg_corrector", "activate")
    assert [state(g, n) for n in NODES] == ["active", "active"]
    g.spin_until(lambda: g.pub_ego.get_subscription_count() == 3
                 and g.pub_agents.get_subscription_count() == 2, 10.0, "both nodes' inputs")
    g.count_inputs()
    for k in (3, 4):
        command, status = g.tick(k, timeout=30.0)
        assert command is not None and status[0] != "ERROR", status
        assert status[2]["players"] == "2"
    assert sorted(g.commands) == [seconds_to_ns(g.stamp(k)) for k in (3, 4)]

    for node in NODES:
        assert change(g, node, "deactivate")
    assert [state(g, n) for n in NODES] == ["inactive", "inactive"]
    g.spin_until(lambda: g.pub_ego.get_subscription_count() == 1, 10.0, "inputs dropped")
    g.count_inputs()
    before = settle(g)
    g.tick(5, wait=False)
    g.spin_until(lambda: seconds_to_ns(g.stamp(5)) in heard, 10.0, "the odometry")
    quiet_window(g, 1.5)
    assert outputs(g) == before  # no command, no prediction, no diagnostics

    for node in NODES:
        assert change(g, node, "cleanup")
    assert [state(g, n) for n in NODES] == ["unconfigured", "unconfigured"]
    assert not hasattr(g.predictor, "stage") and not hasattr(g.corrector, "stage")
    assert not [p for p in g.predictor.publishers if p.topic_name.endswith(PREDICTION)]
    assert g.corrector.pub_cmd is None
    for node in NODES:
        assert change(g, node, "shutdown")
    assert [state(g, n) for n in NODES] == ["finalized", "finalized"]


def test_a_bad_parameter_fails_configure_and_a_good_one_then_configures(graph_factory):
    g = graph_factory(predictor=MANUAL, corrector=MANUAL, wait_for_matching=False)
    # the descriptor takes any string: the choice is checked at configure
    assert [r.successful for r in set_remote(g, "pcpg_corrector", method="magic")] == [True]
    assert not change(g, "pcpg_corrector", "configure")
    assert state(g, "pcpg_corrector") == "unconfigured"
    assert isinstance(g.corrector.failure, ConfigError)
    assert "'method' = 'magic' is not allowed" in str(g.corrector.failure)
    assert not hasattr(g.corrector, "stage") and g.corrector.pub_cmd is None
    assert not [s for s in g.corrector.subscriptions if s.topic_name.endswith(PREDICTION)]
    # non-live values set while unconfigured are used from the next configure
    assert all(r.successful for r in set_remote(g, "pcpg_corrector", method="pg",
                                                planner__horizon_steps=3))
    assert change(g, "pcpg_corrector", "configure")
    assert state(g, "pcpg_corrector") == "inactive"
    assert g.corrector.stage.method.correction.value == "pg"
    assert g.corrector.config.horizon_steps == g.corrector.stage.config.horizon_steps == 3
    # inactive: taken, used after a cleanup and the next configure
    (steps,) = set_remote(g, "pcpg_corrector", planner__horizon_steps=5)
    assert steps.successful and g.corrector.config.horizon_steps == 3
    assert change(g, "pcpg_corrector", "activate")
    (refused,) = set_remote(g, "pcpg_corrector", planner__horizon_steps=4)
    assert not refused.successful and "lifecycle state active" in refused.reason
    (live,) = set_remote(g, "pcpg_corrector", max_age=0.3)  # live: applied at once
    assert live.successful and g.corrector.input.max_age == 0.3
    for transition in ("deactivate", "cleanup", "configure"):
        assert change(g, "pcpg_corrector", transition)
    assert g.corrector.config.horizon_steps == 5 and g.corrector.max_age == 0.3


def test_a_bad_override_without_autostart_fails_configure_not_the_process():
    context = Context()
    context.init(args=[])
    try:
        node = CorrectorNode(context=context, parameter_overrides=[
            Parameter("autostart", value=False), Parameter("planner.k1", value=-1.0)])
        try:
            assert node.lifecycle_state() == "unconfigured"
            assert node.trigger_configure() == TransitionCallbackReturn.FAILURE
            assert node.lifecycle_state() == "unconfigured"
            assert "'planner.k1' = -1.0 is out of range" in str(node.failure)
        finally:
            node.destroy_node()
        with pytest.raises(ConfigError, match=r"'planner.k1' = -1.0 is out of range"):
            CorrectorNode(context=context, parameter_overrides=[  # autostart: as before
                Parameter("planner.k1", value=-1.0)])
    finally:
        context.try_shutdown()


def feed(g: Graph, seconds: float, *, until: Any = None, t0: float) -> None:
    """Publish the ego (north at 5 m/s) and one oncoming car stamped with the wall clock,
    20 Hz, while spinning the graph, for ``seconds`` or until ``until()`` holds (then
    failing after ``seconds``)."""
    end = time.monotonic() + seconds
    last = 0.0
    while until is None or not until():
        now = time.monotonic()
        if now > end:
            if until is not None:
                pytest.fail(f"no {until.__doc__ or 'condition'} within {seconds} s of feed")
            return
        if now - last >= 0.05:
            last = now
            t = time.time()
            g.pub_agents.publish(odom("v2", t, (0.5, 80.0 - 5.0 * (t - t0)), (0.0, -5.0)))
            g.pub_ego.publish(odom("ego", t, (0.0, 5.0 * (t - t0)), (0.0, 5.0)))
        g.executor.spin_once(timeout_sec=0.01)


def test_the_rate_trigger_plans_only_while_active(graph_factory):
    rate = {**MANUAL, "trigger": "rate", "rate_hz": 4.0}
    g = graph_factory(predictor=rate, corrector=rate, wait_for_matching=False)
    t0 = time.time()
    for node in NODES:
        assert change(g, node, "configure")
    feed(g, 1.5, t0=t0)  # six periods of input while inactive: no timer, no subscription
    assert outputs(g) == 0

    for node in NODES:
        assert change(g, node, "activate")

    def planned() -> bool:
        """three commands planned with both players"""
        return sum(1 for ns in g.commands if g.status.get(ns, ("", "", {}))[2].get(
            "players") == "2") >= 3

    feed(g, 30.0, until=planned, t0=t0)
    assert g.predictions and g.corrected

    for node in NODES:
        assert change(g, node, "deactivate")
    g.spin_until(lambda: g.pub_ego.get_subscription_count() == 0, 10.0, "inputs dropped")
    before = settle(g)
    feed(g, 1.5, t0=t0)  # six periods: the timers are gone with the inputs
    assert outputs(g) == before
    assert [state(g, n) for n in NODES] == ["inactive", "inactive"]


QUIET_PREDICTIONS = 8
"""Predictions an inactive corrector gets in each quiet stretch below (each one that an
active corrector answers at once, in the same executor, with a command, a corrected
prediction, a status and markers)."""


@pytest.mark.parametrize("trigger", ["lockstep", "rate"])
def test_an_inactive_corrector_publishes_nothing_while_a_predictor_runs(graph_factory,
                                                                        trigger):
    run = {"planner.time_budget": 10.0, "max_age": 0.0, "trigger": trigger, "rate_hz": 4.0}
    g = graph_factory(predictor=run,  # autostart: active, planning the feed
                      corrector={**run, "autostart": False, "publish_markers": True},
                      wait_for_matching=False)
    heard: collections.Counter[str] = collections.Counter()  # every message, by kind
    for kind, msg_type, topic in (("command", AccelStamped, CMD),
                                  ("corrected", MultiDOFJointTrajectory, CORRECTED),
                                  ("prediction", MultiDOFJointTrajectory, PREDICTION)):
        g.driver.create_subscription(msg_type, topic, lambda m, k=kind: heard.update([k]),
                                     qos_profile(topic))
    g.driver.create_subscription(DiagnosticArray, DIAGNOSTICS, lambda m: heard.update(
        "status" for s in m.status if s.name == CORRECTOR_STATUS), qos_profile(DIAGNOSTICS))
    g.driver.create_subscription(MarkerArray, MARKERS, lambda m: heard.update(
        "markers" for _ in m.markers[:1] if m.markers[0].ns.startswith("corrector/")),
        qos_profile(MARKERS))
    kinds = ("command", "corrected", "status", "markers")

    def corrector_out() -> tuple[int, ...]:
        return tuple(heard[k] for k in kinds)

    t0 = time.time()
    k = 0

    def predictions(n: int) -> None:
        """Feed until ``n`` more predictions are heard (lockstep: one tick each)."""
        nonlocal k
        want = heard["prediction"] + n
        if trigger == "rate":
            def enough() -> bool:
                """predictions"""
                return heard["prediction"] >= want
            feed(g, 60.0, until=enough, t0=t0)
            return
        while heard["prediction"] < want:
            g.tick(k, wait=False)
            g.spin_until(lambda n=heard["prediction"]: heard["prediction"] > n, 30.0,
                         f"the prediction of tick {k}")
            k += 1

    g.spin_until(lambda: g.pub_ego.get_subscription_count() == 1, 30.0, "the predictor")
    assert change(g, "pcpg_corrector", "configure")
    assert state(g, "pcpg_corrector") == "inactive"
    # configured: ego/cmd_accel is advertised (the predictor's publisher matched), as a
    # managed node's publishers are from configure on; nothing is published on it
    command_topic = f"{g.ns}/{CMD}"
    g.spin_until(lambda: g.driver.count_publishers(command_topic) == 1, 15.0,
                 "ego/cmd_accel advertised")
    g.count_inputs()
    predictions(QUIET_PREDICTIONS)
    quiet_window(g, 1.5)  # lockstep: the corrector's watchdog (prediction_timeout 1 s)
    assert corrector_out() == (0, 0, 0, 0), heard
    quiet = heard["prediction"]

    # active: the same feed is answered (the counters can count)
    assert change(g, "pcpg_corrector", "activate")
    g.spin_until(lambda: g.pub_ego.get_subscription_count() == 2, 10.0, "its inputs")
    g.count_inputs()
    while heard["command"] < 3:
        predictions(1)
    assert min(corrector_out()) >= 1, heard

    # deactivated while the predictor and the feed go on: nothing more after what was in
    # flight at the transition
    assert change(g, "pcpg_corrector", "deactivate")
    assert state(g, "pcpg_corrector") == "inactive"
    g.spin_until(lambda: g.pub_ego.get_subscription_count() == 1, 10.0, "its inputs dropped")
    g.count_inputs()
    landed = corrector_out()
    predictions(1)  # what was in flight lands
    settled = corrector_out()
    assert all(b - a <= 1 for a, b in zip(landed, settled, strict=True)), (landed, settled)
    predictions(QUIET_PREDICTIONS)
    quiet_window(g, 1.5)
    assert corrector_out() == settled, (settled, heard)
    assert g.driver.count_publishers(command_topic) == 1  # still advertised, silent
    assert heard["prediction"] - quiet >= QUIET_PREDICTIONS + 1
    print(f"\ninactive corrector ({trigger}, pytest -s): {quiet} predictions while "
          f"configured, {heard['prediction'] - quiet} after (active and deactivated); "
          f"corrector's {dict(zip(kinds, settled, strict=True))} all while active, none "
          "while inactive")
