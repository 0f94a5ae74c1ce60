# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Plant.step cost per preset: the paper experiment and always moving, with the compiled
model's share, and the offline 3 s simulate; one process, 5 repeats of 3000 steps each
(bench_model.step_cost). Writes bench/results/preset_cost.json (``make bench``), or OUT.json
when given. doc/model.md's Cost table is three such processes (interleaved with three of the
commit compared against, run with PYTHONPATH pointing at its tree).

Run: .venv/bin/python bench/bench_preset_cost.py [OUT.json]
"""

import json
import os
import sys
import time

import numpy as np

from bench_model import step_cost
from benchutil import write_results
from hydraulic_axis.model import load_preset, simulate
from hydraulic_axis.model.valve_program import ValveProgram


def busy(t):
    return 1.0 if int(t / 0.25) % 2 == 0 else -1.0


def main(path=None):
    program = ValveProgram()
    paper = load_preset('paper_simulation')
    cases = {'lumped (paper_simulation)': paper,
             'transmission (paper lines)': paper.replace(line__model='transmission'),
             'lab_rig': load_preset('lab_rig'),
             'lab_rig_proportional': load_preset('lab_rig_proportional')}
    out = {'load_before': os.getloadavg()}
    for name, params in cases.items():
        entry = {'paper': step_cost(params, program, repeat=5),
                 'moving': step_cost(params, busy, repeat=5)}
        simulate(params, program, 3.0)
        times = []
        for _ in range(5):
            start = time.perf_counter()
            simulate(params, program, 3.0)
            times.append(time.perf_counter() - start)
        entry['simulate_3s_ms'] = [min(times) * 1e3, float(np.median(times)) * 1e3]
        out[name] = entry
        print(name, 'paper {best:.1f}/{median:.1f}/{worst:.1f}'.format(**entry['paper']),
              'moving {best:.1f}/{median:.1f}/{worst:.1f} us'.format(**entry['moving']),
              'simulate 3 s %.1f/%.1f ms' % tuple(entry['simulate_3s_ms']), flush=True)
    out['load_after'] = os.getloadavg()
    if path is None:
        write_results('preset_cost', out)
    else:
        with open(path, 'w') as f:
            json.dump(out, f, indent=1)


if __name__ == '__main__':
    main(*sys.argv[1:2])
