# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The sweep engine on an external Dask cluster beside the LocalCluster, and its failure times.

Beside bench_fit.py's local figures: a ``dask scheduler`` process and 2 ``dask worker``
processes (no nanny, one thread each) started here on loopback ports, as a cluster you already
run would be, and N = 1000 Latin-hypercube simulations of the paper's 3 s experiment
(paper_simulation, features extracted, chunks of 8 per task) through ``Engine(scheduler=...)``,
exactly as ``hydraulic-axis sweep --scheduler`` runs them; then the same on a LocalCluster of 2
workers in the same run (same load). Timed apart: the external cluster's start (processes up,
workers registered), the client's connection (probe, connect, worker plugin: the kernel load),
the first 2 tasks (warm-up), the N simulations. Then the command line's failure times:
``hydraulic-axis sweep --scheduler`` on an address where something other than Dask listens (a
TCP server that says nothing, an HTTP server) until its exit 2, and SIGINT to a running sweep
until its exit 130 and until its table is on disk. Quick mode (``BENCH_QUICK=1``): 64
simulations. Writes bench/results/cluster.json.
"""

import http.server
import json
import os
from pathlib import Path
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

from benchutil import write_results

QUICK = os.environ.get('BENCH_QUICK') == '1'
N_SIMS = 64 if QUICK else 1000
BIN = Path(sys.executable).parent


def start_cluster(tmp, workers=2):
    t0 = time.perf_counter()
    sched_file = tmp / 'scheduler.json'
    procs = [subprocess.Popen([str(BIN / 'dask'), 'scheduler', '--host', '127.0.0.1', '--port',
                               '0', '--no-dashboard', '--scheduler-file', str(sched_file)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    while not (sched_file.exists() and sched_file.stat().st_size):
        time.sleep(0.05)
    time.sleep(0.1)
    address = json.loads(sched_file.read_text())['address']
    for i in range(workers):
        procs.append(subprocess.Popen([str(BIN / 'dask'), 'worker', address, '--nthreads', '1',
                                       '--no-nanny', '--no-dashboard', '--host', '127.0.0.1',
                                       '--name', f'w{i + 1}'],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    from distributed import Client
    with Client(address, timeout=60) as client:
        client.wait_for_workers(workers, timeout=300)
    return address, procs, time.perf_counter() - t0


def stop(procs):
    for p in procs:
        if p.poll() is None:
            p.kill()
            p.wait()


def run_sims(scheduler=None, workers=None):
    from hydraulic_axis.fit.engine import Engine
    from hydraulic_axis.fit.problem import make_experiment, make_parameter
    from hydraulic_axis.fit.sweep import design, run_design

    exp = make_experiment('bench', preset='paper_simulation')
    params = [make_parameter('friction.coulomb', 200.0, 0.0, 800.0, base=exp.base_flat),
              make_parameter('friction.viscous', 220.0, 0.0, 2000.0, base=exp.base_flat)]
    names = [p.name for p in params]
    points, _ = design('lhs', params, samples=N_SIMS, seed=1)
    t0 = time.perf_counter()
    with Engine(scheduler=scheduler, workers=workers, progress=False) as engine:
        t1 = time.perf_counter()
        n = engine.worker_count
        run_design(engine, exp, names, points[:2 * n], chunk=1)
        t2 = time.perf_counter()
        out = run_design(engine, exp, names, points, chunk=8)
        t3 = time.perf_counter()
    assert out.done == N_SIMS and all(r[1] for r in out)
    return {'scheduler': 'external' if scheduler else 'LocalCluster', 'workers': n,
            'simulations': N_SIMS, 'wall_s': t3 - t2, 'sims_per_s': N_SIMS / (t3 - t2),
            'start_or_connect_s': t1 - t0, 'first_tasks_s': t2 - t1}


class Silent:
    def __init__(self):
        self.sock = socket.socket()
        self.sock.bind(('127.0.0.1', 0))
        self.sock.listen(4)
        self.port = self.sock.getsockname()[1]
        self.conns = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self):
        while True:
            try:
                self.conns.append(self.sock.accept()[0])
            except OSError:
                return

    def close(self):
        self.sock.close()


class Http:
    def __init__(self):
        self.httpd = http.server.ThreadingHTTPServer(('127.0.0.1', 0),
                                                     http.server.BaseHTTPRequestHandler)
        self.port = self.httpd.server_address[1]
        threading.Thread(target=self.httpd.serve_forever, daemon=True).start()

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


def cli(*args, env=None):
    return [str(BIN / 'hydraulic-axis'), 'sweep', '--method', 'lhs', '--param',
            'friction.coulomb=200:0:800', '--no-progress', *args]


def bad_address_times(tmp):
    out = {}
    for name, cls in (('silent_tcp_server', Silent), ('http_server', Http)):
        server = cls()
        t0 = time.perf_counter()
        r = subprocess.run(cli('--scheduler', f'tcp://127.0.0.1:{server.port}', '--out',
                               str(tmp / name)), capture_output=True, text=True, timeout=900)
        out[name] = {'exit': r.returncode, 'wall_s': time.perf_counter() - t0,
                     'stderr': r.stderr.strip()}
        server.close()
    return out


def sigint_times(tmp):
    """SIGINT once the first task's results are in (engine.hold): until the table is written
    and until the exit (the LocalCluster closed)."""
    env = dict(os.environ, HYDRAULIC_AXIS_HOLD='gather')
    o = tmp / 'sigint'
    p = subprocess.Popen(cli('--samples', '4000', '--workers', '2', '--out', str(o)), env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    for line in p.stderr:
        if 'hold: gather' in line:
            break
    t = time.time()
    os.kill(p.pid, signal.SIGINT)
    p.communicate(timeout=900)
    end = time.time()
    return {'exit': p.returncode, 'to_exit_s': end - t,
            'to_table_written_s': (o / 'table.csv').stat().st_mtime - t}


def main():
    load_start = os.getloadavg()
    print(f'load average at start: {load_start}')
    with tempfile.TemporaryDirectory(prefix='bench_cluster_') as tmp:
        tmp = Path(tmp)
        address, procs, start_s = start_cluster(tmp)
        try:
            ext = run_sims(scheduler=address)
        finally:
            stop(procs)
        ext['cluster_start_s'] = start_s
        local = run_sims(workers=2)
        for r in (ext, local):
            print(f'{r["scheduler"]}, {r["workers"]} workers: {r["simulations"]} simulations in '
                  f'{r["wall_s"]:.2f} s = {r["sims_per_s"]:.1f} sims/s (start/connect '
                  f'{r["start_or_connect_s"]:.1f} s)')
        print(f'external cluster start (scheduler + 2 workers registered): {start_s:.1f} s')
        bad = bad_address_times(tmp)
        for name, r in bad.items():
            print(f'--scheduler on a {name}: exit {r["exit"]} after {r["wall_s"]:.1f} s')
        intr = sigint_times(tmp)
        print(f'SIGINT while gathering: table written after {intr["to_table_written_s"]:.1f} s, '
              f'exit {intr["exit"]} after {intr["to_exit_s"]:.1f} s')
    write_results('cluster', {'quick': QUICK, 'external': ext, 'local': local,
                              'external_over_local': ext['sims_per_s'] / local['sims_per_s'],
                              'bad_address': bad, 'sigint': intr,
                              'load_average_at_start': load_start})
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
