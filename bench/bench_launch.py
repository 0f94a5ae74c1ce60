# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The first ``ros2 launch`` after a fresh ``colcon build`` and the second, as a user runs them.

Each run builds the package in a new colcon workspace, then runs
``ros2 launch hydraulic_axis lab_bench.launch.py`` (README; real time, the valve program of 3 s
of plant time) twice in a row in one directory, in bash after ``source install/setup.bash``, in an
isolated ROS domain. Per launch: plant ready after its process started (the process's start time
from /proc, the ``plant ready`` line's own log stamp), the plant's first log line after its start,
and the whole command (bash, source, ros2 launch until it ends by itself). Needs the ROS 2 tools
(``make ros-tools``); writes bench/results/launch.json.

    .venv/bin/python bench/bench_launch.py [--runs N] [--clock-mode realtime|simulated]
"""

import argparse
import os
from pathlib import Path
import statistics
import sys
import tempfile
import time

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / 'test'))

from benchutil import write_results  # noqa: E402
from hydraulic_axis.testing import isolated_domain  # noqa: E402
from ros2_tools import log_stamp, skip_reason, Workspace  # noqa: E402


def process_start(pid):
    """System time [s] at which process ``pid`` started (/proc, 1/CLK_TCK resolution)."""
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    started_after_boot = int(fields[19]) / os.sysconf('SC_CLK_TCK')
    return time.time() - (time.clock_gettime(time.CLOCK_BOOTTIME) - started_after_boot)


def one_launch(ws, line, run_dir, env):
    """One launch: plant ready and first line after its process start, whole command [s]."""
    import re
    starts, first_line, ready = {}, [], []

    def on_line(read_at, text):
        found = re.search(r'\[INFO\] \[(plant_node-\d+)\]: process started with pid \[(\d+)\]',
                          text)
        if found:
            try:
                starts['plant'] = process_start(int(found.group(2)))
            except OSError:       # already gone: the time the line was read
                starts['plant'] = read_at
        elif text.startswith('[plant_node-'):
            stamp = log_stamp(text)
            if not first_line:
                first_line.append(stamp or read_at)
            if 'plant ready' in text:
                ready.append(stamp or read_at)

    load = os.getloadavg()[0]
    result = ws.start(line, run_dir, env, on_line=on_line).finish(300)
    if result.returncode != 0 or not ready or 'plant' not in starts:
        raise RuntimeError(f'launch failed ({result.returncode}):\n{result.output}')
    return {'plant_ready_s': ready[0] - starts['plant'],
            'plant_first_line_s': first_line[0] - starts['plant'],
            'launch_s': result.wall_s, 'load_average_1min': load}


def summary(values):
    return {'values': values, 'median': statistics.median(values), 'min': min(values),
            'max': max(values)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0].strip('"'))
    parser.add_argument('--runs', type=int, default=3)
    parser.add_argument('--clock-mode', choices=['realtime', 'simulated'], default='realtime')
    args = parser.parse_args()
    reason = skip_reason()
    if reason:
        print(f'bench_launch: skipped: {reason}')
        return 0
    line = 'ros2 launch hydraulic_axis lab_bench.launch.py'
    if args.clock_mode == 'simulated':
        line += ' clock_mode:=simulated'
    runs = []
    with tempfile.TemporaryDirectory(prefix='bench_launch_') as tmp:
        for k in range(args.runs):
            root = Path(tmp) / f'run{k}'
            ws = Workspace.build(root / 'ws', os.environ)
            run_dir = root / 'launches'
            run_dir.mkdir()
            with isolated_domain() as env:
                first = one_launch(ws, line, run_dir, env)
                second = one_launch(ws, line, run_dir, env)
            runs.append({'colcon_build_s': ws.build_s, 'first': first, 'second': second})
            print(f'run {k}: colcon build {ws.build_s:.1f} s; first launch: plant ready '
                  f'{first["plant_ready_s"]:.2f} s after start (first line '
                  f'{first["plant_first_line_s"]:.2f} s), launch {first["launch_s"]:.1f} s '
                  f'(load {first["load_average_1min"]:.1f}); second: plant ready '
                  f'{second["plant_ready_s"]:.2f} s, launch {second["launch_s"]:.1f} s '
                  f'(load {second["load_average_1min"]:.1f})', flush=True)
    result = {'benchmark': f'`{line}` right after a fresh colcon build (first) and again in '
                           'the same directory (second)',
              'runs': runs,
              'colcon_build_s': summary([r['colcon_build_s'] for r in runs])}
    for which in ('first', 'second'):
        result[which] = {key: summary([r[which][key] for r in runs]) for key in (
            'plant_ready_s', 'plant_first_line_s', 'launch_s', 'load_average_1min')}
    name = 'launch' if args.clock_mode == 'realtime' else 'launch_simulated'
    write_results(name, result)
    return 0


if __name__ == '__main__':
    sys.exit(main())
