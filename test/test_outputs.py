# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``simulate --out`` and ``compare --out``: no file lost, none of the user's overwritten.

Real processes and real files; the interruption case drives OwnedOutputs itself with a writer
that fails half-way, as a full disk would.
"""

import json
from pathlib import Path
import subprocess

import pytest

from hydraulic_axis.errors import UserError
from hydraulic_axis.outputs import MANIFEST, OwnedOutputs
from hydraulic_axis.testing import executable

pytestmark = pytest.mark.compat   # make test-compat (with the quick modules)


def cli(*args):
    return subprocess.run([executable('hydraulic-axis'), *map(str, args)], capture_output=True,
                          text=True, timeout=180, stdin=subprocess.DEVNULL)


def assert_refused(result, path):
    assert result.returncode == 2, result.stdout + result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and 'not overwritten' in lines[0], lines
    assert 'Traceback' not in result.stderr


@pytest.fixture(scope='module')
def simulated(tmp_path_factory):
    out = tmp_path_factory.mktemp('sim') / 'out'
    result = cli('simulate', '--duration', '3', '--out', out)
    assert result.returncode == 0, result.stderr
    return out


def test_simulate_replaces_its_own_files(simulated, tmp_path):
    out = tmp_path / 'out'
    first = cli('simulate', '--duration', '0.5', '--out', out)
    assert first.returncode == 0, first.stderr
    old = (out / 'trace.csv').read_text()
    second = cli('simulate', '--duration', '0.3', '--out', out)
    assert second.returncode == 0, second.stderr
    new = (out / 'trace.csv').read_text()
    assert len(old.splitlines()) == 502 and len(new.splitlines()) == 302
    files = json.loads((out / MANIFEST).read_text())['files']
    assert set(files) == {'trace.csv', 'simulation.png'}
    assert all(len(digests) == 1 for digests in files.values())
    assert sorted(p.name for p in out.iterdir()) == sorted([MANIFEST, 'simulation.png',
                                                            'trace.csv'])


def test_simulate_refuses_a_file_it_did_not_write(tmp_path):
    out = tmp_path / 'out'
    out.mkdir()
    mine = out / 'trace.csv'
    mine.write_text('my measurement, not a simulation\n')
    result = cli('simulate', '--duration', '0.2', '--out', out)
    assert_refused(result, mine)
    assert mine.read_text() == 'my measurement, not a simulation\n'
    assert not (out / 'simulation.png').exists() and not (out / MANIFEST).exists()


def test_simulate_refuses_its_own_file_once_edited(tmp_path):
    out = tmp_path / 'out'
    assert cli('simulate', '--duration', '0.2', '--out', out).returncode == 0
    edited = (out / 'trace.csv').read_text() + '# my note\n'
    (out / 'trace.csv').write_text(edited)
    before = (out / 'simulation.png').read_bytes()
    assert_refused(cli('simulate', '--duration', '0.2', '--out', out), out / 'trace.csv')
    assert (out / 'trace.csv').read_text() == edited
    assert (out / 'simulation.png').read_bytes() == before


def test_compare_replaces_its_own_reports_and_refuses_others(simulated, tmp_path):
    out = tmp_path / 'cmp'
    trace = simulated / 'trace.csv'
    first = cli('compare', trace, '--out', out)
    assert first.returncode in (0, 1), first.stderr
    second = cli('compare', trace, '--out', out)
    assert second.returncode == first.returncode, second.stderr
    assert json.loads((out / 'report.json').read_text())['pass'] == (first.returncode == 0)
    (out / 'report.md').write_text('my notes on the comparison\n')
    json_before = (out / 'report.json').read_bytes()
    assert_refused(cli('compare', trace, '--out', out), out / 'report.md')
    assert (out / 'report.md').read_text() == 'my notes on the comparison\n'
    assert (out / 'report.json').read_bytes() == json_before


def test_compare_plot_refuses_a_foreign_file(simulated, tmp_path):
    figure = tmp_path / 'figure.png'
    figure.write_bytes(b'not mine to replace')
    result = cli('compare', simulated / 'trace.csv', '--plot', figure)
    assert_refused(result, figure)
    assert figure.read_bytes() == b'not mine to replace'


def test_an_interrupted_write_keeps_the_old_files_and_leaves_no_temporaries(tmp_path):
    outputs = OwnedOutputs(tmp_path, 'simulate')
    outputs.write({'a.csv': lambda p: Path(p).write_text('old a'),
                   'b.png': lambda p: Path(p).write_text('old b')})

    def full_disk(path):
        Path(path).write_text('half of the new')
        raise OSError(28, 'No space left on device')

    with pytest.raises(OSError):
        outputs.write({'a.csv': lambda p: Path(p).write_text('new a'), 'b.png': full_disk})
    assert (tmp_path / 'a.csv').read_text() == 'old a'  # nothing replaced before all are done
    assert (tmp_path / 'b.png').read_text() == 'old b'
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([MANIFEST, 'a.csv', 'b.png'])
    outputs.write({'a.csv': lambda p: Path(p).write_text('new a'),
                   'b.png': lambda p: Path(p).write_text('new b')})
    assert (tmp_path / 'b.png').read_text() == 'new b'


def test_a_corrupt_manifest_is_refused_not_trusted(tmp_path):
    (tmp_path / 'a.csv').write_text('mine')
    (tmp_path / MANIFEST).write_text('{"files": "everything"}')
    with pytest.raises(UserError, match='not a manifest'):
        OwnedOutputs(tmp_path, 'simulate').write({'a.csv': lambda p: Path(p).write_text('x')})
    assert (tmp_path / 'a.csv').read_text() == 'mine'


def test_the_png_check_decodes_and_refuses_blank_or_broken_figures(tmp_path):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    from helpers import check_png_figure

    fig, ax = plt.subplots(figsize=(4, 3))
    ax.plot([0, 1, 2], [0, 1, 0])
    fig.savefig(tmp_path / 'drawn.png', dpi=50)
    fig.clf()
    fig.savefig(tmp_path / 'blank.png', dpi=50)
    plt.close(fig)
    assert check_png_figure(tmp_path / 'drawn.png', size=(150, 200)) == (150, 200)
    with pytest.raises(AssertionError):
        check_png_figure(tmp_path / 'drawn.png', size=(151, 200))
    with pytest.raises(AssertionError):
        check_png_figure(tmp_path / 'blank.png')
    data = (tmp_path / 'drawn.png').read_bytes()
    (tmp_path / 'cut.png').write_bytes(data[:len(data) // 2])
    with pytest.raises(Exception):
        check_png_figure(tmp_path / 'cut.png')
