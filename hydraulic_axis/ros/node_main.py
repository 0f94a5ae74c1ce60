# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The one skeleton of every node executable's ``main``: start, serve, stop, exit status.

:class:`NodeMain` is what ``plant_node``, ``position_controller_node``, ``valve_command_node``,
``recorder_node`` and ``plant_with_recorder`` share; each subclass fills in what is its own:

- :meth:`NodeMain.build` creates the nodes (appending each to ``self.nodes`` as soon as it
  exists, so that a failure in a later one still stops and destroys the earlier ones);
- :meth:`NodeMain.serve` runs in the main thread until the node is done or ``stop`` is set
  (SIGINT / SIGTERM, :func:`hydraulic_axis.ros.util.init_with_stop_event`) and returns the
  status;
- :meth:`NodeMain.finish` is the node's own shutdown (stop its threads, close its files, log
  its statistics) and returns the status and the publishers to flush before the exit.

The skeleton does the rest in one order for all: the ROS arguments checked (every
``--params-file`` exists and is YAML, :func:`hydraulic_axis.ros.parameters.check_params_files`; an
argument rcl refuses is one line too), ``rclpy.init`` without rclpy's signal handlers, the
nodes built and every parameter override checked against what the process's nodes declare
(:func:`hydraulic_axis.ros.parameters.check_overrides`) before anything is served, one executor
with every node, the exit statuses of :mod:`hydraulic_axis.errors` (``EXIT_OK``;
``EXIT_USAGE`` for a :class:`~hydraulic_axis.errors.UserError`, one error line;
``EXIT_FAILURE`` for one of :attr:`NodeMain.failures` or a node that reports its work failed),
flushing the publishers, the teardown watchdog
(:func:`hydraulic_axis.ros.util.exit_if_teardown_hangs`, also the one that needs no GIL),
:meth:`NodeMain.release`, the executor's shutdown and the nodes' destruction (last created
first), ``rclpy.try_shutdown``, the watchdog cancelled.
"""

import sys
import threading

from hydraulic_axis.errors import EXIT_FAILURE, EXIT_OK, EXIT_USAGE, UserError
from hydraulic_axis.ros.parameters import check_overrides, check_params_files
from hydraulic_axis.ros.util import (DEFAULT_FIFO_PRIORITY, exit_if_teardown_hangs,
                                     flush_publishers, init_with_stop_event,
                                     middleware_scheduling, set_fifo_priority,
                                     set_normal_scheduling, spin_until_shutdown)


SIGNAL_POLL = 0.25   # [s] the main thread of a stepping node looks for signals this often


class NodeMain:
    """The skeleton (see the module docstring); :meth:`run` is the executable's ``main``."""

    #: logger of an error before the node exists (a bad parameter)
    name = 'node'
    #: ``sys.setswitchinterval`` while the nodes run (None: Python's default); the nodes that
    #: step or publish edges hand the GIL over every 0.1 ms
    switch_interval = 1e-4
    #: exception types that end the node with EXIT_FAILURE and one error line
    failures = ()

    def __init__(self):
        self.nodes = []
        self.executor = None
        self._spinner = None

    # --- the parts of each node ---------------------------------------------------------

    def build(self, stop):
        """Create the nodes, appending each to ``self.nodes`` as soon as it exists."""
        raise NotImplementedError

    def serve(self, stop):
        """Run until done or ``stop`` is set; the exit status."""
        raise NotImplementedError

    def finish(self, status):
        """The node's own shutdown: ``(status, publishers to flush)``."""
        return status, []

    def release(self):
        """What the nodes give up before the teardown, with the watchdog armed (the
        recorder's subscriptions)."""

    def log_failure(self, exc):
        """One error line for an exception of :attr:`failures`."""
        self.nodes[0].get_logger().error(str(exc))

    # --- shared helpers -----------------------------------------------------------------

    def spin_in_background(self, stop, priority=0, logger=None):
        """Spin the executor in a thread of its own until shutdown (then ``stop`` is set);
        ``priority`` > 0: that thread asks for SCHED_FIFO ``priority`` (said in ``logger``)."""
        self._spinner = threading.Thread(target=spin_until_shutdown,
                                         args=(self.executor, stop, priority, logger),
                                         name='executor', daemon=True)
        self._spinner.start()

    def set_middleware_scheduling(self):
        """Say what the middleware's event and reception threads run with (the package's
        Fast DDS profile asks for SCHED_FIFO where permitted), back to normal scheduling if
        the node asks for that (``thread_priority`` 0):
        :func:`~hydraulic_axis.ros.util.middleware_scheduling`."""
        node = self.nodes[0]
        middleware_scheduling(getattr(node, 'thread_priority', DEFAULT_FIFO_PRIORITY) > 0,
                              node.get_logger())

    # --- the skeleton -------------------------------------------------------------------

    def run(self, args=None):
        """Start, serve, stop; the exit status (:mod:`hydraulic_axis.errors`)."""
        import rclpy
        from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

        from rclpy.impl.implementation_singleton import rclpy_implementation

        RCLError = rclpy_implementation.RCLError   # what rclpy.init raises for bad arguments

        try:
            check_params_files(sys.argv if args is None else args)
            stop = init_with_stop_event(args)
        except (UserError, RCLError) as exc:
            rclpy.logging.get_logger(self.name).error(one_line(exc))
            return EXIT_USAGE
        if self.switch_interval is not None:
            sys.setswitchinterval(self.switch_interval)
        status = EXIT_OK
        watchdog = None
        try:
            self.build(stop)
            check_overrides(self.nodes)
            self.set_middleware_scheduling()
            self.executor = SingleThreadedExecutor()
            for node in self.nodes:
                self.executor.add_node(node)
            status = self.serve(stop)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        except UserError as exc:
            rclpy.logging.get_logger(self.name).error(str(exc))
            status = EXIT_USAGE
        except self.failures as exc:
            self.log_failure(exc)
            status = EXIT_FAILURE
        finally:
            if self.nodes:
                status, publishers = self.finish(status)
                flush_publishers(publishers, warn=self.nodes[0].get_logger().warning)
                # everything of value is done: a DDS teardown that hangs must not hold the exit
                watchdog = exit_if_teardown_hangs(status, hard=True)
                self.release()
            if self.executor is not None:
                self.executor.shutdown()
            if self._spinner is not None:
                self._spinner.join(timeout=5.0)
            for node in reversed(self.nodes):
                node.destroy_node()
            rclpy.try_shutdown()
            if watchdog is not None:
                watchdog.cancel()
        return status


def one_line(exc):
    """A UserError's message, or rcl's refusal of the ROS arguments without its source lines
    (``failed to initialize rcl: Couldn't parse ...: ..., at /project/src/...``)."""
    import re

    text = str(exc)
    text = re.sub(r'(, at \S+:\d+)+', '', text)
    text = ' '.join(text.split())
    if not isinstance(exc, UserError):
        text = f'the ROS arguments: {text}'
    return text


def executor_priority(node):
    """SCHED_FIFO priority for the executor thread of a stepping ``node``: one below the
    priority its stepping thread asks for (``node.thread_priority``; 0: none)."""
    return max(getattr(node, 'thread_priority', 0) - 1, 0)


class SteppingThread:
    """Mixin of a node with a stepping thread of its own (the plant, the position controller).

    :meth:`start`, :meth:`stop`, ``failed`` and ``on_exit`` as :class:`SteppingNodeMain` uses
    them. The node calls :meth:`_init_stepping` in its constructor and implements
    ``_run_loop()``, the thread's work; an exception escaping it while the node runs is logged
    (``<what> failed: ...``), sets ``failed`` (exit status EXIT_FAILURE) and is raised on; in
    every case the thread calls ``on_exit()`` at its end (the main thread wakes up).
    """

    def _init_stepping(self, thread_name, what):
        self._stop = threading.Event()
        self.failed = False
        self.on_exit = lambda: None
        self._what = what
        self._thread = threading.Thread(target=self._stepping, name=thread_name, daemon=True)

    def start(self):
        self._thread.start()

    def stop(self):
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)

    def _stepping(self):
        import rclpy

        try:
            self._run_loop()
        except Exception as exc:  # noqa: B902 - a shut-down context ends the loop
            if not self._stop.is_set() and rclpy.ok(context=self.context):
                self.failed = True
                self.get_logger().error(f'{self._what} failed: {exc!r}')
                raise
        finally:
            self.on_exit()


class SteppingNodeMain(NodeMain):
    """A node with a stepping thread of its own (the plant, the position controller).

    ``make_node()`` builds the node (``start()``, ``stop()``, ``failed``, ``on_exit``, and
    optionally ``composed_nodes``: nodes it built in this process, spun and destroyed with it);
    the executor spins in a thread of its own and wakes only for services, parameters and
    timers, while the main thread sleeps until SIGINT / SIGTERM or the end of the stepping
    loop. After ``stop()``, ``finish_node(node)`` does the node's own shutdown (statistics, a
    last message) and returns the publishers to flush. Exit status EXIT_FAILURE when the
    stepping loop failed.
    """

    def __init__(self, make_node, name, finish_node):
        super().__init__()
        self.make_node = make_node
        self.name = name
        self.finish_node = finish_node

    def build(self, stop):
        node = self.make_node()
        self.nodes.append(node)
        node.on_exit = stop.set
        self.nodes.extend(getattr(node, 'composed_nodes', ()))   # e.g. a controller

    def serve(self, stop):
        node = self.nodes[0]
        # the executor thread shares the GIL with the stepping thread: at normal scheduling a
        # busy neighbour could preempt it while it holds the GIL and so stall a SCHED_FIFO step
        # (a priority inversion); it runs one priority below the stepping thread instead, and
        priority = executor_priority(node)
        self.spin_in_background(stop, priority, node.get_logger())
        node.start()
        # so does this thread, which wakes for signals (below) and then holds the GIL too, while
        # the node runs (its shutdown, flush and teardown after it run with normal scheduling)
        fifo = set_fifo_priority(priority)
        # bounded waits: Python runs a signal's handler in the main thread only when that thread
        # runs, and a SIGINT the kernel hands to another thread (after a SIGSTOP, the first to
        # run again: the SCHED_FIFO stepping thread) would not wake an unbounded wait
        try:
            while not stop.wait(SIGNAL_POLL):
                pass
        finally:
            if fifo:
                set_normal_scheduling()
        return EXIT_FAILURE if node.failed else EXIT_OK

    def finish(self, status):
        node = self.nodes[0]
        node.stop()
        return status, self.finish_node(node)
