# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Bad and damaged input to the offline ``hydraulic-axis`` commands (issue 29): the real
executable on real files, one line naming what is wrong and where, the documented status.
"""

import json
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


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    """A real bag of ``hydraulic-axis simulate``'s trace (the project's writer), a copy cut to
    half its size (``truncate -s 50%``), and the same in another namespace."""
    from hydraulic_axis.compare.bag_loader import write_bag
    from hydraulic_axis.compare.loaders import load_trace
    tmp = tmp_path_factory.mktemp('bags')
    r = cli('simulate', '--out', tmp / 'sim')
    assert r.returncode == 0, r.stderr
    trace = load_trace(tmp / 'sim' / 'trace.csv')
    full = write_bag(trace, tmp / 'full')
    cut = tmp / 'cut'
    shutil.copytree(full, cut)
    (mcap,) = cut.glob('*.mcap')
    os.truncate(mcap, mcap.stat().st_size // 2)
    other = write_bag(trace, tmp / 'left', namespace='/left')
    return {'tmp': tmp, 'csv': tmp / 'sim' / 'trace.csv', 'full': full, 'cut': cut,
            'mcap': mcap, 'left': other}


def test_compare_on_a_truncated_bag_says_so_and_passes_no_verdict(bags):
    """Point 4 / What to build 2: stderr names the damage, exit 2, the report is marked."""
    whole = cli('compare', bags['full'])
    assert whole.returncode in (0, 1) and 'truncated' not in whole.stderr, whole.stderr
    out = bags['tmp'] / 'cmp_cut'
    for args in (('compare', bags['cut'], '--out', out),
                 ('compare', bags['mcap']),
                 ('compare', bags['csv'], '--measurement', bags['cut'])):
        proc = cli(*args)
        assert proc.returncode == 2, (args, proc.stdout, proc.stderr)
        first = proc.stderr.splitlines()[0]
        assert first.startswith('hydraulic-axis compare: error: ') and 'truncated' in first
        assert 'no verdict' in first and 'hydraulic-axis reindex' in first, first
        assert 'Traceback' not in proc.stderr
        assert 'NO VERDICT, damaged input' in proc.stdout, proc.stdout
    report = json.loads((out / 'report.json').read_text())
    assert report['damaged_input'] and 'truncated' in report['damaged_input'][0]
    assert 'NO VERDICT' in (out / 'report.md').read_text()
    # cut to its first kilobytes: nothing to compare, the error says why
    tiny = bags['tmp'] / 'tiny.mcap'
    tiny.write_bytes(bags['full'].joinpath(bags['mcap'].name).read_bytes()[:3000])
    proc = cli('compare', tiny)
    assert proc.returncode == 2 and 'truncated or unfinished' in one_error_line(proc, 'compare')


def test_info_replay_and_fit_on_a_truncated_bag(bags):
    """What to build 2: info and replay say so on stderr and do what they can (exit 0); fit
    refuses the measurement before anything runs (exit 2)."""
    info = cli('info', bags['cut'])
    assert info.returncode == 0 and 'UNFINISHED' in info.stdout, info.stderr
    (line,) = info.stderr.strip().splitlines()
    assert line.startswith('hydraulic-axis info: warning: ') and 'UNFINISHED' in line
    assert 'hydraulic-axis reindex' in line
    whole = cli('info', bags['full'])
    assert whole.returncode == 0 and whole.stderr == '', whole.stderr
    piped = closed_stdout('info', bags['cut'])
    assert piped.returncode == 0 and 'internal error' not in piped.stderr, piped.stderr

    from hydraulic_axis.testing import isolated_domain
    with isolated_domain() as env:
        replay = subprocess.run([executable('hydraulic-axis'), 'replay', str(bags['cut']),
                                 '--rate', '50', '--wait-subscribers', '0', '--topics',
                                 '/hydraulic_axis/pressure_a'], capture_output=True, text=True,
                                timeout=120, env=env)
    assert replay.returncode == 0, replay.stdout + replay.stderr
    assert replay.stderr.startswith('hydraulic-axis replay: warning: ')
    assert 'UNFINISHED' in replay.stderr.splitlines()[0]
    assert 'replayed' in replay.stdout

    out = bags['tmp'] / 'fit_cut'
    fit = cli('fit', '--measurement', bags['cut'], '--param', 'friction.coulomb',
              '--no-progress', '--out', out)
    assert fit.returncode == 2, fit.stdout + fit.stderr
    line = one_error_line(fit, 'fit')
    assert 'truncated or unfinished' in line and 'not fitted' in line
    assert not out.exists()


def merged_bag(sources, target):
    """One bag holding every message of ``sources`` (the project's reader and writer)."""
    from hydraulic_axis.bag import BagWriter, open_bag
    with BagWriter(target) as writer:
        for source in sources:
            bag = open_bag(source)
            for info in bag.topics.values():
                writer.add_topic(info.name, info.type)
            for m in bag.messages():
                writer.write(m.topic, m.data, m.log_time, m.publish_time)
    return target


def test_compare_finds_the_one_namespace_of_a_bag_and_says_which(bags):
    """Point 9: a bag recorded in another namespace (two_axes' bags) needs no --signal."""
    default = cli('compare', bags['full'], '--json')
    assert default.returncode in (0, 1) and default.stderr == '', default.stderr
    other = cli('compare', bags['left'], '--json')
    assert other.returncode == default.returncode, other.stderr
    (line,) = other.stderr.strip().splitlines()
    assert line == (f'hydraulic-axis compare: note: {bags["left"]} holds the plant topics in '
                    f'/left (not /hydraulic_axis): read them there'), line
    assert json.loads(other.stdout)['features'] == json.loads(default.stdout)['features']
    # as the measurement, too
    meas = cli('compare', bags['csv'], '--measurement', bags['left'])
    assert meas.returncode in (0, 1) and '/left' in meas.stderr, meas.stderr
    # a namespace given that the bag does not have: one line naming it
    wrong = cli('compare', bags['left'], '--namespace', 'right')
    assert wrong.returncode == 2
    assert '/right/pressure_a' in one_error_line(wrong, 'compare')


def test_a_bag_with_several_namespaces_is_an_error_listing_them(bags):
    both = merged_bag([bags['full'], bags['left']], bags['tmp'] / 'both')
    proc = cli('compare', both)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    line = one_error_line(proc, 'compare')
    assert '2 namespaces: /hydraulic_axis, /left' in line and '--namespace' in line, line
    meas = cli('compare', bags['csv'], '--measurement', both)
    assert meas.returncode == 2 and '--measurement-namespace' in one_error_line(meas, 'compare')
    chosen = cli('compare', both, '--namespace', '/left', '--json')
    assert chosen.returncode in (0, 1) and chosen.stderr == '', chosen.stderr
    explicit = cli('compare', both, '--signal', 'p_a=/left/pressure_a',
                   '--signal', 'p_b=/left/pressure_b')
    assert explicit.returncode in (0, 1), explicit.stderr


def test_compare_options_naming_nothing_are_refused_before_anything_runs(bags):
    """What to build 1: --preset, --signal, --namespace that name nothing: one line, exit 2
    (they were ignored: a verdict on the default labels / topics, exit 1)."""
    out = bags['tmp'] / 'not_written'
    for args, expected in (
            (('--preset', 'nope'), "--preset 'nope': unknown preset (known: lab_rig, "
                                   'lab_rig_proportional, paper_simulation)'),
            (('--preset', 'ros2_controllers'), 'unknown preset'),
            (('--signal', 'p_a=/rig/pa'), f'--signal: {bags["csv"]} is not a bag'),
            (('--namespace', '/left'), f'--namespace: {bags["csv"]} is not a bag'),
            (('--measurement-signal', 'p_a=/rig/pa'),
             '--measurement-signal: the default features file is not a bag')):
        proc = cli('compare', bags['csv'], *args, '--out', out)
        assert proc.returncode == 2, (args, proc.stdout, proc.stderr)
        assert expected in one_error_line(proc, 'compare'), (args, proc.stderr)
        assert proc.stdout == '' and not out.exists()
    proc = cli('compare', bags['full'], '--signal', 'zz=/rig/pa')
    assert proc.returncode == 2 and "'zz': unknown channel" in one_error_line(proc, 'compare')


@pytest.mark.parametrize('command, args', [
    ('fit', ['--param', 'friction.coulomb']),
    ('sweep', ['--param', 'friction.coulomb=200:0:800'])])
def test_fit_and_sweep_name_the_unknown_preset_and_where(command, args, tmp_path):
    proc = cli(command, '--preset', 'nope', *args, '--no-progress', '--out', tmp_path / 'out')
    assert proc.returncode == 2, proc.stdout + proc.stderr
    line = one_error_line(proc, command)
    assert "command line: preset: unknown preset 'nope' (available: lab_rig, " in line, line
    assert 'ros2_controllers' not in line and not (tmp_path / 'out').exists()
