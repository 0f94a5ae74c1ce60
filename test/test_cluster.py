# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``sweep`` and ``fit`` on a Dask cluster of separate processes: a ``dask scheduler`` and
``dask worker`` processes started here (by PID, on loopback ports, killed by PID).

A lost worker's tasks run on the other; with no worker left the run stops with one line and
exit 3, the finished rows written, and ``--resume`` completes it to the table of an
uninterrupted run; a fit killed (SIGKILL) and resumed ends where the uninterrupted fit ends;
an address where something other than a Dask scheduler listens is one line and exit 2.
The tests synchronise on files (the scheduler file, the journal), not on time.
"""

import csv
import http.server
import json
import os
import signal
import socket
import subprocess
import threading
import time

import pytest

from hydraulic_axis.fit.engine import Journal
from hydraulic_axis.testing import executable

pytestmark = pytest.mark.compat   # make test-compat (with the quick modules)

SHORT = ['--program', 'start_delay=0.05', '--program', 'on_time=0.3', '--duration', '0.4']
PARAMS = ['--param', 'friction.coulomb=200:0:800', '--param', 'valve.cv_bt=2e-7:1e-7:4e-7']
SWEEP = ['--method', 'lhs', '--samples', '24', *PARAMS, *SHORT, '--chunk', '2',
         '--no-progress']
FIT = ['--features', 'p_b_motion_bar', '--param', 'valve.cv_bt=3e-7:1e-7:5e-7', '--no-progress']
WAIT = 180.0  # s: the longest a test waits for a process it started (a hang, not a timing)


def hydraulic_axis(*args, timeout=900):
    return subprocess.run([executable('hydraulic-axis'), *args], capture_output=True, text=True,
                          timeout=timeout)


def start(*args, log, env=None):
    with open(log, 'ab') as f:
        return subprocess.Popen(list(args), stdout=f, stderr=subprocess.STDOUT, env=env)


def wait_until(condition, what, procs=()):
    deadline = time.monotonic() + WAIT
    while not condition():
        for p in procs:
            assert p.poll() is None, f'{what}: process {p.args[:3]} ended with {p.returncode}'
        assert time.monotonic() < deadline, f'{what}: not within {WAIT:g} s'
        time.sleep(0.1)


class DaskCluster:
    """A ``dask scheduler`` process and ``dask worker`` processes (no nanny: a killed worker
    stays dead), each started and ended by its PID."""

    def __init__(self, tmp):
        tmp.mkdir(parents=True, exist_ok=True)
        self.tmp = tmp
        self.file = tmp / 'scheduler.json'
        self.scheduler = start(executable('dask'), 'scheduler', '--host', '127.0.0.1',
                               '--port', '0', '--no-dashboard', '--scheduler-file',
                               str(self.file), log=tmp / 'scheduler.log')
        self.workers = []
        wait_until(lambda: self.file.exists() and self.file.stat().st_size > 0,
                   'the scheduler file', [self.scheduler])
        wait_until(self._address_known, 'the scheduler address', [self.scheduler])

    def _address_known(self):
        try:
            self.address = json.loads(self.file.read_text())['address']
            return True
        except ValueError:
            return False

    def add_worker(self):
        name = f'w{len(self.workers) + 1}'
        proc = start(executable('dask'), 'worker', self.address, '--nthreads', '1',
                     '--no-nanny', '--no-dashboard', '--host', '127.0.0.1', '--name', name,
                     log=self.tmp / f'{name}.log')
        self.workers.append(proc)
        n = sum(p.poll() is None for p in self.workers)
        wait_until(lambda: self.worker_count() >= n, f'worker {name} registered',
                   [self.scheduler, proc])
        return proc

    def worker_count(self):
        from distributed import Client
        with Client(self.address, timeout=30) as client:
            return len(client.scheduler_info()['workers'])

    def stop(self):
        for proc in [*self.workers, self.scheduler]:
            if proc.poll() is None:
                proc.kill()
                proc.wait()

    def logs(self):
        return '\n'.join(p.read_text(errors='replace')[-2000:]
                         for p in sorted(self.tmp.glob('*.log')))


@pytest.fixture
def cluster(tmp_path):
    c = DaskCluster(tmp_path / 'dask')
    yield c
    c.stop()


@pytest.fixture(scope='module')
def reference(tmp_path_factory):
    """The sweep's table and the fit's result on a LocalCluster, uninterrupted."""
    tmp = tmp_path_factory.mktemp('reference')
    r = hydraulic_axis('sweep', *SWEEP, '--workers', '1', '--out', str(tmp / 'sweep'))
    assert r.returncode == 0, r.stdout + r.stderr
    f = hydraulic_axis('fit', *FIT, '--workers', '1', '--out', str(tmp / 'fit'))
    assert f.returncode == 0, f.stdout + f.stderr
    return {'table': (tmp / 'sweep' / 'table.csv').read_bytes(),
            'fit': json.loads((tmp / 'fit' / 'report.json').read_text())}


def records(path):
    """Finished simulations in a journal (read as --resume would, the file left as it is)."""
    return len(Journal.read(path))


def start_run(command, args, out):
    return subprocess.Popen([executable('hydraulic-axis'), command, *args, '--out', str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def rows_of(path):
    with open(path, newline='') as f:
        return list(csv.reader(f))[1:]


def test_a_lost_worker_s_tasks_run_on_the_other(cluster, reference, tmp_path):
    first = cluster.add_worker()
    cluster.add_worker()
    out = tmp_path / 'sweep'
    run = start_run('sweep', [*SWEEP, '--scheduler', cluster.address], out)
    try:
        wait_until(lambda: records(out / 'journal.jsonl') >= 2, 'the first results', [run])
        first.kill()
        first.wait()
        stdout, stderr = run.communicate(timeout=WAIT)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    assert run.returncode == 0, stdout + stderr + cluster.logs()
    assert (out / 'table.csv').read_bytes() == reference['table']
    assert 'Traceback' not in stderr


def test_no_worker_left_stops_with_one_line_and_resume_completes(cluster, reference, tmp_path):
    only = cluster.add_worker()
    out = tmp_path / 'sweep'
    run = start_run('sweep', [*SWEEP, '--scheduler', cluster.address, '--worker-timeout', '4'],
                    out)
    try:
        wait_until(lambda: records(out / 'journal.jsonl') >= 2, 'the first results', [run])
        only.kill()
        only.wait()
        stdout, stderr = run.communicate(timeout=WAIT)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    assert run.returncode == 3, stdout + stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and 'no Dask worker for 4 s' in lines[0], stderr
    assert f'--resume {out}' in lines[0] and 'Traceback' not in stderr
    rows = rows_of(out / 'table.csv')
    done = [r for r in rows if r[-2] == 'True']
    missing = [r for r in rows if r[-1] == 'not run (no Dask worker for 4 s)']
    assert len(rows) == 24 and len(done) >= 2 and missing
    assert len(done) + len(missing) == 24
    summary = json.loads((out / 'sensitivity.json').read_text())
    assert summary['lost'] == 'no Dask worker for 4 s' and summary['finished'] == len(done)
    cluster.add_worker()
    again = hydraulic_axis('sweep', '--resume', str(out), '--scheduler', cluster.address)
    assert again.returncode == 0, again.stdout + again.stderr
    assert (out / 'table.csv').read_bytes() == reference['table']
    assert json.loads((out / 'sensitivity.json').read_text())['resumed'] >= len(done)


def fit_held_in_gathering(cluster, out):
    """A ``fit`` on ``cluster`` that waits in its gathering phase (engine.hold); returns once
    it says so."""
    env = dict(os.environ, HYDRAULIC_AXIS_HOLD='gather')
    run = subprocess.Popen([executable('hydraulic-axis'), 'fit', *FIT, '--scheduler',
                            cluster.address, '--out', str(out)], env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        for line in run.stderr:
            if 'hold: gather' in line:
                break
    except BaseException:
        run.kill()
        run.wait()
        raise
    return run


def test_a_killed_fit_resumes_to_the_uninterrupted_result(cluster, reference, tmp_path):
    cluster.add_worker()
    out = tmp_path / 'fit'
    run = fit_held_in_gathering(cluster, out)
    run.kill()  # SIGKILL: nothing written but the journal
    run.wait()
    assert records(out / 'journal.jsonl') >= 1 and not (out / 'report.json').exists()
    again = hydraulic_axis('fit', '--resume', str(out), '--scheduler', cluster.address)
    assert again.returncode == 0, again.stdout + again.stderr
    report = json.loads((out / 'report.json').read_text())
    ref = reference['fit']
    assert [p['value'] for p in report['parameters']] == [p['value'] for p in ref['parameters']]
    assert report['cost'] == ref['cost'] and report['simulations'] == ref['simulations']
    assert [p['std_error'] for p in report['parameters']] == \
        [p['std_error'] for p in ref['parameters']]


def test_sigint_to_a_fit_on_a_cluster_writes_the_report_and_exits_130(cluster, tmp_path):
    cluster.add_worker()
    out = tmp_path / 'fit'
    run = fit_held_in_gathering(cluster, out)
    try:
        os.kill(run.pid, signal.SIGINT)
        stdout, stderr = run.communicate(timeout=WAIT)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    assert run.returncode == 130, stdout + stderr
    report = json.loads((out / 'report.json').read_text())
    assert report['interrupted'] and (out / 'fitted_params.yaml').exists()


class _Server:
    """Something other than Dask listening on a loopback port: ``silent`` accepts and says
    nothing; ``greets`` answers every connection with an HTTP 400 at once; ``http`` is
    Python's HTTP server (replies 400 to what is not HTTP, waits for a request first)."""

    def __init__(self, kind):
        self.kind = kind
        if kind == 'http':
            self.httpd = http.server.ThreadingHTTPServer(('127.0.0.1', 0),
                                                         http.server.BaseHTTPRequestHandler)
            self.port = self.httpd.server_address[1]
            self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        else:
            self.sock = socket.socket()
            self.sock.bind(('127.0.0.1', 0))
            self.sock.listen(8)
            self.port = self.sock.getsockname()[1]
            self.conns = []
            self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.conns.append(conn)
            if self.kind == 'greets':
                conn.sendall(b'HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n')

    def close(self):
        if self.kind == 'http':
            self.httpd.shutdown()
            self.httpd.server_close()
        else:
            self.sock.close()
            for c in self.conns:
                c.close()


def closed_port():
    s = socket.socket()
    s.bind(('127.0.0.1', 0))
    port = s.getsockname()[1]
    s.close()
    return port


SILENT = 'not a Dask scheduler (it sent no Dask handshake within 5 s)'


# both commands call the same probe (engine.check_scheduler): each meets every kind of answer,
# the two that make the probe wait its 5 s once each
@pytest.mark.parametrize('command, kind, message', [
    ('sweep', 'silent', SILENT), ('fit', 'http', SILENT),
    *[(command, 'greets', "not a Dask scheduler (it answered b'HTTP/1.1'")
      for command in ('sweep', 'fit')],
    *[(command, 'closed', 'cannot connect') for command in ('sweep', 'fit')],
])
def test_an_address_that_is_not_a_dask_scheduler_is_one_line_and_exit_2(
        tmp_path, kind, message, command):
    server = None if kind == 'closed' else _Server(kind)
    port = closed_port() if server is None else server.port
    try:
        args = SWEEP if command == 'sweep' else FIT
        r = hydraulic_axis(command, *args, '--scheduler', f'tcp://127.0.0.1:{port}',
                           '--out', str(tmp_path / 'o'), timeout=120)
    finally:
        if server is not None:
            server.close()
    assert r.returncode == 2, r.stdout + r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], r.stderr
    assert f'--scheduler tcp://127.0.0.1:{port}' in lines[0]


@pytest.mark.parametrize('phase', ['start', 'submit', 'write'])
def test_sigint_to_a_local_fit_in_each_phase_writes_the_report_and_exits_130(tmp_path, phase):
    """As test_sweep's phases, for ``fit`` on its LocalCluster: the fit waits in ``phase``
    (engine.hold) for the SIGINT; the report of the best point so far is written."""
    out = tmp_path / phase
    env = dict(os.environ, HYDRAULIC_AXIS_HOLD=phase)
    run = subprocess.Popen([executable('hydraulic-axis'), 'fit', *FIT, '--workers', '1',
                            '--out', str(out)], env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        for line in run.stderr:
            if f'hold: {phase}' in line:
                break
        os.kill(run.pid, signal.SIGINT)
        stdout, stderr = run.communicate(timeout=WAIT)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    assert run.returncode == 130, stdout + stderr
    report = json.loads((out / 'report.json').read_text())
    assert report['interrupted'] and (out / 'fitted_params.yaml').exists()
    assert 'Traceback' not in stderr
    if phase == 'start':
        assert report['simulations'] == 0


@pytest.mark.parametrize('value', ['0', '-1', 'inf', 'soon'])
def test_a_bad_worker_timeout_is_one_line_and_exit_2_before_anything_is_written(tmp_path, value):
    out = tmp_path / 'o'
    r = hydraulic_axis('sweep', *SWEEP, '--worker-timeout', value, '--out', str(out))
    assert r.returncode == 2, r.stdout + r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and '--worker-timeout' in lines[0] and repr(value) in lines[0], lines
    assert not out.exists()
