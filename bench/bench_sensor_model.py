# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The transducers integrated in the model (sensor.*): step cost, and the features' dependence on
the plant's output rate with the sensor in the model against the post-filter of the samples.

Prints the figures and writes bench/results/sensor_model.json. BENCH_QUICK=1: fewer
repetitions and one preset for the features (a check that the benchmark runs).
"""

import os
import time

import numpy as np

from benchutil import write_results
from hydraulic_axis.compare import sense
from hydraulic_axis.compare.features import extract
from hydraulic_axis.compare.loaders import from_model
from hydraulic_axis.compare.measurements import load_measurement
from hydraulic_axis.model import load_preset, Params, Plant, simulate
from hydraulic_axis.model.valve_program import ValveProgram

QUICK = os.environ.get('BENCH_QUICK', '') not in ('', '0')
PRESSURE_FEATURES = ('p_a_peak_bar', 'p_b_peak_bar', 'p_a_motion_bar', 'p_b_motion_bar',
                     'p_a_end_bar', 'p_b_end_bar')
SENSORS = {'none': {'sensor.model': 'none'},
           'first_order': {'sensor.model': 'first_order', 'sensor.rise_time': 1.5e-3},
           'second_order': {'sensor.model': 'second_order', 'sensor.natural_frequency': 1000.0,
                            'sensor.damping': 0.7}}


def _run_steps(plant, commands):
    plant.reset()
    step = plant.step
    start = time.perf_counter()
    for u in commands:
        step(u)
    return (time.perf_counter() - start) / len(commands) * 1e6


def costs(repeat, steps=3000):
    """Mean cost of one 1 ms Plant.step [us] on the paper's programme, per sensor model.

    The variants of one preset run interleaved, round after round, so that a change of the
    machine's load hits all of them alike; best and median over the rounds.
    """
    program = ValveProgram()
    out = {}
    for preset, locations in (('paper_simulation', ('cylinder',)),
                              ('lab_rig', ('cylinder', 'valve'))):
        base = load_preset(preset)
        plants = {}
        for name, flat in SENSORS.items():
            for location in locations:
                params = Params.from_flat({**flat, 'sensor.location': location}, base=base)
                plants[f'{preset} {name} {location}'] = Plant(params)
        commands = [program(i * 1e-3) for i in range(steps)]
        times = {key: [] for key in plants}
        for plant in plants.values():
            plant.step(0.0)
        for _ in range(repeat):
            for key, plant in plants.items():
                times[key].append(_run_steps(plant, commands))
        for key, values in times.items():
            out[key] = {'best': min(values), 'median': float(np.median(values)),
                        'rounds': repeat}
            print(f'{key:36s} best {out[key]["best"]:6.2f} us  median '
                  f'{out[key]["median"]:6.2f} us', flush=True)
    return out


def offline_costs(repeat):
    """Cost per 1 ms step of the compiled offline loop (simulate, 3 s, no Python per step) [us]:
    the kernel's own cost of the transducer, without the Python overhead of Plant.step."""
    program = ValveProgram()
    out = {}
    for preset in ('paper_simulation', 'lab_rig'):
        base = load_preset(preset)
        variants = {f'{preset} {name}': Params.from_flat(flat, base=base)
                    for name, flat in SENSORS.items()}
        times = {key: [] for key in variants}
        for params in variants.values():
            simulate(params, program, 0.01)
        for _ in range(repeat):
            for key, params in variants.items():
                start = time.perf_counter()
                simulate(params, program, 3.0)
                times[key].append((time.perf_counter() - start) / 3001 * 1e6)
        for key, values in times.items():
            out[key] = {'best': min(values), 'median': float(np.median(values)),
                        'rounds': repeat}
            print(f'offline {key:28s} best {out[key]["best"]:6.2f} us  median '
                  f'{out[key]["median"]:6.2f} us', flush=True)
    return out


def features(params, dt, measurement, in_model):
    if in_model:
        params = measurement.sensor.in_model(params)
    else:
        params = params.replace(sensor__model='none')
    trace = from_model(simulate(params, ValveProgram(), 3.0, dt=dt))
    return extract(sense(trace, measurement)).values


def rate_dependence(cases):
    measurement = load_measurement()
    out = {}
    for preset, flat in cases:
        params = Params.from_flat(flat, base=load_preset(preset))
        label = preset + ''.join(f' {k}={v}' for k, v in flat.items())
        for in_model in (False, True):
            coarse = features(params, 1e-3, measurement, in_model)
            fine = features(params, 1e-4, measurement, in_model)
            chain = 'in-model' if in_model else 'post-filter'
            row = {name: {'1ms': coarse[name], '0.1ms': fine[name],
                          'difference': coarse[name] - fine[name]} for name in PRESSURE_FEATURES}
            out[f'{label} {chain}'] = row
            print(f'{label} [{chain}] 1 ms - 0.1 ms: ' + ', '.join(
                f'{name[:-4]} {row[name]["difference"]:+.3f}' for name in PRESSURE_FEATURES),
                flush=True)
    return out


def main():
    cases = [('paper_simulation', {})]
    if not QUICK:
        cases += [('paper_simulation', {'valve.model': 'lag', 'valve.time_constant': 0.005}),
                  ('paper_simulation', {'valve.model': 'lag', 'valve.time_constant': 0.02}),
                  ('paper_simulation', {'supply.mode': 'pump'}), ('lab_rig', {}),
                  ('lab_rig', {'valve.model': 'ideal'})]
    result = {'plant_step_us': costs(2 if QUICK else 15),
              'offline_step_us': offline_costs(2 if QUICK else 9),
              'features_1ms_minus_0p1ms_bar': rate_dependence(cases),
              'load_average': os.getloadavg()}
    print('load average', result['load_average'])
    write_results('sensor_model_quick' if QUICK else 'sensor_model', result)


if __name__ == '__main__':
    main()
