# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""A disk cache of :func:`~hydraulic_axis.compare.offline_columns` (``hydraulic-axis run``).

The offline columns of a run's report (the other presets simulated offline and compared with the
measurement) do not depend on the run, only on their inputs; computing them costs a process
numba's and scipy's start-up and the simulations (1.0 s of CPU on the 2-vCPU test machine,
against 0.2 s to load them; ``run`` shares those 2 cores with its nodes). They are kept like
numba keeps its compiled code: under a key that changes with anything they depend on, so a
stale entry is never found.

- Key: SHA-256 of the package's version and every Python source file of ``hydraulic_axis``;
  the versions of Python, numpy, scipy and numba; the parameter file, the measurement file and
  every preset file simulated (contents and paths); the presets asked for and ``dt``.
- Value: the list of :class:`~hydraulic_axis.compare.report.Report`, pickled (like numba's
  cache, the directory is trusted: it belongs to the user).
- Directory: ``$HYDRAULIC_AXIS_CACHE_DIR``, else ``$XDG_CACHE_HOME/hydraulic_axis``, else
  ``~/.cache/hydraulic_axis``; entries in ``offline/``, the :data:`KEEP` most recently used
  are kept. An unreadable or damaged entry is computed again; a directory that cannot be
  written only costs the saving.
"""

import hashlib
import os
from pathlib import Path
import pickle
import platform
import sys
import tempfile

from hydraulic_axis.paths import cache_dir

KEEP = 8   # entries kept (each ~1-2 MB)
PACKAGE = Path(__file__).resolve().parent.parent   # hydraulic_axis/, whose sources are keyed


def _versions():
    from importlib.metadata import PackageNotFoundError, version

    import hydraulic_axis
    out = [f'hydraulic_axis {hydraulic_axis.__version__}', f'python {platform.python_version()}',
           sys.implementation.cache_tag or '']
    for dist in ('numpy', 'scipy', 'numba', 'llvmlite'):
        try:
            out.append(f'{dist} {version(dist)}')
        except PackageNotFoundError:
            out.append(f'{dist} -')
    return out


def offline_key(params_file, measurement, presets, dt) -> str:
    """The cache key of ``offline_columns(params_file, measurement, presets, dt)``."""
    from hydraulic_axis.compare.measurements import default_path
    from hydraulic_axis.compare.pipeline import report_presets
    from hydraulic_axis.model.params import preset_path

    h = hashlib.sha256()

    def add(label, data=b''):
        h.update(f'{label}\0{len(data)}\0'.encode())
        h.update(data)

    for line in _versions():
        add(line)
    for path in sorted(PACKAGE.rglob('*.py')):
        add(str(path.relative_to(PACKAGE)), path.read_bytes())
    names = tuple(report_presets() if presets is None else presets)
    files = [Path(params_file), Path(measurement) if measurement else default_path()]
    files += [preset_path(name) for name in names]
    for path in files:
        path = path.resolve()
        add(str(path), path.read_bytes())
    add(f'presets {names!r} dt {float(dt)!r}')
    return h.hexdigest()


def cached_offline_columns(params_file, measurement=None, presets=None, dt=1e-3, use=True):
    """:func:`~hydraulic_axis.compare.offline_columns`, from the cache when it has them.

    Returns ``(columns, hit)``. ``use=False`` computes them and stores them (a fresh entry).
    Inputs that cannot be read are the computation's to report (UserError), not the cache's.
    """
    from hydraulic_axis.compare.pipeline import offline_columns

    root = cache_dir()
    try:
        key = offline_key(params_file, measurement, presets, dt) if root else None
    except OSError:
        key = None
    directory = root / 'offline' if root else None
    entry = directory / f'{key}.pickle' if key else None
    if use and entry is not None:
        try:
            with open(entry, 'rb') as f:
                columns = pickle.load(f)
            os.utime(entry)   # most recently used
            return columns, True
        except Exception:  # noqa: BLE001 - absent, unreadable or damaged: computed again
            pass
    columns = offline_columns(params_file, measurement, presets, dt)
    if entry is not None:
        _store(directory, entry, columns)
    return columns, False


def _store(directory, entry, columns):
    try:
        directory.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=directory, prefix='.tmp-', suffix='.pickle')
        try:
            with os.fdopen(fd, 'wb') as f:
                pickle.dump(columns, f, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(tmp, entry)
        except BaseException:
            os.unlink(tmp)
            raise
        entries = sorted(directory.glob('[!.]*.pickle'), key=lambda p: p.stat().st_mtime,
                         reverse=True)
        for old in entries[KEEP:]:
            old.unlink(missing_ok=True)
    except OSError:
        pass   # a read-only or full cache directory only costs the saving
