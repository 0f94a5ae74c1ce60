# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Output frames of the plant node: pre-serialized CDR messages and the raw publish path.

The outputs are published as CDR bytes built once (:class:`OutputFrames`) with only the stamp
and the values overwritten in place, through the publishers' raw handles
(:func:`step_publisher`); commands are read from their raw CDR bytes (:func:`command_value`).
"""

import dataclasses
import math
import struct
import time
from typing import Any, Optional

from builtin_interfaces.msg import Time
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Float64, Header

from hydraulic_axis.nodes.plant.tap import tapped
from hydraulic_axis.ros.interface import (CLOCK, FLOW_A, FLOW_B, JOINT_STATES, PRESSURE_A,
                                          PRESSURE_A_SENSOR, PRESSURE_B, PRESSURE_B_SENSOR,
                                          PRESSURE_TOPICS, SENSOR_TOPICS, SUPPLY_PRESSURE,
                                          VALVE_STATE, VALVE_STATE_NAMES)

_STAMP = struct.Struct('<iI')            # builtin_interfaces/Time
_STAMP_BE = struct.Struct('>iI')
_F64 = struct.Struct('<d')
_F64_BE = struct.Struct('>d')
_JOINT = struct.Struct('<dI4xdI4xd')     # position[0], len(velocity), velocity[0], ...
_VALVE = struct.Struct('<dd')            # valve_state position: [command u, spool y]


def command_value(data):
    """The value of a serialized std_msgs/Float64 (NaN when it is not one)."""
    if len(data) < 12:
        return math.nan
    return (_F64 if data[1] & 1 else _F64_BE).unpack_from(data, 4)[0]


def clock_value(data):
    """The time of a serialized rosgraph_msgs/Clock [ns] (-1 when it is not one)."""
    if len(data) < 12:
        return -1
    sec, nanosec = (_STAMP if data[1] & 1 else _STAMP_BE).unpack_from(data, 4)
    return sec * 1_000_000_000 + nanosec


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

    rclpy's conversion of a Python message at every publish costs several times what building
    the CDR bytes once (``JointState``, ``FluidPressure``, ``Float64``, ``Clock``) and
    overwriting only the stamp and the values each step costs (figures: doc/ros.md, "Where the
    time goes"). The layout is checked once against
    ``rclpy.serialization.deserialize_message`` with distinct values in every patched field, so
    a middleware with another serialization is refused at start-up instead of publishing bad
    data. Padding bytes are zero, so two runs publish identical bytes.
    """

    def __init__(self, frame_id, joint_name, pump, pressure_frames=None,
                 atmospheric_pressure=0.0, sensor=False):
        # pressure_frames: {'pressure_a': frame id, 'pressure_b': ..., 'supply_pressure': ...}
        # (default: frame_id for each); atmospheric_pressure [Pa] is added to the model's
        # gauge pressures by step_publisher (FluidPressure carries absolute pressure)
        self.pressure_frames = {name: frame_id for name in PRESSURE_TOPICS}
        self.pressure_frames.update(pressure_frames or {})
        self.atmospheric_pressure = float(atmospheric_pressure)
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
        self._pressure_offsets = {}
        bufs = []
        for name in PRESSURE_TOPICS:
            pressure = _Cdr()
            stamp = pressure.header(self.pressure_frames[name])
            value = pressure.f64(0.0)
            pressure.f64(0.0)
            self._pressure_offsets[name] = (stamp, value)
            bufs.append(pressure.buf)
        self.p_a, self.p_b = bufs[0], bufs[1]
        self.p_s = bufs[2] if pump else None
        self.sensed = {}
        for name, located in SENSOR_TOPICS.items() if sensor else ():
            pressure = _Cdr()
            stamp = pressure.header(self.pressure_frames[located])
            value = pressure.f64(0.0)
            pressure.f64(0.0)
            self._pressure_offsets[name] = (stamp, value)
            self.sensed[name] = pressure.buf
        flow = _Cdr()
        self.flow_value = flow.f64(0.0)
        self.q_a, self.q_b = flow.buf, bytearray(flow.buf)
        clock = _Cdr()
        self.clock_stamp = clock.i32(0)
        clock.u32(0)
        self.clock = clock.buf
        valve = _Cdr()
        self.valve_stamp = valve.header(frame_id)
        valve.u32(len(VALVE_STATE_NAMES))
        for name in VALVE_STATE_NAMES:
            valve.string(name)
        valve.u32(2)
        self.valve_values = valve.f64(0.0)
        valve.f64(0.0)
        valve.u32(0)                     # velocity: empty
        valve.u32(0)                     # effort: empty
        self.valve = valve.buf
        self._check(frame_id, joint_name)

    def set_joint(self, sec, nanosec, x, v, force):
        _STAMP.pack_into(self.joint, self.joint_stamp, sec, nanosec)
        _JOINT.pack_into(self.joint, self.joint_values, x, 1, v, 1, force)

    def set_pressure(self, name, sec, nanosec, p):
        """Stamp and value (as published, absolute [Pa]) of pressure topic ``name``."""
        buf = {PRESSURE_A: self.p_a, PRESSURE_B: self.p_b, SUPPLY_PRESSURE: self.p_s,
               **self.sensed}[name]
        stamp, value = self._pressure_offsets[name]
        _STAMP.pack_into(buf, stamp, sec, nanosec)
        _F64.pack_into(buf, value, p)

    def set_flow(self, buf, q):
        _F64.pack_into(buf, self.flow_value, q)

    def set_clock(self, sec, nanosec):
        _STAMP.pack_into(self.clock, self.clock_stamp, sec, nanosec)

    def set_valve(self, sec, nanosec, u, spool):
        _STAMP.pack_into(self.valve, self.valve_stamp, sec, nanosec)
        _VALVE.pack_into(self.valve, self.valve_values, u, spool)

    def messages(self) -> dict:
        """The current frames deserialized (name -> message); for checks and tests."""
        from rclpy.serialization import deserialize_message

        out = {JOINT_STATES: deserialize_message(bytes(self.joint), JointState),
               PRESSURE_A: deserialize_message(bytes(self.p_a), FluidPressure),
               PRESSURE_B: deserialize_message(bytes(self.p_b), FluidPressure),
               FLOW_A: deserialize_message(bytes(self.q_a), Float64),
               FLOW_B: deserialize_message(bytes(self.q_b), Float64),
               CLOCK: deserialize_message(bytes(self.clock), Clock),
               VALVE_STATE: deserialize_message(bytes(self.valve), JointState)}
        if self.p_s is not None:
            out[SUPPLY_PRESSURE] = deserialize_message(bytes(self.p_s), FluidPressure)
        for name, buf in self.sensed.items():
            out[name] = deserialize_message(bytes(buf), FluidPressure)
        return out

    def _check(self, frame_id, joint_name):
        sec, nanosec = 1_234_567_890, 987_654_321
        self.set_joint(sec, nanosec, 0.125, -2.5, 1e4)
        for name, buf, p in ((PRESSURE_A, self.p_a, 2.1e7), (PRESSURE_B, self.p_b, 3.5e6),
                             (SUPPLY_PRESSURE, self.p_s, 2.0e7),
                             (PRESSURE_A_SENSOR, self.sensed.get(PRESSURE_A_SENSOR), 1.5e7),
                             (PRESSURE_B_SENSOR, self.sensed.get(PRESSURE_B_SENSOR), 2.5e6)):
            if buf is not None:
                self.set_pressure(name, sec, nanosec, p)
        self.set_flow(self.q_a, -3.5e-4)
        self.set_flow(self.q_b, 7.5e-5)
        self.set_clock(sec, nanosec)
        self.set_valve(sec, nanosec, -0.75, 0.375)
        stamp = Time(sec=sec, nanosec=nanosec)
        header = Header(stamp=stamp, frame_id=frame_id)

        def located(name):
            return Header(stamp=stamp, frame_id=self.pressure_frames[name])
        expected = {
            JOINT_STATES: JointState(header=header, name=[joint_name], position=[0.125],
                                     velocity=[-2.5], effort=[1e4]),
            PRESSURE_A: FluidPressure(header=located(PRESSURE_A), fluid_pressure=2.1e7),
            PRESSURE_B: FluidPressure(header=located(PRESSURE_B), fluid_pressure=3.5e6),
            FLOW_A: Float64(data=-3.5e-4), FLOW_B: Float64(data=7.5e-5),
            CLOCK: Clock(clock=stamp),
            VALVE_STATE: JointState(header=header, name=list(VALVE_STATE_NAMES),
                                    position=[-0.75, 0.375])}
        if self.p_s is not None:
            expected[SUPPLY_PRESSURE] = FluidPressure(header=located(SUPPLY_PRESSURE),
                                                      fluid_pressure=2.0e7)
        for name, p in ((PRESSURE_A_SENSOR, 1.5e7), (PRESSURE_B_SENSOR, 2.5e6)):
            if name in self.sensed:
                expected[name] = FluidPressure(header=located(SENSOR_TOPICS[name]),
                                               fluid_pressure=p)
        got = self.messages()
        for name, msg in expected.items():
            if got[name] != msg:
                raise RuntimeError(f"serialized {name} does not match the middleware's "
                                   f'layout: {got[name]!r} != {msg!r}')
        self.set_joint(0, 0, 0.0, 0.0, 0.0)
        for name, buf in ((PRESSURE_A, self.p_a), (PRESSURE_B, self.p_b),
                          (SUPPLY_PRESSURE, self.p_s), *self.sensed.items()):
            if buf is not None:
                self.set_pressure(name, 0, 0, self.atmospheric_pressure)
        self.set_flow(self.q_a, 0.0)
        self.set_flow(self.q_b, 0.0)
        self.set_clock(0, 0)
        self.set_valve(0, 0, 0.0, 0.0)


def _unsent(buf):
    """The publish of an output without subscribers: nothing to hand to the middleware."""


@dataclasses.dataclass(frozen=True)
class OutputPublishers:
    """The publishers of one step's outputs (rclpy publishers; the optional ones None when the
    output is off): ``supply`` without a pump, ``valve_state`` and ``sensed`` (the
    pressure_a_sensor and pressure_b_sensor publishers) when not published."""

    joint_states: Any
    pressure_a: Any
    pressure_b: Any
    flow_a: Any
    flow_b: Any
    supply: Any = None
    valve_state: Any = None
    sensed: Optional[tuple] = None


def step_publisher(frames, pubs: OutputPublishers, counts, valve_last=None, spool_jumps=False,
                   tap=None, quiet=(), prefix=''):
    """``publish(sample, sec, nanosec) -> bool``: all outputs of one step, raw CDR.

    ``frames`` is the :class:`OutputFrames`, ``pubs`` the :class:`OutputPublishers`,
    ``counts['bad_outputs']`` counts refused steps. Returns False (nothing published) for a
    non-finite output. Call it only while the publisher handles are held
    (``PlantNode._hold_handles``).

    ``pubs.valve_state`` publishes ``valve_state`` of the step that ended at the sample: stamped
    with the time t_k at which that step's command was applied (the previous sample's stamp), with
    the command ``sample.u`` applied over [t_k, t_k + 1 ms) and the spool opening at t_k: the
    previous sample's ``spool``, or with ``spool_jumps`` (ideal switching, the spool jumps to the
    command at t_k) the command itself, as in the offline trace. ``valve_last`` ([sec, nanosec,
    spool] of the previous sample, sec None before the first) carries that over to a publisher made
    anew; the first sample after start publishes none.

    ``pubs.sensed`` (pressure_a_sensor, pressure_b_sensor publishers, with frames built with
    ``sensor=True``) publishes the transducer readings ``sample.p_a_sensor`` /
    ``p_b_sensor`` (absolute, like pressure_a / pressure_b), same stamp.

    ``tap`` (:class:`hydraulic_axis.nodes.plant.tap.OutputTap`) receives every message after it
    was published, with the step's stamp as log time, for a recorder in the same process.
    ``quiet``: output topics (relative names) without a subscriber, not handed to the
    middleware (their tap still gets them). ``prefix``: of the names in ``tap`` and ``quiet``
    (an axis's namespace and ``/`` in a node with several axes).
    """
    f = frames
    pub_joint, pub_pa, pub_pb = pubs.joint_states, pubs.pressure_a, pubs.pressure_b
    pub_ps, pub_qa, pub_qb = pubs.supply, pubs.flow_a, pubs.flow_b
    pub_valve, pub_sensed = pubs.valve_state, pubs.sensed
    joint, p_a, p_b, p_s, q_a, q_b = f.joint, f.p_a, f.p_b, f.p_s, f.q_a, f.q_b
    o_stamp, o_joint, o_q = f.joint_stamp, f.joint_values, f.flow_value
    (o_sa, o_pa), (o_sb, o_pb) = f._pressure_offsets[PRESSURE_A], f._pressure_offsets[
        PRESSURE_B]
    o_ss, o_ps = f._pressure_offsets[SUPPLY_PRESSURE]
    atm = f.atmospheric_pressure  # gauge (model) -> absolute (FluidPressure)
    stamp_into, joint_into, f64_into = _STAMP.pack_into, _JOINT.pack_into, _F64.pack_into
    pub_joint = pub_joint.handle.publish_raw
    pub_pa = pub_pa.handle.publish_raw
    pub_pb = pub_pb.handle.publish_raw
    pub_ps = pub_ps.handle.publish_raw if p_s is not None else None
    pub_qa = pub_qa.handle.publish_raw
    pub_qb = pub_qb.handle.publish_raw
    isfinite = math.isfinite
    valve, o_vstamp, o_valve = f.valve, f.valve_stamp, f.valve_values
    valve_into = _VALVE.pack_into
    pub_valve = pub_valve.handle.publish_raw if pub_valve is not None else None
    last = valve_last if valve_last is not None else [None, 0, 0.0]
    pub_xa = pub_xb = None
    if pub_sensed is not None:
        pub_xa, pub_xb = pub_sensed[0].handle.publish_raw, pub_sensed[1].handle.publish_raw
    now = [0, 0] if tap is not None else None   # the tap's log and publish time of the step
    if tap is not None or quiet:
        taps = tap.topics if tap is not None else {}
        raw = {JOINT_STATES: pub_joint, PRESSURE_A: pub_pa, PRESSURE_B: pub_pb,
               SUPPLY_PRESSURE: pub_ps, FLOW_A: pub_qa, FLOW_B: pub_qb,
               VALVE_STATE: pub_valve, PRESSURE_A_SENSOR: pub_xa,
               PRESSURE_B_SENSOR: pub_xb}
        raw = {prefix + name: fn for name, fn in raw.items()}
        raw = {name: _unsent if fn is not None and name in quiet else fn
               for name, fn in raw.items()}
        raw = {name: tapped(fn, taps[name], now) if fn is not None and name in taps else fn
               for name, fn in raw.items()}
        (pub_joint, pub_pa, pub_pb, pub_ps, pub_qa, pub_qb, pub_valve, pub_xa,
         pub_xb) = raw.values()
    time_ns = time.time_ns
    sensed = None
    if pub_sensed is not None:
        sensed = (f.sensed[PRESSURE_A_SENSOR], f.sensed[PRESSURE_B_SENSOR],
                  f._pressure_offsets[PRESSURE_A_SENSOR],
                  f._pressure_offsets[PRESSURE_B_SENSOR], pub_xa, pub_xb)

    def publish(s, sec, nanosec):
        if not isfinite(s.x + s.v + s.p_a + s.p_b + s.q_a + s.q_b + s.force + s.p_s
                        + s.p_a_sensor + s.p_b_sensor):
            counts['bad_outputs'] += 1
            return False
        if now is not None:
            now[0] = sec * 1_000_000_000 + nanosec
            now[1] = time_ns()
        stamp_into(joint, o_stamp, sec, nanosec)
        joint_into(joint, o_joint, s.x, 1, s.v, 1, s.force)
        pub_joint(joint)
        stamp_into(p_a, o_sa, sec, nanosec)
        f64_into(p_a, o_pa, s.p_a + atm)
        pub_pa(p_a)
        stamp_into(p_b, o_sb, sec, nanosec)
        f64_into(p_b, o_pb, s.p_b + atm)
        pub_pb(p_b)
        if pub_ps is not None:
            stamp_into(p_s, o_ss, sec, nanosec)
            f64_into(p_s, o_ps, s.p_s + atm)
            pub_ps(p_s)
        if sensed is not None:
            buf_a, buf_b, (o_xa, o_va), (o_xb, o_vb), pub_xa, pub_xb = sensed
            stamp_into(buf_a, o_xa, sec, nanosec)
            f64_into(buf_a, o_va, s.p_a_sensor + atm)
            pub_xa(buf_a)
            stamp_into(buf_b, o_xb, sec, nanosec)
            f64_into(buf_b, o_vb, s.p_b_sensor + atm)
            pub_xb(buf_b)
        f64_into(q_a, o_q, s.q_a)
        pub_qa(q_a)
        f64_into(q_b, o_q, s.q_b)
        pub_qb(q_b)
        if pub_valve is not None:
            if last[0] is not None:
                stamp_into(valve, o_vstamp, last[0], last[1])
                valve_into(valve, o_valve, s.u, s.u if spool_jumps else last[2])
                pub_valve(valve)
            last[0] = sec
            last[1] = nanosec
            last[2] = s.spool
        return True

    return publish
