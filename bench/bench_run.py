"""`hydraulic-axis run` wall time, start-up included (target: <= 10 s for the 3 s experiment in
simulated-clock mode). Each repetition is the whole command as a user types it, in a subprocess:
domain reservation, three node processes (numba cache warm after the first), discovery, the
program, clean shutdown, the comparison with report and figure. Writes bench/results/run.json.
"""

from pathlib import Path
import subprocess
import sys
import tempfile
import time

from benchutil import write_results

HERE = Path(__file__).resolve().parent
CLI = str(Path(sys.executable).parent / 'hydraulic-axis')
TARGET_S = 10.0
REPEATS = 3


def one_run(clock, out):
    start = time.monotonic()
    result = subprocess.run([CLI, 'run', '--clock', clock, '--out', str(out)],
                            capture_output=True, text=True, stdin=subprocess.DEVNULL)
    wall = time.monotonic() - start
    if result.returncode not in (0, 1):
        sys.exit(f'bench_run: run --clock {clock} failed (exit {result.returncode}):\n'
                 f'{result.stderr}')
    nodes = next((line for line in result.stdout.splitlines()
                  if line.startswith('nodes stopped after')), '')
    return wall, float(nodes.split()[3]) if nodes else float('nan')


def main():
    figures = {}
    with tempfile.TemporaryDirectory(prefix='bench_run_') as tmp:
        for clock in ('simulated', 'realtime'):
            runs = [one_run(clock, Path(tmp) / f'{clock}_{i}') for i in range(REPEATS)]
            walls = [w for w, _ in runs]
            figures[clock] = {
                'wall_s': walls, 'best_wall_s': min(walls),
                'median_wall_s': sorted(walls)[len(walls) // 2],
                'node_phase_s': [n for _, n in runs],
            }
            print(f'run --clock {clock:9s}: wall {", ".join(f"{w:.2f}" for w in walls)} s '
                  f'(nodes up to stopped: {", ".join(f"{n:.2f}" for _, n in runs)} s)')
    best = figures['simulated']['median_wall_s']
    print(f'simulated 3 s experiment: median {best:.2f} s wall incl. start-up '
          f'(target <= {TARGET_S:g} s): {"met" if best <= TARGET_S else "MISSED"}')
    result = {
        'benchmark': 'hydraulic-axis run, 3 s paper experiment, whole command',
        'target_simulated_wall_s': TARGET_S, 'met': best <= TARGET_S, **figures,
    }
    write_results('run', result)


if __name__ == '__main__':
    main()
