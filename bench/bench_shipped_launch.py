# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Real time in the shipped launches, as users run them: ``lab_bench``, ``two_axes``, ``axes``.

Each run builds the package in a fresh colcon workspace and runs, in bash after
``source install/setup.bash`` and in an isolated ROS domain,
``ros2 launch hydraulic_axis <file> repetitions:=R direction:=alternate`` (1 + 2R s of the valve
program, the piston out and back; default R = 30: 61 s), quiet or beside a CPU-heavy neighbour
(one process spinning in Python at normal priority: a core kept busy). ``axes.launch.py`` has no
program arguments: it runs ``axes_file:=`` a file of four lab-rig axes on the rig's pump, each
with that program, their starts 0.25 s apart so that they move together (one
``plant_with_recorder``: its CPU is the plant column, recorder included). Per launch:

- the plant's lateness account as the bag holds it (``step_statistics`` in custom_data, each
  plant's own figures over the whole run): lateness p50 / p99 / max, overruns (> 1 ms), late
  steps (> 5 ms), time skipped; whether the stepping thread got SCHED_FIFO (its log line);
- CPU of every process of the launch [% of one core] over the program, from /proc, from 2 s
  after the last valve program started to 3 s before the end;
- messages lost (the bag's loss account) and whether the bag covers the program (each axis's
  last joint state at or after its program's end, as its valve node logs it);
- beside it, in the same run and the same load, the floor: a bare 1 kHz loop of
  ``Plant.step`` with the plant's scheduling (SCHED_FIFO 50 where permitted, no busy wait),
  10 s before the launch (bench_plant.floor).

    .venv/bin/python bench/bench_shipped_launch.py [--runs N] [--repetitions R]
        [--launch lab_bench two_axes axes] [--load quiet busy]

Needs the ROS 2 tools (``make ros-tools``); writes bench/results/shipped_launch.json.
"""

import argparse
import json
import os
from pathlib import Path
import re
import statistics
import subprocess
import sys
import tempfile
import threading
import time

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / 'test'))

from bench_axes_node import axes_file  # noqa: E402
from bench_plant import cpu_seconds, floor, load  # noqa: E402

from benchutil import RESULTS, write_results  # noqa: E402
from hydraulic_axis.testing import isolated_domain  # noqa: E402
from ros2_tools import programs, skip_reason, Workspace  # noqa: E402

TARGETS = {  # issue 28, quiet machine; busy: lateness p99 <= 1 ms
    'lateness_p99_us': 500.0, 'lateness_max_us': 5000.0,
    'cpu_plant': 20.0, 'cpu_valve': 3.0, 'cpu_recorder': 10.0,
}
# per launch: (bag directory, namespace of the axis) of every axis, from the bag argument
AXES = {'lab_bench': lambda bag: [(bag, 'hydraulic_axis')],
        'two_axes': lambda bag: [(Path(f'{bag}_{axis}'), axis) for axis in ('axis_1', 'axis_2')],
        'axes': lambda bag: [(bag, f'hydraulic_axis/axis_{i + 1}') for i in range(N_AXES)]}
N_AXES = 4          # axes.launch.py: lab-rig axes on the rig's pump
AXES_STAGGER = 0.25  # [s] between the axes' program starts
NEIGHBOUR = 'while True: pass'
PID = re.compile(r'\[INFO\] \[((?:plant|recorder|valve_command)_node|plant_with_recorder)-'
                 r'(\d+)\]: process started with pid \[(\d+)\]')


def cpu_window(pids, started, duration, out):
    """CPU [% of a core] of each pid from 2 s after ``started`` is set, for ``duration`` s."""
    started.wait()
    time.sleep(2.0)
    try:
        before = {key: cpu_seconds(pid) for key, pid in pids.items()}
        t0 = time.monotonic()
        time.sleep(duration)
        after = {key: cpu_seconds(pid) for key, pid in pids.items()}
        out.update({key: 100.0 * (after[key] - before[key]) / (time.monotonic() - t0)
                    for key in before})
    except OSError as exc:   # a process gone early: the launch's own failure says why
        out['error'] = str(exc)


def one_launch(ws, launch, repetitions, run_dir, env):
    from hydraulic_axis.bag import open_bag
    from hydraulic_axis.ros.interface import STEP_STATISTICS_KEY

    bag = run_dir / 'bag'
    if launch == 'axes':
        # lab_bench's program on every axis (start_delay 1 s, 1 s out, 1 s back)
        path = axes_file(run_dir.parent / f'{run_dir.name}.yaml', N_AXES, repetitions,
                         start_delay=1.0, on_time=1.0, pause=1.0, stagger=AXES_STAGGER)
        arguments = f'axes_file:={path}'
    else:
        arguments = f'repetitions:={repetitions} direction:=alternate'
    line = f'ros2 launch hydraulic_axis {launch}.launch.py {arguments} bag:={bag}'
    pids, started, cpu, starts = {}, threading.Event(), {}, []
    fifo, events = [], []
    axes = AXES[launch](bag)

    def on_line(read_at, text):
        found = PID.search(text)
        if found:
            pids[f'{found.group(1)}-{found.group(2)}'] = int(found.group(3))
        if 'program started at' in text:
            starts.append(read_at)
            if len(starts) == len(axes):
                started.set()
        if 'stepping thread: real-time scheduling' in text:
            fifo.append(True)
        if 'behind schedule' in text or 'back on schedule' in text or 'exited with' in text \
                or "sending signal 'SIGINT'" in text:
            events.append(text.strip())   # when the lags came, against the stop sequence

    program_s = 1.0 + 2.0 * repetitions + (AXES_STAGGER * (N_AXES - 1) if launch == 'axes' else 0)
    sampler = threading.Thread(target=cpu_window, args=(pids, started, program_s - 5.0, cpu),
                               daemon=True)
    sampler.start()
    load_before = load()
    result = ws.start(line, run_dir, env, on_line=on_line).finish(program_s + 120)
    started.set()
    sampler.join(timeout=program_s)
    if result.returncode != 0:
        raise RuntimeError(f'launch failed ({result.returncode}):\n{result.output[-4000:]}')
    plants, lost, covered = {}, {}, True
    ended = programs(result.output)
    for path, axis in axes:
        opened = open_bag(path)
        account = json.loads(opened.custom_data[STEP_STATISTICS_KEY])
        plants.update(account)     # one plant of several axes: once
        lost[path] = opened.losses().total
        # the plant stepped to its axis's program end (from the valve node's log lines; in
        # axes.launch.py the other valve nodes outlive the plant, their commands the bag)
        states = opened.read_topic(f'/{axis}/joint_states')
        start, _, end = ended.get(axis.replace('/', '.'), (None, None, None))
        covered = covered and start is not None and len(states.publish_time) > 0 \
            and bool(states.publish_time[-1] >= (start + end) * 1e9)
    plants, lost = list(plants.values()), sum(lost.values())
    by_kind = {}
    for key, value in cpu.items():
        if key != 'error':
            kind = key.rsplit('-', 1)[0].removesuffix('_node')
            by_kind.setdefault('plant' if kind == 'plant_with_recorder' else kind,
                               []).append(value)
    return {
        'lateness_p50_us': max(p['lateness_p50_us'] for p in plants),
        'lateness_p99_us': max(p['lateness_p99_us'] for p in plants),
        'lateness_max_us': max(p['lateness_max_us'] for p in plants),
        'overruns': max(p['overruns'] for p in plants),
        'late_steps': max(p['late_steps'] for p in plants),
        'slipped_s': max(p['slipped_s'] for p in plants),
        'plants_fifo': len(fifo), 'plants': len(plants),
        'cpu_percent': {kind: max(values) for kind, values in by_kind.items()},
        'cpu_error': cpu.get('error'),
        'lost': lost, 'bag_covers_program': covered, 'lag_and_stop_lines': events[:40],
        'launch_s': result.wall_s, 'load_average_before': load_before,
        'load_average_after': load(),
    }


def neighbour():
    return subprocess.Popen([sys.executable, '-c', NEIGHBOUR])


def floor_fifo(duration=10.0):
    return floor(duration, 0.0, True, priority=50)


def span(values, fmt='.0f'):
    values = [v for v in values if v == v]
    if not values:
        return '—'   # not measured (axes.launch.py: the recorder is in the plant's process)
    lo, hi = min(values), max(values)
    return f'{lo:{fmt}}' if f'{lo:{fmt}}' == f'{hi:{fmt}}' else f'{lo:{fmt}}–{hi:{fmt}}'


def merged_cases(cases):
    """``cases`` with the cases of the results file that this run did not measure (another
    launch or load, e.g. ``--launch two_axes --load busy`` alone), in a fixed order."""
    path = RESULTS / 'shipped_launch.json'
    try:
        earlier = json.loads(path.read_text())['cases']
    except (OSError, ValueError, KeyError):
        earlier = []
    keys = {(c['launch'], c['load']) for c in cases}
    kept = [c for c in earlier if (c['launch'], c['load']) not in keys]
    return sorted(kept + cases, key=lambda c: (c['launch'], c['load'] != 'quiet'))


def table(cases) -> str:
    rows = ['| launch | load | runs | lateness p50 / p99 / max [µs] | overruns | late steps '
            '(> 5 ms) | CPU plant / valve / recorder [% core] | lost | bag covers program | '
            'floor p99 / max [µs] |',
            '|---|---|---:|---|---:|---:|---|---:|:---:|---|']
    for case in cases:
        runs = case['runs']
        cpu = {kind: [r['cpu_percent'].get(kind, float('nan')) for r in runs]
               for kind in ('plant', 'valve_command', 'recorder')}
        rows.append(
            f"| {case['launch']} | {case['load']} | {len(runs)} | "
            f"{span([r['lateness_p50_us'] for r in runs])} / "
            f"{span([r['lateness_p99_us'] for r in runs])} / "
            f"{span([r['lateness_max_us'] for r in runs])} | "
            f"{span([r['overruns'] for r in runs])} | {span([r['late_steps'] for r in runs])} | "
            f"{span(cpu['plant'], '.1f')} / {span(cpu['valve_command'], '.1f')} / "
            f"{span(cpu['recorder'], '.1f')} | {span([r['lost'] for r in runs])} | "
            f"{'yes' if all(r['bag_covers_program'] for r in runs) else '**no**'} | "
            f"{span([r['floor']['lateness_p99_us'] for r in runs])} / "
            f"{span([r['floor']['lateness_max_us'] for r in runs])} |")
    return '\n'.join(rows)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0].strip('"'))
    parser.add_argument('--runs', type=int, default=2)
    parser.add_argument('--repetitions', type=int, default=30)
    parser.add_argument('--launch', nargs='+', choices=sorted(AXES),
                        default=['lab_bench', 'two_axes', 'axes'])
    parser.add_argument('--load', nargs='+', choices=['quiet', 'busy'],
                        default=['quiet', 'busy'])
    args = parser.parse_args()
    reason = skip_reason()
    if reason:
        print(f'bench_shipped_launch: skipped: {reason}')
        return 0
    cases = []
    with tempfile.TemporaryDirectory(prefix='bench_shipped_launch_') as tmp:
        ws = Workspace.build(Path(tmp) / 'ws', os.environ)
        for launch in args.launch:
            for kind in args.load:
                case = {'launch': f'{launch}.launch.py', 'load': kind, 'runs': []}
                for k in range(args.runs):
                    run_dir = Path(tmp) / f'{launch}_{kind}_{k}'
                    run_dir.mkdir()
                    busy = neighbour() if kind == 'busy' else None
                    try:
                        if busy is not None:
                            time.sleep(1.0)
                        base = floor_fifo()
                        with isolated_domain() as env:
                            run = one_launch(ws, launch, args.repetitions, run_dir, env)
                    finally:
                        if busy is not None:
                            busy.kill()
                            busy.wait()
                    run['floor'] = base
                    case['runs'].append(run)
                    print(f"{launch} {kind} run {k}: lateness p99 {run['lateness_p99_us']:.0f} "
                          f"us, max {run['lateness_max_us']:.0f} us, {run['overruns']} "
                          f"overruns, {run['late_steps']} late steps, CPU "
                          f"{run['cpu_percent']}, lost {run['lost']}, covered "
                          f"{run['bag_covers_program']}, FIFO {run['plants_fifo']}/"
                          f"{run['plants']}; floor p99 {base['lateness_p99_us']:.0f} us, max "
                          f"{base['lateness_max_us']:.0f} us (load "
                          f"{run['load_average_before'][0]:.1f})", flush=True)
                cases.append(case)
    cases = merged_cases(cases)
    text = table(cases)
    print(text)
    medians = {f"{c['launch']} {c['load']}": {
        'lateness_p99_us_median': statistics.median(r['lateness_p99_us'] for r in c['runs'])}
        for c in cases}
    write_results('shipped_launch', {
        'benchmark': 'ros2 launch of lab_bench / two_axes / axes in real time, quiet and '
                     'beside a CPU-heavy neighbour (module docstring)',
        'repetitions': args.repetitions, 'targets': TARGETS, 'cases': cases,
        'medians': medians, 'table': text})
    return 0


if __name__ == '__main__':
    sys.exit(main())
