# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The package's layout holds (doc/README.md): which room may import which, read from the sources.

The libraries (``model``, ``controller``, ``bag``, ``compare``, ``fit``) import neither the
nodes nor the commands; ``model`` and ``controller`` import no ROS at all; the commands import
no node module (they start nodes as processes); a module's ``if __name__ == '__main__'`` block
is its last statement (below it, nothing is defined yet when it runs); no file is longer than
800 lines except the numba kernel.
"""

import ast
from pathlib import Path

import pytest

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

PACKAGE = Path(__file__).resolve().parents[1] / 'hydraulic_axis'
MODULES = sorted(PACKAGE.rglob('*.py'))
LIBRARIES = ('model', 'controller', 'bag', 'compare', 'fit')
ROS = ('rclpy', 'rosgraph_msgs', 'sensor_msgs', 'std_msgs', 'diagnostic_msgs',
       'trajectory_msgs', 'builtin_interfaces', 'hydraulic_axis.ros', 'hydraulic_axis.nodes')
LONG_FILES = {'model/kernel.py'}   # the numba kernel: one compiled unit


def room(path):
    parts = path.relative_to(PACKAGE).parts
    return parts[0] if len(parts) > 1 else '(top)'


def imports(path):
    """Every module name ``path`` imports, at any depth (function-level imports too)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.extend(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            found.append(node.module)
    return found


def within(name, prefixes):
    return any(name == p or name.startswith(p + '.') for p in prefixes)


@pytest.mark.parametrize('path', MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_rooms_import_only_what_they_may(path):
    where = room(path)
    names = imports(path)
    if where in LIBRARIES:
        wrong = [n for n in names
                 if within(n, ('hydraulic_axis.commands', 'hydraulic_axis.nodes'))]
        assert not wrong, f'{path}: a library imports {wrong}'
    if where in ('model', 'controller'):
        wrong = [n for n in names if within(n, ROS)]
        assert not wrong, f'{path}: {where} imports ROS: {wrong}'
    if where == 'commands':
        wrong = [n for n in names if within(n, ('hydraulic_axis.nodes',))]
        assert not wrong, f'{path}: a command imports a node module {wrong}'


@pytest.mark.parametrize('path', MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_main_block_is_the_last_statement(path):
    body = ast.parse(path.read_text(), str(path)).body
    guards = [i for i, node in enumerate(body)
              if isinstance(node, ast.If) and '__name__' in ast.unparse(node.test)]
    assert all(i == len(body) - 1 for i in guards), (
        f"{path}: statements follow its `if __name__ == '__main__'` block")


def test_no_file_is_longer_than_800_lines():
    long = {str(p.relative_to(PACKAGE)): n for p in MODULES
            if (n := len(p.read_text().splitlines())) > 800}
    assert set(long) <= LONG_FILES, long


def test_every_command_module_is_a_verb():
    from hydraulic_axis.commands.dispatch import SUBCOMMANDS

    for name, (module, _) in SUBCOMMANDS.items():
        assert module == f'hydraulic_axis.commands.{name}', (name, module)
        tree = ast.parse((PACKAGE / 'commands' / f'{name}.py').read_text())
        functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
        assert {'add_arguments', 'run'} <= functions, (name, sorted(functions))
