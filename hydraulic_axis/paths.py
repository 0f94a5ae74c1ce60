# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Where the package's data (config/, launch/) lives: colcon install, pip install, source tree."""

import os
from pathlib import Path

PACKAGE = 'hydraulic_axis'


def share_dir() -> Path:
    """Return the directory holding ``config/`` and ``launch/``.

    A source checkout (editable install) wins, so that edits to ``config/`` take effect without
    reinstalling; otherwise the ament share directory of the installed package.
    """
    source_root = Path(__file__).resolve().parent.parent
    if (source_root / 'package.xml').is_file() and (source_root / 'config').is_dir():
        return source_root
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory(PACKAGE))


def config_dir() -> Path:
    return share_dir() / 'config'


def cache_dir():
    """Where the package caches results: ``$HYDRAULIC_AXIS_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/hydraulic_axis``, else ``~/.cache/hydraulic_axis``; None without a home."""
    explicit = os.environ.get('HYDRAULIC_AXIS_CACHE_DIR')
    if explicit:
        return Path(explicit)
    base = os.environ.get('XDG_CACHE_HOME')
    if not base:
        home = os.path.expanduser('~')
        if home.startswith('~'):   # no HOME and no passwd entry: no cache
            return None
        base = os.path.join(home, '.cache')
    return Path(base) / 'hydraulic_axis'
