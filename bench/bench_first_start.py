# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Benchmark: the plant's first and second start after ``colcon build``, before and after.

For each source (``--ref``, default ``main``: the package as that git ref has it, and the
working tree), a fresh colcon workspace is built (``colcon build``, the tracked files only,
as a fresh clone has them; no numba cache comes along), then the installed ``plant_node`` is
started ``--starts`` times (default 2) in a row, each with ``stop_after:=1.0`` and a stats
file. Per start: the time from process start to its first log line and to ``plant ready``,
the lateness of the steps in the second after it (the whole run: max, steps more than 1 ms
late; the working tree's plant also reports the first second itself: steps >= 5 ms late),
and whether it compiled. Every start has its load average. ``NUMBA_CACHE_DIR`` is removed from
the environment (numba caches beside the installed files, as on a user's machine).

Prints a table, writes bench/results/first_start.json. ~3 minutes per source on 2 cores.
"""

import argparse
import json
import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile
import threading
import time

from benchutil import write_results

ROOT = Path(__file__).resolve().parents[1]
VENV_BIN = Path(sys.executable).parent


def export(ref, dest):
    """The tracked files of ``ref`` (None: the working tree) into ``dest``."""
    dest.mkdir(parents=True)
    if ref is None:
        files = subprocess.run(['git', 'ls-files'], cwd=ROOT, capture_output=True, text=True,
                               check=True).stdout.split()
        for rel in files:
            if (ROOT / rel).is_file():
                (dest / rel).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(ROOT / rel, dest / rel)
        return
    archive = subprocess.run(['git', 'archive', ref], cwd=ROOT, capture_output=True,
                             check=True).stdout
    subprocess.run(['tar', '-x', '-C', str(dest)], input=archive, check=True)


def build(ws):
    env = dict(os.environ, AMENT_PREFIX_PATH=sys.prefix)
    env.pop('NUMBA_CACHE_DIR', None)
    t0 = time.monotonic()
    out = subprocess.run([str(VENV_BIN / 'colcon'), 'build', '--base-paths', 'src'], cwd=ws,
                         env=env, capture_output=True, text=True, timeout=900)
    if out.returncode:
        raise SystemExit(out.stdout + out.stderr)
    return time.monotonic() - t0


def start(install, domain, stats):
    site = next(install.glob('lib/python3*/site-packages'))
    env = {k: v for k, v in os.environ.items() if k != 'NUMBA_CACHE_DIR'}
    env.update(PYTHONPATH=str(site), AMENT_PREFIX_PATH=f'{install}{os.pathsep}{sys.prefix}',
               ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    load = os.getloadavg()
    t0 = time.monotonic()
    proc = subprocess.Popen([str(install / 'lib' / 'hydraulic_axis' / 'plant_node'),
                             '--ros-args', '-p', 'stop_after:=1.0', '-p', f'stats_file:={stats}'],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines = []

    def read():
        for line in proc.stdout:
            lines.append((time.monotonic() - t0, line.rstrip()))

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    status = proc.wait(timeout=600)
    reader.join(timeout=5)
    ready = next((t for t, line in lines if 'plant ready' in line), None)
    s = json.loads(Path(stats).read_text()) if Path(stats).is_file() else {}
    return {'status': status, 'first_line_s': lines[0][0] if lines else None,
            'ready_s': ready, 'compiled': any('compiling' in line or 'compiled' in line
                                              for _, line in lines),
            'lateness_max_us': s.get('lateness_max_us'), 'overruns': s.get('overruns'),
            'first_second_late_steps': s.get('first_second_late_steps'),
            'first_second_lateness_max_us': s.get('first_second_lateness_max_us'),
            'jit_after_ready': s.get('jit_after_ready'),
            'load_average': load, 'log': [line for _, line in lines][:8]}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--ref', default='main', help='git ref of the "before" package')
    parser.add_argument('--starts', type=int, default=2)
    parser.add_argument('--only', choices=['before', 'after'])
    args = parser.parse_args()
    results = {}
    sources = [('before', args.ref), ('after', None)]
    with tempfile.TemporaryDirectory(prefix='first_start_') as tmp:
        for label, ref in sources:
            if args.only and label != args.only:
                continue
            ws = Path(tmp) / label
            export(ref, ws / 'src' / 'hydraulic_axis')
            load = os.getloadavg()
            build_s = build(ws)
            starts = [start(ws / 'install' / 'hydraulic_axis', 91 + i, ws / f'stats{i}.json')
                      for i in range(args.starts)]
            results[label] = {'ref': ref or 'working tree', 'build_s': build_s,
                              'build_load_average': load, 'starts': starts}
            print(f'{label} ({ref or "working tree"}): colcon build {build_s:.1f} s '
                  f'(load {load[0]:.1f})')
            for i, s in enumerate(starts, 1):
                print(f'  start {i}: first line {s["first_line_s"]:.2f} s, plant ready '
                      f'{s["ready_s"]:.2f} s, compiled {s["compiled"]}, lateness max '
                      f'{s["lateness_max_us"]:.0f} us, overruns {s["overruns"]}, first second '
                      f'>= 5 ms late {s["first_second_late_steps"]}, status {s["status"]}, '
                      f'load {s["load_average"][0]:.1f}')
    write_results('first_start', results)


if __name__ == '__main__':
    main()
