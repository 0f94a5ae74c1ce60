# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``valve_command_node``: the rig's PLC program on ``valve_command`` (node ``valve_command``).

The program itself is :class:`hydraulic_axis.model.valve_program.ValveProgram`; this node only
samples it with the node clock, so it follows ``/clock`` under ``use_sim_time``.

Real (system) time: one thread of its own, the program thread, publishes; the executor (main
thread) serves only parameters and services. The program starts once ``wait_for_subscribers``
subscribers are matched on ``valve_command`` (the plant); from then on the thread publishes
``program(now - start)`` at ``rate`` (also the zeros, so the plant's watchdog stays fed) and,
in addition, exactly at every switching edge of the program: it sleeps until
:data:`EDGE_LEAD_NS` before the edge and busy-waits the rest, so an edge lands on its scheduled
time independent of ``rate``; an edge published more than 1 ms (one plant step) late is warned
about and counted. The thread asks for SCHED_FIFO (``thread_priority``, default 50, said once in
the log whether it got it), so other processes delay neither the wake-up nor the busy wait.
Objects allocated at start-up are frozen out of the garbage collector's reach (``gc.freeze``),
so that no full collection delays an edge. (Publishing from rclpy timers instead cost the
executor's wait-set rebuild at every wake: several times the publishing itself.)

Simulated time (``use_sim_time: true``): the node answers every ``/clock`` message with exactly
one command, the program's value at that clock time. The program starts at the first ``/clock``
received once ``wait_for_subscribers`` subscribers are matched (until then the first ``/clock``
stays unanswered, which holds the plant's simulated time, so a recorder started beside the
plant misses nothing: count it in ``wait_for_subscribers``). This is the lockstep the plant's
simulated-clock mode relies on for deterministic runs; see :mod:`hydraulic_axis.nodes.plant`.

After the program's end the valve stays closed; with ``shutdown_when_done`` the node exits
(status 0) ``hold_time`` seconds of node time after the end.
"""

import gc
import struct
import threading
import time

import rclpy
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64

from hydraulic_axis.errors import EXIT_OK
from hydraulic_axis.model.valve_program import DIRECTIONS, ValveProgram
from hydraulic_axis.ros.conventions import time_ns
from hydraulic_axis.ros.interface import CLOCK, CLOCK_SUBSCRIPTION_QOS, COMMAND_QOS, VALVE_COMMAND
from hydraulic_axis.ros.node_main import NodeMain
from hydraulic_axis.ros.parameters import declare, NodeParam
from hydraulic_axis.ros.util import (ManualCallbackGroup, priority_param, set_fifo_priority,
                                     set_timer_slack, SubscriptionWaiter)

EDGE_LEAD_NS = 1_000_000  # the program thread wakes this early for an edge, then busy-waits [ns]
# std_msgs/Float64 serialized (little-endian CDR: encapsulation header, then the double),
# published as bytes: rclpy's conversion of a message object costs more than the publish
CDR_LE = b'\x00\x01\x00\x00'
_FLOAT64 = struct.Struct('<4sd')
SLEEP_MAX = 0.05   # [s] the program thread's waits up to this long are plain sleeps
SERVE_TIMEOUT = 0.5   # [s] the executor's turn (SIGINT / SIGTERM noticed within this)
EDGE_TOLERANCE_NS = 1_000_000  # an edge published later than this (one plant step) is warned


PARAMETERS = (
    NodeParam('start_delay', float, 1.0, min=0.0, max=3600.0, read_only=True,
              description='closed time before the first pulse [s]'),
    NodeParam('on_time', float, 1.0, min=1e-3, max=3600.0, read_only=True,
              description='length of one pulse [s]'),
    NodeParam('pause', float, 1.0, min=0.0, max=3600.0, read_only=True,
              description='closed time between two pulses [s]'),
    NodeParam('repetitions', int, 1, min=1, max=100000, read_only=True,
              description='number of pulses [-]'),
    NodeParam('amplitude', float, 1.0, min=0.0, max=1.0, read_only=True,
              description='valve opening during a pulse, 0 < a <= 1 [-]'),
    NodeParam('direction', str, 'extend', choices=DIRECTIONS, read_only=True,
              description='pulse sign: extend (+), retract (-), alternate (+, -, ...)'),
    NodeParam('ramp_time', float, 0.0, min=0.0, max=1800.0, read_only=True,
              description='linear ramp at each pulse edge (proportional valve), 0 = step [s]'),
    NodeParam('rate', float, 100.0, min=1.0, max=1000.0, read_only=True,
              description='publish rate in real time (also the zeros) [Hz]'),
    NodeParam('wait_for_subscribers', int, 1, min=0, max=1000, read_only=True,
              description='start the program once this many subscribers are matched on '
                          'valve_command (plant, recorder, ...) [-]'),
    NodeParam('shutdown_when_done', bool, False, read_only=True,
              description='exit (status 0) hold_time after the program has ended'),
    NodeParam('hold_time', float, 1.0, min=0.0, max=3600.0, read_only=True,
              description='valve kept closed after the end before the exit [s]'),
    priority_param('the program thread (it publishes the commands and edges)'),
)
PROGRAM_FIELDS = ('start_delay', 'on_time', 'pause', 'repetitions', 'amplitude', 'direction',
                  'ramp_time')


class ValveCommandNode(Node):
    """Publishes the PLC program; see the module docstring for the two time bases."""

    def __init__(self, **kwargs):
        super().__init__('valve_command', **kwargs)
        p = declare(self, PARAMETERS)
        self.program = ValveProgram(**{k: p[k] for k in PROGRAM_FIELDS})
        self.rate = p['rate']
        self.wait_for_subscribers = p['wait_for_subscribers']
        self.shutdown_when_done = p['shutdown_when_done']
        self.hold_time = p['hold_time']
        self.thread_priority = p['thread_priority']
        self.sim_time = self.get_parameter('use_sim_time').value
        self.done = threading.Event()
        self.on_done = None   # called once done is set (from the publishing thread)
        self._stop = threading.Event()
        self.start_ns = None
        self.published = 0
        self.late_edges = 0
        self._last_clock_ns = None
        self._announced_end = False
        self.pub = self.create_publisher(Float64, VALVE_COMMAND, COMMAND_QOS)
        if self.sim_time:
            self._clock_sub = self.create_subscription(
                Clock, CLOCK, lambda msg: None, CLOCK_SUBSCRIPTION_QOS,
                callback_group=ManualCallbackGroup())
            self._thread = threading.Thread(target=self._clock_loop, name='clock', daemon=True)
        else:
            self._thread = threading.Thread(target=self._program_loop, name='program',
                                            daemon=True)
        edges = ', '.join(f'{t:g} s -> {v:+g}' for t, v in self.program.edges())
        pace = 'simulated time: one command per /clock' if self.sim_time else f'{self.rate:g} Hz'
        self.get_logger().info(
            f'{self.program!r}; edges {edges}; end at {self.program.end_time:g} s; {pace}')

    def _now_ns(self):
        return self.get_clock().now().nanoseconds

    def _start(self, now_ns):
        self.start_ns = now_ns
        self.get_logger().info(f'program started at t = {now_ns * 1e-9:.6f} s (node clock)')

    def _publish(self, now_ns):
        t = (now_ns - self.start_ns) * 1e-9
        self.pub.publish(_FLOAT64.pack(CDR_LE, float(self.program(t))))
        self.published += 1
        if t >= self.program.end_time:
            if not self._announced_end:
                self._announced_end = True
                self.get_logger().info(f'program ended at t = {t:.3f} s: valve closed')
            if self.shutdown_when_done and t >= self.program.end_time + self.hold_time:
                self.done.set()
                if self.on_done is not None:
                    self.on_done()

    def _program_loop(self):
        """Real time: publish at ``rate`` and at every edge until done or stopped."""
        set_timer_slack()
        set_fifo_priority(self.thread_priority, self.get_logger(), 'program thread')
        now_ns = time.time_ns   # the node clock is system time here
        wait = self._wait
        while self.pub.get_subscription_count() < self.wait_for_subscribers:
            if wait(0.01):
                return
        start = now_ns()
        self._start(start)
        period = int(round(1e9 / self.rate))
        edges = [start + int(round(t * 1e9)) for t, _ in self.program.edges()]
        tick = start
        while not self.done.is_set():
            edge = edges[0] if edges else None
            target = tick if edge is None or tick < edge else edge
            ahead = target - now_ns() - (EDGE_LEAD_NS if target == edge else 0)
            if ahead > 0 and wait(ahead * 1e-9):
                return
            if target == edge:
                woke = now = now_ns()
                while now < edge:
                    now = now_ns()
                self._publish(now)
                edges.pop(0)
                self._check_edge(edge, woke, now_ns())
            else:
                now = now_ns()
                self._publish(now)
            while tick <= now:   # the ticks missed while late are not sent late
                tick += period

    def _wait(self, timeout):
        """Sleep ``timeout`` [s]; True when stopped. Short waits are plain sleeps (a
        ``threading.Event`` wait costs twice as much CPU per wake-up), longer ones wait on the
        stop event."""
        if timeout <= SLEEP_MAX:
            time.sleep(timeout)
            return self._stop.is_set()
        return self._stop.wait(timeout)

    def _check_edge(self, edge, woke, sent):
        """Count and warn about an edge published more than one plant step late."""
        late = sent - edge
        if late > EDGE_TOLERANCE_NS:
            self.late_edges += 1
            self.get_logger().warning(
                f'edge at {(edge - self.start_ns) * 1e-9:g} s published {late * 1e-6:.2f} ms '
                f'late (woke {(woke - edge + EDGE_LEAD_NS) * 1e-6:.2f} ms late)')

    def start(self):
        """Start the thread that publishes: the program thread (real time) or the clock thread
        (simulated time)."""
        gc.collect()
        gc.freeze()
        self._thread.start()

    def stop(self):
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)

    def _clock_loop(self):
        """Answer every /clock message with one command (simulated time, lockstep)."""
        waiter = SubscriptionWaiter(self._clock_sub, self.context)
        handle = self._clock_sub.handle
        pending = None
        try:
            while not self._stop.is_set() and not self.done.is_set():
                if pending is not None and self.start_ns is None and \
                        self.pub.get_subscription_count() < self.wait_for_subscribers:
                    if waiter.wait(0.005):
                        with handle:
                            taken = handle.take_message(Clock, False)
                        if taken is not None:
                            pending = taken[0]
                    time.sleep(0.001)
                    continue
                if pending is not None:
                    self._on_clock(pending)
                    pending = None
                if not waiter.wait(0.05):
                    continue
                with handle:
                    taken = handle.take_message(Clock, False)
                if taken is not None:
                    pending = taken[0]
                else:
                    time.sleep(1e-4)  # never spin on a wait set that reports ready with nothing
        except Exception as exc:  # noqa: B902 - a shut-down context ends the loop
            if not self._stop.is_set() and rclpy.ok(context=self.context):
                self.get_logger().error(f'clock loop failed: {exc!r}')
                raise

    def _on_clock(self, msg):
        now = time_ns(msg.clock)
        if self.start_ns is None:
            self._start(now)
        self._check_grid(now)
        self._publish(now)

    def _check_grid(self, now_ns):
        """Warn when a program edge falls between two /clock ticks (it lands on the later)."""
        last, self._last_clock_ns = self._last_clock_ns, now_ns
        if last is None:
            return
        a = (last - self.start_ns) * 1e-9
        b = (now_ns - self.start_ns) * 1e-9
        for t, _ in self.program.edges():
            if a + 1e-9 < t < b - 1e-9:
                self.get_logger().warning(
                    f'program edge at {t:g} s lies between /clock ticks {a:.6f} s and {b:.6f} s'
                    f": applied at {b:.6f} s (set the plant's sync_period to a divisor)")


class ValveCommandMain(NodeMain):
    """Run until the program is done (``shutdown_when_done``) or SIGINT/SIGTERM; EXIT_OK."""

    name = 'valve_command'

    def build(self, stop):
        self.nodes.append(ValveCommandNode())

    def serve(self, stop):
        node = self.nodes[0]
        node.on_done = self.executor.wake   # the program's end wakes the loop below at once
        node.start()
        # the executor serves parameters only: a long timeout costs nothing but the delay to
        # notice SIGINT / SIGTERM (each turn rebuilds rclpy's wait set in Python)
        while not stop.is_set() and not node.done.is_set() and rclpy.ok():
            self.executor.spin_once(timeout_sec=SERVE_TIMEOUT)
        if node.done.is_set():
            node.get_logger().info(f'done: {node.published} commands published'
                                   + (f', {node.late_edges} edges late' if node.late_edges else '')
                                   + '; exiting')
        return EXIT_OK

    def finish(self, status):
        node = self.nodes[0]
        node.stop()
        return status, [node.pub]


def main(args=None):
    """The ``valve_command_node`` executable (:class:`ValveCommandMain`)."""
    return ValveCommandMain().run(args)


if __name__ == '__main__':
    raise SystemExit(main())
