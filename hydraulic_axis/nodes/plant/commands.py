# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Valve command input of the plant node: taking raw commands, range checks, the watchdog."""

import math

from std_msgs.msg import Float64

from hydraulic_axis.nodes.plant.frames import command_value


class CommandInput:
    """Mixin of an axis (:class:`~hydraulic_axis.nodes.plant.axes.Axis`): its ``valve_command``.

    The stepping thread takes the queued commands itself (``self._take``, the subscription's
    raw ``take_message``); non-finite commands are ignored, out-of-range ones clamped to -1..1,
    and with ``command_timeout`` > 0 the valve is centred when no valid command came for that
    long. Log lines start with ``self.label`` (the axis's name in a node with several).
    """

    def _take_commands(self, now_ns):
        """Take every queued command; return how many messages arrived (valid or not)."""
        take = self._take
        n = 0
        while True:
            taken = take(Float64, True)
            if taken is None:
                return n
            n += 1
            self._accept(command_value(taken[0]), now_ns)

    def _accept(self, value, now_ns):
        if not math.isfinite(value):
            self.counts['ignored'] += 1
            self._warn_ignored(lambda: f'{self.label}ignored non-finite valve command '
                               f'({value!r}); {self.counts["ignored"]} ignored so far')
            return
        if value > 1.0 or value < -1.0:
            self.counts['clamped'] += 1
            if not self._clamping:
                self._clamping = True
                self.get_logger().warning(
                    f'{self.label}valve command {value:g} out of range -1..1, clamped (no '
                    f'further warning until the command is back in range)')
            value = 1.0 if value > 0 else -1.0
        else:
            self._clamping = False
        self.counts['commands'] += 1
        self._command = value
        self._last_command_ns = now_ns
        if self._watchdog_active:
            self._watchdog_active = False
            self.get_logger().info(f'{self.label}valve command received again: watchdog '
                                   'released')

    def _command_now(self, now_ns):
        """Command to apply from now on, with the watchdog (time base: ``now_ns``)."""
        if self._timeout_ns > 0:
            last = self._last_command_ns
            since = now_ns - (self._start_ns if last is None else last)
            if since > self._timeout_ns:
                if not self._watchdog_active:
                    self._watchdog_active = True
                    if last is not None or self._command != 0.0:
                        self.counts['watchdog'] += 1
                        self.get_logger().warning(
                            f'{self.label}no valid valve command for {since * 1e-9:.3g} s '
                            f'(command_timeout): valve centred')
                self._command = 0.0
        return self._command
