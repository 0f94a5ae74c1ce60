"""Benchmark of plant_node: the real-time step loop and the simulated-clock speed.

Real-time mode, ``--duration`` s (60 by default) with valve_command_node and a subscriber to
every output running: steps/s, lateness of the step starts against their absolute deadlines
(p50/p99/max, from the step loop's own histogram written at shutdown), overruns (steps started
more than one period late), CPU of the plant process (% of one core, /proc/<pid>/stat). Run with
normal scheduling and, when permitted, with ``thread_priority:=50`` (SCHED_FIFO).

Simulated-clock mode: plant + valve_command_node (use_sim_time) + the subscriber, real-time
factor for several sync periods.

Prints the figures and writes bench/results/plant.json.
"""

import argparse
import datetime
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from std_msgs.msg import Float64  # noqa: E402

from hydraulic_axis.testing import (isolated_domain, NodeProcess, Observer,  # noqa: E402
                                    plant_topics, wait_for)

NS = '/hydraulic_axis'
START = 60.0
TARGETS = {'lateness_p99_us': 200.0, 'cpu_percent': 25.0, 'real_time_factor': 10.0}


def cpu_seconds(pid):
    """utime + stime of a process [s]."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def realtime(duration, priority, spin_margin=None):
    stats_file = Path(tempfile.mkdtemp(prefix='bench_plant_')) / 'stats.json'
    reps = max(1, int(duration // 2))
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        for topic, msg_type in plant_topics().items():
            obs.subscribe(topic, msg_type, raw=True)
        plant = NodeProcess('plant_node', env=env, ros_args=[
            '-r', f'__ns:={NS}', '-p', f'stats_file:={stats_file}',
            '-p', f'thread_priority:={priority}'] + (
                [] if spin_margin is None else ['-p', f'spin_margin:={spin_margin}']))
        valve = None
        try:
            obs.wait_for_count('joint_states', 100, timeout=START)
            valve = NodeProcess('valve_command_node', env=env, ros_args=[
                '-r', f'__ns:={NS}', '-p', 'start_delay:=0.5', '-p', 'on_time:=1.0',
                '-p', 'pause:=1.0', '-p', f'repetitions:={reps}', '-p', 'direction:=alternate'])
            wait_for(lambda: 'program started' in valve.output(), START, what='the valve node')
            obs.clear()
            cpu0, wall0 = cpu_seconds(plant.pid), time.monotonic()
            time.sleep(duration)
            cpu1, wall1 = cpu_seconds(plant.pid), time.monotonic()
            received = {topic: obs.count(topic) for topic in plant_topics()}
        finally:
            if valve is not None:
                valve.stop()
            status = plant.stop()
        log = plant.output()
    if status != 0:
        raise RuntimeError(f'plant exited with {status}:\n{log}')
    stats = json.loads(stats_file.read_text())
    stats['cpu_percent'] = 100.0 * (cpu1 - cpu0) / (wall1 - wall0)
    stats['measured_wall_s'] = wall1 - wall0
    stats['received_by_subscriber'] = received
    stats['thread_priority'] = priority
    stats['priority_applied'] = priority > 0 and 'SCHED_FIFO not permitted' not in log
    return stats


def simulated(sim_duration, sync_period, subscriber=True):
    stats_file = Path(tempfile.mkdtemp(prefix='bench_plant_sim_')) / 'stats.json'
    reps = max(1, int((sim_duration - 1.0) // 2))
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        subs = [obs.subscribe(topic, msg_type, raw=True)
                for topic, msg_type in plant_topics().items()] if subscriber else []
        if subscriber:
            obs.subscribe('valve_command', Float64, raw=True)
        valve = None
        plant = NodeProcess('plant_node', env=env, ros_args=[
            '-r', f'__ns:={NS}', '-p', 'clock_mode:=simulated', '-p', f'stats_file:={stats_file}',
            '-p', f'sync_period:={sync_period}'])
        try:
            for sub in subs:
                obs.wait_for_matched(sub, timeout=START)
            valve = NodeProcess('valve_command_node', env=env, ros_args=[
                '-r', f'__ns:={NS}', '-p', 'use_sim_time:=true', '-p', f'repetitions:={reps}',
                '-p', 'shutdown_when_done:=true', '-p', 'hold_time:=1.0',
                '-p', f'wait_for_subscribers:={2 if subscriber else 1}'])
            if valve.wait(timeout=START + 10 * sim_duration) != 0:
                raise RuntimeError(valve.output())
            time.sleep(0.5)
            received = {topic: obs.count(topic) for topic in plant_topics()}
        finally:
            if valve is not None:
                valve.stop()
            status = plant.stop()
        log = plant.output()
    if status != 0:
        raise RuntimeError(f'plant exited with {status}:\n{log}')
    stats = json.loads(stats_file.read_text())
    stats['sync_period_s'] = sync_period
    stats['received_by_subscriber'] = received if subscriber else None
    return stats


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=60.0,
                        help='real-time run length [s] (default 60)')
    parser.add_argument('--sim-duration', type=float, default=40.0,
                        help='simulated run length [s] (default 40)')
    parser.add_argument('--only', choices=('realtime', 'simulated'), default=None)
    parser.add_argument('--spin-margin', type=float, default=None,
                        help='plant spin_margin [s] (default: the node\'s)')
    args = parser.parse_args(argv)
    result = {
        'machine': {'processor': platform.processor() or platform.machine(),
                    'platform': platform.platform(), 'cpus': os.cpu_count()},
        'date': datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%dT%H:%M:%SZ'),
        'load_average_at_start': os.getloadavg(),
        'targets': TARGETS,
        'realtime': {},
        'simulated': {},
    }
    for priority in (0, 50) if args.only != 'simulated' else ():
        r = realtime(args.duration, priority, args.spin_margin)
        key = 'normal' if priority == 0 else 'sched_fifo_50'
        result['realtime'][key] = r
        print(f'real time ({key}): {r["steps"]} steps in {r["wall_time_s"]:.1f} s = '
              f'{r["steps_per_s"]:.2f} steps/s; lateness p50 {r["lateness_p50_us"]:.0f} us, '
              f'p99 {r["lateness_p99_us"]:.0f} us, max {r["lateness_max_us"]:.0f} us; period '
              f'jitter p99 {r["period_jitter_p99_us"]:.0f} us; overruns {r["overruns"]}; '
              f'plant CPU {r["cpu_percent"]:.1f} % of one core'
              + ('' if priority == 0 or r['priority_applied'] else ' (SCHED_FIFO refused)'),
              flush=True)
    cases = [(0.001, True), (0.01, True), (0.02, True), (0.05, True), (0.02, False)]
    for sync_period, subscriber in cases if args.only != 'realtime' else ():
        r = simulated(args.sim_duration, sync_period, subscriber)
        key = f'sync_{sync_period * 1e3:g}ms' + ('' if subscriber else '_no_subscriber')
        result['simulated'][key] = r
        got = (f'subscriber got {min(r["received_by_subscriber"].values())} of {r["steps"]} '
               f'per topic' if subscriber else 'no subscriber')
        print(f'simulated (sync every {sync_period * 1e3:g} ms): {r["steps"]} steps in '
              f'{r["wall_time_s"]:.2f} s wall = {r.get("real_time_factor", 0.0):.1f}x real time; '
              f'{r["sync_timeouts"]} sync timeouts; {got}', flush=True)
    (HERE / 'results').mkdir(exist_ok=True)
    out = HERE / 'results' / 'plant.json'
    if args.only and out.is_file():  # keep the other part's figures from an earlier run
        other = 'simulated' if args.only == 'realtime' else 'realtime'
        result[other] = json.loads(out.read_text()).get(other, {})
    out.write_text(json.dumps(result, indent=2) + '\n')
    print(f'wrote {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
