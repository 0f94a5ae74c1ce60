# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The code follows ament's flake8 settings (STYLE.md): pyflakes, pycodestyle at 99 columns,
google import order, single quotes. The configuration is the [flake8] section of setup.cfg."""

from pathlib import Path
import subprocess
import sys

ROOT = Path(__file__).resolve().parents[1]


def test_flake8_finds_nothing():
    proc = subprocess.run([sys.executable, '-m', 'flake8', '--show-source', '--statistics'],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_flake8_runs_the_style_plugins():
    proc = subprocess.run([sys.executable, '-m', 'flake8', '--version'],
                          cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    plugins = proc.stdout.replace('-', '_')
    assert 'flake8_import_order' in plugins and 'flake8_quotes' in plugins, proc.stdout
