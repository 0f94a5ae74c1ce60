"""Figure of the lab_rig study (doc/model.md, "The rig's unknowns"): the sweep's features against
the measurement's tolerance bands.

Reads doc/rig_study/sweep/table.csv (written by the `hydraulic-axis sweep` command quoted in
doc/model.md) and the shipped measurement file; writes doc/rig_study/rig_study.png.
Run: .venv/bin/python doc/rig_study/plot_study.py
"""

import csv
from pathlib import Path

from matplotlib.figure import Figure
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


if __name__ == '__main__':
    main()
