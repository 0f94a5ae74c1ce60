# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``hydraulic-axis fit``: parameter recovery from a synthetic logger trace, identifiability
warnings, and the fitted params file in ``simulate`` and ``plant_node`` (real processes).

The synthetic measurement: the model with known parameters, the pressures through the
transducer + logger model of the measurement file (``hydraulic_axis.compare.sense``, the
``sensor:`` section of gregov2010.yaml, which the fit applies to the model as well) plus seeded
white noise of the data logger, written as a logger CSV.
Short experiment (0.4 s, valve open 0.05-0.35 s) so that each simulation is cheap.
"""

import csv
import json
import math
import subprocess

import numpy as np
import pytest
import yaml

from hydraulic_axis.compare import load_measurement, sense
from hydraulic_axis.compare.loaders import from_model
from hydraulic_axis.model import load_params, load_preset, PARAM_SPECS, simulate
from hydraulic_axis.model.valve_program import ValveProgram
from hydraulic_axis.testing import executable, isolated_domain, Observer, plant_topics, \
    start_plant

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

TRUE = {'friction.coulomb': 320.0, 'valve.cv_bt': 1.7e-7}
START = {'friction.coulomb': 180.0, 'valve.cv_bt': 2.4e-7}
BOUNDS = {'friction.coulomb': (0.0, 1000.0), 'valve.cv_bt': (0.5e-7, 5e-7)}
NOISE_PA = 0.05e5
PROGRAM = ['--program', 'start_delay=0.05', '--program', 'on_time=0.3', '--duration', '0.4']


def write_logger_csv(path, seed=3):
    params = load_preset('paper_simulation').replace(
        **{k.replace('.', '__'): v for k, v in TRUE.items()})
    program = ValveProgram(start_delay=0.05, on_time=0.3)
    measurement = load_measurement()
    # the truth as the rig's transducer reads it: the sensor inside the model, as fit runs it
    params = measurement.sensor.in_model(params)
    model = from_model(simulate(params, program, 0.4, 1e-3), source='truth')
    logged = sense(model, measurement, 'valve', program.on_time)
    rng = np.random.default_rng(seed)
    n = len(logged.t)
    p_a = logged['p_a'] + NOISE_PA * rng.standard_normal(n)
    p_b = logged['p_b'] + NOISE_PA * rng.standard_normal(n)
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['time [ms]', 'valve [-]', 'p_A [bar]', 'p_B [bar]'])
        for k in range(n):
            w.writerow([f'{logged.t[k] * 1e3:.3f}', f"{logged['valve'][k]:g}",
                        f'{p_a[k] / 1e5:.6f}', f'{p_b[k] / 1e5:.6f}'])


def run_fit(*args):
    return subprocess.run([executable('hydraulic-axis'), 'fit', *args], capture_output=True,
                          text=True, timeout=900)


def param_args(names, start=START):
    out = []
    for n in names:
        lo, hi = BOUNDS.get(n, (None, None))
        out += ['--param', f'{n}={start[n]!r}:{lo!r}:{hi!r}' if lo is not None else n]
    return out


@pytest.fixture(scope='module')
def recovered(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('fit')
    write_logger_csv(tmp / 'logger.csv')
    out = tmp / 'out'
    result = run_fit('--measurement', str(tmp / 'logger.csv'), '--preset', 'paper_simulation',
                     *param_args(TRUE), *PROGRAM,
                     '--sigma', f'p_a={NOISE_PA!r}', '--sigma', f'p_b={NOISE_PA!r}',
                     '--workers', '1', '--out', str(out))
    return tmp, out, result


@pytest.mark.slow
def test_known_parameters_lie_inside_the_reported_95_percent_intervals(recovered):
    tmp, out, result = recovered
    assert result.returncode in (0, 1), result.stderr
    report = json.loads((out / 'report.json').read_text())
    assert report['converged'], report['message']
    assert not report['interrupted']
    rows = {p['name']: p for p in report['parameters']}
    for name, true in TRUE.items():
        p = rows[name]
        assert p['ci95_low'] <= true <= p['ci95_high'], p
        # the start was far off: the fit moved, and the interval is informative
        assert abs(p['value'] - true) < abs(START[name] - true) / 3
        assert p['ci95_high'] - p['ci95_low'] < 0.5 * (BOUNDS[name][1] - BOUNDS[name][0])
        assert not p['at_bound']
    assert report['residual_variance'] == pytest.approx(1.0, abs=0.2)  # the noise we added
    assert not report['unseparable_pairs'] if 'unseparable_pairs' in report else True
    assert not [w for w in report['warnings'] if 'cannot be separated' in w]
    exp = report['experiments'][0]
    assert exp['trace_rms_after']['p_a'] < exp['trace_rms_before']['p_a']
    assert exp['trace_rms_after']['p_a'] == pytest.approx(1.0, abs=0.25)
    md = (out / 'report.md').read_text()
    assert '95 % interval' in md and 'Correlation matrix' in md
    png = (out / 'residuals.png').read_bytes()
    assert png[:8] == b'\x89PNG\r\n\x1a\n'
    for line in ('friction.coulomb', 'valve.cv_bt', 'wrote'):
        assert line in result.stdout


@pytest.mark.slow
def test_fitted_params_file_holds_every_parameter_and_loads_back(recovered):
    _, out, _ = recovered
    path = out / 'fitted_params.yaml'
    data = yaml.safe_load(path.read_text())
    tree = data['/**/plant']['ros__parameters']
    flat = {f'{g}.{k}' for g, sub in tree.items() for k in sub}
    assert flat == {s.name for s in PARAM_SPECS}
    params = load_params(path)
    report = json.loads((out / 'report.json').read_text())
    for p in report['parameters']:
        assert params.to_flat()[p['name']] == pytest.approx(p['value'], rel=1e-12)
    base = load_preset('paper_simulation').to_flat()
    for name, value in params.to_flat().items():
        if name not in TRUE:
            assert value == base[name], name


@pytest.mark.slow
def test_fitted_params_file_runs_unchanged_in_simulate(recovered, tmp_path):
    _, out, _ = recovered
    result = subprocess.run([executable('hydraulic-axis'), 'simulate', '--params',
                             str(out / 'fitted_params.yaml'), '--duration', '0.5', '--out',
                             str(tmp_path / 'sim')], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / 'sim' / 'trace.csv').stat().st_size > 1000


@pytest.mark.slow
def test_fitted_params_file_runs_unchanged_in_plant_node(recovered):
    _, out, _ = recovered
    path = out / 'fitted_params.yaml'
    fitted = load_params(path).to_flat()
    topics = plant_topics()
    with isolated_domain() as env, Observer(namespace='/hydraulic_axis') as obs:
        obs.subscribe('joint_states', topics['joint_states'])
        with start_plant(env, params_file=path) as node:
            obs.wait_for_count('joint_states', 20, timeout=60)
            got = obs.get_parameters('plant', ['friction.coulomb', 'valve.cv_bt'], timeout=30)
            status = node.stop()
        assert status == 0, node.output()
    assert got['friction.coulomb'] == pytest.approx(fitted['friction.coulomb'], rel=1e-12)
    assert got['valve.cv_bt'] == pytest.approx(fitted['valve.cv_bt'], rel=1e-12)
    assert all(math.isfinite(m.position[0]) for m in obs.values('joint_states'))


@pytest.mark.slow
def test_a_non_identifiable_pair_is_flagged(tmp_path):
    # the steady motion features see the friction only at the one velocity of the stroke,
    # F_c0 + sigma * v (the Stribeck term has decayed): Coulomb and viscous friction cannot be
    # told apart from them; supply.pump_speed does nothing with the constant-pressure supply
    out = tmp_path / 'pair'
    result = run_fit('--features', 'p_a_motion_bar,p_b_motion_bar,velocity_mps',
                     '--param', 'friction.coulomb=150:0:600',
                     '--param', 'friction.viscous=300:0:2000', '--param', 'supply.pump_speed',
                     '--max-evals', '3', '--workers', '1', '--out', str(out))
    assert result.returncode == 1, result.stdout + result.stderr
    report = json.loads((out / 'report.json').read_text())
    flagged = ' '.join(report['warnings'])
    assert 'friction.coulomb and friction.viscous cannot be separated' in flagged
    assert 'supply.pump_speed has no effect on the residuals' in flagged
    assert report['correlation'][0][1] < -0.95  # only F_c0 + sigma v is determined
    assert 'cannot be separated' in (out / 'report.md').read_text()
    assert 'warning: friction.coulomb and friction.viscous' in result.stdout


@pytest.mark.slow
def test_features_fit_exit_status_and_outputs(tmp_path):
    # one feature, one parameter: p_B during motion is set by the B->T edge (c_v4)
    out = tmp_path / 'feat'
    result = run_fit('--features', 'p_b_motion_bar', '--param', 'valve.cv_bt=3e-7:1e-7:5e-7',
                     '--workers', '1', '--out', str(out))
    assert result.returncode == 0, result.stdout + result.stderr
    report = json.loads((out / 'report.json').read_text())
    row = report['experiments'][0]['features'][0]
    assert row['name'] == 'p_b_motion_bar' and row['within_after'] and not row['within_before']
    assert report['exit_code'] == 0
    again = run_fit('--features', 'p_b_motion_bar', '--param', 'valve.cv_bt', '--workers', '1',
                    '--out', str(out))
    assert again.returncode == 2 and 'overwrite' in again.stderr


@pytest.mark.slow
@pytest.mark.parametrize('args, message', [
    (['--param', 'friction.nonsense'], "unknown parameter 'friction.nonsense'"),
    (['--param', 'friction.coulomb=10:50:40'], 'expected lower < upper'),
    (['--param', 'friction.coulomb=5000:0:1000'], 'outside the bounds'),
    (['--param', 'supply.mode'], 'not a real-valued parameter'),
    ([], 'no parameter to fit'),
    (['--param', 'friction.coulomb', '--features', 'p_a_bogus'], "unknown feature 'p_a_bogus'"),
    (['--param', 'friction.coulomb', '--measurement', 'nowhere.csv'], 'no such file'),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, message):
    result = run_fit(*args, '--out', str(tmp_path / 'o'))
    assert result.returncode == 2, result.stdout + result.stderr
    assert message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert 'Traceback' not in result.stderr


def test_problem_file_paths_options_and_mistakes(tmp_path):
    from hydraulic_axis.errors import UserError
    from hydraulic_axis.fit.problem import load_problem
    (tmp_path / 'meas').mkdir()
    write_logger_csv(tmp_path / 'meas' / 'log.csv')
    good = tmp_path / 'problem.yaml'
    good.write_text(
        'parameters:\n'
        '  friction.coulomb: {start: 250.0, lower: 0.0, upper: 900.0, uncertainty: 40.0}\n'
        'experiments:\n'
        '  - name: run1\n'
        '    measurement: meas/log.csv\n'
        '    preset: paper_simulation\n'
        '    set: {load.mass: 3.0}\n'
        '    program: {start_delay: 0.05, on_time: 0.3}\n'
        '    duration: 0.4\n'
        '    sigma: {p_a: 5000.0}\n'
        '    use: both\n'
        'options: {method: multistart, starts: 3}\n')
    problem = load_problem(good)
    exp = problem.experiments[0]
    assert exp.name == 'run1' and exp.use == 'both' and exp.base_flat['load.mass'] == 3.0
    assert exp.sigma['p_a'] == 5000.0 and exp.sigma['p_b'] == 1e5  # from the tolerances file
    assert exp.program.start_delay == 0.05 and exp.duration == 0.4
    assert problem.parameters[0].uncertainty == 40.0
    assert problem.options == {'method': 'multistart', 'starts': 3}
    # the trace experiment's features come from the measured trace itself
    assert exp.measured_features['p_a_motion_bar'] > 5
    for text, message in [
            ('parameters: {}\nexperiments: []\nbogus: 1\n', 'unknown key(s) bogus'),
            ('experiments:\n  - {measurement: nowhere.yaml}\n', 'nowhere.yaml'),
            ('experiments:\n  - {preset: paper_simulation, use: trace}\n',
             'needs a measured trace'),
            ('experiments:\n  - {preset: paper_simulation, colour: red}\n',
             'unknown key(s) colour'),
            ('experiments:\n  - {preset: paper_simulation, sensor_time_constant: 0.002}\n',
             'unknown key(s) sensor_time_constant'),
            ('parameters:\n  friction.coulomb: {start: 1, lower: 5, upper: 9}\nexperiments:\n'
             '  - {preset: paper_simulation}\n', 'outside the bounds')]:
        bad = tmp_path / 'bad.yaml'
        bad.write_text(text)
        with pytest.raises(UserError, match=message.replace('(', r'\(').replace(')', r'\)')):
            load_problem(bad)


@pytest.mark.slow
@pytest.mark.parametrize('method', ['multistart', 'global'])
def test_multistart_and_global_methods(tmp_path, method):
    out = tmp_path / method
    result = run_fit('--features', 'p_b_motion_bar', '--param', 'valve.cv_bt=4.5e-7:1e-7:5e-7',
                     '--method', method, '--starts', '3', '--generations', '3', '--popsize',
                     '4', '--workers', '1', '--out', str(out))
    assert result.returncode == 0, result.stdout + result.stderr
    report = json.loads((out / 'report.json').read_text())
    assert report['method'] == method and report['converged']
    assert report['experiments'][0]['features'][0]['within_after']
    if method == 'multistart':
        assert len(report['starts']) == 3
        assert report['cost'] <= min(s['cost'] for s in report['starts']) + 1e-9
    else:
        assert 'differential evolution' in report['message']
