# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Valve benchmark: cost of one SpoolModel.step (the per-step spool in Plant.step) and of
spool_trajectory (the offline simulate path) for every valve model.

Prints the figures and writes bench/results/valve.json. BENCH_QUICK=1: fewer steps, one repeat.
"""

import os
import time

import numpy as np

from benchutil import write_results
from hydraulic_axis.model import Params
from hydraulic_axis.model.valve import spool_trajectory, SpoolModel

QUICK = os.environ.get('BENCH_QUICK', '') not in ('', '0')
MODELS = {
    'ideal': {},
    'lag': {'valve.model': 'lag', 'valve.time_constant': 0.01},
    'solenoid': {'valve.model': 'solenoid'},
    'proportional': {'valve.model': 'proportional', 'valve.natural_frequency': 80.0,
                     'valve.damping': 0.9},
    'proportional_rate_limited': {'valve.model': 'proportional', 'valve.rate_limit': 25.0},
}


def commands(steps):
    # the experiment's switching pattern, repeated: 100 ms on, 100 ms off, alternating sign
    t = np.arange(steps) * 1e-3
    phase = np.floor(t / 0.1).astype(int)
    return np.where(phase % 2 == 1, np.where(phase % 4 == 1, 1.0, -1.0), 0.0)


def best_of(fn, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times), float(np.median(times))


def main() -> int:
    steps = 2000 if QUICK else 20000
    repeat = 1 if QUICK else 5
    u = commands(steps)
    result = {'steps': steps, 'repeat': repeat, 'models': {}}
    for name, flat in MODELS.items():
        params = Params.from_flat(flat)
        model = SpoolModel(params, 1e-3)
        model.step(0.0)
        values = u.tolist()

        def loop():
            model.reset()
            step = model.step
            for x in values:
                step(x)
        spool_trajectory(params, u[:10], 1e-3)
        step_best, step_median = best_of(loop, repeat)
        traj_best, traj_median = best_of(lambda: spool_trajectory(params, u, 1e-3), repeat)
        figures = {'step_us_best': step_best / steps * 1e6,
                   'step_us_median': step_median / steps * 1e6,
                   'trajectory_us_per_step_best': traj_best / steps * 1e6,
                   'trajectory_us_per_step_median': traj_median / steps * 1e6}
        result['models'][name] = figures
        print(f'{name:<26} SpoolModel.step {figures["step_us_best"]:6.2f} us (median '
              f'{figures["step_us_median"]:.2f}), spool_trajectory '
              f'{figures["trajectory_us_per_step_best"]:.3f} us/step')
    write_results('valve', result)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
