# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Benchmark of plant_node: the real-time step loop and the simulated-clock speed.

Real-time mode, ``--duration`` s (60 by default) with valve_command_node and a subscriber to
every output running, repeated ``--runs`` times (3 by default; the figures are given as ranges
over the runs): steps/s, lateness of the step starts against their absolute deadlines and
period jitter (p50/p99/max, from the step loop's own histograms written at shutdown), overruns
(steps started more than one period late), CPU of the plant process (% of one core,
/proc/<pid>/stat). Run with normal scheduling and with ``thread_priority:=50`` (SCHED_FIFO,
what ``hydraulic-axis run`` uses; refused without CAP_SYS_NICE, which the result records), and
``plant_with_recorder`` as ``hydraulic-axis run`` starts it (every output recorded in memory, no
DDS subscriber, so lazy publishing hands nothing to the middleware), normal scheduling.

Simulated-clock mode (``--sim-duration`` s of simulated time, sync periods 100 ms as ``run``
uses and 20 ms, the node's default,
``real_time_factor`` 0): plant + valve_command_node (use_sim_time) + a consumer of every
output, real-time factor, CPU and the flow control's waits for acknowledgements:

* ``composed``: ``plant_with_recorder``, the recorder in the plant's process taking the outputs
  in memory (what ``hydraulic-axis run`` runs); the messages are counted from the bag read
  back (hydraulic_axis.bag.Bag.read_topic), not from its metadata: lossless means every step
  of every output is in the bag;
* ``recorder``: the package's recorder_node in a process of its own recording every topic under
  use_sim_time through DDS subscriptions; counted from the bag in the same way;
* ``observer``: a Python subscriber in this process (hydraulic_axis.testing.Observer);
* ``none``: no consumer, the plant's own ceiling.

The floor of this machine (``floor``, no ROS at all, in this process): a thread that wakes at
1 kHz absolute deadlines exactly as the step loop does (timer slack 1 ns, sleep to
``spin_margin`` before the deadline, busy-wait the rest) and does nothing, or only
``Plant.step`` of the paper_simulation preset moving; its CPU (% of a core, thread CPU time)
and its wake-up lateness. On a VM every wake-up from an idle vCPU costs CPU in the guest
kernel and leaves the caches cold, so these are what any 1 kHz loop pays before it publishes.

Load averages are recorded before and after every case: figures from a loaded machine (other
test runs on the 2 cores) are not comparable; rerun when ``uptime`` is quiet.

Quick mode (``--quick`` or ``BENCH_QUICK=1``): 4 s real-time runs, 5 s simulated, for checking
that the benchmark works; its figures are not the ones to quote.

Prints the figures and a markdown table, writes bench/results/plant.json.
"""

import argparse
import datetime
import json
import os
from pathlib import Path
import platform
import sys
import tempfile
import time

from std_msgs.msg import Float64

from hydraulic_axis.testing import isolated_domain, NodeProcess, Observer, plant_topics, wait_for

HERE = Path(__file__).resolve().parent

NS = '/hydraulic_axis'
START = 60.0
TARGETS = {'lateness_p99_us': 200.0, 'cpu_percent': 12.0, 'real_time_factor': 20.0}
CONSUMERS = ('composed', 'recorder', 'observer', 'none')


def cpu_seconds(pid):
    """utime + stime of a process [s]."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def load():
    return [round(x, 2) for x in os.getloadavg()]


def realtime(duration, priority, spin_margin=None, composed=False):
    """One real-time run: plant_node with a subscriber to every output, or (``composed``)
    plant_with_recorder recording every output in memory with no DDS subscriber, as
    ``hydraulic-axis run`` runs it."""
    work = Path(tempfile.mkdtemp(prefix='bench_plant_'))
    stats_file = work / 'stats.json'
    reps = max(1, int(duration // 2))
    load_before = load()
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        if not composed:
            for topic, msg_type in plant_topics().items():
                obs.subscribe(topic, msg_type, raw=True)
        ros_args = ['-r', f'__ns:={NS}', '-p', f'stats_file:={stats_file}',
                    '-p', f'thread_priority:={priority}']
        if spin_margin is not None:
            ros_args += ['-p', f'spin_margin:={spin_margin}']
        if composed:
            ros_args += ['-p', f'output:={work / "bag"}']
        plant = NodeProcess('plant_with_recorder' if composed else 'plant_node', env=env,
                            ros_args=ros_args)
        valve = None
        try:
            if composed:
                wait_for(lambda: 'recording /' in plant.output(), START, what='the recorder')
            else:
                obs.wait_for_count('joint_states', 100, timeout=START)
            valve = NodeProcess('valve_command_node', env=env, ros_args=[
                '-r', f'__ns:={NS}', '-p', 'start_delay:=0.5', '-p', 'on_time:=1.0',
                '-p', 'pause:=1.0', '-p', f'repetitions:={reps}', '-p', 'direction:=alternate'])
            wait_for(lambda: 'program started' in valve.output(), START, what='the valve node')
            obs.clear()
            cpu0, wall0 = cpu_seconds(plant.pid), time.monotonic()
            time.sleep(duration)
            cpu1, wall1 = cpu_seconds(plant.pid), time.monotonic()
            received = None if composed else {topic: obs.count(topic) for topic in plant_topics()}
        finally:
            if valve is not None:
                valve.stop()
            status = plant.stop()
        log = plant.output()
    if status != 0:
        raise RuntimeError(f'plant exited with {status}:\n{log}')
    stats = json.loads(stats_file.read_text())
    if composed:
        from hydraulic_axis.bag import open_bag
        bag = open_bag(work / 'bag')
        received = {topic: len(bag.read_topic(f'{NS}/{topic}').data) for topic in plant_topics()}
        stats['bag_losses'] = bag.losses().total
    stats['cpu_percent'] = 100.0 * (cpu1 - cpu0) / (wall1 - wall0)
    stats['measured_wall_s'] = wall1 - wall0
    stats['received_by_subscriber'] = received
    stats['thread_priority'] = priority
    stats['priority_applied'] = priority > 0 and 'SCHED_FIFO not permitted' not in log
    stats['spin_margin_s'] = spin_margin
    stats['load_average_before'], stats['load_average_after'] = load_before, load()
    return stats


FLOOR_CASES = ('sleep only', 'sleep + Plant.step')


def floor(duration, spin_margin_s, work, priority=0):
    """CPU [% of a core] and lateness [us] of a bare 1 kHz loop (see the module docstring);
    ``priority`` > 0: the loop's thread asks for SCHED_FIFO (as the plant's stepping thread)."""
    import ctypes
    import threading

    import numpy as np

    from hydraulic_axis.model import load_preset, Plant

    plant = Plant(load_preset('paper_simulation')) if work else None
    if plant is not None:
        plant.step(0.0)
    result = {}

    def loop():
        try:
            ctypes.CDLL(None).prctl(29, ctypes.c_ulong(1), 0, 0, 0)
        except (OSError, AttributeError):
            pass
        if priority > 0:
            try:
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
                result['fifo'] = True
            except OSError:
                result['fifo'] = False
        clock, sleep = time.monotonic_ns, time.sleep
        margin = int(spin_margin_s * 1e9)
        steps = int(duration * 1000)
        late = np.empty(steps, dtype=np.int64)
        cpu0 = time.thread_time()
        deadline = clock() + 1_000_000
        for k in range(steps):
            now = clock()
            if now < deadline - margin:
                sleep((deadline - margin - now) * 1e-9)
            now = clock()
            while now < deadline:
                now = clock()
            late[k] = now - deadline
            if plant is not None:
                plant.step(1.0 if (k // 500) % 2 else -1.0)
            deadline += 1_000_000
        cpu = time.thread_time() - cpu0
        result.update(cpu_percent=100.0 * cpu / (steps * 1e-3),
                      lateness_p50_us=float(np.percentile(late, 50)) * 1e-3,
                      lateness_p99_us=float(np.percentile(late, 99)) * 1e-3,
                      lateness_max_us=float(late.max()) * 1e-3)

    load_before = load()
    thread = threading.Thread(target=loop)
    thread.start()
    thread.join()
    result['spin_margin_s'] = spin_margin_s
    result['load_average_before'], result['load_average_after'] = load_before, load()
    return result


def _recorder_subscribed(obs, topics):
    return all(any(i.node_name == 'recorder'
                   for i in obs.node.get_subscriptions_info_by_topic(f'{NS}/{t}'))
               for t in topics)


def simulated(sim_duration, sync_period, consumer):
    """One simulated-clock run with ``consumer`` in CONSUMERS; the plant's stats + CPU."""
    from hydraulic_axis.bag import Bag

    work = Path(tempfile.mkdtemp(prefix='bench_plant_sim_'))
    stats_file = work / 'stats.json'
    reps = max(1, int((sim_duration - 1.0) // 2))
    load_before = load()
    recorder = valve = None
    received = None
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        subs = []
        if consumer == 'observer':
            subs = [obs.subscribe(topic, msg_type, raw=True)
                    for topic, msg_type in plant_topics().items()]
            obs.subscribe('valve_command', Float64, raw=True)
        elif consumer == 'recorder':
            recorder = NodeProcess('recorder_node', env=env, ros_args=[
                '-r', f'__ns:={NS}', '-p', 'use_sim_time:=true',
                '-p', f'output:={work / "bag"}'])
            wait_for(lambda: ('recorder', NS) in obs.node.get_node_names_and_namespaces(),
                     START, what='the recorder')
        extra = []
        if consumer == 'composed':
            params = work / 'recorder.yaml'
            params.write_text('/**/recorder:\n  ros__parameters:\n    use_sim_time: true\n')
            extra = ['--params-file', str(params), '-p', f'output:={work / "bag"}']
        plant = NodeProcess('plant_with_recorder' if consumer == 'composed' else 'plant_node',
                            env=env, ros_args=[
                                '-r', f'__ns:={NS}', '-p', 'clock_mode:=simulated',
                                '-p', f'stats_file:={stats_file}',
                                '-p', f'sync_period:={sync_period}'] + extra)
        try:
            wait_for(lambda: 'plant ready' in plant.output(), START, what='the plant')
            for sub in subs:
                obs.wait_for_matched(sub, timeout=START)
            if recorder is not None:
                wait_for(lambda: _recorder_subscribed(obs, plant_topics()), START,
                         what='the recorder to subscribe to the plant')
            cpu0 = cpu_seconds(plant.pid)
            own0 = time.process_time()
            rec0 = cpu_seconds(recorder.pid) if recorder is not None else 0.0
            valve = NodeProcess('valve_command_node', env=env, ros_args=[
                '-r', f'__ns:={NS}', '-p', 'use_sim_time:=true', '-p', f'repetitions:={reps}',
                '-p', 'shutdown_when_done:=true', '-p', 'hold_time:=1.0',
                '-p', f'wait_for_subscribers:={1 if consumer == "none" else 2}'])
            if valve.wait(timeout=START + 10 * sim_duration) != 0:
                raise RuntimeError(valve.output())
            cpu1 = cpu_seconds(plant.pid)
            own1 = time.process_time()
            rec1 = cpu_seconds(recorder.pid) if recorder is not None else 0.0
            time.sleep(0.5)
            if consumer == 'observer':
                obs.drain()  # what is still queued in the observer's subscriptions
                received = {topic: obs.count(topic) for topic in plant_topics()}
                states = [r.msg for r in obs.messages('joint_states')]
        finally:
            if valve is not None:
                valve.stop()
            status = plant.stop()
            rec_status = recorder.stop() if recorder is not None else 0
        log = plant.output()
    if status != 0:
        raise RuntimeError(f'plant exited with {status}:\n{log}')
    if rec_status != 0:
        raise RuntimeError(f'recorder exited with {rec_status}:\n{recorder.output()}')
    if consumer in ('recorder', 'composed'):
        bag = Bag(work / 'bag')
        data = {topic: bag.read_topic(f'{NS}/{topic}').data if f'{NS}/{topic}' in bag.topics
                else [] for topic in plant_topics()}
        received = {topic: len(messages) for topic, messages in data.items()}
        states = data['joint_states']
    stats = json.loads(stats_file.read_text())
    if consumer != 'none':
        stats['missing_joint_states_ms'] = _missing(states, stats['steps'])
        stats['lossless'] = not stats['missing_joint_states_ms'] and \
            min(received.values()) == max(received.values()) == stats['steps']
    stats['sync_period_s'] = sync_period
    stats['consumer'] = consumer
    stats['received_by_consumer'] = received
    span = stats['wall_time_s']  # the stepping (the valve node's start-up is idle time)
    stats['plant_cpu_percent'] = 100.0 * (cpu1 - cpu0) / span
    if consumer == 'recorder':
        stats['recorder_cpu_percent'] = 100.0 * (rec1 - rec0) / span
    elif consumer == 'observer':
        stats['observer_process_cpu_percent'] = 100.0 * (own1 - own0) / span
    stats['load_average_before'], stats['load_average_after'] = load_before, load()
    return stats


def _missing(serialized_states, steps):
    """Stamps [ms] in 0 .. steps-1 that no joint_states message carries (at most 20)."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from hydraulic_axis.testing import stamp_ns

    seen = {stamp_ns(deserialize_message(data, JointState)) // 1_000_000
            for data in serialized_states}
    return sorted(set(range(steps)) - seen)[:20]


def _range(runs, key, fmt='.0f'):
    values = [r[key] for r in runs]
    lo, hi = min(values), max(values)
    return f'{lo:{fmt}}' if f'{lo:{fmt}}' == f'{hi:{fmt}}' else f'{lo:{fmt}}–{hi:{fmt}}'


def table(result) -> str:
    """bench/README.md's benchmark table (markdown) from a result dict (ranges over the runs)."""
    lines = ['| case | steps/s | lateness p50 / p99 / max [µs] | period jitter p99 [µs] | '
             'overruns | plant CPU [% of a core] | real-time factor |',
             '| --- | --- | --- | --- | --- | --- | --- |']
    for key, case in result['realtime'].items():
        runs = case['runs']
        name = {'normal': 'real time, normal scheduling',
                'composed_normal': 'real time, plant_with_recorder (as `run`), normal '
                                   'scheduling'}.get(
            key, f'real time, SCHED_FIFO {runs[0]["thread_priority"]}')
        lines.append(f'| {name} ({len(runs)} runs) | {_range(runs, "steps_per_s", ".2f")} | '
                     f'{_range(runs, "lateness_p50_us")} / {_range(runs, "lateness_p99_us")} / '
                     f'{_range(runs, "lateness_max_us")} | '
                     f'{_range(runs, "period_jitter_p99_us")} | {_range(runs, "overruns")} | '
                     f'{_range(runs, "cpu_percent", ".1f")} | – |')
    for key, case in result.get('floor', {}).items():
        runs = case['runs']
        lines.append(f'| floor: {key} ({len(runs)} runs, no ROS) | – | '
                     f'{_range(runs, "lateness_p50_us")} / {_range(runs, "lateness_p99_us")} / '
                     f'{_range(runs, "lateness_max_us")} | – | – | '
                     f'{_range(runs, "cpu_percent", ".1f")} | – |')
    for key, r in result['simulated'].items():
        got = r['received_by_consumer']
        lost = '' if got is None else \
            f', {r["steps"] - min(got.values())} lost' if min(got.values()) < r['steps'] else \
            ', none lost'
        lines.append(f'| simulated clock, sync {r["sync_period_s"] * 1e3:g} ms, consumer '
                     f'{r["consumer"]}{lost} | {r["steps_per_s"]:.0f} | – | – | – | '
                     f'{r["plant_cpu_percent"]:.0f} | {r.get("real_time_factor", 0.0):.1f}× |')
    return '\n'.join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=60.0,
                        help='real-time run length [s] (default 60)')
    parser.add_argument('--sim-duration', type=float, default=40.0,
                        help='simulated run length [s] (default 40)')
    parser.add_argument('--only', choices=('realtime', 'simulated', 'floor'), default=None)
    parser.add_argument('--spin-margin', type=float, default=None,
                        help="plant spin_margin [s] (default: the node's)")
    parser.add_argument('--sync-periods', type=float, nargs='+', default=[0.1, 0.02],
                        help='simulated mode sync periods [s] (default 0.1, as hydraulic-axis '
                             "run uses, and 0.02, the node's default)")
    parser.add_argument('--consumers', nargs='+', choices=CONSUMERS, default=list(CONSUMERS),
                        help='simulated mode consumers (default: all)')
    parser.add_argument('--runs', type=int, default=3,
                        help='real-time runs per scheduling case (default 3)')
    parser.add_argument('--quick', action='store_true',
                        default=os.environ.get('BENCH_QUICK', '') not in ('', '0'),
                        help='short runs for checking (also BENCH_QUICK=1)')
    parser.add_argument('--output', type=Path, default=HERE / 'results' / 'plant.json')
    args = parser.parse_args(argv)
    if args.quick:
        args.duration, args.sim_duration = min(args.duration, 4.0), min(args.sim_duration, 5.0)
    result = {
        'machine': {'processor': platform.processor() or platform.machine(),
                    'platform': platform.platform(), 'cpus': os.cpu_count()},
        'date': datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%dT%H:%M:%SZ'),
        'load_average_at_start': load(),
        'quick': args.quick,
        'targets': TARGETS,
        'realtime': {},
        'simulated': {},
        'floor': {},
    }
    margins = sorted({0.0, 1e-4 if args.spin_margin is None else args.spin_margin})
    for case in FLOOR_CASES if args.only in (None, 'floor') else ():
        for margin in margins:
            runs = [floor(min(args.duration, 10.0), margin, case != 'sleep only')
                    for _ in range(args.runs)]
            key = f'{case}, spin margin {margin * 1e6:g} us'
            result['floor'][key] = {'runs': runs, 'range': {
                name: [min(r[name] for r in runs), max(r[name] for r in runs)]
                for name in ('cpu_percent', 'lateness_p50_us', 'lateness_p99_us')}}
            rng = result['floor'][key]['range']
            print(f'floor ({key}, {args.runs} runs): CPU {rng["cpu_percent"][0]:.1f}-'
                  f'{rng["cpu_percent"][1]:.1f} % of a core, lateness p50 '
                  f'{rng["lateness_p50_us"][0]:.0f}-{rng["lateness_p50_us"][1]:.0f} us, p99 '
                  f'{rng["lateness_p99_us"][0]:.0f}-{rng["lateness_p99_us"][1]:.0f} us; load '
                  f'{runs[0]["load_average_before"]}', flush=True)
    cases = ((0, False, 'normal'), (50, False, 'sched_fifo_50'),
             (0, True, 'composed_normal'))
    for priority, composed, key in cases if args.only in (None, 'realtime') else ():
        runs = []
        for index in range(args.runs):
            r = realtime(args.duration, priority, args.spin_margin, composed)
            runs.append(r)
            print(f'real time ({key}, run {index + 1}/{args.runs}): {r["steps"]} steps in '
                  f'{r["wall_time_s"]:.1f} s = {r["steps_per_s"]:.2f} steps/s; lateness p50 '
                  f'{r["lateness_p50_us"]:.0f} us, p99 {r["lateness_p99_us"]:.0f} us, max '
                  f'{r["lateness_max_us"]:.0f} us; period jitter p50 '
                  f'{r["period_jitter_p50_us"]:.0f} us, p99 {r["period_jitter_p99_us"]:.0f} us; '
                  f'overruns {r["overruns"]}; plant CPU {r["cpu_percent"]:.1f} % of one core; '
                  f'load {r["load_average_before"]}'
                  + ('' if priority == 0 or r['priority_applied'] else ' (SCHED_FIFO refused)'),
                  flush=True)
        result['realtime'][key] = {'runs': runs, 'range': {
            name: [min(r[name] for r in runs), max(r[name] for r in runs)]
            for name in ('lateness_p50_us', 'lateness_p99_us', 'lateness_max_us', 'overruns',
                         'cpu_percent', 'period_jitter_p99_us', 'steps_per_s')}}
        rng = result['realtime'][key]['range']
        print(f'real time ({key}) over {args.runs} runs: lateness p99 '
              f'{rng["lateness_p99_us"][0]:.0f}-{rng["lateness_p99_us"][1]:.0f} us (target <= '
              f'{TARGETS["lateness_p99_us"]:g}), plant CPU {rng["cpu_percent"][0]:.1f}-'
              f'{rng["cpu_percent"][1]:.1f} % (target <= {TARGETS["cpu_percent"]:g})', flush=True)
    for sync_period in args.sync_periods if args.only in (None, 'simulated') else ():
        for consumer in args.consumers:
            r = simulated(args.sim_duration, sync_period, consumer)
            key = f'sync_{sync_period * 1e3:g}ms_{consumer}'
            result['simulated'][key] = r
            got = r['received_by_consumer']
            got = 'no consumer' if got is None else \
                f'{consumer} got {min(got.values())} of {r["steps"]} per topic'
            extra = (f', recorder CPU {r["recorder_cpu_percent"]:.0f} %'
                     if 'recorder_cpu_percent' in r else
                     f', observer process CPU {r["observer_process_cpu_percent"]:.0f} %'
                     if 'observer_process_cpu_percent' in r else '')
            if 'lossless' in r:
                got += (' (counted from the bag: ' if consumer in ('recorder', 'composed')
                        else ' (') + \
                    ('lossless)' if r['lossless'] else 'MESSAGES LOST)')
            print(f'simulated (sync {sync_period * 1e3:g} ms, consumer {consumer}): '
                  f'{r["steps"]} steps in {r["wall_time_s"]:.2f} s wall = '
                  f'{r.get("real_time_factor", 0.0):.1f}x real time; plant CPU '
                  f'{r["plant_cpu_percent"]:.0f} %{extra}; {r["sync_timeouts"]} sync timeouts; '
                  f'flow control waited {r["ack_wait_total_s"]:.3f} s in {r["ack_waits"]} waits, '
                  f'the command answers {r["sync_wait_total_s"]:.3f} s; '
                  f'{got}; load {r["load_average_before"]}', flush=True)
    result['load_average_at_end'] = load()
    out = args.output
    out.parent.mkdir(parents=True, exist_ok=True)
    if args.only and out.is_file():  # keep the other parts' figures from an earlier run
        earlier = json.loads(out.read_text())
        for other in ('realtime', 'simulated', 'floor'):
            if other != args.only:
                result[other] = earlier.get(other, {})
    out.write_text(json.dumps(result, indent=2) + '\n')
    print(table(result))
    print(f'wrote {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
