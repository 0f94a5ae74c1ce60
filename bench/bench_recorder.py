# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Recorder benchmark: CPU at the plant's nominal load and the highest lossless throughput.

1. Nominal load: the plant's six topics at 1 kHz each (JointState, 3 x FluidPressure,
   2 x Float64) from a separate publisher process for ``NOMINAL_SECONDS``; the recorder's CPU
   [% of one core] from ``/proc/<pid>/stat`` (utime + stime) over the publishing window, and the
   loss (published minus recorded).
2. Throughput ramp: ``RAMP_TOPICS`` JointState topics (plant-sized messages) at increasing total
   rates, one fresh recorder per level; a level is lossless when the bag holds every published
   message. The publisher is paced, so the achieved rate (sent / publishing time) is what counts.

3. Where the time goes: the recorder's CPU per message split by thread (the Python main thread
   taking and writing, Fast DDS's receive threads ``dds.*``) in both nominal runs, and in this
   process the cost per call of each step of the take/write path: ``take_message`` of queued raw
   messages, ``BagWriter.write`` one by one, ``BagWriter.write_many`` in batches (MCAP records,
   indexes, chunk compression included), the header-stamp extraction of the loss check.

``BENCH_QUICK=1``: 3 s nominal runs, two ramp levels (a check that the script works, not
figures). Prints the figures and writes ``bench/results/recorder.json``.
"""

import json
import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile
import time

from benchutil import write_results
from hydraulic_axis.bag import open_bag
from hydraulic_axis.testing import executable, isolated_domain, wait_for

HERE = Path(__file__).resolve().parent

QUICK = os.environ.get('BENCH_QUICK', '') not in ('', '0')
NOMINAL_SECONDS = 3.0 if QUICK else 10.0
RAMP_TOPICS = 10
RAMP_SECONDS = 2.0 if QUICK else 5.0
RAMP_RATES = ((10_000, 30_000) if QUICK else
              (10_000, 20_000, 30_000, 40_000, 50_000, 60_000))  # total [messages/s]
TARGET_CPU = 20.0  # [% of one core]
TARGET_RATE = 20_000  # [messages/s]


def cpu_seconds(pid):
    """utime + stime of a process [s]."""
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def thread_cpu(pid):
    """Thread name -> utime + stime [s] of every thread of a process (names summed)."""
    out = {}
    for tid in os.listdir(f'/proc/{pid}/task'):
        try:
            with open(f'/proc/{pid}/task/{tid}/stat') as f:
                raw = f.read()
        except OSError:
            continue
        name = raw[raw.index('(') + 1:raw.rindex(')')]
        name = 'dds' if name.startswith('dds.') else ('main' if name in (
            'recorder_node', 'python') else name)
        fields = raw.rsplit(')', 1)[1].split()
        out[name] = out.get(name, 0.0) + (int(fields[11]) + int(fields[12])) / os.sysconf(
            'SC_CLK_TCK')
    return out


def path_costs(n=20000):
    """CPU per message [us] of the steps of the take/write path (this thread's CPU time).

    Thread CPU time, not wall time, so that a loaded machine inflates the figures less.
    """
    import rclpy
    from rclpy.qos import QoSProfile
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    from hydraulic_axis.bag import BagWriter
    from hydraulic_axis.bag.losses import header_stamps
    from hydraulic_axis.nodes.recorder.node import _take_all
    from hydraulic_axis.ros.util import ManualCallbackGroup

    data = serialize_message(JointState(name=['piston'], position=[0.1], velocity=[0.2],
                                        effort=[3.0e4]))
    out = {}
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        node = rclpy.create_node('path_costs', context=ctx)
        sub = node.create_subscription(JointState, 'costs', lambda m: None,
                                       QoSProfile(depth=5000),
                                       callback_group=ManualCallbackGroup(), raw=True)
        pub = node.create_publisher(JointState, 'costs', QoSProfile(depth=5000))
        wait_for(lambda: sub.get_publisher_count() == 1, 10, what='the cost subscription')
        taken = spent = 0
        while taken < n:
            for _ in range(2000):
                pub.publish(data)
            time.sleep(0.05)
            t0 = time.thread_time()
            datas, _ = _take_all(sub)
            spent += time.thread_time() - t0
            taken += len(datas)
        out['take_message_us'] = 1e6 * spent / taken
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
    work = tempfile.mkdtemp(prefix='bench_recorder_costs_')
    try:
        writer = BagWriter(Path(work) / 'one')
        writer.add_topic('/costs', 'sensor_msgs/msg/JointState')
        t0 = time.thread_time()
        for i in range(n):
            writer.write('/costs', data, i * 50_000, i * 50_000)
        writer.flush()
        out['write_us'] = 1e6 * (time.thread_time() - t0) / n   # without close's fsync
        writer.close()
        writer = BagWriter(Path(work) / 'batch')
        writer.add_topic('/costs', 'sensor_msgs/msg/JointState')
        batch = 200
        datas = [data] * batch
        t0 = time.thread_time()
        for k in range(n // batch):
            times = list(range(k * batch * 50_000, (k + 1) * batch * 50_000, 50_000))
            writer.write_many('/costs', datas, times, times)
        writer.flush()
        out['write_many_us'] = 1e6 * (time.thread_time() - t0) / n
        writer.close()
        t0 = time.thread_time()
        for _ in range(n // batch):
            header_stamps(datas)
        out['stamp_check_us'] = 1e6 * (time.thread_time() - t0) / n
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return out


def hosted(workdir, steps):
    """The recorder hosted in this process (one context and executor with the publisher).

    The plant profile's six topics, ``steps`` messages each, published as fast as the loop
    goes, the executor turned every 20 steps. Returns process CPU per message [us] with the
    hosted recorder and with no subscriber at all (the publishing alone), and the loss.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile
    from rclpy.serialization import serialize_message

    from hydraulic_axis.nodes.recorder.node import RecorderNode
    from hydraulic_axis.ros.msgtypes import import_message_class
    from hydraulic_axis.testing import traffic as load_publisher

    topics = load_publisher.topic_list('plant')
    payloads = [[serialize_message(load_publisher.make_message(t, k, i)) for i in range(steps)]
                for k, (_, t) in enumerate(topics)]
    out = {}
    for case in ('publishing_alone', 'hosted_recorder'):
        ctx = rclpy.Context()
        rclpy.init(context=ctx)
        try:
            host = rclpy.create_node('host', namespace='/hydraulic_axis', context=ctx)
            pubs = [host.create_publisher(import_message_class(t), name, QoSProfile(depth=1000))
                    for name, t in topics]
            executor = SingleThreadedExecutor(context=ctx)
            executor.add_node(host)
            rec = None
            if case == 'hosted_recorder':
                rec = RecorderNode(context=ctx, namespace='/hydraulic_axis',
                                   parameter_overrides=[Parameter(
                                       'output', value=str(Path(workdir) / 'hosted'))])
                executor.add_node(rec)
                wait_for(lambda: executor.spin_once(timeout_sec=0.05) or all(
                    p.get_subscription_count() for p in pubs), 20, what='the hosted recorder')
            cpu0 = time.process_time()
            for i in range(steps):
                for pub, data in zip(pubs, payloads):
                    pub.publish(data[i])
                if i % 20 == 0:
                    executor.spin_once(timeout_sec=0.0)
            if rec is not None:
                deadline = time.monotonic() + 30
                while (sum(rec.counts.values()) < len(topics) * steps
                       and time.monotonic() < deadline):
                    executor.spin_once(timeout_sec=0.01)
            cpu1 = time.process_time()
            out[f'{case}_cpu_us_per_message'] = 1e6 * (cpu1 - cpu0) / (len(topics) * steps)
            if rec is not None:
                rec.close()
                out['hosted_lost'] = len(topics) * steps - sum(rec.counts.values())
                out['hosted_lost_by_account'] = rec.losses.total
                rec.destroy_node()
            executor.shutdown()
            host.destroy_node()
        finally:
            rclpy.try_shutdown(context=ctx)
    out['hosted_recorder_cost_us_per_message'] = (out['hosted_recorder_cpu_us_per_message']
                                                  - out['publishing_alone_cpu_us_per_message'])
    return out


def run_level(env, workdir, name, publisher_args, publishers=1, sim_time=False):
    """One recorder and ``publishers`` publisher processes; returns the figures of the run."""
    bag = Path(workdir) / name
    log = open(Path(workdir) / f'{name}.log', 'wb')
    rec = subprocess.Popen([executable('recorder_node'), '--ros-args', '-r',
                            '__ns:=/hydraulic_axis', '-p', f'output:={bag}', '-p',
                            f'use_sim_time:={str(sim_time).lower()}'],
                           env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        wait_for(lambda: b'recording into' in Path(log.name).read_bytes(), 30,
                 what='the recorder to start')
        pubs = [subprocess.Popen(
            [sys.executable, '-m', 'hydraulic_axis.testing.traffic', '--namespace',
             f'/hydraulic_axis/p{k}' if publishers > 1 else '/hydraulic_axis',
             *map(str, publisher_args)], env=env, stdout=subprocess.PIPE, text=True)
            for k in range(publishers)]
        started = [json.loads(p.stdout.readline())['started'] for p in pubs]
        cpu0, wall0 = cpu_seconds(rec.pid), time.monotonic()
        threads0 = thread_cpu(rec.pid)
        results = [json.loads(p.stdout.readline()) for p in pubs]
        cpu1, wall1 = cpu_seconds(rec.pid), time.monotonic()
        threads1 = thread_cpu(rec.pid)
        for p in pubs:
            p.wait(30)
        rec.send_signal(2)
        rec.wait(30)
    finally:
        if rec.poll() is None:
            rec.kill()
        log.close()
    published = sum(sum(r['published'].values()) for r in results)
    elapsed = max(r['elapsed'] for r in results) + (max(started) - min(started))
    opened = open_bag(bag)
    recorded = sum(t.count for topic, t in opened.topics.items() if topic != '/clock')
    account = opened.losses()
    size = sum(os.path.getsize(f) for f in bag.glob('*.mcap'))
    payload = sum(r['sent_bytes'] for r in results)
    return {
        'published': published,
        'recorded': recorded,
        'lost': published - recorded,
        'achieved_rate_msgs_per_s': published / elapsed,
        'payload_mb_per_s': payload / elapsed / 1e6,
        'bag_mb_per_s': size / elapsed / 1e6,
        'recorder_cpu_percent': 100.0 * (cpu1 - cpu0) / (wall1 - wall0),
        'recorder_exit': rec.returncode,
        'lost_by_account': account.subset(
            [t for t in account.topics if t != '/clock']).total,
        'recorder_cpu_us_per_message_by_thread': {
            name: 1e6 * (threads1[name] - threads0.get(name, 0.0)) / max(published, 1)
            for name in threads1 if threads1[name] - threads0.get(name, 0.0) > 0},
    }


def main():
    workdir = tempfile.mkdtemp(prefix='bench_recorder_')
    try:
        with isolated_domain() as env:
            count = int(NOMINAL_SECONDS * 1000)
            nominal = run_level(env, workdir, 'nominal',
                                ['--profile', 'plant', '--rate', 1000, '--count', count,
                                 '--linger', 0.5])
            print(f'nominal 6 topics x 1 kHz, {NOMINAL_SECONDS:g} s: recorder CPU '
                  f'{nominal["recorder_cpu_percent"]:.1f} % of one core, '
                  f'{nominal["recorded"]}/{nominal["published"]} messages recorded', flush=True)
            sim = run_level(env, workdir, 'nominal_sim_time',
                            ['--profile', 'plant', '--rate', 1000, '--count', count,
                             '--linger', 0.5, '--clock', 10], sim_time=True)
            print(f'same with use_sim_time and /clock at 100 Hz: recorder CPU '
                  f'{sim["recorder_cpu_percent"]:.1f} % of one core, '
                  f'{sim["recorded"]}/{sim["published"]} messages recorded', flush=True)
            for case in (nominal, sim):
                split = ', '.join(f'{k} {v:.1f}' for k, v in sorted(
                    case['recorder_cpu_us_per_message_by_thread'].items()))
                print(f'  CPU per message by thread [us]: {split}; lost by the account in '
                      f'the bag: {case["lost_by_account"]}', flush=True)
            ramp = []
            for total in RAMP_RATES:
                per_topic = total / RAMP_TOPICS
                publishers = 1 if total <= 40_000 else 2
                topics = RAMP_TOPICS // publishers
                level = run_level(env, workdir, f'ramp_{total}', [
                    '--profile', 'joint_states', '--topics', topics, '--rate', per_topic,
                    '--count', int(per_topic * RAMP_SECONDS), '--depth',
                    int(per_topic * RAMP_SECONDS), '--linger', 0.5], publishers)
                level['requested_rate_msgs_per_s'] = total
                level['publishers'] = publishers
                ramp.append(level)
                print(f'requested {total:6d} msg/s: achieved '
                      f'{level["achieved_rate_msgs_per_s"]:8.0f} msg/s, '
                      f'{level["payload_mb_per_s"]:.2f} MB/s payload, lost {level["lost"]}, '
                      f'recorder CPU {level["recorder_cpu_percent"]:.0f} %', flush=True)
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    costs = path_costs(5000 if QUICK else 20000)
    with isolated_domain():
        workdir = tempfile.mkdtemp(prefix='bench_recorder_hosted_')
        try:
            in_process = hosted(workdir, 2000 if QUICK else 10000)
        finally:
            shutil.rmtree(workdir, ignore_errors=True)
    remote = sum(nominal['recorder_cpu_us_per_message_by_thread'].values())
    cost = in_process['hosted_recorder_cost_us_per_message']
    print(f'hosted in the publishing process: recorder {cost:.1f} us CPU per message '
          f'(publishing alone '
          f'{in_process["publishing_alone_cpu_us_per_message"]:.1f}), lost '
          f'{in_process["hosted_lost"]}; in its own process (nominal run): {remote:.1f} us',
          flush=True)
    print('take/write path, cost per message [us]: ' + ', '.join(
        f'{k[:-3]} {v:.2f}' for k, v in costs.items()), flush=True)
    lossless = [r for r in ramp if r['lost'] == 0 and r['recorder_exit'] == 0]
    best = max(lossless, key=lambda r: r['achieved_rate_msgs_per_s'], default=None)
    figures = {
        'nominal_load': '6 topics x 1 kHz (plant profile)',
        'nominal_recorder_cpu_percent': nominal['recorder_cpu_percent'],
        'nominal_lost': nominal['lost'],
        'nominal_published': nominal['published'],
        'nominal_sim_time_recorder_cpu_percent': sim['recorder_cpu_percent'],
        'nominal_sim_time_lost': sim['lost'],
        'max_lossless_rate_msgs_per_s': best['achieved_rate_msgs_per_s'] if best else 0.0,
        'max_lossless_payload_mb_per_s': best['payload_mb_per_s'] if best else 0.0,
        'max_lossless_bag_mb_per_s': best['bag_mb_per_s'] if best else 0.0,
        'target_cpu_percent': TARGET_CPU,
        'target_rate_msgs_per_s': TARGET_RATE,
        'meets_cpu_target': nominal['lost'] == 0 and (
            nominal['recorder_cpu_percent'] <= TARGET_CPU),
        'meets_rate_target': bool(best) and best['achieved_rate_msgs_per_s'] >= TARGET_RATE,
        'path_costs_us_per_message': costs,
        'in_process': in_process,
        'quick': QUICK,
        'ramp': ramp,
        'nominal': nominal,
        'nominal_sim_time': sim,
    }
    print(f'highest lossless rate: {figures["max_lossless_rate_msgs_per_s"]:.0f} msg/s '
          f'({figures["max_lossless_payload_mb_per_s"]:.2f} MB/s payload); nominal CPU '
          f'{figures["nominal_recorder_cpu_percent"]:.1f} % (targets: <= {TARGET_CPU:g} %, '
          f'>= {TARGET_RATE} msg/s)')
    write_results('recorder', figures)
    return 0


if __name__ == '__main__':
    sys.exit(main())
