# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``hydraulic-axis sweep`` where pyarrow cannot be imported: table.csv and the sensitivity
outputs as always, no table.parquet, and one line on stderr that says so. On Ubuntu 24.04
``rosdep install`` gives pip's newest pyarrow, which refuses the system's numpy 1.26 at import
(pyarrow >= 26 needs numpy 2); here the import is made to fail the same way (ImportError)."""

import subprocess
import sys

import pytest

CODE = """
import sys
sys.modules['pyarrow'] = None          # `import pyarrow` raises ImportError
from hydraulic_axis.commands.dispatch import main
sys.exit(main(sys.argv[1:]))
"""
ARGS = ['sweep', '--method', 'lhs', '--samples', '6', '--param', 'friction.coulomb=200:0:800',
        '--program', 'start_delay=0.05', '--program', 'on_time=0.3', '--duration', '0.4',
        '--workers', '1', '--no-progress']


@pytest.mark.slow   # a Dask cluster in processes
def test_sweep_writes_the_csv_table_and_says_why_no_parquet(tmp_path):
    out = tmp_path / 'sweep'
    r = subprocess.run([sys.executable, '-c', CODE, *ARGS, '--out', str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert (out / 'table.csv').is_file() and (out / 'sensitivity.json').is_file()
    assert not (out / 'table.parquet').exists()
    rows = (out / 'table.csv').read_text().splitlines()
    assert len(rows) == 7, rows
    notes = [line for line in r.stderr.splitlines() if 'table.parquet' in line]
    assert notes == ['sweep: table.parquet not written: pyarrow cannot be imported '
                     '(import of pyarrow halted; None in sys.modules); table.csv holds the '
                     'same rows'], r.stderr
    assert 'Traceback' not in r.stderr
    assert f'wrote {out / "table.csv"}' in r.stdout
