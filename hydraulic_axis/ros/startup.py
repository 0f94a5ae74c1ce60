# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The node executables' start-up: a word within a second, and SIGINT / SIGTERM honoured.

Each console script of a node (``plant_node``, ``plant_with_recorder``, ``valve_command_node``,
``recorder_node``, ``position_controller_node``) enters through :func:`run`, which imports
nothing heavy itself:

1. SIGINT and SIGTERM end the process at once with the node's status for them (0; see each
   node's ``main``), with one line saying what it was doing. Nothing exists yet that could be
   lost: no DDS participant, no bag, no message sent.
2. The node's module (rclpy, the message packages, numpy, numba) is imported and, for the
   plant, its compiled kernels are loaded from numba's cache or compiled
   (:func:`hydraulic_axis.model.warm.compile_kernels`), in a worker thread: the main thread only
   waits, so a signal is acted on within 0.1 s even while LLVM compiles in one long call.
   The node says what it does as soon as it does it: ``loading the model kernels`` at once,
   ``compiling the model kernels (...)`` the moment numba starts compiling (a cold cache: the
   first start of a copy of the package whose build did not compile them, or of an edited
   model), and how long that took.
3. The node's own ``main`` runs; its ``rclpy.init`` replaces these handlers by the node's (the
   step loop stops, the bag is closed, the statistics are logged, exit status 0).

Messages before ``rclpy.init`` go through rclpy's logger (no ``/rosout`` yet), named as the
node's will be (``<namespace>.<name>`` from the ``__ns`` / ``__node`` remappings).
"""

import importlib
import os
import signal
import sys
import threading
import time

from hydraulic_axis import interrupts

POLL = 0.1  # [s] the main thread's wake-ups while the worker prepares


def logger_name(name, argv=None):
    """The node's logger name, ``ns.name``, from ``-r __ns:=`` / ``-r __node:=`` remappings."""
    argv = sys.argv if argv is None else argv
    ns = ''
    for arg in argv:
        if arg.startswith('__ns:='):
            ns = arg[len('__ns:='):]
        elif arg.startswith('__node:='):
            name = arg[len('__node:='):]
    parts = [p for p in ns.split('/') if p]
    return '.'.join([*parts, name])


class Startup:
    """Signal handling and messages until a node's ``main`` takes over (see the module)."""

    def __init__(self, name, status=0, argv=None):
        self.name = logger_name(name, argv)
        self.status = status
        self.doing = 'starting'
        self._logger = None
        interrupts.handle(interrupts.STOP_SIGNALS, self._interrupted)

    def _interrupted(self, signum, frame):
        text = (f'{signal.Signals(signum).name} while {self.doing}: exiting with status '
                f'{self.status}')
        if self._logger is not None:
            self._logger.warning(text)
        else:
            sys.stderr.write(f'[WARN] [{time.time():.9f}] [{self.name}]: {text}\n')
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(self.status)

    def log(self, text):
        """An INFO line under the node's logger name."""
        if self._logger is None:
            import rclpy.logging   # only once a line is said (it loads rclpy); needs no init
            self._logger = rclpy.logging.get_logger(self.name)
        self._logger.info(text)

    def prepare(self, work, doing):
        """Run ``work()`` in a worker thread, the main thread waiting for signals; its result.

        An exception of ``work`` is raised here.
        """
        self.doing = doing
        result = {}
        done = threading.Event()

        def target():
            try:
                result['value'] = work()
            except BaseException as exc:  # noqa: B902 - handed to the main thread
                result['error'] = exc
            finally:
                done.set()

        threading.Thread(target=target, name='startup', daemon=True).start()
        while not done.wait(POLL):
            pass
        if 'error' in result:
            raise result['error']
        return result.get('value')


def prepare_kernels(startup):
    """Load or compile the plant's kernels, saying so (see the module docstring)."""
    from hydraulic_axis.model.jit import without_blas

    without_blas()   # the kernels use none: numba's check would import scipy.linalg
    from numba.core import event

    from hydraulic_axis.model.warm import compile_kernels

    compiling = []

    class Compiling(event.Listener):
        def on_start(self, ev):
            if not compiling:
                compiling.append(time.monotonic())
                startup.doing = 'compiling the model kernels'
                startup.log('compiling the model kernels (numba has none cached for this copy '
                            'of the package: its first start after an install that did not '
                            'compile them, or after an edit of the model; tens of seconds on a '
                            'small machine, once: later starts load them from the cache)')

        def on_end(self, ev):
            pass

    listener = Compiling()
    event.register('numba:compile', listener)
    try:
        t0 = time.monotonic()
        compile_kernels(('plant',))
    finally:
        event.unregister('numba:compile', listener)
    if compiling:
        startup.log(f'model kernels compiled in {time.monotonic() - t0:.1f} s; cached for '
                    'the next start')


def run(module, name, kernels=False):
    """Start the node of ``module`` (its ``main``), the kernels prepared first if asked;
    end the process with its exit status."""
    startup = Startup(name)
    if kernels:
        startup.log('loading the model kernels')

    def work():
        if kernels:
            prepare_kernels(startup)
            startup.doing = 'starting'
        return importlib.import_module(module)

    loaded = startup.prepare(work, 'loading the model kernels' if kernels else 'starting')
    status = loaded.main()
    # Done: a SIGINT / SIGTERM from now on (a launch shutting the other nodes down as this one
    # exits) must not turn the status into "killed by signal": CPython restores the default
    # action of every signal with a Python handler while the interpreter finalizes.
    interrupts.ignore()
    # ... and end here, every node alike: the bags are closed, the publishers flushed, the
    # nodes and the participant destroyed, the teardown watchdogs cancelled (ros.node_main).
    # What is left is the interpreter's finalization (module teardown, Fast DDS's static
    # destructors), which no watchdog covers and nothing needs (doc/ros.md, "Where the time
    # goes": its cost).
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status or 0)


def plant_node():
    return run('hydraulic_axis.nodes.plant.node', 'plant', kernels=True)


def plant_with_recorder():
    return run('hydraulic_axis.nodes.plant_with_recorder', 'plant_with_recorder', kernels=True)


def valve_command_node():
    return run('hydraulic_axis.nodes.valve_command', 'valve_command')


def recorder_node():
    return run('hydraulic_axis.nodes.recorder.main', 'recorder')


def position_controller_node():
    return run('hydraulic_axis.nodes.position_controller', 'position_controller')
