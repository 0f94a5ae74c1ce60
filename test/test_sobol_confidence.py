# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Sobol' indices with their confidence: bootstrap intervals in the table, the JSON and the
figure; an index whose interval is wider than the index is flagged, and the base points that
would resolve it are predicted (checked on the Ishigami function, whose indices are known)."""

import csv
import json
import math
import subprocess

import numpy as np
import pytest

from hydraulic_axis.fit.sweep import design, sensitivity
from hydraulic_axis.testing import executable

pytestmark = pytest.mark.compat   # make test-compat (with the quick modules)

NAMES = ['x1', 'x2', 'x3']


class _Box:
    """What the design needs of a parameter: name and bounds (x_i uniform on [-pi, pi])."""

    def __init__(self, name):
        self.name, self.start, self.lower, self.upper = name, 0.0, -math.pi, math.pi
        self.uncertainty = math.nan


def ishigami_sensitivity(n, seed=7, a=7.0, b=0.1):
    pts, blocks = design('sobol', [_Box(name) for name in NAMES], samples=n, seed=seed)
    cols = {name: pts[:, i] for i, name in enumerate(NAMES)}
    cols['y'] = (np.sin(pts[:, 0]) + a * np.sin(pts[:, 1]) ** 2
                 + b * pts[:, 2] ** 4 * np.sin(pts[:, 0]))
    return {r['parameter']: r for r in sensitivity('sobol', NAMES, ['y'], cols, blocks)['y']}


def analytic(a=7.0, b=0.1):
    v = a ** 2 / 8 + b * math.pi ** 4 / 5 + b ** 2 * math.pi ** 8 / 18 + 0.5
    v1 = 0.5 * (1 + b * math.pi ** 4 / 5) ** 2
    v13 = b ** 2 * math.pi ** 8 * (1 / 18 - 1 / 50)
    s1 = {'x1': v1 / v, 'x2': a ** 2 / 8 / v, 'x3': 0.0}
    st = {'x1': (v1 + v13) / v, 'x2': a ** 2 / 8 / v, 'x3': v13 / v}
    return s1, st


def flagged(rows):
    """(parameter, key, low, high, value, base points) of every unresolved index."""
    out = []
    for name, r in rows.items():
        for key, low, high, ok in (('value', 'conf95_low', 'conf95_high', 'ST_resolved'),
                                   ('S1', 'S1_low', 'S1_high', 'S1_resolved')):
            if not r[ok]:
                out.append((name, key, r[low], r[high], r[key], r['base_points_to_resolve']))
    return out


def test_large_sample_intervals_cover_the_analytic_indices_and_resolve_them():
    s1, st = analytic()
    rows = ishigami_sensitivity(4096)
    for name in NAMES:
        r = rows[name]
        assert r['conf95_low'] <= st[name] <= r['conf95_high'], (name, r)
        assert r['S1_low'] <= s1[name] <= r['S1_high'], (name, r)
    # every index resolved but S_1 of x3, which is 0: its interval straddles 0 and is wider
    # than 0.01, so the sweep cannot say more than "small"
    assert [(f[0], f[1]) for f in flagged(rows)] == [('x3', 'S1')]
    assert rows['x3']['S1_includes_zero'] and rows['x3']['base_points_to_resolve'] > 4096


def test_the_predicted_base_points_resolve_what_64_could_not():
    rows = ishigami_sensitivity(64)
    unresolved = flagged(rows)
    away_from_zero = [f for f in unresolved if f[2] > 0]
    assert len(away_from_zero) >= 2, unresolved
    for name, key, low, high, value, need in away_from_zero:
        assert high - low > abs(value) and need > 64
        again = ishigami_sensitivity(need, seed=11)[name]
        width = again['conf95_high'] - again['conf95_low'] if key == 'value' else \
            again['S1_high'] - again['S1_low']
        assert width <= abs(again[key]), (name, key, need, again)


def test_sweep_writes_the_intervals_flags_and_advice(tmp_path):
    out = tmp_path / 'sobol'
    result = subprocess.run(
        [executable('hydraulic-axis'), 'sweep', '--method', 'sobol', '--samples', '8',
         '--param', 'friction.coulomb=200:0:800', '--param', 'valve.cv_bt=2e-7:1e-7:4e-7',
         '--program', 'start_delay=0.05', '--program', 'on_time=0.3', '--duration', '0.4',
         '--features', 'p_a_motion_bar,p_b_motion_bar', '--workers', '1', '--no-progress',
         '--out', str(out)], capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stdout + result.stderr
    with open(out / 'sensitivity.csv', newline='') as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ['feature', 'rank', 'parameter', 'measure', 'value', 'conf95_low',
                             'conf95_high', 'S1', 'S1_low', 'S1_high', 'resolved',
                             'base_points_to_resolve']
    summary = json.loads((out / 'sensitivity.json').read_text())
    sens = summary['sensitivity']
    for row in rows:
        j = {r['parameter']: r for r in sens[row['feature']]}[row['parameter']]
        assert float(row['conf95_low']) == j['conf95_low'] <= float(row['conf95_high'])
        assert float(row['S1_low']) == j['S1_low'] and float(row['S1_high']) == j['S1_high']
        wide = (j['conf95_high'] - j['conf95_low'] > max(abs(j['value']), 0.01)
                or j['S1_high'] - j['S1_low'] > max(abs(j['S1']), 0.01))
        assert row['resolved'] == ('false' if wide else 'true')
        assert (row['base_points_to_resolve'] != '') == wide
    # 8 base points resolve nothing but the dominant index: the report says so and how many
    assert summary['unresolved'] and summary['base_points_to_resolve'] > 8
    assert 'unresolved (95 % interval wider than the index)' in result.stdout
    assert f'about {summary["base_points_to_resolve"]} base points' in result.stdout
    assert (out / 'sensitivity.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
