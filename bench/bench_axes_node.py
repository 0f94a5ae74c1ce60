# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Several axes in one plant process, as axes.launch.py runs them: real time and simulated.

N axes of the lab rig on its pump (default 4), each with its valve program (out and back,
``--repetitions`` pulses, the axes' starts 0.25 s apart so that they move together), in the
configuration of ``axes.launch.py``: ``plant_with_recorder`` (the recorder composed, every axis's
outputs and the supply's recorded in memory) and one ``valve_command_node`` per axis in its
namespace, parameters made by the launch's own code (hydraulic_axis.ros.axes_launch). Per run:

- real time: the step loop's lateness p50 / p99 / max, late steps (> 5 ms), time skipped (the
  plant's statistics), messages lost (the bag's account);
- simulated clock (as fast as possible): the real-time factor (simulated seconds per wall
  second), lost messages (none allowed: the flow control waits for the recorder).

Each mode three ways (``--record``): the recorder recording every topic (37 with 4 lab-rig
axes: 8 per axis, the joints together, 4 of the supply), only the joints, commands and supply
pressure, or no recorder (``plant_node`` alone): what the recording costs the step loop.

And the ceiling of the simulated clock: the model alone (``MultiAxisPlant``, no ROS) stepping
the same axes and programs in this process, as the node's loop calls it (``step`` with every
axis's command, then every axis's sample and the supply's), on one core: the real-time factor
no node can exceed, whatever its publishing and recording cost.

    .venv/bin/python bench/bench_axes_node.py [--axes 4] [--runs 3] [--repetitions 5]
        [--mode realtime simulated]

Writes bench/results/axes_node.json. Run it on an otherwise idle machine.
"""

import argparse
import json
from pathlib import Path
import shutil
import statistics
import sys
import tempfile

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from benchutil import write_results  # noqa: E402
from hydraulic_axis.bag import Bag  # noqa: E402
from hydraulic_axis.paths import config_dir  # noqa: E402
from hydraulic_axis.ros.axes_launch import axes_plan, params_file  # noqa: E402
from hydraulic_axis.testing import isolated_domain, NodeProcess  # noqa: E402

NS = '/hydraulic_axis'
TARGETS = {'lateness_p99_us': 500.0, 'real_time_factor': 20.0}
KEEP = False   # --keep: leave each run's logs, stats and bag
SYNC_PERIOD = None   # --sync-period [s]


def axes_file(path, n, repetitions, start_delay=0.5, on_time=1.5, pause=0.5, stagger=0.25):
    """N lab-rig axes on the rig's pump, each out and back ``repetitions`` times, the starts
    ``stagger`` [s] apart so that they move together; ``path``."""
    lines = ['supply: {preset: lab_rig}', 'axes:']
    for i in range(n):
        lines.append(f'  - {{name: axis_{i + 1}, preset: lab_rig, program: {{start_delay: '
                     f'{start_delay + stagger * i}, on_time: {on_time}, pause: {pause}, '
                     f'repetitions: {repetitions}, direction: alternate}}}}')
    path.write_text('\n'.join(lines) + '\n')
    return path


def one_run(n, repetitions, mode, record='all'):
    """One run; ``record``: all (every topic), joints (each axis's joint_states and
    valve_command, the supply pressure) or none (plant_node alone, no recorder)."""
    work = Path(tempfile.mkdtemp(prefix='bench_axes_'))
    plan = axes_plan(axes_file(work / 'axes.yaml', n, repetitions), config_dir())
    stats = work / 'stats.json'
    values = {**plan.plant_values, 'clock_mode': mode, 'stats_file': str(stats)}
    if SYNC_PERIOD:   # --sync-period: instead of the launch's choice (axes_launch.sync_period)
        values['sync_period'] = SYNC_PERIOD
    recorder = {'output': str(work / 'bag'), 'use_sim_time': mode == 'simulated'}
    if record == 'joints':
        recorder['topics'] = [f'{axis}/{topic}' for axis, _ in plan.valves
                              for topic in ('joint_states', 'valve_command')] + [
            'supply_pressure']
        recorder['grid_topics'] = ['supply_pressure']
    generated = params_file(values, recorder)
    try:
        with isolated_domain() as env:
            executable = 'plant_node' if record == 'none' else 'plant_with_recorder'
            plant = NodeProcess(executable, env=env, log_dir=work, ros_args=[
                '-r', f'__ns:={NS}', *sum((['--params-file', f] for f in plan.plant_files), []),
                '--params-file', generated])
            valves = []
            try:
                for index, (axis, program) in enumerate(plan.valves):
                    (work / axis).mkdir()
                    args = ['-r', f'__ns:={NS}/{axis}', '-p',
                            f'use_sim_time:={str(mode == "simulated").lower()}',
                            '-p', f'wait_for_subscribers:={1 if record == "none" else 2}',
                            '-p', f'shutdown_when_done:={str(index == plan.last).lower()}']
                    for name, value in program.items():
                        args += ['-p', f'{name}:={value}']
                    valves.append(NodeProcess('valve_command_node', env=env,
                                              log_dir=work / axis, ros_args=args))
                status = valves[plan.last].wait(timeout=600)
                assert status == 0, valves[plan.last].output()
            finally:
                plant_status = plant.stop(timeout=60)
                for valve in valves:
                    valve.stop()
            assert plant_status == 0, plant.output()
        s = json.loads(stats.read_text())
        out = {'steps': s['steps'], 'lost': 0, 'messages': 0}
        if record != 'none':
            bag = Bag(work / 'bag')
            out.update(lost=bag.losses().total, messages=bag.message_count)
        if mode == 'realtime':
            out.update({key: s[key] for key in ('lateness_p50_us', 'lateness_p99_us',
                                                'lateness_max_us', 'late_steps', 'slipped_s')})
        else:
            out.update(real_time_factor=s['real_time_factor'],
                       cpu_real_time_factor=s.get('cpu_real_time_factor'))
        return out
    finally:
        if KEEP:
            print(f'kept: {work}')
        else:
            shutil.rmtree(work, ignore_errors=True)


def model_alone(n, repetitions):
    """The model's own real-time factor on the bench's axes and programs: (steps, factor of
    step() alone, factor of step() with the samples the node publishes)."""
    import time

    from hydraulic_axis.model.multi_axis import load_axes, MultiAxisPlant

    work = Path(tempfile.mkdtemp(prefix='bench_axes_model_'))
    try:
        path = axes_file(work / 'axes.yaml', n, repetitions)
        supply, specs = load_axes(path)
        end = axes_plan(path, config_dir()).end + 0.5
    finally:
        shutil.rmtree(work, ignore_errors=True)
    steps = int(round(end / 1e-3))
    factors = []
    for with_samples in (False, True):
        plant = MultiAxisPlant([spec.params for spec in specs], 1e-3, supply)
        plant.step([0.0] * n)   # compiled or loaded before the clock starts
        plant.reset()
        begin = time.perf_counter()
        for k in range(steps):
            plant.step([spec.command(k * 1e-3) for spec in specs])
            if with_samples:
                plant.samples()
                plant.supply_sample()
        factors.append(steps * 1e-3 / (time.perf_counter() - begin))
    return {'steps': steps, 'step_factor': factors[0], 'with_samples_factor': factors[1]}


def span(values, fmt='.0f'):
    return f'{min(values):{fmt}}–{max(values):{fmt}}'


def summary(n, mode, runs):
    if mode == 'realtime':
        return (f'{n} axes, real time, {len(runs)} runs of {runs[0]["steps"]} steps: lateness '
                f'p50 {span([r["lateness_p50_us"] for r in runs])} us, p99 '
                f'{span([r["lateness_p99_us"] for r in runs])} us (target <= '
                f"{TARGETS['lateness_p99_us']:g}), max "
                f"{span([r['lateness_max_us'] for r in runs])}"
                f' us, late steps {span([r["late_steps"] for r in runs])}, lost '
                f'{span([r["lost"] for r in runs])}')
    return (f'{n} axes, simulated clock with the recorder composed, {len(runs)} runs: real-time '
            f'factor {span([r["real_time_factor"] for r in runs], ".1f")} (target >= '
            f'{TARGETS["real_time_factor"]:g}; by CPU time '
            f'{span([r["cpu_real_time_factor"] or 0 for r in runs], ".1f")}), messages '
            f'{statistics.median(r["messages"] for r in runs):.0f}, lost '
            f'{span([r["lost"] for r in runs])}')


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--axes', type=int, nargs='+', default=[4])
    parser.add_argument('--runs', type=int, default=3)
    parser.add_argument('--repetitions', type=int, default=5)
    parser.add_argument('--mode', nargs='+', choices=['realtime', 'simulated'],
                        default=['realtime', 'simulated'])
    parser.add_argument('--record', nargs='+', choices=['all', 'joints', 'none'],
                        default=['all', 'joints', 'none'],
                        help='what the recorder records: every topic, the joints, commands '
                             'and supply pressure, or nothing (plant_node alone)')
    parser.add_argument('--sync-period', type=float, default=None,
                        help="simulated clock: the plant's sync_period (default: the launch's "
                             'choice, the coarsest grid of the edges of the programs)')
    parser.add_argument('--keep', action='store_true',
                        help="keep each run's directory (logs, statistics, bag)")
    args = parser.parse_args()
    global KEEP, SYNC_PERIOD
    KEEP, SYNC_PERIOD = args.keep, args.sync_period
    result = {'repetitions': args.repetitions, 'targets': TARGETS, 'cases': {}}
    for n in args.axes:
        if 'simulated' in args.mode:
            runs = [model_alone(n, args.repetitions) for _ in range(args.runs)]
            result['cases'][f'{n} axes, the model alone'] = runs
            print(f'{n} axes, the model alone (no ROS), {len(runs)} runs of {runs[0]["steps"]} '
                  f'steps: real-time factor {span([r["step_factor"] for r in runs], ".1f")} '
                  f'(step), {span([r["with_samples_factor"] for r in runs], ".1f")} (step and '
                  f'samples): the ceiling of the simulated clock')
        for mode in args.mode:
            for record in args.record:
                runs = [one_run(n, args.repetitions, mode, record) for _ in range(args.runs)]
                result['cases'][f'{n} axes, {mode}, recording {record}'] = runs
                print(f'recording {record}: ' + summary(n, mode, runs))
    path = write_results('axes_node', result)
    print(f'written: {path}')


if __name__ == '__main__':
    main()
