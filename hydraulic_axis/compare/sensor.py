# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Pressure transducer and data-logger model: what the rig's instruments make of a pressure.

The comparison puts every simulated trace through this model before extracting features, so
that a simulation is compared like for like with the measurement (Section 3 of the paper: the
rig's Parker SensoControl transducers in the cylinder chambers, read by a data logger):

1. **Where the sensor sits** (``location``): ``'cylinder'`` reads the chamber pressures
   ``p_a`` / ``p_b``; ``'valve'`` reads the pressures at the valve ports ``p_a_valve`` /
   ``p_b_valve`` (the valve end of the lines; equal to the chamber pressures with lumped
   lines). A trace without the valve-port channels falls back to the chamber pressures, with
   a note.
2. **Transducer** (``model``): a linear low-pass, ``'first_order'`` with time constant
   ``rise_time / ln 9`` (so that the 10-90 % rise time of a step is ``rise_time``) or
   ``'second_order'`` with ``natural_frequency`` [Hz] and ``damping``; ``'none'``: ideal.
3. **Data logger** (``sample_rate`` [Hz], 0: keep the trace's own samples): the transducer
   output is read at the instants ``t_edge + k / sample_rate``, ``t_edge`` the applied
   valve-opening edge. A real logger's phase against the valve is arbitrary; anchoring it on
   the edge makes the result deterministic and independent of where the trace starts.

How a sampled trace is filtered consistently: between two samples the pressure is taken as
the straight line through them (the trace's own reading of itself, as every plot draws it),
and the transducer's linear ODE is integrated **exactly** on that piecewise-linear input (a
ramp-invariant discretisation: the matrix exponential of the system augmented with the input
and its slope). The filtered value at a sample does then not depend on how finely a straight
segment is subdivided, and a logger instant between two samples is obtained exactly by making
it a knot of the same piecewise-linear input. What remains of a dependence on the plant's
output rate is what coarse samples cannot carry: content above their Nyquist frequency
(``doc/comparison.md`` gives the figures).

That is why the same transducer also runs **inside the model** (``sensor.*`` parameters,
integrated with the kernel's substeps; ``doc/comparison.md``): a trace whose ``p_a_sensor`` /
``p_b_sensor`` were made with this sensor (:attr:`Recording.sensor` matches, see
:meth:`SensorModel.matches`) is only read by the logger, not filtered a second time; the
comparison's own offline simulations run with it (:meth:`SensorModel.in_model`). Traces
without those channels (old CSV files and bags), or with readings of unknown parameters, are
filtered here as before, with a note.
"""

import dataclasses
import math

import numpy as np

from hydraulic_axis.errors import UserError

MODELS = ('none', 'first_order', 'second_order')
LOCATIONS = ('cylinder', 'valve')
LN9 = math.log(9.0)
_SNAP_S = 1e-9          # a logger instant this close to a sample is that sample
_UNIFORM_REL = 1e-6     # relative spread of the sample spacing still taken as uniform
PRESSURES = {'cylinder': {'p_a': 'p_a', 'p_b': 'p_b'},
             'valve': {'p_a': 'p_a_valve', 'p_b': 'p_b_valve'}}


@dataclasses.dataclass(frozen=True)
class SensorModel:
    """Transducer + logger parameters (the ``sensor:`` section of a measurement file).

    Attributes
    ----------
    model : str
        ``'none'``, ``'first_order'`` or ``'second_order'``.
    rise_time : float
        10-90 % step rise time of the first-order transducer [s].
    natural_frequency : float
        Undamped natural frequency of the second-order transducer [Hz].
    damping : float
        Damping ratio of the second-order transducer [-].
    sample_rate : float
        Data-logger sample rate [Hz]; 0 keeps the trace's samples.
    location : str
        ``'cylinder'`` (chamber pressures) or ``'valve'`` (valve-port pressures).
    """

    model: str = 'first_order'
    rise_time: float = 1.5e-3
    natural_frequency: float = 1000.0
    damping: float = 0.7
    sample_rate: float = 1000.0
    location: str = 'cylinder'

    KEYS = {'model': str, 'rise_time_s': float, 'natural_frequency_hz': float,
            'damping': float, 'sample_rate_hz': float, 'location': str}

    @classmethod
    def from_dict(cls, data, where='sensor'):
        """From the ``sensor:`` mapping (keys of :attr:`KEYS`); UserError naming the key."""
        if data is None:
            return cls()
        if not isinstance(data, dict):
            raise UserError(f'{where}: expected a mapping with {", ".join(cls.KEYS)}')
        values = {}
        for key, value in data.items():
            if key in ('source', 'sources', 'notes'):
                continue
            kind = cls.KEYS.get(key)
            if kind is None:
                raise UserError(f'{where}.{key}: unknown key; known: {", ".join(cls.KEYS)}')
            if kind is float:
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                        math.isfinite(value) and value >= 0):
                    raise UserError(f'{where}.{key}: expected a finite number >= 0, '
                                    f'got {value!r}')
                value = float(value)
            elif not isinstance(value, str):
                raise UserError(f'{where}.{key}: expected a string, got {value!r}')
            values[key] = value
        model = values.get('model', cls.model)
        location = values.get('location', cls.location)
        if model not in MODELS:
            raise UserError(f'{where}.model: expected one of {", ".join(MODELS)}, '
                            f'got {model!r}')
        if location not in LOCATIONS:
            raise UserError(f'{where}.location: expected one of {", ".join(LOCATIONS)}, '
                            f'got {location!r}')
        sensor = cls(model, values.get('rise_time_s', cls.rise_time),
                     values.get('natural_frequency_hz', cls.natural_frequency),
                     values.get('damping', cls.damping),
                     values.get('sample_rate_hz', cls.sample_rate), location)
        if model == 'first_order' and not sensor.rise_time > 0:
            raise UserError(f'{where}.rise_time_s: must be > 0 for a first-order transducer')
        if model == 'second_order' and not (sensor.natural_frequency > 0 and sensor.damping > 0):
            raise UserError(f'{where}: natural_frequency_hz and damping must be > 0 for a '
                            f'second-order transducer')
        return sensor

    def params(self) -> dict:
        """The transducer as the model's ``sensor.*`` parameters (dotted names), for a
        simulation that integrates it inside the model."""
        flat = {'sensor.model': self.model, 'sensor.location': self.location}
        if self.model == 'first_order':
            flat['sensor.rise_time'] = self.rise_time
        elif self.model == 'second_order':
            flat['sensor.natural_frequency'] = self.natural_frequency
            flat['sensor.damping'] = self.damping
        return flat

    def in_model(self, params):
        """``params`` (model Params) with this transducer integrated in the model."""
        return params.from_flat(self.params(), base=params)

    def matches(self, sensor) -> bool:
        """True if ``sensor`` (a :attr:`Recording.sensor` dict) is this transducer."""
        if not sensor or sensor.get('model') != self.model or (
                sensor.get('location') != self.location):
            return False

        def same(a, b):
            return abs(float(a) - float(b)) <= 1e-9 * max(abs(float(a)), abs(float(b)))

        if self.model == 'first_order':
            return same(sensor.get('rise_time', math.nan), self.rise_time)
        if self.model == 'second_order':
            return (same(sensor.get('natural_frequency', math.nan), self.natural_frequency)
                    and same(sensor.get('damping', math.nan), self.damping))
        return True

    def to_dict(self) -> dict:
        return {'model': self.model, 'rise_time_s': self.rise_time,
                'natural_frequency_hz': self.natural_frequency, 'damping': self.damping,
                'sample_rate_hz': self.sample_rate, 'location': self.location}

    def describe(self) -> str:
        """One line for the report."""
        if self.model == 'first_order':
            head = (f'first-order transducer, 10-90 % rise time {self.rise_time * 1e3:g} ms '
                    f'(tau = {self.rise_time / LN9 * 1e3:.3g} ms, -3 dB at '
                    f'{LN9 / (2 * math.pi * self.rise_time):.0f} Hz)')
        elif self.model == 'second_order':
            head = (f'second-order transducer, f_n = {self.natural_frequency:g} Hz, '
                    f'damping {self.damping:g}')
        else:
            head = 'ideal transducer (no filter)'
        logger = (f'logger at {self.sample_rate:g} Hz from the valve-opening edge'
                  if self.sample_rate > 0 else "no logger resampling (the trace's samples)")
        return f'{head}; {logger}; sensors at the {self.location} end of the lines'

    # --- the transducer as a linear system ---------------------------------------------

    def state_space(self):
        """(A, B, C) of the transducer, or None for the ideal one (pressures in, out)."""
        if self.model == 'first_order':
            tau = self.rise_time / LN9
            return np.array([[-1.0 / tau]]), np.array([1.0 / tau]), np.array([1.0])
        if self.model == 'second_order':
            w = 2.0 * math.pi * self.natural_frequency
            return (np.array([[0.0, 1.0], [-w * w, -2.0 * self.damping * w]]),
                    np.array([0.0, w * w]), np.array([1.0, 0.0]))
        return None

    def filter(self, t, u):
        """Transducer output at the instants ``t`` for the piecewise-linear input (t, u).

        Starts at rest at ``u[0]`` (steady state). Exact for the piecewise-linear input.
        """
        t = np.asarray(t, dtype=float)
        u = np.asarray(u, dtype=float)
        system = self.state_space()
        if system is None or u.size < 2:
            return u.copy()
        a, b, c = system
        steps = np.diff(t)
        h = float(np.median(steps))
        if np.all(np.abs(steps - h) <= _UNIFORM_REL * h):
            return _filter_uniform(a, b, c, h, u)
        return _filter_general(a, b, c, steps, u)

    def apply(self, trace, t_edge=None):
        """The trace as the instruments record it: a new Recording (notes say what was done).

        Parameters
        ----------
        trace : Recording
            A simulated trace (SI units).
        t_edge : float, optional
            Applied valve-opening edge on the trace's clock [s], the logger's phase; default:
            the trace's first sample.
        """
        from hydraulic_axis.compare.recording import Recording

        notes = list(trace.notes)
        in_model = (self.matches(trace.sensor) and trace.has('p_a_sensor')
                    and trace.has('p_b_sensor'))
        names = dict(PRESSURES[self.location])
        if in_model:
            names = {'p_a': 'p_a_sensor', 'p_b': 'p_b_sensor'}
        elif trace.has('p_a_sensor'):
            notes.append('sensor: the trace carries transducer readings p_a_sensor/p_b_sensor, '
                         'but not made with this sensor model (or with unknown parameters); '
                         'filtering its sampled pressures instead')
        if self.location == 'valve' and not all(trace.has(v) for v in names.values()):
            notes.append('sensor: the trace has no valve-port pressures (p_a_valve, p_b_valve);'
                         ' the transducers read the chamber pressures instead')
            names = dict(PRESSURES['cylinder'])
        t = trace.t
        grid, index = _logger_grid(t, self.sample_rate, t[0] if t_edge is None else t_edge)
        knots, u_at = _merge(t, grid, index)
        signals = {}
        for channel, values in trace.signals.items():
            if channel in ('p_a_valve', 'p_b_valve', 'p_a', 'p_b', 'p_a_sensor', 'p_b_sensor'):
                continue
            if channel == 'p_s':
                signals[channel] = _pick(self.filter(knots, u_at(values)), grid, index, knots)
            elif channel in ('valve', 'spool'):
                k = np.searchsorted(t, grid + _SNAP_S, side='right') - 1
                signals[channel] = values[np.clip(k, 0, None)]
            else:
                signals[channel] = np.interp(grid, t, values)
        for channel, source in names.items():
            if in_model:
                signals[channel] = np.interp(grid, t, trace[source])
            else:
                signals[channel] = _pick(self.filter(knots, u_at(trace[source])), grid, index,
                                         knots)
        if in_model:
            notes.append(f'sensor model on the simulation: {self.describe()}; transducers '
                         f'integrated inside the model (p_a_sensor, p_b_sensor at substep '
                         f'resolution), the logger reads them')
        else:
            notes.append(f'sensor model on the simulation: {self.describe()}')
        return Recording(t=grid, signals=signals, source=trace.source, notes=notes).check()


def preload():
    """Import and load what :meth:`SensorModel.filter` needs (scipy.linalg, the compiled loop).

    0.2-0.4 s in a fresh process; ``hydraulic-axis run`` calls this while its nodes run.
    """
    _filter_uniform(np.array([[-1.0]]), np.array([1.0]), np.array([1.0]), 1e-3, np.zeros(4))


def _augmented(a, b, h):
    """(Phi, G0, G1) with x(t+h) = Phi x(t) + G0 u(t) + G1 u(t+h) for u linear over [t, t+h]."""
    from scipy.linalg import expm

    n = a.shape[0]
    m = np.zeros((n + 2, n + 2))
    m[:n, :n] = a * h
    m[:n, n] = b * h
    m[n, n + 1] = 1.0
    e = expm(m)
    phi, gu, gs = e[:n, :n], e[:n, n], e[:n, n + 1]
    return phi, gu - gs, gs


def _filter_uniform(a, b, c, h, u):
    """The exact discretisation over one step h, applied by a compiled loop over the samples."""
    phi, g0, g1 = _augmented(a, b, h)
    x0 = -np.linalg.solve(a, b) * u[0]
    return _recursion()(phi, g0, g1, np.ascontiguousarray(c, dtype=float), x0,
                        np.ascontiguousarray(u, dtype=float))


_RECURSION = []


def _recursion():
    """``y = recur(phi, g0, g1, c, x0, u)``: x[k+1] = phi x[k] + g0 u[k] + g1 u[k+1], y = c x.

    Compiled with numba on first use (cached on disk, like the model's kernel).
    """
    if not _RECURSION:
        from hydraulic_axis.model.jit import njit

        @njit(cache=True)
        def recur(phi, g0, g1, c, x0, u):
            n = x0.size
            x = x0.copy()
            nxt = np.empty(n)
            y = np.empty(u.size)
            y[0] = np.dot(c, x)
            for k in range(u.size - 1):
                for i in range(n):
                    acc = g0[i] * u[k] + g1[i] * u[k + 1]
                    for j in range(n):
                        acc += phi[i, j] * x[j]
                    nxt[i] = acc
                x[:] = nxt
                y[k + 1] = np.dot(c, x)
            return y

        _RECURSION.append(recur)
    return _RECURSION[0]


def _filter_general(a, b, c, steps, u):
    cache = {}
    x = -np.linalg.solve(a, b) * u[0]
    y = np.empty(u.size)
    y[0] = c @ x
    for i, h in enumerate(steps.tolist()):
        key = round(h * 1e9)
        mats = cache.get(key)
        if mats is None:
            mats = cache[key] = _augmented(a, b, h)
        phi, g0, g1 = mats
        x = phi @ x + g0 * u[i] + g1 * u[i + 1]
        y[i + 1] = c @ x
    return y


def _logger_grid(t, rate, t_edge):
    """Logger instants within the trace and, for each, the index of the sample it falls on
    (-1: between samples)."""
    if not rate > 0:
        return t.copy(), np.arange(t.size)
    period = 1.0 / rate
    j0 = math.ceil((t[0] - t_edge) / period - 1e-6)
    j1 = math.floor((t[-1] - t_edge) / period + 1e-6)
    if j1 - j0 < 9:
        raise UserError(f'sensor.sample_rate_hz {rate:g}: fewer than 10 logger samples in the '
                        f'trace ({t[-1] - t[0]:g} s)')
    grid = t_edge + period * np.arange(j0, j1 + 1)
    k = np.clip(np.searchsorted(t, grid), 1, t.size - 1)
    nearest = np.where(np.abs(t[k - 1] - grid) <= np.abs(t[k] - grid), k - 1, k)
    on = np.abs(t[nearest] - grid) <= _SNAP_S
    grid = np.where(on, t[nearest], grid)
    grid = np.clip(grid, t[0], t[-1])
    return grid, np.where(on, nearest, -1)


def _merge(t, grid, index):
    """Knots = samples plus the logger instants between samples; u_at(values) on them."""
    extra = grid[index < 0]
    if extra.size == 0:
        return t, lambda values: values
    knots = np.union1d(t, extra)
    return knots, lambda values: np.interp(knots, t, values)


def _pick(y, grid, index, knots):
    if knots.size == grid.size and np.array_equal(knots, grid):
        return y
    return y[np.searchsorted(knots, grid)]
