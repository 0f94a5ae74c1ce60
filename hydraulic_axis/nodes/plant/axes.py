# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The axes of the plant node: their parameters and their topics (``axes`` parameter).

Without ``axes`` (the default) the node is one axis in its own namespace: the node's model
parameters are the axis's, its topics those of :mod:`hydraulic_axis.nodes.plant`. With
``axes: [boom, stick, ...]`` the node steps every listed axis in its one stepping thread on
one power unit (:class:`~hydraulic_axis.model.multi_axis.MultiAxisPlant`):

- the node's ``supply.*`` and ``fluid.*`` parameters are the power unit's;
- axis ``a`` takes its model from ``a.preset`` or ``a.params_file`` (default: the node's model
  parameters), and every model parameter but ``supply.*`` is a parameter ``a.<name>`` of the
  node, declared with that default (settable at run time like the node's own);
- ``a.namespace`` (default ``a``, relative to the node's namespace), ``a.joint_name`` (default
  ``a``), ``a.frame_id``, ``a.pressure_a_frame_id``, ``a.pressure_b_frame_id`` (default
  ``a/cylinder``, ``a/port_a``, ``a/port_b``) and ``a.controller`` (a controller composed for
  this axis) are the axis's counterparts of the node's parameters of those names;
- every axis has the topics of one plant in its namespace (``boom/joint_states``,
  ``boom/valve_command``, ...) except ``supply_pressure``: the unit's pressure and flows are
  published once, in the node's namespace (:class:`SupplyOutputs`).
"""

import dataclasses
import math
import time
from typing import NamedTuple, Optional

from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Float64

from hydraulic_axis.errors import UserError
from hydraulic_axis.model import PARAM_SPECS, ParamError, Params
from hydraulic_axis.model.params import load_preset, params_from_ros_yaml
from hydraulic_axis.nodes.plant.commands import CommandInput
from hydraulic_axis.nodes.plant.frames import (_Cdr, _F64, _STAMP, _unsent, OutputFrames,
                                               OutputPublishers, step_publisher)
from hydraulic_axis.nodes.plant.tap import tapped
from hydraulic_axis.ros.interface import (COMMAND_QOS, FLOW_A, FLOW_B, JOINT_STATES, PRESSURE_A,
                                          PRESSURE_B, PRESSURE_FRAMES, SENSOR_TOPICS,
                                          SUPPLY_FLOWS, SUPPLY_PRESSURE, VALVE_COMMAND,
                                          VALVE_STATE)
from hydraulic_axis.ros.parameters import declare, NodeParam
from hydraulic_axis.ros.util import Throttled

#: the model parameters every axis has as ``<axis>.<name>`` (the supply is the node's)
AXIS_MODEL_SPECS = tuple(spec for spec in PARAM_SPECS if not spec.name.startswith('supply.'))
AXIS_MODEL_NAMES = frozenset(spec.name for spec in AXIS_MODEL_SPECS)
#: the node's model parameters that are the power unit's (the others are the axes' defaults)
UNIT_PREFIXES = ('supply.', 'fluid.')
#: the node parameters that an axis has its own of (with axes, the node's are not used)
PER_AXIS = ('joint_name', 'frame_id', 'pressure_a_frame_id', 'pressure_b_frame_id',
            'controller')


def axis_parameters(name):
    """The per-axis parameters of axis ``name`` (``name.namespace`` ...), with its defaults."""
    return (
        NodeParam(f'{name}.namespace', str, name, read_only=True, description=(
            "namespace of the axis's topics (relative: inside the node's namespace)")),
        NodeParam(f'{name}.joint_name', str, name, read_only=True, description=(
            "JointState joint name of the axis's piston")),
        NodeParam(f'{name}.preset', str, '', read_only=True, description=(
            "the axis's model: a preset of config/ (\"\": params_file, or the node's model "
            'parameters)')),
        NodeParam(f'{name}.params_file', str, '', read_only=True, description=(
            "the axis's model: a ROS params file of the plant (\"\": preset, or the node's "
            'model parameters)')),
        NodeParam(f'{name}.frame_id', str, f'{name}/cylinder', read_only=True, description=(
            "header.frame_id of the axis's joint_states and valve_state")),
        NodeParam(f'{name}.pressure_a_frame_id', str, f'{name}/{PRESSURE_FRAMES[PRESSURE_A]}',
                  read_only=True, description="header.frame_id of the axis's pressure_a"),
        NodeParam(f'{name}.pressure_b_frame_id', str, f'{name}/{PRESSURE_FRAMES[PRESSURE_B]}',
                  read_only=True, description="header.frame_id of the axis's pressure_b"),
        NodeParam(f'{name}.controller', str, '', read_only=True, description=(
            'a controller node composed for this axis, in its namespace (as the "controller" '
            'of a node with one axis)')),
    )


class AxisConfig(NamedTuple):
    """One axis as the node's parameters give it."""

    name: str            # '' for the node's one axis (no ``axes``)
    namespace: str       # '' : the node's
    joint_name: str
    frame_id: str
    pressure_frames: dict
    controller: str
    params: Params
    flat: dict           # the axis's model parameters by name (without prefix)


def is_token(name):
    """A ROS name token: a letter, then letters, digits and underscores."""
    return (isinstance(name, str) and name[:1].isalpha() and name.isascii()
            and name.replace('_', 'a').isalnum())


def _axis_base(name, preset, params_file, unit):
    """The parameter set axis ``name`` starts from: its preset, its params file, or ``unit``."""
    if preset and params_file:
        raise UserError(f'parameters {name}.preset and {name}.params_file: give one of them')
    try:
        if preset:
            return load_preset(preset)
        if params_file:
            from hydraulic_axis import yamlutil
            from hydraulic_axis.nodes.plant.parameters import NODE_PARAMETERS

            try:
                with open(params_file, encoding='utf-8') as f:
                    data = yamlutil.safe_load(f)
            except OSError as exc:
                raise ParamError(f'cannot read it ({exc.strerror})') from None
            except yamlutil.YAMLError as exc:
                raise ParamError(f'not valid YAML ({str(exc).splitlines()[0]})') from None
            node_names = {spec.name for spec in NODE_PARAMETERS}
            flat = {key: value for key, value in params_from_ros_yaml(data, params_file).items()
                    if key not in node_names}
            return Params.from_flat(flat)
    except ParamError as exc:
        what = f'preset {preset!r}' if preset else f'params_file {params_file}'
        raise UserError(f'parameter {name}.{"preset" if preset else "params_file"}: {what}: '
                        f'{exc}') from None
    return unit


def configure_axes(node, names, unit: Params):
    """Declare the parameters of the axes ``names`` on ``node``; their :class:`AxisConfig`.

    ``unit``: the node's model parameters (the power unit, and the default of every axis).
    A mistake is a UserError naming the parameter.
    """
    for name in names:
        if not is_token(name):
            raise UserError(f'parameter axes: {name!r} is not a ROS name token (a letter, then '
                            f'letters, digits, _)')
    twice = _twice(names)
    if twice is not None:
        raise UserError(f'parameter axes: {twice!r} is listed twice')
    configs = []
    for name in names:
        own = declare(node, axis_parameters(name))
        base = _axis_base(name, own[f'{name}.preset'], own[f'{name}.params_file'], unit)
        base_flat = base.to_flat()
        specs = [dataclasses.replace(spec, name=f'{name}.{spec.name}',
                                     default=base_flat[spec.name]) for spec in AXIS_MODEL_SPECS]
        values = declare(node, specs)
        flat = {spec.name: values[f'{name}.{spec.name}'] for spec in AXIS_MODEL_SPECS}
        try:
            params = Params.from_flat(flat, base=base)
        except ParamError as exc:
            raise UserError(f'parameters {name}.*: {exc}') from None
        namespace = own[f'{name}.namespace'].strip()
        if not namespace or namespace.endswith('/') or '//' in namespace or not all(
                is_token(part) for part in namespace.lstrip('/').split('/')):
            raise UserError(f'parameter {name}.namespace: expected a namespace (name tokens '
                            f'joined by /), got {namespace!r}')
        configs.append(AxisConfig(
            name, namespace, own[f'{name}.joint_name'], own[f'{name}.frame_id'],
            {PRESSURE_A: own[f'{name}.pressure_a_frame_id'],
             PRESSURE_B: own[f'{name}.pressure_b_frame_id']},
            own[f'{name}.controller'], params, flat))
    joint = _twice([c.joint_name for c in configs])
    if joint is not None:
        raise UserError(f'parameters <axis>.joint_name: {joint!r} is the joint of two axes '
                        f'(one JointState of several axes needs distinct names)')
    space = _twice([c.namespace for c in configs])
    if space is not None:
        raise UserError(f'parameters <axis>.namespace: {space!r} is the namespace of two axes')
    return configs


def _twice(values):
    """The first value that stands twice in ``values``, or None."""
    seen = set()
    for value in values:
        if value in seen:
            return value
        seen.add(value)
    return None


class Axis(CommandInput):
    """One axis of the plant node: its publishers, its ``valve_command`` input, its counts.

    ``key``: the prefix of its topics relative to the node (``''`` or ``'boom/'``), which
    also prefixes its entries in the node's output tap and quiet set.
    """

    def __init__(self, node, index, config: AxisConfig, qos, pump_topic, command_group):
        self.node = node
        self.index = index
        self.config = config
        self.name = config.name
        self.key = f'{config.namespace}/' if config.namespace else ''
        self.label = f'axis {config.name}: ' if config.name else ''
        self._joint_name = config.joint_name
        self._frame_id = config.frame_id
        self._pressure_frames = dict(config.pressure_frames)
        create = node.create_publisher
        key = self.key
        self.pub_joint = create(JointState, key + JOINT_STATES, qos)
        self.pub_pa = create(FluidPressure, key + PRESSURE_A, qos)
        self.pub_pb = create(FluidPressure, key + PRESSURE_B, qos)
        self.pub_qa = create(Float64, key + FLOW_A, qos)
        self.pub_qb = create(Float64, key + FLOW_B, qos)
        self.pub_valve = create(JointState, key + VALVE_STATE, qos)
        self.pub_sensed = None
        if config.params.sensor.model != 'none':
            self.pub_sensed = tuple(create(FluidPressure, key + name, qos)
                                    for name in SENSOR_TOPICS)
        # the one axis of a pump-fed node has the supply pressure (several: SupplyOutputs)
        self.pub_ps = create(FluidPressure, SUPPLY_PRESSURE, qos) if pump_topic else None
        # the input is made by listen(): in real time with sync_min_subscribers, only once every
        # output is subscribed (PlantNode._await_subscribers)
        self.command_topic = node.resolve_topic_name(key + VALVE_COMMAND)
        self._command_group = command_group
        self.sub_command = None
        self._take = _nothing
        self.counts = dict(commands=0, ignored=0, clamped=0, watchdog=0)
        self._command = 0.0
        self._last_command_ns = None
        self._clamping = False
        self._watchdog_active = False
        self.valve_last = [None, 0, 0.0]
        self.cavitating = 0          # steps with a chamber void (the step loops count them)
        self.composed = None         # ComposedController of this axis
        self._warn_ignored = Throttled(node.get_logger())
        self.make_frames()

    def listen(self):
        """Subscribe to the axis's ``valve_command`` (not for an axis with a composed
        controller: that is its only command source)."""
        if self.composed is None and self.sub_command is None:
            self.sub_command = self.node.create_subscription(
                Float64, self.command_topic, lambda msg: None, COMMAND_QOS,
                callback_group=self._command_group)
            self._take = self.sub_command.handle.take_message

    # what CommandInput and ComposedController read of the node
    def get_logger(self):
        return self.node.get_logger()

    @property
    def _timeout_ns(self):
        return self.node._timeout_ns

    @property
    def _start_ns(self):
        return self.node._start_ns

    @property
    def params(self):
        return self.node.model.plants[self.index].params

    def make_frames(self):
        node = self.node
        frames = dict(self._pressure_frames)
        frames.update({name: node._pressure_frames[name] for name in node._pressure_frames
                       if name not in frames})
        self.frames = OutputFrames(self._frame_id, self._joint_name, self.pub_ps is not None,
                                   frames, node._atmospheric_pressure,
                                   self.pub_sensed is not None)

    def outputs(self):
        """(key, publisher) of every output of the axis."""
        pubs = (self.pub_joint, self.pub_pa, self.pub_pb, self.pub_ps, self.pub_qa, self.pub_qb,
                self.pub_valve, *(self.pub_sensed or ()))
        return [(self._key_of(pub), pub) for pub in pubs if pub is not None]

    def _key_of(self, pub):
        relative = pub.topic_name.rsplit('/', 1)[-1]
        return relative if pub is self.pub_ps else self.key + relative

    def publisher(self, counts, tap, quiet):
        """The axis's ``publish(sample, sec, nanosec) -> bool`` (frames.step_publisher)."""
        pubs = OutputPublishers(joint_states=self.pub_joint, pressure_a=self.pub_pa,
                                pressure_b=self.pub_pb, flow_a=self.pub_qa, flow_b=self.pub_qb,
                                supply=self.pub_ps, valve_state=self.pub_valve,
                                sensed=self.pub_sensed)
        return step_publisher(self.frames, pubs, counts, self.valve_last,
                              spool_jumps(self.params), tap, quiet, prefix=self.key)


class AllJoints:
    """Every axis's joint in one ``joint_states`` (sensor_msgs/JointState, N names), in the
    node's namespace: what ros2_control's JointStateTopicSystem reads (it takes the newest
    message of its one state topic as the state of every joint named in it, so N messages of
    one joint each would leave all but the last axis's joint stale)."""

    def __init__(self, node, qos, axes, frame_id):
        self.pub = node.create_publisher(JointState, JOINT_STATES, qos)
        n = len(axes)
        cdr = _Cdr()
        self._stamp = cdr.header(frame_id)
        cdr.u32(n)
        for axis in axes:
            cdr.string(axis._joint_name)
        self._offsets = []
        for _ in range(3):   # position, velocity, effort
            cdr.u32(n)
            self._offsets.append([cdr.f64(0.0) for _ in range(n)])
        self.buf = cdr.buf

    def outputs(self):
        return [(JOINT_STATES, self.pub)]

    def publisher(self, tap, quiet):
        """``publish(samples, sec, nanosec)``: the joints of one step."""
        taps = tap.topics if tap is not None else {}
        now = [0, 0]
        fn = _unsent if JOINT_STATES in quiet else self.pub.handle.publish_raw
        if JOINT_STATES in taps:
            fn = tapped(fn, taps[JOINT_STATES], now)
        buf, o_stamp = self.buf, self._stamp
        rows = list(zip(*self._offsets))   # per axis: (position, velocity, effort) offsets
        stamp_into, f64_into = _STAMP.pack_into, _F64.pack_into
        time_ns = time.time_ns

        def publish(samples, sec, nanosec):
            now[0] = sec * 1_000_000_000 + nanosec
            now[1] = time_ns()
            stamp_into(buf, o_stamp, sec, nanosec)
            for (o_x, o_v, o_f), s in zip(rows, samples):
                f64_into(buf, o_x, s.x)
                f64_into(buf, o_v, s.v)
                f64_into(buf, o_f, s.force)
            fn(buf)

        return publish


class SupplyOutputs:
    """The power unit's topics of a node with several axes on a pump, in the node's namespace:
    ``supply_pressure`` (FluidPressure, absolute) and the unit's mean flows over the step
    (std_msgs/Float64 [m^3/s]): ``pump_flow`` (delivered), ``relief_flow`` (passed by the
    relief valve), ``centre_flow`` (passed to tank by tandem valve centres), ``supply_flow``
    (taken by the axes' P edges)."""

    def __init__(self, node, qos, frame_id, atmospheric_pressure):
        create = node.create_publisher
        self.pub_ps = create(FluidPressure, SUPPLY_PRESSURE, qos)
        self.pub_flows = tuple(create(Float64, name, qos) for name in SUPPLY_FLOWS)
        self.frame_id = frame_id
        self.atmospheric_pressure = atmospheric_pressure
        pressure = _Cdr()
        self._stamp = pressure.header(frame_id)
        self._value = pressure.f64(0.0)
        pressure.f64(0.0)
        self.pressure = pressure.buf
        flow = _Cdr()
        self._flow_value = flow.f64(0.0)
        self.flows = tuple(bytearray(flow.buf) for _ in SUPPLY_FLOWS)

    def outputs(self):
        return [(SUPPLY_PRESSURE, self.pub_ps),
                *((name, pub) for name, pub in zip(SUPPLY_FLOWS, self.pub_flows))]

    def publisher(self, model, counts, tap, quiet):
        """``publish(sec, nanosec) -> bool``: the unit's outputs now (model.supply_sample)."""
        taps = tap.topics if tap is not None else {}
        now = [0, 0]

        def raw(name, pub):
            fn = pub.handle.publish_raw
            if name in quiet:
                fn = _unsent
            return tapped(fn, taps[name], now) if name in taps else fn

        pub_ps = raw(SUPPLY_PRESSURE, self.pub_ps)
        pub_flows = tuple(raw(name, pub) for name, pub in zip(SUPPLY_FLOWS, self.pub_flows))
        buf, o_stamp, o_value = self.pressure, self._stamp, self._value
        flows, o_flow = self.flows, self._flow_value
        atm = self.atmospheric_pressure
        sample = model.supply_sample
        stamp_into, f64_into = _STAMP.pack_into, _F64.pack_into
        isfinite = math.isfinite
        time_ns = time.time_ns

        def publish(sec, nanosec):
            s = sample()
            if not isfinite(s.p_s + s.q_pump + s.q_relief + s.q_centre + s.q_drawn):
                counts['bad_outputs'] += 1
                return False
            now[0] = sec * 1_000_000_000 + nanosec
            now[1] = time_ns()
            stamp_into(buf, o_stamp, sec, nanosec)
            f64_into(buf, o_value, s.p_s + atm)
            pub_ps(buf)
            for flow_buf, fn, q in zip(flows, pub_flows, (s.q_pump, s.q_relief, s.q_centre,
                                                          s.q_drawn)):
                f64_into(flow_buf, o_flow, q)
                fn(flow_buf)
            return True

        return publish


def spool_jumps(params):
    """True when the spool jumps to the command at the step boundary (ideal switching)."""
    model = getattr(params.valve, 'model', None)
    return model == 'ideal' if model is not None else params.valve.time_constant <= 0.0


def unit_change(name: str) -> Optional[str]:
    """With axes: why the node's model parameter ``name`` cannot change at run time (None:
    it is the power unit's and can)."""
    if name.startswith(UNIT_PREFIXES):
        return None
    return (f'{name}: with axes, the model parameters of the node other than supply.* and '
            f'fluid.* are only the defaults of the axes at start; set <axis>.{name} instead')


def _nothing(msg_type, raw):
    """The command take of an axis that does not listen on ``valve_command``."""
    return None
