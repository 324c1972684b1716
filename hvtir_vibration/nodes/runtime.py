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

"""The Jazzy boilerplate every node shares: parameters from specs, diagnostics, spin and shutdown."""
from __future__ import annotations

import math
import signal
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Protocol, TypedDict

import rclpy
from rclpy.callback_groups import CallbackGroup
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.subscription import Subscription
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64MultiArray
from rclpy.qos import QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy

from hvtir_vibration import conversions, qos
from hvtir_vibration.arrays import FloatArray, IntArray
from hvtir_vibration.batches import BatchEncoder, batch_topic
from hvtir_vibration.cdr import StampedEncoder
from hvtir_vibration.errors import ConfigError, HvtirError
from hvtir_vibration.live.gc_pauses import freeze_startup
from hvtir_vibration.live.handed import HandedSamples
from hvtir_vibration.live.health import Level, Status, StatusLog
from hvtir_vibration.live.params import ParamKind, ParamSpec, ParamSpecs, Value, misspelled
from hvtir_vibration.nodes.executor import SuiteExecutor
from hvtir_vibration.nodes.ros_types import rclpy_types
from hvtir_vibration.topics import DIAGNOSTICS, ROTOR_COMMAND, ROTOR_JOINTS, gripper_contact

if TYPE_CHECKING:
    from rclpy.context import Context
    from rclpy.parameter import Parameter


class NodeOptions(TypedDict, total=False):
    """The rclpy ``Node`` keyword options a node passes on: bringup's and the tests' arguments."""

    context: Context
    cli_args: list[str]  # bringup's --params-file
    parameter_overrides: list[Parameter]


def qos_profile(spec: qos.QosSpec) -> QoSProfile:
    """The rclpy profile of one of the suite's QoS choices (``hvtir_vibration.qos``)."""
    return QoSProfile(
        history=QoSHistoryPolicy.KEEP_LAST, depth=spec.depth,
        reliability=QoSReliabilityPolicy.RELIABLE if spec.reliable else QoSReliabilityPolicy.BEST_EFFORT,
        durability=QoSDurabilityPolicy.TRANSIENT_LOCAL if spec.transient_local else QoSDurabilityPolicy.VOLATILE,
    )


COMMAND_QOS = qos_profile(qos.COMMAND)
POLLED_COMMAND_QOS = qos_profile(qos.POLLED_COMMAND)
CONTACT_QOS = SUMMARY_QOS = STATIC_TRANSFORM_QOS = qos_profile(qos.LATCHED)
SENSOR_QOS = qos_profile(qos.SENSOR)
DIAGNOSTICS_QOS = qos_profile(qos.DIAGNOSTICS)

_TYPES = {
    ParamKind.BOOL: ParameterType.PARAMETER_BOOL,
    ParamKind.INTEGER: ParameterType.PARAMETER_INTEGER,
    ParamKind.DOUBLE: ParameterType.PARAMETER_DOUBLE,
    ParamKind.STRING: ParameterType.PARAMETER_STRING,
    ParamKind.INTEGER_ARRAY: ParameterType.PARAMETER_INTEGER_ARRAY,
    ParamKind.DOUBLE_ARRAY: ParameterType.PARAMETER_DOUBLE_ARRAY,
    ParamKind.STRING_ARRAY: ParameterType.PARAMETER_STRING_ARRAY,
}


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """A ParameterDescriptor with the spec's type, meaning and (scalar) range."""
    constraints = []
    if spec.choices:
        constraints.append(f"one of {list(spec.choices)}")
    if spec.bounds is not None and spec.kind.is_array:
        constraints.append(f"each in [{spec.bounds[0]:g}, {spec.bounds[1]:g}]")
    if spec.rule is not None:
        constraints.append(spec.rule)
    d = ParameterDescriptor(
        name=spec.name, type=_TYPES[spec.kind], description=spec.description,
        additional_constraints="; ".join(constraints), read_only=spec.read_only,
    )
    if spec.bounds is not None and spec.kind is ParamKind.DOUBLE:
        low, high = (float(b) for b in spec.bounds)
        d.floating_point_range = [FloatingPointRange(from_value=low, to_value=high, step=0.0)]
    elif spec.bounds is not None and spec.kind is ParamKind.INTEGER:
        d.integer_range = [IntegerRange(from_value=int(spec.bounds[0]), to_value=int(spec.bounds[1]), step=1)]
    return d


def _default(spec: ParamSpec) -> object:
    return list(spec.default) if isinstance(spec.default, tuple) else spec.default


def declare(node: Node, specs: ParamSpecs) -> dict[str, Value]:
    """Declare every spec (overrides from params files apply) and validate on set from now on.

    Returns the values; a bad override raises HvtirError with the spec's reason.
    """
    _add_validator(node, specs)
    try:
        node.declare_parameters("", [(s.name, _default(s), descriptor(s)) for s in specs])
    except ParameterException as exc:  # a params file or --ros-args -p value was refused
        raise ConfigError(f"{node.get_name()}: {exc}") from None
    reason = specs.reason_to_reject({}, current_values(node, specs))  # the cross checks, now all are set
    if reason is not None:
        raise ConfigError(f"{node.get_name()}: {reason}")
    return current_values(node, specs)


def warn_misspelled_parameters(node: Node) -> None:
    """Warn of a parameter given to ``node`` (a params file, ``-p``) that it has not, but nearly has."""
    # rclpy 7.1 keeps the overrides it was given here, and offers no public way to list them
    given = getattr(node, "_parameter_overrides", {})
    declared = node.list_parameters([], 0).names  # depth 0: every level
    for name, meant in misspelled(given, declared).items():
        node.get_logger().warning(f"parameter {name!r} is given but {node.get_name()} has none of that name: "
                                  f"ignored; did you mean {meant!r}?")


def current_values(node: Node, specs: ParamSpecs) -> dict[str, Value]:
    return {s.name: s.normalise(node.get_parameter(s.name).value) for s in specs}


def _add_validator(node: Node, specs: ParamSpecs) -> None:
    def on_set(parameters: list) -> SetParametersResult:
        owned = {p.name: p.value for p in parameters if p.name in specs.specs}
        if not owned:
            return SetParametersResult(successful=True)
        declared = {s.name: node.get_parameter(s.name).value for s in specs if node.has_parameter(s.name)}
        # rclpy declares them all in one set, and names only its last parameter in a refusal
        # ("Invalid parameter value (True) ...: take_batches" for drain_period_s): declare() runs
        # the cross checks itself once every parameter is set
        reason = specs.reason_to_reject(declared, owned, cross_checks=len(declared) == len(specs.specs))
        return SetParametersResult(successful=reason is None, reason=reason or "")

    node.add_on_set_parameters_callback(on_set)


def on_dynamic_change(node: Node, specs: ParamSpecs, apply: Callable[[str, Value], None]) -> None:
    """Call ``apply(name, value)`` after a settable (non read-only) parameter of ``specs`` changed."""
    dynamic = {s.name: s for s in specs if not s.read_only}

    def post_set(parameters: list) -> None:
        for p in parameters:
            if p.name in dynamic:
                apply(p.name, dynamic[p.name].normalise(p.value))

    node.add_post_set_parameters_callback(post_set)


class DiagnosticsPublisher:
    """Publishes a node's :class:`Status` list on /diagnostics, and what its subscriptions cannot hear.

    A status whose level changes is logged as well (:class:`StatusLog`): a sensor down, samples
    lost or an input gone silent reach the console of ``ros2 run``, not only /diagnostics.
    """

    def __init__(self, node: Node):
        self._node = node
        self._types = rclpy_types()
        self._publisher = publisher(node, self._types.DiagnosticArray, DIAGNOSTICS, DIAGNOSTICS_QOS)
        self._unheard = UnheardPublishers(node)
        self._log = StatusLog()

    def publish(self, now_ns: int, statuses: Sequence[Status]) -> None:
        t = self._types
        hardware = self._node.get_fully_qualified_name()
        msgs = [
            conversions.diagnostic_status(t, int(s.level), s.name, s.message, s.hardware_id or hardware, s.values)
            for s in [*statuses, *self._unheard.statuses()]
        ]
        self._publisher.publish(conversions.diagnostic_array(t, now_ns, msgs))
        logger, own = self._node.get_logger(), f"{self._node.get_name()}: "  # the logger names the node
        for line in self._log.lines(now_ns, statuses):  # rclpy refuses two severities from one call site
            text = line.text.removeprefix(own)
            if line.level == Level.OK:
                logger.info(text)
            elif line.level == Level.ERROR:
                logger.error(text)
            else:
                logger.warning(text)


def qos_spec(profile: QoSProfile) -> qos.QosSpec:
    """The suite's QoS terms (``hvtir_vibration.qos``) of an rclpy profile: :func:`qos_profile` the other way."""
    return qos.QosSpec(
        profile.depth, reliable=profile.reliability == QoSReliabilityPolicy.RELIABLE,
        transient_local=profile.durability == QoSDurabilityPolicy.TRANSIENT_LOCAL,
    )


class UnheardPublishers:
    """Publishers the node's subscriptions cannot hear (``qos.unheard``), read off the ROS graph.

    rclpy would log them from QoS-event handlers, but each handler is a waitable that every
    executor wake-up walks (five idle nodes with 40 of them cost 2.7 ms of CPU a wake-up,
    with none 1.5 ms, on 2026-12-18's VM; bringup had 22), and those of a polled
    subscription, in its :class:`PolledGroup`, were never waited on at all: a best-effort
    rotor-command publisher went unheard in silence.  So no entity of the suite has
    QoS-event handlers; the diagnostics ask the graph instead, once a period, and each
    unheard publisher is logged once as well.  Subscriptions that request best effort and
    volatile hear every publisher and are not asked about.
    """

    def __init__(self, node: Node):
        self._node = node
        self._logged: set[str] = set()

    def statuses(self) -> list[Status]:
        """One status, WARN naming each publisher not heard, OK while all are (none without such subscriptions).

        OK is published too, so that a monitor sees the warning end.
        """
        unheard, asked = [], 0
        for subscription in self._node.subscriptions:
            requested = qos_spec(subscription.qos_profile)
            if not (requested.reliable or requested.transient_local):
                continue
            asked += 1
            topic = subscription.topic_name
            for info in self._node.get_publishers_info_by_topic(topic):
                reason = qos.unheard(requested, qos_spec(info.qos_profile))
                if reason is not None:
                    unheard.append(f"{info.node_namespace.rstrip('/')}/{info.node_name} on {topic}: {reason}")
        for line in unheard:
            if line not in self._logged:
                self._logged.add(line)
                self._node.get_logger().warning(f"a publisher this node cannot hear (QoS): {line}")
        if not asked:
            return []
        name, values = f"{self._node.get_name()}: subscriptions", {"unheard publishers": len(unheard)}
        if not unheard:
            return [Status(Level.OK, name, "every publisher of its reliable and latched topics reaches it",
                           values=values)]
        return [Status(Level.WARN, name, f"{len(unheard)} publishers offer QoS this node cannot hear: "
                       + "; ".join(unheard), values=values)]


def now_ns(node: Node) -> int:
    return node.get_clock().now().nanoseconds


class PolledGroup(CallbackGroup):
    """Subscriptions the executor never waits on: their node takes their messages from a timer.

    rclpy's executor runs at least one wait and one callback per message (tens of µs each);
    a stream of 1 kHz samples wants them taken in bulk, so the node drains these
    subscriptions with :func:`take_all` at its own pace.  The executor leaves an entity out
    of its wait set when its group says it cannot execute, so its callback never runs.
    """

    def can_execute(self, entity: object) -> bool:
        return False

    def beginning_execution(self, entity: object) -> bool:
        return False

    def ending_execution(self, entity: object) -> None:
        pass


def _never_called(message: object) -> None:
    raise AssertionError("a polled subscription's callback ran: the executor took its message")


#: No entity of the suite gets QoS-event handlers: rclpy gives each two by default
#: (incompatible QoS, incompatible type), each a waitable that every executor wake-up walks.
#: A subscription's unheard publishers are in its node's diagnostics (:class:`UnheardPublishers`);
#: a subscriber our publishers cannot reach is told by its own handlers.
_NO_PUBLISHER_EVENTS = PublisherEventCallbacks(use_default_callbacks=False)
_NO_SUBSCRIPTION_EVENTS = SubscriptionEventCallbacks(use_default_callbacks=False)


def publisher(node: Node, msg_type: type, topic: str, qos: QoSProfile) -> Publisher:
    """``node.create_publisher`` without QoS-event handlers (see above)."""
    return node.create_publisher(msg_type, topic, qos, event_callbacks=_NO_PUBLISHER_EVENTS)


def sensor_publisher(node: Node, msg_type: type, topic: str) -> Publisher:
    """A SENSOR_QOS publisher of a sensor stream (the 1 kHz ones publish pre-serialised bytes)."""
    return publisher(node, msg_type, topic, SENSOR_QOS)


class EncodedStream:
    """A SENSOR_QOS stream published as pre-serialised CDR, made in bulk by ``encoder``, and its batches.

    rclpy publishes bytes for about a tenth of a message object's cost, and the messages
    stay ordinary ones for any subscriber.  Each publish also goes out as one batch on
    ``<topic>/batch`` (:mod:`hvtir_vibration.batches`) for the suite's consumers in other
    processes, and a consumer in the same process can be handed the arrays
    (:func:`connect_in_process`).  While no subscriber of a topic is matched its messages
    are not made at all: a best-effort, volatile message nobody is matched to when it is
    written reaches no one, not even a subscriber that matches later, so nothing is lost;
    :attr:`unsent` counts the per-sample ones for the diagnostics.
    """

    def __init__(self, node: Node, msg_type: type, topic: str, encoder: StampedEncoder):
        self._publisher = sensor_publisher(node, msg_type, topic)
        # the resolved name, so that a remapped stream's batches follow it
        self._batch_publisher = sensor_publisher(node, Float64MultiArray, batch_topic(self.topic))
        self._encoder = encoder
        self._batches = BatchEncoder(encoder.names)
        self._handed_to: list[HandedSamples] = []
        #: samples not serialised because no subscriber was matched when they were published
        self.unsent = 0

    @property
    def topic(self) -> str:
        """The fully qualified name, after namespace and remapping."""
        return self._publisher.topic_name

    @property
    def subscribers(self) -> int:
        """DDS subscriptions matched now to the per-sample topic (not counting batches or one handed in process)."""
        return self._publisher.get_subscription_count()

    @property
    def batch_subscribers(self) -> int:
        return self._batch_publisher.get_subscription_count()

    def hand_to(self, queue: HandedSamples) -> None:
        self._handed_to.append(queue)

    def publish(self, stamps_ns: IntArray, values: FloatArray) -> None:
        """One message per stamp (K,) ns with ``values`` (K, the encoder's count)."""
        for queue in self._handed_to:
            queue.put(stamps_ns, values)
        batches = self._batch_publisher.handle
        with batches:
            if batches.get_subscription_count():
                batches.publish_raw(self._batches.encode(stamps_ns, values))
        # rclpy's Publisher.publish takes and checks its handle for every message: 4.8 against
        # 2.4 µs on 2026-12-18's VM, at the suite's 15 000 messages a second
        handle = self._publisher.handle
        with handle:
            if not handle.get_subscription_count():
                self.unsent += len(stamps_ns)
                return
            for raw in self._encoder.encode(stamps_ns, values):
                handle.publish_raw(raw)


def streams_status(node_name: str, streams: Sequence[EncodedStream]) -> Status:
    """How many subscribers each stream has, and the samples not sent for want of one (always OK)."""
    values: dict[str, object] = {}
    heard = 0
    for stream in streams:
        subscribers = stream.subscribers
        heard += subscribers > 0
        values[f"{stream.topic}: subscribers"] = subscribers
        values[f"{stream.topic}: batch subscribers"] = stream.batch_subscribers
        values[f"{stream.topic}: samples not sent (no subscriber)"] = stream.unsent
    return Status(Level.OK, f"{node_name}: streams", f"{heard} of {len(streams)} streams subscribed", values=values)


class InProcessInput(Protocol):
    """A node's polled subscription that may take its samples in process instead."""

    subscription: Subscription | None

    def take_in_process(self, queue: HandedSamples) -> None: ...


#: Samples a stream handed over in process holds for its consumer: a second at 1 kHz, the
#: stepping's catch-up limit.  With SENSOR_QOS's 200 (a DDS reader's history) the comparator
#: lost 226-542 samples per pair to the start-up's 0.2 s stall on 2026-12-18's slow VM; in
#: process the memory is ours, a few hundred kB for the suite.
IN_PROCESS_DEPTH = 1000


def connect_in_process(nodes: Sequence[Node]) -> list[str]:
    """Hand each same-process stream straight to the polled inputs that subscribe to it; the topics handed.

    In one process (``bringup``) a consumer of the 1 kHz streams need not take them back
    through DDS: that costs rclpy a take and the consumer a decode per message, about 0.07
    of a core for the comparator's six streams on this VM (bench_live_ros.py --over-dds).  Each matched input drops
    its DDS subscription (so nothing is received twice) and is handed the publisher's
    arrays; the messages are still published for everyone else.  Names are compared fully
    qualified, so namespaces and remappings count.
    """
    streams: dict[str, EncodedStream] = {}
    for node in nodes:
        for stream in getattr(node, "encoded_streams", ()):
            streams[stream.topic] = streams[batch_topic(stream.topic)] = stream
    handed = []
    for node in nodes:
        inputs: Sequence[InProcessInput] = getattr(node, "in_process_inputs", ())
        for polled in inputs:
            subscription = polled.subscription
            stream = None if subscription is None else streams.get(subscription.topic_name)
            if stream is None:
                continue
            node.destroy_subscription(subscription)
            queue = HandedSamples(IN_PROCESS_DEPTH)
            stream.hand_to(queue)
            polled.take_in_process(queue)
            handed.append(stream.topic)
    return handed


def polled_subscription(node: Node, msg_type: type, topic: str, group: PolledGroup) -> Subscription:
    """A raw SENSOR_QOS subscription that :func:`take_all` drains; its depth must hold a drain period."""
    return node.create_subscription(msg_type, topic, _never_called, SENSOR_QOS, callback_group=group, raw=True,
                                    event_callbacks=_NO_SUBSCRIPTION_EVENTS)


def polled_commands(node: Node, group: PolledGroup) -> Subscription:
    """The rotor commands, taken by the node's own timer with :func:`take_commands`.

    Three nodes hear every 100 Hz command; as callbacks that was 300 executor rounds a
    second.  A command counts from its stamp, so taking it a tick later changes nothing
    (``ModelStepper`` rewinds for it).  Reliable (a best-effort publisher does not connect:
    the diagnostics say so, :class:`UnheardPublishers`), and deep enough for a second of commands.
    """
    return node.create_subscription(JointState, ROTOR_COMMAND, _never_called, POLLED_COMMAND_QOS,
                                    callback_group=group, event_callbacks=_NO_SUBSCRIPTION_EVENTS)


def contact_subscription(node: Node, gripper: str, callback: Callable[[bool], None]) -> Subscription:
    """``gripper``'s contact state (latched: CONTACT_QOS), ``callback(engaged)`` on each message."""
    return node.create_subscription(Bool, gripper_contact(gripper), lambda msg: callback(bool(msg.data)),
                                    CONTACT_QOS, event_callbacks=_NO_SUBSCRIPTION_EVENTS)


def take_with_info(subscription: Subscription) -> Iterator[tuple[object, dict]]:
    """(message, message info) of every queued message, oldest first, as the executor takes them.

    The info's ``source_timestamp`` is the system clock (ns) when the publisher wrote the
    message; its ``received_timestamp`` is when it was taken (see :func:`take_all`).
    """
    handle = subscription.handle
    while True:
        with handle:
            taken = handle.take_message(subscription.msg_type, subscription.raw)
        if taken is None:
            return
        yield taken


def command_speeds(node: Node, msg: JointState, max_rads: float = math.inf) -> FloatArray | None:
    """A rotor command's speeds (rad/s, ROTORS order, at most ``max_rads``), or None after a throttled
    warning saying what is wrong."""
    try:
        return conversions.rotor_speeds(msg, ROTOR_JOINTS, max_rads)
    except conversions.MessageError as exc:
        node.get_logger().warning(f"rotor command ignored: {exc}", throttle_duration_sec=5.0)
        return None


def take_commands(subscription: Subscription) -> Iterator[JointState]:
    """Every queued rotor command, oldest first."""
    for message, _ in take_with_info(subscription):
        yield message


def take_all(subscription: Subscription) -> Iterator[tuple[bytes, int]]:
    """(serialised message, ns it was taken, system clock) of every queued message.

    The time is the message info's ``received_timestamp``, which rmw_cyclonedds fills at
    the take, not at the arrival: a delay computed from it is what the node itself sees.
    """
    for raw, info in take_with_info(subscription):
        yield raw, int(info["received_timestamp"])


def drop_qos_event_handlers(node: Node) -> None:
    """Take rclpy's own QoS-event handlers (its /parameter_events publisher's) out of the wait set, as ours are."""
    for entity in [*node.publishers, *node.subscriptions]:
        for handler in entity.event_handlers:
            node.remove_waitable(handler)
            handler.destroy()
        entity.event_handlers = []  # destroyed once: the entity's own destroy() would do it again


#: Timers faster than this are the sample-rate work that :func:`align_timers` puts in phase.
ALIGNED_MAX_PERIOD_S = 0.1


def align_timers(nodes: Sequence[Node]) -> None:
    """Start the sample-rate timers of ``nodes`` now, so that those whose periods divide each other fire together.

    Each executor wake-up costs rclpy 0.3-1 ms of CPU on this two-core VM, whatever it then
    runs (``benchmarks/bench_live_ros.py`` measures it): the model tick (5 ms), the rotor
    profile (10 ms), the comparator's drain (15 ms) and the observer's tick (40 ms), started
    at different moments while the nodes were built, woke the executor separately (imu_node's
    polls are its bus readers' own).  In phase,
    one wake-up runs every timer then due.  The once-a-second housekeeping (diagnostics,
    temperatures, reports) keeps the phases it was created with: all of it in the same
    wake-up as the sample-rate work held the next model tick back by ~10 ms.
    """
    for node in nodes:
        for timer in node.timers:
            if timer.timer_period_ns < ALIGNED_MAX_PERIOD_S * 1e9:
                timer.reset()


#: How long (s) a thread holding the GIL runs before one waiting for it gets it.  With
#: Python's default 5 ms a model tick due waited that long behind a bus reader's decoding:
#: on 2026-12-18's VM (four pairs alternated, ``bench_live_ros.py``) model_node's own sample
#: age p99 10.7-12.6 ms against 17.9-25.4, the probe's prediction p99 15.8-16.9 against
#: 19.8-23.5; the CPU and the measured delay did not change.
GIL_SWITCH_INTERVAL_S = 0.001


def suite_executor(nodes: Sequence[Node], context: Context | None = None) -> SuiteExecutor:
    """The executor every node of the suite spins on, ``nodes`` added, their rclpy QoS-event handlers removed.

    Without those waitables (``drop_qos_event_handlers``) the executor runs its lean round.
    """
    executor = SuiteExecutor(context=context)
    for node in nodes:
        drop_qos_event_handlers(node)
        executor.add_node(node)
    return executor


def spin(make_nodes: Callable[[], Sequence[Node]], args: Sequence[str] | None = None) -> int:
    """The Jazzy pattern: init, spin one single-threaded executor, Ctrl-C, shut down, destroy, try_shutdown.

    No callback of the suite blocks (imu_node's calibrate service awaits its samples; its
    blocking I2C reads run on a thread per bus, ``live.bus_reader``), so one thread serves
    every node: a multi-threaded executor costs more per callback and buys nothing here.  A
    configuration error while the nodes are built is printed on one line (exit 2).  Ctrl-C is
    ignored once it returns: the process is to end.  What the
    nodes' construction made is kept out of the garbage collector's later full collections
    (``live.gc_pauses``), which otherwise held the process for 0.1 s at a time.  The GIL
    changes hands every GIL_SWITCH_INTERVAL_S.
    """
    sys.setswitchinterval(GIL_SWITCH_INTERVAL_S)
    nodes: list[Node] = []
    executor: SuiteExecutor | None = None
    initialised = spinning = False
    try:
        rclpy.init(args=list(args) if args is not None else sys.argv)
        initialised = True
        nodes = list(make_nodes())
        for node in nodes:
            warn_misspelled_parameters(node)
        executor = suite_executor(nodes)
        align_timers(nodes)
        freeze_startup()
        spinning = True
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except HvtirError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - rclpy's own, told apart below; the rest is raised again
        # Ctrl-C shuts the context down from rclpy's signal handler, which can land inside a call
        # into rclpy: between the executor's check of the context and its making a wait set it
        # surfaced as RCLError "failed to initialize wait set: the given context is not valid",
        # inside a polled subscription's take as pybind11's "Unable to convert call argument '0'
        # to Python object" (both seen on Jazzy, the second in colcon test on 2026-12-21)
        # (a node built after it: NotInitializedException).  rclpy shuts the context down on a thread
        # of its own, and a take can fail before rclpy.ok() says so (colcon test, 2026-12-25, the
        # host busy): a moment is waited for it, while spinning only (where that race is), so that
        # a refusal at the start is told at once
        wait_s = CTRL_C_SHUTDOWN_WAIT_S if spinning else 0.0
        if initialised and (isinstance(exc, RuntimeError) or _from_rclpy(exc)) and _shut_down_within(wait_s):
            return 0
        if not spinning and _from_rclpy(exc):
            # rclpy refusing what it was given at the start (a params file that is no YAML or not
            # there, --ros-args it cannot parse, a parameter of the wrong type): its traceback, exit 1
            print(f"error: {type(exc).__name__}: {exc}", file=sys.stderr)
            return 2
        raise
    finally:
        # SIGINT ignored from here to the process's end: a second Ctrl-C raised KeyboardInterrupt out
        # of the clean-up, a traceback and exit -2 (ros2 launch sends each child one more after the
        # group's when its stdin is no terminal, and every node 'died'); let back in after it, one
        # landing in the interpreter's and DDS's teardown, SIGINT's default by then, killed the process
        # by the signal, exit -2 with no word (imu_node, a second Ctrl-C 50 ms after the first)
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        # ros2/examples composed.py's order: stop the executor before its nodes go away, or
        # a task still holding a destroyed entity fails with "destruction was requested"
        if executor is not None:
            executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


#: How long (s) an error from rclpy waits for the context to be shut down before it counts as
#: a Ctrl-C's (rclpy's signal thread shutting the context down under the executor) and not a bug.
CTRL_C_SHUTDOWN_WAIT_S = 0.5


def _shut_down_within(timeout_s: float) -> bool:
    """Whether rclpy's default context is shut down now or within ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while rclpy.ok():
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.01)
    return True


def _from_rclpy(error: BaseException) -> bool:
    """Whether ``error`` is rclpy's own (its RCLError and kin, its parameter and name exceptions)."""
    return type(error).__module__.split(".")[0] == "rclpy"
