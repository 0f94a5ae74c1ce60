# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Static checks for what a Jazzy user's Ubuntu 24.04 has and this machine cannot run: Python 3.12
(these machines have 3.11) and numpy 1.26 (requirements.txt pins numpy 2).

- Nothing that Python 3.12 removed: the modules and names of the "Removed" section of What's New
  In Python 3.12 (distutils, imp, asynchat, asyncore, smtpd; configparser.SafeConfigParser and
  readfp; pkgutil.ImpImporter / ImpLoader; importlib.abc.Finder and importlib.util's
  set_package / set_loader / module_for_loader; io.OpenWrapper; locale.format; sqlite3's
  enable_shared_cache / OptimizedUnicode; ssl.RAND_pseudo_bytes / match_hostname / wrap_socket;
  unittest's TestCase aliases, assertDictContainsSubset and _TextTestResult; zipimport's
  find_loader / find_module), and locale.resetlocale, which 3.13 removed.
- Nothing that only numpy >= 2 has (np.trapezoid, np.concat, np.isdtype, np.unique_values, the
  array-API names such as np.permute_dims or np.linalg.vector_norm, np.long, ``.mT``, ``copy=``
  on np.asarray), which numpy 1.26 lacks; make test-compat runs the code on numpy 1.26 too.
- requirements-compat.txt is requirements.txt with only Ubuntu 24.04's versions changed.
"""

import ast
from pathlib import Path
import re
import subprocess

import pytest

pytestmark = pytest.mark.compat   # make test-compat (with the quick modules)

ROOT = Path(__file__).resolve().parent.parent

REMOVED_MODULES = {'distutils', 'imp', 'asynchat', 'asyncore', 'smtpd'}
REMOVED_NAMES = {
    'configparser.SafeConfigParser', 'pkgutil.ImpImporter', 'pkgutil.ImpLoader',
    'importlib.abc.Finder', 'importlib.util.set_package', 'importlib.util.set_loader',
    'importlib.util.module_for_loader', 'io.OpenWrapper', 'locale.format', 'locale.resetlocale',
    'sqlite3.enable_shared_cache', 'sqlite3.OptimizedUnicode', 'ssl.RAND_pseudo_bytes',
    'ssl.match_hostname', 'ssl.wrap_socket', 'unittest._TextTestResult',
    'zipimport.zipimporter.find_loader', 'zipimport.zipimporter.find_module',
}
# methods removed from classes (seen as ``anything.NAME``)
REMOVED_METHODS = {
    'failUnless', 'failIf', 'failUnlessEqual', 'failIfEqual', 'failUnlessAlmostEqual',
    'failIfAlmostEqual', 'failUnlessRaises', 'assert_', 'assertEquals', 'assertNotEquals',
    'assertAlmostEquals', 'assertNotAlmostEquals', 'assertRegexpMatches', 'assertRaisesRegexp',
    'assertNotRegexpMatches', 'assertDictContainsSubset', 'readfp',
}
NUMPY_2_ONLY = {
    'trapezoid', 'concat', 'isdtype', 'unique_values', 'unique_counts', 'unique_inverse',
    'unique_all', 'long', 'ulong', 'permute_dims', 'matrix_transpose', 'vecdot', 'vecmat',
    'matvec', 'astype', 'pow', 'acos', 'acosh', 'asin', 'asinh', 'atan', 'atan2', 'atanh',
    'bitwise_left_shift', 'bitwise_right_shift', 'bitwise_invert', 'cumulative_sum',
    'cumulative_prod', 'unstack', 'linalg.matrix_norm', 'linalg.vector_norm', 'linalg.vecdot',
    'linalg.matrix_transpose', 'linalg.svdvals', 'linalg.outer', 'linalg.trace',
    'linalg.diagonal', 'linalg.cross',
}
# requirements-compat.txt may differ from requirements.txt in these pins only
COMPAT_CHANGED = {'numpy', 'scipy', 'matplotlib', 'PyYAML', 'numba', 'llvmlite', 'pyarrow'}


def dotted(node, aliases):
    """'module.attr.attr' of an attribute chain on an imported name, else None."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name) and node.id in aliases:
        return '.'.join([aliases[node.id], *reversed(parts)])
    return None


def findings(source, filename='<source>'):
    """[(line, what)] of the removed-in-3.12 and numpy-2-only uses in one file's source."""
    tree = ast.parse(source, filename=filename)
    aliases = {}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                top = alias.name.split('.')[0]
                if top in REMOVED_MODULES:
                    found.append((node.lineno, f'import {alias.name} (removed in 3.12)'))
                aliases[alias.asname or top] = alias.name if alias.asname else top
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.split('.')[0] in REMOVED_MODULES:
                found.append((node.lineno, f'from {node.module} import (removed in 3.12)'))
            for alias in node.names:
                full = f'{node.module}.{alias.name}'
                if full in REMOVED_NAMES:
                    found.append((node.lineno, f'{full} (removed)'))
                if node.module == 'numpy' and alias.name in NUMPY_2_ONLY:
                    found.append((node.lineno, f'numpy.{alias.name} (numpy >= 2 only)'))
                aliases[alias.asname or alias.name] = full
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute):
            name = dotted(node, aliases)
            if name in REMOVED_NAMES:
                found.append((node.lineno, f'{name} (removed)'))
            elif name and name.startswith('numpy.') and name[6:] in NUMPY_2_ONLY:
                found.append((node.lineno, f'{name} (numpy >= 2 only)'))
            if node.attr in REMOVED_METHODS:
                found.append((node.lineno, f'.{node.attr} (removed in 3.12)'))
            if node.attr == 'mT':
                found.append((node.lineno, '.mT (numpy >= 2 only)'))
        elif isinstance(node, ast.Call) and dotted(node.func, aliases) == 'numpy.asarray':
            if any(k.arg == 'copy' for k in node.keywords):
                found.append((node.lineno, 'numpy.asarray(copy=...) (numpy >= 2 only)'))
    return sorted(set(found))


def python_files():
    out = subprocess.run(['git', 'ls-files', '*.py'], cwd=ROOT, capture_output=True, text=True,
                         check=True)
    return [ROOT / line for line in out.stdout.splitlines() if line]


def test_nothing_python_3_12_removed_nor_numpy_2_only():
    problems = []
    for path in python_files():
        for line, what in findings(path.read_text(encoding='utf-8'), str(path)):
            problems.append(f'{path.relative_to(ROOT)}:{line}: {what}')
    assert not problems, '\n'.join(problems)


def test_the_scan_finds_what_it_looks_for():
    source = '\n'.join([
        'import distutils.core', 'from imp import reload', 'import asyncore',
        'import configparser', 'configparser.SafeConfigParser()', 'parser.readfp(f)',
        'from pkgutil import ImpImporter', 'import locale as lc', 'lc.resetlocale()',
        'self.assertEquals(1, 1)', 'self.assertDictContainsSubset({}, {})',
        'import numpy as np', 'np.trapezoid(y, x)', 'np.linalg.vector_norm(v)',
        'np.asarray(v, copy=False)', 'from numpy import concat', 'a.mT',
        'np.trapz(y, x)', 'np.asarray(v)', 'locale_format = "x"',   # these three are fine
    ])
    whats = [what for _, what in findings(source)]
    assert len(whats) == 14, whats
    assert not any('trapz' in w or w == 'numpy.asarray (numpy >= 2 only)' for w in whats)


def requirement_pins(path):
    pins = {}
    for line in path.read_text(encoding='utf-8').splitlines():
        match = re.match(r'^([A-Za-z0-9_.-]+)==([^\s#]+)', line)
        if match:
            pins[match.group(1)] = match.group(2)
    return pins


def test_compat_requirements_differ_only_in_ubuntu_versions():
    main = requirement_pins(ROOT / 'requirements.txt')
    compat = requirement_pins(ROOT / 'requirements-compat.txt')
    assert set(main) == set(compat), set(main) ^ set(compat)
    changed = {name for name in main if main[name] != compat[name]}
    assert changed <= COMPAT_CHANGED, changed - COMPAT_CHANGED
    assert compat['numpy'] == '1.26.4' and compat['scipy'] == '1.11.4'
    assert compat['matplotlib'] == '3.6.3' and compat['PyYAML'] == '6.0.1'
    assert compat['numba'] == '0.59.1'
