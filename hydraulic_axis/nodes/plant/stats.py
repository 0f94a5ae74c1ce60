# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Step-loop statistics of the plant node (:class:`StepStats`)."""

from hydraulic_axis.nodes.plant.constants import HIST_US, LAG_WARN_NS, STEP_NS
from hydraulic_axis.ros.diagnostics import histogram_percentile


class StepStats:
    """Step-loop statistics: lateness of each step start against its deadline [us].

    The step loops keep their counters in local variables and store them here when they end
    (``hist`` and ``period_hist`` are plain lists of 1 us bins, incremented in place).
    """

    def __init__(self):
        self.hist = [0] * (HIST_US + 1)
        self.period_hist = [0] * (HIST_US + 1)
        self.steps = 0
        self.overruns = 0
        self.max_late_ns = 0
        self.max_period_dev_ns = 0
        self.first_ns = None
        self.last_ns = None
        self.last_stamp_ns = None   # the stamp of the last step published (plant time) [ns]
        # real time: of the first READY_STEPS steps, the latest start and how many started more
        # than READY_LATE_NS late (None until the loop got that far)
        self.ready_max_late_ns = None
        self.ready_late_steps = None
        self.jit_after_ready = None   # kernels compiled or loaded after "plant ready"
        # real time: steps more than LAG_WARN_NS late, lag skipped (max_catch_up) and how often,
        # and how long the loop computed past a stop request (the steps already due)
        self.late_steps = 0
        self.slipped_ns = 0
        self.slips = 0
        self.stop_catch_up_ns = None

    def add(self, late_ns, start_ns):
        """Count one step that started ``late_ns`` after its deadline, at ``start_ns``."""
        self.steps += 1
        self.hist[min(late_ns // 1000, HIST_US)] += 1
        if late_ns > self.max_late_ns:
            self.max_late_ns = late_ns
        if late_ns > STEP_NS:
            self.overruns += 1
        if self.last_ns is not None:
            dev = abs(start_ns - self.last_ns - STEP_NS)
            self.period_hist[min(dev // 1000, HIST_US)] += 1
            if dev > self.max_period_dev_ns:
                self.max_period_dev_ns = dev
        else:
            self.first_ns = start_ns
        self.last_ns = start_ns

    @staticmethod
    def _percentile(hist, q):
        return float(histogram_percentile(hist, q))

    def summary(self) -> dict:
        wall = (self.last_ns - self.first_ns) * 1e-9 if self.steps > 1 else 0.0
        return {
            'steps': self.steps,
            'wall_time_s': wall,
            'steps_per_s': (self.steps - 1) / wall if wall > 0 else 0.0,
            'lateness_p50_us': self._percentile(self.hist, 0.5),
            'lateness_p99_us': self._percentile(self.hist, 0.99),
            'lateness_max_us': self.max_late_ns / 1000.0,
            'period_jitter_p50_us': self._percentile(self.period_hist, 0.5),
            'period_jitter_p99_us': self._percentile(self.period_hist, 0.99),
            'period_jitter_max_us': self.max_period_dev_ns / 1000.0,
            'overruns': self.overruns,
            'first_second_lateness_max_us': (None if self.ready_max_late_ns is None
                                             else self.ready_max_late_ns / 1000.0),
            'first_second_late_steps': self.ready_late_steps,
            'jit_after_ready': self.jit_after_ready,
            'late_steps': self.late_steps,
            'late_step_bound_ms': LAG_WARN_NS * 1e-6,
            'slipped_s': self.slipped_ns * 1e-9,
            'slips': self.slips,
            'stop_catch_up_ms': (None if self.stop_catch_up_ns is None
                                 else self.stop_catch_up_ns * 1e-6),
        }
