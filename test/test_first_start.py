# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The first start of a node: what it says, SIGINT / SIGTERM at any moment, "plant ready" hot.

Real processes of the package's executables (hydraulic_axis.ros.startup). A cold numba cache is
made with a fresh ``NUMBA_CACHE_DIR`` (numba then caches there only, so the plant compiles its
kernels as on the first start of an install whose build did not compile them, ~40 s on 2 cores).
The times these take are measured in bench/bench_first_start.py, not asserted here: the bounds
below only tell an interrupted start (well under a second of work) from one that ran on to its end
(tens of seconds).
"""

import json
import os
import signal
import time

import pytest

from hydraulic_axis.testing import isolated_domain, NodeProcess, wait_for

COMPILING = 'compiling the model kernels'
LOADING = 'loading the model kernels'
ENDED = 10.0   # [s] an interrupted start-up ends long before this; a compile takes ~40 s
SIGTERM_BIT = 1 << (signal.SIGTERM - 1)


def handlers_installed(proc):
    """True once the process catches SIGTERM (hydraulic_axis.ros.startup's handlers are in)."""
    try:
        with open(f'/proc/{proc.pid}/status') as f:
            fields = dict(line.split(':', 1) for line in f if ':' in line)
    except OSError:
        return False
    return bool(int(fields.get('SigCgt', '0').strip(), 16) & SIGTERM_BIT)


@pytest.fixture
def cold(tmp_path):
    """An environment whose numba cache is empty (a fresh NUMBA_CACHE_DIR)."""
    with isolated_domain() as env:
        env = dict(env, NUMBA_CACHE_DIR=str(tmp_path / 'numba_cache'))
        yield env


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_compiling_ends_the_plant_with_status_0(cold, tmp_path, sig):
    with NodeProcess('plant_node', env=cold, log_dir=tmp_path,
                     ros_args=['-r', '__ns:=/first_start']) as plant:
        wait_for(lambda: COMPILING in plant.output(), 60, what='the compiling message')
        time.sleep(0.5)   # into the compilation
        plant.process.send_signal(sig)
        status = plant.wait_exit(ENDED)
        log = plant.output()
    assert status == 0, log
    lines = log.splitlines()
    assert lines[0].endswith(f'[first_start.plant]: {LOADING}'), log
    assert COMPILING in lines[1] and 'first start' in lines[1], log
    assert f'{sig.name} while compiling the model kernels: exiting with status 0' in log
    assert 'Traceback' not in log and 'plant ready' not in log


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize('executable', ['plant_node', 'valve_command_node', 'recorder_node',
                                        'plant_with_recorder', 'position_controller_node'])
def test_a_signal_during_the_imports_ends_a_node_with_status_0(tmp_path, executable, sig):
    """As soon as the start-up handlers are in (before rclpy or numba is imported)."""
    with isolated_domain() as env:
        proc = NodeProcess(executable, env=env, log_dir=tmp_path,
                           ros_args=['-p', f'output:={tmp_path / "bag"}']
                           if 'recorder' in executable else [])
        try:
            wait_for(lambda: handlers_installed(proc) or not proc.alive(), 30,
                     interval=0.001, what='the start-up signal handlers')
            proc.process.send_signal(sig)
            status = proc.wait_exit(ENDED)
        finally:
            proc.stop()
        log = proc.output()
    assert status == 0, log
    assert 'Traceback' not in log and 'KeyboardInterrupt' not in log, log
    assert f'{sig.name} while ' in log and 'exiting with status 0' in log, log
    assert not (tmp_path / 'bag').exists()


def test_the_cold_plant_says_what_it_does_and_is_hot_when_ready(cold, tmp_path):
    """Cold cache: the messages, then "plant ready" with the kernels in: none is compiled or
    loaded after it (jit_after_ready), and the first second's lateness is reported."""
    stats = tmp_path / 'stats.json'
    with NodeProcess('plant_node', env=cold, log_dir=tmp_path, ros_args=[
            '-r', '__ns:=/first_start', '-p', 'stop_after:=1.5',
            '-p', f'stats_file:={stats}']) as plant:
        assert plant.wait(timeout=300) == 0, plant.output()
        log = plant.output()
    # (the threads' scheduling lines, doc/ros.md "Real time and overload", aside)
    aside = ('stepping thread:', 'executor thread:', 'middleware threads:')
    lines = [line for line in log.splitlines() if not any(what in line for what in aside)]
    assert lines[0].endswith(LOADING) and COMPILING in lines[1], log
    assert 'model kernels compiled in' in lines[2] and 'plant ready' in lines[3], log
    s = json.loads(stats.read_text())
    assert s['jit_after_ready'] == 0, s
    assert s['steps'] == 1501 and isinstance(s['first_second_late_steps'], int), s
    assert 0 <= s['first_second_late_steps'] <= 1000
    assert s['first_second_lateness_max_us'] <= s['lateness_max_us']
    assert 'first second after ready: lateness max' in log
    (tmp_path / 'again').mkdir()
    again = NodeProcess('plant_node', env=cold, log_dir=tmp_path / 'again', ros_args=[
        '-r', '__ns:=/first_start', '-p', 'stop_after:=0.2'])
    assert again.wait(timeout=120) == 0, again.output()
    second = again.output()
    assert LOADING in second and COMPILING not in second, second   # cached by the first
    assert os.listdir(cold['NUMBA_CACHE_DIR'])
