# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Several axes on one power unit: the cost of one 1 ms step against the number of axes.

N = 1, 2, 4, 8 axes of the lab rig (config/lab_rig.yaml: transmission lines, pump supply) on one
pump, every axis moving (its valve open, the pump's flow shared), through
MultiAxisPlant.step (the Python a node pays per step included), beside N independent Plants
(each its own pump) stepped one after the other: what the coupling adds. Also the lumped-line
variant of the rig (its coupling intervals are the RK4 substeps) and an idle case (every
valve shut, the axes at rest: not integrated).

Prints the figures and writes bench/results/multi_axis.json. BENCH_QUICK=1: fewer steps.
"""

import os
import time

import numpy as np

from benchutil import write_results
from hydraulic_axis.model import load_preset, Plant
from hydraulic_axis.model.multi_axis import MultiAxisPlant

QUICK = os.environ.get('BENCH_QUICK', '') not in ('', '0')
COUNTS = (1, 2, 4, 8)
STEPS = 300 if QUICK else 1500
REPEAT = 3 if QUICK else 5


def per_step(step, steps=STEPS, repeat=REPEAT):
    """Median and worst over ``repeat`` runs of the mean cost of one step [us]."""
    runs = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(steps):
            step()
        runs.append((time.perf_counter() - start) / steps * 1e6)
    return float(np.median(runs)), float(max(runs))


def program(u):
    """Command u, its sign flipped every 0.4 s: the pistons travel back and forth instead of
    resting at an end stop (u = 0: every valve shut)."""
    count = [0]

    def command():
        count[0] += 1
        return u if (count[0] // 400) % 2 == 0 else -u
    return command


def case(params, n, u):
    """(coupled MultiAxisPlant, N independent Plants) per-step cost [us] with command u."""
    warm = int(0.3 / 1e-3)         # past the pump's filling: the supply at its working level
    multi = MultiAxisPlant([params] * n)
    for _ in range(warm):
        multi.step([0.0] * n)
    command = program(u)
    coupled = per_step(lambda: multi.step([command()] * n))
    plants = [Plant(params) for _ in range(n)]
    for plant in plants:
        for _ in range(warm):
            plant.step(0.0)
    command = program(u)

    def independent():
        value = command()
        for plant in plants:
            plant.step(value)
    return coupled, per_step(independent), multi


def main():
    lab = load_preset('lab_rig')
    variants = {'transmission': lab, 'lumped': lab.replace(line__model='lumped')}
    rows = []
    case(lab, 2, 1.0)     # warm-up: the first case measured otherwise pays for it (+30 %)
    for line, params in variants.items():
        for n in COUNTS:
            for state, u in (('moving', 1.0), ('idle', 0.0)):
                (c_med, c_max), (i_med, i_max), multi = case(params, n, u)
                rows.append({'lines': line, 'axes': n, 'state': state,
                             'coupled_us_median': c_med, 'coupled_us_worst': c_max,
                             'independent_us_median': i_med, 'independent_us_worst': i_max,
                             'coupling_intervals': int(multi._kc),
                             'real_time_fraction': c_med / 1000.0})
                print(f'{line:<12} {n} axes {state:<6}: {c_med:7.1f} us per step on one pump '
                      f'(worst {c_max:.1f}), {i_med:7.1f} us as {n} independent plants; '
                      f'{multi._kc} coupling intervals')
    table = ['| lines | axes | state | one pump [µs/step] | independent plants [µs/step] | '
             'coupling intervals |', '|---|---:|---|---|---|---:|']
    for r in rows:
        table.append(f'| {r["lines"]} | {r["axes"]} | {r["state"]} | '
                     f'{r["coupled_us_median"]:.1f} (worst {r["coupled_us_worst"]:.1f}) | '
                     f'{r["independent_us_median"]:.1f} | {r["coupling_intervals"]} |')
    print('\n'.join(table))
    write_results('multi_axis', {'steps': STEPS, 'repeat': REPEAT, 'rows': rows,
                                 'table': '\n'.join(table)})


if __name__ == '__main__':
    main()
