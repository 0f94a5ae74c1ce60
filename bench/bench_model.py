# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Model benchmark: cost of one 1 ms Plant.step with lumped and with transmission lines, the
offline 3 s experiment, numba start-up, and a solve_ivp solution of the same (lumped) model at
the same accuracy, side by side.

Each Plant.step figure comes with its split: the compiled model alone (kernel.run over the
same spool trajectory, no Python), the rest being Python overhead, itemised as the spool
step (SpoolModel.step), the compiled call from Python (kernel.plant_step: model + dispatch)
and the Sample built from the row.

Prints the figures and writes bench/results/model.json. BENCH_QUICK=1: fewer repetitions,
no solve_ivp tolerance scan (a check that the benchmark runs, not figures to quote).
"""

import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time

import numpy as np

from benchutil import write_results
from hydraulic_axis.model import kernel as k, list_presets, load_preset, Plant, simulate
from hydraulic_axis.model.plant import initial_lines, initial_state, Sample
from hydraulic_axis.model.reference import solve_reference
from hydraulic_axis.model.valve import spool_trajectory, SpoolModel
from hydraulic_axis.model.valve_program import ValveProgram

HERE = Path(__file__).resolve().parent
BAR = 1e5
QUICK = os.environ.get('BENCH_QUICK', '') not in ('', '0')
LINE_MODELS = ('lumped', 'transmission')


def best_of(fn, repeat=5):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times), float(np.median(times))


def _per_step(fn, steps, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append((time.perf_counter() - start) / steps * 1e6)
    return times


def step_cost(params, program, steps=3000, repeat=5):
    """Mean cost of one Plant.step [us] over ``steps`` steps: best, median, worst of repeats,
    and its split (medians [us]): the compiled model alone, Python overhead (the difference)
    and its parts."""
    plant = Plant(params)
    dt = plant.dt
    commands = [program(i * dt) for i in range(steps)]
    plant.step(0.0)

    def stepping():
        plant.reset()
        step = plant.step
        for u in commands:
            step(u)

    y_start, y_end = spool_trajectory(params, np.array(commands), dt)
    s0, ln0 = initial_state(params), initial_lines(params, dt)
    p, n = params.to_array(dt), plant.n_substeps
    states, outs = np.empty((steps, k.N_STATE)), np.empty((steps, k.N_OUT))
    pairs = list(zip(y_start.tolist(), y_end.tolist()))

    def compiled():
        k.run(s0.copy(), ln0.copy(), y_start, y_end, p, dt, n, states, outs)

    def calls():
        w, ln, plant_step = plant._w.copy(), ln0.copy(), k.plant_step
        w[k.W_S:k.W_P] = s0
        for a, b in pairs:
            plant_step(w, ln, a, b, 0.0, 0.0)

    def spool():
        spool_step = SpoolModel(params, dt).step
        for u in commands:
            spool_step(u)

    def sample():
        row, end, make = plant._row, k.R_END, Sample._make
        for _ in range(steps):
            values = row.tolist()
            values[end] = int(values[end])
            make(values)

    compiled()
    parts = {'stepping': stepping, 'compiled': compiled, 'calls': calls, 'spool': spool,
             'sample': sample}
    runs = {name: [] for name in parts}
    for _ in range(repeat):        # interleaved, so that the split compares like with like
        for name, fn in parts.items():
            runs[name] += _per_step(fn, steps, 1)
    med = {name: float(np.median(r)) for name, r in runs.items()}
    times = runs['stepping']
    median = med['stepping']
    split = {'compiled_model_us': med['compiled'],
             'python_overhead_us': median - med['compiled'],
             'spool_step_us': med['spool'], 'plant_step_call_us': med['calls'],
             'sample_build_us': med['sample']}
    return {'best': min(times), 'median': median, 'worst': max(times),
            'runs': len(times), 'substeps': plant.n_substeps, 'split': split}


def line_costs(base, program, busy, repeat):
    """Plant.step cost for each line model, on the paper experiment and always moving."""
    out = {}
    for model in LINE_MODELS:
        params = base.replace(line__model=model)
        entry = {'paper_experiment': step_cost(params, program, repeat=repeat),
                 'always_moving': step_cost(params, busy, repeat=repeat)}
        if model == 'transmission':
            grid = params.line_grid(1e-3)
            entry['grid'] = {'line_steps_per_plant_step': grid.steps,
                             'reaches': list(grid.segments),
                             'wave_speed_m_s': list(grid.speed),
                             'wave_speed_nominal_m_s': grid.speed_nominal}
        out[model] = entry
    if 'lab_rig' in list_presets():     # the rig as it was: solenoid valve, hoses, pump
        params = load_preset('lab_rig')
        out['lab_rig preset'] = {'paper_experiment': step_cost(params, program, repeat=repeat),
                                 'always_moving': step_cost(params, busy, repeat=repeat)}
    return out


def errors(t, x, p_a, p_b, ref, program):
    keep = np.ones(len(t), bool)
    for ti in [e for e, _ in program.edges()] + [e for e, _ in ref.end_stop_times]:
        keep &= ~((t >= ti) & (t < ti + 0.010))
    return {'position_m': float(np.max(np.abs(x - ref.x))),
            'p_a_bar': float(np.max(np.abs(p_a - ref.p_a)[keep]) / BAR),
            'p_b_bar': float(np.max(np.abs(p_b - ref.p_b)[keep]) / BAR)}


def startup(cache_dir):
    code = ('import time; t0 = time.perf_counter(); '
            'from hydraulic_axis.model import Plant, load_preset; '
            'p = Plant(load_preset()); p.step(1.0); '
            'print(time.perf_counter() - t0)')
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    start = time.perf_counter()
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                         check=True)
    return float(out.stdout.strip()), time.perf_counter() - start


def print_costs(costs):
    for model, entry in costs.items():
        for case, c in entry.items():
            if case == 'grid':
                continue
            print(f'Plant.step, {model} lines, {case.replace("_", " ")}: {c["best"]:.2f} us best, '
                  f'{c["median"]:.2f} median, {c["worst"]:.2f} worst of {c["runs"]} runs '
                  f'({c["substeps"]} RK4 substeps; target <= 20 us)')
            sp = c['split']
            print(f'  split (medians): compiled model {sp["compiled_model_us"]:.2f} us + Python '
                  f'{sp["python_overhead_us"]:.2f} us (spool step {sp["spool_step_us"]:.2f}, '
                  f'compiled call from Python {sp["plant_step_call_us"]:.2f}, Sample '
                  f'{sp["sample_build_us"]:.2f})')
        if 'grid' in entry:
            g = entry['grid']
            print(f'  transmission grid: {g["line_steps_per_plant_step"]} line steps per 1 ms, '
                  f'{g["reaches"]} reaches, c {g["wave_speed_m_s"][0]:.1f} m/s '
                  f'(nominal {g["wave_speed_nominal_m_s"]:.1f})')
    print(f'load average now: {os.getloadavg()}')


def main() -> int:
    params = load_preset('paper_simulation')
    program = ValveProgram()
    duration = 3.0
    repeat = 2 if QUICK else 7
    load_start = os.getloadavg()
    with tempfile.TemporaryDirectory() as cache:
        cold_in, cold_total = startup(cache)
        warm_in, warm_total = startup(cache)
    simulate(params, program, duration)
    best, median = best_of(lambda: simulate(params, program, duration), 2 if QUICK else 5)
    lines_params = params.replace(line__model='transmission')
    simulate(lines_params, program, duration)
    lines_best, lines_median = best_of(lambda: simulate(lines_params, program, duration),
                                       2 if QUICK else 5)
    trace = simulate(params, program, duration)
    busy = ValveProgram(start_delay=0.0, on_time=0.25, pause=0.0, repetitions=12,
                        direction='alternate')
    costs = line_costs(params, program, busy, repeat)
    step = costs['lumped']['paper_experiment']
    step_best, step_median, n_sub = step['best'], step['median'], step['substeps']
    busy_best = costs['lumped']['always_moving']['best']
    busy_median = costs['lumped']['always_moving']['median']
    if QUICK:
        write_results('model_quick', {'plant_step_us_by_line_model': costs,
                                      'load_average_at_start': load_start})
        print_costs(costs)
        return 0

    tight_start = time.perf_counter()
    ref = solve_reference(params, program.edges(), duration, trace.t, rtol=1e-9)
    tight_time = time.perf_counter() - tight_start
    plant_err = errors(trace.t, trace.x, trace.p_a, trace.p_b, ref, program)

    # solve_ivp (Radau, same equations and events) at loosening tolerances
    scan = []
    for rtol in (1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3):
        start = time.perf_counter()
        try:
            sol = solve_reference(params, program.edges(), duration, trace.t, rtol=rtol)
        except RuntimeError as exc:
            scan.append({'rtol': rtol, 'failed': str(exc)})
            continue
        elapsed = time.perf_counter() - start
        scan.append({'rtol': rtol, 'time_s': elapsed, 'rhs_evaluations': sol.n_rhs,
                     'errors': errors(trace.t, sol.x, sol.p_a, sol.p_b, ref, program)})
    ok = [r for r in scan if 'errors' in r]
    # (a) as accurate as the plant: each error within 1.25x the plant's, or below the
    # resolution of the rtol 1e-9 reference itself (1 um, 0.02 bar)
    floor = {'position_m': 1e-6, 'p_a_bar': 0.02, 'p_b_bar': 0.02}
    matching = [r for r in ok if all(r['errors'][key] <= max(1.25 * plant_err[key], floor[key])
                                     for key in plant_err)]
    # (b) meeting the tolerances (0.1 mm, 0.5 bar)
    spec = [r for r in ok if r['errors']['position_m'] < 1e-4 and r['errors']['p_a_bar'] < 0.5
            and r['errors']['p_b_bar'] < 0.5]
    ivp = max(matching, key=lambda r: r['rtol']) if matching else ok[0]
    ivp_spec = max(spec, key=lambda r: r['rtol']) if spec else ok[0]
    result = {
        'plant_step_us_by_line_model': costs,
        'offline_experiment_transmission_lines': {'wall_s_best': lines_best,
                                                  'wall_s_median': lines_median,
                                                  'real_time_factor': duration / lines_best},
        'load_average_at_start': load_start,
        'plant_step_us': {'best': step_best, 'median': step_median, 'substeps': n_sub,
                          'target': 20.0,
                          'note': 'mean over the paper experiment (valve-closed rest steps '
                                  'are exact equilibria and skip the substeps)'},
        'plant_step_us_always_moving': {'best': busy_best, 'median': busy_median,
                                        'note': 'valve alternating +-1 every 0.25 s, every '
                                                'step integrates all substeps'},
        'offline_experiment': {'duration_s': duration, 'wall_s_best': best,
                               'wall_s_median': median, 'real_time_factor': duration / best,
                               'target_real_time_factor': 50.0},
        'startup_import_and_first_step_s': {'cold_numba_compile': cold_in,
                                            'warm_cached': warm_in,
                                            'cold_process_total': cold_total,
                                            'warm_process_total': warm_total},
        'accuracy_vs_radau_rtol_1e-9': plant_err,
        'reference_radau_rtol_1e-9_s': tight_time,
        'solve_ivp_same_accuracy': ivp,
        'ratio_solve_ivp_over_plant_offline': ivp['time_s'] / best,
        'solve_ivp_meeting_issue_tolerances': ivp_spec,
        'ratio_solve_ivp_tolerances_over_plant_offline': ivp_spec['time_s'] / best,
        'solve_ivp_scan': scan,
    }
    write_results('model', result)
    print_costs(costs)
    print(f'offline 3 s experiment with transmission lines: {lines_best * 1e3:.2f} ms -> '
          f'{duration / lines_best:.0f}x real time')
    print(f'Plant.step (1 ms, {n_sub} RK4 substeps, from Python): {step_best:.2f} us best, '
          f'{step_median:.2f} us median (target <= 20 us), mean over the paper experiment')
    print(f'Plant.step while always moving (valve +-1 every 0.25 s): {busy_best:.2f} us best, '
          f'{busy_median:.2f} us median')
    print(f'offline 3 s experiment (compiled loop): {best * 1e3:.2f} ms -> '
          f'{duration / best:.0f}x real time (target >= 50x)')
    print(f'start-up, import + first step: cold (numba compiles) {cold_in:.2f} s, '
          f'warm (cache) {warm_in:.2f} s')
    print(f'accuracy vs Radau rtol 1e-9: position {plant_err["position_m"] * 1e3:.4f} mm, '
          f'p_a {plant_err["p_a_bar"]:.3f} bar, p_b {plant_err["p_b_bar"]:.3f} bar '
          '(outside 10 ms after switches/impact)')
    print(f'solve_ivp Radau as accurate as the plant (rtol {ivp["rtol"]:g}): '
          f'{ivp["time_s"]:.3f} s, {ivp["rhs_evaluations"]} rhs calls -> '
          f'{ivp["time_s"] / best:.0f}x the compiled plant offline')
    print(f'solve_ivp Radau just meeting 0.1 mm / 0.5 bar (rtol {ivp_spec["rtol"]:g}): '
          f'{ivp_spec["time_s"]:.3f} s -> {ivp_spec["time_s"] / best:.0f}x; '
          f'Radau rtol 1e-9: {tight_time:.2f} s')
    for r in scan:
        if 'errors' in r:
            e = r['errors']
            print(f'  rtol {r["rtol"]:g}: {r["time_s"]:.3f} s, position {e["position_m"]:.2e} m, '
                  f'p_a {e["p_a_bar"]:.3f} bar, p_b {e["p_b_bar"]:.3f} bar')
        else:
            print(f'  rtol {r["rtol"]:g}: failed ({r["failed"]})')
    print(f'wrote {HERE / "results" / "model.json"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
