# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The PLC valve program as a pure function of time (no ROS).

The rig's PLC is programmed with the signal length, the pause between signals and the number of
repetitions (Gregov & Siminiati 2010). :class:`ValveProgram` is that program: closed for
``start_delay``, then ``repetitions`` pulses of ``on_time`` separated by ``pause``.
"""

import math
from typing import List, Tuple

from hydraulic_axis.errors import UserError

DIRECTIONS = ('extend', 'retract', 'alternate')


class ValveProgram:
    """Valve command u(t) [-] of the PLC program.

    Parameters
    ----------
    start_delay : float
        time before the first pulse [s] (>= 0)
    on_time : float
        length of one pulse [s] (> 0)
    pause : float
        closed time between two pulses [s] (>= 0)
    repetitions : int
        number of pulses (>= 1)
    amplitude : float
        valve opening during a pulse [-] (0 < amplitude <= 1)
    direction : str
        'extend' (+amplitude), 'retract' (-amplitude) or 'alternate' (+, -, +, ...)
    ramp_time : float
        linear ramp at each edge of a pulse [s] (0 = step, as the on/off valve;
        2*ramp_time <= on_time)
    """

    def __init__(self, start_delay=1.0, on_time=1.0, pause=1.0, repetitions=1, amplitude=1.0,
                 direction='extend', ramp_time=0.0):
        self.start_delay = _number('start_delay', start_delay, 0.0, None)
        self.on_time = _number('on_time', on_time, 0.0, None, open_low=True)
        self.pause = _number('pause', pause, 0.0, None)
        if isinstance(repetitions, bool) or not isinstance(repetitions, int) or repetitions < 1:
            raise UserError(f'repetitions: expected an integer >= 1, got {repetitions!r}')
        self.repetitions = repetitions
        self.amplitude = _number('amplitude', amplitude, 0.0, 1.0, open_low=True)
        if direction not in DIRECTIONS:
            raise UserError(f'direction: expected one of {", ".join(DIRECTIONS)}, '
                            f'got {direction!r}')
        self.direction = direction
        self.ramp_time = _number('ramp_time', ramp_time, 0.0, None)
        if 2.0 * self.ramp_time > self.on_time:
            raise UserError(f'ramp_time: expected <= on_time/2 = {self.on_time / 2:g} s, '
                            f'got {self.ramp_time:g}')

    @property
    def period(self) -> float:
        """Pulse plus pause [s]."""
        return self.on_time + self.pause

    @property
    def end_time(self) -> float:
        """Time [s] when the last pulse has ended (valve closed from then on)."""
        return self.start_delay + self.repetitions * self.on_time + \
            (self.repetitions - 1) * self.pause

    def _sign(self, index: int) -> float:
        if self.direction == 'extend':
            return 1.0
        if self.direction == 'retract':
            return -1.0
        return 1.0 if index % 2 == 0 else -1.0

    def __call__(self, t: float) -> float:
        """Command at time t [s] since program start; pulses are closed on the left.

        Times within 1 ns of an edge count as at the edge, so a 1 ms sample grid built as
        k*dt switches exactly at the programmed instants despite rounding.
        """
        t = float(t)
        if not math.isfinite(t):
            return 0.0
        eps = 1e-9
        index = int(math.floor((t - self.start_delay + eps) / self.period))
        if index < 0 or index >= self.repetitions:
            return 0.0
        local = t - (self.start_delay + index * self.period)
        if local >= self.on_time - eps:
            return 0.0
        local = max(local, 0.0)
        level = self.amplitude * self._sign(index)
        if self.ramp_time > 0.0:
            level *= min(1.0, local / self.ramp_time, (self.on_time - local) / self.ramp_time)
        return level

    def edges(self) -> List[Tuple[float, float]]:
        """Switching instants (t [s], value after): start and end of every pulse.

        With a ramp, the edges are the starts of the ramps (value after = the value the ramp
        heads for).
        """
        out = []
        for i in range(self.repetitions):
            start = self.start_delay + i * self.period
            out.append((start, self.amplitude * self._sign(i)))
            out.append((start + self.on_time - self.ramp_time if self.ramp_time else
                        start + self.on_time, 0.0))
        return out

    def __repr__(self):
        return (f'ValveProgram(start_delay={self.start_delay!r}, on_time={self.on_time!r}, '
                f'pause={self.pause!r}, repetitions={self.repetitions!r}, '
                f'amplitude={self.amplitude!r}, direction={self.direction!r}, '
                f'ramp_time={self.ramp_time!r})')


def _number(name, value, lo, hi, open_low=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise UserError(f'{name}: expected a number, got {value!r}')
    value = float(value)
    bad = (not math.isfinite(value) or (value <= lo if open_low else value < lo)
           or (hi is not None and value > hi))
    if bad:
        rel = '>' if open_low else '>='
        rng = f'{rel} {lo:g}' + (f' and <= {hi:g}' if hi is not None else '')
        raise UserError(f'{name}: expected {rng}, got {value!r}')
    return value
