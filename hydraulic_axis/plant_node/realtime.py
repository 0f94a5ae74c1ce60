# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Real-time step loop of the plant node (``clock_mode: realtime``).

Step k starts at the absolute deadline ``t0 + k * 1 ms`` of the steady clock, sleeping until
``spin_margin`` before it and busy-waiting the rest; late steps are caught up, never skipped
(timing and stamps are described in :mod:`hydraulic_axis.plant_node`). The loop keeps its state
and statistics in local variables: per step it reads only ``_spin_margin_ns`` and ``_dirty``,
which the executor thread may change.
"""

import time

from std_msgs.msg import Float64

from hydraulic_axis.plant_node.constants import (HIST_NS, HIST_US, READY_LATE_NS, READY_STEPS,
                                                 STEP_NS, SUBSCRIBER_CHECK_STEPS)
from hydraulic_axis.plant_node.frames import command_value
from hydraulic_axis.plant_node.health import CAVITATING
from hydraulic_axis.rosutil import WARN_PERIOD


class RealtimeLoop:
    """Mixin of :class:`~hydraulic_axis.plant_node.node.PlantNode`: the 1 kHz wall-clock loop."""

    def _run_realtime(self):
        clock = time.monotonic_ns
        sleep = time.sleep
        stop = self._stop.is_set
        take = self._take
        accept = self._accept
        command_now = self._command_now
        step = self.plant.step
        composed = self.composed
        # outputs nobody subscribes to are not published from the first step on (their first
        # subscriber gets sequence number 1: nothing it missed was ever sent)
        self._check_subscribers()
        publish = self._publisher()
        stats = self.stats
        live = self.health.live
        hist, period_hist = stats.hist, stats.period_hist
        steps = overruns = max_late = max_dev = 0
        end_steps = self._end_steps
        sample = self.plant.sample()
        self._ready()
        epoch = self.get_clock().now().nanoseconds
        sec, nanosec = divmod(epoch, 1_000_000_000)
        t0 = clock() + STEP_NS
        self._start_ns = t0
        last = 0
        deadline = t0
        try:
            while not stop():
                now = clock()
                if now < deadline:
                    remaining = deadline - now - self._spin_margin_ns
                    if remaining > 0:
                        sleep(remaining * 1e-9)
                        now = clock()
                    while now < deadline:
                        now = clock()
                late = now - deadline
                hist[late // 1000 if late < HIST_NS else HIST_US] += 1
                if late > max_late:
                    max_late = late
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
                    self.get_logger().warning(f'step loop {late * 1e-6:.1f} ms behind schedule, '
                                              f'catching up ({overruns} overruns so far)',
                                              throttle_duration_sec=WARN_PERIOD)
                if not publish(sample, sec, nanosec):
                    self._bad_output()
                if steps >= end_steps:
                    self._ended()
                    break
                if composed is not None:   # its command, in memory, for the step below
                    composed.state(sec * 1_000_000_000 + nanosec, sample, now)
                taken = take(Float64, True)
                while taken is not None:
                    accept(command_value(taken[0]), now)
                    taken = take(Float64, True)
                u = command_now(now)
                if self._dirty:
                    self._between_steps()
                    publish = self._publisher()
                if steps % SUBSCRIBER_CHECK_STEPS == 1 and self._check_subscribers(
                        sec * 1_000_000_000 + nanosec):
                    publish = self._publisher()
                sample = step(u)
                if sample.void_a or sample.void_b:
                    live[CAVITATING] += 1
                deadline += STEP_NS
                nanosec += STEP_NS
                if nanosec >= 1_000_000_000:
                    nanosec -= 1_000_000_000
                    sec += 1
        finally:
            stats.steps, stats.overruns = steps, overruns
            stats.max_late_ns, stats.max_period_dev_ns = max_late, max_dev
            stats.last_ns = last or None
