# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Read a :class:`~hydraulic_axis.compare.recording.Recording` from a bag (directory or ``.mcap``).

Which topic and message field feeds which channel is configurable; the defaults are this
package's plant topics in the namespace ``/hydraulic_axis``. A signal is given as
``TOPIC[:FIELD[:UNIT]]`` (``/rig/p1:fluid_pressure``, ``/rig/pa:data:bar``,
``joint_states:position[piston]``); a relative topic is put in the namespace.

The opening edge: the plant publishes on ``valve_state`` (``sensor_msgs/JointState``, joints
``valve_command`` and ``valve_spool``) the command it applied at each step, stamped with the
plant time at which it applied it; the ``valve`` and ``spool`` channels come from there, on the
plant's clock. A bag recorded before the plant published it has only ``valve_command``
(``std_msgs/Float64``, no stamp): the ``valve`` channel then falls back to its reception
times, with a loud note in the report (the edge is late by the delivery delay, under the
simulated clock by up to a sync period, and moves from run to run).

Time comes from the header stamps where the message has a header (and the stamp is set), from
the bag's log_time otherwise (``std_msgs/Float64``). The flows take the stamps of the joint
states published in the same plant step (see :func:`_same_step_stamps`). For the other
unstamped topics, when the log times run on another clock than the stamps (median difference
over 0.5 s: a recorder on wall time, a plant on simulated time), they are shifted by that
difference. The trace's time base is that of ``p_a``;
the other channels are interpolated onto it (the valve command with zero-order hold, closed
before its first message).
"""

import dataclasses

import numpy as np

from hydraulic_axis.compare.cdr import decode_field, parse_field
from hydraulic_axis.compare.recording import CHANNELS, Recording, UNITS
from hydraulic_axis.errors import UserError
from hydraulic_axis.ros.conventions import ATMOSPHERIC_PRESSURE, to_gauge
from hydraulic_axis.ros.interface import (FLOW_A, FLOW_B, JOINT_STATES, PRESSURE_A,
                                          PRESSURE_A_SENSOR, PRESSURE_B, PRESSURE_B_SENSOR,
                                          SUPPLY_PRESSURE, VALVE_COMMAND, VALVE_STATE,
                                          VALVE_STATE_NAMES)

DEFAULT_NAMESPACE = '/hydraulic_axis'
DEFAULT_SIGNALS = {
    'p_a': 'pressure_a:fluid_pressure',
    'p_b': 'pressure_b:fluid_pressure',
    'x': 'joint_states:position',
    'v': 'joint_states:velocity',
    'q_a': 'flow_a:data',
    'q_b': 'flow_b:data',
    'valve': 'valve_state:position[valve_command]',
    'spool': 'valve_state:position[valve_spool]',
    'p_s': 'supply_pressure:fluid_pressure',
    'p_a_sensor': 'pressure_a_sensor:fluid_pressure',
    'p_b_sensor': 'pressure_b_sensor:fluid_pressure',
}
#: default channels whose absence is normal (a plant without sensor.*): no note
QUIET_ABSENT = ('p_a_sensor', 'p_b_sensor')
#: where a default channel is read from when its topic is not in the bag (older bags)
FALLBACK_SIGNALS = {'valve': 'valve_command:data'}
VALVE_STATE_JOINTS = VALVE_STATE_NAMES
RECEPTION_EDGE_NOTE = (
    'WARNING: the bag has no valve_state topic (recorded before the plant published the valve '
    'command it applied): the opening edge is taken from the RECEPTION times of '
    "valve_command, not from the plant's clock; it is late by the delivery delay (under the "
    'simulated clock up to a sync period), so the peak features and the end-stop time can '
    'differ from run to run')
PLANT_TOPIC_TYPES = {
    JOINT_STATES: 'sensor_msgs/msg/JointState',
    PRESSURE_A: 'sensor_msgs/msg/FluidPressure',
    PRESSURE_B: 'sensor_msgs/msg/FluidPressure',
    SUPPLY_PRESSURE: 'sensor_msgs/msg/FluidPressure',
    PRESSURE_A_SENSOR: 'sensor_msgs/msg/FluidPressure',
    PRESSURE_B_SENSOR: 'sensor_msgs/msg/FluidPressure',
    FLOW_A: 'std_msgs/msg/Float64', FLOW_B: 'std_msgs/msg/Float64',
    VALVE_COMMAND: 'std_msgs/msg/Float64',
    VALVE_STATE: 'sensor_msgs/msg/JointState',
}
REQUIRED = ('p_a', 'p_b')
# unstamped channels published by the plant in the same step as a stamped one
SAME_STEP = {'q_a': 'x', 'q_b': 'x'}
CLOCK_MISMATCH_NS = 500_000_000
_DEFAULT_FIELDS = {
    'sensor_msgs/msg/FluidPressure': 'fluid_pressure',
    'std_msgs/msg/Float64': 'data',
}


@dataclasses.dataclass(frozen=True)
class SignalSpec:
    """Where one channel is in a bag: topic, message field and unit of the stored value."""

    channel: str
    topic: str
    field: str = ''
    unit: str = ''
    explicit: bool = False

    @classmethod
    def parse(cls, channel, text, namespace=DEFAULT_NAMESPACE, explicit=True):
        if channel not in CHANNELS:
            raise UserError(f'bag signal {channel!r}: unknown channel; choose one of '
                            f'{", ".join(CHANNELS)}')
        parts = text.split(':')
        if len(parts) > 3 or not parts[0]:
            raise UserError(f'bag signal {channel}={text!r}: expected TOPIC[:FIELD[:UNIT]]')
        topic = parts[0] if parts[0].startswith('/') else f'{namespace.rstrip("/")}/{parts[0]}'
        field = parts[1] if len(parts) > 1 else ''
        if field:
            parse_field(field)
        unit = parts[2].strip().lower() if len(parts) > 2 else ''
        quantity = CHANNELS[channel][0]
        if unit and unit not in UNITS[quantity]:
            raise UserError(f'bag signal {channel}={text!r}: unit {unit!r} is not a {quantity} '
                            f'unit; use one of {sorted(k for k in UNITS[quantity] if k)}')
        return cls(channel, topic, field, unit, explicit)


def signal_specs(overrides=None, namespace=DEFAULT_NAMESPACE):
    """Default specs with ``overrides`` ({channel: 'TOPIC[:FIELD[:UNIT]]'}) applied."""
    specs = {ch: SignalSpec.parse(ch, text, namespace, explicit=False)
             for ch, text in DEFAULT_SIGNALS.items()}
    for channel, text in (overrides or {}).items():
        specs[channel] = SignalSpec.parse(channel, text, namespace)
    return specs


def parse_signal_options(options):
    """``['p_a=/rig/pa:data:bar', ...]`` (the CLI's ``--signal``) -> {channel: text}."""
    result = {}
    for option in options or ():
        channel, sep, text = option.partition('=')
        if not sep:
            raise UserError(f'--signal {option!r}: expected CHANNEL=TOPIC[:FIELD[:UNIT]]')
        result[channel.strip()] = text.strip()
    return result


#: the note that says which namespace a bag was read in (``compare`` prints it on stderr)
NAMESPACE_NOTE = 'namespace: '


def plant_namespaces(bag):
    """The namespaces in which ``bag`` holds the plant's pressure_a and pressure_b (with
    messages), sorted; ``/`` for the root."""
    found = []
    for topic in bag.topics:
        if topic.endswith('/' + PRESSURE_A) and _has_messages(bag, topic):
            ns = topic[:-len(PRESSURE_A) - 1] or '/'
            if _has_messages(bag, f'{ns.rstrip("/")}/{PRESSURE_B}'):
                found.append(ns)
    return sorted(found)


def resolve_namespace(path, bag, namespace=None, overrides=None, option='--namespace'):
    """(namespace, note) to read ``bag`` in: ``namespace`` when given; else the one namespace
    that holds the plant's topics (the note says which, when it is not the default); the default
    when none does (the missing topic is reported as before) or when p_a and p_b are given as
    absolute topics. Several: UserError listing them."""
    if namespace is not None:
        text = str(namespace).strip()
        if not text or any(c.isspace() for c in text):
            raise UserError(f'{option} {namespace!r}: expected a ROS namespace, e.g. /axis_1')
        return '/' + text.strip('/'), ''
    explicit = overrides or {}
    if all(str(explicit.get(ch, '')).startswith('/') for ch in REQUIRED):
        return DEFAULT_NAMESPACE, ''
    found = plant_namespaces(bag)
    if len(found) == 1:
        note = '' if found[0] == DEFAULT_NAMESPACE else (
            f'{NAMESPACE_NOTE}{path} holds the plant topics in {found[0]} (not '
            f'{DEFAULT_NAMESPACE}): read them there')
        return found[0], note
    if len(found) > 1:
        raise UserError(f'{path}: the bag holds the plant topics of {len(found)} namespaces: '
                        f'{", ".join(found)}; choose one with {option} NS')
    return DEFAULT_NAMESPACE, ''


def read_bag(path, overrides=None, namespace=DEFAULT_NAMESPACE,
             atmospheric_pressure=ATMOSPHERIC_PRESSURE, option='--namespace') -> Recording:
    """Load the channels of a bag into a Recording.

    Parameters
    ----------
    path : str or Path
        Bag directory or ``.mcap`` file (also a truncated one).
    overrides : dict, optional
        {channel: ``'TOPIC[:FIELD[:UNIT]]'``} replacing the defaults of :data:`DEFAULT_SIGNALS`.
        An overridden channel is required; of the defaults only ``p_a`` and ``p_b`` are.
    namespace : str or None
        Namespace of relative topic names; None: the one namespace of the bag that holds the
        plant's pressure topics (:func:`resolve_namespace`, ``option`` names the option that
        sets it in its error).
    atmospheric_pressure : float
        [Pa] subtracted from ``sensor_msgs/FluidPressure.fluid_pressure`` (absolute by the
        message's definition) to give the gauge pressures the comparison works in; the
        plant node's parameter of that name, 101325 Pa unless changed there.

    Raises
    ------
    UserError
        Unreadable bag, a required topic missing or empty, a field the message type lacks.
    """
    from hydraulic_axis.bag import open_bag

    bag = open_bag(path)
    overrides = overrides if isinstance(overrides, dict) else None
    namespace, note = resolve_namespace(path, bag, namespace, overrides, option)
    specs = signal_specs(overrides, namespace)
    try:
        trace = _read_open_bag(path, bag, specs, namespace, atmospheric_pressure)
        if note:
            trace.notes.insert(0, note)
        return trace
    except UserError as exc:
        if getattr(bag, 'complete', True):
            raise
        raise UserError(f'{exc}; {damage_text(path, bag)}') from None


def _read_open_bag(path, bag, specs, namespace, atmospheric_pressure):
    notes = [] if getattr(bag, 'complete', True) else [
        f'{path}: the bag is truncated or unfinished ({"; ".join(bag.notes)}); read what its '
        f'complete chunks hold']
    wanted = {}
    for channel, spec in list(specs.items()):
        fallback = FALLBACK_SIGNALS.get(channel)
        if (fallback and not spec.explicit and not _has_messages(bag, spec.topic)):
            spec = specs[channel] = SignalSpec.parse(channel, fallback, namespace,
                                                     explicit=False)
            if _has_messages(bag, spec.topic):
                notes.insert(0, RECEPTION_EDGE_NOTE)
        if _has_messages(bag, spec.topic):
            wanted[channel] = spec
        elif channel in REQUIRED or spec.explicit:
            have = ', '.join(sorted(bag.topics)) or 'none'
            state = 'has no messages' if spec.topic in bag.topics else 'is not in the bag'
            raise UserError(f'{path}: topic {spec.topic} ({channel}, {CHANNELS[channel][1]}) '
                            f'{state}; topics: {have}')
        elif channel not in QUIET_ABSENT:
            notes.append(f'{channel}: topic {spec.topic} not recorded; channel absent')
    topics = sorted({spec.topic for spec in wanted.values()})
    lost = bag.losses().subset(topics)
    if lost.total:
        raise UserError(f'{path}: refusing to judge a recording with gaps: '
                        + '; '.join(lost.describe(origin=bag.start_time)))
    datas, log_times = _read_topics(bag, topics)
    series, clock_offsets = {}, []
    for channel, spec in wanted.items():
        topic_data = datas[spec.topic]
        if not topic_data:
            if channel in REQUIRED or spec.explicit:
                raise UserError(f'{path}: topic {spec.topic} ({channel}) has no readable messages')
            notes.append(f'{channel}: topic {spec.topic} has no readable messages; absent')
            continue
        type_name = bag.topics[spec.topic].type
        field = spec.field or _DEFAULT_FIELDS.get(type_name, 'data')
        stamps, values, _ = decode_field(topic_data, type_name, field, spec.topic)
        logs = log_times[spec.topic]
        stamped = stamps is not None and bool(np.any(stamps))
        if not stamped:
            stamps = logs
        elif stamps.size == logs.size:
            clock_offsets.append(int(np.median(logs - stamps)))
        if spec.unit:
            values = values * UNITS[CHANNELS[channel][0]][spec.unit]
        if type_name == 'sensor_msgs/msg/FluidPressure' and field == 'fluid_pressure':
            values = to_gauge(values, atmospheric_pressure)  # absolute by definition
        series[channel] = (stamps, values, stamped)
    offset = int(np.median(clock_offsets)) if clock_offsets else 0
    decoded = dict(series)
    for channel, (stamps, values, stamped) in decoded.items():
        partner = SAME_STEP.get(channel)
        if (not stamped and partner in decoded and decoded[partner][2]
                and not specs[channel].explicit and not specs[partner].explicit):
            series[channel] = (_same_step_stamps(stamps, decoded[partner][0]), values)
        elif not stamped and abs(offset) > CLOCK_MISMATCH_NS:
            series[channel] = (stamps - offset, values)
            notes.append(f'{channel}: topic {specs[channel].topic} has no header stamps and '
                         f'the log times run {offset * 1e-9:.3f} s from the header stamps of '
                         f'the other topics (another clock); shifted onto the stamps')
        else:
            series[channel] = (series[channel][0], values)
    t_ns, p_a = _sorted_unique(*series['p_a'])
    t0 = t_ns[0]
    t = (t_ns - t0) * 1e-9
    signals = {'p_a': p_a}
    for channel, (stamps, values) in series.items():
        if channel == 'p_a':
            continue
        s_ns, v = _sorted_unique(stamps, values)
        ts = (s_ns - t0) * 1e-9
        if channel in ('valve', 'spool'):
            k = np.searchsorted(ts, t, side='right') - 1
            signals[channel] = np.where(k >= 0, v[np.clip(k, 0, None)], 0.0)
        else:
            signals[channel] = np.interp(t, ts, v)
    for channel, values in signals.items():
        if not np.all(np.isfinite(values)):
            raise UserError(f'{path}: topic {specs[channel].topic} ({channel}) holds values that '
                            f'are not finite')
    damage = [] if getattr(bag, 'complete', True) else [damage_text(path, bag, t)]
    return Recording(t=t, signals=signals, source=str(path), notes=notes, damage=damage).check()


def damage_text(path, bag, t=None):
    """One sentence on a truncated or unfinished bag: what is missing and what was read."""
    held = f'{bag.message_count} messages over {bag.duration * 1e-9:.3f} s'
    if t is not None and t.size:
        held += f', p_a from {t[0]:.3f} to {t[-1]:.3f} s'
    return (f'{path}: the bag is truncated or unfinished ({"; ".join(bag.notes)}); its '
            f'complete chunks hold {held} (repair: hydraulic-axis reindex {path})')


def _has_messages(bag, topic):
    return topic in bag.topics and bag.topics[topic].count != 0


def _same_step_stamps(log_times, partner_stamps):
    """Stamps for an unstamped topic published in the same plant step as a stamped one.

    The plant publishes one message of each output per step, so the i-th flow belongs to the
    i-th joint state; the recorder loses nothing once subscribed, so when the counts differ it
    is the first messages (before discovery) that are missing and the ends are aligned.
    Log times would be off by the recorder's reception delay (up to a sync period under
    simulated time).
    """
    n = min(log_times.size, partner_stamps.size)
    stamps = np.empty(log_times.size, dtype=np.int64)
    stamps[log_times.size - n:] = partner_stamps[partner_stamps.size - n:]
    head = log_times.size - n
    if head:
        stamps[:head] = log_times[:head] - log_times[head] + stamps[head]
    return stamps


def _sorted_unique(stamps, values):
    order = np.argsort(stamps, kind='stable')
    stamps, values = stamps[order], values[order]
    keep = np.ones(stamps.size, dtype=bool)
    keep[1:] = np.diff(stamps) > 0
    return stamps[keep], values[keep]


def _read_topics(bag, topics):
    """{topic: [CDR bytes]}, {topic: log times [ns] as int64 array}."""
    datas, log_times = {}, {}
    if hasattr(bag, 'read_topics'):
        for topic, topic_data in bag.read_topics(topics).items():
            datas[topic] = list(topic_data.data)
            log_times[topic] = np.asarray(topic_data.log_time, dtype=np.int64)
        return datas, log_times
    if hasattr(bag, 'read_topic'):
        for topic in topics:
            topic_data = bag.read_topic(topic)
            datas[topic] = list(topic_data.data)
            log_times[topic] = np.asarray(topic_data.log_time, dtype=np.int64)
        return datas, log_times
    logs = {topic: [] for topic in topics}
    datas = {topic: [] for topic in topics}
    for message in bag.messages(topics=topics):
        datas[message.topic].append(message.data)
        logs[message.topic].append(message.log_time)
    return datas, {topic: np.asarray(v, dtype=np.int64) for topic, v in logs.items()}


def write_bag(trace, directory, namespace=DEFAULT_NAMESPACE, start_ns=1_000_000_000,
              topics=None, latency_ns=0, overwrite=False, joint='piston'):
    """Write a Recording as the plant would publish it, one message per sample and topic.

    Real CDR (``rclpy.serialization``), written with :class:`hydraulic_axis.bag.BagWriter`;
    header stamps are the sample times, log times the stamps plus ``latency_ns``; pressures
    absolute (gauge + 101325 Pa), as the plant publishes them. For turning a
    ``trace.csv`` into a bag (tests, benchmarks, replay of an offline simulation).

    Parameters
    ----------
    trace : Recording
    directory : str or Path
        The bag directory to create.
    topics : iterable of str, optional
        Relative topic names to write (default: every topic the trace has data for:
        joint_states, pressure_a, pressure_b, supply_pressure, flow_a, flow_b, valve_command,
        valve_state). ``valve_state`` carries the trace's ``valve`` and ``spool`` (the valve
        when there is no spool) stamped with the sample times, as the plant publishes it.
    """
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import FluidPressure, JointState
    from std_msgs.msg import Float64

    from hydraulic_axis.bag import BagWriter

    available = {JOINT_STATES: trace.has('x'), PRESSURE_A: True, PRESSURE_B: True,
                 SUPPLY_PRESSURE: trace.has('p_s'), FLOW_A: trace.has('q_a'),
                 FLOW_B: trace.has('q_b'), VALVE_COMMAND: trace.has('valve'),
                 VALVE_STATE: trace.has('valve'),
                 PRESSURE_A_SENSOR: trace.has('p_a_sensor'),
                 PRESSURE_B_SENSOR: trace.has('p_b_sensor')}
    topics = [name for name, ok in available.items() if ok] if topics is None else list(topics)
    types = PLANT_TOPIC_TYPES
    fluid = {PRESSURE_A: 'p_a', PRESSURE_B: 'p_b', SUPPLY_PRESSURE: 'p_s',
             PRESSURE_A_SENSOR: 'p_a_sensor', PRESSURE_B_SENSOR: 'p_b_sensor'}
    floats = {FLOW_A: 'q_a', FLOW_B: 'q_b', VALVE_COMMAND: 'valve'}
    stamps = start_ns + np.round((trace.t - trace.t[0]) * 1e9).astype(np.int64)
    columns = {name: values.tolist() for name, values in trace.signals.items()}
    velocity = columns.get('v', [0.0] * trace.t.size)
    ns = namespace.rstrip('/')
    with BagWriter(directory, overwrite=overwrite) as writer:
        for topic in topics:
            writer.add_topic(f'{ns}/{topic}', types[topic])
        js, fp, f64, vs = JointState(), FluidPressure(), Float64(), JointState()
        js.name = [joint]
        vs.name = list(VALVE_STATE_JOINTS)
        spool = columns.get('spool', columns.get('valve'))
        for i, stamp in enumerate(stamps.tolist()):
            sec, nanosec = divmod(stamp, 1_000_000_000)
            for topic in topics:
                if topic == JOINT_STATES:
                    js.header.stamp.sec, js.header.stamp.nanosec = sec, nanosec
                    js.position = [columns['x'][i]]
                    js.velocity = [velocity[i]]
                    data = serialize_message(js)
                elif topic == VALVE_STATE:
                    vs.header.stamp.sec, vs.header.stamp.nanosec = sec, nanosec
                    vs.position = [columns['valve'][i], spool[i]]
                    data = serialize_message(vs)
                elif topic in fluid:
                    fp.header.stamp.sec, fp.header.stamp.nanosec = sec, nanosec
                    fp.fluid_pressure = columns[fluid[topic]][i] + ATMOSPHERIC_PRESSURE
                    data = serialize_message(fp)
                else:
                    f64.data = columns[floats[topic]][i]
                    data = serialize_message(f64)
                writer.write(f'{ns}/{topic}', data, stamp + latency_ns, stamp)
    return directory
