"""``plant_node``: the hydraulic axis at 1 kHz over ROS 2 (node ``plant``).

A thin adapter around :class:`hydraulic_axis.model.Plant`: every model parameter is a ROS
parameter (generated from ``PARAM_SPECS``), the valve command comes in on ``valve_command``,
and every 1 ms step publishes ``joint_states``, ``pressure_a``, ``pressure_b``, ``flow_a``,
``flow_b`` (and ``supply_pressure`` in pump mode), all messages of one step stamped with the
simulation time of that step.

Threads
-------
A dedicated stepping thread owns the model and the publishers; the main thread runs the rclpy
executor for parameters and services. The ``valve_command`` subscription sits in a callback
group the executor never waits on: the stepping thread takes the queued commands itself at the
start of every step (``Subscription.handle.take_message``), so commands never wait for the
Python executor and the executor thread holds the GIL only for parameter and service calls.

Per-step cost
-------------
The outputs are published as CDR bytes built once (:class:`OutputFrames`) with only the stamp
and the values overwritten in place, through the publishers' raw handles (held for the whole
loop); the loops keep their state and statistics in local variables, take commands raw, and
allocate no container objects, and the garbage collector's view of everything allocated before
the loop is frozen (``gc.freeze``), so no collection stalls a step.

Real-time mode (``clock_mode: realtime``, default)
--------------------------------------------------
Step k starts at the absolute deadline ``t0 + k * 1 ms`` of the steady clock (no drift). The
thread sleeps until ``spin_margin`` before the deadline and busy-waits the rest. A late step
is caught up, never skipped; a step that starts more than one period late counts as an
overrun (throttled warning). Stamps are ``epoch + k * 1 ms`` with ``epoch`` the ROS time at
the first step, so they are exactly 1 ms apart. A command is applied from the first step that
starts after it arrived.

Simulated-clock mode (``clock_mode: simulated``) and its determinism
-------------------------------------------------------------------
The plant owns time (starting at 0) and publishes ``/clock`` (reliable, transient local) at
every sync point, i.e. every ``sync_period`` (20 ms by default). Lockstep with the command
publishers makes two runs identical regardless of scheduling:

1. ``/clock`` = t_k of sync point t_k is published one sync period ahead, when the plant
   starts stepping the interval before it (at t = 0: published, then waited for).
2. At t_k the plant waits until every publisher matched on ``valve_command`` has delivered one
   message since that ``/clock`` was published (``valve_command_node`` with ``use_sim_time``
   answers every ``/clock`` message with exactly one command, the program's value at t_k).
3. The last command received is applied over [t_k, t_k + sync_period); then ``/clock`` =
   t_k + sync_period goes out and the interval's steps are computed and published while the
   command publishers compute their next answer (the round trip overlaps the stepping).

Subscribers thus see ``/clock`` up to one sync period ahead of the stamps of the messages
being published, as if the data arrived with that latency (a recorder's sim-time log time is
never earlier than a message's stamp).

Simulated time does not advance while fewer than ``sync_min_publishers`` publishers are
matched (default 1: the simulation waits at t = 0 for its command source), and the first sync
point (t = 0) waits without a time limit until every matched publisher has answered. Later, a
publisher that does not answer within ``sync_timeout`` seconds of wall time is not waited for
at that sync point; such timeouts are counted and warned about, because they break the
determinism (a late answer is taken for the next sync point's). The default (5 s) is longer
than the DDS heartbeat period (3 s in Fast DDS, 100 ms with the package's profile, see
:func:`hydraulic_axis.rosutil.use_dds_profile`): an answer lost in transport is repaired by the
reliable protocol only after the writer's next heartbeat, and must not count as missing.
Command edges therefore land on the sync grid: the paper's program (edges at whole seconds)
is exact with any sync period that divides 1 s; ``sync_period: 0.001`` places any edge on
its own step at a lower speed. ``real_time_factor`` paces simulated against wall time
(0 = as fast as possible). The watchdog counts simulated time in this mode.
"""

import contextlib
import ctypes
import gc
import json
import math
import struct
import sys
import threading
import time

from builtin_interfaces.msg import Time
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
import rclpy
import rclpy.exceptions
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Float64, Header
from std_srvs.srv import Trigger

from hydraulic_axis.errors import UserError
from hydraulic_axis.model import PARAM_SPECS, ParamError, Params, Plant
from hydraulic_axis.rosutil import (flush_publishers, init_with_stop_event, ManualCallbackGroup,
                                    set_fifo_priority, SubscriptionWaiter)

STEP = 1e-3             # [s] fixed output step (1 kHz)
STEP_NS = 1_000_000
# Publisher history [messages]: what a reliable subscriber can still have repaired after a loss
# (a starved reader's shared-memory port overflows). Real time: 250 ms at 1 kHz; 1000 made Fast
# DDS's acknowledgement processing block publish() for 1-4 ms about once a second. Simulated
# mode runs 10-50x faster, so the same time window needs more messages.
OUTPUT_DEPTH = {'realtime': 250, 'simulated': 1000}
COMMAND_DEPTH = 100
WARN_PERIOD = 5.0       # [s] throttle of repeated warnings
HIST_US = 50_000        # lateness histogram range [us] (1 us bins)
HIST_NS = HIST_US * 1000
CLOCK_MODES = ('realtime', 'simulated')
SPECS = {spec.name: spec for spec in PARAM_SPECS}


def output_qos(clock_mode='realtime'):
    """QoS of the output publishers: reliable, volatile, keep last OUTPUT_DEPTH[clock_mode]."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=OUTPUT_DEPTH[clock_mode],
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


COMMAND_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=COMMAND_DEPTH,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)

_TYPES = {float: ParameterType.PARAMETER_DOUBLE, int: ParameterType.PARAMETER_INTEGER,
          str: ParameterType.PARAMETER_STRING, bool: ParameterType.PARAMETER_BOOL}
_TYPE_NAMES = {float: 'double', int: 'integer', str: 'string', bool: 'bool'}


def _descriptor(name, ptype, description, unit='', lo=None, hi=None, choices=None,
                read_only=False):
    if unit and f'[{unit}]' not in description:
        description = f'{description} [{unit}]'
    d = ParameterDescriptor(name=name, type=_TYPES[ptype], description=description,
                            read_only=read_only)
    if choices:
        d.additional_constraints = 'one of: ' + ', '.join(choices)
    elif ptype is float and (lo is not None or hi is not None):
        d.floating_point_range = [FloatingPointRange(
            from_value=-sys.float_info.max if lo is None else float(lo),
            to_value=sys.float_info.max if hi is None else float(hi), step=0.0)]
    elif ptype is int and (lo is not None or hi is not None):
        d.integer_range = [IntegerRange(from_value=-2 ** 63 if lo is None else int(lo),
                                        to_value=2 ** 63 - 1 if hi is None else int(hi),
                                        step=1)]
    return d


# Node parameters: name, type, default, unit, min, max, choices, read_only, description.
NODE_PARAMETERS = (
    ('clock_mode', str, 'realtime', '', None, None, CLOCK_MODES, True,
     'realtime: 1 kHz against the wall clock; simulated: the plant owns /clock '
     '(deterministic lockstep with the command publishers)'),
    ('real_time_factor', float, 0.0, '', 0.0, 1000.0, None, False,
     'simulated mode: simulated seconds per wall second, 0 = as fast as possible [-]'),
    ('step_size', float, STEP, 's', STEP, STEP, None, True,
     'model step = publish period, fixed 1 ms (1 kHz) [s]'),
    ('command_timeout', float, 0.5, 's', 0.0, 3600.0, None, False,
     'watchdog: no valid command for this long -> valve centre (closed); 0 = off [s]'),
    ('frame_id', str, 'cylinder', '', None, None, None, False,
     'header.frame_id of joint_states and the pressure messages'),
    ('joint_name', str, 'piston', '', None, None, None, True,
     'JointState joint name of the piston'),
    ('sync_period', float, 0.02, 's', STEP, 1.0, None, True,
     'simulated mode: /clock and command lockstep period, a multiple of step_size [s]'),
    ('sync_timeout', float, 5.0, 's', 0.001, 60.0, None, False,
     'simulated mode: wall time to wait for a command publisher at a sync point [s]'),
    ('sync_min_publishers', int, 1, '', 0, 1000, None, False,
     'simulated mode: time does not advance with fewer valve_command publishers [-]'),
    ('spin_margin', float, 1e-4, 's', 0.0, 1e-3, None, False,
     'realtime mode: busy-wait this long before each deadline instead of sleeping [s]'),
    ('thread_priority', int, 0, '', 0, 99, None, True,
     'realtime mode: SCHED_FIFO priority of the stepping thread, 0 = normal scheduling '
     '(needs CAP_SYS_NICE or an rtprio limit) [-]'),
    ('stats_file', str, '', '', None, None, None, True,
     'write the step-loop statistics as JSON to this file at shutdown ("" = none)'),
)


def parameter_descriptors():
    """All parameters of the node as ``(name, default, ParameterDescriptor)``, model first."""
    out = []
    for spec in PARAM_SPECS:
        out.append((spec.name, spec.default,
                    _descriptor(spec.name, spec.type, spec.description, spec.unit, spec.min,
                                spec.max, spec.choices, spec.read_only)))
    for name, ptype, default, unit, lo, hi, choices, read_only, text in NODE_PARAMETERS:
        out.append((name, default, _descriptor(name, ptype, text, unit, lo, hi, choices,
                                               read_only)))
    return out


def _range_text(d):
    if d.floating_point_range:
        r = d.floating_point_range[0]
        lo = '' if r.from_value <= -sys.float_info.max else f'{r.from_value:g}'
        hi = '' if r.to_value >= sys.float_info.max else f'{r.to_value:g}'
        return f'{lo} … {hi}'
    if d.integer_range:
        r = d.integer_range[0]
        return f'{r.from_value} … {r.to_value}'
    return d.additional_constraints.replace('one of: ', '')


def parameter_table_markdown() -> str:
    """The README's parameter table, generated from the node's ParameterDescriptors."""
    names = {v: k for k, v in _TYPES.items()}
    lines = ['| parameter | type | default | range | read-only | description |',
             '| --- | --- | --- | --- | --- | --- |']
    for name, default, d in parameter_descriptors():
        shown = f'{default:g}' if isinstance(default, float) else repr(default) \
            if isinstance(default, str) else str(default)
        lines.append(f'| `{name}` | {_TYPE_NAMES[names[d.type]]} | {shown} | {_range_text(d)} '
                     f'| {"yes" if d.read_only else ""} | {d.description.replace("|", "/")} |')
    return '\n'.join(lines)


def _command_value(data):
    """The value of a serialized std_msgs/Float64 (NaN when it is not one)."""
    if len(data) < 12:
        return math.nan
    return (_F64 if data[1] & 1 else _F64_BE).unpack_from(data, 4)[0]


def _set_timer_slack(ns=1):
    """Let the calling thread's sleeps end on time (Linux timer slack, default 50 us)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(29, ctypes.c_ulong(ns), 0, 0, 0)
    except (OSError, AttributeError):
        pass


class StepStats:
    """Step-loop statistics: lateness of each step start against its deadline [us].

    The step loops keep their counters in local variables and store them here when they end
    (``hist`` and ``period_hist`` are plain lists of 1 us bins, incremented in place).
    """

    def __init__(self):
        self.hist = [0] * (HIST_US + 1)
        self.period_hist = [0] * (HIST_US + 1)
        self.steps = 0
        self.overruns = 0
        self.max_late_ns = 0
        self.max_period_dev_ns = 0
        self.first_ns = None
        self.last_ns = None

    def add(self, late_ns, start_ns):
        """Count one step that started ``late_ns`` after its deadline, at ``start_ns``."""
        self.steps += 1
        self.hist[min(late_ns // 1000, HIST_US)] += 1
        if late_ns > self.max_late_ns:
            self.max_late_ns = late_ns
        if late_ns > STEP_NS:
            self.overruns += 1
        if self.last_ns is not None:
            dev = abs(start_ns - self.last_ns - STEP_NS)
            self.period_hist[min(dev // 1000, HIST_US)] += 1
            if dev > self.max_period_dev_ns:
                self.max_period_dev_ns = dev
        else:
            self.first_ns = start_ns
        self.last_ns = start_ns

    @staticmethod
    def _percentile(hist, q):
        total = sum(hist)
        if total == 0:
            return 0.0
        rank = math.ceil(q * total)
        seen = 0
        for index, n in enumerate(hist):
            seen += n
            if seen >= rank:
                return float(index)
        return float(HIST_US)

    def summary(self) -> dict:
        wall = (self.last_ns - self.first_ns) * 1e-9 if self.steps > 1 else 0.0
        return {
            'steps': self.steps,
            'wall_time_s': wall,
            'steps_per_s': (self.steps - 1) / wall if wall > 0 else 0.0,
            'lateness_p50_us': self._percentile(self.hist, 0.5),
            'lateness_p99_us': self._percentile(self.hist, 0.99),
            'lateness_max_us': self.max_late_ns / 1000.0,
            'period_jitter_p50_us': self._percentile(self.period_hist, 0.5),
            'period_jitter_p99_us': self._percentile(self.period_hist, 0.99),
            'period_jitter_max_us': self.max_period_dev_ns / 1000.0,
            'overruns': self.overruns,
        }


_STAMP = struct.Struct('<iI')            # builtin_interfaces/Time
_F64 = struct.Struct('<d')
_F64_BE = struct.Struct('>d')
_JOINT = struct.Struct('<dI4xdI4xd')     # position[0], len(velocity), velocity[0], ...


class _Cdr:
    """Little-endian CDR (XCDR1) writer; alignment counts from the end of the 4-byte header."""

    def __init__(self):
        self.buf = bytearray(b'\x00\x01\x00\x00')

    def _put(self, fmt, value):
        size = struct.calcsize(fmt)
        self.buf += bytes(-(len(self.buf) - 4) % size)
        offset = len(self.buf)
        self.buf += struct.pack(fmt, value)
        return offset

    def u32(self, value):
        return self._put('<I', value)

    def i32(self, value):
        return self._put('<i', value)

    def f64(self, value):
        return self._put('<d', value)

    def string(self, text):
        data = text.encode() + b'\x00'
        self.u32(len(data))
        self.buf += data

    def header(self, frame_id):
        """std_msgs/Header with a zero stamp; returns the offset of the stamp."""
        offset = self.i32(0)
        self.u32(0)
        self.string(frame_id)
        return offset


class OutputFrames:
    """The serialized (CDR) output messages of one step, patched in place and published raw.

    rclpy's conversion of a Python message costs 3-9 us per publish; building the CDR bytes
    once (``JointState``, ``FluidPressure``, ``Float64``, ``Clock``) and overwriting only the
    stamp and the values each step costs about 1 us. The layout is checked once against
    ``rclpy.serialization.deserialize_message`` with distinct values in every patched field, so
    a middleware with another serialization is refused at start-up instead of publishing bad
    data. Padding bytes are zero, so two runs publish identical bytes.
    """

    def __init__(self, frame_id, joint_name, pump):
        joint = _Cdr()
        self.joint_stamp = joint.header(frame_id)
        joint.u32(1)
        joint.string(joint_name)
        joint.u32(1)
        self.joint_values = joint.f64(0.0)
        for _ in range(2):
            joint.u32(1)
            joint.f64(0.0)
        self.joint = joint.buf
        pressure = _Cdr()
        self.pressure_stamp = pressure.header(frame_id)
        self.pressure_value = pressure.f64(0.0)
        pressure.f64(0.0)
        self.p_a, self.p_b = pressure.buf, bytearray(pressure.buf)
        self.p_s = bytearray(pressure.buf) if pump else None
        flow = _Cdr()
        self.flow_value = flow.f64(0.0)
        self.q_a, self.q_b = flow.buf, bytearray(flow.buf)
        clock = _Cdr()
        self.clock_stamp = clock.i32(0)
        clock.u32(0)
        self.clock = clock.buf
        self._check(frame_id, joint_name)

    def set_joint(self, sec, nanosec, x, v, force):
        _STAMP.pack_into(self.joint, self.joint_stamp, sec, nanosec)
        _JOINT.pack_into(self.joint, self.joint_values, x, 1, v, 1, force)

    def set_pressure(self, buf, sec, nanosec, p):
        _STAMP.pack_into(buf, self.pressure_stamp, sec, nanosec)
        _F64.pack_into(buf, self.pressure_value, p)

    def set_flow(self, buf, q):
        _F64.pack_into(buf, self.flow_value, q)

    def set_clock(self, sec, nanosec):
        _STAMP.pack_into(self.clock, self.clock_stamp, sec, nanosec)

    def messages(self) -> dict:
        """The current frames deserialized (name -> message); for checks and tests."""
        from rclpy.serialization import deserialize_message

        out = {'joint_states': deserialize_message(bytes(self.joint), JointState),
               'pressure_a': deserialize_message(bytes(self.p_a), FluidPressure),
               'pressure_b': deserialize_message(bytes(self.p_b), FluidPressure),
               'flow_a': deserialize_message(bytes(self.q_a), Float64),
               'flow_b': deserialize_message(bytes(self.q_b), Float64),
               '/clock': deserialize_message(bytes(self.clock), Clock)}
        if self.p_s is not None:
            out['supply_pressure'] = deserialize_message(bytes(self.p_s), FluidPressure)
        return out

    def _check(self, frame_id, joint_name):
        sec, nanosec = 1_234_567_890, 987_654_321
        self.set_joint(sec, nanosec, 0.125, -2.5, 1e4)
        for buf, p in ((self.p_a, 2.1e7), (self.p_b, 3.5e6), (self.p_s, 2.0e7)):
            if buf is not None:
                self.set_pressure(buf, sec, nanosec, p)
        self.set_flow(self.q_a, -3.5e-4)
        self.set_flow(self.q_b, 7.5e-5)
        self.set_clock(sec, nanosec)
        stamp = Time(sec=sec, nanosec=nanosec)
        header = Header(stamp=stamp, frame_id=frame_id)
        expected = {
            'joint_states': JointState(header=header, name=[joint_name], position=[0.125],
                                       velocity=[-2.5], effort=[1e4]),
            'pressure_a': FluidPressure(header=header, fluid_pressure=2.1e7),
            'pressure_b': FluidPressure(header=header, fluid_pressure=3.5e6),
            'flow_a': Float64(data=-3.5e-4), 'flow_b': Float64(data=7.5e-5),
            '/clock': Clock(clock=stamp)}
        if self.p_s is not None:
            expected['supply_pressure'] = FluidPressure(header=header, fluid_pressure=2.0e7)
        got = self.messages()
        for name, msg in expected.items():
            if got[name] != msg:
                raise RuntimeError(f"serialized {name} does not match the middleware's "
                                   f'layout: {got[name]!r} != {msg!r}')
        self.set_joint(0, 0, 0.0, 0.0, 0.0)
        for buf in (self.p_a, self.p_b, self.p_s):
            if buf is not None:
                self.set_pressure(buf, 0, 0, 0.0)
        self.set_flow(self.q_a, 0.0)
        self.set_flow(self.q_b, 0.0)
        self.set_clock(0, 0)


class PlantNode(Node):
    """The hydraulic axis as a ROS 2 node; see the module docstring for modes and timing."""

    def __init__(self, **kwargs):
        super().__init__('plant', **kwargs)
        self._declaring = True
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        for name, default, descriptor in parameter_descriptors():
            try:
                self.declare_parameter(name, default, descriptor)
            except rclpy.exceptions.InvalidParameterTypeException as exc:
                raise UserError(f'parameter {name}: expected a {_TYPE_NAMES[type(default)]} '
                                f'value ({exc})') from None
            except rclpy.exceptions.InvalidParameterValueException as exc:
                raise UserError(f'parameter {name}: {exc}') from None
        self._declaring = False
        self._flat = {spec.name: self.get_parameter(spec.name).value for spec in PARAM_SPECS}
        try:
            params = Params.from_flat(self._flat)
        except ParamError as exc:
            raise UserError(f'parameters of node plant: {exc}') from None
        p = {name: self.get_parameter(name).value for name, *_ in NODE_PARAMETERS}
        period = p['sync_period'] / STEP
        if abs(period - round(period)) > 1e-6:
            raise UserError(f'sync_period: expected a multiple of {STEP:g} s, '
                            f'got {p["sync_period"]:g}')
        self.simulated = p['clock_mode'] == 'simulated'
        self.sync_steps = int(round(period))
        self._rtf = p['real_time_factor']
        self._timeout_ns = int(p['command_timeout'] * 1e9)
        self._frame_id = p['frame_id']
        self._sync_timeout = p['sync_timeout']
        self._sync_min = p['sync_min_publishers']
        self._spin_margin_ns = int(p['spin_margin'] * 1e9)
        self.stats_file = p['stats_file']
        self._priority = p['thread_priority']

        Plant(params, STEP).step(0.0)  # load or compile the model kernel before timing starts
        self.plant = Plant(params, STEP)
        self._pending_params = None
        self._reset_requested = False
        self._frames_changed = False
        self._dirty = False  # set after any of the three above: the step loop looks at them
        self._rebase = False
        self._stop = threading.Event()
        self.failed = False
        self.on_exit = lambda: None

        qos = output_qos(p['clock_mode'])
        self.pub_joint = self.create_publisher(JointState, 'joint_states', qos)
        self.pub_pa = self.create_publisher(FluidPressure, 'pressure_a', qos)
        self.pub_pb = self.create_publisher(FluidPressure, 'pressure_b', qos)
        self.pub_qa = self.create_publisher(Float64, 'flow_a', qos)
        self.pub_qb = self.create_publisher(Float64, 'flow_b', qos)
        self.pub_ps = None
        if params.supply.mode == 'pump':
            self.pub_ps = self.create_publisher(FluidPressure, 'supply_pressure', qos)
        self.pub_clock = None
        if self.simulated:
            self.pub_clock = self.create_publisher(Clock, '/clock', CLOCK_QOS)
        self._command_group = ManualCallbackGroup()
        self.sub_command = self.create_subscription(
            Float64, 'valve_command', lambda msg: None, COMMAND_QOS,
            callback_group=self._command_group)
        self._take = self.sub_command.handle.take_message
        self._waiter = SubscriptionWaiter(self.sub_command, self.context)
        self.create_service(Trigger, '~/reset', self._on_reset)

        self._joint_name = p['joint_name']
        self.frames = OutputFrames(self._frame_id, self._joint_name, self.pub_ps is not None)
        self.stats = StepStats()
        self.counts = dict(commands=0, ignored=0, clamped=0, watchdog=0, sync_timeouts=0,
                           resets=0, bad_outputs=0)
        self._command = 0.0
        self._last_command_ns = None
        self._start_ns = 0
        self._clamping = False
        self._watchdog_active = False
        self._last_warn = {}
        self._thread = threading.Thread(target=self._run, name='plant_step', daemon=True)
        mode = (f'simulated clock (sync every {self.sync_steps} steps, real_time_factor '
                f'{self._rtf:g})' if self.simulated else 'real time')
        self.get_logger().info(f'plant ready: 1 kHz, {mode}, supply {params.supply.mode}')

    # --- parameters -------------------------------------------------------------------

    def _validate_parameters(self, parameters):
        """Refuse a parameter set the model would reject (with the model's reason)."""
        if self._declaring:
            return SetParametersResult(successful=True)
        changes = {p.name: p.value for p in parameters if p.name in SPECS}
        if changes:
            try:
                Params.from_flat({**self._flat, **changes})
            except ParamError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters):
        if self._declaring:
            return
        model = {p.name: p.value for p in parameters if p.name in SPECS}
        if model:
            self._flat.update(model)
            self._pending_params = Params.from_flat(self._flat)
            self._dirty = True
            self.get_logger().info('parameters changed (effective at the next step): ' +
                                   ', '.join(f'{k}={v!r}' for k, v in model.items()))
        for p in parameters:
            if p.name == 'real_time_factor':
                self._rtf = p.value
                self._rebase = True
            elif p.name == 'command_timeout':
                self._timeout_ns = int(p.value * 1e9)
            elif p.name == 'frame_id':
                self._frame_id = p.value
                self._frames_changed = True
                self._dirty = True
            elif p.name == 'sync_timeout':
                self._sync_timeout = p.value
            elif p.name == 'sync_min_publishers':
                self._sync_min = p.value
            elif p.name == 'spin_margin':
                self._spin_margin_ns = int(p.value * 1e9)

    def _on_reset(self, request, response):
        self._reset_requested = True
        self._dirty = True
        response.success = True
        response.message = 'plant back to its initial state from the next step'
        return response

    # --- messages ---------------------------------------------------------------------

    def _publisher(self):
        """``publish(sample, sec, nanosec) -> bool``: all outputs of one step, raw CDR.

        Returns False (nothing published) for a non-finite output. Call it only while the
        publisher handles are held (see :meth:`_hold_handles`).
        """
        f = self.frames
        joint, p_a, p_b, p_s, q_a, q_b = f.joint, f.p_a, f.p_b, f.p_s, f.q_a, f.q_b
        o_stamp, o_joint = f.joint_stamp, f.joint_values
        o_pstamp, o_p, o_q = f.pressure_stamp, f.pressure_value, f.flow_value
        stamp_into, joint_into, f64_into = _STAMP.pack_into, _JOINT.pack_into, _F64.pack_into
        pub_joint = self.pub_joint.handle.publish_raw
        pub_pa = self.pub_pa.handle.publish_raw
        pub_pb = self.pub_pb.handle.publish_raw
        pub_ps = self.pub_ps.handle.publish_raw if p_s is not None else None
        pub_qa = self.pub_qa.handle.publish_raw
        pub_qb = self.pub_qb.handle.publish_raw
        isfinite = math.isfinite
        counts = self.counts

        def publish(s, sec, nanosec):
            if not isfinite(s.x + s.v + s.p_a + s.p_b + s.q_a + s.q_b + s.force + s.p_s):
                counts['bad_outputs'] += 1
                return False
            stamp_into(joint, o_stamp, sec, nanosec)
            joint_into(joint, o_joint, s.x, 1, s.v, 1, s.force)
            pub_joint(joint)
            stamp_into(p_a, o_pstamp, sec, nanosec)
            f64_into(p_a, o_p, s.p_a)
            pub_pa(p_a)
            stamp_into(p_b, o_pstamp, sec, nanosec)
            f64_into(p_b, o_p, s.p_b)
            pub_pb(p_b)
            if pub_ps is not None:
                stamp_into(p_s, o_pstamp, sec, nanosec)
                f64_into(p_s, o_p, s.p_s)
                pub_ps(p_s)
            f64_into(q_a, o_q, s.q_a)
            pub_qa(q_a)
            f64_into(q_b, o_q, s.q_b)
            pub_qb(q_b)
            return True

        return publish

    def _hold_handles(self):
        """Context holding the publisher and subscription handles for the whole step loop.

        The loop calls the raw rclpy handles directly (no per-call ``with handle``); holding
        them here keeps ``destroy_node`` from freeing them while the loop runs.
        """
        stack = contextlib.ExitStack()
        for entity in (*self.publishers(), self.sub_command):
            stack.enter_context(entity.handle)
        return stack

    def publishers(self):
        """The node's output publishers (the optional ones only when they exist)."""
        return [pub for pub in (self.pub_joint, self.pub_pa, self.pub_pb, self.pub_ps,
                                self.pub_qa, self.pub_qb, self.pub_clock) if pub is not None]

    def _warn(self, key, text):
        now = time.monotonic()
        if now - self._last_warn.get(key, -math.inf) >= WARN_PERIOD:
            self._last_warn[key] = now
            self.get_logger().warning(text)

    # --- commands ---------------------------------------------------------------------

    def _take_commands(self, now_ns):
        """Take every queued command; return how many messages arrived (valid or not)."""
        take = self._take
        n = 0
        while True:
            taken = take(Float64, True)
            if taken is None:
                return n
            n += 1
            self._accept(_command_value(taken[0]), now_ns)

    def _accept(self, value, now_ns):
        if not math.isfinite(value):
            self.counts['ignored'] += 1
            self._warn('ignored', f'ignored non-finite valve command ({value!r}); '
                       f'{self.counts["ignored"]} ignored so far')
            return
        if value > 1.0 or value < -1.0:
            self.counts['clamped'] += 1
            if not self._clamping:
                self._clamping = True
                self.get_logger().warning(
                    f'valve command {value:g} out of range -1..1, clamped (no further warning '
                    f'until the command is back in range)')
            value = 1.0 if value > 0 else -1.0
        else:
            self._clamping = False
        self.counts['commands'] += 1
        self._command = value
        self._last_command_ns = now_ns
        if self._watchdog_active:
            self._watchdog_active = False
            self.get_logger().info('valve command received again: watchdog released')

    def _command_now(self, now_ns):
        """Command to apply from now on, with the watchdog (time base: ``now_ns``)."""
        if self._timeout_ns > 0:
            last = self._last_command_ns
            since = now_ns - (self._start_ns if last is None else last)
            if since > self._timeout_ns:
                if not self._watchdog_active:
                    self._watchdog_active = True
                    if last is not None or self._command != 0.0:
                        self.counts['watchdog'] += 1
                        self.get_logger().warning(
                            f'no valid valve command for {since * 1e-9:.3g} s (command_timeout):'
                            f' valve centred')
                self._command = 0.0
        return self._command

    # --- stepping ---------------------------------------------------------------------

    def start(self):
        self._thread.start()

    def stop(self):
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)

    def _between_steps(self):
        """Apply what the executor thread asked for (``_dirty``): parameters, reset, frames."""
        self._dirty = False
        if self._pending_params is not None:
            params, self._pending_params = self._pending_params, None
            self.plant.set_params(params)
        if self._reset_requested:
            self._reset_requested = False
            self.plant.reset()
            self.counts['resets'] += 1
            self.get_logger().info('reset: plant back to its initial state')
        if self._frames_changed:
            self._frames_changed = False
            self.frames = OutputFrames(self._frame_id, self._joint_name, self.pub_ps is not None)

    def _run(self):
        _set_timer_slack()
        if not self.simulated:
            set_fifo_priority(self._priority, self.get_logger())
        # Everything allocated so far (rclpy, numpy, numba, ...) is moved out of the collector's
        # reach: a full collection would otherwise stall a step for ~20 ms.
        gc.collect()
        gc.freeze()
        try:
            with self._hold_handles():
                if self.simulated:
                    self._run_simulated()
                else:
                    self._run_realtime()
        except Exception as exc:  # noqa: B902 - a shut-down context ends the loop
            if not self._stop.is_set() and rclpy.ok(context=self.context):
                self.failed = True
                self.get_logger().error(f'step loop failed: {exc!r}')
                raise
        finally:
            self.on_exit()

    def _run_realtime(self):
        clock = time.monotonic_ns
        sleep = time.sleep
        stop = self._stop.is_set
        take = self._take
        accept = self._accept
        command_now = self._command_now
        step = self.plant.step
        publish = self._publisher()
        stats = self.stats
        hist, period_hist = stats.hist, stats.period_hist
        steps = overruns = max_late = max_dev = 0
        epoch = self.get_clock().now().nanoseconds
        sec, nanosec = divmod(epoch, 1_000_000_000)
        t0 = clock() + STEP_NS
        self._start_ns = t0
        last = 0
        deadline = t0
        sample = self.plant.sample()
        try:
            while not stop():
                now = clock()
                if now < deadline:
                    remaining = deadline - now - self._spin_margin_ns
                    if remaining > 0:
                        sleep(remaining * 1e-9)
                        now = clock()
                    while now < deadline:
                        now = clock()
                late = now - deadline
                hist[late // 1000 if late < HIST_NS else HIST_US] += 1
                if late > max_late:
                    max_late = late
                if last:
                    dev = now - last - STEP_NS
                    if dev < 0:
                        dev = -dev
                    period_hist[dev // 1000 if dev < HIST_NS else HIST_US] += 1
                    if dev > max_dev:
                        max_dev = dev
                else:
                    stats.first_ns = now
                last = now
                steps += 1
                if late > STEP_NS:
                    overruns += 1
                    self._warn('overrun', f'step loop {late * 1e-6:.1f} ms behind schedule, '
                               f'catching up ({overruns} overruns so far)')
                if not publish(sample, sec, nanosec):
                    self._bad_output()
                taken = take(Float64, True)
                while taken is not None:
                    accept(_command_value(taken[0]), now)
                    taken = take(Float64, True)
                u = command_now(now)
                if self._dirty:
                    self._between_steps()
                    publish = self._publisher()
                sample = step(u)
                deadline += STEP_NS
                nanosec += STEP_NS
                if nanosec >= 1_000_000_000:
                    nanosec -= 1_000_000_000
                    sec += 1
        finally:
            stats.steps, stats.overruns = steps, overruns
            stats.max_late_ns, stats.max_period_dev_ns = max_late, max_dev
            stats.last_ns = last or None

    def _bad_output(self):
        self.get_logger().error('model produced a non-finite output: not published, '
                                'plant reset')
        self.plant.reset()

    def _publish_clock(self, t_ns):
        self.frames.set_clock(t_ns // 1_000_000_000, t_ns % 1_000_000_000)
        self.pub_clock.handle.publish_raw(self.frames.clock)

    def _run_simulated(self):
        clock = time.monotonic_ns
        sleep = time.sleep
        stop = self._stop.is_set
        command_now = self._command_now
        step = self.plant.step
        publish = self._publisher()
        stats = self.stats
        period_hist = stats.period_hist
        n_sync = self.sync_steps
        steps = max_dev = 0
        sample = self.plant.sample()
        self._start_ns = 0
        self._publish_clock(0)
        if not self._sync(0, first=True):
            return
        k = 0
        sec = nanosec = 0
        wall0, k0 = clock(), 0
        last = 0
        try:
            while not stop():
                t_ns = k * STEP_NS
                if k % n_sync == 0:
                    if k > 0 and not self._sync(t_ns, first=False):
                        break
                    # the next sync point's /clock goes out now: its answers are computed while
                    # this interval is stepped and published
                    self._publish_clock(t_ns + n_sync * STEP_NS)
                if self._rebase:
                    self._rebase = False
                    wall0, k0 = clock(), k
                if self._rtf > 0.0:
                    target = wall0 + int((k - k0) * STEP_NS / self._rtf)
                    now = clock()
                    if now < target:
                        sleep((target - now) * 1e-9)
                now = clock()
                if last:
                    dev = now - last - STEP_NS
                    if dev < 0:
                        dev = -dev
                    period_hist[dev // 1000 if dev < HIST_NS else HIST_US] += 1
                    if dev > max_dev:
                        max_dev = dev
                else:
                    stats.first_ns = now
                last = now
                steps += 1
                if not publish(sample, sec, nanosec):
                    self._bad_output()
                u = command_now(t_ns)
                if self._dirty:
                    self._between_steps()
                    publish = self._publisher()
                sample = step(u)
                k += 1
                nanosec += STEP_NS
                if nanosec >= 1_000_000_000:
                    nanosec -= 1_000_000_000
                    sec += 1
        finally:
            stats.steps, stats.max_period_dev_ns, stats.last_ns = steps, max_dev, last or None
            stats.hist[0] += steps

    def _sync(self, t_ns, first):
        """Lockstep at sync time ``t_ns``; False when the node is stopping."""
        sub = self.sub_command
        stop = self._stop.is_set
        answered = 0
        deadline = time.monotonic() + self._sync_timeout
        held = False
        while not stop():
            taken = self._take_commands(t_ns)
            answered += taken
            matched = sub.get_publisher_count()
            if matched >= self._sync_min and answered >= matched:
                if held:
                    self.get_logger().info(
                        f'{matched} valve_command publisher(s): simulated time runs from '
                        f'{t_ns * 1e-9:.3f} s')
                return True
            if matched < self._sync_min or first:
                if not held:
                    held = True
                    self.get_logger().info(
                        f'simulated time held at {t_ns * 1e-9:.3f} s: waiting for '
                        f'{max(self._sync_min, 1) if first else self._sync_min} valve_command '
                        f'publisher(s) to answer /clock ({matched} matched)')
                deadline = time.monotonic() + self._sync_timeout
            elif time.monotonic() > deadline:
                self.counts['sync_timeouts'] += 1
                self._warn('sync', f'sync at {t_ns * 1e-9:.3f} s: {matched - answered} of '
                           f'{matched} valve_command publisher(s) did not answer /clock within '
                           f'{self._sync_timeout:g} s (determinism lost; '
                           f'{self.counts["sync_timeouts"]} timeouts so far)')
                return True
            if self._waiter.wait(min(0.05, max(deadline - time.monotonic(), 1e-4))) and \
                    self.sub_command.get_publisher_count() == matched and not taken:
                time.sleep(1e-4)  # never spin on a wait set that reports ready with nothing
        return False

    def statistics(self) -> dict:
        out = self.stats.summary()
        out.update(self.counts)
        out['clock_mode'] = 'simulated' if self.simulated else 'realtime'
        out['simulated_time_s'] = self.stats.steps * STEP
        if self.simulated and out['wall_time_s'] > 0:
            out['real_time_factor'] = out['simulated_time_s'] / out['wall_time_s']
        return out

    def log_statistics(self):
        s = self.statistics()
        text = (f'{s["steps"]} steps in {s["wall_time_s"]:.3f} s wall '
                f'({s["steps_per_s"]:.1f} steps/s); ')
        if self.simulated:
            text += (f'real-time factor {s.get("real_time_factor", 0.0):.1f}, '
                     f'{s["sync_timeouts"]} sync timeouts; ')
        else:
            text += (f'lateness p50 {s["lateness_p50_us"]:.0f} us, p99 '
                     f'{s["lateness_p99_us"]:.0f} us, max {s["lateness_max_us"]:.0f} us, '
                     f'{s["overruns"]} overruns; ')
        text += (f'commands {s["commands"]} accepted, {s["ignored"]} ignored, '
                 f'{s["clamped"]} clamped, watchdog {s["watchdog"]}x')
        self.get_logger().info('statistics: ' + text)
        if self.stats_file:
            with open(self.stats_file, 'w') as f:
                json.dump(s, f, indent=2)


def main(args=None):
    """Run the plant until SIGINT/SIGTERM; exit status 0, or 2 for bad parameters.

    The executor spins in its own thread and wakes only for service and parameter requests;
    the main thread sleeps on an event set by the signal handlers (or by a failing step loop),
    so no thread but the stepping thread runs Python periodically (a thread preempted while
    holding the GIL would stall the step loop).
    """
    stop = init_with_stop_event(args)
    sys.setswitchinterval(1e-4)
    status = 0
    node = None
    executor = None
    spinner = None
    try:
        node = PlantNode()
        node.on_exit = stop.set
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        spinner = threading.Thread(target=_spin, args=(executor, stop), name='executor',
                                   daemon=True)
        spinner.start()
        node.start()
        stop.wait()
        if not node._thread.is_alive() and node.failed:
            status = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except UserError as exc:
        rclpy.logging.get_logger('plant').error(str(exc))
        status = 2
    finally:
        if node is not None:
            node.stop()
            node.log_statistics()
            flush_publishers(node.publishers(), warn=node.get_logger().warning)
            if executor is not None:
                executor.shutdown()
            if spinner is not None:
                spinner.join(timeout=5.0)
            node.destroy_node()
        rclpy.try_shutdown()
    return status


def _spin(executor, stop):
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        stop.set()


if __name__ == '__main__':
    raise SystemExit(main())
