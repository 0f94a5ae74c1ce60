# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Session set-up: the package's result cache goes to a temporary directory, not ~/.cache; under
``colcon test`` the tests import the workspace's installed copy of the package.

colcon's pytest step runs ``python -m pytest`` in the package's source directory, which puts that
directory first on ``sys.path``: the source tree would be tested, not what ``colcon build``
installed. Where this package is installed in an ament prefix on AMENT_PREFIX_PATH (colcon test
sets it, as ``source install/setup.bash`` does), that prefix's site-packages goes first instead
(test_installed_copy.py checks it); the executables come from the same prefix
(hydraulic_axis.ros.processes.executable).
"""

import os
from pathlib import Path
import shutil
import sys
import tempfile

_CACHE = tempfile.mkdtemp(prefix='hydraulic_axis_test_cache_')
os.environ.setdefault('HYDRAULIC_AXIS_CACHE_DIR', _CACHE)


def installed_site_packages():
    """site-packages of the first ament prefix on AMENT_PREFIX_PATH that holds this package."""
    for prefix in filter(None, os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)):
        prefix = Path(prefix)
        if not (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages'
                / 'hydraulic_axis').is_file():
            continue
        for site in sorted(prefix.glob('lib/python3*/site-packages')) + sorted(
                prefix.glob('local/lib/python3*/dist-packages')):
            if (site / 'hydraulic_axis' / '__init__.py').is_file():
                return site
    return None


_SITE = installed_site_packages()
if _SITE is not None and 'hydraulic_axis' not in sys.modules:
    sys.path.insert(0, str(_SITE))


def pytest_unconfigure(config):
    shutil.rmtree(_CACHE, ignore_errors=True)
