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

import time

from std_msgs.msg import Float64

from hydraulic_axis.plant_node.constants import (HIST_NS, HIST_US, LAG_WARN_NS, READY_LATE_NS,
                                                 READY_STEPS, STEP_NS, SUBSCRIBER_CHECK_STEPS)
from hydraulic_axis.plant_node.frames import command_value
from hydraulic_axis.plant_node.health import CAVITATING, LATE_STEPS, PERIOD_MAX_LATE, SLIPPED
from hydraulic_axis.rosutil import Throttled


def sent_ns(info):
    """When a taken message was sent, in this machine's system time [ns] (0: unknown).

    ``info``: the message info of ``take_message``. The source timestamp, unless the reception
    is earlier (the publisher's clock is ahead of ours) or the middleware gave none.
    """
    sent, received = info['source_timestamp'], info['received_timestamp']
    return received if received and (not sent or received < sent) else sent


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
        max_catch_up = self._max_catch_up_ns
        warn_lag = Throttled(self.get_logger())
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
        sample = self.plant.sample()
        self._ready()
        epoch = self.get_clock().now().nanoseconds
        sec, nanosec = divmod(epoch, 1_000_000_000)
        t0 = clock() + STEP_NS
        # a deadline of the steady clock in system time (commands' reception stamps)
        to_system = time.time_ns() - clock()
        self._start_ns = t0
        last = 0
        deadline = t0
        stop_at = None    # steady time of the stop request: steps due before it are computed
        held = None       # a command taken early: received after the deadline of this step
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
                        warn_lag(lambda: (
                            f'step loop {late * 1e-6:.1f} ms behind schedule (plant time '
                            f'{(steps - 1) * 1e-3:.3f} s), catching up; {late_steps} steps '
                            f'more than {LAG_WARN_NS * 1e-6:g} ms late so far, the largest lag '
                            f'{max_late * 1e-6:.1f} ms'))
                if not publish(sample, sec, nanosec):
                    self._bad_output()
                if steps >= end_steps:
                    self._ended()
                    break
                if composed is not None:   # its command, in memory, for the step below
                    composed.state(sec * 1_000_000_000 + nanosec, sample, now)
                # the commands received before this step's deadline, in order
                due = deadline + to_system
                if held is None:
                    held = take(Float64, True)
                while held is not None and sent_ns(held[1]) <= due:
                    accept(command_value(held[0]), deadline)
                    held = take(Float64, True)
                u = command_now(deadline)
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
            stats.late_steps, stats.slipped_ns, stats.slips = late_steps, slipped, slips
            stats.max_late_ns, stats.max_period_dev_ns = max_late, max_dev
            stats.last_ns = last or None
            stats.last_stamp_ns = epoch + (steps - 1) * STEP_NS if steps else None
            stats.stop_catch_up_ns = (clock() - stop_at) if stop_at is not None else None

    def _skipped(self, skip_ns, total_ns, stopping):
        """Say that the loop skipped ``skip_ns`` of lag (``max_catch_up``)."""
        self._error_slip(lambda: (
            f'step loop {skip_ns * 1e-6:.0f} ms behind schedule, more than max_catch_up '
            f'{self._max_catch_up_ns * 1e-6:g} ms: not caught up; plant time now '
            f'{total_ns * 1e-6:.0f} ms behind the wall clock'
            + (' (while stopping)' if stopping else '')))
