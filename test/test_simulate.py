# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``hydraulic-axis simulate`` as a user runs it: real process, real files."""

import csv
import subprocess
import sys

import numpy as np
import pytest

from helpers import check_png_figure
from hydraulic_axis.testing import executable


def run_cli(*args, cwd=None):
    return subprocess.run([executable('hydraulic-axis'), 'simulate', *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120)


def read_trace(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def test_default_run_writes_trace_figure_and_table(tmp_path):
    out = tmp_path / 'sim'
    result = run_cli('--out', str(out))
    assert result.returncode == 0, result.stderr
    head, data = read_trace(out / 'trace.csv')
    assert head == ['t [s]', 'valve [-]', 'x [m]', 'v [m/s]', 'p_a [Pa]', 'p_b [Pa]',
                    'q_a [m^3/s]', 'q_b [m^3/s]']
    assert data.shape == (3001, 8)
    np.testing.assert_allclose(np.diff(data[:, 0]), 1e-3, atol=1e-9)
    assert data[-1, 2] == pytest.approx(0.2)
    check_png_figure(out / 'simulation.png', size=(1100, 1320))  # 12 x 10 in at 110 dpi
    text = result.stdout
    for label in ('Q_A during motion', 'Q_B during motion', 'end stop reached at',
                  'p_A during motion', 'p_B during motion', 'breakaway peak'):
        assert label in text
    line = next(row for row in text.splitlines() if row.startswith('Q_A during motion'))
    assert line.split()[3:5] == ['15.9', '15.90']


def test_pump_preset_and_overrides(tmp_path):
    out = tmp_path / 'pump'
    result = run_cli('--preset', 'lab_rig', '--set', 'friction.coulomb=100',
                     '--set', 'load.force=50', '--duration', '2.5', '--out', str(out))
    assert result.returncode == 0, result.stderr
    head, data = read_trace(out / 'trace.csv')
    # lab_rig: the supply pressure, then the transducer's readings
    assert head[8:] == ['p_s [Pa]', 'p_a_sensor [Pa]', 'p_b_sensor [Pa]']
    assert data.shape == (2501, 11)
    assert data[500, 8] > 200e5


def test_params_file(tmp_path):
    params = tmp_path / 'p.yaml'
    params.write_text('/**/plant:\n  ros__parameters:\n    cylinder:\n      stroke: 0.1\n')
    result = run_cli('--params', str(params), '--out', str(tmp_path / 'o'))
    assert result.returncode == 0, result.stderr
    _, data = read_trace(tmp_path / 'o' / 'trace.csv')
    assert data[:, 2].max() == pytest.approx(0.1)


@pytest.mark.parametrize('args, words', [
    (['--set', 'nonsense.x=1'], ['unknown parameter', 'nonsense.x']),
    (['--set', 'friction.coulomb=-5'], ['friction.coulomb', 'N', '-5']),
    (['--set', 'friction.coulomb=abc'], ['friction.coulomb', 'expected a number', 'abc']),
    (['--set', 'friction.coulomb'], ['NAME=VALUE']),
    (['--params', '/nonexistent/p.yaml'], ['/nonexistent/p.yaml', 'cannot read']),
    (['--preset', 'nope'], ['unknown preset', 'nope']),
    (['--duration', 'x'], ['--duration']),
    (['--duration', '-1'], ['--duration']),
    (['--preset', 'paper_simulation', '--params', 'x.yaml'], ['not allowed']),
])
def test_bad_arguments_exit_2_with_one_line(tmp_path, args, words):
    result = run_cli(*args, '--out', str(tmp_path / 'o'))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 or lines[-1].startswith('hydraulic-axis simulate: error')
    assert 'Traceback' not in result.stderr
    for word in words:
        assert word in result.stderr


def test_unreadable_params_file_content(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/**/plant: {ros__parameters: {load: {mass: "heavy"}}}\n')
    result = run_cli('--params', str(bad), '--out', str(tmp_path / 'o'))
    assert result.returncode == 2
    assert 'load.mass' in result.stderr and 'bad.yaml' in result.stderr
    assert 'Traceback' not in result.stderr


def test_module_runs_without_ros():
    code = ('import sys, hydraulic_axis.commands.simulate, hydraulic_axis.model; '
            'import hydraulic_axis.model.reference; '
            'assert "rclpy" not in sys.modules')
    subprocess.run([sys.executable, '-c', code], check=True, timeout=60)
