# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""`colcon build` of the package: the ament layout a ROS 2 machine gets (ros2 run, share/)."""

import os
from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parent.parent
VENV_BIN = Path(sys.executable).parent


def tracked_files():
    out = subprocess.run(['git', 'ls-files'], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        pytest.skip('not a git checkout')
    return [line for line in out.stdout.splitlines() if line]


@pytest.fixture(scope='module')
def colcon_install(tmp_path_factory):
    ws = tmp_path_factory.mktemp('ws')
    src = ws / 'src' / 'hydraulic_axis'
    for rel in tracked_files():
        target = src / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes((ROOT / rel).read_bytes())
    env = dict(os.environ, AMENT_PREFIX_PATH=sys.prefix)
    result = subprocess.run(
        [str(VENV_BIN / 'colcon'), 'build', '--base-paths', 'src'],
        cwd=ws, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    return ws / 'install' / 'hydraulic_axis'


def test_executables_where_ros2_run_looks(colcon_install):
    lib = colcon_install / 'lib' / 'hydraulic_axis'
    for name in ('plant_node', 'valve_command_node', 'recorder_node', 'position_controller_node',
                 'hydraulic-axis'):
        assert (lib / name).is_file(), f'{name} missing in {lib}'


def test_share_holds_package_config_and_launch(colcon_install):
    share = colcon_install / 'share' / 'hydraulic_axis'
    assert (share / 'package.xml').is_file()
    assert (colcon_install / 'share' / 'ament_index' / 'resource_index' / 'packages'
            / 'hydraulic_axis').is_file()
    for pattern in ('*.yaml', '*.urdf', '*.json'):
        assert sorted(p.name for p in (share / 'config').glob(pattern)) == sorted(
            p.name for p in (ROOT / 'config').glob(pattern))
    assert sorted(p.name for p in (share / 'launch').glob('*.launch.py')) == sorted(
        p.name for p in (ROOT / 'launch').glob('*.launch.py'))


def test_installed_package_finds_its_share_directory(colcon_install):
    site = next(colcon_install.glob('lib/python3*/site-packages'))
    env = dict(os.environ, PYTHONPATH=str(site),
               AMENT_PREFIX_PATH=f'{colcon_install}{os.pathsep}{sys.prefix}')
    code = ('import hydraulic_axis, hydraulic_axis.paths as p; '
            'print(hydraulic_axis.__file__); print(p.config_dir())')
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                         cwd=colcon_install)
    assert out.returncode == 0, out.stderr
    module_file, config = out.stdout.split()
    assert module_file.startswith(str(site))
    assert Path(config) == colcon_install / 'share' / 'hydraulic_axis' / 'config'


def test_the_build_compiles_the_kernels_of_the_installed_files(colcon_install, tmp_path):
    """The first start after ``colcon build`` loads the model's kernels from numba's cache of
    the installed copy (filled by setup.py's install step), as every later start does."""
    site = next(colcon_install.glob('lib/python3*/site-packages'))
    cache = site / 'hydraulic_axis' / 'model' / '__pycache__'
    names = {p.name.split('-')[0] for p in cache.glob('*.nbi')}
    assert {'kernel.plant_step', 'kernel.plant_sample', 'kernel.run', 'valve._step',
            'valve._trajectory'} <= names, sorted(names)
    record = (colcon_install.parent.parent / 'build' / 'hydraulic_axis' / 'install.log')
    recorded = record.read_text().splitlines()
    assert all(str(p) in recorded for p in cache.glob('*.nb[ic]'))   # uninstalled alike
    from hydraulic_axis.testing import isolated_domain
    with isolated_domain() as env:
        env = {k: v for k, v in env.items() if k != 'NUMBA_CACHE_DIR'}
        env.update(PYTHONPATH=str(site),
                   AMENT_PREFIX_PATH=f'{colcon_install}{os.pathsep}{sys.prefix}')
        out = subprocess.run([str(colcon_install / 'lib' / 'hydraulic_axis' / 'plant_node'),
                              '--ros-args', '-p', 'stop_after:=0.5'], env=env, cwd=tmp_path,
                             capture_output=True, text=True, timeout=120)
    log = out.stdout + out.stderr
    assert out.returncode == 0, log
    assert 'loading the model kernels' in log and 'plant ready' in log, log
    assert 'compiling' not in log, log


def test_a_symlink_install_fills_the_cache_of_the_linked_files(colcon_install, tmp_path):
    """``colcon build --symlink-install`` runs ``setup.py develop``: its kernel step fills the
    cache beside the linked source files. (Seeded with the entries of the plain build, valid
    for the same files, so that this test does not compile a second time: the step then loads
    them, and says so.)"""
    ws = tmp_path / 'ws'
    src = ws / 'src' / 'hydraulic_axis'
    for rel in tracked_files():
        target = src / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes((ROOT / rel).read_bytes())
    site = next(colcon_install.glob('lib/python3*/site-packages'))
    seeded = src / 'hydraulic_axis' / 'model' / '__pycache__'
    seeded.mkdir()
    for entry in (site / 'hydraulic_axis' / 'model' / '__pycache__').glob('*.nb[ic]'):
        (seeded / entry.name).write_bytes(entry.read_bytes())
    env = {k: v for k, v in os.environ.items() if k != 'NUMBA_CACHE_DIR'}
    env['AMENT_PREFIX_PATH'] = sys.prefix
    result = subprocess.run(
        [str(VENV_BIN / 'colcon'), 'build', '--symlink-install', '--base-paths', 'src',
         '--event-handlers', 'console_direct+'],
        cwd=ws, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    build = ws / 'build' / 'hydraulic_axis'
    assert f'compiling the model kernels for {build}' in result.stdout, result.stdout
    assert "model kernels ready in numba's cache" in result.stdout
    assert (build / 'hydraulic_axis').is_symlink()
    install = ws / 'install' / 'hydraulic_axis'
    from hydraulic_axis.testing import isolated_domain
    with isolated_domain() as domain:
        env.update(domain, PYTHONPATH=str(build),
                   AMENT_PREFIX_PATH=f'{install}{os.pathsep}{sys.prefix}')
        env.pop('NUMBA_CACHE_DIR', None)
        out = subprocess.run([str(install / 'lib' / 'hydraulic_axis' / 'plant_node'),
                              '--ros-args', '-p', 'stop_after:=0.3'], env=env, cwd=tmp_path,
                             capture_output=True, text=True, timeout=120)
    log = out.stdout + out.stderr
    assert out.returncode == 0 and 'plant ready' in log and 'compiling' not in log, log
