# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``hydraulic-axis simulate``: the paper's experiment offline (no ROS), trace + figure + table.

Default: preset ``paper_simulation``, 3 s, valve +1 from 1 s to 2 s, output in ``out/simulate/``.
``--axes FILE``: several axes on one power unit (model.multi_axis), each with its own program,
beside each axis alone on the same unit.
"""

import argparse
import math
from pathlib import Path

import numpy as np

from hydraulic_axis.commands.argtypes import float_in
from hydraulic_axis.errors import UserError
from hydraulic_axis.outputs import OwnedOutputs

BAR = 1e5
LPM = 1e-3 / 60.0
OUTPUT_FILES = ('trace.csv', 'simulation.png')
AXES_FILES = ('axes.csv', 'axes.png')


def add_arguments(parser: argparse.ArgumentParser) -> None:
    source = parser.add_mutually_exclusive_group()
    source.add_argument('--preset', metavar='NAME', default=None,
                        help='parameter preset config/NAME.yaml (default: paper_simulation)')
    source.add_argument('--params', metavar='FILE', default=None,
                        help='ROS params-file YAML with /**/plant: ros__parameters')
    source.add_argument('--axes', metavar='FILE', default=None,
                        help='several axes on one power unit, each with its valve program '
                        '(e.g. config/axes_lab_rig.yaml): axes.csv and axes.png, each axis '
                        'alone beside them')
    parser.add_argument('--set', metavar='NAME=VALUE', action='append', default=[],
                        dest='overrides', help='override one parameter, e.g. friction.coulomb=150'
                        ' (repeatable)')
    parser.add_argument('--duration', metavar='S', type=_duration, default=3.0,
                        help='simulated time [s] (default 3)')
    parser.add_argument('--out', metavar='DIR', default='out/simulate',
                        help='output directory for trace.csv and simulation.png '
                        '(default out/simulate); files of these names that simulate did not '
                        'write are refused, its own are replaced only once the new ones are '
                        'complete')


_duration = float_in('a number of seconds', lambda s: 0.0 < s <= 3600.0, '0 < S <= 3600 s')


def resolve_params(preset=None, params_file=None, overrides=()):
    """Params from a preset or file plus ``NAME=VALUE`` overrides; UserError on bad input."""
    from hydraulic_axis.model import DEFAULT_PRESET, Params, load_params, load_preset
    from hydraulic_axis.model.params import SPECS_BY_NAME, ParamError
    if params_file:
        params = load_params(params_file)
    else:
        try:
            params = load_preset(preset or DEFAULT_PRESET)
        except ParamError as exc:
            raise UserError(f'--preset: {exc}') from None
    flat = {}
    for item in overrides:
        name, sep, text = item.partition('=')
        name = name.strip()
        if not sep or not name:
            raise UserError(f'--set {item!r}: expected NAME=VALUE, e.g. friction.coulomb=150')
        spec = SPECS_BY_NAME.get(name)
        if spec is None:
            raise ParamError(f'--set: unknown parameter {name!r} (known: '
                             f'{", ".join(SPECS_BY_NAME)})')
        flat[name] = spec.parse(text)
    return Params.from_flat(flat, base=params) if flat else params


def summarise(trace, program, fine=None):
    """Reported figures of the experiment from a trace (SI units), keyed by name.

    ``fine``: optional finer-sampled trace of the start of motion for the breakaway peaks
    (the hydraulic natural frequency of the rig, ~700 Hz, is not resolved by 1 ms samples).
    """
    t = trace.t
    on, off = program.edges()[0][0], program.edges()[1][0]
    moving = (t >= on) & (t < off) & (trace.v > 0.5 * np.max(np.abs(trace.v), initial=0.0))
    hits = np.nonzero((t >= on) & (trace.end_stop == 1))[0]
    t_end = float(t[hits[0]]) if len(hits) else math.nan
    steady = moving & (t > on + 0.05) & (t < (t_end if len(hits) else off) - 0.01)
    if not steady.any():
        steady = moving

    def med(a):
        return float(np.median(a[steady])) if steady.any() else math.nan
    peaks = fine if fine is not None else trace
    early = (peaks.t >= on) & (peaks.t < on + 0.1)
    before_off = int(np.searchsorted(t, off)) - 1
    return {
        'q_a': med(trace.q_a), 'q_b': med(trace.q_b), 'v': med(trace.v),
        'end_stop_time': t_end,
        'p_a_motion': med(trace.p_a), 'p_b_motion': med(trace.p_b),
        'p_a_peak': float(peaks.p_a[early].max()) if early.any() else math.nan,
        'p_b_peak': float(peaks.p_b[early].max()) if early.any() else math.nan,
        'p_a_end': float(trace.p_a[before_off]), 'p_b_end': float(trace.p_b[before_off]),
        'x_final': float(trace.x[-1]),
        'p_a_final': float(trace.p_a[-1]), 'p_b_final': float(trace.p_b[-1]),
    }


PAPER_ROWS = (
    # (label, key, paper value in display unit, unit, factor SI -> display)
    ('Q_A during motion', 'q_a', '15.9', 'l/min', 1 / LPM),
    ('Q_B during motion', 'q_b', '9.9', 'l/min', 1 / LPM),
    ('velocity during motion', 'v', '0.2', 'm/s', 1.0),
    ('end stop reached at', 'end_stop_time', '~1.95', 's', 1.0),
    ('p_A during motion', 'p_a_motion', '4', 'bar', 1 / BAR),
    ('p_B during motion', 'p_b_motion', '6.5', 'bar', 1 / BAR),
    ('p_A breakaway peak', 'p_a_peak', '~7.5', 'bar', 1 / BAR),
    ('p_B breakaway peak', 'p_b_peak', '~8', 'bar', 1 / BAR),
    ('p_A after end stop (t = 2 s)', 'p_a_end', '210', 'bar', 1 / BAR),
    ('p_B after end stop (t = 2 s)', 'p_b_end', '0', 'bar', 1 / BAR),
    ('final position', 'x_final', '0.2', 'm', 1.0),
)

NOTES = {
    'p_a_motion': 'force balance with printed friction (doc/model.md, decision 2)',
    'p_a_peak': 'true peak (10 us samples); paper: 25 % below measured ~10 bar',
    'p_b_peak': 'true peak (10 us samples); paper: 20 % below measured ~10 bar',
    'q_b': 'continuity: alpha * Q_A',
}


def table(summary) -> str:
    """The paper's reported simulation numbers beside the simulated ones (text)."""
    lines = [f'{"quantity":<30} {"paper":>8} {"model":>9}  unit   note', '-' * 79]
    for label, key, paper, unit, factor in PAPER_ROWS:
        value = summary[key] * factor
        digits = 3 if unit in ('s', 'm', 'm/s') else 2
        lines.append(f'{label:<30} {paper:>8} {value:>9.{digits}f}  {unit:<6} '
                     f'{NOTES.get(key, "")}'.rstrip())
    return '\n'.join(lines)


def plot(trace, path, title='', fine=None) -> None:
    """:func:`simulation_figure` written to path (PNG)."""
    import matplotlib.pyplot as plt
    fig = simulation_figure(trace, title, fine)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def simulation_figure(trace, title='', fine=None):
    """The paper's Figs. 4-9 as six panels.

    ``fine``: optional finer-sampled trace for the 0.9-1.2 s pressure detail (Fig. 9).
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    prm = trace.params
    t = trace.t
    cv = np.where(trace.spool >= 0, prm.valve.cv_pa, prm.valve.cv_pb) * trace.spool
    pump = prm.supply.mode == 'pump'
    fig, axes = plt.subplots(3, 2, figsize=(12, 10), constrained_layout=True)
    ax = axes[0, 0]
    ax.plot(t, cv * 1e7, color='k')
    ax.set(title='Input signal (Fig. 4)', ylabel=r'$c_v\,x_v$ [$10^{-7}$ m$^3$/(s$\sqrt{Pa}$)]')
    ax = axes[0, 1]
    ax.plot(t, trace.q_a / LPM, label='$Q_A$ into A')
    ax.plot(t, trace.q_b / LPM, label='$Q_B$ out of B')
    for value in (15.9, 9.9):
        ax.axhline(value, color='0.4', ls=':', lw=1.0)
    ax.plot([], [], color='0.4', ls=':', label='paper: 15.9 / 9.9 l/min')
    ax.set(title='Flow through the valve (Fig. 5)', ylabel='Q [l/min]')
    ax.legend(loc='lower center')
    ax = axes[1, 0]
    ax.plot(t, trace.v, color='tab:green')
    ax.axhline(0.2, color='0.4', ls=':', lw=1.0, label='paper: 0.2 m/s')
    ax.set(title='Piston velocity (Fig. 6)', ylabel='v [m/s]')
    ax.legend(loc='upper right')
    ax = axes[1, 1]
    ax.plot(t, trace.x, color='tab:purple')
    ax.set(title='Piston position (Fig. 7)', ylabel='x [m]')
    detail = fine if fine is not None else trace
    for ax, tr, (lo, hi), name in (
            (axes[2, 0], trace, (t[0], t[-1]), 'Chamber pressures (Fig. 8)'),
            (axes[2, 1], detail, (0.9, 1.2), 'Pressure detail (Fig. 9)'
             + (f', {detail.dt * 1e6:.0f} \u00b5s samples' if fine is not None else ''))):
        sel = (tr.t >= lo) & (tr.t <= hi)
        ax.plot(tr.t[sel], tr.p_a[sel] / BAR, label='$p_A$', lw=1.0)
        ax.plot(tr.t[sel], tr.p_b[sel] / BAR, label='$p_B$', lw=1.0)
        if pump and hi - lo >= 1:
            ax.plot(tr.t[sel], tr.p_s[sel] / BAR, label='$p_s$ supply', color='0.5', lw=0.8)
        if hi - lo < 1:
            ax.axhline(4.0, color='tab:blue', ls=':', lw=1.2, label='paper $p_A$ = 4 bar')
            ax.axhline(6.5, color='tab:orange', ls=':', lw=1.2, label='paper $p_B$ = 6.5 bar')
        ax.set(title=name, ylabel='p [bar]', xlim=(lo, hi))
        ax.legend(loc='upper right' if hi - lo < 1 else 'center left')
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
        ax.set_xlabel('t [s]')
        if ax is not axes[2, 1]:
            ax.set_xlim(t[0], t[-1])
    if title:   # a long --params path: shortened to its end, the text to the figure's width
        from hydraulic_axis.compare.plot import _fit_text, _short
        _fit_text(fig, fig.suptitle(_short(title)))
    return fig


def _outputs(path, names):
    """(--out directory, OwnedOutputs) once it is sure ``names`` can be written there: before the
    work, a foreign file is refused at once."""
    out = Path(path)
    outputs = OwnedOutputs(out, 'simulate', '--out')
    if out.exists() and not out.is_dir():
        raise UserError(f'--out {out}: exists and is not a directory')
    outputs.check(names)
    return out, outputs


def run(args) -> int:
    from hydraulic_axis.model import simulate
    from hydraulic_axis.model.valve_program import ValveProgram

    if args.axes:
        return run_axes(args)
    params = resolve_params(args.preset, args.params, args.overrides)
    program = ValveProgram()
    out, outputs = _outputs(args.out, OUTPUT_FILES)
    trace = simulate(params, program, args.duration)
    # the breakaway peaks at 10 us; a fixed transmission-line grid is the finest step there
    fine_dt = 1e-5
    if params.line.model == 'transmission' and params.line.time_step > fine_dt:
        fine_dt = params.line.time_step
    fine = simulate(params, program, min(args.duration, 1.2), dt=fine_dt)
    source = args.params or f'preset {args.preset or "paper_simulation"}'
    title = (f'Gregov & Siminiati (2010) experiment, simulated ({source}, '
             f'supply {params.supply.mode})')
    outputs.write({'trace.csv': trace.write_csv,
                   'simulation.png': lambda path: plot(trace, path, fine=fine, title=title)})
    print(f'simulated {args.duration:g} s ({source}, supply {params.supply.mode}); '
          f'valve +1 from {program.edges()[0][0]:g} s to {program.edges()[1][0]:g} s')
    if args.duration >= program.end_time:
        print(table(summarise(trace, program, fine)))
    print(f'wrote {out / "trace.csv"} and {out / "simulation.png"}')
    return 0


def run_axes(args) -> int:
    """``simulate --axes FILE``: all axes together on the unit, and each alone on it."""
    from hydraulic_axis.model.multi_axis import axis_arrays, load_axes, simulate_axes

    if args.overrides:
        raise UserError('--set: not with --axes (an axis\'s changes go in its "set" entry)')
    unit, axes = load_axes(args.axes)
    out, outputs = _outputs(args.out, AXES_FILES)
    params = [a.params for a in axes]
    commands = [a.command for a in axes]
    rows, supply = simulate_axes(params, commands, args.duration, supply=unit)
    together = [axis_arrays(r) for r in rows]
    alone = []
    for spec in axes:
        r, s = simulate_axes([spec.params], [spec.command], args.duration, supply=unit)
        alone.append((axis_arrays(r[0]), np.array([x.p_s for x in s])))
    sup = {name: np.array([getattr(x, name) for x in supply]) for name in supply[0]._fields}
    names = [a.name for a in axes]
    outputs.write({'axes.csv': lambda path: _write_axes_csv(path, names, together, alone, sup),
                   'axes.png': lambda path: _plot_axes(path, names, together, alone, sup,
                                                       unit, args.axes)})
    print(f'simulated {args.duration:g} s: {len(axes)} axes on one power unit '
          f'({unit.supply.mode} supply, {unit.pump_flow / LPM:.2f} l/min pump) from {args.axes}')
    print(axes_table(names, [a.params for a in axes], together, alone, sup))
    print(f'wrote {out / "axes.csv"} and {out / "axes.png"}')
    return 0


def _travel(arrays, params):
    """(time [s] the piston first moves, time it first reaches 95 % of its travel towards the
    end it heads for); nan where it does not."""
    x, t = arrays['x'], arrays['t']
    moved = np.nonzero(np.abs(x - x[0]) > 1e-4)[0]
    if not len(moved):
        return math.nan, math.nan
    goal = params.cylinder.stroke if x[moved[0]] > x[0] else 0.0
    near = np.nonzero(np.abs(x - goal) <= 0.05 * abs(goal - x[0]))[0]
    return float(t[moved[0]]), float(t[near[0]]) if len(near) else math.nan


def axes_table(names, params, together, alone, sup) -> str:
    """Per axis: its stroke time together and alone; the supply's lowest pressure."""
    lines = [f'{"axis":<12} {"starts":>7} {"95 % stroke together":>21} {"alone":>8} '
             f'{"slower":>7}', '-' * 59]
    for name, prm, a, (b, _) in zip(names, params, together, alone):
        start, end = _travel(a, prm)
        start_b, end_b = _travel(b, prm)
        slower = (end - start) / (end_b - start_b) if end_b > start_b else math.nan
        lines.append(f'{name:<12} {start:>6.3f}s {end - start:>20.3f}s {end_b - start_b:>7.3f}s '
                     f'{slower:>6.2f}x')
    dt = float(sup['t'][1] - sup['t'][0]) if len(sup['t']) > 1 else 0.0
    half = 0.5 * max(float(np.max(sup['p_s'])), 1.0)

    def sagged(p_s):
        return float(np.count_nonzero(p_s[1:] < half)) * dt
    alone_text = ', '.join(f'{sagged(p_s):.3f} s' for _, p_s in alone)
    lines.append(f'supply below half its peak ({half / BAR:.0f} bar): {sagged(sup["p_s"]):.3f} s '
                 f'together; {alone_text} for each axis alone')
    return '\n'.join(lines)


def _write_axes_csv(path, names, together, alone, sup):
    import csv

    head = ['t [s]', 'p_s [Pa]', 'q_pump [m^3/s]', 'q_relief [m^3/s]', 'q_centre [m^3/s]',
            'q_drawn [m^3/s]']
    cols = [sup['t'], sup['p_s'], sup['q_pump'], sup['q_relief'], sup['q_centre'],
            sup['q_drawn']]
    for name, a, (b, p_s) in zip(names, together, alone):
        for field, unit in (('u', '-'), ('x', 'm'), ('v', 'm/s'), ('p_a', 'Pa'), ('p_b', 'Pa')):
            head.append(f'{name}.{field} [{unit}]')
            cols.append(a[field])
        head += [f'{name}.x_alone [m]', f'{name}.p_s_alone [Pa]']
        cols += [b['x'], p_s]
    with open(path, 'w', newline='') as f:
        writer = csv.writer(f)
        writer.writerow(head)
        for row in np.column_stack(cols):
            writer.writerow([f'{row[0]:.6f}'] + [f'{v:.9g}' for v in row[1:]])


def _plot_axes(path, names, together, alone, sup, unit, source):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    t = sup['t']
    fig, axs = plt.subplots(3, 1, figsize=(10, 10), sharex=True, constrained_layout=True)
    colours = plt.rcParams['axes.prop_cycle'].by_key()['color']
    for i, (name, a, (b, p_s)) in enumerate(zip(names, together, alone)):
        c = colours[i % len(colours)]
        axs[0].plot(t, a['x'], color=c, label=f'{name}, together')
        axs[0].plot(t, b['x'], color=c, ls='--', lw=1.0, label=f'{name}, alone')
        axs[1].plot(t, p_s / BAR, color=c, ls='--', lw=1.0, label=f'{name} alone')
        axs[2].plot(t, a['v'], color=c, label=f'{name}, together')
        axs[2].plot(t, b['v'], color=c, ls='--', lw=1.0, label=f'{name}, alone')
    axs[1].plot(t, sup['p_s'] / BAR, color='k', label='all axes together')
    axs[1].axhline(unit.supply.relief_pressure / BAR, color='0.5', ls=':', lw=1.0,
                   label='relief cracking pressure')
    axs[0].set(title='Piston positions: together on one pump (solid) and each alone (dashed)',
               ylabel='x [m]')
    axs[1].set(title='Supply pressure', ylabel='$p_s$ [bar]')
    axs[2].set(title='Piston velocities', ylabel='v [m/s]', xlabel='t [s]')
    for ax in axs:
        ax.grid(True, alpha=0.3)
        ax.legend(loc='best', fontsize=8)
    from hydraulic_axis.compare.plot import _fit_text, _short
    _fit_text(fig, fig.suptitle(_short(f'{len(names)} axes on one power unit ({source}, '
                                       f'pump {unit.pump_flow / LPM:.2f} l/min)')))
    fig.savefig(path, dpi=110)
    plt.close(fig)
