"""The planner nodes as ROS 2 managed nodes (``rclpy.lifecycle``).

What a node holds in each primary state, and what each transition does:

- **unconfigured**: its parameters only (declared, settable: :mod:`.live_params`).
- **configure**: read and check the parameters (as a params file's), build the stage
  and warm it up (:func:`~.warmup.warm_up`), create the publishers and the
  subscriptions that are state rather than ticks (``pcpg/lane_references``, transient
  local, and the corrector's ``pcpg/prediction``). A bad value fails the transition
  (``FAILURE``, one ERROR line naming the key; the node stays unconfigured), never the
  process.
- **inactive**: all of that, and no odometry subscription: nothing is planned or
  published (no command, no prediction, no diagnostics). The publishers exist and are
  advertised (the corrector's ``ego/cmd_accel`` once a ``pcpg/prediction`` publisher is
  matched), as a ROS 2 managed node's are from configure on (``rclcpp_lifecycle``'s
  lifecycle publishers are created in ``on_configure`` and drop what is published while
  inactive); here nothing reaches them: every decision comes from an odometry input or
  a timer that only activate creates, behind the gate :attr:`PlannerNode.active`
  (tests/nodes/test_lifecycle.py: zero messages from an inactive corrector beside an
  active predictor and a running feed, both triggers).
- **activate**: the odometry inputs are created (a fresh input: nothing from before the
  activation is planned) and the stage forgets its last tick (not its lanes); decisions
  are planned and published from the first complete snapshot on.
- **deactivate**: the odometry inputs are destroyed and processing stops (the explicit
  gate :attr:`PlannerNode.active`).
- **cleanup** (and **shutdown**, from any state, and an error in a transition): every
  entity created by configure or activate is destroyed and the stage dropped. After a
  shutdown (state finalized) the node's executable exits with status 0
  (:attr:`PlannerNode.finished`).

``autostart`` (default true) configures and activates the node as it is constructed, so
hand composition, ``pcpg run`` and the sim's graph see the node they saw before it was
managed; a failed autostart raises the configure's error from the constructor (the
executables print it as one line and exit 2).
"""

from __future__ import annotations

import traceback
from typing import Any

from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.publisher import Publisher
from rclpy.subscription import Subscription
from rclpy.task import Future
from rclpy.timer import Timer

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.errors import ConfigError, PCPGError
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.params import describe

from .live_params import LIVE, live_parameters
from .params import (
    NodeParam,
    SolverParams,
    declare_node_params,
    declare_section,
    declare_solver,
    read_node_params,
    read_section,
    read_solver,
)

__all__ = ["LIFECYCLE_HELP", "PlannerNode", "TransitionCallbackReturn"]

LIFECYCLE_HELP = """lifecycle (a managed node: <node>/change_state, <node>/get_state):
  autostart:=true (default) configures and activates the node at start; with
  autostart:=false it starts unconfigured and waits for the transitions, e.g.
    pcpg lifecycle /pcpg_predictor configure   (then activate, deactivate, cleanup,
                                                shutdown; 'get' prints the state)
  configure reads and checks the parameters, builds the solver problems and warms them
  up; activate subscribes the odometry and starts planning and publishing; deactivate
  stops both (no command, no prediction); cleanup drops the stage."""
"""The ``--help`` paragraph on the lifecycle."""

Entity = Publisher | Subscription | Timer


class PlannerNode(LifecycleNode):
    """A managed planner node: subclasses build their stage in :meth:`configure_stage`
    and their odometry inputs in :meth:`start_inputs`; this class runs the state
    machine, the ``autostart`` and the release of what each state created."""

    LINGER = 0.5
    """[s] An executable spins this long after the shutdown transition before it
    destroys the node, so the transition's service response reaches the caller."""

    def __init__(self, name: str, params: tuple[NodeParam, ...], **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.node_params = params
        self.active = False  #: the gate: planning and publishing only while True
        #: done once the node is finalized (shutdown): its executable then exits
        self.finished: Future = Future()
        self.failure: BaseException | None = None  #: the last failed transition's error
        self._declare_error: ConfigError | None = None
        self._configured: list[Entity] = []  # created by configure, destroyed by cleanup
        self._started: list[Entity] = []  # created by activate, destroyed by deactivate
        #: the stage's clock-jump watch (:func:`~pcpg_planner.nodes.rate.watch_clock_jumps`),
        #: set by :meth:`configure_stage`, unregistered by cleanup
        self._jumps: Any = None
        autostart = getattr(self, "_parameter_overrides", {}).get("autostart")
        autostart = True if autostart is None or not isinstance(autostart.value, bool) \
            else autostart.value
        try:
            declare_section(self, "planner", PlannerConfig, live=frozenset(LIVE),
                            read_only=False)
            declare_node_params(self, params)
            declare_solver(self, read_only=False)
        except ConfigError as exc:
            if autostart:
                raise
            self._declare_error = exc  # configure fails with it: a restart is needed
            self.get_logger().error(f"Bad parameter: {exc} Configure will fail; restart "
                                    "the node with a good value.")
        live_parameters(self, [*(p.info.name for p in params),
                               *(f"planner.{i.name}" for i in describe(PlannerConfig)),
                               *(f"solver.{i.name}" for i in describe(SolverParams))],
                        self._apply_live, self.lifecycle_state)
        if autostart:
            for step in (self.trigger_configure, self.trigger_activate):
                if step() != TransitionCallbackReturn.SUCCESS:
                    raise self.failure or ConfigError(f"{name}: {step.__name__} failed.")

    def lifecycle_state(self) -> str:
        """The label of the current lifecycle state (``unconfigured``, ``inactive``,
        ``active``, ``finalized`` or a transition state such as ``configuring``)."""
        return str(self._state_machine.current_state[1])

    @property
    def configured(self) -> bool:
        """True while the stage exists (inactive or active)."""
        return self.lifecycle_state() in ("inactive", "active")

    # -- subclass hooks -------------------------------------------------------------
    def configure_stage(self, config: PlannerConfig, opts: dict[str, Any],
                        solver: SolverOptions) -> None:
        """Build the stage, warm it up, create the publishers (configure)."""
        raise NotImplementedError

    def start_inputs(self) -> None:
        """Create the odometry inputs and forget the last tick (activate)."""
        raise NotImplementedError

    def stop_inputs(self) -> None:
        """Forget the references to the destroyed odometry inputs (deactivate)."""

    def drop_stage(self) -> None:
        """Forget the stage and the references to destroyed entities (cleanup)."""

    def apply_live(self, name: str, value: object) -> None:
        """Apply a live parameter (:data:`LIVE`) on a configured node, used from the next
        decision on. Both stages' nodes keep these values under the same names, set at
        configure: ``max_age`` (also their lockstep input's), ``markers`` and
        ``time_budget``."""
        if name == "max_age":
            self.max_age = float(value)
            if self.input is not None:
                self.input.max_age = self.max_age
        elif name == "publish_markers":
            self.markers = bool(value)
        elif name == "planner.time_budget":
            self.time_budget = float(value)

    # -- transitions ----------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        try:
            if self._declare_error is not None:
                raise self._declare_error
            config = read_section(self, "planner", PlannerConfig)
            opts = read_node_params(self, self.node_params)
            solver = read_solver(self)
            self._configured = self._created_by(self.configure_stage, config, opts, solver)
        except PCPGError as exc:  # a bad parameter, the kernel path without numba
            return self._failed("configure", exc, TransitionCallbackReturn.FAILURE)
        except Exception as exc:  # rclpy would swallow it without a word
            return self._failed("configure", exc, TransitionCallbackReturn.ERROR)
        self.failure = None
        self.get_logger().info("Configured (inactive): activate to plan and publish.")
        return super().on_configure(state)

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        try:
            self._started = self._created_by(self.start_inputs)
        except Exception as exc:
            return self._failed("activate", exc, TransitionCallbackReturn.ERROR)
        self.active = True
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._stop()
        self.get_logger().info("Deactivated: no planning, nothing published.")
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._release()
        self.get_logger().info("Cleaned up (unconfigured).")
        return super().on_cleanup(state)

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._release()
        self.get_logger().info(f"Shut down from {state.label} (finalized).")
        if not self.finished.done():
            self.finished.set_result(state.label)
        return super().on_shutdown(state)

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._release()
        return TransitionCallbackReturn.SUCCESS  # back to unconfigured

    # -- helpers --------------------------------------------------------------------
    def _apply_live(self, name: str, value: object) -> None:
        if self.configured:
            self.apply_live(name, value)

    def _failed(self, what: str, exc: Exception,
                code: TransitionCallbackReturn) -> TransitionCallbackReturn:
        self.failure = exc
        if isinstance(exc, PCPGError):
            self.get_logger().error(f"{what} failed: {exc} The node stays unconfigured; "
                                    "set a good value and configure again.")
        else:
            self.get_logger().error(f"{what} failed: {type(exc).__name__}: {exc}\n"
                                    f"{traceback.format_exc()}")
        self._release()
        return code

    def _stop(self) -> None:
        self.active = False
        _destroy(self, self._started)
        self._started = []
        self.stop_inputs()

    def _release(self) -> None:
        self._stop()
        _destroy(self, self._configured)
        self._configured = []
        if self._jumps is not None:
            self._jumps.unregister()
            self._jumps = None
        self.drop_stage()

    def _created_by(self, build: Any, *args: Any) -> list[Entity]:
        """Run ``build(*args)``; the publishers, subscriptions and timers it created
        (also when it raised: those are destroyed before the error goes on)."""
        before = {id(e) for e in self._entities()}
        try:
            build(*args)
        except BaseException:
            _destroy(self, [e for e in self._entities() if id(e) not in before])
            raise
        return [e for e in self._entities() if id(e) not in before]

    def _entities(self) -> list[Entity]:
        return [*self.publishers, *self.subscriptions, *self.timers]


def _destroy(node: PlannerNode, entities: list[Entity]) -> None:
    for entity in entities:
        if isinstance(entity, Publisher):
            node.destroy_publisher(entity)
        elif isinstance(entity, Subscription):
            node.destroy_subscription(entity)
        else:
            node.destroy_timer(entity)
