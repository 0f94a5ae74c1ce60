# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""`hydraulic-axis run` wall time, start-up included, and the plant's start-up alone.

Targets (issue 10): the paper's 3 s experiment with ``--clock simulated`` in <= 3 s wall; a
plant ready to step <= 1 s after its process starts (warm numba cache).

Each repetition of ``run`` is the whole command as a user types it, in a subprocess: domain
reservation, the two node processes (``plant_with_recorder`` and ``valve_command_node``; numba
cache warm after the first), discovery, the program, clean shutdown, the comparison with report
and figure. The report's offline columns come from the cache (:mod:`hydraulic_axis.compare.cache`,
filled by a first run that is not counted); one more simulated run with ``--no-cache`` shows the
cost of simulating them (the first run after a change of the package, a preset or the
measurement). The plant start-up is timed from the process start to its ``plant ready`` log line
(parameters declared, model loaded, publishers created), alone in an isolated domain, for
``plant_node`` and for ``plant_with_recorder`` (what ``run`` starts; its recorder is created
after that line).

Quick mode (``--quick`` or ``BENCH_QUICK=1``): one run of each kind, simulated clock only.
Writes bench/results/run.json.
"""

import argparse
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time

from benchutil import write_results

HERE = Path(__file__).resolve().parent
CLI = str(Path(sys.executable).parent / 'hydraulic-axis')
TARGET_S = 3.0
TARGET_READY_S = 1.0
REPEATS = 5


def one_run(clock, out, *extra):
    start = time.monotonic()
    result = subprocess.run([CLI, 'run', '--clock', clock, '--out', str(out), *extra],
                            capture_output=True, text=True, stdin=subprocess.DEVNULL)
    wall = time.monotonic() - start
    if result.returncode not in (0, 1):
        sys.exit(f'bench_run: run --clock {clock} failed (exit {result.returncode}):\n'
                 f'{result.stderr}')
    nodes = next((line for line in result.stdout.splitlines()
                  if line.startswith('nodes stopped after')), '')
    return wall, float(nodes.split()[3]) if nodes else float('nan')


def plant_ready(executable='plant_node'):
    """Wall time [s] from the plant process's start to its 'plant ready' line."""
    from hydraulic_axis.testing import isolated_domain, NodeProcess

    with isolated_domain() as env, tempfile.TemporaryDirectory(prefix='bench_ready_') as tmp:
        start = time.monotonic()
        extra = ['-p', f'output:={Path(tmp) / "bag"}'] if executable != 'plant_node' else []
        plant = NodeProcess(executable, env=env,
                            ros_args=['-p', 'clock_mode:=simulated'] + extra)
        try:
            while 'plant ready' not in plant.output():
                if not plant.alive():
                    sys.exit(f'bench_run: plant died:\n{plant.output()}')
                time.sleep(0.002)
            ready = time.monotonic() - start
        finally:
            plant.stop()
    return ready


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true',
                        default=os.environ.get('BENCH_QUICK', '') not in ('', '0'))
    args = parser.parse_args(argv)
    repeats = 1 if args.quick else REPEATS
    figures = {}
    plant_ready()  # warm the numba cache
    for executable, key in (('plant_node', 'plant_ready_s'),
                            ('plant_with_recorder', 'plant_with_recorder_ready_s')):
        ready = [plant_ready(executable) for _ in range(repeats)]
        figures[key] = ready
        print(f'{executable} ready after {", ".join(f"{r:.2f}" for r in ready)} s '
              f'(target <= {TARGET_READY_S:g} s); load {os.getloadavg()[0]:.1f}', flush=True)
    with tempfile.TemporaryDirectory(prefix='bench_run_') as tmp:
        one_run('simulated', Path(tmp) / 'fill_cache')   # the offline columns into the cache
        for clock in ('simulated',) if args.quick else ('simulated', 'realtime'):
            runs = [one_run(clock, Path(tmp) / f'{clock}_{i}') for i in range(repeats)]
            walls = [w for w, _ in runs]
            figures[clock] = {
                'wall_s': walls, 'best_wall_s': min(walls),
                'median_wall_s': sorted(walls)[len(walls) // 2],
                'node_phase_s': [n for _, n in runs],
            }
            print(f'run --clock {clock:9s}: wall {", ".join(f"{w:.2f}" for w in walls)} s '
                  f'(nodes up to stopped: {", ".join(f"{n:.2f}" for _, n in runs)} s); '
                  f'load {os.getloadavg()[0]:.1f}', flush=True)
        if not args.quick:
            wall, nodes = one_run('simulated', Path(tmp) / 'no_cache', '--no-cache')
            figures['simulated_no_cache'] = {'wall_s': wall, 'node_phase_s': nodes}
            print(f'run --clock simulated --no-cache (offline columns simulated): wall '
                  f'{wall:.2f} s (nodes {nodes:.2f} s); load {os.getloadavg()[0]:.1f}',
                  flush=True)
    best = figures['simulated']['median_wall_s']
    print(f'simulated 3 s experiment: median {best:.2f} s wall incl. start-up '
          f'(target <= {TARGET_S:g} s): {"met" if best <= TARGET_S else "MISSED"}')
    result = {
        'benchmark': 'hydraulic-axis run, 3 s paper experiment, whole command; plant start-up',
        'quick': args.quick, 'target_simulated_wall_s': TARGET_S,
        'target_plant_ready_s': TARGET_READY_S, 'met': best <= TARGET_S,
        **figures,
    }
    write_results('run', result)


if __name__ == '__main__':
    main()
