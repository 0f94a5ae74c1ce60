# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Controllers composed with the plant: state and command in memory, at every step.

As ros2_control runs its controllers in the process of the hardware interface, the plant's
``controller`` parameter (``position_controller``, or ``module:Class`` of one's own) builds a
controller node in the plant's process (``plant_node`` or ``plant_with_recorder``). The
controller is an ordinary rclpy Node subclass following the lockstep contract of
``doc/servo.md`` (section "A controller of one's own"): it subscribes ``joint_states`` and, under
the simulated clock, ``/clock`` with callbacks, and publishes ``std_msgs/Float64`` on
``valve_command``:

- Simulated clock: at every sync point t the plant's stepping thread calls the node's
  ``joint_states`` callbacks with every state published since the last sync point (the newest
  stamped t - 1 ms), sets the node's clock to t (as rclpy's time source does on ``/clock``),
  then calls its ``/clock`` callbacks with t; the command the node publishes in that callback
  is applied over [t, t + sync_period), exactly as the plant waits for one answer per
  ``/clock`` from a separate process, without the round trip.
- Real time: after each step's outputs are published the stepping thread calls the
  ``joint_states`` callbacks with the new state; the command published there is applied from
  the step computed right after (no DDS round trip; across processes the command comes with the
  next step or later).

Those subscriptions are removed from the middleware (the node gets each state once, in
memory); the command publisher is wrapped: every command reaches the plant in memory, an
in-process recorder through the plant's tap (:mod:`hydraulic_axis.nodes.plant.tap`), and the
middleware only while someone else subscribes to ``valve_command`` (lazy publishing, checked
with the plant's outputs; under the simulated clock the plant then waits, every history depth
of commands, until those reliable readers have acknowledged them, as its flow control does for
its outputs (the history is full then, so Fast DDS piggybacks a heartbeat on every sample), and
a slow recorder in another process loses no command). The plant
takes no ``valve_command`` from the middleware then: the composed controller is its command
source. Everything else of the node (its other subscriptions, timers, parameters, services)
runs on the process's executor as usual.
"""

import importlib
import struct
import time

from hydraulic_axis.errors import UserError
from hydraulic_axis.ros.interface import CLOCK, VALVE_COMMAND
from hydraulic_axis.ros.util import Throttled

#: the ``controller`` names that need no module path
ALIASES = {'position_controller':
           'hydraulic_axis.nodes.position_controller:PositionControllerNode'}
COMMAND_TYPE = 'std_msgs/msg/Float64'
_F64 = struct.Struct('<d')
_CDR_LE = b'\x00\x01\x00\x00'       # the CDR header of a little-endian std_msgs/Float64


def controller_class(spec):
    """The Node subclass named by ``spec`` (an alias of :data:`ALIASES` or ``module:Class``)."""
    from rclpy.node import Node

    target = ALIASES.get(spec, spec)
    module_name, sep, class_name = target.partition(':')
    if not sep or not module_name or not class_name:
        raise UserError(f'parameter controller: expected {" or ".join(ALIASES)} or '
                        f'module:Class, got {spec!r}')
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # noqa: B902 - whatever the user's module raises: one line
        raise UserError(f'parameter controller: cannot import {module_name} '
                        f'({type(exc).__name__}: {exc})') from None
    cls = getattr(module, class_name, None)
    if not (isinstance(cls, type) and issubclass(cls, Node)):
        raise UserError(f'parameter controller: {target} is not an rclpy Node subclass')
    return cls


def own_name(cls, namespace=None):
    """``cls`` made to keep the node name its constructor gives, whatever ``__node:=`` the
    process's ROS arguments have.

    ``ros2 launch`` (a Node action with ``name``) and ``ros2 run ... -r __node:=NAME`` rename
    the plant by a global, unscoped ``__node:=`` remapping, which rcl applies to every node of
    the process: the composed controller became a second node ``plant`` (rcl: "Publisher
    already registered for node name: 'plant'"). rcl takes a node's own (local) remapping
    rules before the global ones, so the class returned here, a subclass of ``cls`` with a
    step between ``cls`` and ``Node`` in its method resolution order, adds the local rule
    ``__node:=<the name cls gives>`` when ``cls`` calls ``Node.__init__``. The namespace and
    the other global arguments (``__ns:=``, parameters, topic remappings) still apply, but for
    ``namespace`` (an absolute namespace): given, a local ``__ns:=`` puts the node there (the
    controller of one axis of several, in the axis's namespace).
    """
    from rclpy.node import Node

    class OwnName(Node):
        def __init__(self, node_name, *args, cli_args=None, **kwargs):
            cli_args = [*(cli_args or ()), '--ros-args', '-r', f'__node:={node_name}']
            if namespace is not None:
                cli_args += ['-r', f'__ns:={namespace}']
            super().__init__(node_name, *args, cli_args=cli_args, **kwargs)

    try:
        return type(cls.__name__, (cls, OwnName), {
            '__module__': cls.__module__, '__qualname__': cls.__qualname__,
            '__doc__': cls.__doc__})
    except TypeError:   # no such order (cls is Node itself): as it is
        return cls


def _is_time_source(sub):
    owner = getattr(sub.callback, '__self__', None)
    return type(owner).__name__ == 'TimeSource'


class ComposedController:
    """The controller node built in the plant's process and fed in memory by its step loop.

    Parameters
    ----------
    axis : Axis
        The plant's axis it commands (:mod:`hydraulic_axis.nodes.plant.axes`; the plant
        constructed, its stepping thread not started). With several axes the controller node
        is built in the axis's namespace.
    spec : str
        ``position_controller`` or ``module:Class``.
    """

    def __init__(self, axis, spec):
        from rclpy.parameter import Parameter

        plant = axis.node
        namespace = None
        if plant.several:
            namespace = axis.command_topic.rsplit('/', 1)[0] or '/'
        cls = own_name(controller_class(spec), namespace)
        overrides = [Parameter('use_sim_time', value=plant.simulated)]
        if plant.several:   # the joint it commands: the axis's
            overrides.append(Parameter('joint_name', value=axis._joint_name))
        kwargs = {'parameter_overrides': overrides}
        if getattr(cls, 'composed_model_params', False):
            kwargs['model_params'] = axis.params   # the axis's own figures
        try:
            node = cls(**kwargs)
        except UserError:
            raise
        except Exception as exc:  # noqa: B902 - the user's constructor: one line, exit 2
            raise UserError(f'controller {spec}: construction failed '
                            f'({type(exc).__name__}: {exc})') from None
        self.node = node
        self.spec = spec
        self._plant = plant
        self._axis = axis
        self.simulated = plant.simulated
        state_topic = axis.pub_joint.topic_name
        self.command_topic = axis.command_topic
        self._tap_key = axis.key + VALVE_COMMAND
        subs = list(node.subscriptions)
        states = [s for s in subs if s.topic_name == state_topic]
        clocks = [s for s in subs if s.topic_name == CLOCK]
        pubs = [p for p in node.publishers if p.topic_name == self.command_topic]
        if not pubs or any(p.msg_type.__name__ != 'Float64' for p in pubs):
            raise UserError(f'controller {spec}: no std_msgs/Float64 publisher on '
                            f'{self.command_topic} (a composed controller publishes its valve '
                            f'command there)')
        if self.simulated and not [s for s in clocks if not _is_time_source(s)]:
            raise UserError(f'controller {spec}: no /clock subscription (under the simulated '
                            f'clock a composed controller answers every /clock in its callback)')
        if not self.simulated and not states:
            raise UserError(f'controller {spec}: no subscription on {state_topic} (in real time '
                            f'a composed controller answers every joint state in its callback)')
        # (callback, raw) in the node's order of creation; rclpy's time source is set directly
        self._states = [(s.callback, s.raw) for s in states]
        self._clocks = [(s.callback, s.raw) for s in clocks if not _is_time_source(s)]
        self._time_sources = [s.callback.__self__ for s in clocks if _is_time_source(s)]
        # the optional fast path of the contract: plain numbers instead of messages
        fast_state = getattr(node, 'composed_state', None)
        fast_clock = getattr(node, 'composed_clock', None)
        self._fast = (fast_state, fast_clock) if callable(fast_state) and callable(
            fast_clock) else None
        for sub in states + clocks:   # each state and /clock reaches the node once, in memory
            node.destroy_subscription(sub)
        self._pubs = pubs
        for pub in pubs:
            pub.publish = self._wrap(pub.publish)
        self._send = False           # the middleware gets the commands (someone subscribes)
        # flow control of the commands sent: every history depth (simulated clock)
        self._ack_every = max(min(p.qos_profile.depth for p in pubs), 1)
        self._acked = 0
        self.ack_timeouts = 0
        self._warn_ack = Throttled(plant.get_logger())
        self.pending = []             # (t_ns, sample) published since the last sync point
        self.answers = 0              # commands published by the node
        self.unanswered = 0           # sync points the node published no command at
        self._now = 0                 # the plant's time base for the command (watchdog) [ns]
        self._log = 0                 # the tap's log time of the command [ns]
        self._joint = axis._joint_name
        from rclpy.clock import ClockType
        from rclpy.impl.implementation_singleton import rclpy_implementation
        from rclpy.time import Time
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        self._joint_state, self._clock = JointState, Clock
        self._time_point, self._ros_time = rclpy_implementation.rcl_time_point_t, \
            ClockType.ROS_TIME
        self._time_class = Time
        self.check_subscribers()

    # --- wiring ---------------------------------------------------------------------------

    def tap_topics(self):
        """Relative name -> (full name, type) of the command, for the plant's output tap."""
        return {self._tap_key: (self.command_topic, COMMAND_TYPE)}

    def check_subscribers(self):
        """Send the commands to the middleware only while someone subscribes there."""
        self._send = any(pub.get_subscription_count() > 0 for pub in self._pubs)

    def publishers(self):
        return list(self._pubs)

    def _wrap(self, send):
        plant = self._plant
        accept = self._axis._accept
        key = self._tap_key
        pack = _F64.pack
        time_ns = time.time_ns
        from hydraulic_axis.nodes.plant.frames import command_value

        def publish(msg):
            if isinstance(msg, (bytes, bytearray, memoryview)):   # a raw publisher's CDR
                data = bytes(msg)
                value = command_value(data)
            else:
                value = msg.data
                data = None
            if self._send:
                send(msg)
            self.answers += 1
            accept(value, self._now)
            tap = plant.tap
            if tap is not None:
                t = tap.topics.get(key)
                if t is not None:
                    if len(t.publish_times) < t.limit:
                        t.datas.append(data if data is not None else _CDR_LE + pack(value))
                        t.log_times.append(self._log)
                        t.publish_times.append(time_ns())
                    else:
                        t.dropped += 1

        return publish

    # --- the step loop's calls ------------------------------------------------------------

    def _state_message(self, t_ns, s):
        msg = self._joint_state()
        stamp = msg.header.stamp
        stamp.sec, stamp.nanosec = divmod(t_ns, 1_000_000_000)
        msg.header.frame_id = self._axis._frame_id
        msg.name = [self._joint]
        msg.position = [s.x]
        msg.velocity = [s.v]
        msg.effort = [s.force]
        return msg

    @staticmethod
    def _deliver(callbacks, msg):
        """``msg`` to every subscription callback; serialized once for the raw ones."""
        data = None
        for callback, raw in callbacks:
            if raw:
                if data is None:
                    from rclpy.serialization import serialize_message
                    data = serialize_message(msg)
                callback(data)
            else:
                callback(msg)

    def _deliver_states(self, states):
        for t_ns, s in states:
            self._deliver(self._states, self._state_message(t_ns, s))

    def _set_time(self, t_ns):
        """The node's clock to simulated time ``t_ns``, as rclpy's time source does on /clock.

        (``TimeSource.clock_callback`` without a message: its ``_last_time_set`` and the
        override of each associated clock, set through the clock's handle, without the message.)
        """
        point = self._time_point(t_ns, self._ros_time)
        t = self._time_class.__new__(self._time_class)
        t._time_handle = point
        for source in self._time_sources:
            source._last_time_set = t
            for clock in source._associated_clocks:
                clock.handle.set_ros_time_override(point)

    def _wait_acked(self):
        from rclpy.duration import Duration

        self._acked = self.answers
        timeout = Duration(nanoseconds=int(self._plant._sync_timeout * 1e9))
        for pub in self._pubs:
            if not pub.wait_for_all_acked(timeout):
                self.ack_timeouts += 1
                self._warn_ack(lambda: (
                    f'{pub.topic_name}: commands not acknowledged by every reliable subscriber '
                    f'within {self._plant._sync_timeout:g} s; going on'))

    def answer(self, t_ns):
        """Simulated clock, sync point ``t_ns``: states, then /clock; commands taken."""
        if self._send and self.answers - self._acked >= self._ack_every:
            self._wait_acked()
        pending, self.pending = self.pending, []
        self._now = self._log = t_ns
        if self._time_sources:
            self._set_time(t_ns)
        before = self.answers
        if self._fast is not None:
            state, clock = self._fast
            for t, s in pending:
                state(t, s.x, s.v, s.force)
            clock(t_ns)
            if self.answers == before:
                self.unanswered += 1
            return self.answers - before
        if self._states:
            self._deliver_states(pending)
        msg = self._clock()
        msg.clock.sec, msg.clock.nanosec = divmod(t_ns, 1_000_000_000)
        self._deliver(self._clocks, msg)
        if self.answers == before:
            self.unanswered += 1
        return self.answers - before

    def state(self, t_ns, sample, now_ns):
        """Real time: the state of the step stamped ``t_ns`` just published (``now_ns``:
        the step's start on the plant's monotonic clock, the command's time base)."""
        self._now, self._log = now_ns, t_ns
        if self._fast is not None:
            self._fast[0](t_ns, sample.x, sample.v, sample.force)
        else:
            self._deliver_states(((t_ns, sample),))

    def statistics(self):
        out = {'controller': self.spec, 'controller_commands': self.answers,
               'controller_unanswered_clocks': self.unanswered,
               'controller_ack_timeouts': self.ack_timeouts}
        stats = getattr(self.node, 'statistics', None)
        if callable(stats):
            try:
                out['controller_statistics'] = stats()
            except Exception as exc:  # noqa: B902 - the user's method; the plant's stats first
                out['controller_statistics'] = f'failed: {exc!r}'
        return out
