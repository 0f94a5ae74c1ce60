# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Real-time step loop of the plant node (``clock_mode: realtime``).

Step k starts at the absolute deadline ``t0 + k * 1 ms`` of the steady clock, sleeping until
``spin_margin`` before it and busy-waiting the rest. The loop keeps its state and statistics in
local variables: per step it reads only ``_spin_margin_ns`` and ``_dirty``, which the executor
thread may change, and writes the few counters ``/diagnostics`` reads (``PlantHealth.live``).

Late steps (doc/ros.md, "Real time and overload")
------------------------------------------------
- A step that starts late is computed at once, so a short stall is caught up in a burst of
  back-to-back steps; their stamps stay ``epoch + k * 1 ms``. A step that starts more than
  :data:`LAG_WARN_NS` late is a *late step*: counted, and warned about while it happens (at most
  every ``WARN_PERIOD``, with the lag).
- Commands are applied in plant time, also in a burst: a command takes effect from the first
  step whose deadline (in system time) is not before the command was sent (:func:`sent_ns`:
  the publisher's ``source_timestamp``, or the reception if that is earlier, a publisher whose
  clock runs ahead), not from the step that happened to take it. A stall therefore does not
  move a valve edge in plant time; on time, the two are the same step. (The reception time
  alone would not do: a stalled plant's middleware threads stall with it, and stamp what was
  sent during the stall only when they run again.)
- A lag beyond ``max_catch_up`` is not caught up: the whole periods of it are skipped. The plant's
  stamps go on 1 ms apart without a gap (the model is never stepped over a longer interval), so
  its time falls behind the wall clock by the skipped amount (``slipped``), said in the log, the
  statistics and ``/diagnostics`` (ERROR). Commands keep their place relative to the deadlines.
- Asked to stop (SIGINT / SIGTERM), the loop first computes the steps whose deadlines have passed
  (at full speed, without waiting): a lagging plant has simulated everything up to the moment of
  the request before it ends, so a launch that stops the plant after the valve program's end
  records the whole program.
"""

from collections import deque
import time

from std_msgs.msg import Float64

from hydraulic_axis.nodes.plant.constants import (CATCH_UP_WAIT_NS, HIST_NS, HIST_US, LAG_WARN_NS,
                                                  READY_LATE_NS, READY_STEPS, SEVERE_LAG_NS,
                                                  STEP_NS, SUBSCRIBER_CHECK_STEPS)
from hydraulic_axis.nodes.plant.frames import command_value
from hydraulic_axis.nodes.plant.health import LATE_STEPS, PERIOD_MAX_LATE, SLIPPED
from hydraulic_axis.ros.util import Throttled


def sent_ns(info):
    """When a taken message was sent, in this machine's system time [ns] (0: unknown).

    ``info``: the message info of ``take_message``. The source timestamp, unless the reception
    is earlier (the publisher's clock is ahead of ours) or the middleware gave none.
    """
    sent, received = info['source_timestamp'], info['received_timestamp']
    return received if received and (not sent or received < sent) else sent


class LagReport:
    """What the log says of a plant running late: one episode is the run of steps more than
    :data:`LAG_WARN_NS` late. Its start is warned about with the lag, a long one every
    ``WARN_PERIOD`` while it lasts, and its end with the largest lag and the steps it took;
    starts and ends at most once a second each (the ones held back are counted in the next),
    except those of a lag of :data:`SEVERE_LAG_NS` or more, which are always said."""

    def __init__(self, logger):
        self._start = Throttled(logger, period=1.0)
        self._still = Throttled(logger)
        self._end = Throttled(logger, period=1.0)
        self._severe = Throttled(logger, period=0.0)
        self._since = self._largest = self._steps = 0

    def begin(self, step, late_ns):
        self._since, self._largest, self._steps = step, late_ns, 0
        self._still.restart()
        say = self._severe if late_ns >= SEVERE_LAG_NS else self._start
        say(lambda: f'step loop {late_ns * 1e-6:.1f} ms behind schedule at plant time '
                    f'{(step - 1) * 1e-3:.3f} s: catching up')

    def late(self, late_ns):
        self._steps += 1
        if late_ns > self._largest:
            self._largest = late_ns
        self._still(lambda: f'step loop still {late_ns * 1e-6:.1f} ms behind schedule, '
                            f'{self._steps} steps late in this episode')

    def end(self, step, total):
        largest, since, steps = self._largest, self._since, self._steps
        say = self._severe if largest >= SEVERE_LAG_NS else self._end
        say(lambda: (
            f'step loop back on schedule at plant time {(step - 1) * 1e-3:.3f} s, after '
            f'{(step - since) * 1e-3:.3f} s behind (largest lag {largest * 1e-6:.1f} ms, '
            f'{steps} steps more than {LAG_WARN_NS * 1e-6:g} ms late; {total} so far)'))


class RealtimeLoop:
    """Mixin of :class:`~hydraulic_axis.nodes.plant.node.PlantNode`: the 1 kHz wall-clock loop."""

    def _run_realtime(self):
        clock = time.monotonic_ns
        sleep = time.sleep
        stop = self._stop.is_set
        axes = self.axes
        step = self.model.step
        composed = self.composed
        max_catch_up = self._max_catch_up_ns
        lag = LagReport(self.get_logger())
        lagging = False
        self._error_slip = Throttled(self.get_logger(), 'error')
        # outputs nobody subscribes to are not published from the first step on (their first
        # subscriber gets sequence number 1: nothing it missed was ever sent)
        self._check_subscribers()
        publish = self._publisher()
        stats = self.stats
        live = self.health.live
        hist, period_hist = stats.hist, stats.period_hist
        steps = overruns = late_steps = max_late = max_dev = slipped = slips = 0
        end_steps = self._end_steps
        samples = self.model.samples()
        epoch = self.get_clock().now().nanoseconds
        sec, nanosec = divmod(epoch, 1_000_000_000)
        t0 = clock() + STEP_NS
        # steady clock -> system time (the time base of the commands' send stamps)
        to_system = time.time_ns() - clock()
        self._start_ns = t0
        last = 0
        deadline = t0
        stop_at = None    # steady time of the stop request: steps due before it are computed
        # per axis: (take, accept, commands taken not yet due: sent after this step's deadline)
        inputs = [(axis._take, axis._accept, deque()) for axis in axes]
        command_nows = [axis._command_now for axis in axes]
        await_commands = self._await_commands
        try:
            while True:
                if stop_at is None and stop():
                    stop_at = clock()
                now = clock()
                if now < deadline:
                    if stop_at is not None:
                        break   # every step due before the stop request is computed
                    remaining = deadline - now - self._spin_margin_ns
                    if remaining > 0:
                        sleep(remaining * 1e-9)
                        now = clock()
                    while now < deadline:
                        now = clock()
                late = now - deadline
                if late > max_catch_up:   # skip the whole periods of the lag (see above)
                    if late > max_late:   # the lag as it was, in the account
                        max_late = late
                    if late > live[PERIOD_MAX_LATE]:
                        live[PERIOD_MAX_LATE] = late
                    skip = late // STEP_NS * STEP_NS
                    deadline += skip
                    late -= skip
                    slipped += skip
                    slips += 1
                    live[SLIPPED] = slipped
                    self._skipped(skip, slipped, stop_at is not None)
                hist[late // 1000 if late < HIST_NS else HIST_US] += 1
                if late > max_late:
                    max_late = late
                if late > live[PERIOD_MAX_LATE]:
                    live[PERIOD_MAX_LATE] = late
                if last:
                    dev = now - last - STEP_NS
                    if dev < 0:
                        dev = -dev
                    period_hist[dev // 1000 if dev < HIST_NS else HIST_US] += 1
                    if dev > max_dev:
                        max_dev = dev
                else:
                    stats.first_ns = now
                last = now
                steps += 1
                if steps == READY_STEPS:   # the first second after "plant ready"
                    stats.ready_max_late_ns = max_late
                    stats.ready_late_steps = sum(hist[READY_LATE_NS // 1000:])
                if late > STEP_NS:
                    overruns += 1
                if late > LAG_WARN_NS:
                    late_steps += 1
                    live[LATE_STEPS] = late_steps
                    if not lagging:
                        lagging = True
                        lag.begin(steps, late)
                        await_commands(inputs, now + to_system)
                    lag.late(late)
                elif lagging:
                    lagging = False
                    lag.end(steps, late_steps)
                if not publish(samples, sec, nanosec):
                    self._bad_output()
                if steps >= end_steps:
                    self._ended()
                    break
                for controller, index in composed:   # its command, in memory, for the step
                    controller.state(sec * 1_000_000_000 + nanosec, samples[index], now)
                # the commands sent before this step's deadline, in order
                due = deadline + to_system
                for take, accept, queued in inputs:
                    while True:
                        if not queued:
                            taken = take(Float64, True)
                            if taken is None:
                                break
                            queued.append(taken)
                        if sent_ns(queued[0][1]) > due:
                            break
                        accept(command_value(queued.popleft()[0]), deadline)
                us = [command_now(deadline) for command_now in command_nows]
                if self._dirty:
                    self._between_steps()
                    publish = self._publisher()
                if steps % SUBSCRIBER_CHECK_STEPS == 1 and self._check_subscribers(
                        sec * 1_000_000_000 + nanosec):
                    publish = self._publisher()
                samples = step(us)
                for axis, sample in zip(axes, samples):
                    if sample.void_a or sample.void_b:
                        axis.cavitating += 1
                deadline += STEP_NS
                nanosec += STEP_NS
                if nanosec >= 1_000_000_000:
                    nanosec -= 1_000_000_000
                    sec += 1
        finally:
            stats.steps, stats.overruns = steps, overruns
            stats.late_steps, stats.slipped_ns, stats.slips = late_steps, slipped, slips
            stats.max_late_ns, stats.max_period_dev_ns = max_late, max_dev
            stats.last_ns = last or None
            stats.last_stamp_ns = epoch + (steps - 1) * STEP_NS if steps else None
            stats.stop_catch_up_ns = (clock() - stop_at) if stop_at is not None else None

    def _await_commands(self, inputs, since_ns):
        """Before a catch-up: take commands until one sent at or after ``since_ns`` (system
        time) has come on every axis's input, for at most :data:`CATCH_UP_WAIT_NS` in all.

        ``inputs``: per axis (take, accept, queue of the commands taken, not yet due).

        After a stall of the whole process, the middleware's threads deliver what was sent
        meanwhile only once they run again; a burst computed at once would pass those commands'
        times before they are there (doc/ros.md, "Real time and overload"). A publisher delivers
        in order, so a command sent after the stall means the earlier ones are all taken. Only
        while a command publisher is matched; a silent one costs the wait once per episode.
        """
        end = time.monotonic_ns() + CATCH_UP_WAIT_NS
        for axis, (take, _, queued) in zip(self.axes, inputs):
            if axis.sub_command is None or not axis.sub_command.get_publisher_count():
                continue
            if queued and sent_ns(queued[-1][1]) >= since_ns:
                continue
            while True:
                taken = take(Float64, True)
                if taken is not None:
                    queued.append(taken)
                    if sent_ns(taken[1]) >= since_ns:
                        break
                    continue
                remaining = end - time.monotonic_ns()
                if remaining <= 0:
                    return
                self._waiter.wait(remaining * 1e-9)

    def _skipped(self, skip_ns, total_ns, stopping):
        """Say that the loop skipped ``skip_ns`` of lag (``max_catch_up``)."""
        self._error_slip(lambda: (
            f'step loop {skip_ns * 1e-6:.0f} ms behind schedule, more than max_catch_up '
            f'{self._max_catch_up_ns * 1e-6:g} ms: not caught up; plant time now '
            f'{total_ns * 1e-6:.0f} ms behind the wall clock'
            + (' (while stopping)' if stopping else '')))
