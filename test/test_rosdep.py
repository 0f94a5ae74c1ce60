# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""package.xml as a Jazzy user's rosdep sees it, on a fresh clone of HEAD.

Real rosdep (PyPI, requirements-release.txt) against the rosdistro snapshot of
../shared/rosdistro for ubuntu:noble / jazzy, with the package's own rule file
rosdep/hydraulic_axis.yaml added to the sources list as README.md tells a user: every key
resolves (``rosdep resolve``, ``rosdep check``, ``rosdep install --simulate``), and the file
defines exactly the keys the database lacks. Then a static scan of every import of the package,
its launch files, setup.py and its tests: each module outside the standard library and the
project is declared (DEPENDENCIES below maps import names to keys), with the package's own code
on run dependencies only, and each declared key is imported or says why not (NOT_IMPORTED).
"""

import ast
from pathlib import Path
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from release_tools import rosdep_env, Unavailable

ROOT = Path(__file__).resolve().parent.parent
OS_ARGS = ['--os=ubuntu:noble', '--rosdistro', 'jazzy']

# import name -> rosdep key (the one table of the module-to-key mapping)
DEPENDENCIES = {
    'ament_index_python': 'ament_index_python',
    'ament_pep257': 'ament_pep257',
    'builtin_interfaces': 'builtin_interfaces',
    'catkin_pkg': 'python3-catkin-pkg',
    'cloudpickle': 'python3-cloudpickle-pip',
    'coverage': 'python3-coverage',
    'diagnostic_msgs': 'diagnostic_msgs',
    'distributed': 'python3-distributed-pip',
    'domain_coordinator': 'domain_coordinator',
    'hypothesis': 'python3-hypothesis',
    'launch': 'launch',
    'launch_ros': 'launch_ros',
    'launch_testing': 'launch_testing',
    'lz4': 'python3-lz4-pip',
    'matplotlib': 'python3-matplotlib',
    'mcap': 'python3-mcap-pip',
    'mcap_ros2': 'mcap-ros2-support',
    'numba': 'python3-numba',
    'numpy': 'python3-numpy',
    'psutil': 'python3-psutil',
    'pyarrow': 'python3-pyarrow-pip',
    'pytest': 'python3-pytest',
    'rcl_interfaces': 'rcl_interfaces',
    'rclpy': 'rclpy',
    'rosgraph_msgs': 'rosgraph_msgs',
    'scipy': 'python3-scipy',
    'sensor_msgs': 'sensor_msgs',
    'setuptools': 'python3-setuptools',
    'std_msgs': 'std_msgs',
    'std_srvs': 'std_srvs',
    'trajectory_msgs': 'trajectory_msgs',
    'urdf_parser_py': 'urdfdom_py',
    'yaml': 'python3-yaml',
    'zstandard': 'python3-zstandard-pip',
}
# declared keys that no import statement names, and why they are declared
NOT_IMPORTED = {
    'python3-dask-pip': 'distributed runs on dask (fit / sweep); declared as the pair they are',
    'python3-coverage': 'test_startup.py imports it in a child process (its code is a string)',
    'ros2launch': '`ros2 launch hydraulic_axis ...` of the launch files',
    'python3-flake8': 'test_flake8.py runs `python -m flake8`',
    'python3-flake8-import-order': 'a flake8 plugin (test_flake8.py checks it is loaded)',
    'python3-flake8-quotes': 'a flake8 plugin (test_flake8.py checks it is loaded)',
}
# where the package's own code lives (run dependencies) and where its tests do
RUN_SOURCES = ('hydraulic_axis', 'launch')
BUILD_SOURCES = ('setup.py',)
TEST_SOURCES = ('test',)


def declared(root):
    """{tag: [keys]} of package.xml's dependency tags."""
    tree = ET.parse(root / 'package.xml').getroot()
    tags = {}
    for element in tree:
        if element.tag.endswith('depend'):
            tags.setdefault(element.tag, []).append(element.text.strip())
    return tags


def local_modules(root):
    """Top-level names that are the project's own: the package, the tests' helper modules."""
    names = {'hydraulic_axis'}
    for folder in ('test', 'bench', 'tools'):
        names |= {p.stem for p in (root / folder).glob('*.py')}
    return names


def imports(path):
    """[(top-level module, line)] of every absolute import in a file, wherever it stands."""
    tree = ast.parse(path.read_text(encoding='utf-8'), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(alias.name.split('.')[0], node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.module.split('.')[0], node.lineno))
    return found


def scan(root, sources):
    """{module: [file:line, ...]} of the third-party imports under ``sources``."""
    own = local_modules(root)
    found = {}
    for source in sources:
        base = root / source
        files = [base] if base.is_file() else sorted(base.rglob('*.py'))
        for path in files:
            for module, line in imports(path):
                if module in sys.stdlib_module_names or module in own or module == '__future__':
                    continue
                found.setdefault(module, []).append(f'{path.relative_to(root)}:{line}')
    return found


@pytest.fixture(scope='module')
def clone(tmp_path_factory):
    ws = tmp_path_factory.mktemp('rosdep_ws')
    src = ws / 'src' / 'hydraulic_axis'
    out = subprocess.run(['git', 'clone', '--quiet', str(ROOT), str(src)], capture_output=True,
                         text=True)
    if out.returncode != 0:
        pytest.skip(f'not a git checkout: {out.stderr.strip()}')
    return ws


@pytest.fixture(scope='module')
def env(clone, tmp_path_factory):
    try:
        return rosdep_env(tmp_path_factory.mktemp('rosdep'),
                          [clone / 'src' / 'hydraulic_axis' / 'rosdep' / 'hydraulic_axis.yaml'])
    except Unavailable as exc:
        pytest.skip(str(exc))


def rosdep(env, cwd, *args):
    return subprocess.run(['rosdep', *args], env=env, cwd=cwd, capture_output=True, text=True,
                          timeout=300)


@pytest.mark.slow
def test_every_key_resolves_on_noble_jazzy(clone, env):
    keys = rosdep(env, clone, 'keys', '--from-paths', 'src', '--ignore-src', *OS_ARGS)
    assert keys.returncode == 0, keys.stdout + keys.stderr
    listed = sorted(keys.stdout.split())
    tags = declared(clone / 'src' / 'hydraulic_axis')
    assert listed == sorted({k for ks in tags.values() for k in ks}), listed
    resolved = rosdep(env, clone, 'resolve', *listed, *OS_ARGS)
    assert resolved.returncode == 0, resolved.stdout + resolved.stderr
    check = rosdep(env, clone, 'check', '--from-paths', 'src', '--ignore-src', *OS_ARGS)
    # rc 1 with "have not been satisfied" is this machine not being Ubuntu with ROS installed;
    # a key rosdep cannot resolve is an ERROR line instead
    assert 'Cannot locate rosdep definition' not in check.stdout + check.stderr, check.stderr
    assert 'ERROR' not in check.stdout + check.stderr, check.stdout + check.stderr
    simulate = rosdep(env, clone, 'install', '--from-paths', 'src', '--ignore-src',
                      '--simulate', '-y', *OS_ARGS)
    assert simulate.returncode == 0, simulate.stdout + simulate.stderr
    assert 'ERROR' not in simulate.stdout + simulate.stderr, simulate.stderr
    for pip_package in ('mcap', 'distributed', 'pyarrow', 'mcap-ros2-support'):
        assert f'install -U {pip_package}\n' in simulate.stdout, simulate.stdout
    assert 'apt-get install -y ros-jazzy-rclpy' in simulate.stdout


@pytest.mark.slow
def test_the_rule_file_has_exactly_the_keys_the_database_lacks(clone, env, tmp_path):
    """Without rosdep/hydraulic_axis.yaml exactly its keys are unknown: it neither misses one
    nor shadows a key of the public database."""
    import yaml
    rules = yaml.safe_load((clone / 'src' / 'hydraulic_axis' / 'rosdep' / 'hydraulic_axis.yaml')
                           .read_text(encoding='utf-8'))
    try:
        plain = rosdep_env(tmp_path / 'plain')
    except Unavailable as exc:
        pytest.skip(str(exc))
    tags = declared(clone / 'src' / 'hydraulic_axis')
    unknown = []
    for key in sorted({k for ks in tags.values() for k in ks}):
        if rosdep(plain, clone, 'resolve', key, *OS_ARGS).returncode != 0:
            unknown.append(key)
    assert unknown == sorted(rules), unknown
    for key, rule in rules.items():   # the format of python.yaml's pip keys
        assert key.startswith('python3-') and key.endswith('-pip'), key
        assert set(rule) == {'debian', 'ubuntu'}, key
        assert all(list(os_rule) == ['pip'] for os_rule in rule.values()), key


def test_every_import_is_declared():
    tags = declared(ROOT)
    run = set(tags.get('exec_depend', [])) | set(tags.get('depend', []))
    build = run | set(tags.get('build_depend', [])) | set(tags.get('buildtool_depend', []))
    test = run | set(tags.get('test_depend', []))
    problems = []
    for sources, keys, what in ((RUN_SOURCES, run, 'exec_depend'),
                                (BUILD_SOURCES, build, 'build/buildtool_depend'),
                                (TEST_SOURCES, test, 'exec_depend or test_depend')):
        for module, where in sorted(scan(ROOT, sources).items()):
            key = DEPENDENCIES.get(module)
            if key is None:
                problems.append(f'{module} ({where[0]}): no rosdep key in DEPENDENCIES')
            elif key not in keys:
                problems.append(f'{module} ({where[0]}): {key} is not a {what} in package.xml')
    assert not problems, '\n'.join(problems)


def test_every_declared_key_is_imported_or_says_why():
    tags = declared(ROOT)
    used = {DEPENDENCIES[m] for m in scan(ROOT, RUN_SOURCES + BUILD_SOURCES + TEST_SOURCES)
            if m in DEPENDENCIES}
    unused = sorted({k for ks in tags.values() for k in ks} - used - set(NOT_IMPORTED))
    assert not unused, f'declared in package.xml, imported nowhere: {unused}'
    stale = sorted(set(NOT_IMPORTED) - {k for ks in tags.values() for k in ks})
    assert not stale, f'NOT_IMPORTED names keys package.xml does not declare: {stale}'


def test_test_only_modules_are_not_run_dependencies():
    """mcap-ros2-support and the test tools are test_depends: a user's install does not get
    them."""
    tags = declared(ROOT)
    run_modules = scan(ROOT, RUN_SOURCES)
    for key in tags.get('test_depend', []):
        importers = [m for m, k in DEPENDENCIES.items() if k == key and m in run_modules]
        assert not importers, f'{key} is a test_depend but the package imports {importers}'
    assert 'mcap-ros2-support' in tags['test_depend']
    assert 'mcap-ros2-support' not in tags.get('exec_depend', [])
