# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Publish deterministic traffic at a fixed rate: ``python -m hydraulic_axis.testing.traffic``.

The recorder's tests and benchmarks use it, and so can a test of a recorder of your own.

Every message is a pure function of (topic index, message index), so a reader can check every
field of every recorded message without a log of what was sent (:func:`expected_message`).

Profiles:

- ``plant``: the plant's six topics in the namespace (``joint_states`` JointState,
  ``pressure_a``/``pressure_b``/``supply_pressure`` FluidPressure, ``flow_a``/``flow_b``
  Float64), each at ``--rate``.
- ``joint_states``: ``--topics`` JointState topics ``joint_states_0`` … each at ``--rate``.

On stdout: a JSON line ``{"started": unix time}`` when publishing begins, and when done
``{"published": {topic: count}, "elapsed": s, "sent_bytes": n}``.
"""

import argparse
import json
import sys
import time

from hydraulic_axis.ros.interface import (CLOCK, FLOW_A, FLOW_B, JOINT_STATES, PRESSURE_A,
                                          PRESSURE_B, SUPPLY_PRESSURE)

PLANT_TOPICS = (
    (JOINT_STATES, 'sensor_msgs/msg/JointState'),
    (PRESSURE_A, 'sensor_msgs/msg/FluidPressure'),
    (PRESSURE_B, 'sensor_msgs/msg/FluidPressure'),
    (SUPPLY_PRESSURE, 'sensor_msgs/msg/FluidPressure'),
    (FLOW_A, 'std_msgs/msg/Float64'),
    (FLOW_B, 'std_msgs/msg/Float64'),
)


def topic_list(profile, count=1):
    """Relative topic names and types of a profile, as ``[(name, type_name)]``."""
    if profile == 'plant':
        return list(PLANT_TOPICS)
    return [(f'joint_states_{k}', 'sensor_msgs/msg/JointState') for k in range(count)]


def expected_fields(type_name, topic_index, i):
    """Field values of message ``i`` on topic ``topic_index`` as a plain dict.

    The stamp is the message index at 1 kHz (``i`` ms), as the plant's sim-time stamps are.
    """
    sec, nanosec = divmod(i * 1_000_000, 1_000_000_000)
    if type_name == 'std_msgs/msg/Float64':
        return {'data': topic_index * 1000.0 + i * 0.5}
    stamp = {'sec': sec, 'nanosec': nanosec}
    if type_name == 'sensor_msgs/msg/FluidPressure':
        return {'stamp': stamp, 'frame_id': f'chamber_{topic_index}',
                'fluid_pressure': 1.0e5 + i + topic_index * 1.0e6, 'variance': 0.0}
    return {'stamp': stamp, 'frame_id': '', 'name': ['piston'],
            'position': [i * 1.0e-6], 'velocity': [-i * 1.0e-3],
            'effort': [float(i) + topic_index]}


def make_message(type_name, topic_index, i):
    """The ROS message object of :func:`expected_fields`."""
    from sensor_msgs.msg import FluidPressure, JointState
    from std_msgs.msg import Float64

    f = expected_fields(type_name, topic_index, i)
    if type_name == 'std_msgs/msg/Float64':
        return Float64(data=f['data'])
    if type_name == 'sensor_msgs/msg/FluidPressure':
        msg = FluidPressure(fluid_pressure=f['fluid_pressure'], variance=f['variance'])
    else:
        msg = JointState(name=f['name'], position=f['position'], velocity=f['velocity'],
                         effort=f['effort'])
    msg.header.stamp.sec = f['stamp']['sec']
    msg.header.stamp.nanosec = f['stamp']['nanosec']
    msg.header.frame_id = f['frame_id']
    return msg


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--profile', choices=('plant', 'joint_states'), default='plant')
    parser.add_argument('--topics', type=int, default=1, help='topic count (joint_states)')
    parser.add_argument('--rate', type=float, default=1000.0, help='per topic [Hz]')
    parser.add_argument('--count', type=int, default=1000, help='messages per topic')
    parser.add_argument('--namespace', default='/hydraulic_axis')
    parser.add_argument('--depth', type=int, default=0,
                        help='publisher history depth: unacknowledged messages it keeps (0: '
                        'the count, so that a slow subscriber on a loaded machine loses none)')
    parser.add_argument('--best-effort', action='store_true')
    parser.add_argument('--wait-subscribers', type=float, default=20.0,
                        help='wait this long [s] for the subscribers on every topic (0: no wait)')
    parser.add_argument('--subscribers', type=int, default=1,
                        help='subscriber count to wait for on every topic')
    parser.add_argument('--clock', type=int, default=0, metavar='N',
                        help='also publish /clock = message index [ms] every N messages '
                        '(0: no clock), as the plant does in simulated-clock mode')
    parser.add_argument('--skip', default='', metavar='I[-J],...',
                        help='message indices not published (a gap in the stamp grid), e.g. '
                        '100-104,500')
    parser.add_argument('--linger', type=float, default=1.0,
                        help='stay alive this long [s] after the last message')
    args = parser.parse_args(argv)
    skip = set()
    for part in filter(None, args.skip.split(',')):
        first, _, last = part.partition('-')
        skip.update(range(int(first), int(last or first) + 1))

    import rclpy
    from rclpy.duration import Duration
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import FluidPressure, JointState
    from std_msgs.msg import Float64

    classes = {'sensor_msgs/msg/JointState': JointState,
               'sensor_msgs/msg/FluidPressure': FluidPressure,
               'std_msgs/msg/Float64': Float64}
    topics = topic_list(args.profile, args.topics)
    payloads = [[serialize_message(make_message(t, k, i)) for i in range(args.count)]
                for k, (_, t) in enumerate(topics)]
    rclpy.init()
    node = rclpy.create_node('load_publisher', namespace=args.namespace)
    qos = QoSProfile(depth=args.depth or max(1, args.count))
    if args.best_effort:
        qos.reliability = ReliabilityPolicy.BEST_EFFORT
    pubs = [node.create_publisher(classes[t], name, qos) for name, t in topics]
    clock_pub = None
    if args.clock:
        from rosgraph_msgs.msg import Clock
        clock_pub = node.create_publisher(Clock, CLOCK, QoSProfile(depth=1))
        clock_msg = Clock()
    try:
        deadline = time.monotonic() + args.wait_subscribers
        while args.wait_subscribers > 0 and time.monotonic() < deadline:
            if all(p.get_subscription_count() >= args.subscribers for p in pubs):
                break
            time.sleep(0.01)
        else:
            if args.wait_subscribers > 0:
                print('load_publisher: no subscriber on every topic', file=sys.stderr)
                return 1
        print(json.dumps({'started': time.time()}), flush=True)
        period = 1.0 / args.rate
        pairs = list(zip(pubs, payloads))
        sent = 0
        t0 = time.monotonic()
        while sent < args.count:
            due = min(args.count, int((time.monotonic() - t0) / period) + 1)
            for i in range(sent, due):
                if clock_pub is not None and i % args.clock == 0:
                    clock_msg.clock.sec, clock_msg.clock.nanosec = divmod(i * 1_000_000,
                                                                          1_000_000_000)
                    clock_pub.publish(clock_msg)
                if i in skip:
                    continue
                for pub, data in pairs:
                    pub.publish(data[i])
            sent = due
            delay = t0 + sent * period - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        elapsed = time.monotonic() - t0
        for pub in pubs:
            pub.wait_for_all_acked(Duration(seconds=5))
        time.sleep(args.linger)
        skipped = len([i for i in skip if i < sent])
        print(json.dumps({'published': {p.topic_name: sent - skipped for p in pubs},
                          'elapsed': elapsed, 'sent_bytes': sum(
                              len(d) for data in payloads for d in data[:sent])}), flush=True)
    except KeyboardInterrupt:
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
