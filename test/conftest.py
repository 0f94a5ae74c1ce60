"""Session set-up: the package's result cache goes to a temporary directory, not ~/.cache."""

import os
import shutil
import tempfile

_CACHE = tempfile.mkdtemp(prefix='hydraulic_axis_test_cache_')
os.environ.setdefault('HYDRAULIC_AXIS_CACHE_DIR', _CACHE)


def pytest_unconfigure(config):
    shutil.rmtree(_CACHE, ignore_errors=True)
