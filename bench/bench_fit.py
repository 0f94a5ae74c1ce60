# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Simulations per second of the 3 s experiment on Dask (1 and 2 workers), and a 4-parameter fit.

Goal (issue 11): >= 1000 simulations of the paper's 3 s experiment (preset paper_simulation, valve
open 1-2 s, features extracted) in <= 30 s on this 2-core machine. Timed: the sweep engine as
``hydraulic-axis sweep`` uses it (LocalCluster, warm workers, chunks of 8 simulations per task):
``N`` Latin-hypercube points of friction.coulomb / friction.viscous, for 1 and for 2 workers;
the start-up of the cluster (worker processes, kernel load) is timed apart. Then the time of a
4-parameter trf fit (F_c0, F_s0, c_s, sigma) to the paper's features (gregov2010.yaml) on
preset lab_rig (the rig as built), 2 workers. Quick mode (``BENCH_QUICK=1``): 64 simulations, a
fit of at most 2 iterations. Writes bench/results/fit.json.
"""

import os
import time

from benchutil import write_results

QUICK = os.environ.get('BENCH_QUICK') == '1'
N_SIMS = 64 if QUICK else 1000
GOAL_SIMS, GOAL_S = 1000, 30.0


def sims_per_second(workers):
    from hydraulic_axis.fit.engine import Engine
    from hydraulic_axis.fit.problem import make_experiment, make_parameter
    from hydraulic_axis.fit.sweep import design, run_design

    exp = make_experiment('bench', preset='paper_simulation')
    params = [make_parameter('friction.coulomb', 200.0, 0.0, 800.0, base=exp.base_flat),
              make_parameter('friction.viscous', 220.0, 0.0, 2000.0, base=exp.base_flat)]
    points, _ = design('lhs', params, samples=N_SIMS, seed=1)
    t0 = time.perf_counter()
    with Engine(workers=workers, progress=False) as engine:
        t1 = time.perf_counter()
        run_design(engine, exp, [p.name for p in params], points[:2 * workers], chunk=1)
        t2 = time.perf_counter()
        out = run_design(engine, exp, [p.name for p in params], points, chunk=8)
        t3 = time.perf_counter()
    assert out.done == N_SIMS and all(r[1] for r in out)
    return {'workers': workers, 'simulations': N_SIMS, 'wall_s': t3 - t2,
            'sims_per_s': N_SIMS / (t3 - t2), 'cluster_start_s': t1 - t0,
            'first_tasks_s': t2 - t1}


def four_parameter_fit():
    from hydraulic_axis.fit.engine import Engine
    from hydraulic_axis.fit.problem import make_experiment, make_parameter, Problem
    from hydraulic_axis.fit.solve import fit

    exp = make_experiment('paper', preset='lab_rig')
    bounds = {'friction.coulomb': (0.0, 1500.0), 'friction.stribeck': (0.0, 3000.0),
              'friction.stribeck_velocity': (1e-3, 0.2), 'friction.viscous': (0.0, 3000.0)}
    params = [make_parameter(n, None, lo, hi, base=exp.base_flat)
              for n, (lo, hi) in bounds.items()]
    problem = Problem(params, [exp]).check()
    with Engine(workers=2, progress=False) as engine:
        t0 = time.perf_counter()
        result = fit(problem, engine, 'trf', max_nfev=2 if QUICK else None)
        t1 = time.perf_counter()
    return {'wall_s': t1 - t0, 'simulations': result.nfev, 'converged': result.converged,
            'cost': result.cost, 'message': result.message,
            'fitted': dict(zip(problem.names, map(float, result.x))), 'workers': 2,
            'preset': 'lab_rig'}


def main():
    load_start = os.getloadavg()
    print(f'load average at start: {load_start}')
    rates = [sims_per_second(w) for w in (1, 2)]
    for r in rates:
        print(f'{r["workers"]} worker(s): {r["simulations"]} simulations of the 3 s experiment '
              f'in {r["wall_s"]:.2f} s = {r["sims_per_s"]:.1f} sims/s (cluster start '
              f'{r["cluster_start_s"]:.1f} s)')
    best = max(r['sims_per_s'] for r in rates)
    time_for_goal = GOAL_SIMS / best
    print(f'{GOAL_SIMS} simulations would take {time_for_goal:.1f} s at the best rate '
          f'(goal <= {GOAL_S:g} s): {"met" if time_for_goal <= GOAL_S else "NOT met"}')
    f = four_parameter_fit()
    print(f'4-parameter fit to the paper features: {f["wall_s"]:.1f} s, {f["simulations"]} '
          f'simulations, converged {f["converged"]}, cost {f["cost"]:.4g}')
    write_results('fit', {'quick': QUICK, 'rates': rates,
                          'speedup_2_workers': rates[1]['sims_per_s'] / rates[0]['sims_per_s'],
                          'seconds_for_1000_sims': time_for_goal,
                          'goal': {'simulations': GOAL_SIMS, 'seconds': GOAL_S,
                                   'met': bool(time_for_goal <= GOAL_S)},
                          'four_parameter_fit': f,
                          'load_average_at_start': load_start})
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
