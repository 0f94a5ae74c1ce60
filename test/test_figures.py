# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Figures a person can read (issue 29, point 11 / what to build 5).

The real commands write the PNGs (size and resolution checked on the files); the same figures,
built by the functions the commands call on the files the commands wrote, have every text
artist inside the canvas, clipped curves marked at the panel edge with their value, constant
features left out of the sweep's scatter and units on its axes.
"""

import json
import shutil
import struct
import subprocess

import matplotlib
import numpy as np
import pytest

from hydraulic_axis.testing import executable

matplotlib.use('Agg')


def cli(*args, timeout=600):
    return subprocess.run([executable('hydraulic-axis'), *map(str, args)], capture_output=True,
                          text=True, timeout=timeout)


def png_size(path):
    """(width, height) in pixels of a PNG file."""
    data = path.read_bytes()[:24]
    assert data[:8] == b'\x89PNG\r\n\x1a\n'
    return struct.unpack('>II', data[16:24])


def texts_outside(fig):
    """Every visible, non-empty text artist whose window extent leaves the canvas."""
    from matplotlib.text import Text
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    width, height = fig.bbox.width, fig.bbox.height
    drawn_ticks = set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for tick in axis._update_ticks():    # the ticks drawn (in view)
                drawn_ticks.update((id(tick.label1), id(tick.label2)))
    tick_labels = {id(t) for ax in fig.axes for axis in (ax.xaxis, ax.yaxis)
                   for tick in axis.get_major_ticks() + axis.get_minor_ticks()
                   for t in (tick.label1, tick.label2)}
    bad = []
    for text in fig.findobj(Text):
        if not text.get_visible() or not text.get_text().strip():
            continue
        if id(text) in tick_labels and id(text) not in drawn_ticks:
            continue
        box = text.get_window_extent(renderer)
        if box.x0 < -0.5 or box.y0 < -0.5 or box.x1 > width + 0.5 or box.y1 > height + 0.5:
            bad.append((text.get_text(), tuple(round(v) for v in box.extents)))
    return bad


@pytest.fixture(scope='module')
def run_bag(tmp_path_factory):
    """A bag of simulate's paper_simulation trace, under a long absolute path."""
    from hydraulic_axis.compare.bag_loader import write_bag
    from hydraulic_axis.compare.loaders import load_trace
    tmp = tmp_path_factory.mktemp('figures')
    r = cli('simulate', '--out', tmp / 'sim')
    assert r.returncode == 0, r.stderr
    deep = tmp / ('a_results_folder_with_a_long_name_' * 3) / 'lab_2026-12-24'
    deep.mkdir(parents=True)
    return tmp, write_bag(load_trace(tmp / 'sim' / 'trace.csv'), deep / 'run_bag')


def test_compare_figure_title_fits_and_clipped_curves_are_marked(run_bag):
    import matplotlib.pyplot as plt

    from hydraulic_axis.compare.pipeline import compare_paths, compare_run
    from hydraulic_axis.compare.plot import CLIPPED_GID, report_figure
    from hydraulic_axis.paths import config_dir
    tmp, bag = run_bag
    out = tmp / 'compare'
    proc = cli('compare', bag.resolve(), '--out', out)
    assert proc.returncode in (0, 1), proc.stderr
    assert png_size(out / 'comparison.png') == (1320, 880)   # 12 x 8 in at 110 dpi

    # the figure compare drew, with its absolute path and verdict in the title
    report = compare_paths(bag.resolve())
    fig = report_figure(report)
    assert texts_outside(fig) == []
    assert str(bag.resolve()) not in fig._suptitle.get_text()   # shortened, its end kept
    assert fig._suptitle.get_text().split('\n')[0].split(' vs. ')[0].endswith('run_bag')
    plt.close(fig)

    # `hydraulic-axis run`'s figure: the lab_rig column peaks at 64.7 bar in p_B, beyond the
    # panel (the run's own range): a triangle at the edge and the value
    comparison = compare_run(bag, config_dir() / 'paper_simulation.yaml', out_dir=tmp / 'run')
    assert png_size(tmp / 'run' / 'comparison.png') == (1320, 880)
    fig = report_figure(comparison)
    assert texts_outside(fig) == []
    lab_rig = next(c for c in comparison.columns if c.preset == 'lab_rig')
    peak = float(np.max(lab_rig.sim_trace['p_b'])) / 1e5
    assert peak > 60
    marked = 0
    for ax in fig.axes:
        low, high = ax.get_ylim()
        xlim = ax.get_xlim()
        marks = [t.get_text() for t in ax.texts if t.get_gid() == CLIPPED_GID]
        triangles = [ln for ln in ax.get_lines() if ln.get_gid() == CLIPPED_GID]
        expected = []
        for line in ax.get_lines():
            if line.get_gid() == CLIPPED_GID or line.get_label().startswith('_'):
                continue
            x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
            if x.size < 3:
                continue
            y = y[(x >= xlim[0]) & (x <= xlim[1])]
            if y.max() > high:
                expected.append(f'{y.max():.1f}')
            if y.min() < low:
                expected.append(f'{y.min():.1f}')
        assert sorted(marks) == sorted(expected), (ax.get_title(), marks, expected)
        assert len(triangles) == len(expected)
        marked += len(expected)
        if ax.get_title().startswith('p_B, whole'):
            assert f'{peak:.1f}' in marks, marks
    assert marked >= 3
    plt.close(fig)


def test_sweep_scatter_leaves_constant_features_out_with_units_and_resolution(tmp_path):
    import matplotlib.pyplot as plt
    import pyarrow.parquet as pq

    from hydraulic_axis.fit.sweep import is_constant, scatter_figure, sensitivity_figure
    out = tmp_path / 'sweep'
    proc = cli('sweep', '--method', 'lhs', '--samples', '8', '--param',
               'friction.coulomb=200:0:800', '--param', 'fluid.bulk_modulus=1.8e9:5e8:3e9',
               '--workers', '1', '--no-progress', '--out', out)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    width, height = png_size(out / 'scatter.png')
    assert width >= 1000 and height >= 1000, (width, height)   # 150 dpi, 3.4 x 2.5 in panels
    table = pq.read_table(out / 'table.parquet').to_pydict()
    names = ['friction.coulomb', 'fluid.bulk_modulus']
    features = [c for c in table if c not in ('run', 'block', 'ok', 'error', *names)]
    cols = {k: np.array([np.nan if v is None else v for v in table[k]], dtype=float)
            for k in names + features}
    constant = [f for f in features if np.isfinite(cols[f]).any() and is_constant(cols[f])]
    varying = [f for f in features if np.isfinite(cols[f]).any() and f not in constant]
    assert constant and varying, (constant, varying)   # p_B after the end stop: 0 bar
    fig = scatter_figure(cols, names, features)
    assert texts_outside(fig) == []
    ylabels = [ax.get_ylabel() for ax in fig.axes if ax.get_ylabel()]
    assert [label.split(' [')[0] for label in ylabels] == varying
    assert all(c in fig._suptitle.get_text() for c in constant)
    xlabels = {ax.get_xlabel() for ax in fig.axes}
    assert xlabels == {'friction.coulomb [N]', 'fluid.bulk_modulus [1e9 Pa]'}, xlabels
    for ax in fig.axes:       # no offset / exponent text to run into the panel above
        assert ax.yaxis.get_offset_text().get_text() == ''
        assert ax.xaxis.get_offset_text().get_text() == ''
    plt.close(fig)
    summary = json.loads((out / 'sensitivity.json').read_text())
    fig = sensitivity_figure(summary['sensitivity'], names, 'lhs')
    assert texts_outside(fig) == []
    plt.close(fig)
    shutil.rmtree(out)


def test_simulate_and_fit_figures_keep_their_text_inside_and_mark_clipped_pressures(run_bag):
    import matplotlib.pyplot as plt

    from hydraulic_axis.commands.simulate import simulation_figure
    from hydraulic_axis.compare.plot import CLIPPED_GID
    from hydraulic_axis.fit.objective import evaluate
    from hydraulic_axis.fit.problem import make_experiment
    from hydraulic_axis.fit.report import residuals_figure
    from hydraulic_axis.model import load_params, simulate
    from hydraulic_axis.model.valve_program import ValveProgram
    from hydraulic_axis.paths import config_dir
    tmp, bag = run_bag
    params_file = bag.parent / 'lab_rig_as_measured_on_the_second_day_of_the_campaign.yaml'
    shutil.copy(config_dir() / 'lab_rig.yaml', params_file)
    out = tmp / 'simulate'
    proc = cli('simulate', '--params', params_file, '--duration', '1.5', '--out', out)
    assert proc.returncode == 0, proc.stderr
    assert png_size(out / 'simulation.png') == (1320, 1100)
    params = load_params(params_file)
    trace = simulate(params, ValveProgram(), 1.5)
    fig = simulation_figure(trace, f'Gregov & Siminiati (2010) experiment, simulated '
                                   f'({params_file}, supply {params.supply.mode})')
    assert texts_outside(fig) == []
    plt.close(fig)

    out = tmp / 'fit'
    proc = cli('fit', '--preset', 'paper_simulation', '--param', 'friction.coulomb=200:0:1500',
               '--workers', '1', '--no-progress', '--out', out)
    assert proc.returncode in (0, 1), proc.stdout + proc.stderr
    assert (out / 'residuals.png').exists()
    report = json.loads((out / 'report.json').read_text())
    exp = make_experiment('gregov2010', None, 'paper_simulation')
    fitted = {p['name']: p['value'] for p in report['parameters']}
    evaluated = [(exp, evaluate(exp, {'friction.coulomb': 200.0}, keep_trace=True),
                  evaluate(exp, fitted, keep_trace=True))]
    fig = residuals_figure(evaluated)
    assert texts_outside(fig) == []
    marks = [t.get_text() for ax in fig.axes for t in ax.texts if t.get_gid() == CLIPPED_GID]
    assert any(float(m) > 200 for m in marks), marks   # p_A after the end stop, 210 bar
    plt.close(fig)
