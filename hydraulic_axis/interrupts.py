# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The package's one signal policy: what SIGINT and SIGTERM do, and the one way to install it.

- **Node executables** (:mod:`hydraulic_axis.ros.startup`, :mod:`hydraulic_axis.ros.node_main`):
  while a node starts, either signal ends the process at once with the status of the moment
  (nothing to close yet); once it runs, either one sets the node's stop event (rclpy's own
  handlers are not installed: they would shut the context down before the node has drained,
  closed its bag and logged its statistics), and the exit status is 0; once ``main`` has
  returned, both are ignored, so a launch's shutdown signal cannot turn a finished node's
  status into "killed by signal".
- **Commands** (:mod:`hydraulic_axis.commands.dispatch`): SIGINT is KeyboardInterrupt, exit
  status 130, also when the process inherited SIGINT ignored (a background job: Python then
  installs no handler and ``kill -INT`` would be lost). ``replay`` takes SIGTERM alike and ends
  with 0: stopping a replay by hand is its normal end. ``fit`` and ``sweep``
  (:class:`hydraulic_axis.fit.engine.Interrupts`): the first SIGINT asks the run to stop and
  write what finished, a second one is KeyboardInterrupt; the workers of their local Dask
  cluster ignore SIGINT (the terminal sends it to the whole process group; the command stops
  them).

Python runs a handler in the main thread only; :func:`handle` installs nothing elsewhere.
"""

import contextlib
import signal
import threading

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def handle(signals, handler) -> dict:
    """Install ``handler`` (or ``signal.SIG_IGN``) for ``signals``; the previous handlers, for
    :func:`restore`. Outside the main thread nothing is installed (an empty dict)."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    return {sig: signal.signal(sig, handler) for sig in signals}


def restore(previous) -> None:
    """Put back the handlers :func:`handle` returned (None, set outside Python: the default)."""
    for sig, handler in previous.items():
        signal.signal(sig, handler if handler is not None else signal.SIG_DFL)


def ignore(signals=STOP_SIGNALS) -> dict:
    """Ignore ``signals`` from now on (a node whose ``main`` has returned)."""
    return handle(signals, signal.SIG_IGN)


def _raise_keyboard_interrupt(signum, frame):
    raise KeyboardInterrupt


@contextlib.contextmanager
def interrupting(signals=STOP_SIGNALS):
    """Within the block each of ``signals`` raises KeyboardInterrupt; afterwards the previous
    handlers are back."""
    previous = handle(signals, _raise_keyboard_interrupt)
    try:
        yield
    finally:
        restore(previous)
