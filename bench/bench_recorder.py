"""Recorder benchmark: CPU at the plant's nominal load and the highest lossless throughput.

1. Nominal load: the plant's six topics at 1 kHz each (JointState, 3 x FluidPressure,
   2 x Float64) from a separate publisher process for ``NOMINAL_SECONDS``; the recorder's CPU
   [% of one core] from ``/proc/<pid>/stat`` (utime + stime) over the publishing window, and the
   loss (published minus recorded).
2. Throughput ramp: ``RAMP_TOPICS`` JointState topics (plant-sized messages) at increasing total
   rates, one fresh recorder per level; a level is lossless when the bag holds every published
   message. The publisher is paced, so the achieved rate (sent / publishing time) is what counts.

Prints the figures and writes ``bench/results/recorder.json``.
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

NOMINAL_SECONDS = 10.0
RAMP_TOPICS = 10
RAMP_SECONDS = 5.0
RAMP_RATES = (10_000, 20_000, 30_000, 40_000, 50_000, 60_000)  # total [messages/s]
TARGET_CPU = 20.0  # [% of one core]
TARGET_RATE = 20_000  # [messages/s]


def cpu_seconds(pid):
    """utime + stime of a process [s]."""
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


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
            [sys.executable, str(HERE / 'load_publisher.py'), '--namespace',
             f'/hydraulic_axis/p{k}' if publishers > 1 else '/hydraulic_axis',
             *map(str, publisher_args)], env=env, stdout=subprocess.PIPE, text=True)
            for k in range(publishers)]
        started = [json.loads(p.stdout.readline())['started'] for p in pubs]
        cpu0, wall0 = cpu_seconds(rec.pid), time.monotonic()
        results = [json.loads(p.stdout.readline()) for p in pubs]
        cpu1, wall1 = cpu_seconds(rec.pid), time.monotonic()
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
    recorded = sum(t.count for topic, t in open_bag(bag).topics.items() if topic != '/clock')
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
