# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``hydraulic-axis sweep``: parameter studies of the experiment's features, on Dask.

Methods (``--method``):

``grid``
    full factorial, ``--levels`` values per parameter between its bounds;
``lhs``
    ``--samples`` points of a Latin hypercube between the bounds (``scipy.stats.qmc``);
``mc``
    Monte Carlo: ``--samples`` normal draws around each parameter's start value with its stated
    uncertainty (``--uncertainty NAME=SD``, 1 sigma), clipped to the bounds;
``oat``
    one at a time: the start point, then each parameter alone over ``--levels`` values between
    its bounds, the others at their start values;
``sobol``
    variance-based: Saltelli's sampling (a scrambled Sobol' sequence of dimension 2d split into
    matrices A and B, plus the d matrices AB_i = A with column i from B; ``--samples`` base
    points, a power of 2, so N (d + 2) runs), first-order indices by Saltelli et al. (2010,
    Table 2 (b)) and total indices by Jansen (1999), with 95 % bootstrap intervals.

Every run is one simulation of the experiment (``--preset``/``--params``, ``--set``,
``--program``, ``--duration``) and its features (hydraulic_axis.compare.features). Outputs in
``--out``: ``table.csv`` and ``table.parquet`` (one row per run, in run order: run, block,
parameters, features, ok, error), ``sensitivity.csv`` / ``sensitivity.json`` (per feature and
parameter: the method's influence measure and the rank), ``sensitivity.png`` (ranking) and
``scatter.png`` (features against parameters); ``journal.jsonl`` (every finished run as it
completes) and ``run.json`` (the arguments) for ``--resume DIR``. Interrupted (SIGINT, at any
phase): the finished rows are written, the others marked ``not run (interrupted)``, no
figures, exit status 130; no Dask worker for 20 s: the same, one line on stderr, exit 3
(doc/cluster.md).

Influence measure per method: sobol - total index S_T (first-order S_1 beside it); lhs, mc,
grid - |Spearman rank correlation| of feature and parameter; oat - the feature's range over
that parameter's sweep [feature unit].
"""

import json
import math
import sys
import time

from hydraulic_axis.commands.fit import (add_engine_arguments, add_experiment_arguments, JOURNAL,
                                         parse_pairs, prepare_out, program_arguments,
                                         resume_arguments, stopped_status, write_manifest)
from hydraulic_axis.errors import UserError
from hydraulic_axis.fit.report import clean_json
from hydraulic_axis.fit.sweep import (design, OUTPUTS, plot_scatter, plot_sensitivity,
                                      run_design, sensitivity, SWEEP_METHODS, table_columns,
                                      unresolved_indices, write_sensitivity_csv, write_tables)


def add_arguments(parser):
    parser.add_argument('--method', choices=SWEEP_METHODS, default='lhs',
                        help='grid, lhs (default), mc, oat or sobol')
    parser.add_argument('--param', metavar='NAME[=START[:LOWER:UPPER]]', action='append',
                        default=[], help='parameter to vary (repeatable); bounds default to '
                        'the parameter range, START is the nominal value')
    parser.add_argument('--uncertainty', metavar='NAME=SD', action='append', default=[],
                        help='1-sigma uncertainty of a parameter for mc [its unit]')
    parser.add_argument('--samples', metavar='N', type=int, default=None,
                        help='lhs/mc: runs (default 256); sobol: base points, a power of 2 '
                        '(default 256)')
    parser.add_argument('--levels', metavar='N', type=int, default=5,
                        help='grid/oat: values per parameter (default 5)')
    parser.add_argument('--features', metavar='A,B,...',
                        help='features to rank (default: all)')
    parser.add_argument('--seed', metavar='N', type=int, default=1, help='random seed (1)')
    parser.add_argument('--measurement', metavar='FILE',
                        help='features YAML giving the experiment conditions (default '
                        'gregov2010.yaml)')
    add_experiment_arguments(parser)
    add_engine_arguments(parser)
    parser.add_argument('--chunk', metavar='N', type=int, default=8,
                        help='simulations per Dask task (default 8)')
    parser.add_argument('--out', metavar='DIR', default='out/sweep',
                        help='output directory (default out/sweep)')
    parser.add_argument('--overwrite', action='store_true',
                        help='replace the outputs of an earlier sweep in DIR')


def run(args) -> int:
    from hydraulic_axis.compare.features import FEATURES
    from hydraulic_axis.fit.engine import check_scheduler, Engine, hold, Interrupts, Journal
    from hydraulic_axis.fit.problem import make_experiment, make_parameter, parse_parameter

    resuming = bool(args.resume)
    if resuming:
        args = resume_arguments(args, 'sweep', add_arguments)
    if args.scheduler:
        check_scheduler(args.scheduler)
    exp = make_experiment('sweep', args.measurement, args.preset, args.params,
                          parse_pairs(args.overrides, '--set'), program_arguments(args.program),
                          args.duration, args.dt, where='command line')
    if not args.param:
        raise UserError('no parameter to vary: give --param NAME[=START[:LOWER:UPPER]]')
    params = [parse_parameter(text, exp.base_flat) for text in args.param]
    names = [p.name for p in params]
    if len(set(names)) != len(names):
        raise UserError('a parameter is given twice with --param')
    sds = parse_pairs(args.uncertainty, '--uncertainty')
    for key, text in sds.items():
        if key not in names:
            raise UserError(f'--uncertainty {key}: not one of the --param names')
        try:
            sd = float(text)
        except ValueError:
            raise UserError(f'--uncertainty {key}={text!r}: expected a number') from None
        i = names.index(key)
        p = params[i]
        params[i] = make_parameter(p.name, p.start, p.lower, p.upper, sd,
                                   where=f'--uncertainty {key}')
    features = list(FEATURES)
    if args.features:
        features = [f.strip() for f in args.features.split(',') if f.strip()]
        for f in features:
            if f not in FEATURES:
                raise UserError(f'--features: unknown feature {f!r} (known: '
                                f'{", ".join(FEATURES)})')
    points, blocks = design(args.method, params, args.samples, args.levels, args.seed)
    out = prepare_out(args.out, args.overwrite, OUTPUTS, resuming)
    if not resuming:
        write_manifest(out, 'sweep', args)
    journal = Journal(out / JOURNAL, fresh=not resuming)
    started = time.perf_counter()
    workers = 0
    tables_note = None
    try:
        with Interrupts() as stop:
            with Engine(args.scheduler, args.workers, not args.no_progress, stop,
                        journal, args.worker_timeout) as engine:
                workers = engine.worker_count
                results = run_design(engine, exp, names, points, args.chunk)
                elapsed = time.perf_counter() - started
                hold('write', stop)
                # the tables before the cluster is closed (which takes seconds): after SIGINT
                # the finished rows are on disk at once
                cols = table_columns(names, features, points, blocks, results,
                                     results.lost if results.lost and not stop.requested
                                     else 'interrupted')
                tables_note = write_tables(cols, out)
                sens = sensitivity(args.method, names, features, cols, blocks, args.seed)
                unresolved = unresolved_indices(sens)
                summary = write_sensitivity(args, params, points, results, cols, sens,
                                            unresolved, workers, elapsed, exp, out,
                                            stop.requested)
            if not (results.interrupted or stop.requested):
                plot_sensitivity(sens, names, out / 'sensitivity.png', args.method)
                plot_scatter(cols, names, features, out / 'scatter.png')
            interrupted = stop.requested
    finally:
        journal.close()
    for feat, rows in sens.items():
        if rows and rows[0].get('constant'):
            print(f'{feat:<18} constant over the box (no parameter influences it)')
        elif rows:
            print(f'{feat:<18} ' + ', '.join(f'{r["rank"]}. {r["parameter"]} '
                                             f'({r["value"]:.3g})' for r in rows[:3]))
    if unresolved:
        print('unresolved (95 % interval wider than the index): '
              + '; '.join(f'{u["feature"]}/{u["parameter"]} {u["index"]} {u["value"]:.3g} '
                          f'[{u["low"]:.3g}, {u["high"]:.3g}]' for u in unresolved[:6])
              + (f' and {len(unresolved) - 6} more' if len(unresolved) > 6 else '')
              + f'; about {summary["base_points_to_resolve"]} base points (--samples) would '
                f'resolve them (now {unresolved[0]["runs_used"]})')
    note = ''
    if interrupted:
        note = '; INTERRUPTED, the finished rows are written'
    elif results.lost:
        note = f'; STOPPED ({results.lost}), the finished rows are written'
    resumed = f' ({results.resumed} from the journal)' if results.resumed else ''
    print(f'{args.method}: {results.done}/{len(points)} runs{resumed} in {elapsed:.1f} s on '
          f'{workers} workers ({(results.done - results.resumed) / elapsed:.1f} sims/s)' + note)
    for name in OUTPUTS:
        if (out / name).exists():
            print(f'wrote {out / name}')
    if tables_note:
        print(f'sweep: {tables_note}', file=sys.stderr)
    sys.stdout.flush()
    if interrupted or results.lost:
        return stopped_status('sweep', '' if interrupted else results.lost, results.done, out)
    return 0


def write_sensitivity(args, params, points, results, cols, sens, unresolved, workers, elapsed,
                      exp, out, interrupted):
    """sensitivity.csv and sensitivity.json; returns the JSON's summary."""
    write_sensitivity_csv(sens, out / 'sensitivity.csv')
    summary = {'format': 'hydraulic_axis.sweep', 'version': 1, 'method': args.method,
               'parameters': [{'name': p.name, 'start': p.start, 'lower': p.lower,
                               'upper': p.upper,
                               'uncertainty': p.uncertainty if math.isfinite(p.uncertainty)
                               else None} for p in params],
               'runs': len(points), 'finished': results.done, 'resumed': results.resumed,
               'failed': int(sum(not ok for ok in cols['ok'])) - (len(points) - results.done),
               'interrupted': bool(interrupted),
               'lost': results.lost or None, 'workers': workers,
               'wall_time_s': elapsed, 'experiment': {'source': exp.source,
                                                      'program': repr(exp.program),
                                                      'duration_s': exp.duration,
                                                      'dt_s': exp.dt},
               'sensitivity': sens, 'unresolved': unresolved,
               'base_points_to_resolve': max((u['base_points_to_resolve'] for u in unresolved),
                                             default=None)}
    (out / 'sensitivity.json').write_text(json.dumps(clean_json(summary), indent=2) + '\n',
                                          encoding='utf-8')
    return summary
