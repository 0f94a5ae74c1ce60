# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Simulated-clock step loop of the plant node (``clock_mode: simulated``): lockstep, flow control.

The clock owner (``clock_owner: true``, the default) owns time (starting at 0) and publishes
``/clock`` every ``sync_period``; at every sync point it waits for one answer of every matched
``valve_command`` publisher and for one report of every follower plant on ``/clock_lockstep``
(the protocol and its determinism are described in :mod:`hydraulic_axis.nodes.plant`). A
follower (``clock_owner: false``, a second axis in its own namespace) publishes no ``/clock``:
it steps each interval once the owner has published its end on ``/clock`` and reports every
sync point it reached, so every plant of the domain runs in lockstep under one clock.

Flow control: every ``ack_window`` steps (a multiple of the sync period, at most the output
history depth) the loop waits at a sync point until every reliable reader of every output has
acknowledged everything sent so far (``wait_for_all_acked``); no unacknowledged sample is ever
pushed out of the writer's history, so a reliable subscriber that falls behind slows simulated
time instead of losing data. Best-effort readers do not acknowledge and are not waited for.
The owner's ``/clock`` is waited for alike, its history holding the window's sync points
(``interface.clock_qos``): a recorder gets every ``/clock`` even when no command round trip
paces the plant (a composed controller). A recorder in the plant's process
(:mod:`hydraulic_axis.nodes.plant.tap`) is waited for alike.
Because the window equals the output history depth, the history is full whenever the loop
waits, and Fast DDS then piggybacks a heartbeat on every sample: readers acknowledge within a
few milliseconds instead of the writer's heartbeat period.

The stepping loop keeps its state in local variables: per step it reads only ``_rebase``,
``_rtf`` and ``_dirty``, which the executor thread may change; ``/clock`` and the follower
reports are published from pre-serialized frames.
"""

import time

from rclpy.duration import Duration

from hydraulic_axis.nodes.plant.constants import HIST_NS, HIST_US, STEP_NS, SUBSCRIBER_CHECK_STEPS
from hydraulic_axis.nodes.plant.frames import clock_value
from hydraulic_axis.nodes.plant.health import STEPS
from hydraulic_axis.ros.interface import CLOCK, TIME_RUNS


class LockstepLoop:
    """Mixin of :class:`~hydraulic_axis.nodes.plant.node.PlantNode`: the simulated-clock loop."""

    def _publish_clock(self, t_ns):
        self.clock_frames.set_clock(t_ns // 1_000_000_000, t_ns % 1_000_000_000)
        self.pub_clock.handle.publish_raw(self.clock_frames.clock)
        tap = self.tap
        if tap is not None:   # an in-process recorder takes /clock in memory too
            clock = tap.topics.get(CLOCK)
            if clock is not None:
                if len(clock.publish_times) < clock.limit:
                    clock.datas.append(bytes(self.clock_frames.clock))
                    # log time: the simulated time now, one sync period before the value
                    clock.log_times.append(max(t_ns - self.sync_steps * STEP_NS, 0))
                    clock.publish_times.append(time.time_ns())
                else:
                    clock.dropped += 1

    def _report(self, t_ns):
        """Follower: tell the clock owner that sync point ``t_ns`` is reached."""
        self.clock_frames.set_clock(t_ns // 1_000_000_000, t_ns % 1_000_000_000)
        self.pub_lockstep.handle.publish_raw(self.clock_frames.clock)

    def _run_simulated(self):
        clock = time.monotonic_ns
        sleep = time.sleep
        stop = self._stop.is_set
        axes = self.axes
        command_nows = [axis._command_now for axis in axes]
        step = self.model.step
        publish = self._publisher()
        stats = self.stats
        live = self.health.live
        period_hist = stats.period_hist
        n_sync = self.sync_steps
        ack_every = self.ack_steps
        owner = self.clock_owner
        composed = self.composed
        checked = -SUBSCRIBER_CHECK_STEPS
        steps = max_dev = sync_wait = 0
        end_steps = self._end_steps
        samples = self.model.samples()
        self._ready()
        self._start_ns = 0
        k = 0
        if owner:
            self._publish_clock(0)
        else:
            k = self._first_clock()
            if k is None:
                return
        if not self._sync(k * STEP_NS, first=True):
            return
        if not owner:
            self._report(k * STEP_NS)
        acked = k
        sec, nanosec = divmod(k * STEP_NS, 1_000_000_000)
        cpu0 = time.process_time()   # the process's CPU over the stepping (every thread)
        wall0, k0 = clock(), k
        k_first = k
        last = 0
        first = True
        try:
            while not stop():
                t_ns = k * STEP_NS
                if k % n_sync == 0:
                    live[STEPS] = steps
                    if not first:
                        waited = clock()
                        if not self._sync(t_ns, first=False):
                            break
                        sync_wait += clock() - waited
                        if not owner:
                            self._report(t_ns)
                    if owner and k + n_sync < end_steps:
                        # the next sync point's /clock goes out now: its answers are computed
                        # while the acknowledgements are waited for and this interval is
                        # stepped and published (none past stop_after: a time the plant never
                        # reaches, whose answers would come or not as the shutdown races them)
                        self._publish_clock(t_ns + n_sync * STEP_NS)
                    # lazy publishing: at the first sync point SUBSCRIBER_CHECK_STEPS after
                    # the last look (graph queries, too costly to repeat at every step)
                    if k - checked >= SUBSCRIBER_CHECK_STEPS:
                        checked = k
                        if self._check_subscribers(None if first else t_ns):
                            publish = self._publisher()
                    if not first and k - acked >= ack_every:
                        self._wait_acked(t_ns)
                        acked = k
                    first = False
                    if not owner and not self._wait_clock(t_ns + n_sync * STEP_NS):
                        break
                if self._rebase:
                    self._rebase = False
                    wall0, k0 = clock(), k
                if self._rtf > 0.0 and owner:
                    target = wall0 + int((k - k0) * STEP_NS / self._rtf)
                    now = clock()
                    if now < target:
                        sleep((target - now) * 1e-9)
                now = clock()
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
                if not publish(samples, sec, nanosec):
                    self._bad_output()
                else:
                    for controller, index in composed:
                        controller.pending.append((t_ns, samples[index]))
                if steps >= end_steps:
                    self._ended()
                    break
                us = [command_now(t_ns) for command_now in command_nows]
                if self._dirty:
                    self._between_steps()
                    publish = self._publisher()
                samples = step(us)
                for axis, sample in zip(axes, samples):
                    if sample.void_a or sample.void_b:
                        axis.cavitating += 1
                k += 1
                nanosec += STEP_NS
                if nanosec >= 1_000_000_000:
                    nanosec -= 1_000_000_000
                    sec += 1
        finally:
            stats.steps, stats.max_period_dev_ns, stats.last_ns = steps, max_dev, last or None
            stats.last_stamp_ns = (k_first + steps - 1) * STEP_NS if steps else None
            stats.hist[0] += steps
            live[STEPS] = steps
            self.ack_stats['sync_wait_total_ns'] = sync_wait
            self.ack_stats['process_cpu_s'] = time.process_time() - cpu0

    def _wait_acked(self, t_ns):
        """Flow control: wait until every reliable reader acknowledged every output sent."""
        t0 = time.monotonic_ns()
        timeout = Duration(nanoseconds=int(self._sync_timeout * 1e9))
        clock = [self.pub_clock] if self.pub_clock is not None else []
        late = [pub.topic_name for pub in (*self._acked_publishers, *clock)
                if not pub.handle.wait_for_all_acked(timeout._duration_handle)]
        if self.tap is not None and not self.tap.wait_taken(self._sync_timeout,
                                                            self._stop.is_set):
            late.append('the in-process recorder')
        waited = time.monotonic_ns() - t0
        ack = self.ack_stats
        ack['waits'] += 1
        ack['wait_total_ns'] += waited
        if waited > ack['wait_max_ns']:
            ack['wait_max_ns'] = waited
        if late:
            self.counts['ack_timeouts'] += 1
            self._warn_ack(lambda: (
                f'flow control at {t_ns * 1e-9:.3f} s: {", ".join(late)} not acknowledged by '
                f'every reliable subscriber within {self._sync_timeout:g} s; going on (a '
                f'subscriber may lose messages; {self.counts["ack_timeouts"]} timeouts so far)'))

    def _first_clock(self):
        """Follower: the step of the owner's first sync point seen; None when stopping."""
        t_ns = None
        held = False
        while t_ns is None:
            if self._stop.is_set():
                return None
            t_ns = self._take_clock()
            if t_ns is None:
                if not held:
                    held = True
                    self.get_logger().info('clock follower: waiting for /clock from the '
                                           'clock owner')
                self._clock_waiter.wait(0.05)
        # /clock carries the end of the interval the owner steps now
        k = max(t_ns // STEP_NS - self.sync_steps, 0)
        if k:
            self.get_logger().warning(
                f'clock follower: joined at simulated time {k * STEP_NS * 1e-9:.3f} s (start '
                f'followers before the owner, or set clock_followers on the owner)')
        return k

    def _take_clock(self):
        """Follower: the newest /clock time taken [ns], or None when none is queued."""
        newest = None
        take = self.sub_clock.handle.take_message
        while True:
            taken = take(self.sub_clock.msg_type, True)
            if taken is None:
                break
            newest = clock_value(taken[0])
        if newest is not None:
            self._clock_seen = max(self._clock_seen, newest)
        return newest

    def _wait_clock(self, t_ns):
        """Follower: wait until the owner published ``/clock`` >= ``t_ns``; False when stopping."""
        while self._clock_seen < t_ns:
            if self._stop.is_set():
                return False
            if self._take_clock() is None:
                self._clock_waiter.wait(0.05)
        return True

    def _sync(self, t_ns, first):
        """Lockstep at sync time ``t_ns``; False when the node is stopping.

        Waits for one answer of every matched ``valve_command`` publisher of every axis
        (``sync_min_publishers``: on each axis without a composed controller) and, on the clock
        owner, for the report of ``t_ns`` of every matched follower plant. A composed
        controller answers in memory, once time may run: at the first sync point after the
        subscriber gate, which a reader of its commands may be part of.
        """
        followers = self.sub_lockstep
        stop = self._stop.is_set
        composed = self.composed
        inputs = [axis for axis in self.axes if axis.composed is None]
        if not inputs and not first and (
                followers is None or followers.get_publisher_count() == 0):
            for controller, _ in composed:
                controller.answer(t_ns)
            return True
        answered = [0] * len(inputs)
        reported = 0
        deadline = time.monotonic() + self._sync_timeout
        held = False
        source = ('the composed controller' + ('s' if len(composed) > 1 else '')
                  if not inputs else None)
        while not stop():
            taken = 0
            matched = []
            for i, axis in enumerate(inputs):
                got = axis._take_commands(t_ns)
                answered[i] += got
                taken += got
                matched.append(axis.sub_command.get_publisher_count())
            f_matched = 0
            if followers is not None:
                got = self._take_reports(t_ns)
                reported += got
                taken += got
                f_matched = followers.get_publisher_count()
            enough = all(m >= self._sync_min for m in matched) and (not first or (
                f_matched >= self._followers and self._subscribed()))
            if enough and all(a >= m for a, m in zip(answered, matched)) and \
                    reported >= f_matched:
                if held or first:
                    self.get_logger().info(
                        f'{source or self._publishers_text(inputs, matched)}, {f_matched} '
                        f'follower plant(s): {TIME_RUNS} {t_ns * 1e-9:.3f} s')
                for controller, _ in composed:
                    controller.check_subscribers()
                    controller.answer(t_ns)
                return True
            if not enough or (first and inputs):   # t = 0 waits for every answer
                if not held:
                    held = True
                    need = max(self._sync_min, 1) if first else self._sync_min
                    self.get_logger().info(
                        f'simulated time held at {t_ns * 1e-9:.3f} s: waiting for '
                        + (source if source else
                           f'{need} valve_command publisher(s) to answer /clock '
                           + self._matched_text(inputs, matched))
                        + (f' and {self._followers} follower plant(s) ({f_matched} matched)'
                           if followers is not None and self._followers else '')
                        + (f' and {self._sync_min_subs} subscriber(s) of every output'
                           if first and self._sync_min_subs else ''))
                deadline = time.monotonic() + self._sync_timeout
            elif time.monotonic() > deadline:
                self.counts['sync_timeouts'] += 1
                missing = sum(m - a for a, m in zip(answered, matched) if m > a)
                self._warn_sync(lambda: (
                    f'sync at {t_ns * 1e-9:.3f} s: {missing} of {sum(matched)} '
                    f'valve_command publisher(s) and {f_matched - reported} of {f_matched} '
                    f'follower plant(s) did not answer within {self._sync_timeout:g} s '
                    f'(determinism lost; {self.counts["sync_timeouts"]} timeouts so far)'))
                for controller, _ in composed:
                    controller.answer(t_ns)
                return True
            if self._waiter.wait(min(0.05, max(deadline - time.monotonic(), 1e-4))) and \
                    [axis.sub_command.get_publisher_count() for axis in inputs] == matched and \
                    not taken:
                time.sleep(1e-4)  # never spin on a wait set that reports ready with nothing
        return False

    def _matched_text(self, inputs, matched):
        if not self.several:
            return f'({matched[0]} matched)'
        return '(' + ', '.join(f'{axis.name}: {m} matched'
                               for axis, m in zip(inputs, matched)) + ')'

    def _publishers_text(self, inputs, matched):
        if not self.several:
            return f'{matched[0]} valve_command publisher(s)'
        return 'valve_command publishers ' + ', '.join(
            f'{axis.name}: {m}' for axis, m in zip(inputs, matched)) + (
            f', {len(self.axes) - len(inputs)} composed controller(s)'
            if len(inputs) < len(self.axes) else '')

    def _take_reports(self, t_ns):
        """Clock owner: take every queued follower report; how many report ``t_ns`` or later."""
        take = self.sub_lockstep.handle.take_message
        n = 0
        while True:
            taken = take(self.sub_lockstep.msg_type, True)
            if taken is None:
                return n
            if clock_value(taken[0]) >= t_ns:
                n += 1
