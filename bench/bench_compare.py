# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""`compare` on a 60 s bag at 1 kHz with all the plant's topics (target: <= 2 s).

The bag is built from the model (a 60 s valve programme), serialised with
rclpy.serialization (real CDR) and written with BagWriter: joint_states, pressure_a,
pressure_b, supply_pressure, flow_a, flow_b, valve_command and /clock, one message per
millisecond each. Timed: the whole command as a user runs it (a subprocess of
`hydraulic-axis compare BAG --json`) and, in process, the bag read + CDR decoding, the feature
extraction and the report; best of 3. Writes bench/results/compare.json.
"""

import json
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time

import numpy as np

from benchutil import write_results


DURATION_S = 60.0
TARGET_S = 2.0


def build_bag(directory):
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock

    from hydraulic_axis.bag import BagWriter
    from hydraulic_axis.compare.loaders import from_model
    from hydraulic_axis.model import load_preset, simulate
    from hydraulic_axis.model.valve_program import ValveProgram

    params = load_preset('paper_simulation')
    program = ValveProgram(start_delay=1.0, on_time=1.0, pause=1.0, repetitions=29,
                           direction='alternate')
    run = simulate(params, program, DURATION_S)
    trace = from_model(run, 'bench')
    trace.signals['p_s'] = np.asarray(run.p_s, dtype=float)
    start_ns = 1_000_000_000
    stamps = start_ns + np.round(trace.t * 1e9).astype(np.int64)
    with BagWriter(directory) as writer:
        writer.add_topic('/clock', 'rosgraph_msgs/msg/Clock')
        clock = Clock()
        clock_data = []
        for stamp in stamps.tolist():
            clock.clock.sec, clock.clock.nanosec = divmod(stamp, 1_000_000_000)
            clock_data.append(serialize_message(clock))
        _write_plant_topics(writer, trace, stamps, clock_data)
    return int(stamps.size)


def _write_plant_topics(writer, trace, stamps, clock_data):
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import FluidPressure, JointState

    from hydraulic_axis.ros.conventions import ATMOSPHERIC_PRESSURE
    from std_msgs.msg import Float64

    from hydraulic_axis.compare.bag_loader import PLANT_TOPIC_TYPES

    ns = '/hydraulic_axis'
    for name, type_name in PLANT_TOPIC_TYPES.items():
        writer.add_topic(f'{ns}/{name}', type_name)
    cols = {k: v.tolist() for k, v in trace.signals.items()}
    js, fp, f64 = JointState(name=['piston']), FluidPressure(), Float64()
    for i, stamp in enumerate(stamps.tolist()):
        sec, nanosec = divmod(stamp, 1_000_000_000)
        log = stamp + 200_000
        writer.write('/clock', clock_data[i], stamp, stamp)
        js.header.stamp.sec, js.header.stamp.nanosec = sec, nanosec
        js.position, js.velocity = [cols['x'][i]], [cols['v'][i]]
        writer.write(f'{ns}/joint_states', serialize_message(js), log, stamp)
        fp.header.stamp.sec, fp.header.stamp.nanosec = sec, nanosec
        for topic, ch in (('pressure_a', 'p_a'), ('pressure_b', 'p_b'),
                          ('supply_pressure', 'p_s')):
            fp.fluid_pressure = cols[ch][i] + ATMOSPHERIC_PRESSURE  # absolute, as published
            writer.write(f'{ns}/{topic}', serialize_message(fp), log, stamp)
        for topic, ch in (('flow_a', 'q_a'), ('flow_b', 'q_b'), ('valve_command', 'valve')):
            f64.data = cols[ch][i]
            writer.write(f'{ns}/{topic}', serialize_message(f64), log, stamp)


def best_of(n, fn):
    times = []
    for _ in range(n):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return min(times), result


def main():
    from hydraulic_axis.bag import open_bag
    from hydraulic_axis.compare import compare
    from hydraulic_axis.compare.bag_loader import read_bag
    from hydraulic_axis.compare.features import extract

    with tempfile.TemporaryDirectory() as tmp:
        bag_dir = Path(tmp) / 'bag'
        start = time.perf_counter()
        samples = build_bag(bag_dir)
        build_s = time.perf_counter() - start
        bag = open_bag(bag_dir)
        messages = bag.message_count
        size = sum(os.path.getsize(f) for f in bag.files)
        exe = str(Path(sys.executable).parent / 'hydraulic-axis')

        def cli():
            result = subprocess.run([exe, 'compare', str(bag_dir), '--json'],
                                    capture_output=True, text=True)
            if result.returncode not in (0, 1):
                raise RuntimeError(result.stderr)
            return json.loads(result.stdout)

        cli_s, report = best_of(3, cli)
        read_s, trace = best_of(3, lambda: read_bag(bag_dir))
        extract_s, _ = best_of(3, lambda: extract(trace))
        report_s, _ = best_of(3, lambda: compare(trace).to_json())
        png = Path(tmp) / 'comparison.png'

        def plot():
            from hydraulic_axis.compare import write_outputs
            write_outputs(compare(trace), plot=png)

        plot_s, _ = best_of(1, plot)
    figures = {
        'bag_duration_s': DURATION_S, 'rate_hz': 1000, 'samples_per_topic': samples,
        'topics': len(bag.topics), 'messages': messages, 'bag_bytes': size,
        'build_bag_s': round(build_s, 2),
        'compare_cli_s': round(cli_s, 3),
        'read_and_decode_s': round(read_s, 3),
        'decode_rate_msgs_per_s': round(messages / read_s),
        'extract_features_s': round(extract_s, 4),
        'compare_and_report_s': round(report_s, 3),
        'plot_png_s': round(plot_s, 3),
        'target_s': TARGET_S,
        'within_target': cli_s <= TARGET_S,
        'report_pass': report['pass'],
    }
    for key, value in figures.items():
        print(f'{key:28s} {value}')
    write_results('compare', {'figures': figures})
    return 0


if __name__ == '__main__':
    sys.exit(main())
