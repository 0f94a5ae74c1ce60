# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Timing constants of the plant node shared by its modules."""

STEP = 1e-3             # [s] fixed output step (1 kHz)
STEP_NS = 1_000_000
HIST_US = 50_000        # lateness histogram range [us] (1 us bins)
HIST_NS = HIST_US * 1000
CLOCK_MODES = ('realtime', 'simulated')
SUBSCRIBER_CHECK_STEPS = 10  # the step loops look for outputs without subscribers this often
SUBSCRIBER_POLL = 0.005   # [s] real time: how often the start looks for the outputs' subscribers
# "plant ready" means the loop is hot: the statistics report the lateness of the first second
READY_STEPS = 1000      # steps of the first second after "plant ready"
READY_LATE_NS = 5_000_000  # a step of the first second starting later than this counts as late
# a step starting later than this is a late step: warned about while running, counted in the
# statistics, /diagnostics and the bag (doc/ros.md, "Real time and overload")
LAG_WARN_NS = 5_000_000
SEVERE_LAG_NS = 50_000_000   # a lag this long is always said (shorter ones at most once a second)
# before catching up a lag, the commands sent during it are waited for this long at most
CATCH_UP_WAIT_NS = 50_000_000
WARM_STEPS = 200        # steps of a scratch copy of the model before "plant ready"
