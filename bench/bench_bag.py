# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Bag library throughput in-process: BagWriter.write, open_bag().messages(), read_topics().

The bag is what the comparison reads: 60 s x 1 kHz x 6 topics (360 000 messages) of the plant's
types with real CDR bytes (rclpy.serialization), written message by message
(``BagWriter.write``) and in the recorder's batches of one topic (``BagWriter.write_many``, 10 ms
per batch). ``BENCH_QUICK=1``: a 5 s bag. Prints the figures and writes bench/results/bag.json.
"""

import os
from pathlib import Path
import shutil
import sys
import tempfile
import time

from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Float64

from benchutil import write_results
from hydraulic_axis.bag import BagWriter, open_bag, qos_profiles_to_yaml

HERE = Path(__file__).resolve().parent
NS = '/hydraulic_axis'
SECONDS = 5 if os.environ.get('BENCH_QUICK', '') not in ('', '0') else 60
RATE = 1000


def make_messages():
    """[(topic, cdr, log_time, publish_time)] in receive order."""
    js, fp, f64 = JointState(), FluidPressure(), Float64()
    js.name = ['piston']
    out = []
    t0 = 1_700_000_000_000_000_000
    for k in range(SECONDS * RATE):
        t = t0 + k * 1_000_000
        sec, nsec = divmod(t, 1_000_000_000)
        js.header.stamp.sec = fp.header.stamp.sec = sec
        js.header.stamp.nanosec = fp.header.stamp.nanosec = nsec
        js.position, js.velocity, js.effort = [1e-4 * k], [0.1], [2e4 + k]
        out.append((f'{NS}/joint_states', serialize_message(js), t + 50_000, t))
        for i, name in enumerate(('pressure_a', 'pressure_b', 'supply_pressure')):
            fp.fluid_pressure = 1e5 * (i + 1) + k
            out.append((f'{NS}/{name}', serialize_message(fp), t + 60_000 + i, t))
        for i, name in enumerate(('flow_a', 'flow_b')):
            f64.data = 1e-5 * k + i
            out.append((f'{NS}/{name}', serialize_message(f64), t + 70_000 + i, t))
    return out


TYPES = {'joint_states': 'sensor_msgs/msg/JointState',
         'pressure_a': 'sensor_msgs/msg/FluidPressure',
         'pressure_b': 'sensor_msgs/msg/FluidPressure',
         'supply_pressure': 'sensor_msgs/msg/FluidPressure', 'flow_a': 'std_msgs/msg/Float64',
         'flow_b': 'std_msgs/msg/Float64'}


def write(directory, messages, compression):
    qos = qos_profiles_to_yaml([QoSProfile(depth=1000)])
    start = time.perf_counter()
    with BagWriter(directory, compression=compression) as writer:
        for name, type_name in TYPES.items():
            writer.add_topic(f'{NS}/{name}', type_name, qos)
        w = writer.write
        for topic, data, log_time, pub_time in messages:
            w(topic, data, log_time, pub_time)
    return time.perf_counter() - start


def write_batched(directory, messages, batch=10):
    """As the recorder writes: per topic, the messages of ``batch`` steps in one call."""
    qos = qos_profiles_to_yaml([QoSProfile(depth=1000)])
    per_step = len(TYPES)
    start = time.perf_counter()
    with BagWriter(directory) as writer:
        for name, type_name in TYPES.items():
            writer.add_topic(f'{NS}/{name}', type_name, qos)
        for k in range(0, len(messages), batch * per_step):
            block = messages[k:k + batch * per_step]
            for j in range(per_step):
                part = block[j::per_step]
                writer.write_many(part[0][0], [m[1] for m in part], [m[2] for m in part],
                                  [m[3] for m in part])
    return time.perf_counter() - start


def best(fn, repeat=3):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return min(times), result


def main():
    messages = make_messages()
    n = len(messages)
    payload = sum(len(m[1]) for m in messages)
    tmp = Path(tempfile.mkdtemp(prefix='bench_bag_'))
    figures = {'messages': n, 'payload_bytes': payload}
    try:
        for compression in ('zstd', 'lz4', 'none'):
            bag = tmp / f'bag_{compression}'
            seconds = write(bag, messages, compression)
            size = sum(f.stat().st_size for f in bag.iterdir())
            figures[f'write_{compression}'] = {
                'seconds': round(seconds, 3), 'messages_per_s': round(n / seconds),
                'payload_MB_per_s': round(payload / seconds / 1e6, 2), 'file_bytes': size}
            print(f'write {compression:>4}: {n / seconds:10.0f} msg/s  '
                  f'{payload / seconds / 1e6:6.2f} MB/s payload  file {size / 1e6:.2f} MB')
        seconds = write_batched(tmp / 'batched', messages)
        assert open_bag(tmp / 'batched').message_count == n
        figures['write_many_zstd'] = {'seconds': round(seconds, 3),
                                      'messages_per_s': round(n / seconds)}
        print(f'write_many zstd (10-step batches per topic): {n / seconds:10.0f} msg/s')
        bag_dir = tmp / 'bag_zstd'
        t_open, bag = best(lambda: open_bag(bag_dir))
        t_iter, count = best(lambda: sum(1 for _ in open_bag(bag_dir).messages()))
        assert count == n
        t_topics, _ = best(lambda: open_bag(bag_dir).read_topics(list(bag.topics)))
        print(f'open_bag:            {t_open * 1e3:8.1f} ms')
        print(f'messages() all:      {t_iter:8.3f} s  {n / t_iter:10.0f} msg/s')
        print(f'read_topics(all 6):  {t_topics:8.3f} s  {n / t_topics:10.0f} msg/s')
        data = (bag_dir / 'bag_zstd_0.mcap').read_bytes()
        cut = tmp / 'cut.mcap'
        cut.write_bytes(data[:len(data) // 2])
        t_scan, recovered = best(lambda: open_bag(cut).message_count, repeat=1)
        print(f'open truncated half: {t_scan:8.3f} s  ({recovered} messages recovered)')
        figures.update({
            'open_bag_s': round(t_open, 4),
            'messages_all_s': round(t_iter, 3), 'messages_per_s': round(n / t_iter),
            'read_topics_6_s': round(t_topics, 3), 'read_topics_messages_per_s': round(
                n / t_topics),
            'open_truncated_half_s': round(t_scan, 3), 'truncated_recovered': recovered,
        })
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    write_results('bag', {'figures': figures})
    return 0


if __name__ == '__main__':
    sys.exit(main())
