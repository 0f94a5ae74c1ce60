# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The transducer + logger model: features against the plant's output rate, and its cost.

For each preset of ``hydraulic_axis.compare.report_presets()`` the paper's experiment is
simulated offline with outputs every 10 us (skipped with BENCH_QUICK=1, and for a preset whose
fixed line grid is coarser), 0.1 ms and 1 ms; the
p_A / p_B peaks are reported raw (no transducer) and through the measurement file's sensor
model, and every feature's difference between 1 ms and 0.1 ms outputs through the sensor (issue
8 item 3 asks for <= 0.3 bar). Also timed: applying the sensor model to a 3 s trace at 1 ms and
0.1 ms (best of 5). Writes bench/results/sensor.json.
"""

import os
import time

from benchutil import write_results

QUICK = os.environ.get('BENCH_QUICK') == '1'


def main():
    from hydraulic_axis.compare import report_presets, sense
    from hydraulic_axis.compare.features import extract
    from hydraulic_axis.compare.loaders import from_model
    from hydraulic_axis.compare.measurements import load_measurement
    from hydraulic_axis.model import load_preset, ParamError, simulate
    from hydraulic_axis.model.valve_program import ValveProgram

    meas = load_measurement()
    program = ValveProgram()
    rates = (1e-3, 1e-4) if QUICK else (1e-3, 1e-4, 1e-5)
    result = {'sensor': meas.sensor.to_dict(), 'presets': {}}
    print(f'sensor: {meas.sensor.describe()}')
    for preset in report_presets():
        params = load_preset(preset)
        rows = {}
        for dt in rates:
            try:
                params.line_grid(dt)
            except ParamError as exc:   # a fixed line grid coarser than dt (lab_rig: 0.1 ms)
                print(f'{preset:16s} output every {dt * 1e3:5g} ms: skipped ({exc})')
                continue
            trace = from_model(simulate(params, program, 3.0, dt=dt))
            raw = extract(trace).values
            best = float('inf')
            for _ in range(5 if dt >= 1e-4 else 1):
                start = time.perf_counter()
                sensed_trace = sense(trace, meas)
                best = min(best, time.perf_counter() - start)
            sensed = extract(sensed_trace).values
            rows[f'{dt * 1e3:g} ms'] = {'raw': raw, 'sensed': sensed, 'sense_time_s': best}
            print(f'{preset:16s} output every {dt * 1e3:5g} ms: p_A peak raw '
                  f'{raw["p_a_peak_bar"]:6.2f} bar, sensed {sensed["p_a_peak_bar"]:6.2f} bar; '
                  f'p_B peak raw {raw["p_b_peak_bar"]:5.2f}, sensed '
                  f'{sensed["p_b_peak_bar"]:5.2f} bar; sensor model {best * 1e3:.1f} ms')
        coarse, fine = rows['1 ms']['sensed'], rows['0.1 ms']['sensed']
        diff = {name: coarse[name] - fine[name] for name in coarse}
        worst = max((abs(v), k) for k, v in diff.items() if k.endswith('_bar'))
        print(f'{preset:16s} sensed 1 ms - 0.1 ms: ' + ', '.join(
            f'{k} {v:+.3f}' for k, v in diff.items() if k.endswith('_bar'))
            + f'; largest {worst[0]:.3f} bar ({worst[1]})')
        result['presets'][preset] = {'rates': rows, 'sensed_1ms_minus_0p1ms': diff,
                                     'largest_pressure_difference_bar': worst[0]}
    write_results('sensor', result)


if __name__ == '__main__':
    main()
