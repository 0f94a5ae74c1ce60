# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The standard ROS test path in a fresh workspace: ``colcon build``, ``colcon test
--packages-select hydraulic_axis``, ``colcon test-result --verbose`` (README.md, "Installing in a
ROS 2 workspace").

The workspace's src/hydraulic_axis is a git clone of HEAD. colcon's pytest step runs ``python -m
pytest`` in that source directory; the tests import the copy colcon installed and start its
executables (conftest.py, test_installed_copy.py), each node test in a ROS domain of its own.
Here colcon tests a part of the suite that covers those paths (SELECTION: the model, the CLI's
exit statuses, the plant node over DDS), so that this test stays a few minutes long inside
``make test``; README.md gives the commands for all of it.
"""

import os
from pathlib import Path
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

ROOT = Path(__file__).resolve().parent.parent
VENV_BIN = Path(sys.executable).parent
SELECTION = ['test/test_installed_copy.py', 'test/test_model_plant.py', 'test/test_cli_exit.py',
             'test/test_plant_node.py']
MARKERS = 'not slow and not exclusive'


def colcon(ws, env, *args, timeout):
    return subprocess.run([str(VENV_BIN / 'colcon'), *args], cwd=ws, env=env,
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    if not (VENV_BIN / 'colcon').is_file():
        pytest.skip('colcon is not installed beside this interpreter (requirements.txt has it)')
    ws = tmp_path_factory.mktemp('colcon_test_ws')
    src = ws / 'src' / 'hydraulic_axis'
    out = subprocess.run(['git', 'clone', '--quiet', str(ROOT), str(src)], capture_output=True,
                         text=True)
    if out.returncode != 0:
        pytest.skip(f'not a git checkout: {out.stderr.strip()}')
    # numba's entries of this checkout's kernels, valid for the same files (numba checks their
    # content): the build's kernel step loads them instead of compiling for ~40 s
    cache = ROOT / 'hydraulic_axis' / 'model' / '__pycache__'
    seeded = src / 'hydraulic_axis' / 'model' / '__pycache__'
    seeded.mkdir(exist_ok=True)
    for entry in cache.glob('*.nb[ic]'):
        (seeded / entry.name).write_bytes(entry.read_bytes())
    env = {k: v for k, v in os.environ.items()
           if k not in ('NUMBA_CACHE_DIR', 'PYTEST_ADDOPTS', 'PYTEST_XDIST_WORKER',
                        'PYTEST_CURRENT_TEST', 'COLCON_PREFIX_PATH')}
    env.update(AMENT_PREFIX_PATH=sys.prefix, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PATH=f'{VENV_BIN}{os.pathsep}{env.get("PATH", "")}')
    build = colcon(ws, env, 'build', '--base-paths', 'src', timeout=900)
    assert build.returncode == 0, build.stdout + build.stderr
    return ws, env


@pytest.mark.slow
def test_colcon_test_and_test_result_pass(workspace):
    ws, env = workspace
    test = colcon(ws, env, 'test', '--base-paths', 'src', '--packages-select', 'hydraulic_axis',
                  '--event-handlers', 'console_direct+', '--pytest-args', '-m', MARKERS,
                  *SELECTION, timeout=1200)
    log = test.stdout + test.stderr
    assert test.returncode == 0, log
    result = colcon(ws, env, 'test-result', '--verbose', '--test-result-base', 'build',
                    timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr + log
    summary = result.stdout.strip().splitlines()[-1]
    match = re.fullmatch(r'Summary: (\d+) tests, 0 errors, 0 failures, (\d+) skipped', summary)
    # a package whose pytest test dependency colcon does not see gets no pytest step at all:
    # 0 tests, and colcon test and test-result both succeed
    assert match and int(match.group(1)) > 20, result.stdout
    xml = ws / 'build' / 'hydraulic_axis' / 'pytest.xml'
    cases = {c.get('name'): c for c in ET.parse(xml).getroot().iter('testcase')}
    installed = cases['test_the_tests_use_the_installed_copy_under_colcon']
    assert installed.find('skipped') is None, 'the installed-copy check was skipped under colcon'
    assert len(cases) > 20, sorted(cases)
    # the selection's node tests ran (started the installed plant_node), not skipped
    node_cases = [c for name, c in cases.items()
                  if c.get('classname', '').endswith('test_plant_node')]
    assert node_cases and all(c.find('skipped') is None for c in node_cases), log
