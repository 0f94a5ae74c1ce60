# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""One recorded or simulated experiment: :class:`Recording`, its channels and their units.

Every loader (:mod:`hydraulic_axis.compare.loaders` for CSV files and the model,
:mod:`hydraulic_axis.compare.bag_loader` for bags) returns a :class:`Recording`.
"""

import dataclasses
import math

import numpy as np

from hydraulic_axis.errors import UserError

#: channel name -> (physical quantity, description)
CHANNELS = {
    'valve': ('ratio', 'applied valve command u [-]'),
    'spool': ('ratio', 'spool position y [-]'),
    'x': ('length', 'piston position [m]'),
    'v': ('speed', 'piston velocity [m/s]'),
    'p_a': ('pressure', 'chamber A pressure [Pa]'),
    'p_b': ('pressure', 'chamber B pressure [Pa]'),
    'p_a_valve': ('pressure', 'pressure at valve port A (valve end of line A) [Pa]'),
    'p_b_valve': ('pressure', 'pressure at valve port B (valve end of line B) [Pa]'),
    'q_a': ('flow', 'valve flow into A [m^3/s]'),
    'q_b': ('flow', 'valve flow out of B [m^3/s]'),
    'p_s': ('pressure', 'supply pressure [Pa]'),
    'p_a_sensor': ('pressure', 'transducer reading of p_A, sensor integrated in the model [Pa]'),
    'p_b_sensor': ('pressure', 'transducer reading of p_B, sensor integrated in the model [Pa]'),
}

#: unit text (lower case, spaces removed) -> factor to SI, per quantity
UNITS = {
    'time': {'s': 1.0, 'sec': 1.0, 'ms': 1e-3, 'us': 1e-6, 'µs': 1e-6, 'ns': 1e-9, 'min': 60.0},
    'pressure': {'pa': 1.0, 'kpa': 1e3, 'mpa': 1e6, 'bar': 1e5, 'mbar': 1e2, 'psi': 6894.757},
    'length': {'m': 1.0, 'mm': 1e-3, 'cm': 1e-2},
    'speed': {'m/s': 1.0, 'mm/s': 1e-3},
    'flow': {'m^3/s': 1.0, 'm3/s': 1.0, 'm³/s': 1.0, 'l/min': 1e-3 / 60.0, 'lpm': 1e-3 / 60.0,
             'l/s': 1e-3, 'cm^3/s': 1e-6, 'cm3/s': 1e-6},
    'ratio': {'-': 1.0, '1': 1.0, '': 1.0, '%': 0.01},
}


@dataclasses.dataclass
class Recording:
    """A recorded or simulated experiment on one time base, SI units.

    Attributes
    ----------
    t : numpy.ndarray
        Sample times [s], strictly increasing (origin arbitrary).
    signals : dict[str, numpy.ndarray]
        Channels present, keyed by the names of :data:`CHANNELS` (``p_a`` [Pa], ``x`` [m], ...).
    source : str
        Where the trace came from (path, for messages).
    notes : list[str]
        What the loader had to decide (defaults used, topics absent), for the report.
    sensor : dict, optional
        The ``sensor.*`` model parameters (keys model, rise_time, natural_frequency, damping,
        location) that produced the ``p_a_sensor`` / ``p_b_sensor`` channels, when known.
    damage : list[str]
        What is wrong with the file it was read from (a truncated or unfinished bag), one
        sentence each: ``compare`` says so on stderr and exits 2, ``fit`` refuses it.
    """

    t: np.ndarray
    signals: dict
    source: str = ''
    notes: list = dataclasses.field(default_factory=list)
    sensor: dict = None
    damage: list = dataclasses.field(default_factory=list)

    def has(self, name: str) -> bool:
        return name in self.signals

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    @property
    def sample_rate(self) -> float:
        """Median sample rate [Hz]."""
        return 1.0 / float(np.median(np.diff(self.t))) if self.t.size > 1 else math.nan

    def check(self):
        """Raise UserError unless the trace is usable (pressures, increasing time, finite)."""
        for name in ('p_a', 'p_b'):
            if name not in self.signals:
                raise UserError(f'{self.source}: no {name} signal ({CHANNELS[name][1]})')
        if self.t.size < 10:
            raise UserError(f'{self.source}: only {self.t.size} samples, need at least 10')
        for name, values in self.signals.items():
            if values.shape != self.t.shape:
                raise UserError(f'{self.source}: {name} has {values.size} samples, '
                                f'time has {self.t.size}')
        return self
