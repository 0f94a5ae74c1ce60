# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Figure of the lab_rig study (doc/model.md, "The rig's unknowns"): the sweep's features against
the measurement's tolerance bands.

Reads doc/rig_study/sweep/table.csv (written by the `hydraulic-axis sweep` command quoted in
doc/model.md) and the shipped measurement file; writes doc/rig_study/rig_study.png; and from
sweep_return/, sweep_accumulator/ and sweep_all/ (the return-line curve, the supply accumulator
and all options at once) doc/rig_study/rig_study_return_supply.png.
Run: .venv/bin/python doc/rig_study/plot_study.py
"""

import csv
from pathlib import Path

from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
import yaml

from hydraulic_axis.paths import config_dir

HERE = Path(__file__).resolve().parent
FEATURES = (('p_a_peak_bar', 'p_A breakaway peak [bar]'),
            ('p_b_peak_bar', 'p_B breakaway peak [bar]'),
            ('p_a_motion_bar', 'p_A during motion [bar]'),
            ('p_b_motion_bar', 'p_B during motion [bar]'),
            ('p_a_end_bar', 'p_A at the end [bar]'))


def main():
    rows = list(csv.DictReader(open(HERE / 'sweep' / 'table.csv')))
    measured = yaml.safe_load((config_dir() / 'measurements' / 'gregov2010.yaml').read_text())
    feats = measured['features']
    tanks = sorted({float(r['valve.tank_pressure']) for r in rows})
    fig = Figure(figsize=(17, 3.8))
    axes = fig.subplots(1, len(FEATURES))
    for ax, (name, label) in zip(axes, FEATURES):
        value, tol = feats[name]['value'], feats[name]['uncertainty']
        ax.axhspan(value - tol, value + tol, color='tab:green', alpha=0.2,
                   label='measured ± tolerance')
        for tank in tanks:
            sel = sorted((float(r['valve.cv_pt']), float(r[name])) for r in rows
                         if float(r['valve.tank_pressure']) == tank)
            ax.plot([c * 1e6 for c, _ in sel], [v for _, v in sel], 'o-', ms=3,
                    label=f'T back-pressure {tank / 1e5:g} bar')
        ax.set_xlabel('tandem centre c_v,PT [1e-6 m³/(s√Pa)]')
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle('lab_rig with a tandem centre and a return-line back-pressure '
                 '(values chosen against the measurement would be fitted, not predicted)',
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(HERE / 'rig_study.png', dpi=110)
    return_and_supply(feats)


def _rows(name):
    return [r for r in csv.DictReader(open(HERE / name / 'table.csv')) if r['ok'] == 'True']


def _band(ax, feats, name, horizontal=True):
    value, tol = feats[name]['value'], feats[name]['uncertainty']
    span = ax.axhspan if horizontal else ax.axvspan
    span(value - tol, value + tol, color='tab:green', alpha=0.2)


def _lines(ax, rows, x, group, y, xscale, label):
    for g in sorted({float(r[group]) for r in rows}):
        sel = sorted((float(r[x]), float(r[y])) for r in rows if float(r[group]) == g)
        ax.plot([a * xscale for a, _ in sel], [b for _, b in sel], 'o-', ms=3,
                label=label(g))


def return_and_supply(feats):
    ret, acc, lhs = _rows('sweep_return'), _rows('sweep_accumulator'), _rows('sweep_all')
    fig = Figure(figsize=(16, 8))
    axes = fig.subplots(2, 3)
    crack = 'valve.tank_pressure'
    for ax, y, title in ((axes[0, 0], 'p_b_motion_bar', 'p_B during motion [bar]'),
                         (axes[0, 1], 'p_a_motion_bar', 'p_A during motion [bar]')):
        _band(ax, feats, y)
        _lines(ax, ret, 'valve.tank_resistance', crack, y, 1e-8,
               lambda g: f'p_T at q = 0: {g / 1e5:g} bar')
        ax.set_xlabel('return line R_T [1e8 Pa·s/m³] (1e9 = 2.6 bar at 16 l/min)')
        ax.set_title(title, fontsize=10)
    axes[0, 0].legend(fontsize=7)
    vol, pre = 'supply.accumulator_volume', 'supply.accumulator_precharge'
    for ax, y, title in ((axes[0, 2], 'p_a_end_bar', 'p_A at the end [bar]'),
                         (axes[1, 0], 'p_a_peak_bar', 'p_A breakaway peak [bar]')):
        _band(ax, feats, y)
        _lines(ax, acc, vol, pre, y, 1e3, lambda g: f'precharge {g / 1e5:g} bar')
        ax.set_xlabel('supply accumulator gas volume [l]')
        ax.set_title(title, fontsize=10)
    axes[0, 2].legend(fontsize=7)
    for ax, (fx, fy) in ((axes[1, 1], ('p_a_motion_bar', 'p_b_motion_bar')),
                         (axes[1, 2], ('p_a_peak_bar', 'p_b_peak_bar'))):
        x = [float(r[fx]) for r in lhs]
        y = [float(r[fy]) for r in lhs]
        ax.scatter(x, y, s=8, c=[float(r['valve.cv_pt']) * 1e6 for r in lhs], cmap='viridis')
        vx, tx = feats[fx]['value'], feats[fx]['uncertainty']
        vy, ty = feats[fy]['value'], feats[fy]['uncertainty']
        ax.add_patch(Rectangle((vx - tx, vy - ty), 2 * tx, 2 * ty, color='tab:green',
                               alpha=0.3, label='measured ± tolerance'))
        ax.set_xlabel(fx.replace('_bar', ' [bar]'))
        ax.set_ylabel(fy.replace('_bar', ' [bar]'))
        ax.set_title('all options, 128 LHS runs (colour: c_v,PT)', fontsize=10)
        ax.legend(fontsize=7)
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    fig.suptitle('lab_rig: flow-dependent return line, supply accumulator, and all options '
                 '(tandem, return line, accumulator) within datasheet ranges', fontsize=10)
    fig.tight_layout()
    fig.savefig(HERE / 'rig_study_return_supply.png', dpi=100)


if __name__ == '__main__':
    main()
