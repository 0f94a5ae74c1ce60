# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``hydraulic-axis compare SIM [--measurement FILE] [--json] [--plot FILE] [--out DIR]``.

Exit status: 0 every measured feature within tolerance, 1 some outside, 2 bad input; 2 also
for a truncated or unfinished bag (SIM or measurement): what it holds is compared and written,
the table printed, one line per damaged file on stderr, and no verdict.
"""

from pathlib import Path
import sys

from hydraulic_axis.commands.argtypes import float_in
from hydraulic_axis.compare.bag_loader import NAMESPACE_NOTE, parse_signal_options
from hydraulic_axis.errors import EXIT_USAGE, UserError


def add_arguments(parser):
    parser.add_argument('sim', metavar='SIM',
                        help='simulated run: a bag directory, an .mcap or a trace.csv')
    parser.add_argument('--measurement', metavar='FILE',
                        help='features YAML (default: the shipped gregov2010.yaml), a '
                             'data-logger CSV (time and p_A/p_B columns with units) or a bag')
    parser.add_argument('--json', action='store_true',
                        help='print report.json to stdout instead of the table')
    parser.add_argument('--plot', metavar='FILE', help='write comparison.png here')
    parser.add_argument('--out', metavar='DIR',
                        help='write report.json, report.md and comparison.png into DIR')
    parser.add_argument('--signal', metavar='CH=TOPIC[:FIELD[:UNIT]]', action='append',
                        default=[], help='bag topic/field of a channel of SIM (p_a, p_b, x, v, '
                        'q_a, q_b, valve, p_s), e.g. p_a=/rig/pa:data:bar; repeatable')
    parser.add_argument('--measurement-signal', metavar='CH=TOPIC[:FIELD[:UNIT]]',
                        action='append', default=[],
                        help='the same for a measurement bag')
    parser.add_argument('--namespace', metavar='NS', default=None,
                        help="namespace of the plant topics in SIM's bag (default: the one "
                             'namespace the bag holds pressure_a and pressure_b in, said on '
                             'stderr when not /hydraulic_axis; several: an error listing them)')
    parser.add_argument('--measurement-namespace', metavar='NS', default=None,
                        help='the same for a measurement bag')
    parser.add_argument('--atmospheric-pressure', metavar='PA', type=_pressure, default=None,
                        help='ambient pressure [Pa] the plant added to make its FluidPressure '
                             'readings absolute; subtracted to compare in gauge pressure '
                             "(default 101325, the plant's default)")
    parser.add_argument('--preset', metavar='NAME', default='',
                        help='preset the simulation ran with: picks the labels (predicted / '
                             'fitted / boundary condition) of the measurement file (default: '
                             'its "default" labels)')
    parser.add_argument('--tolerances', metavar='FILE',
                        help='features YAML whose uncertainties are the tolerances against a '
                             'measured trace (default: the shipped gregov2010.yaml)')


_pressure = float_in('a pressure in Pa', lambda pa: 0.0 <= pa <= 2e5, '0 <= PA <= 200000')


def check_arguments(args):
    """Every option that names something checked before anything is read: --preset a preset,
    --signal / --measurement-signal (and the namespaces) only for a bag, with known channels.
    Returns the parsed signal options (SIM's, the measurement's)."""
    from hydraulic_axis.compare.bag_loader import signal_specs
    from hydraulic_axis.compare.measurements import is_features_file
    from hydraulic_axis.compare.loaders import is_bag
    from hydraulic_axis.model.params import list_presets

    if args.preset and args.preset not in list_presets():
        raise UserError(f'--preset {args.preset!r}: unknown preset (known: '
                        f'{", ".join(list_presets())})')
    parsed = []
    for option, given, path, namespace in (
            ('--signal', args.signal, args.sim, args.namespace),
            ('--measurement-signal', args.measurement_signal, args.measurement,
             args.measurement_namespace)):
        signals = parse_signal_options(given)
        if path is not None and not Path(path).exists():
            raise UserError(f'{path}: no such file or directory')
        bag = path is not None and not (option != '--signal' and is_features_file(path)) \
            and is_bag(path)
        flag = option.replace('signal', 'namespace')
        for name, value in ((option, signals), (flag, namespace)):
            if value and not bag:
                what = path if path is not None else 'the default features file'
                raise UserError(f'{name}: {what} is not a bag; {name} applies to bag topics')
        signal_specs(signals)   # unknown channel, bad TOPIC[:FIELD[:UNIT]]: one line
        parsed.append(signals)
    return parsed


def run(args) -> int:
    from hydraulic_axis.compare import compare_paths

    sim_signals, meas_signals = check_arguments(args)
    report = compare_paths(args.sim, args.measurement, out_dir=args.out, plot=args.plot,
                           bag_signals=sim_signals,
                           measurement_signals=meas_signals,
                           tolerances=args.tolerances, preset=args.preset,
                           atmospheric_pressure=args.atmospheric_pressure,
                           namespace=args.namespace,
                           measurement_namespace=args.measurement_namespace)
    for text in report.damage:   # first: no verdict on a damaged recording (exit status 2)
        print(f'hydraulic-axis compare: error: {text}; compared what it holds, no verdict '
              f'(exit status {EXIT_USAGE})', file=sys.stderr)
    for note in report.notes:
        if note.startswith('WARNING'):
            print(f'hydraulic-axis compare: {note}', file=sys.stderr)
        elif note.startswith(NAMESPACE_NOTE):   # which namespace it took
            print(f'hydraulic-axis compare: note: {note[len(NAMESPACE_NOTE):]}',
                  file=sys.stderr)
    if args.json:
        print(report.to_json())
    else:
        print(report.table())
        print()
        print(report.summary_line())
        for path in report.written:
            print(f'wrote {path}')
    sys.stdout.flush()
    return report.exit_code
