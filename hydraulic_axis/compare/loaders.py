# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Load a pressure/motion trace into one :class:`Recording`: SI units, one time base, numpy arrays.

Three sources are read:

- ``trace.csv`` written by ``hydraulic-axis simulate`` (``t [s],valve [-],x [m],...``);
- a data-logger CSV: a time column and ``p_A`` / ``p_B`` (optionally ``x``, ``v``, ``valve``,
  flows, supply pressure), units in the header (``time [ms]``, ``p_A [bar]``, ``pA (Pa)``,
  ``p_a_bar``), any sample rate, ``,`` ``;`` or tab separated (``;`` allows decimal commas);
- a bag (directory or ``.mcap``), see :mod:`hydraulic_axis.compare.bag_loader`.

Every mistake (unknown column or unit, a cell that is not a number, time running backwards)
raises :class:`~hydraulic_axis.errors.UserError` naming the file, line and column.
"""

import csv
import dataclasses
import math
from pathlib import Path
import re

import numpy as np

from hydraulic_axis.compare.bag_loader import read_bag
from hydraulic_axis.compare.recording import CHANNELS, Recording, UNITS
from hydraulic_axis.errors import UserError

_NAMES = {
    'time': ('t', 'time', 'timestamp', 'zeit', 'tsec'),
    'valve': ('valve', 'u', 'command', 'valvecommand', 'xv', 'spool', 'solenoid'),
    'x': ('x', 'xp', 'position', 'pos', 'pistonposition'),
    'v': ('v', 'vp', 'velocity', 'vel', 'pistonvelocity'),
    'p_a': ('pa', 'pressurea', 'pchambera', 'p1'),
    'p_b': ('pb', 'pressureb', 'pchamberb', 'p2'),
    'q_a': ('qa', 'flowa'),
    'q_b': ('qb', 'flowb'),
    'p_s': ('ps', 'supply', 'supplypressure', 'psupply'),
    'p_a_sensor': ('pasensor',),
    'p_b_sensor': ('pbsensor',),
}
_NAME_TO_CHANNEL = {alias: ch for ch, aliases in _NAMES.items() for alias in aliases}
_SUFFIX_UNITS = ('bar', 'pa', 'kpa', 'mpa', 'psi', 'ms', 's', 'mm', 'm', 'lpm', 'mps')
_SUFFIX_MAP = {'lpm': 'l/min', 'mps': 'm/s'}


def _split_header(cell: str):
    """``'p_A [bar]'`` -> (``'pa'``, ``'bar'``); unit None when the header has none."""
    text = cell.strip().strip('"').strip()
    match = re.fullmatch(r'(.*?)\s*[\[(](.*?)[\])]\s*', text)
    if match:
        name, unit = match.group(1), match.group(2).strip().lower().replace(' ', '')
    else:
        name, unit = text, None
    key = re.sub(r'[\s_\-.]', '', name.lower())
    if unit is None and key not in _NAME_TO_CHANNEL:
        for suffix in _SUFFIX_UNITS:
            stem = key[:-len(suffix)]
            if key.endswith(suffix) and stem in _NAME_TO_CHANNEL:
                return stem, _SUFFIX_MAP.get(suffix, suffix)
    return key, unit


def _column_plan(header, path):
    plan = {}
    for col, cell in enumerate(header, start=1):
        key, unit = _split_header(cell)
        channel = _NAME_TO_CHANNEL.get(key)
        if channel is None:
            continue
        quantity = 'time' if channel == 'time' else CHANNELS[channel][0]
        if unit is None:
            if quantity == 'ratio':
                unit = '-'
            else:
                raise UserError(f'{path}: line 1, column {col} ({cell.strip()!r}): no unit in '
                                f'the header; write it like '
                                f'"{cell.strip()} [{_example(quantity)}]"')
        unit = unit.replace('³', '^3')
        factor = UNITS[quantity].get(unit)
        if factor is None:
            known = ', '.join(k for k in UNITS[quantity] if k)
            raise UserError(f'{path}: line 1, column {col} ({cell.strip()!r}): unit {unit!r} is '
                            f'not a {quantity} unit; use one of {known}')
        if channel in plan:
            raise UserError(f'{path}: line 1, column {col} ({cell.strip()!r}): {channel} appears '
                            f'twice (also column {plan[channel][0] + 1})')
        plan[channel] = (col - 1, factor)
    if 'time' not in plan:
        raise UserError(f'{path}: line 1: no time column (expected e.g. "t [s]" or "time [ms]" '
                        f'in the header {",".join(h.strip() for h in header)!r})')
    for channel in ('p_a', 'p_b'):
        if channel not in plan:
            raise UserError(f'{path}: line 1: no {channel} column (expected e.g. '
                            f'"{channel} [Pa]" or "p_{channel[-1].upper()} [bar]")')
    return plan


def _example(quantity):
    return {'time': 's', 'pressure': 'bar', 'length': 'm', 'speed': 'm/s',
            'flow': 'l/min'}.get(quantity, '-')


def read_csv(path) -> Recording:
    """Read a ``trace.csv`` or data-logger CSV into a :class:`Recording` (SI units).

    Parameters
    ----------
    path : str or Path
        The CSV file. Line 1 is the header; lines starting with ``#`` and blank lines are skipped.

    Raises
    ------
    UserError
        File missing/empty, no time or pressure column, unknown unit, a cell that is not a
        number (named by line and column), or time not strictly increasing.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding='utf-8-sig')
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f'{path}: cannot read CSV: {exc}') from None
    lines = [(n, line) for n, line in enumerate(text.splitlines(), start=1)
             if line.strip() and not line.lstrip().startswith('#')]
    if not lines:
        raise UserError(f'{path}: empty CSV file')
    head_no, head_line = lines[0]
    delimiter = max((',', ';', '\t'), key=head_line.count)
    decimal_comma = delimiter != ','
    header = next(csv.reader([head_line], delimiter=delimiter))
    plan = _column_plan(header, path)
    if len(lines) < 2:
        raise UserError(f'{path}: the CSV has a header but no data rows')
    ncols = len(header)
    rows = np.empty((len(lines) - 1, ncols))
    used = {c for c, _ in plan.values()}
    for i, row in enumerate(csv.reader([ln for _, ln in lines[1:]], delimiter=delimiter)):
        if len(row) != ncols:
            raise UserError(f'{path}: line {lines[i + 1][0]}: {len(row)} fields, the header '
                            f'has {ncols}')
        if decimal_comma:
            row = [cell.replace(',', '.') for cell in row]
        try:
            rows[i] = [float(cell) for cell in row]
            continue
        except ValueError:
            pass
        for col, cell in enumerate(row):
            try:
                rows[i, col] = float(cell)
            except ValueError:
                if col in used:
                    raise UserError(f'{path}: line {lines[i + 1][0]}, column {col + 1} '
                                    f'({header[col].strip()!r}): {cell.strip()!r} is not a '
                                    f'number') from None
                rows[i, col] = math.nan
    t_col, t_factor = plan.pop('time')
    t = rows[:, t_col] * t_factor
    if not np.all(np.isfinite(t)):
        bad = int(np.flatnonzero(~np.isfinite(t))[0])
        raise UserError(f'{path}: line {lines[bad + 1][0]}, column {t_col + 1}: time is not '
                        f'finite')
    steps = np.diff(t)
    if np.any(steps <= 0):
        bad = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise UserError(f'{path}: line {lines[bad + 1][0]}, column {t_col + 1} '
                        f'({header[t_col].strip()!r}): time does not increase '
                        f'({t[bad - 1] / t_factor:g} then {t[bad] / t_factor:g})')
    signals = {}
    for channel, (col, factor) in plan.items():
        values = rows[:, col] * factor
        if not np.all(np.isfinite(values)):
            bad = int(np.flatnonzero(~np.isfinite(values))[0])
            raise UserError(f'{path}: line {lines[bad + 1][0]}, column {col + 1} '
                            f'({header[col].strip()!r}): value is not finite')
        signals[channel] = values
    return Recording(t=t, signals=signals, source=str(path)).check()


def is_bag(path) -> bool:
    path = Path(path)
    return path.is_dir() or path.suffix == '.mcap'


def load_trace(path, bag_signals=None, atmospheric_pressure=None, namespace=None,
               option='--namespace') -> Recording:
    """Load a trace from a CSV file, a bag directory or an ``.mcap`` file.

    Parameters
    ----------
    path : str or Path
        ``*.csv``, a bag directory or ``*.mcap``.
    bag_signals : dict, optional
        Overrides of the bag topic/field mapping, see
        :func:`hydraulic_axis.compare.bag_loader.read_bag`.
    atmospheric_pressure : float, optional
        [Pa] subtracted from a bag's absolute FluidPressure readings (default 101325).
    namespace : str, optional
        Namespace of a bag's plant topics (default: the one namespace the bag holds them in,
        see :func:`hydraulic_axis.compare.bag_loader.resolve_namespace`).
    """
    path = Path(path)
    if not path.exists():
        raise UserError(f'{path}: no such file or directory')
    if is_bag(path):
        kwargs = {} if atmospheric_pressure is None else {
            'atmospheric_pressure': atmospheric_pressure}
        return read_bag(path, bag_signals, namespace, option=option, **kwargs)
    if path.suffix.lower() in ('.csv', '.txt', '.tsv'):
        return read_csv(path)
    raise UserError(f'{path}: not a trace (expected a .csv file, a bag directory or an .mcap)')


def sensor_of(params):
    """The ``sensor.*`` parameters of a Params as the dict of :attr:`Recording.sensor`."""
    return dataclasses.asdict(params.sensor)


def from_model(trace, source='simulation') -> Recording:
    """A :class:`Recording` from :func:`hydraulic_axis.model.simulate`'s result (no file).

    The transducer readings p_a_sensor / p_b_sensor come along with the model's ``sensor.*``
    parameters (:attr:`Recording.sensor`) when the model had a transducer.
    """
    names = {'valve': 'u', 'spool': 'spool', 'x': 'x', 'v': 'v', 'p_a': 'p_a', 'p_b': 'p_b',
             'q_a': 'q_a', 'q_b': 'q_b', 'p_a_valve': 'p_a_valve', 'p_b_valve': 'p_b_valve'}
    params = getattr(trace, 'params', None)
    sensor = None
    if params is not None and params.sensor.model != 'none':
        names.update(p_a_sensor='p_a_sensor', p_b_sensor='p_b_sensor')
        sensor = sensor_of(params)
    signals = {ch: np.asarray(getattr(trace, attr), dtype=float) for ch, attr in names.items()
               if getattr(trace, attr, None) is not None}
    if params is not None and getattr(getattr(params, 'supply', None), 'mode', '') == 'pump':
        signals['p_s'] = np.asarray(trace.p_s, dtype=float)
    return Recording(t=np.asarray(trace.t, dtype=float), signals=signals, source=source,
                     sensor=sensor).check()
