# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Timing figures the tests no longer assert: valve edges against the program, replay pacing.

1. Valve edges (real time): plant_node + valve_command_node (SCHED_FIFO 50 where permitted),
   the paper's program (+1 from 1 s to 2 s). Per repetition: how late the rising and the
   falling edge arrive against the program (source timestamp of the command minus program
   start + 1 s / 2 s) [ms], and the median interval of the 100 Hz command stream [ms].
2. Replay pacing: a bag of 2000 std_msgs/Float64 at 1 kHz with a 60 ms pause is replayed;
   |arrival lag - median lag| per message [ms] (median, 95th percentile, maximum).

``BENCH_QUICK=1`` (or ``--quick``): one repetition each. Writes bench/results/timing.json.
"""

import argparse
import os
from pathlib import Path
import re
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

from benchutil import write_results

NS = '/hydraulic_axis'
START = 60.0


def valve_edges():
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64

    from hydraulic_axis.testing import isolated_domain, NodeProcess, Observer

    with isolated_domain() as env, Observer(namespace=NS) as obs:
        obs.subscribe('valve_command', Float64)
        obs.subscribe('joint_states', JointState)
        with NodeProcess('plant_node', ros_args=['-r', f'__ns:={NS}'], env=env) as plant:
            obs.wait_for_subscribers('valve_command', 1, timeout=START)
            obs.wait_for_count('joint_states', 100, timeout=START)
            node = NodeProcess('valve_command_node', env=env, ros_args=[
                '-r', f'__ns:={NS}', '-p', 'shutdown_when_done:=true', '-p', 'hold_time:=0.5',
                '-p', 'wait_for_subscribers:=2', '-p', 'thread_priority:=50'])
            if node.wait(timeout=START) != 0:
                sys.exit(f'bench_timing: valve node failed:\n{node.output()}')
            log = node.output()
            node.stop()
            plant.stop()
        obs.drain()
        commands = obs.messages('valve_command')
    t0 = int(round(float(re.search(r'program started at t = ([0-9.]+) s', log)[1]) * 1e9))
    values = [r.msg.data for r in commands]
    rise = values.index(1.0)
    fall = next(i for i in range(rise, len(values)) if values[i] == 0.0)
    gaps = [(b.source_ns - a.source_ns) * 1e-6 for a, b in zip(commands, commands[1:])]
    return {'rise_late_ms': (commands[rise].source_ns - t0 - 1_000_000_000) * 1e-6,
            'fall_late_ms': (commands[fall].source_ns - t0 - 2_000_000_000) * 1e-6,
            'median_interval_ms': statistics.median(gaps)}


def replay_pacing(tmp):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64

    from hydraulic_axis.bag import BagWriter
    from hydraulic_axis.ros.util import rclpy_init
    from hydraulic_axis.testing import isolated_domain

    bag = Path(tempfile.mkdtemp(dir=tmp)) / 'pacing'
    t0 = 1_700_000_000_000_000_000
    times = [t0 + i * 1_000_000 + (60_000_000 if i >= 1000 else 0) for i in range(2000)]
    with BagWriter(bag) as writer:
        writer.add_topic(f'{NS}/x', 'std_msgs/msg/Float64')
        for i, t in enumerate(times):
            writer.write(f'{NS}/x', serialize_message(Float64(data=float(i))), t, t)
    arrivals = {}
    with isolated_domain() as env:
        ctx = rclpy.Context()
        rclpy_init(context=ctx)
        node = rclpy.create_node('pacing_listener', namespace=NS, context=ctx)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        node.create_subscription(Float64, 'x', lambda m: arrivals.setdefault(
            int(m.data), time.monotonic_ns()), QoSProfile(depth=5000))
        proc = subprocess.Popen([sys.executable, '-m', 'hydraulic_axis.commands', 'replay',
                                 str(bag), '--wait-subscribers', '15'], env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        while proc.poll() is None:
            executor.spin_once(timeout_sec=0.01)
        end = time.monotonic() + 0.3
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    if proc.returncode != 0:
        sys.exit(f'bench_timing: replay failed:\n{proc.stderr.read()}')
    index = np.array(sorted(arrivals))
    arrival = np.array([arrivals[i] for i in index], dtype=np.int64)
    bag_times = np.array([times[i] for i in index], dtype=np.int64)
    lag = (arrival - arrival[0]) - (bag_times - bag_times[0])
    error = np.abs(lag - np.median(lag)) * 1e-6
    return {'received': int(index.size), 'sent': len(times),
            'error_median_ms': float(np.median(error)),
            'error_p95_ms': float(np.percentile(error, 95)), 'error_max_ms': float(error.max())}


def summary(values):
    return {'values': values, 'median': statistics.median(values), 'max': max(values)}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true', default=bool(os.environ.get(
        'BENCH_QUICK')), help='one repetition of each (also BENCH_QUICK=1)')
    parser.add_argument('--repeats', type=int, default=5)
    args = parser.parse_args(argv)
    repeats = 1 if args.quick else args.repeats
    load_before = os.getloadavg()
    edges = [valve_edges() for _ in range(repeats)]
    for k, e in enumerate(edges):
        print(f'valve edges #{k + 1}: rise {e["rise_late_ms"]:+.2f} ms, fall '
              f'{e["fall_late_ms"]:+.2f} ms late; command interval median '
              f'{e["median_interval_ms"]:.2f} ms')
    with tempfile.TemporaryDirectory(prefix='bench_timing_') as tmp:
        pacing = [replay_pacing(tmp) for _ in range(repeats)]
    for k, p in enumerate(pacing):
        print(f'replay pacing #{k + 1}: {p["received"]}/{p["sent"]} received; timing error '
              f'median {p["error_median_ms"]:.3f} ms, p95 {p["error_p95_ms"]:.3f} ms, max '
              f'{p["error_max_ms"]:.2f} ms')
    result = {
        'benchmark': 'valve edge timing (real time) and replay pacing',
        'quick': args.quick, 'repeats': repeats, 'load_average_at_start': load_before,
        'valve': {key: summary([e[key] for e in edges]) for key in edges[0]},
        'replay': {key: summary([p[key] for p in pacing]) for key in pacing[0]},
    }
    write_results('timing', result)


if __name__ == '__main__':
    main()
