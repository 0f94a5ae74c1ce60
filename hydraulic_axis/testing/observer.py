# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Helpers for topic-level tests against the simulated axis (real processes, real DDS).

Users import this to test their own controllers against the plant (see also
:class:`Observer` and :func:`start_plant`)::

    from hydraulic_axis.testing import isolated_domain, NodeProcess

    with isolated_domain() as env:
        with NodeProcess('plant_node', env=env) as plant:
            ...

Every test gets its own ``ROS_DOMAIN_ID`` (reserved across processes on this machine by
``domain_coordinator``) and discovery limited to localhost, so parallel runs never see each other.
:func:`isolated_domain`, :class:`NodeProcess` and :func:`executable` live in
:mod:`hydraulic_axis.ros.processes` (``hydraulic-axis run`` uses them too) and are re-exported
here.
"""

import threading
import time
from typing import Any, List, NamedTuple

from hydraulic_axis.ros.conventions import stamp_ns
from hydraulic_axis.ros.interface import (FLOW_A, FLOW_B, JOINT_STATES, PRESSURE_A, PRESSURE_B,
                                          SUPPLY_PRESSURE)
from hydraulic_axis.ros.processes import executable, isolated_domain, NodeProcess

PARAMETER_RESEND = 2.0  # [s] without a response, get/set_parameters send their request again

__all__ = ['executable', 'gauge_pressure', 'isolated_domain', 'NodeProcess', 'Observer',
           'plant_topics', 'Received', 'stamp_ns', 'start_plant', 'wait_for']


def wait_for(predicate, timeout=10.0, interval=0.02, what='condition'):
    """Poll ``predicate()`` until it is true; raise TimeoutError naming ``what`` otherwise."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(interval)
    raise TimeoutError(f'timed out after {timeout} s waiting for {what}')


class Received(NamedTuple):
    """One message taken by an :class:`Observer`: the message (bytes if raw), reception and
    source (publisher) times [ns, system clock, from the middleware]."""

    msg: Any
    received_ns: int
    source_ns: int


class Observer:
    r"""A test's own rclpy node: collects messages per topic, waits for the graph, calls services.

    Runs in a fresh rclpy Context, created on entry and shut down on exit (use it inside
    :func:`isolated_domain`). Subscriptions are drained by a background thread (every
    ``drain_period``) without per-message executor callbacks, so 1 kHz topics cost little; the
    same thread spins an executor for service and parameter clients::

        with isolated_domain() as env, NodeProcess('plant_node', env=env) as plant, \
                Observer(namespace='/hydraulic_axis') as obs:
            obs.subscribe('joint_states', JointState)
            obs.wait_for_count('joint_states', 1000)
            result = obs.set_parameters('plant', {'load.mass': 5.0})[0]
    """

    def __init__(self, name='test_observer', namespace='/', drain_period=0.005):
        self.name = name
        self.namespace = namespace
        self.drain_period = drain_period
        self.context = None
        self.node = None
        self._subs = {}
        self._data = {}
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = None

    def __enter__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        from hydraulic_axis.ros.util import rclpy_init

        self.context = rclpy.Context()
        rclpy_init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(self.name, namespace=self.namespace,
                                      context=self.context)
        self._executor = SingleThreadedExecutor(context=self.context)
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, name='observer', daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc):
        import rclpy
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        self._executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def _spin(self):
        while not self._stop.is_set():
            try:
                self.drain()
                self._executor.spin_once(timeout_sec=self.drain_period)
            except Exception:  # noqa: B902 - the context is going away at exit
                if self._stop.is_set():
                    return
                raise

    def drain(self):
        """Take every queued message of every subscription now."""
        with self._lock:
            for topic, (sub, raw) in list(self._subs.items()):
                store = self._data[topic]
                with sub.handle:
                    while True:
                        taken = sub.handle.take_message(sub.msg_type, raw)
                        if taken is None:
                            break
                        msg, info = taken
                        store.append(Received(msg, info['received_timestamp'],
                                              info['source_timestamp']))

    # --- topics ---------------------------------------------------------------------------

    def subscribe(self, topic, msg_type, qos=None, raw=False):
        """Collect ``topic`` from now on (reliable, volatile, deep queue unless ``qos``)."""
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

        from hydraulic_axis.ros.util import ManualCallbackGroup

        if qos is None:
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=20000,
                             reliability=ReliabilityPolicy.RELIABLE)
        with self._lock:
            sub = self.node.create_subscription(msg_type, topic, lambda *a: None, qos,
                                                callback_group=ManualCallbackGroup(), raw=raw)
            self._subs[topic] = (sub, raw)
            self._data.setdefault(topic, [])
        return sub

    def unsubscribe(self, topic):
        """Stop collecting ``topic`` (its subscription is destroyed; what came is kept)."""
        with self._lock:
            sub, _ = self._subs.pop(topic)
            self.node.destroy_subscription(sub)

    def messages(self, topic) -> List[Received]:
        """Copy of what ``topic`` delivered so far (oldest first)."""
        with self._lock:
            return list(self._data.get(topic, ()))

    def values(self, topic) -> list:
        """The messages of ``topic`` without reception information."""
        return [r.msg for r in self.messages(topic)]

    def count(self, topic) -> int:
        with self._lock:
            return len(self._data.get(topic, ()))

    def clear(self, topic=None):
        with self._lock:
            for name in ([topic] if topic else list(self._data)):
                self._data[name] = []

    def wait_for_count(self, topic, n, timeout=10.0):
        wait_for(lambda: self.count(topic) >= n, timeout, what=f'{n} messages on {topic}')

    def wait_for(self, topic, predicate, timeout=10.0, what=None):
        """Wait until a message of ``topic`` satisfies ``predicate(msg)``; return it."""
        found = []

        def check():
            for r in self.messages(topic):
                if predicate(r.msg):
                    found.append(r.msg)
                    return True
            return False

        wait_for(check, timeout, what=what or f'a matching message on {topic}')
        return found[0]

    def publisher(self, topic, msg_type, qos=None):
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        qos = qos or QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        return self.node.create_publisher(msg_type, topic, qos)

    def wait_for_publishers(self, topic, n=1, timeout=10.0):
        """Wait until the graph shows ``n`` publishers on ``topic`` (relative to namespace)."""
        wait_for(lambda: self.node.count_publishers(topic) >= n, timeout,
                 what=f'{n} publisher(s) on {topic}')

    def wait_for_subscribers(self, topic, n=1, timeout=10.0):
        wait_for(lambda: self.node.count_subscribers(topic) >= n, timeout,
                 what=f'{n} subscriber(s) on {topic}')

    def wait_for_matched(self, endpoint, n=1, timeout=10.0):
        """Wait until a subscription has ``n`` matched publishers (or a publisher subscribers)."""
        count = getattr(endpoint, 'get_publisher_count', None) or endpoint.get_subscription_count
        wait_for(lambda: count() >= n, timeout, what=f'{n} matched endpoint(s)')

    def wait_for_node(self, name, namespace=None, timeout=10.0):
        namespace = namespace or self.namespace
        wait_for(lambda: (name, namespace) in self.node.get_node_names_and_namespaces(),
                 timeout, what=f'node {namespace.rstrip("/")}/{name}')

    # --- services and parameters ------------------------------------------------------------

    def call(self, srv_type, service, request=None, timeout=10.0, resend=None):
        """Call ``service`` and return its response (TimeoutError if none arrives).

        ``resend`` [s]: send the request again after this long without a response, until
        ``timeout`` (only for a request that may be served twice, e.g. the parameter
        services). A server that answers right after discovering its client can send the
        response before its writer has matched the client's reader, and the response is lost
        (rmw_fastrtps waits only a bounded time for that match; seen once on a loaded machine:
        no response to ``get_parameters`` in 60 s after ``wait_for_service`` had succeeded).
        """
        client = self.node.create_client(srv_type, service)
        request = request if request is not None else srv_type.Request()
        try:
            if not client.wait_for_service(timeout_sec=timeout):
                raise TimeoutError(f'service {service} not available after {timeout} s')
            futures = [client.call_async(request)]
            sent = [time.monotonic()]

            def answered():
                if any(f.done() for f in futures):
                    return True
                if resend is not None and time.monotonic() - sent[0] >= resend:
                    futures.append(client.call_async(request))
                    sent[0] = time.monotonic()
                return False

            wait_for(answered, timeout, what=f'the response of {service}')
            return next(f for f in futures if f.done()).result()
        finally:
            self.node.destroy_client(client)

    def set_parameters(self, node_name, values, timeout=10.0):
        """Set parameters of node ``node_name``; return one SetParametersResult per name."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        request = SetParameters.Request()
        request.parameters = [Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]
        return self.call(SetParameters, f'{node_name}/set_parameters', request, timeout,
                         resend=PARAMETER_RESEND).results

    def get_parameters(self, node_name, names, timeout=10.0) -> dict:
        """Values of parameters ``names`` of node ``node_name`` as Python values."""
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python

        request = GetParameters.Request(names=list(names))
        response = self.call(GetParameters, f'{node_name}/get_parameters', request, timeout,
                             resend=PARAMETER_RESEND)
        return {n: parameter_value_to_python(v) for n, v in zip(names, response.values)}


def plant_topics(pump=False) -> dict:
    """Output topics of ``plant_node`` (relative names) and their message classes."""
    from sensor_msgs.msg import FluidPressure, JointState
    from std_msgs.msg import Float64

    topics = {JOINT_STATES: JointState, PRESSURE_A: FluidPressure,
              PRESSURE_B: FluidPressure, FLOW_A: Float64, FLOW_B: Float64}
    if pump:
        topics[SUPPLY_PRESSURE] = FluidPressure
    return topics


def start_plant(env, namespace='/hydraulic_axis', clock_mode='realtime', params_file=None,
                parameters=None, log_dir=None) -> NodeProcess:
    """Start ``plant_node`` in ``namespace`` (``env`` from :func:`isolated_domain`).

    ``parameters`` maps parameter names to values (``{'load.mass': 5.0}``); ``params_file`` is
    a ROS params file such as ``config/paper_simulation.yaml``. In ``clock_mode='simulated'`` the
    plant holds its time at 0 until a ``valve_command`` publisher answers ``/clock`` (see
    :mod:`hydraulic_axis.nodes.plant`). Stop it with ``.stop()`` (SIGINT; returns the status).
    """
    ros_args = ['-r', f'__ns:={namespace}', '-p', f'clock_mode:={clock_mode}']
    if params_file is not None:
        ros_args += ['--params-file', str(params_file)]
    for name, value in (parameters or {}).items():
        text = ('true' if value else 'false') if isinstance(value, bool) else str(value)
        ros_args += ['-p', f'{name}:={text}']
    return NodeProcess('plant_node', ros_args=ros_args, env=env, log_dir=log_dir)


def gauge_pressure(msg, atmospheric_pressure=None):
    """Gauge pressure [Pa] of a plant ``sensor_msgs/FluidPressure`` (absolute [Pa] by the
    message's definition): the model's quantity, as ``compare`` reads it back from a bag.

    ``atmospheric_pressure`` [Pa]: the plant's parameter of that name (default 101325).
    """
    from hydraulic_axis.ros.conventions import ATMOSPHERIC_PRESSURE, to_gauge
    return to_gauge(msg.fluid_pressure, ATMOSPHERIC_PRESSURE if atmospheric_pressure is None
                    else atmospheric_pressure)
