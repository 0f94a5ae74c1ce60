# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Exit statuses that cannot be confused: verdict 0/1, bad input 2, node failure 3, bug 70.

Real processes: ``hydraulic-axis`` as installed, or its dispatcher in a fresh interpreter with
one of the package's own functions replaced by one that fails the way a bug does (nothing of
ROS or the file system is replaced); ``make run`` of the real Makefile.
"""

import datetime
import os
from pathlib import Path
import shutil
import subprocess
import sys
import threading

import pytest

from hydraulic_axis.errors import (EXIT_INTERNAL_ERROR, EXIT_NODE_FAILURE, EXIT_USAGE,
                                   EXIT_VERDICT)
from hydraulic_axis.outputs import new_run_dir

pytestmark = pytest.mark.compat   # make test-compat (with the quick modules)

ROOT = Path(__file__).resolve().parents[1]


def dispatch_with_bug(module, function, argv, cwd, env):
    """Run cli.main(argv) where module.function raises ZeroDivisionError (a bug)."""
    code = ('import sys, importlib, hydraulic_axis.commands.dispatch as cli\n'
            f'm = importlib.import_module({module!r})\n'
            'def broken(*args, **kwargs):\n'
            '    return 1 / 0\n'
            f'setattr(m, {function!r}, broken)\n'
            f'sys.exit(cli.main({argv!r}))\n')
    return subprocess.run([sys.executable, '-c', code], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=120, stdin=subprocess.DEVNULL)


def test_statuses_are_distinct():
    statuses = {0, EXIT_VERDICT, EXIT_USAGE, EXIT_NODE_FAILURE, EXIT_INTERNAL_ERROR}
    assert len(statuses) == 5 and EXIT_INTERNAL_ERROR not in (0, 1, 2, 3)


def test_an_internal_error_exits_70_with_the_traceback_in_the_ros_log_dir(tmp_path):
    env = dict(os.environ, ROS_LOG_DIR=str(tmp_path / 'log'))
    result = dispatch_with_bug('hydraulic_axis.commands.simulate', 'run',
                               ['simulate', '--out', str(tmp_path / 'out')], tmp_path, env)
    assert result.returncode == EXIT_INTERNAL_ERROR, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert 'internal error' in lines[0] and 'ZeroDivisionError' in lines[0]
    assert 'Traceback' not in result.stderr
    logs = list((tmp_path / 'log').glob('hydraulic-axis-simulate-error-*.log'))
    assert len(logs) == 1 and str(logs[0]) in lines[0]
    text = logs[0].read_text()
    assert 'Traceback (most recent call last)' in text and 'ZeroDivisionError' in text
    assert 'in broken' in text and text.startswith('hydraulic-axis simulate --out ')


def test_a_crash_in_run_is_logged_in_the_run_directory_not_called_a_verdict(tmp_path):
    """The nodes' part of run fails with a bug: status 70 and the traceback in out/logs."""
    out = tmp_path / 'out'
    env = dict(os.environ, ROS_LOG_DIR=str(tmp_path / 'rolog'))
    result = dispatch_with_bug('hydraulic_axis.commands.run', '_run_nodes',
                               ['run', '--clock', 'simulated', '--out', str(out)], tmp_path, env)
    assert result.returncode == EXIT_INTERNAL_ERROR, result.stdout + result.stderr
    logs = list((out / 'logs').glob('hydraulic-axis-run-error-*.log'))
    assert len(logs) == 1, result.stderr
    assert str(logs[0]) in result.stderr
    assert 'ZeroDivisionError' in logs[0].read_text()
    assert not (tmp_path / 'rolog').exists()


def test_runs_in_the_same_second_get_distinct_directories(tmp_path):
    now = datetime.datetime(2026, 1, 2, 3, 4, 5, tzinfo=datetime.timezone.utc)
    made = [new_run_dir(tmp_path / 'runs', now) for _ in range(3)]
    assert [p.name for p in made] == ['20260102T030405Z', '20260102T030405Z-2',
                                      '20260102T030405Z-3']
    assert all(p.is_dir() for p in made)


def test_concurrent_runs_in_the_same_second_never_share_a_directory(tmp_path):
    now = datetime.datetime(2026, 1, 2, 3, 4, 5, tzinfo=datetime.timezone.utc)
    got = []
    barrier = threading.Barrier(8)

    def claim():
        barrier.wait()
        got.append(new_run_dir(tmp_path / 'runs', now))

    threads = [threading.Thread(target=claim) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(set(got)) == 8


def test_two_runs_without_out_in_one_second_both_start(tmp_path):
    """Two ``run`` processes at once, stopped by a bug once each has its directory."""
    procs = [subprocess.Popen(
        [sys.executable, '-c',
         'import sys, hydraulic_axis.commands.dispatch as cli, hydraulic_axis.commands.run as e\n'
         'def broken(*args):\n'
         '    raise RuntimeError("stop here")\n'
         'e._run_nodes = broken\n'
         'sys.exit(cli.main(["run", "--clock", "simulated"]))\n'],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        stdin=subprocess.DEVNULL) for _ in range(2)]
    results = [p.communicate(timeout=120) + (p.returncode,) for p in procs]
    dirs = sorted(p.name for p in (tmp_path / 'runs').iterdir() if p.name != 'latest')
    assert len(dirs) == 2, (dirs, results)
    for stdout, stderr, code in results:
        assert code == EXIT_INTERNAL_ERROR and 'RuntimeError: stop here' in stderr, stderr
    assert (tmp_path / 'runs' / 'latest').is_symlink()


@pytest.fixture
def fake_venv(tmp_path):
    """A venv whose hydraulic-axis exits with $STATUS, for the Makefile's run target."""
    venv = tmp_path / 'venv'
    (venv / 'bin').mkdir(parents=True)
    script = venv / 'bin' / 'hydraulic-axis'
    script.write_text('#!/bin/sh\nexit "$STATUS"\n')
    script.chmod(0o755)
    (venv / '.installed').touch()
    return venv


@pytest.mark.parametrize('status, make_fails, message', [
    (0, False, 'make run: done; every feature'),
    (1, False, 'make run: done; some features'),
    (2, True, 'FAILED: bad input'),
    (3, True, 'FAILED: a node failed'),
    (EXIT_INTERNAL_ERROR, True, 'exited with status 70'),
])
def test_make_run_fails_on_anything_but_a_verdict(fake_venv, status, make_fails, message):
    if shutil.which('make') is None:
        pytest.skip('make not installed')
    env = dict(os.environ, STATUS=str(status))
    result = subprocess.run(['make', '-s', '-C', str(ROOT), 'run', f'VENV={fake_venv}'],
                            env=env, capture_output=True, text=True, timeout=60)
    assert (result.returncode != 0) == make_fails, result.stdout + result.stderr
    assert message in result.stdout + result.stderr
