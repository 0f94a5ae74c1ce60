# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Docstrings checked by ament_pep257 (the ament_python package template's test), ament's
convention with the codes below left out.

ament's convention is pydocstyle's checks less D100-D107 (missing docstrings), D203, D212 and
D404. This project's docstrings open with their summary on the first line and let it run over
several lines of prose (PEP 257 allows both), so the codes that want the other layout are left
out: D213 (summary on the second line), D205 / D400 / D415 (a one-line summary ending in a full
stop, then a blank line), D209 (closing quotes on a line of their own), D401 (imperative mood),
D413 (a blank line after the last section), D417 (every argument described once a Parameters
section exists). D402 and D403 misread code that opens a docstring (``play(...)``, ``rclpy``,
``QoS``), D214 / D405-D407 a YAML block quoted in a module docstring (``parameters:``) as numpy
sections. Everything else, D2xx/D3xx layout and quoting among it, is checked.
"""

from pathlib import Path

from ament_pep257.main import main
import pytest

ROOT = Path(__file__).resolve().parent.parent
PATHS = ['hydraulic_axis', 'launch', 'test', 'tools', 'bench', 'doc', 'setup.py']
ADD_IGNORE = ['D205', 'D209', 'D213', 'D400', 'D401', 'D402', 'D403', 'D413', 'D415', 'D417',
              'D214', 'D405', 'D406', 'D407']


@pytest.mark.pep257
def test_pep257():
    rc = main(argv=['--add-ignore', *ADD_IGNORE, '--', *[str(ROOT / p) for p in PATHS]])
    assert rc == 0, 'ament_pep257 found docstring errors (its report above)'


def test_pep257_can_fail(tmp_path):
    bad = tmp_path / 'bad.py'
    bad.write_text("def f():\n    '''Single quotes, and a space before the closing ones. '''\n")
    assert main(argv=['--add-ignore', *ADD_IGNORE, '--', str(bad)]) != 0
