# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""numba for the package: imported without what the compiled model does not use.

Every module of ``hydraulic_axis`` takes ``njit`` from here. Two parts of numba's start-up
cost a node process a third of its start-up on the 2-vCPU test machine and serve nothing the
model's kernels do:

- ``import numba`` imports ``coverage`` when it is installed (``numba.misc.coverage_support``,
  ~0.09 s; colcon depends on pytest-cov, so ROS machines usually have it) to report the lines
  of compiled functions to a running coverage measurement. A measured process has imported
  coverage before this package (``coverage run``, pytest-cov, the ``COVERAGE_PROCESS_START``
  hook), and then numba finds it as usual; otherwise numba is imported with coverage hidden.
- The first function numba loads (from its cache or by compiling) makes its CPU target import
  every implementation registry, and ``numba.np.arraymath`` checks for a BLAS by importing
  ``scipy.linalg`` (0.2-0.4 s). The model calls no BLAS routine (no ``np.dot``, no
  ``np.linalg``); :func:`without_blas` lets a process that only runs the model (the plant's
  executables) skip that check.
"""

import sys

if 'numba' not in sys.modules and 'coverage' not in sys.modules:
    sys.modules['coverage'] = None   # ``import coverage`` raises ImportError meanwhile
    try:
        import numba  # noqa: F401
    finally:
        del sys.modules['coverage']

from numba import njit  # noqa: E402

__all__ = ['njit', 'without_blas']


def without_blas() -> bool:
    """Tell numba that this process has no BLAS; True when it took effect.

    Call it before the first compiled function runs. Afterwards a function using ``np.dot``
    or ``np.linalg`` would not compile in this process (numba's error: "scipy 0.16+ is required
    for linear algebra"); nothing else changes, and code loaded from numba's cache is the
    same. Without effect (False) once numba's CPU target is set up, or if a numba version has
    no such check.
    """
    if 'numba.np.arraymath' in sys.modules:
        return False
    try:
        from numba.np import linalg
    except ImportError:
        return False
    if not callable(getattr(linalg, 'ensure_blas', None)):
        return False

    def ensure_blas():
        raise ImportError('scipy 0.16+ is required for linear algebra (the BLAS check is '
                          'skipped in this process: hydraulic_axis.model.jit.without_blas)')

    linalg.ensure_blas = ensure_blas
    return True
