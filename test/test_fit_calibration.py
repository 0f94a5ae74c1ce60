# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``hydraulic-axis fit`` on the documented logger format: calibrated intervals, a fitted time
offset instead of the biased pressure-rise alignment, and failures that say so.

The measurements are made as a user would (issue 20): the model with known parameters and the
``first_order`` transducer (``sensor.model=first_order``, the 1.5 ms transducer the fit
assumes), 0.05 bar Gaussian noise on p_A and p_B, written as ``time [ms],p_A [bar],p_B [bar]``
(no valve column) and read back by the fit. Once through the command line (``hydraulic-axis
simulate --set ...`` -> trace.csv -> logger CSV -> ``hydraulic-axis fit``), and for the
coverage test through the Python API (the same functions the command runs), 20 truths x noise
seeds in two processes.
"""

import concurrent.futures
import csv
import json
import multiprocessing
from pathlib import Path
import subprocess
import time

import numpy as np
import pytest

from hydraulic_axis.model import load_preset, Params, simulate
from hydraulic_axis.model.valve_program import ValveProgram
from hydraulic_axis.testing import executable

pytestmark = pytest.mark.compat   # make test-compat (with the quick modules)

NOISE_PA = 0.05e5
SIGMA = ['--sigma', f'p_a={NOISE_PA!r}', '--sigma', f'p_b={NOISE_PA!r}']
FC_EP = ['--param', 'friction.coulomb=200:0:1500', '--param', 'fluid.bulk_modulus=1.8e9:5e8:3e9']
COVERAGE_RUNS = 20
REPO_CONFIG = Path(__file__).resolve().parents[1] / 'config'


def run(*args, timeout=900):
    return subprocess.run([executable('hydraulic-axis'), *args], capture_output=True,
                          text=True, timeout=timeout)


def write_logger_csv(path, t, p_a, p_b, seed, valve=None):
    """The data logger's file: time [ms], (valve [-],) p_A [bar], p_B [bar], with noise."""
    rng = np.random.default_rng(seed)
    p_a = np.asarray(p_a) + NOISE_PA * rng.standard_normal(len(t))
    p_b = np.asarray(p_b) + NOISE_PA * rng.standard_normal(len(t))
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['time [ms]'] + (['valve [-]'] if valve is not None else [])
                   + ['p_A [bar]', 'p_B [bar]'])
        for k in range(len(t)):
            w.writerow([f'{t[k] * 1e3:.3f}'] + ([f'{valve[k]:g}'] if valve is not None else [])
                       + [f'{p_a[k] / 1e5:.6f}', f'{p_b[k] / 1e5:.6f}'])


def simulated_measurement(path, truth, seed, valve=False, phase_s=0.0):
    """The Python API's way to the same file: simulate with the transducer in the model;
    ``phase_s`` > 0: the logger's 1 ms samples that long after the valve edge's grid."""
    flat = dict(truth, **{'sensor.model': 'first_order', 'sensor.rise_time': 1.5e-3})
    step = 10 if phase_s else 1
    trace = simulate(Params.from_flat(flat, base=load_preset('paper_simulation')),
                     ValveProgram(), 3.0, 1e-3 / step)
    k = slice(int(round(phase_s / 1e-4)), None, step)
    write_logger_csv(path, trace.t[k], trace.p_a_sensor[k], trace.p_b_sensor[k], seed,
                     trace.u[k] if valve else None)


def cli_measurement(tmp_path, sets, seed, valve=False):
    """``hydraulic-axis simulate --set ...`` and its trace.csv rewritten as the logger's CSV."""
    out = tmp_path / 'sim'
    args = ['simulate', '--preset', 'paper_simulation', '--set', 'sensor.model=first_order',
            '--out', str(out)]
    for name, value in sets.items():
        args += ['--set', f'{name}={value!r}']
    result = run(*args)
    assert result.returncode == 0, result.stderr
    with open(out / 'trace.csv') as f:
        rows = list(csv.reader(f))
    head = rows[0]
    data = np.array(rows[1:], dtype=float)
    col = {name: data[:, head.index(name)] for name in head}
    path = tmp_path / ('logger_valve.csv' if valve else 'logger.csv')
    write_logger_csv(path, col['t [s]'], col['p_a_sensor [Pa]'], col['p_b_sensor [Pa]'],
                     seed, col['valve [-]'] if valve else None)
    return path


def fit_report(csv_path, out, *args):
    result = run('fit', '--measurement', str(csv_path), '--preset', 'paper_simulation', *args,
                 *SIGMA, '--workers', '1', '--no-progress', '--out', str(out))
    report = json.loads((out / 'report.json').read_text()) if (out / 'report.json').exists() \
        else None
    return result, report


@pytest.fixture(scope='module')
def logger_csv(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('calib')
    truth = {'friction.coulomb': 280.0, 'fluid.bulk_modulus': 1.4e9}
    return tmp, truth, cli_measurement(tmp, truth, seed=1), \
        cli_measurement(tmp, truth, seed=1, valve=True)


def test_logger_format_fit_is_unbiased_with_the_fitted_time_offset(logger_csv):
    tmp, truth, path, _ = logger_csv
    assert open(path).readline().strip() == 'time [ms],p_A [bar],p_B [bar]'
    result, report = fit_report(path, tmp / 'offset', *FC_EP)
    assert result.returncode == 0, result.stdout + result.stderr
    assert report['experiments'][0]['align'] == 'offset'
    rows = {p['name']: p for p in report['parameters']}
    for name, true in truth.items():
        assert rows[name]['ci95_low'] <= true <= rows[name]['ci95_high'], rows[name]
    assert report['residual_variance'] == pytest.approx(1.0, abs=0.1)
    assert report['model_fits_data'] and report['intervals_valid']
    (offset,) = report['time_offsets']
    # the valve opened at 1.000 s on the logger's clock; the fit finds it to microseconds
    assert abs(offset['command_time_s'] - 1.0) < 5 * offset['std_error_s'] < 5e-5
    assert 'command time' in result.stdout and 'residual variance s^2' in result.stdout
    assert 'Time offsets' in (tmp / 'offset' / 'report.md').read_text()
    # the old alignment on each trace's 2-bar pressure rise, biased where the logger's samples
    # do not fall on the valve edge (a logger runs free: here 0.4 ms after it). On this file,
    # logged on the edge, the model's logger (anchored on its applied valve edge since issue
    # 29, before on its pressure rise) samples where the data's did, and the bias is gone.
    phased = tmp / 'phased.csv'
    simulated_measurement(phased, truth, seed=1, phase_s=4e-4)
    result, report = fit_report(phased, tmp / 'pressure', *FC_EP, '--align', 'pressure')
    fc = {p['name']: p for p in report['parameters']}['friction.coulomb']
    assert not fc['ci95_low'] <= truth['friction.coulomb'] <= fc['ci95_high'], fc
    assert result.returncode == 1 and report['model_fits_data'] is False


def test_a_valve_column_is_used_for_the_alignment(logger_csv):
    tmp, truth, _, path = logger_csv
    result, report = fit_report(path, tmp / 'valve', *FC_EP)
    assert result.returncode == 0, result.stdout + result.stderr
    assert report['experiments'][0]['align'] == 'valve' and not report['time_offsets']
    rows = {p['name']: p for p in report['parameters']}
    for name, true in truth.items():
        assert rows[name]['ci95_low'] <= true <= rows[name]['ci95_high'], rows[name]
    bad = run('fit', '--measurement', str(logger_csv[2]), '--param', 'friction.coulomb',
              '--align', 'valve', '--out', str(tmp / 'bad'))
    assert bad.returncode == 2 and 'has none' in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1 and 'Traceback' not in bad.stderr
    bad = run('fit', '--measurement', str(path), '--param', 'friction.coulomb', '--smooth', '2',
              '--out', str(tmp / 'bad'))
    assert bad.returncode == 2 and '--smooth' in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1 and 'Traceback' not in bad.stderr


def test_understated_noise_says_the_model_does_not_fit_the_data(logger_csv):
    tmp, _, path, _ = logger_csv
    out = tmp / 'understated'
    result = run('fit', '--measurement', str(path), '--preset', 'paper_simulation', *FC_EP,
                 '--sigma', 'p_a=2500', '--sigma', 'p_b=2500', '--workers', '1',
                 '--no-progress', '--out', str(out))
    assert result.returncode == 1, result.stdout + result.stderr
    report = json.loads((out / 'report.json').read_text())
    assert report['residual_variance'] == pytest.approx(4.0, rel=0.1)  # (0.05 / 0.025)^2
    assert report['model_fits_data'] is False and report['exit_code'] == 1
    assert 'the model does not fit the data' in report['warnings'][0]
    assert 'does not fit the data' in (out / 'report.md').read_text()
    assert 'warning: the model does not fit the data' in result.stdout


def test_stick_slip_reaches_the_basin_and_says_the_intervals_are_not_valid(tmp_path):
    from hydraulic_axis.fit.objective import problem_residuals
    from hydraulic_axis.fit.problem import make_experiment, make_parameter, Problem
    truth = {'friction.coulomb': 320.0, 'friction.stribeck': 900.0}
    path = tmp_path / 'stick.csv'
    simulated_measurement(path, truth, seed=5)
    out = tmp_path / 'stick'
    result, report = fit_report(path, out, '--param', 'friction.coulomb=150:0:1500',
                                '--param', 'friction.stribeck=400:0:3000')
    assert result.returncode == 1, result.stdout + result.stderr
    exp = make_experiment('truth', path, 'paper_simulation',
                          sigma={'p_a': NOISE_PA, 'p_b': NOISE_PA})
    problem = Problem([make_parameter(n, v, 0.0, 3000.0) for n, v in truth.items()], [exp])
    r, _ = problem_residuals(problem, list(truth.values()))
    truth_cost = 0.5 * float(r @ r)
    assert report['cost'] < 1.5 * truth_cost, (report['cost'], truth_cost)
    assert report['stick_slip'] and not report['intervals_valid']
    assert any('sticks and slips' in w for w in report['warnings'])
    assert [st['window_s'] for st in report['stages']] == [0.05, 0.0]
    assert '(not valid: see the warnings)' in result.stdout
    # without the coarse stage trf ends where it ends, and never claims an interval (issue
    # 20: exit 0 at 30-340 times the truth's cost)
    result, report = fit_report(path, tmp_path / 'nostage', '--smooth', '0',
                                '--param', 'friction.coulomb=150:0:1500',
                                '--param', 'friction.stribeck=400:0:3000')
    assert result.returncode == 1 and not report['stages'] and not report['intervals_valid']


def _coverage_case(k):
    """One truth and noise seed of the coverage test: fit F_c0 and E' from the preset's."""
    import tempfile
    from pathlib import Path

    from hydraulic_axis.fit.problem import make_experiment, make_parameter, Problem
    from hydraulic_axis.fit.report import build
    from hydraulic_axis.fit.solve import fit
    from hydraulic_axis.fit.stats import uncertainty
    rng = np.random.default_rng(1000 + k)
    truth = {'friction.coulomb': float(rng.uniform(150.0, 450.0)),
             'fluid.bulk_modulus': float(rng.uniform(1.0e9, 2.2e9))}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / 'logger.csv'
        simulated_measurement(path, truth, seed=k)
        exp = make_experiment('m', path, 'paper_simulation',
                              sigma={'p_a': NOISE_PA, 'p_b': NOISE_PA})
    problem = Problem([make_parameter('friction.coulomb', 200.0, 0.0, 1500.0),
                       make_parameter('fluid.bulk_modulus', 1.8e9, 5e8, 3e9)], [exp]).check()
    result = fit(problem, None, 'trf')
    unc = uncertainty(result.jac_unit / problem.spans, result.residuals, result.x,
                      problem.names, result.offsets, problem.spans)
    report, _ = build(problem, result, unc, 0.0, 1)
    covered = {p['name']: p['ci95_low'] <= truth[p['name']] <= p['ci95_high']
               for p in unc['parameters']}
    (lag,) = unc['offsets']      # the valve opened at 1.000 s on the logger's clock
    command = abs(lag['command_time_s'] - 1.0) <= lag['ci95_high_s'] - lag['lag_s']
    return covered, unc['residual_variance'], report['exit_code'], result.nfev, command


def test_95_percent_intervals_cover_the_truth_in_at_least_17_of_20():
    """20 truths x noise seeds: each 95 % interval covers its truth in >= 17 of 20 (the
    binomial bound: P(X <= 16 | n = 20, p = 0.95) = 1.6 %)."""
    started = time.perf_counter()
    ctx = multiprocessing.get_context('fork')
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=ctx) as pool:
        cases = list(pool.map(_coverage_case, range(COVERAGE_RUNS)))
    elapsed = time.perf_counter() - started
    hits = {name: sum(c[0][name] for c in cases)
            for name in ('friction.coulomb', 'fluid.bulk_modulus')}
    print(f'coverage: {hits} of {COVERAGE_RUNS}; s^2 {min(c[1] for c in cases):.3f} .. '
          f'{max(c[1] for c in cases):.3f}; command times covered: '
          f'{sum(c[4] for c in cases)} of {COVERAGE_RUNS}')
    for name, n in hits.items():
        assert n >= 17, (name, n, cases)
    s2 = [c[1] for c in cases]
    assert all(0.9 < v < 1.1 for v in s2), s2     # the noise stated is the noise added
    assert [c[2] for c in cases].count(0) >= 17, cases
    # a good fit (both intervals cover the truth, s^2 as stated) exits 0 (issue 29, point 5:
    # p_a_peak_bar, unfitted, made 76 of 95 such fits exit 1 with no warning)
    good = [c for c in cases if all(c[0].values())]
    assert good and all(c[2] == 0 for c in good), good
    print(f'coverage: {COVERAGE_RUNS} fits, {sum(c[3] for c in cases)} simulations in '
          f'{elapsed:.1f} s')


@pytest.fixture(scope='module')
def ringing_csv(tmp_path_factory):
    """A truth whose breakaway peak rings at about 500 Hz: sampled at 1 kHz, the peak feature
    depends on where the samples fall (issue 29, point 5: 76 of 95 such fits exited 1)."""
    tmp = tmp_path_factory.mktemp('ringing')
    truth = {'friction.coulomb': 154.0, 'fluid.bulk_modulus': 1.03e9}
    return tmp, truth, cli_measurement(tmp, truth, seed=4)


def test_model_features_do_not_depend_on_the_output_step(ringing_csv):
    """The model's logger is anchored on its applied valve edge (not on its pressure rise,
    interpolated on the output grid): the same features at --dt 1e-3 and 1e-4, exit 0."""
    tmp, truth, path = ringing_csv
    peaks = {}
    for dt in ('0.001', '0.0001'):
        result, report = fit_report(path, tmp / f'dt{dt}', *FC_EP, '--dt', dt)
        assert result.returncode == 0, result.stdout + result.stderr
        assert report['exit_code'] == 0 and result.stderr.strip() == '', result.stderr
        rows = {p['name']: p for p in report['parameters']}
        for name, true in truth.items():
            assert rows[name]['ci95_low'] <= true <= rows[name]['ci95_high'], rows[name]
        feats = {f['name']: f for f in report['experiments'][0]['features']}
        assert all(f['within_after'] for f in feats.values()), feats
        peaks[dt] = feats['p_a_peak_bar']['after']
        measured = feats['p_a_peak_bar']['measured']
    assert abs(peaks['0.001'] - peaks['0.0001']) < 0.01, peaks
    assert abs(peaks['0.001'] - measured) < 0.2, (peaks, measured)


def test_exit_status_1_names_its_reason_on_stderr_and_first_in_the_warnings(ringing_csv):
    """A feature outside its uncertainty (here one stated 100 times tighter than the noise)."""
    tmp, _, path = ringing_csv
    tight = tmp / 'tight.yaml'
    text = (REPO_CONFIG / 'measurements' / 'gregov2010.yaml').read_text(encoding='utf-8')
    head, sep, rest = text.partition('  p_a_peak_bar:')
    tail = rest.replace('uncertainty: 1.0', 'uncertainty: 0.0005', 1)
    tight.write_text(head + sep + tail, encoding='utf-8')
    result, report = fit_report(path, tmp / 'tight', *FC_EP, '--tolerances', str(tight))
    assert result.returncode == 1, result.stdout + result.stderr
    assert report['exit_code'] == 1 and report['warnings'], report['warnings']
    first = report['warnings'][0]
    assert 'p_a_peak_bar' in first and 'outside its uncertainty' in first, first
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('hydraulic-axis fit: exit status 1: '), \
        result.stderr
    assert first in lines[0]
    assert first in (tmp / 'tight' / 'report.md').read_text()
