# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``hydraulic-axis sweep``: same table on one and two Dask workers, Parquet = CSV, the Sobol
estimators against an analytic function, designs, interruption keeps the finished rows."""

import csv
import json
import math
import os
import signal
import subprocess

import numpy as np
import pyarrow.parquet as pq
import pytest

from hydraulic_axis.fit.problem import make_parameter
from hydraulic_axis.fit.sweep import design, is_constant, sensitivity, sobol_indices
from hydraulic_axis.testing import executable

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

SHORT = ['--program', 'start_delay=0.05', '--program', 'on_time=0.3', '--duration', '0.4']
PARAMS = ['--param', 'friction.coulomb=200:0:800', '--param', 'valve.cv_bt=2e-7:1e-7:4e-7']


def run_sweep(*args, timeout=900):
    return subprocess.run([executable('hydraulic-axis'), 'sweep', *args, '--no-progress'],
                          capture_output=True, text=True, timeout=timeout)


def read_csv(path):
    with open(path, newline='') as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


@pytest.fixture(scope='module')
def one_and_two(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('sweep')
    results = {}
    for n in (1, 2):
        out = tmp / f'w{n}'
        r = run_sweep('--method', 'lhs', '--samples', '24', *PARAMS, *SHORT, '--workers',
                      str(n), '--chunk', '5', '--out', str(out))
        assert r.returncode == 0, r.stdout + r.stderr
        results[n] = (out, r)
    return results


@pytest.mark.slow   # Dask clusters as processes: not the quick loop
def test_two_workers_give_the_same_table_as_one(one_and_two):
    (out1, r1), (out2, r2) = one_and_two[1], one_and_two[2]
    assert (out1 / 'table.csv').read_bytes() == (out2 / 'table.csv').read_bytes()
    assert pq.read_table(out1 / 'table.parquet').equals(pq.read_table(out2 / 'table.parquet'))
    assert 'on 1 workers' in r1.stdout and 'on 2 workers' in r2.stdout
    s1 = json.loads((out1 / 'sensitivity.json').read_text())
    s2 = json.loads((out2 / 'sensitivity.json').read_text())
    assert s1['sensitivity'] == s2['sensitivity']
    assert s2['workers'] == 2 and s2['finished'] == 24 and not s2['interrupted']


def test_table_csv_and_parquet_hold_the_same_rows(one_and_two):
    out, _ = one_and_two[2]
    head, rows = read_csv(out / 'table.csv')
    table = pq.read_table(out / 'table.parquet').to_pydict()
    assert head == list(table)
    assert head[:4] == ['run', 'block', 'friction.coulomb', 'valve.cv_bt']
    assert head[-2:] == ['ok', 'error']
    assert [int(r[0]) for r in rows] == list(range(24)) == table['run']
    for i, name in enumerate(head[2:-2], 2):
        for row, value in zip(rows, table[name]):
            if row[i] == '':
                assert value is None
            else:
                assert float(row[i]) == value
    coulomb = np.array(table['friction.coulomb'])
    assert coulomb.min() >= 0 and coulomb.max() <= 800
    # Latin hypercube: one sample in each of the 24 strata of every parameter
    assert sorted(np.floor(coulomb / 800 * 24).astype(int)) == list(range(24))
    assert all(table['ok'])
    assert all(v is not None and 1 < v < 20 for v in table['p_a_motion_bar'])


def test_ranking_names_the_parameter_that_sets_each_feature(one_and_two):
    out, r = one_and_two[2]
    sens = json.loads((out / 'sensitivity.json').read_text())['sensitivity']
    # p_B during motion is the B->T edge's back pressure; F_c0 barely moves it
    assert sens['p_b_motion_bar'][0]['parameter'] == 'valve.cv_bt'
    assert sens['p_b_motion_bar'][0]['value'] > 0.9
    # p_A during motion (force balance): up with friction, down with a wider B->T edge
    rho = {r['parameter']: r['spearman'] for r in sens['p_a_motion_bar']}
    assert rho['friction.coulomb'] > 0.2 and rho['valve.cv_bt'] < -0.2
    with open(out / 'sensitivity.csv') as f:
        assert next(f).strip() == 'feature,rank,parameter,measure,value'
    assert (out / 'sensitivity.png').read_bytes()[:4] == b'\x89PNG'
    assert (out / 'scatter.png').read_bytes()[:4] == b'\x89PNG'
    assert 'p_b_motion_bar' in r.stdout and '1. valve.cv_bt' in r.stdout


def ishigami(x, a=7.0, b=0.1):
    return np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])


def test_sobol_estimators_reproduce_the_ishigami_indices():
    class P:  # the design needs only names and bounds (x_i uniform on [-pi, pi])
        def __init__(self, name):
            self.name, self.start, self.lower, self.upper = name, 0.0, -math.pi, math.pi
            self.uncertainty = math.nan
    pts, blocks = design('sobol', [P('x1'), P('x2'), P('x3')], samples=4096, seed=7)
    blocks = np.array(blocks)
    assert len(pts) == 4096 * 5
    y = ishigami(pts)
    fab = np.array([y[blocks == f'AB:x{i}'] for i in (1, 2, 3)])
    idx = sobol_indices(y[blocks == 'A'], y[blocks == 'B'], fab, np.random.default_rng(1))
    a, b = 7.0, 0.1
    v = a ** 2 / 8 + b * math.pi ** 4 / 5 + b ** 2 * math.pi ** 8 / 18 + 0.5
    v1 = 0.5 * (1 + b * math.pi ** 4 / 5) ** 2
    v2 = a ** 2 / 8
    v13 = b ** 2 * math.pi ** 8 * (1 / 18 - 1 / 50)
    s1 = np.array([v1, v2, 0.0]) / v
    st = np.array([v1 + v13, v2, v13]) / v
    np.testing.assert_allclose(idx['S1'], s1, atol=0.05)
    np.testing.assert_allclose(idx['ST'], st, atol=0.05)
    assert np.all(idx['ST_conf'] > 0) and np.all(idx['ST_conf'] < 0.1)


def test_a_feature_constant_but_for_rounding_gets_no_ranking():
    """Found on lab_rig: p_B during motion varied by 5e-8 bar over the whole box (the B->T
    edge sets it, not friction); Saltelli's estimators on that rounding gave S_T = 12.6."""
    rng = np.random.default_rng(2)
    names = ['a', 'b']
    n = 64
    blocks = ['A'] * n + ['B'] * n + ['AB:a'] * n + ['AB:b'] * n
    x = rng.uniform(size=4 * n)
    cols = {'a': x, 'b': rng.uniform(size=4 * n),
            'flat': 1.817 + 3e-8 * rng.standard_normal(4 * n), 'slope': 2.0 * x}
    assert is_constant(cols['flat']) and not is_constant(cols['slope'])
    for method in ('sobol', 'lhs', 'oat'):
        sens = sensitivity(method, names, ['flat', 'slope'], cols, blocks)
        assert [r['value'] for r in sens['flat']] == [0.0, 0.0]
        assert all(r['constant'] for r in sens['flat'])
        assert not any(r.get('constant') for r in sens['slope'])
    sens = sensitivity('lhs', names, ['slope'], cols, blocks)
    assert sens['slope'][0]['parameter'] == 'a' and sens['slope'][0]['value'] == pytest.approx(1.0)


def test_designs_grid_oat_mc():
    base = {'friction.coulomb': 200.0, 'friction.viscous': 220.0}
    ps = [make_parameter('friction.coulomb', 200.0, 0.0, 400.0, 50.0, base),
          make_parameter('friction.viscous', 220.0, 100.0, 300.0, 10.0, base)]
    pts, blocks = design('grid', ps, levels=3)
    assert pts.shape == (9, 2) and sorted(set(pts[:, 0])) == [0.0, 200.0, 400.0]
    pts, blocks = design('oat', ps, levels=4)
    assert blocks[0] == 'nominal' and list(pts[0]) == [200.0, 220.0] and len(pts) == 9
    sel = np.array(blocks) == 'oat:friction.viscous'
    assert np.all(pts[sel, 0] == 200.0)
    assert np.allclose(pts[sel, 1], np.linspace(100, 300, 4))
    pts, blocks = design('mc', ps, samples=4000, seed=2)
    assert abs(pts[:, 0].mean() - 200.0) < 5 and abs(pts[:, 0].std() - 50.0) < 5
    assert pts[:, 1].min() >= 100.0 and pts[:, 1].max() <= 300.0


@pytest.mark.slow   # Dask clusters as processes: not the quick loop
def test_sobol_sweep_end_to_end_and_bad_input(tmp_path):
    out = tmp_path / 'sobol'
    r = run_sweep('--method', 'sobol', '--samples', '8', *PARAMS, *SHORT, '--workers', '1',
                  '--features', 'p_a_motion_bar,p_b_motion_bar', '--out', str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    head, rows = read_csv(out / 'table.csv')
    assert len(rows) == 8 * 4
    assert [row[1] for row in rows[:9]] == ['A'] * 8 + ['B']
    sens = json.loads((out / 'sensitivity.json').read_text())['sensitivity']
    assert sens['p_b_motion_bar'][0]['measure'] == 'S_T'
    bad = run_sweep('--method', 'sobol', '--samples', '6', *PARAMS, '--out', str(tmp_path / 'b'))
    assert bad.returncode == 2 and 'power of 2' in bad.stderr
    bad = run_sweep('--method', 'mc', *PARAMS, '--out', str(tmp_path / 'c'))
    assert bad.returncode == 2 and 'no --uncertainty' in bad.stderr
    assert 'Traceback' not in bad.stderr
    again = run_sweep('--method', 'sobol', '--samples', '8', *PARAMS, '--out', str(out))
    assert again.returncode == 2 and '--overwrite' in again.stderr


def start_sweep(*args, hold=None, sigint=signal.SIG_DFL, session=False):
    """A sweep in a child process; ``hold``: the phase it waits in for SIGINT (engine.hold);
    ``sigint``: the SIGINT disposition it inherits (SIG_IGN: a background job of a
    non-interactive shell, e.g. ``make test &``, where the interrupt used to be lost);
    ``session``: in a process group of its own (its workers too), as at a terminal."""
    env = dict(os.environ)
    env.pop('HYDRAULIC_AXIS_HOLD', None)
    if hold:
        env['HYDRAULIC_AXIS_HOLD'] = hold
    return subprocess.Popen([executable('hydraulic-axis'), 'sweep', *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, sigint),
                            start_new_session=session)


def wait_for_line(proc, marker):
    """Read the child's stderr up to a line containing ``marker``; the lines read."""
    seen = []
    for line in proc.stderr:
        seen.append(line)
        if marker(line) if callable(marker) else marker in line:
            return seen
    raise AssertionError('the sweep ended before ' + repr(marker) + ':\n' + ''.join(seen))


def finish(proc, timeout=300):
    try:
        stdout, stderr = proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return stdout, stderr


def kill_tree(proc):
    """SIGKILL the child and the Dask processes it started (by PID)."""
    import psutil
    children = psutil.Process(proc.pid).children(recursive=True)
    proc.kill()
    proc.wait()
    for child in children:
        try:
            child.kill()
        except psutil.NoSuchProcess:
            pass
    psutil.wait_procs(children, timeout=30)


@pytest.mark.parametrize('inherited, terminal', [
    (signal.SIG_DFL, False), (signal.SIG_IGN, False), (signal.SIG_DFL, True)],
    ids=['default', 'ignored', 'terminal'])
@pytest.mark.slow   # Dask clusters as processes: not the quick loop
def test_interruption_keeps_the_finished_rows(tmp_path, inherited, terminal):
    """SIGINT to the command (inherited as default or as ignored), or to its whole process
    group as a Ctrl-C at a terminal sends it (the LocalCluster's workers ignore it)."""
    out = tmp_path / 'int'
    proc = start_sweep('--method', 'lhs', '--samples', '4000', *PARAMS, '--workers', '1',
                       '--chunk', '4', '--out', str(out), sigint=inherited, session=terminal)
    try:  # the first progress line comes with the first finished task
        wait_for_line(proc, lambda line: 'sims' in line and not line.startswith('sweep [.'))
        if terminal:
            os.killpg(proc.pid, signal.SIGINT)
        else:
            os.kill(proc.pid, signal.SIGINT)
    finally:
        stdout, stderr = finish(proc)
    assert proc.returncode == 130, stdout + stderr
    assert 'INTERRUPTED' in stdout and 'Traceback' not in stderr
    head, rows = read_csv(out / 'table.csv')
    assert len(rows) == 4000
    done = [r for r in rows if r[-2] == 'True']
    missing = [r for r in rows if r[-1] == 'not run (interrupted)']
    assert done and missing and len(done) + len(missing) == 4000
    summary = json.loads((out / 'sensitivity.json').read_text())
    assert summary['interrupted'] and summary['finished'] == len(done)
    assert not (out / 'sensitivity.png').exists()


@pytest.mark.slow   # Dask clusters as processes: not the quick loop
@pytest.mark.parametrize('phase', ['start', 'submit', 'gather', 'write'])
def test_sigint_in_every_phase_exits_130_with_the_finished_rows(tmp_path, phase):
    """The sweep waits in ``phase`` (engine.hold) until the SIGINT comes: cluster start,
    submission (one task submitted), gathering (one task's results in), writing (every run
    done). Exit 130 with every finished row written, whatever the machine's speed."""
    out = tmp_path / phase
    samples, chunk = ('16', '4') if phase == 'write' else ('4000', '4')
    proc = start_sweep('--method', 'lhs', '--samples', samples, *PARAMS, *SHORT, '--workers',
                       '2', '--chunk', chunk, '--no-progress', '--out', str(out), hold=phase)
    try:
        wait_for_line(proc, f'hold: {phase}')
        os.kill(proc.pid, signal.SIGINT)
    finally:
        stdout, stderr = finish(proc)
    assert proc.returncode == 130, stdout + stderr
    assert 'INTERRUPTED' in stdout and 'Traceback' not in stderr
    head, rows = read_csv(out / 'table.csv')
    table = pq.read_table(out / 'table.parquet').to_pydict()
    n = int(samples)
    assert len(rows) == n and table['run'] == list(range(n))
    done = [r for r in rows if r[-2] == 'True']
    missing = [r for r in rows if r[-1] == 'not run (interrupted)']
    assert len(done) + len(missing) == n
    if phase == 'start':
        assert not done
    elif phase == 'submit':
        assert len(done) <= 4  # one task of 4 was submitted
    elif phase == 'gather':
        assert 4 <= len(done) < n
    else:
        assert len(done) == n
    summary = json.loads((out / 'sensitivity.json').read_text())
    assert summary['interrupted'] and summary['finished'] == len(done)
    assert not (out / 'sensitivity.png').exists() and not (out / 'scatter.png').exists()
    assert (out / 'journal.jsonl').exists() and (out / 'run.json').exists()


@pytest.mark.slow   # Dask clusters as processes: not the quick loop
def test_a_killed_sweep_resumes_to_the_same_table(one_and_two, tmp_path):
    """SIGKILL once the first results are in (nothing is written but the journal), then
    ``--resume``: the table equals the uninterrupted sweep's byte for byte; a second
    ``--resume`` runs nothing."""
    out1, _ = one_and_two[1]
    out = tmp_path / 'killed'
    proc = start_sweep('--method', 'lhs', '--samples', '24', *PARAMS, *SHORT, '--workers', '1',
                       '--chunk', '2', '--no-progress', '--out', str(out), hold='gather')
    try:
        wait_for_line(proc, 'hold: gather')
    finally:
        kill_tree(proc)
    assert not (out / 'table.csv').exists()
    r = run_sweep('--resume', str(out), '--workers', '2')
    assert r.returncode == 0, r.stdout + r.stderr
    assert (out / 'table.csv').read_bytes() == (out1 / 'table.csv').read_bytes()
    summary = json.loads((out / 'sensitivity.json').read_text())
    assert 2 <= summary['resumed'] < 24 and summary['finished'] == 24
    again = run_sweep('--resume', str(out))
    assert again.returncode == 0, again.stdout + again.stderr
    assert json.loads((out / 'sensitivity.json').read_text())['resumed'] == 24
    assert (out / 'table.csv').read_bytes() == (out1 / 'table.csv').read_bytes()
    bad = run_sweep('--resume', str(out), '--samples', '3')
    assert bad.returncode == 2 and '--resume' in bad.stderr and '--samples' in bad.stderr
    bad = run_sweep('--resume', str(tmp_path / 'nowhere'))
    assert bad.returncode == 2 and 'run.json' in bad.stderr
    fresh = run_sweep('--method', 'lhs', *PARAMS, '--out', str(out))
    assert fresh.returncode == 2 and f'--resume {out}' in fresh.stderr


@pytest.mark.slow   # Dask clusters as processes: not the quick loop
def test_a_running_scheduler_is_used_with_the_same_table(one_and_two, tmp_path):
    from distributed import LocalCluster
    out1, _ = one_and_two[1]
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host='127.0.0.1',
                      dashboard_address=None) as cluster:
        r = run_sweep('--method', 'lhs', '--samples', '24', *PARAMS, *SHORT, '--scheduler',
                      cluster.scheduler_address, '--out', str(tmp_path / 'remote'))
    assert r.returncode == 0, r.stdout + r.stderr
    assert (tmp_path / 'remote' / 'table.csv').read_bytes() == (out1 / 'table.csv').read_bytes()
    bad = run_sweep('--method', 'lhs', *PARAMS, '--scheduler', 'localhost:1',
                    '--out', str(tmp_path / 'bad'))
    assert bad.returncode == 2 and 'expected tcp://HOST:PORT' in bad.stderr
