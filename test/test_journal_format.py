# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The journal of ``fit`` / ``sweep`` is data that cannot carry code (issue 29, point 12).

The real ``hydraulic-axis sweep`` writes ``journal.jsonl`` (JSON lines); ``--resume`` reads it
back to the same table byte for byte; a ``journal.pkl`` of earlier versions is refused with one
line and exit 2, and never unpickled (its payload would create a file).
"""

import json
import pickle
import struct
import subprocess

import numpy as np

from hydraulic_axis.fit.engine import from_json_value, Journal, to_json_value
from hydraulic_axis.testing import executable

SHORT = ['--program', 'start_delay=0.05', '--program', 'on_time=0.3', '--duration', '0.4']
PARAMS = ['--param', 'friction.coulomb=200:0:800']


def run_sweep(*args):
    return subprocess.run([executable('hydraulic-axis'), 'sweep', *args, '--no-progress'],
                          capture_output=True, text=True, timeout=600)


class _Payload:
    """Unpickling this creates the file ``path``: what a hostile journal.pkl could do."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, 'w'))


def test_sweep_journal_is_json_resumes_identically_and_refuses_a_pickle(tmp_path):
    out = tmp_path / 'run'
    r = run_sweep('--method', 'lhs', '--samples', '6', *PARAMS, *SHORT, '--workers', '1',
                  '--chunk', '2', '--out', str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    journal = out / 'journal.jsonl'
    assert journal.exists() and not (out / 'journal.pkl').exists()
    lines = journal.read_bytes().split(b'\n')
    assert lines[0] == Journal.MAGIC.rstrip(b'\n') and lines[-1] == b''
    records = [json.loads(line) for line in lines[1:-1]]
    assert len(records) == 6 and all(len(bytes.fromhex(rec['key'])) == 32 for rec in records)
    table = (out / 'table.csv').read_bytes()

    again = run_sweep('--resume', str(out))
    assert again.returncode == 0, again.stdout + again.stderr
    assert json.loads((out / 'sensitivity.json').read_text())['resumed'] == 6
    assert (out / 'table.csv').read_bytes() == table

    # a record torn by a kill (no newline at its end) is dropped, the rest is resumed
    data = journal.read_bytes()
    journal.write_bytes(data[:-20])
    torn = run_sweep('--resume', str(out))
    assert torn.returncode == 0, torn.stdout + torn.stderr
    assert json.loads((out / 'sensitivity.json').read_text())['resumed'] == 5
    assert (out / 'table.csv').read_bytes() == table

    # an old pickle journal, whose unpickling would create `marker`: refused, not read
    marker = tmp_path / 'marker'
    blob = pickle.dumps((b'k' * 32, _Payload(marker)))
    journal.unlink()
    (out / 'journal.pkl').write_bytes(Journal.PICKLE_MAGIC + struct.pack('<Q', len(blob))
                                      + blob)
    old = run_sweep('--resume', str(out))
    assert old.returncode == 2, old.stdout + old.stderr
    assert not marker.exists()
    lines = old.stderr.strip().splitlines()
    assert len(lines) == 1 and 'Traceback' not in old.stderr, old.stderr
    assert 'journal.pkl' in lines[0] and 'pickle format' in lines[0], lines[0]
    assert 'without --resume' in lines[0]

    # the same file under the new name: refused likewise
    (out / 'journal.pkl').rename(journal)
    renamed = run_sweep('--resume', str(out))
    assert renamed.returncode == 2, renamed.stdout + renamed.stderr
    assert not marker.exists() and 'pickle format' in renamed.stderr
    assert 'Traceback' not in renamed.stderr


def test_journal_values_round_trip_with_their_types():
    value = {'r': np.array([1.5, np.nan, -np.inf]), 'failed': 0,
             'features': [{'p_a_peak_bar': np.float64(7.75), 'ok': np.bool_(True)}],
             'offsets': [], 'pair': ({'a': 1}, True, ''), 'x': float('nan'), 3: b'\x00k',
             'i32': np.arange(6, dtype=np.int32).reshape(2, 3), 'none': None}
    back = from_json_value(json.loads(json.dumps(to_json_value(value))))
    assert list(back) == list(value)
    assert back['r'].dtype == np.float64 and back['r'].tobytes() == value['r'].tobytes()
    assert type(back['features'][0]['p_a_peak_bar']) is np.float64
    assert type(back['features'][0]['ok']) is np.bool_
    assert back['pair'] == ({'a': 1}, True, '') and isinstance(back['pair'], tuple)
    assert np.isnan(back['x']) and back[3] == b'\x00k'
    assert back['i32'].dtype == np.int32 and back['i32'].shape == (2, 3)
    assert back['none'] is None
