# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``hydraulic-axis fit``: fit model parameters to measurements, with intervals.

Exit status: 0 converged, every fitted feature within its uncertainty, the residual variance
s^2 <= 2 and the intervals valid (probes pass, no stick-slip at the optimum); 1 otherwise (not
converged, outside, the model does not fit the data, intervals not valid: the results are
written, the report's first warnings say why); 130 interrupted (SIGINT) and 3 no Dask worker
left (the results so far are written; ``--resume DIR`` continues); 2 bad input.
"""

import argparse
import json
import math
import os
from pathlib import Path
import shlex
import sys
import time

from hydraulic_axis.commands.argtypes import float_in
from hydraulic_axis.errors import EXIT_INTERRUPTED, EXIT_NODE_FAILURE, UserError
from hydraulic_axis.fit.solve import METHODS, SMOOTH_WINDOWS_S
from hydraulic_axis.outputs import prepare_out_dir

OUTPUTS = ('fitted_params.yaml', 'report.json', 'report.md', 'residuals.png')
#: in --out: every finished simulation (engine.Journal) and the run's arguments (--resume)
JOURNAL = 'journal.jsonl'
#: the pickle journal of earlier versions: refused by --resume, never read
LEGACY_JOURNAL = 'journal.pkl'
MANIFEST = 'run.json'
#: options --resume takes anew (where the simulations run, not what they compute)
ENGINE_OPTIONS = ('scheduler', 'workers', 'no_progress', 'chunk', 'worker_timeout')


#: --worker-timeout S
WORKER_TIMEOUT = float_in('a number of seconds', lambda s: s > 0.0, 'seconds > 0')


def add_engine_arguments(parser):
    parser.add_argument('--scheduler', metavar='tcp://HOST:PORT',
                        help='use this running Dask scheduler (default: a LocalCluster here)')
    parser.add_argument('--workers', metavar='N', type=int,
                        help='LocalCluster worker processes (default: one per core)')
    parser.add_argument('--no-progress', action='store_true', help='no progress bar')
    parser.add_argument('--worker-timeout', metavar='S', type=WORKER_TIMEOUT,
                        help='stop (exit 3, finished simulations kept for --resume) when the '
                        'cluster has had no worker for S seconds (default 20)')
    parser.add_argument('--resume', metavar='DIR', help='continue the run whose --out is DIR '
                        '(killed or interrupted): its arguments from DIR/run.json, only the '
                        'simulations without a record in DIR/journal.jsonl are run; '
                        '--scheduler, --workers, --no-progress, --worker-timeout may be given '
                        'anew')


def add_experiment_arguments(parser):
    source = parser.add_mutually_exclusive_group()
    source.add_argument('--preset', metavar='NAME', help='base parameters config/NAME.yaml '
                        '(default paper_simulation)')
    source.add_argument('--params', metavar='FILE', help='base parameters from a ROS params '
                        'file')
    parser.add_argument('--set', metavar='NAME=VALUE', action='append', default=[],
                        dest='overrides', help='fixed parameter override (repeatable)')
    parser.add_argument('--program', metavar='KEY=VALUE', action='append', default=[],
                        help='valve program argument (start_delay, on_time, pause, '
                        'repetitions, amplitude, direction, ramp_time; default: the '
                        'measurement conditions)')
    parser.add_argument('--duration', metavar='S', type=float,
                        help='simulated time [s] (default: the measurement duration)')
    parser.add_argument('--dt', metavar='S', type=float, default=1e-3,
                        help='output step of the simulation [s] (default 0.001)')


def add_arguments(parser):
    parser.add_argument('--problem', metavar='FILE',
                        help='problem YAML (parameters, experiments, options); see '
                        'hydraulic_axis/fit/problem.py')
    parser.add_argument('--param', metavar='NAME[=START[:LOWER:UPPER]]', action='append',
                        default=[], help='parameter to fit (repeatable); bounds default to '
                        'the parameter range')
    parser.add_argument('--measurement', metavar='FILE',
                        help='features YAML (default gregov2010.yaml), data-logger CSV or bag')
    parser.add_argument('--features', metavar='A,B,...',
                        help='features to fit (default: all stated with an uncertainty)')
    parser.add_argument('--use', choices=('features', 'trace', 'both'),
                        help='what to fit for a measured trace (default trace)')
    parser.add_argument('--signals', metavar='A,B', help='trace signals to fit (default '
                        'p_a,p_b)')
    parser.add_argument('--align', choices=('offset', 'valve', 'pressure'),
                        help="how a measured trace is put on the model's clock: offset (the "
                        'command time fitted; default without a valve column), valve (the '
                        'measured command edge; default with one), pressure (each pressure '
                        'rise; biased)')
    parser.add_argument('--sigma', metavar='SIGNAL=VALUE', action='append', default=[],
                        help='1-sigma noise of a measured trace signal [SI: Pa, m, m/s]')
    parser.add_argument('--tolerances', metavar='FILE', help='features YAML whose '
                        'uncertainties judge a measured trace (default gregov2010.yaml)')
    add_experiment_arguments(parser)
    parser.add_argument('--method', choices=METHODS, help='trf (default, bounded local least '
                        'squares), multistart (Latin hypercube starts), global (differential '
                        'evolution, then trf)')
    parser.add_argument('--starts', metavar='N', type=int, help='multistart: number of starts '
                        '(default 8)')
    parser.add_argument('--generations', metavar='N', type=int,
                        help='global: largest number of generations (default 30)')
    parser.add_argument('--popsize', metavar='N', type=int,
                        help='global: population per parameter (default 10)')
    parser.add_argument('--smooth', metavar='S', type=float,
                        help="trace fits: window [s] of the coarse stage's averaged residuals "
                        '(default 0.05; 0: fit the samples only)')
    parser.add_argument('--seed', metavar='N', type=int, help='random seed (default 1)')
    parser.add_argument('--fd-step', metavar='H', type=float,
                        help='finite-difference step as a fraction of each bound span (0.01)')
    parser.add_argument('--max-evals', metavar='N', type=int,
                        help='largest number of trf iterations (default 30 (n + 1))')
    add_engine_arguments(parser)
    parser.add_argument('--out', metavar='DIR', default='out/fit',
                        help='output directory (default out/fit)')
    parser.add_argument('--overwrite', action='store_true',
                        help='replace the outputs of an earlier fit in DIR')


def parse_pairs(items, what):
    out = {}
    for item in items:
        key, sep, value = item.partition('=')
        if not sep or not key.strip():
            raise UserError(f'{what} {item!r}: expected KEY=VALUE')
        out[key.strip()] = value.strip()
    return out


def program_arguments(items):
    out = {}
    for key, text in parse_pairs(items, '--program').items():
        if key in ('direction',):
            out[key] = text
        elif key == 'repetitions':
            try:
                out[key] = int(text)
            except ValueError:
                raise UserError(f'--program repetitions={text!r}: expected an integer') \
                    from None
        else:
            try:
                out[key] = float(text)
            except ValueError:
                raise UserError(f'--program {key}={text!r}: expected a number') from None
    return out


def prepare_out(out, overwrite, names=OUTPUTS, resuming=False):
    """The ``--out`` directory of ``fit`` / ``sweep`` (:func:`.outputs.prepare_out_dir`): an
    earlier run's outputs in it are refused unless ``--overwrite`` or ``--resume``."""
    earlier = () if overwrite or resuming else (*names, JOURNAL, LEGACY_JOURNAL, MANIFEST)
    hint = f'--resume {out} to continue it, ' if (Path(out) / JOURNAL).exists() else ''
    return prepare_out_dir(out, earlier,
                           advice=f'give {hint}--overwrite to replace them or another --out')


def write_manifest(out, command, args) -> None:
    """``out/run.json``: the arguments of this run, for ``--resume`` (with the working directory
    they are relative to)."""
    stored = {k: v for k, v in vars(args).items()
              if not k.startswith('_') and k not in ('command', 'resume')}
    data = {'format': 'hydraulic_axis.run', 'version': 1, 'command': command,
            'cwd': os.getcwd(), 'arguments': stored}
    (Path(out) / MANIFEST).write_text(json.dumps(data, indent=2) + '\n', encoding='utf-8')


def resume_arguments(args, command, add_arguments) -> argparse.Namespace:
    """The arguments of the run in ``args.resume`` (its run.json), with this command line's
    engine options; the working directory becomes the stored one (relative input paths)."""
    where = Path(args.resume)
    defaults = argparse.ArgumentParser(add_help=False)
    add_arguments(defaults)
    blank = vars(defaults.parse_args([]))
    given = [k for k, v in vars(args).items() if k in blank and k not in ENGINE_OPTIONS
             and k not in ('resume', 'out') and v != blank[k]]
    if given:
        names = ', '.join('--' + k.replace('_', '-') for k in given)
        raise UserError(f'--resume {where}: takes only --scheduler, --workers, --no-progress, '
                        f'--worker-timeout (the rest comes from {where / MANIFEST}); got {names}')
    try:
        data = json.loads((where / MANIFEST).read_text(encoding='utf-8'))
        stored = data['arguments']
        kind = data['command']
    except FileNotFoundError:
        raise UserError(f'--resume {where}: no {MANIFEST} there (not the --out of a fit or '
                        f'sweep)') from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise UserError(f'--resume {where / MANIFEST}: unreadable ({exc})') from None
    if kind != command:
        raise UserError(f'--resume {where}: holds a {kind} run, not a {command}')
    if not (where / JOURNAL).exists():
        if (where / LEGACY_JOURNAL).exists():
            raise UserError(f'--resume {where / LEGACY_JOURNAL}: a journal in the pickle format '
                            f'of earlier versions; not read (unpickling a file can run any '
                            f'code); start the run again without --resume')
        raise UserError(f'--resume {where}: no {JOURNAL} there')
    resumed = argparse.Namespace(**dict(blank, **stored))
    for key in ENGINE_OPTIONS:
        if key in blank and getattr(args, key, None) != blank[key]:
            setattr(resumed, key, getattr(args, key))
    resumed.out = str(where.resolve())
    resumed.overwrite = True
    resumed.resume = resumed.out
    cwd = data.get('cwd')
    if cwd and Path(cwd).is_dir():
        os.chdir(cwd)
    return resumed


def stopped_status(command, lost, done, out) -> int:
    """Exit status and stderr line of a run that stopped early (interrupted or cluster lost)."""
    if lost:
        print(f'hydraulic-axis {command}: error: {lost}; the {done} finished simulations are '
              f'kept in {Path(out) / JOURNAL}, continue with --resume {out}', file=sys.stderr)
        return EXIT_NODE_FAILURE
    return EXIT_INTERRUPTED


def _split(text):
    return [s.strip() for s in text.split(',') if s.strip()] if text else None


def build_problem(args):
    from hydraulic_axis.fit.problem import load_problem, make_experiment, parse_parameter
    from hydraulic_axis.fit.problem import Problem
    if args.problem:
        problem = load_problem(args.problem)
        if args.param:
            base = problem.experiments[0].base_flat if problem.experiments else None
            for text in args.param:
                p = parse_parameter(text, base)
                problem.parameters = [q for q in problem.parameters if q.name != p.name] + [p]
        return problem.check()
    sigma = {}
    for key, text in parse_pairs(args.sigma, '--sigma').items():
        try:
            sigma[key] = float(text)
        except ValueError:
            raise UserError(f'--sigma {key}={text!r}: expected a number [SI]') from None
    exp = make_experiment(Path(args.measurement).stem if args.measurement else 'gregov2010',
                          args.measurement, args.preset, args.params,
                          parse_pairs(args.overrides, '--set'), program_arguments(args.program),
                          args.duration, args.dt, _split(args.features), _split(args.signals),
                          sigma, args.tolerances, args.use,
                          where='command line', align=args.align)
    params = [parse_parameter(text, exp.base_flat) for text in args.param]
    return Problem(params, [exp]).check()


def run(args) -> int:
    from hydraulic_axis.fit import report as fit_report
    from hydraulic_axis.fit.engine import check_scheduler, Engine, hold, Interrupts, Journal
    from hydraulic_axis.fit.solve import fit
    from hydraulic_axis.fit.stats import uncertainty
    from hydraulic_axis.model import Params

    resuming = bool(args.resume)
    if resuming:
        args = resume_arguments(args, 'fit', add_arguments)
    if args.scheduler:
        check_scheduler(args.scheduler)
    problem = build_problem(args)
    opts = dict(problem.options)
    method = args.method or opts.get('method', 'trf')
    if method not in METHODS:
        raise UserError(f'options.method: expected one of {", ".join(METHODS)}, got {method!r}')
    starts = args.starts or int(opts.get('starts', 8))
    seed = args.seed if args.seed is not None else int(opts.get('seed', 1))
    fd_step = args.fd_step or float(opts.get('fd_step', 0.01))
    if not 0 < fd_step < 0.5:
        raise UserError(f'--fd-step: expected 0 < H < 0.5, got {fd_step:g}')
    max_evals = args.max_evals or opts.get('max_evals')
    generations = args.generations or int(opts.get('generations', 30))
    popsize = args.popsize or int(opts.get('popsize', 10))
    for name, value in (('--starts', starts), ('--generations', generations),
                        ('--popsize', popsize)):
        if value < 1:
            raise UserError(f'{name}: expected an integer >= 1, got {value}')
    smooth = args.smooth if args.smooth is not None else opts.get('smooth', SMOOTH_WINDOWS_S[0])
    if isinstance(smooth, bool) or not isinstance(smooth, (int, float)) or \
            not (0 <= smooth <= 1) or smooth != smooth:
        raise UserError(f'--smooth: expected a window 0 <= S <= 1 [s], got {smooth!r}')
    out = prepare_out(args.out, args.overwrite, OUTPUTS, resuming)
    if not resuming:
        write_manifest(out, 'fit', args)
    journal = Journal(out / JOURNAL, fresh=not resuming)
    started = time.perf_counter()
    try:
        with Interrupts() as stop:
            with Engine(args.scheduler, args.workers, not args.no_progress, stop,
                        journal, args.worker_timeout) as engine:
                workers = engine.worker_count
                result = fit(problem, engine, method, starts, seed, fd_step, max_evals,
                             generations, popsize,
                             (float(smooth),) if smooth > 0 else ())
                lost = engine.lost
            elapsed = time.perf_counter() - started
            hold('write', stop)
            if stop.requested:
                result.interrupted = True
            if lost or stop.requested:
                result.stop_status = EXIT_NODE_FAILURE if lost else EXIT_INTERRUPTED
            unc = None
            if not result.interrupted and result.jac_unit.size and \
                    bool((result.jac_unit == result.jac_unit).all()):
                jac = result.jac_unit / problem.spans
                unc = uncertainty(jac, result.residuals, result.x, problem.names,
                                  result.offsets, problem.spans)
            base = Params.from_flat(problem.experiments[0].base_flat)
            command = 'hydraulic-axis ' + ' '.join(shlex.quote(a) for a in sys.argv[1:]) \
                if sys.argv and sys.argv[0].endswith('hydraulic-axis') else ''
            rep, paths = fit_report.write(problem, result, unc, elapsed, workers, out, base,
                                          command)
            interrupted = stop.requested
    finally:
        journal.close()
    for p in rep['parameters']:
        ci = (f'  95 % {p["ci95_low"]:.5g} .. {p["ci95_high"]:.5g}'
              if p.get('std_error') is not None and math.isfinite(p['std_error']) else '')
        print(f'{p["name"]:<28} {p["start"]:>12.5g} -> {p["value"]:>12.5g}{ci}'
              f'{"  (at bound)" if p["at_bound"] else ""}'
              f'{"  (not valid: see the warnings)" if ci and not rep["intervals_valid"] else ""}')
    for o in rep.get('time_offsets', []):
        half = o['lag_s'] - o['ci95_low_s']
        print(f'{"command time (" + o["experiment"] + ")":<28} {"":>12}    '
              f'{o["command_time_s"]:>12.7g}  95 % +- {half:.3g} s (lag {o["lag_s"] * 1e3:.4g} '
              f'ms)')
    if rep.get('residual_variance') is not None:
        print(f'residual variance s^2 = {rep["residual_variance"]:.4g} ({rep["dof"]} degrees of '
              f'freedom)')
    for w in rep['warnings']:
        print(f'warning: {w}')
    print(f'{result.method}: {result.message}; {result.nfev} simulations in {elapsed:.1f} s '
          f'on {workers} workers')
    for path in paths.values():
        print(f'wrote {path}')
    sys.stdout.flush()
    if interrupted or lost:
        return stopped_status('fit', '' if interrupted else lost, result.nfev, out)
    if rep['exit_code'] == 1:   # the reason where a script's user looks (report: warnings[0])
        more = len(rep['warnings']) - 1
        print(f'hydraulic-axis fit: exit status 1: {rep["warnings"][0]}'
              + (f' (and {more} more warnings in report.md)' if more > 0 else ''),
              file=sys.stderr)
    return rep['exit_code']
