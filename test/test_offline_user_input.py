"""Bad and damaged input to the offline ``hydraulic-axis`` commands (issue 29): the real
executable on real files, one line naming what is wrong and where, the documented status.
"""

import os
from pathlib import Path
import re
import shutil
import subprocess

import pytest

from hydraulic_axis.testing import executable

REPO = Path(__file__).resolve().parents[1]


def cli(*args, cwd=None, timeout=300, **kwargs):
    return subprocess.run([executable('hydraulic-axis'), *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, cwd=cwd, **kwargs)


def one_error_line(proc, command):
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f'hydraulic-axis {command}: error: '), lines[0]
    assert 'Traceback' not in proc.stderr
    return lines[0]


@pytest.mark.parametrize('command', ['run', 'servo', 'simulate'])
def test_unknown_preset_lists_only_presets(command):
    """Point 6: ros2_controllers.yaml is a controller_manager file, not a model preset."""
    for name in ('nope', 'ros2_controllers'):
        proc = cli(command, '--preset', name)
        assert proc.returncode == 2, proc.stdout + proc.stderr
        line = one_error_line(proc, command)
        assert repr(name) in line
        listed = re.split(r'(?:known|available): ', line)[1].rstrip(')')
        assert [n.strip() for n in listed.split(',')] == [
            'lab_rig', 'lab_rig_proportional', 'paper_simulation'], line


def test_make_simulate_cites_only_files_of_the_repository(tmp_path):
    """Point 7: what ``make simulate`` prints cites the repo's own documents."""
    if shutil.which('make') is None:
        pytest.skip('make is not installed')
    out = tmp_path / 'simulate'
    proc = subprocess.run(['make', '--no-print-directory', '-C', str(REPO), 'simulate',
                           f'SIM_ARGS=--out {out}'], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    cited = re.findall(r'[\w./-]+\.md\b', proc.stdout)
    assert cited, proc.stdout
    for name in cited:
        assert (REPO / name).is_file(), f'{name} (cited by make simulate) is not in the repo'
    line = next(ln for ln in proc.stdout.splitlines() if ln.startswith('p_A during motion'))
    assert 'doc/model.md' in line
    assert 'force balance' in (REPO / 'doc' / 'model.md').read_text(encoding='utf-8')


def closed_stdout(*args, cwd=None):
    """Run with stdout a pipe whose reader has gone (``| head -1`` once head has exited)."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        proc = subprocess.run([executable('hydraulic-axis'), *map(str, args)],
                              stdout=write_end, stderr=subprocess.PIPE, text=True, timeout=300,
                              cwd=cwd)
    finally:
        os.close(write_end)
    return proc


def test_a_closed_stdout_pipe_is_not_an_internal_error(tmp_path):
    """What to build 1: ``hydraulic-axis info BAG | head -1`` and the like."""
    r = cli('simulate', '--out', tmp_path / 'sim')
    assert r.returncode == 0, r.stderr
    trace = tmp_path / 'sim' / 'trace.csv'
    for args, status in ((('compare', trace), 1), (('compare', trace, '--json'), 1),
                         (('--help',), 0), (('simulate', '--duration', '0.2', '--out',
                                             tmp_path / 'again'), 0)):
        proc = closed_stdout(*args)
        assert proc.returncode == status, (args, proc.stderr)
        assert 'internal error' not in proc.stderr and 'Traceback' not in proc.stderr, (
            args, proc.stderr)
        assert 'Broken pipe' not in proc.stderr, (args, proc.stderr)
