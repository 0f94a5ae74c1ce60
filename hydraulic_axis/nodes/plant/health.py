# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``/diagnostics`` of the plant node: the step loop's health once a second (wall clock).

The step loops pay almost nothing for it. In real time the executor thread reads the loop's
lateness histogram (``StepStats.hist``, one increment per step that the loop makes anyway)
and takes the difference to its copy of the previous report, in slices of
:data:`SLICE` bins compared at C speed, so only the few bins that changed are walked in
Python: steps, overruns and the lateness p99 of the last period come from that difference.
The simulated-clock loop writes its step count into :attr:`PlantHealth.live` at every sync
point. Both loops add a step with a chamber void (``void_a + void_b > 0``) to the axis's
``cavitating``, a test of two floats per step. Everything else is in counts the loops update in
place: ``PlantNode.counts`` (timeouts, bad outputs) and each axis's (commands, watchdog).

One axis: one task, ``step loop``, with everything. Several axes (``axes``): ``step loop``
(the loop's timing, timeouts, bad outputs), one task per axis named after it (commands,
watchdog, cavitation; hardware_id: the axis's namespace) and ``supply`` (the power unit's
pressure, flows and oil account).

The report runs on a steady-clock timer of the executor thread, also under the simulated
clock: the plant does not use ``/clock`` itself (it publishes it), and a report must still
come when simulated time is held (waiting for a command source or a slow subscriber). The
array is stamped with the node clock (system time).
"""

import math
import time

from rclpy.clock import Clock, ClockType

from hydraulic_axis.model import kernel
from hydraulic_axis.nodes.plant.constants import HIST_US, STEP, STEP_NS
from hydraulic_axis.ros.diagnostics import Diagnostics

SLICE = 1000
# indices of PlantHealth.live: written by the step loops, read (PERIOD_MAX_LATE reset) here
STEPS, LATE_STEPS, PERIOD_MAX_LATE, SLIPPED = range(4)
OVERRUN_BIN = STEP_NS // 1000  # lateness bins [us] from which a step counts as an overrun

#: thresholds (WARN, ERROR) of the plant's report; None: no threshold
THRESHOLDS = {
    'steps per second': ('< 990 Hz', '< 900 Hz'),
    'lateness p99': ('> 500 us', '> 1000 us'),
    'overruns': ('> 0', '> 10'),
    'largest lag': ('> 5 ms', '> 50 ms'),
    'late steps': ('> 0', None),
    'time skipped': (None, '> 0 s'),
    'real-time factor': ('< 0.9 x real_time_factor', None),
    'sync timeouts': ('> 0', None),
    'ack timeouts': ('> 0', None),
    'watchdog trips': ('> 0', None),
    'clamped commands': ('> 0', None),
    'ignored commands': ('> 0', None),
    'bad outputs': (None, '> 0'),
    'cavitation time': ('> 0.5 s', None),
}


def _hist_delta(hist, previous):
    """(bin -> count) added to ``hist`` since ``previous`` (updated in place to ``hist``)."""
    delta = {}
    for start in range(0, len(hist), SLICE):
        now = hist[start:start + SLICE]
        before = previous[start:start + SLICE]
        if now == before:
            continue
        for offset, (a, b) in enumerate(zip(now, before)):
            if a != b:
                delta[start + offset] = a - b
        previous[start:start + SLICE] = now
    return delta


def _percentile(delta, total, q):
    if total <= 0:
        return 0.0
    rank = math.ceil(q * total)
    seen = 0
    for index in sorted(delta):
        seen += delta[index]
        if seen >= rank:
            return float(index)
    return float(HIST_US)


class PlantHealth:
    """The plant's ``/diagnostics`` tasks (status ``plant: step loop``, and with several axes
    ``plant: <axis>`` and ``plant: supply``)."""

    def __init__(self, node, period=1.0):
        self.node = node
        self.live = [0] * 4
        self._hist_seen = [0] * (HIST_US + 1)
        self._last = {'steps': 0, 'late': 0, 'slipped': 0, 'wall': time.monotonic(),
                      'counts': dict(node.counts)}
        self.diagnostics = Diagnostics(node, period=period, timer=False)
        self.diagnostics.add('step loop', self.report)
        self._axes = [_AxisHealth(axis) for axis in node.axes]
        if node.several:
            base = self.diagnostics.hardware_id
            for health in self._axes:
                self.diagnostics.add(health.axis.name, health.report,
                                     hardware_id=f'{base}/{health.axis.config.namespace}'
                                     if not health.axis.config.namespace.startswith('/')
                                     else health.axis.config.namespace.strip('/'))
            if node.supply is not None:
                self._supply = _SupplyHealth(node)
                self.diagnostics.add('supply', self._supply.report)
        self.timer = node.create_timer(period, self.diagnostics.update,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    def report(self, status):
        node = self.node
        wall = time.monotonic()
        last = self._last
        elapsed = max(wall - last['wall'], 1e-9)
        counts = dict(node.counts)
        new = {key: counts[key] - last['counts'].get(key, 0) for key in counts}
        if node.simulated:
            steps = self.live[STEPS]
            period_steps = steps - last['steps']
        else:
            delta = _hist_delta(node.stats.hist, self._hist_seen)
            period_steps = sum(delta.values())
            steps = last['steps'] + period_steps
        late, slipped = self.live[LATE_STEPS], self.live[SLIPPED]
        period_lag, self.live[PERIOD_MAX_LATE] = self.live[PERIOD_MAX_LATE], 0
        self._last = {'steps': steps, 'late': late, 'slipped': slipped, 'wall': wall,
                      'counts': counts}
        running = node._thread.is_alive()
        if not running and node.failed:
            status.error('step loop failed')
        if node.simulated:
            rtf = period_steps * STEP / elapsed
            target = node._rtf
            status.value('real-time factor', rtf,
                         **({'warn_below': 0.9 * target} if target > 0 and running else {}))
            status.value('simulated time', steps * STEP, unit='s')
            status.value('sync timeouts', new['sync_timeouts'], warn_above=0)
            status.value('ack timeouts', new['ack_timeouts'], warn_above=0)
        else:
            status.value('steps per second', period_steps / elapsed, unit='Hz',
                         **({'warn_below': 990.0, 'error_below': 900.0} if running else {}))
            status.value('lateness p99', _percentile(delta, period_steps, 0.99), unit='us',
                         warn_above=500.0, error_above=1000.0)
            status.value('overruns', sum(n for b, n in delta.items() if b >= OVERRUN_BIN),
                         warn_above=0, error_above=10)
            # the plant's lateness account (realtime.py): what a stall did in this period
            status.value('largest lag', period_lag * 1e-6, unit='ms', warn_above=5.0,
                         error_above=50.0)
            status.value('late steps', late - last['late'], warn_above=0)
            status.value('late steps total', late)
            status.value('time skipped', (slipped - last['slipped']) * 1e-9, unit='s',
                         error_above=0.0)
            status.value('time skipped total', slipped * 1e-9, unit='s')
        status.value('steps', steps)
        if not node.several:   # the one axis's account in the same report
            self._axes[0].values(status)
        status.value('bad outputs', new['bad_outputs'], error_above=0)
        if not node.several:
            self._axes[0].cavitation(status)
        status.value('period', elapsed, unit='s')


class _AxisHealth:
    """One axis's part of the report: its commands, watchdog and cavitation."""

    def __init__(self, axis):
        self.axis = axis
        self._counts = dict(axis.counts)
        self._cavitating = 0
        self.period_cavitation = 0.0

    def values(self, status):
        axis = self.axis
        counts = dict(axis.counts)
        new = {key: counts[key] - self._counts.get(key, 0) for key in counts}
        self._counts = counts
        cavitating = axis.cavitating
        self.period_cavitation = (cavitating - self._cavitating) * STEP
        self._cavitating = cavitating
        status.value('watchdog trips', new['watchdog'], warn_above=0)
        status.value('watchdog trips total', counts['watchdog'])
        if axis._watchdog_active and counts['watchdog']:
            status.warn('no valve command (command_timeout): valve centred')
        status.value('valve centred by watchdog', bool(axis._watchdog_active))
        status.value('commands', new['commands'])
        status.value('clamped commands', new['clamped'], warn_above=0)
        status.value('ignored commands', new['ignored'], warn_above=0)

    def cavitation(self, status):
        """Cavitation since the last report (:meth:`values` sets it), in all, in the lines."""
        axis = self.axis
        status.value('cavitation time', self.period_cavitation, unit='s', warn_above=0.5)
        status.value('cavitation time total', axis.cavitating * STEP, unit='s')
        status.value('line nodes cavitating', _line_cavities(axis.node.model.plants[axis.index]))

    def report(self, status):
        """The axis's own task (several axes)."""
        axis = self.axis
        self.values(status)
        self.cavitation(status)
        sample = axis.node.model.plants[axis.index].sample()
        status.value('position', sample.x, unit='m')
        status.value('namespace', axis.config.namespace)
        status.value('joint', axis.config.joint_name)


class _SupplyHealth:
    """The power unit's task (several axes on a pump): pressure, flows, the relief valve."""

    def __init__(self, node):
        self.node = node

    def report(self, status):
        model = self.node.model
        s = model.supply_sample()
        relief = model.supply_params.supply.relief_pressure
        status.value('pressure', s.p_s * 1e-5, unit='bar')
        status.value('relief pressure', relief * 1e-5, unit='bar')
        status.value('pump flow', s.q_pump * 6e4, unit='l/min')
        status.value('flow to the axes', s.q_drawn * 6e4, unit='l/min')
        status.value('relief flow', s.q_relief * 6e4, unit='l/min')
        status.value('centre flow', s.q_centre * 6e4, unit='l/min')
        if s.q_pump > 0.0 and s.q_drawn >= 0.99 * s.q_pump:
            status.warn('the axes take the whole pump flow: the supply is saturated')
        balance = model.supply_balance()
        status.value('oil pumped', balance.pumped, unit='m^3')
        status.value('oil to the axes', balance.drawn, unit='m^3')


def _line_cavities(plant):
    """Line nodes holding a vapour cavity now (0 with lumped lines)."""
    lines = plant.lines
    if lines.ndim != 3 or lines.shape[1] <= kernel.LVC or lines.shape[2] == 0:
        return 0
    return int((lines[:, kernel.LVC, :] > 0.0).sum())
