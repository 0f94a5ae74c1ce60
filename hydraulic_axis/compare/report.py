# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Compare simulated features (and traces) with a measurement; the verdict as JSON and Markdown."""

import dataclasses
import json
import math

import numpy as np

from hydraulic_axis.compare.features import BAR, FEATURES
from hydraulic_axis.errors import EXIT_USAGE

TRACE_GRID_S = 1e-3
DETAIL_WINDOW_S = (0.9, 1.2)


@dataclasses.dataclass
class FeatureResult:
    """One row of the table; ``passed`` is None where nothing measured is compared."""

    name: str
    simulated: float
    measured: float
    unit: str
    tolerance: float
    basis: str
    source: str = ''
    explanation: str = ''
    paper_simulated: float = math.nan
    label: str = ''
    label_basis: str = ''

    @property
    def error(self) -> float:
        return self.simulated - self.measured

    @property
    def relative_error(self) -> float:
        if not math.isfinite(self.measured) or self.measured == 0:
            return math.nan
        return self.error / abs(self.measured)

    @property
    def checked(self) -> bool:
        return self.basis != 'absent' and math.isfinite(self.measured)

    @property
    def passed(self):
        if not self.checked:
            return None
        return bool(math.isfinite(self.simulated) and abs(self.error) <= self.tolerance + 1e-12)


@dataclasses.dataclass
class Report:
    """Everything ``compare`` found; ``.to_dict()`` is report.json, ``.markdown()`` report.md."""

    simulation: str
    measurement: str
    measurement_kind: str
    features: dict
    traces: dict
    sim_features: object
    meas_features: object = None
    sim_trace: object = None
    meas_trace: object = None
    measured: object = None
    notes: list = dataclasses.field(default_factory=list)
    reported_discrepancies: list = dataclasses.field(default_factory=list)
    conditions: dict = dataclasses.field(default_factory=dict)
    written: list = dataclasses.field(default_factory=list)
    preset: str = ''
    #: what is wrong with an input file (truncated / unfinished bag): no verdict, exit 2
    damage: list = dataclasses.field(default_factory=list)

    @property
    def passed(self) -> bool:
        checked = [f for f in self.features.values() if f.checked]
        return bool(checked) and all(f.passed for f in checked)

    @property
    def exit_code(self) -> int:
        if self.damage:
            return EXIT_USAGE   # damaged input: what it holds is compared, but no verdict
        return 0 if self.passed else 1

    @property
    def failing(self):
        return [f for f in self.features.values() if f.passed is False]

    def to_dict(self) -> dict:
        ev = self.sim_features.events
        return _clean({
            'pass': self.passed,
            'simulation': self.simulation,
            'measurement': self.measurement,
            'measurement_kind': self.measurement_kind,
            'features': {name: {
                'simulated': f.simulated, 'measured': f.measured, 'unit': f.unit,
                'error': f.error, 'relative_error': f.relative_error,
                'tolerance': f.tolerance if f.checked else None, 'pass': f.passed,
                'basis': f.basis, 'source': f.source, 'paper_simulated': f.paper_simulated,
                'label': f.label or None,
            } for name, f in self.features.items()},
            'preset': self.preset or None,
            'sensor': self.measured.sensor.to_dict() if self.measured is not None else None,
            'traces': self.traces,
            'events': {'simulation': _events_dict(ev), 'measurement': _events_dict(
                self.meas_features.events) if self.meas_features else None},
            'checked': sum(f.checked for f in self.features.values()),
            'failed': [f.name for f in self.failing],
            'notes': self.notes,
            'damaged_input': self.damage,
        })

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, allow_nan=False)

    def table(self) -> str:
        """The feature table in Markdown (also readable on a terminal)."""
        rows = ['| feature | simulated | measured | unit | error | rel. error | tolerance | '
                'pass | basis | simulated value is |',
                '|---|---:|---:|---|---:|---:|---:|:---:|---|---|']
        for f in self.features.values():
            verdict = {True: 'yes', False: '**NO**', None: '–'}[f.passed]
            rows.append(f'| {f.name} | {_fmt(f.simulated)} | {_fmt(f.measured)} | {f.unit} | '
                        f'{_fmt(f.error, sign=True)} | {_pct(f.relative_error)} | '
                        f'{"±" + _fmt(f.tolerance) if f.checked else "–"} | {verdict} | '
                        f'{f.basis} | {f.label or "–"} |')
        return '\n'.join(rows)

    def summary_line(self) -> str:
        checked = [f for f in self.features.values() if f.checked]
        failing = self.failing
        verdict = 'PASS' if self.passed else 'FAIL'
        text = f'{verdict}: {len(checked) - len(failing)} of {len(checked)} measured features ' \
               f'within tolerance'
        if failing:
            text += f' (outside: {", ".join(f.name for f in failing)})'
        if self.damage:
            text = (f'NO VERDICT, damaged input (truncated or unfinished bag; exit status '
                    f'{EXIT_USAGE}): on what it holds, {text}')
        return text

    def markdown(self) -> str:
        lines = [f'# Comparison: {self.simulation} vs. {self.measurement}', '',
                 f'**{self.summary_line()}**', '',
                 'error = simulated − measured; pass when |error| ≤ tolerance (the '
                 "measurement's uncertainty). basis: *measured* — a number the paper reports "
                 'for the measurement; *derived* — fixed by a sentence about the rig (not '
                 'measured); *absent* — nothing reported, simulated only. ' + LABEL_LEGEND, '',
                 self.table(), '']
        if self.measured is not None:
            lines += [f'Instruments applied to the simulation: {self.measured.sensor.describe()}.',
                      '']
        if self.failing:
            lines += ['## Outside tolerance', '']
            for f in self.failing:
                lines.append(f'- **{f.name}**: {_explain(f)}')
            lines.append('')
        if self.traces:
            lines += ['## Traces', '',
                      'Both traces aligned on their valve-opening edge (paper time line: opening '
                      'at 1 s), resampled onto a 1 ms grid.', '',
                      '| signal | window [s] | RMSE [bar] | max error [bar] | at t [s] | '
                      'detail RMSE [bar] | detail max error [bar] | at t [s] |',
                      '|---|---|---:|---:|---:|---:|---:|---:|']
            for name, m in self.traces.items():
                d = m.get('detail') or {}
                lines.append(f'| {name} | {m["window_s"][0]:.3f}–{m["window_s"][1]:.3f} | '
                             f'{_fmt(m["rmse_bar"])} | {_fmt(m["max_error_bar"], sign=True)} | '
                             f'{_fmt(m["t_max_error_s"])} | {_fmt(d.get("rmse_bar"))} | '
                             f'{_fmt(d.get("max_error_bar"), sign=True)} | '
                             f'{_fmt(d.get("t_max_error_s"))} |')
            lines.append('')
        if self.reported_discrepancies:
            lines += ["## The paper's own comparison (Section 4), for context", '']
            lines += [f'- {d.get("text", "")}' for d in self.reported_discrepancies]
            lines.append('')
        ev = self.sim_features.events
        lines += ['## How the features were found', '',
                  f'- simulation: valve opening at {ev.t_open:.4f} s (from the '
                  f'{ev.edge_method}), end stop at {_fmt(ev.t_end)} s (from the '
                  f'{ev.end_method}), valve closing at {ev.t_close:.4f} s (trace clock).']
        if self.meas_features is not None:
            mv = self.meas_features.events
            lines.append(f'- measurement: valve opening at {mv.t_open:.4f} s (from the '
                         f'{mv.edge_method}), end stop at {_fmt(mv.t_end)} s (from the '
                         f'{mv.end_method}).')
        lines += ['- windows, with T = end stop − opening: peak [0, 0.25 T], motion (median) '
                  '[0.25 T, 0.9 T] after the opening, end (median) the second half between end '
                  'stop and valve closing; definitions in hydraulic_axis/compare/features.py.']
        lines += [f'- {note}' for note in self.notes]
        lines += [''] + _label_section(self.features)
        sources = [f for f in self.features.values() if f.checked and f.source]
        if sources:
            lines += ['## Sources of the measured values', '']
            lines += [f'- **{f.name}** ({f.basis}): {f.source}' for f in sources]
        return '\n'.join(lines) + '\n'


@dataclasses.dataclass
class Comparison:
    """N simulations beside one measurement: one table, a column group per simulation.

    Each column is a full single :class:`Report` (its own features, events, notes); the first
    is the primary one (the ROS run of ``hydraulic-axis run``), whose verdict is the
    comparison's. report.json keeps the primary report's keys at the top level (``features``,
    ``pass``, ...) and adds ``columns``: one entry per simulation.
    """

    columns: list
    written: list = dataclasses.field(default_factory=list)

    @property
    def primary(self) -> Report:
        return self.columns[0]

    @property
    def passed(self) -> bool:
        return self.primary.passed

    @property
    def exit_code(self) -> int:
        return self.primary.exit_code

    @property
    def sim_features(self):
        return self.primary.sim_features

    def __getattr__(self, name):
        if name in ('simulation', 'measurement', 'sim_trace', 'meas_trace', 'meas_features',
                    'measured', 'conditions', 'features', 'traces', 'notes', 'preset'):
            return getattr(self.columns[0], name)
        raise AttributeError(name)

    def _title(self, report):
        return report.preset or report.simulation

    def to_dict(self) -> dict:
        out = self.primary.to_dict()
        out['columns'] = [dict(r.to_dict(), name=self._title(r)) for r in self.columns]
        return out

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, allow_nan=False)

    def table(self) -> str:
        """One row per feature: the measurement, then value / label / pass per simulation."""
        head = '| feature | unit | measured | tolerance | basis |'
        rule = '|---|---|---:|---:|---|'
        for r in self.columns:
            head += f' {self._title(r)} | error | is | pass |'
            rule += '---:|---:|---|:---:|'
        rows = [head, rule]
        for name, f in self.primary.features.items():
            line = (f'| {name} | {f.unit} | {_fmt(f.measured)} | '
                    f'{"±" + _fmt(f.tolerance) if f.checked else "–"} | {f.basis} |')
            for r in self.columns:
                g = r.features[name]
                verdict = {True: 'yes', False: '**NO**', None: '–'}[g.passed]
                line += (f' {_fmt(g.simulated)} | {_fmt(g.error, sign=True)} | '
                         f'{g.label or "–"} | {verdict} |')
            rows.append(line)
        return '\n'.join(rows)

    def summary_line(self) -> str:
        parts = [f'{self._title(r)}: {r.summary_line()}' for r in self.columns]
        return '; '.join(parts)

    def markdown(self) -> str:
        primary = self.primary
        lines = [f'# Comparison: {", ".join(self._title(r) for r in self.columns)} vs. '
                 f'{primary.measurement}', '']
        for r in self.columns:
            lines.append(f'- **{self._title(r)}** ({r.simulation}): {r.summary_line()}')
        lines += ['', 'error = simulated − measured; pass when |error| ≤ tolerance (the '
                  "measurement's uncertainty). basis: *measured* — a number the paper reports "
                  'for the measurement; *derived* — fixed by a sentence about the rig (not '
                  'measured); *absent* — nothing reported, simulated only. The *is* column '
                  'says what each simulated value is: *predicted* — an output of the model '
                  'that nothing was fitted to; *fitted* — the preset was fitted to it (or it '
                  'follows from a fitted value by continuity or geometry), so agreement is no '
                  'evidence; *boundary condition* — a value the model is given (supply, relief, '
                  'tank, pump delivery), no evidence either.', '', self.table(), '']
        if primary.measured is not None:
            lines += [f'Instruments applied to every simulation: '
                      f'{primary.measured.sensor.describe()}.', '']
        lines += _label_section(primary.features)
        for r in self.columns:
            if r.failing:
                lines += [f'## Outside tolerance: {self._title(r)}', '']
                lines += [f'- **{f.name}**: {_explain(f)}' for f in r.failing]
                lines.append('')
        if primary.reported_discrepancies:
            lines += ["## The paper's own comparison (Section 4), for context", '']
            lines += [f'- {d.get("text", "")}' for d in primary.reported_discrepancies]
            lines.append('')
        lines += ['## How the features were found', '']
        for r in self.columns:
            ev = r.sim_features.events
            lines.append(f'- {self._title(r)}: valve opening at {ev.t_open:.4f} s (from the '
                         f'{ev.edge_method}), end stop at {_fmt(ev.t_end)} s (from the '
                         f'{ev.end_method}), valve closing at {ev.t_close:.4f} s (trace clock).')
            lines += [f'  - {note}' for note in r.notes]
        lines += ['- windows, with T = end stop − opening: peak [0, 0.25 T], motion (median) '
                  '[0.25 T, 0.9 T] after the opening, end (median) the second half between end '
                  'stop and valve closing; definitions in hydraulic_axis/compare/features.py.',
                  '']
        sources = [f for f in primary.features.values() if f.checked and f.source]
        if sources:
            lines += ['## Sources of the measured values', '']
            lines += [f'- **{f.name}** ({f.basis}): {f.source}' for f in sources]
        return '\n'.join(lines) + '\n'


LABEL_LEGEND = ('The last column says what the simulated value is: *predicted* — an output of '
                'the model that nothing was fitted to; *fitted* — the preset was fitted to it '
                '(or it follows from a fitted value by continuity or geometry), so agreement '
                'is no evidence; *boundary condition* — a value the model is given (supply, '
                'relief, tank, pump delivery), no evidence either.')


def _label_section(features):
    lines = ['## What the simulated values are (labels)', '']
    lines += [f'- **{f.name}**: {f.label_basis}' for f in features.values() if f.label_basis]
    return lines + ['']


def _explain(f) -> str:
    if not math.isfinite(f.simulated):
        head = (f'not found in the simulation (measured {_fmt(f.measured)} ± '
                f'{_fmt(f.tolerance)} {f.unit}).')
    else:
        direction = 'high' if f.error > 0 else 'low'
        head = (f'simulated {_fmt(f.simulated)} {f.unit}, measured {_fmt(f.measured)} ± '
                f'{_fmt(f.tolerance)} {f.unit}: {_fmt(abs(f.error))} {f.unit} too {direction} '
                f'({_pct(f.relative_error)}).')
    return f'{head} {f.explanation}'.strip()


def compare_features(sim_values, measured_features, meas_values=None, preset=''):
    """Rows of the table: simulated values against a features file or a measured trace.

    Parameters
    ----------
    sim_values : dict
        Simulated features (name -> value).
    measured_features : dict
        name -> MeasuredFeature (its value is used unless ``meas_values`` is given; its
        uncertainty is the tolerance either way).
    meas_values : dict, optional
        Features extracted from a measured trace.
    preset : str, optional
        The simulation's preset: picks each feature's label (predicted / fitted / boundary
        condition) from the measurement file.
    """
    rows = {}
    for name, unit in FEATURES.items():
        m = measured_features[name]
        if meas_values is None:
            measured, basis, source = m.value, m.basis, m.source
        else:
            measured = meas_values[name]
            basis = 'measured' if math.isfinite(measured) and m.present else 'absent'
            source = 'extracted from the measured trace' if basis == 'measured' else (
                'not in the measured trace' if m.present else 'no tolerance for it')
        rows[name] = FeatureResult(name, float(sim_values[name]), float(measured), unit,
                                   m.uncertainty, basis, source, m.explanation,
                                   m.paper_simulated, m.label(preset), m.label_basis)
    return rows


def compare_traces(sim, sim_events, meas, meas_events, duration_s=3.0):
    """RMSE, max error and its time for p_A and p_B on the paper's time line [bar, s].

    Both traces are shifted so that their opening edges lie at ``valve_open_s`` and resampled
    linearly onto a 1 ms grid over their common span within [0, duration_s]; the same for the
    detail window 0.9–1.2 s (Figs. 12–13). Error = simulated − measured.
    """
    ts = sim_events.to_paper_time(sim.t)
    tm = meas_events.to_paper_time(meas.t)
    start = max(0.0, ts[0], tm[0])
    stop = min(duration_s, ts[-1], tm[-1])
    if stop - start < 10 * TRACE_GRID_S:
        return {}
    result = {}
    for name in ('p_a', 'p_b'):
        metrics = _trace_metrics(ts, sim[name], tm, meas[name], start, stop)
        detail = (max(start, DETAIL_WINDOW_S[0]), min(stop, DETAIL_WINDOW_S[1]))
        metrics['detail'] = (_trace_metrics(ts, sim[name], tm, meas[name], *detail)
                             if detail[1] - detail[0] > 10 * TRACE_GRID_S else None)
        result[name] = metrics
    return result


def _trace_metrics(ts, ys, tm, ym, start, stop):
    grid = start + TRACE_GRID_S * np.arange(int(round((stop - start) / TRACE_GRID_S)) + 1)
    grid = grid[grid <= stop + 1e-12]
    err = (np.interp(grid, ts, ys) - np.interp(grid, tm, ym)) / BAR
    k = int(np.argmax(np.abs(err)))
    return {'window_s': [float(grid[0]), float(grid[-1])],
            'rmse_bar': float(np.sqrt(np.mean(err ** 2))),
            'max_error_bar': float(err[k]), 't_max_error_s': float(grid[k]),
            'samples': int(grid.size)}


def _events_dict(ev):
    return {'t_open_s': ev.t_open, 't_close_s': ev.t_close, 't_end_stop_s': ev.t_end,
            'edge_from': ev.edge_method, 'end_stop_from': ev.end_method,
            'windows_s': {w: list(ev.window(w)) for w in ('peak', 'motion', 'end')}}


def _clean(obj):
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def _fmt(value, sign=False):
    if value is None or not math.isfinite(value):
        return '–'
    a = abs(value)
    digits = 4 if a < 1 else 3 if a < 10 else 2 if a < 100 else 1
    text = f'{value:+.{digits}f}' if sign else f'{value:.{digits}f}'
    return text


def _pct(value):
    return '–' if value is None or not math.isfinite(value) else f'{100 * value:+.1f} %'
