"""``lean``: a single-threaded executor whose per-tick wait set holds the per-tick entities.

rclpy's ``SingleThreadedExecutor`` builds, in Python, a wait set from *every* entity of
its nodes before each wait, and rmw (Fast DDS) attaches and detaches each one in
``rmw_wait``. A planner node has 4-5 subscriptions and 1-2 timers that carry its ticks,
and beside them 12 services (6 parameter services, ``get_type_description``, 5
lifecycle services) and two QoS event handlers per publisher and subscription (the
default incompatible-QoS and incompatible-type warnings), 30-40 entities in all, 103 for
the three nodes of ``pcpg run``. Measured on the three idle nodes of ``pcpg run``
(oncoming; 300 waits with timeout 0, 2-core EPYC, load 6): 0.50 ms wall (0.57 ms CPU)
a wait with every entity, 0.14 ms (0.11 ms CPU) with the subscriptions, timers, guard
conditions and clients only.
Its handlers also trigger the executor's guard condition after every callback, so the
wait after a batch of callbacks returns at once with nothing to do: two full waits per
wake-up (3-4 per lockstep tick in one process).

:class:`LeanExecutor` is that executor with its wait in two tiers: most waits hold the
*per-tick* entities of every node (subscriptions, timers, the nodes' guard conditions,
clients) and nothing else; at least every :data:`SLOW_PERIOD` s one wait holds every
entity (the services, the QoS event handlers and the executor's own guard conditions
too), so a parameter or lifecycle service request, a QoS event, a ``wake()`` from
another thread or rclpy's SIGINT guard is served within that time instead of at once.
A wait of the per-tick tier never blocks past the next full one. Callbacks, their order
within one wait (per node: waitables, timers, subscriptions, guard conditions, clients,
services), tasks and the exceptions (``TimeoutException`` and the others) are rclpy
7.1's; services, clients, waitables and coroutine callbacks get its ``_make_handler``'s
``Task``, a plain subscription or timer callback the same steps as a call
(:class:`_Call`). Nothing is lost: a request, message or event not in a wait stays queued in
rmw until a wait that holds its entity (at most :data:`SLOW_PERIOD` s later).
"""

from __future__ import annotations

import inspect
import time
from collections.abc import Callable, Generator
from typing import Any

from rclpy.exceptions import InvalidHandle
from rclpy.executors import (
    ConditionReachedException,
    ExternalShutdownException,
    ShutdownException,
    SingleThreadedExecutor,
    TimeoutException,
    TimeoutObject,
)
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription
from rclpy.utilities import timeout_sec_to_nsec
from rclpy.waitable import NumberOfEntities

__all__ = ["SLOW_PERIOD", "LeanExecutor"]

SLOW_PERIOD = 0.05
"""[s] Longest time between two waits on every entity (services, QoS events, wake-ups):
the latency a parameter or lifecycle request may get, far below a client's timeout
(``ros2 param``, ``pcpg lifecycle``: seconds), and one extra full wait (0.3-0.5 ms)
per 50 ms of spinning."""


class _Call:
    """What ``spin_once`` runs for a subscription or timer whose callback is a plain
    function: rclpy's handler (callback group, ``_executor_event``, the work tracker,
    the take, the callback) without its ``Task`` and coroutines and without the two
    triggers of the executor's guard condition, which only wake other threads'
    waits (there are none; the per-tick waits do not hold that guard)."""

    __slots__ = ("_entity", "_executor", "_take")

    def __init__(self, executor: LeanExecutor, entity: Any, take: Callable[[Any], Any]
                 ) -> None:
        self._executor, self._entity, self._take = executor, entity, take
        entity._executor_event = True  # rclpy's mark: not in a wait set until taken

    def __call__(self) -> None:
        entity, executor = self._entity, self._executor
        group = entity.callback_group
        if executor._is_shutdown or not group.beginning_execution(entity):
            entity._executor_event = False
            return
        try:
            with executor._work_tracker:
                try:
                    args = self._take(entity)
                finally:
                    entity._executor_event = False
                if args is not None:
                    entity.callback(*args)
        finally:
            group.ending_execution(entity)

    def exception(self) -> None:  # raised from __call__ itself, as spin_once would
        return None

    def result(self) -> None:
        return None


def _take_message(sub: Any) -> tuple[Any, ...] | None:
    """rclpy's take of one message for ``sub``'s callback (None: nothing to take)."""
    try:
        with sub.handle:
            got = sub.handle.take_message(sub.msg_type, sub.raw)
    except InvalidHandle:  # destroyed meanwhile
        return None
    if got is None:
        return None
    return (got[0],) if sub._callback_type is Subscription.CallbackType.MessageOnly else got


def _call_timer(tmr: Any) -> tuple[Any, ...] | None:
    """rclpy's take of a timer: mark it called (None: destroyed meanwhile)."""
    try:
        with tmr.handle:
            tmr.handle.call_timer()
    except InvalidHandle:
        return None
    return ()


class LeanExecutor(SingleThreadedExecutor):
    """``SingleThreadedExecutor`` with the two-tier wait of the module notes."""

    def __init__(self, *, context: Any = None, slow_period: float = SLOW_PERIOD) -> None:
        super().__init__(context=context)
        self._slow_ns = int(slow_period * 1e9)
        self._next_full_ns = 0  # the first wait holds every entity
        self._woke_ns = 0  # when the last wait returned
        #: waits done on every entity and on the per-tick ones only (for the figures)
        self.waits = {"full": 0, "tick": 0}

    def _make_handler(self, entity: Any, node: Any, take_from_wait_list: Callable[..., Any]
                      ) -> Any:
        """A plain function's subscription or timer: :class:`_Call`; anything else (a
        coroutine callback, a service, a client, a waitable): rclpy's ``Task``."""
        if take_from_wait_list == self._take_subscription \
                and not inspect.iscoroutinefunction(entity.callback):
            return _Call(self, entity, _take_message)
        if take_from_wait_list == self._take_timer \
                and not inspect.iscoroutinefunction(entity.callback):
            return _Call(self, entity, _call_timer)
        return super()._make_handler(entity, node, take_from_wait_list)

    def _wait_for_ready_callbacks(
        self, timeout_sec: float | TimeoutObject | None = None, nodes: Any = None,
        condition: Callable[[], bool] = lambda: False,
    ) -> Generator[tuple[Any, Any, Any], None, None]:
        timeout_nsec = timeout_sec_to_nsec(
            timeout_sec.timeout if isinstance(timeout_sec, TimeoutObject) else timeout_sec)
        deadline = None if timeout_nsec < 0 else time.monotonic_ns() + timeout_nsec
        yielded = False
        while not yielded and not self._is_shutdown and not condition():
            use = nodes if nodes is not None else self.get_nodes()
            with self._tasks_lock:
                tasks = list(self._tasks)
            if tasks:  # tasks in progress first (rclpy's rule)
                for task, entity, node in reversed(tasks):
                    if not task.executing() and not task.done() and (node is None
                                                                     or node in use):
                        yielded = True
                        yield task, entity, node
                with self._tasks_lock:
                    self._tasks = [t for t in self._tasks
                                   if not t[0].done() and not t[0].cancelled()]
            now = time.monotonic_ns()
            full = now >= self._next_full_ns
            wait_ns = -1 if deadline is None else max(0, deadline - now)
            if not full:
                until_full = self._next_full_ns - now
                wait_ns = until_full if wait_ns < 0 else min(wait_ns, until_full)
            ready = yield from self._wait_once(use, full, wait_ns)
            yielded = yielded or ready
            # rclpy's rule: a zero timeout, or a wait that returned at its deadline
            if timeout_nsec == 0 or (deadline is not None and self._woke_ns >= deadline):
                raise TimeoutException()
        if self._is_shutdown:
            raise ShutdownException()
        if condition():
            raise ConditionReachedException()

    def _wait_once(self, use: list[Any], full: bool, wait_ns: int
                   ) -> Generator[tuple[Any, Any, Any], None, bool]:
        """One wait on the per-tick entities of ``use`` (``full``: on every entity), then
        the handlers of what is ready; returns whether any was yielded."""
        ok = self.can_execute
        subs = [s for n in use for s in n.subscriptions if ok(s)]
        timers = [t for n in use for t in n.timers if ok(t)]
        clients = [c for n in use for c in n.clients if ok(c)]
        guards = []
        for n in use:
            for gc in n.guards:
                if ok(gc):
                    if gc._executor_triggered:  # triggered but not handled: again
                        gc.trigger()
                    guards.append(gc)
        full = full or not (subs or timers or clients or guards)  # rcl refuses an empty set
        services = [s for n in use for s in n.services if ok(s)] if full else []
        waitables = [w for n in use for w in n.waitables if ok(w)] if full else []
        if full:
            guards += [self._guard, self._sigint_gc]
        entered: list[Any] = []
        handles: dict[str, list[Any]] = {}
        count = NumberOfEntities(0, 0, 0, 0, 0)
        try:
            for kind, entities in (("sub", subs), ("client", clients), ("srv", services),
                                   ("timer", timers), ("gc", guards)):
                got = handles[kind] = []
                for e in entities:
                    try:
                        e.handle.__enter__()
                    except InvalidHandle:
                        continue
                    entered.append(e.handle)
                    got.append(e.handle)
            kept = []
            for w in waitables:
                try:
                    w.__enter__()
                except InvalidHandle:
                    continue
                entered.append(w)
                kept.append(w)
                count += w.get_num_entities()
            waitables = kept
            self._context.handle.__enter__()
            entered.append(self._context.handle)
            wait_set = _rclpy.WaitSet(
                len(handles["sub"]), len(handles["gc"]) + count.num_guard_conditions,
                len(handles["timer"]) + count.num_timers,
                len(handles["client"]) + count.num_clients,
                len(handles["srv"]) + count.num_services, count.num_events,
                self._context.handle)
            wait_set.clear_entities()
            for h in handles["sub"]:
                wait_set.add_subscription(h)
            for h in handles["client"]:
                wait_set.add_client(h)
            for h in handles["srv"]:
                wait_set.add_service(h)
            for h in handles["timer"]:
                wait_set.add_timer(h)
            for h in handles["gc"]:
                wait_set.add_guard_condition(h)
            for w in waitables:
                w.add_to_wait_set(wait_set)
            wait_set.wait(wait_ns)
            self._woke_ns = time.monotonic_ns()
            if full:
                self._next_full_ns = self._woke_ns + self._slow_ns
            self.waits["full" if full else "tick"] += 1
            if self._is_shutdown:
                raise ShutdownException()
            if not self._context.ok():
                raise ExternalShutdownException()
            subs_ready = set(wait_set.get_ready_entities("subscription"))
            guards_ready = set(wait_set.get_ready_entities("guard_condition"))
            timers_ready = set(wait_set.get_ready_entities("timer"))
            clients_ready = set(wait_set.get_ready_entities("client"))
            services_ready = set(wait_set.get_ready_entities("service"))
            for gc in guards:
                if gc.handle.pointer in guards_ready:
                    gc._executor_triggered = True
            ready_waitables = [w for w in waitables if w.is_ready(wait_set)]
        finally:
            for h in reversed(entered):
                h.__exit__(None, None, None)
        yielded = False
        waited = set(map(id, ready_waitables))
        for node in use:  # rclpy's order: waitables first, then per node by kind
            for wt in node.waitables:
                if id(wt) in waited and wt.callback_group.can_execute(wt):
                    yielded = True
                    yield self._make_handler(wt, node, self._take_waitable), wt, node
        for node in use:
            for tmr in node.timers:
                if tmr.handle.pointer in timers_ready and tmr.handle.is_timer_ready() \
                        and tmr.callback_group.can_execute(tmr):
                    yielded = True
                    yield self._make_handler(tmr, node, self._take_timer), tmr, node
            for sub in node.subscriptions:
                if sub.handle.pointer in subs_ready and sub.callback_group.can_execute(sub):
                    yielded = True
                    yield self._make_handler(sub, node, self._take_subscription), sub, node
            for gc in node.guards:
                if gc._executor_triggered and gc.callback_group.can_execute(gc):
                    yielded = True
                    yield self._make_handler(gc, node, self._take_guard_condition), gc, node
            for cli in node.clients:
                if cli.handle.pointer in clients_ready and cli.callback_group.can_execute(cli):
                    yielded = True
                    yield self._make_handler(cli, node, self._take_client), cli, node
            for srv in node.services:
                if srv.handle.pointer in services_ready \
                        and srv.callback_group.can_execute(srv):
                    yielded = True
                    yield self._make_handler(srv, node, self._take_service), srv, node
        return yielded
