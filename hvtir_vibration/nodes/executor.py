# Copyright 2026 The hvtir_vibration authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""The suite's executor: rclpy's single-threaded one, with a round that costs a fraction as much.

rclpy 7.1's executor rebuilds its wait set in Python at every wake-up (every entity of every
node filtered through its callback group, a context manager per entity, a new ``WaitSet``),
wraps every callback in a ``Task`` coroutine, and each callback it runs triggers the
executor's guard condition, so the next wait returns at once with nothing to do.  rclpy 7.1
has no events executor.  :class:`SuiteExecutor` keeps rclpy's executor (nodes, tasks,
shutdown, every ``spin*`` method) and replaces one round, ``_spin_once_impl``: the entities
are gathered again only after rclpy says they changed (``wake``), one wait set is reused,
ready timers, subscriptions and services are called directly in their callback groups, and
a coroutine callback runs as an rclpy task holding its group until it ends.  Nodes with
clients, waitables or guard conditions of their own (the suite's have none: their
QoS-event handlers are removed, ``runtime.drop_qos_event_handlers``) are run by rclpy's
round instead.
"""
from __future__ import annotations

import inspect
import math
import time
from collections.abc import Callable, Coroutine, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Union

from rclpy.callback_groups import CallbackGroup
from rclpy.exceptions import InvalidHandle
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor, TimeoutObject
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.service import Service
from rclpy.subscription import Subscription
from rclpy.timer import Timer
from rclpy.utilities import timeout_sec_to_nsec

if TYPE_CHECKING:
    from rclpy.context import Context
    from rclpy.node import Node

#: How often (s) the executor puts the services in its wait set: a request waits at most this
#: long plus a wake-up, which ``ros2 param`` and a calibration can afford.
SERVICE_WAIT_PERIOD_S = 0.05

Entity = Union[Timer, Subscription, Service]
#: what a ready entity's callback is to do, taken from it; it may return a coroutine to run as a task
Work = Callable[[], Union[Coroutine[Any, Any, Any], None]]


@dataclass(frozen=True)
class _Entities:
    """The executor's nodes' entities, as last gathered (their groups may run them)."""

    timers: list[Timer]
    subscriptions: list[Subscription]
    services: list[Service]
    needs_rclpy_round: bool


class SuiteExecutor(SingleThreadedExecutor):
    """rclpy's single-threaded executor with a lean round, waiting on the services every SERVICE_WAIT_PERIOD_S.

    Every node brings seven services (six for parameters, one for type descriptions),
    called a few times a run: in ``bringup --simulated`` 38 of the wait set's 56 entities.
    A request arriving while they are left out stays queued in its reader until their next
    turn; no wait outlasts it.  A round runs every ready entity once (rclpy's one callback
    per ``spin_once``); a subscription with more queued is ready again at the next wait.
    """

    def __init__(self, *, context: Context | None = None) -> None:
        super().__init__(context=context)
        self._services_waited_at = -math.inf
        self._entities: _Entities | None = None  # gathered again after every wake()
        self._wakes = 0
        self._held_groups: set[CallbackGroup] = set()  # by coroutine callbacks not yet done
        self._wait_set: Any = None  # an _rclpy.WaitSet, reused while the entities fit
        self._wait_set_capacity: tuple[int, ...] = (-1, -1, -1)

    def wake(self) -> None:
        """rclpy's nodes call this whenever they create or destroy an entity."""
        self._entities = None
        self._wakes += 1
        super().wake()

    def add_node(self, node: Node) -> bool:
        added = super().add_node(node)
        self.wake()
        return added

    def remove_node(self, node: Node) -> None:
        super().remove_node(node)
        self.wake()

    def _spin_once_impl(self, timeout_sec: float | TimeoutObject | None = None,
                        wait_condition: Callable[[], bool] = lambda: False) -> None:
        entities = self._entities or self._gather()
        if entities.needs_rclpy_round:  # it waits on every service, every time
            super()._spin_once_impl(timeout_sec, wait_condition)
            return
        now = time.monotonic()
        services_turn = now - self._services_waited_at >= SERVICE_WAIT_PERIOD_S
        if services_turn:
            self._services_waited_at = now
        self._run_tasks()
        if self._is_shutdown or wait_condition():
            return
        timeout = timeout_sec.timeout if isinstance(timeout_sec, TimeoutObject) else timeout_sec
        timeout_ns = timeout_sec_to_nsec(timeout)
        if entities.services and not services_turn:  # back before the services' turn is missed
            turn_ns = max(0, int((self._services_waited_at + SERVICE_WAIT_PERIOD_S - now) * 1e9))
            timeout_ns = turn_ns if timeout_ns < 0 else min(timeout_ns, turn_ns)
        services = entities.services if services_turn else []
        with _entered(self._not_held(entities.timers), self._not_held(entities.subscriptions),
                      self._not_held(services)) as (timers, subscriptions, services):
            if not self._wait(timers, subscriptions, services, timeout_ns):
                return
            work = [*self._ready(timers, "timer", _take_timer),
                    *self._ready(subscriptions, "subscription", _take_message),
                    *self._ready(services, "service", _take_request)]
        with self._work_tracker:
            for entity, take in work:
                self._execute(entity, take)

    def _not_held(self, entities: list[Any]) -> list[Any]:
        """Those of ``entities`` whose group no coroutine callback holds (a ready one would wake every wait)."""
        if not self._held_groups:
            return entities
        return [e for e in entities if e.callback_group not in self._held_groups]

    def _ready(self, entities: Sequence[Any], kind: str, take: Callable[[Any], Work | None]) -> list[tuple[Any, Any]]:
        """(entity, how to take from it) of those of ``entities`` the last wait found ready, in their order."""
        pointers = self._wait_set.get_ready_entities(kind)
        if not pointers:
            return []
        ready = set(pointers)
        return [(e, take) for e in entities if e.handle.pointer in ready]

    def _gather(self) -> _Entities:
        wakes, nodes = self._wakes, self.get_nodes()

        def runnable(entities: Iterator[Any]) -> list[Any]:  # a PolledGroup's never are
            return [e for e in entities if e.callback_group in self._held_groups or self.can_execute(e)]

        entities = _Entities(
            timers=runnable(t for node in nodes for t in node.timers),
            subscriptions=runnable(s for node in nodes for s in node.subscriptions),
            services=runnable(s for node in nodes for s in node.services),
            needs_rclpy_round=any(_needs_rclpy_round(node) for node in nodes),
        )
        if wakes == self._wakes:  # else another thread changed an entity meanwhile: gather again next round
            self._entities = entities
        return entities

    def _wait(self, timers: Sequence[Timer], subscriptions: Sequence[Subscription], services: Sequence[Service],
              timeout_ns: int) -> bool:
        """Wait until one of the entities is ready, a wake() or the timeout; False if shut down meanwhile."""
        needed = (len(timers), len(subscriptions), len(services))
        if any(n > c for n, c in zip(needed, self._wait_set_capacity)):
            self._wait_set_capacity = tuple(map(max, needed, self._wait_set_capacity))
            n_timers, n_subscriptions, n_services = self._wait_set_capacity
            self._wait_set = _rclpy.WaitSet(n_subscriptions, 2, n_timers, 0, n_services, 0, self._context.handle)
        wait_set = self._wait_set
        wait_set.clear_entities()
        for timer in timers:
            wait_set.add_timer(timer.handle)
        for subscription in subscriptions:
            wait_set.add_subscription(subscription.handle)
        for service in services:
            wait_set.add_service(service.handle)
        guard, sigint = self._guard, self._sigint_gc
        if guard is None or sigint is None:  # shut down from another thread since the round began
            return False
        with guard.handle, sigint.handle, self._context.handle:
            wait_set.add_guard_condition(guard.handle)
            wait_set.add_guard_condition(sigint.handle)
            wait_set.wait(timeout_ns)
        if self._is_shutdown:
            return False
        if not self._context.ok():
            raise ExternalShutdownException()
        return True

    def _execute(self, entity: Entity, take: Callable[[Any], Work | None]) -> None:
        """Take from ``entity`` and run its callback, in its callback group, as rclpy's handler does."""
        group = entity.callback_group
        if not group.beginning_execution(entity):
            return  # still ready: it runs in a later round
        held = False
        try:
            work = take(entity)
            coroutine = None if work is None else work()
            if coroutine is not None:
                held = True
                self._held_groups.add(group)
                self.create_task(self._finish, entity, coroutine)
        finally:
            if not held:
                group.ending_execution(entity)

    async def _finish(self, entity: Entity, coroutine: Coroutine[Any, Any, Any]) -> None:
        try:
            await coroutine
        finally:
            self._held_groups.discard(entity.callback_group)
            entity.callback_group.ending_execution(entity)

    def _run_tasks(self) -> None:
        """Run (or resume) every task not done: coroutine callbacks and ``create_task``'s, as rclpy does."""
        with self._tasks_lock:
            pending = [task for task, _, _ in self._tasks if not task.executing() and not task.done()]
        for task in pending:
            with self._work_tracker:
                task()
            if task.exception() is not None:
                raise task.exception()
        if pending:
            with self._tasks_lock:
                self._tasks = [entry for entry in self._tasks if not entry[0].done()]


def _take_timer(timer: Timer) -> Work | None:
    try:
        with timer.handle:
            if not timer.handle.is_timer_ready():  # rclpy's check, for cancelled timers
                return None
            timer.handle.call_timer()
    except InvalidHandle:  # destroyed by a callback earlier in this round
        return None
    return timer.callback


def _take_message(subscription: Subscription) -> Work | None:
    try:
        with subscription.handle:
            taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
    except InvalidHandle:
        return None
    if taken is None:
        return None
    args = (taken[0],) if subscription._callback_type is Subscription.CallbackType.MessageOnly else taken
    return lambda: subscription.callback(*args)


def _take_request(service: Service) -> Work | None:
    try:
        with service.handle:
            request, header = service.handle.service_take_request(service.srv_type.Request)
    except InvalidHandle:
        return None
    if header is None:
        return None

    def answer() -> Coroutine[Any, Any, None] | None:
        response = service.callback(request, service.srv_type.Response())
        if inspect.iscoroutine(response):
            return _answer_when_done(service, response, header)
        service.send_response(response, header)
        return None

    return answer


async def _answer_when_done(service: Service, response: Coroutine[Any, Any, Any], header: Any) -> None:
    service.send_response(await response, header)


def _needs_rclpy_round(node: Node) -> bool:
    """Whether ``node`` has entities the lean round does not handle (clients, waitables, guard conditions)."""
    return any(True for _ in node.clients) or any(True for _ in node.waitables) or any(True for _ in node.guards)


@contextmanager
def _entered(*kinds: list[Any]) -> Iterator[tuple[list[Any], ...]]:
    """Hold each entity's handle (rclpy's ``with handle``) while waiting; of each list, those not destroyed.

    A handle held cannot be destroyed under the wait by another thread destroying its node;
    it goes when released.
    """
    held: list[Any] = []
    usable: list[list[Any]] = []
    try:
        for entities in kinds:
            usable.append([])
            for entity in entities:
                try:
                    entity.handle.__enter__()
                except InvalidHandle:
                    continue
                held.append(entity)
                usable[-1].append(entity)
        yield tuple(usable)
    finally:
        for entity in held:
            entity.handle.__exit__(None, None, None)
