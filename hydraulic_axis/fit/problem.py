# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""What is fitted or swept: parameters (by name, bounds, start) and experiments.

A problem file (YAML) holds both; the command line can give the same for one experiment::

    parameters:
      friction.coulomb: {start: 200.0, lower: 0.0, upper: 1000.0}
      friction.viscous: {start: 220.0, lower: 0.0, upper: 2000.0, uncertainty: 50.0}
    experiments:
      - name: paper
        measurement: config/measurements/gregov2010.yaml  # features YAML, logger CSV or bag
        preset: lab_rig                 # or params: FILE (ROS params file)
        set: {load.mass: 2.0}           # fixed overrides of this experiment
        program: {start_delay: 1.0, on_time: 1.0}   # the PLC valve program (valve_program.py)
        duration: 3.0                   # [s], default from the measurement's conditions
        dt: 0.001                       # output step of the simulation [s]
        features: [p_a_motion_bar, velocity_mps]    # default: every stated feature
        signals: [p_a, p_b]             # trace residuals (CSV / bag only)
        sigma: {p_a: 20000.0}           # trace noise per signal [SI units]
        tolerances: FILE                # features file judging a trace (uncertainties, sensor)
        use: features                   # features | trace | both (CSV / bag)
        align: offset                   # trace only: offset | valve | pressure (below)
    options: {method: trf, starts: 8, seed: 1}   # also fd_step, max_evals, generations,
    #                                              popsize, smooth

Relative paths are taken from the problem file's directory (measurements and params files).

How a measured trace's clock is put on the model's (``align``, trace residuals only):

- ``offset`` (default without a valve column, e.g. the logger format
  ``time [ms],p_A [bar],p_B [bar]``): the time of the valve command on the measurement's clock
  is unknown; it is a profiled parameter of the fit. For every parameter set the lag
  ``L`` between the model's command and the measurement's reference edge (its pressure rise) is
  the one that minimises the trace residuals (a 1-D search on a cubic spline of the model
  trace, refined by Gauss-Newton), and its interval is reported. A time shift of the data then
  costs the fit nothing, whatever the noise on the measured rise;
- ``valve`` (default with a valve column): the measured command edge is put on the model's;
- ``pressure``: each trace's own pressure rise (p_A 2 bar above its initial level) on the
  other's; biased by the noise on the measured rise, kept for comparison with ``compare``.
Each experiment keeps the model parameters as a flat dict (``Params`` classes are built per
process from it, so experiments travel to Dask workers as plain data).
"""

import dataclasses
import math
from pathlib import Path
from typing import Optional

import numpy as np

from hydraulic_axis import yamlutil
from hydraulic_axis.errors import UserError

TRACE_SIGNALS = ('p_a', 'p_b', 'x', 'v', 'q_a', 'q_b')
#: default trace noise (1 sigma) when neither the problem nor the tolerances file states one
#: [SI]: pressure from the features file's motion-pressure uncertainty (see default_sigma)
DEFAULT_SIGMA = {'x': 1e-3, 'v': 0.01, 'q_a': 0.5e-3 / 60.0, 'q_b': 0.5e-3 / 60.0}
PRE_EDGE_S = 0.05
PENALTY = 30.0
USES = ('features', 'trace', 'both')
ALIGNS = ('offset', 'valve', 'pressure')
#: align offset: the lag is searched within this distance of the model's own rise lag [s]
OFFSET_SEARCH_S = 2e-3
#: align offset: the trace window ends this much before the simulated time, so that every
#: lag searched stays within the simulation [s]
OFFSET_MARGIN_S = 0.1


class ProblemError(UserError):
    """A parameter or experiment of the problem is ill-defined; the message says where."""


@dataclasses.dataclass(frozen=True)
class FitParameter:
    """One free parameter: dotted name, start value, bounds [its unit], optional 1-sigma."""

    name: str
    start: float
    lower: float
    upper: float
    uncertainty: float = math.nan

    @property
    def span(self) -> float:
        return self.upper - self.lower

    def to_unit(self, value):
        """Value -> position in [0, 1] between the bounds."""
        return (np.asarray(value, dtype=float) - self.lower) / self.span

    def from_unit(self, z):
        return self.lower + np.asarray(z, dtype=float) * self.span


def make_parameter(name, start=None, lower=None, upper=None, uncertainty=None, base=None,
                   where='--param'):
    """A checked :class:`FitParameter`; missing start/bounds from ``base`` and the ParamSpec."""
    from hydraulic_axis.model.params import SPECS_BY_NAME
    spec = SPECS_BY_NAME.get(name)
    if spec is None:
        raise ProblemError(f'{where}: unknown parameter {name!r} (known: '
                           f'{", ".join(SPECS_BY_NAME)})')
    if spec.type is not float:
        raise ProblemError(f'{where}: {name} is not a real-valued parameter ({spec.range_text()})'
                           f'; it cannot be fitted or swept')
    flat = (base or {})
    start = flat.get(name, spec.default) if start is None else start
    lower = spec.min if lower is None else lower
    upper = spec.max if upper is None else upper
    values = {}
    for key, value in (('start', start), ('lower', lower), ('upper', upper)):
        if value is None:
            raise ProblemError(f'{where}: {name}: no {key} bound given and the parameter has '
                               f'none ({spec.range_text()})')
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not math.isfinite(value):
            raise ProblemError(f'{where}: {name}: {key} must be a finite number, got {value!r}')
        values[key] = float(value)
    if not values['lower'] < values['upper']:
        raise ProblemError(f'{where}: {name}: expected lower < upper, got '
                           f'{values["lower"]:g} .. {values["upper"]:g}')
    for key in ('lower', 'upper'):
        try:
            spec.check(values[key])
        except UserError:
            raise ProblemError(f'{where}: {name}: {key} = {values[key]:g} is outside the '
                               f'parameter range ({spec.range_text()})') from None
    if not values['lower'] <= values['start'] <= values['upper']:
        raise ProblemError(f'{where}: {name}: start {values["start"]:g} outside the bounds '
                           f'{values["lower"]:g} .. {values["upper"]:g}')
    sd = math.nan if uncertainty is None else uncertainty
    if uncertainty is not None and (isinstance(sd, bool) or not isinstance(sd, (int, float))
                                    or not (sd > 0 and math.isfinite(sd))):
        raise ProblemError(f'{where}: {name}: uncertainty must be a number > 0, got {sd!r}')
    return FitParameter(name, values['start'], values['lower'], values['upper'], float(sd))


def parse_parameter(text, base=None):
    """``NAME``, ``NAME=START``, ``NAME=START:LOWER:UPPER`` or ``NAME=:LOWER:UPPER``."""
    name, sep, rest = text.partition('=')
    name = name.strip()
    fields = [f.strip() for f in rest.split(':')] if sep else []
    if not name or len(fields) not in (0, 1, 3):
        raise ProblemError(f'--param {text!r}: expected NAME, NAME=START or '
                           f'NAME=START:LOWER:UPPER (START may be empty)')
    numbers = []
    for field in fields:
        if field == '':
            numbers.append(None)
            continue
        try:
            numbers.append(float(field))
        except ValueError:
            raise ProblemError(f'--param {text!r}: {field!r} is not a number') from None
    numbers += [None] * (3 - len(numbers))
    return make_parameter(name, *numbers, base=base, where=f'--param {text}')


@dataclasses.dataclass
class Experiment:
    """One measured experiment and how the model reproduces it (picklable plain data)."""

    name: str
    base_flat: dict
    source: str
    program: object
    duration: float
    dt: float
    measurement: object
    features: tuple
    use: str = 'features'
    trace: object = None
    signals: tuple = ()
    sigma: dict = dataclasses.field(default_factory=dict)
    edge: str = 'valve'
    align: str = 'valve'
    reference_edge: str = 'valve'
    reference_time: float = math.nan
    trace_times: Optional[np.ndarray] = None
    trace_values: dict = dataclasses.field(default_factory=dict)
    measured_features: dict = dataclasses.field(default_factory=dict)
    #: trace residuals as means over this many samples (times sqrt of it); the coarse
    #: stages of a fit (solve.fit), 1 for the samples themselves
    smooth_block: int = 1

    @property
    def has_trace(self) -> bool:
        return self.trace is not None

    @property
    def uses_features(self) -> bool:
        return self.use in ('features', 'both')

    @property
    def uses_trace(self) -> bool:
        return self.has_trace and self.use in ('trace', 'both')

    @property
    def profiles_offset(self) -> bool:
        """True when the command time on the measurement's clock is a profiled parameter."""
        return self.uses_trace and self.align == 'offset'

    def feature_targets(self):
        """[(name, measured value, uncertainty)] of the features this experiment fits."""
        out = []
        for name in self.features:
            if self.has_trace:
                value = self.measured_features.get(name, math.nan)
            else:
                value = self.measurement.features[name].value
            tol = self.measurement.features[name].uncertainty
            out.append((name, value, tol))
        return out


def _program(spec, conditions, where):
    from hydraulic_axis.model.valve_program import ValveProgram
    kwargs = {'start_delay': conditions['valve_open_s'],
              'on_time': conditions['valve_close_s'] - conditions['valve_open_s'],
              'direction': str(conditions.get('direction', 'extend'))}
    if spec:
        if not isinstance(spec, dict):
            raise ProblemError(f'{where}: program: expected a mapping of ValveProgram '
                               f'arguments (start_delay, on_time, pause, repetitions, ...)')
        kwargs.update(spec)
    try:
        return ValveProgram(**kwargs)
    except TypeError as exc:
        raise ProblemError(f'{where}: program: {exc}') from None
    except UserError as exc:
        raise ProblemError(f'{where}: program: {exc}') from None


def _base_params(preset, params_file, overrides, where):
    from hydraulic_axis.model import DEFAULT_PRESET, load_params, load_preset, Params
    from hydraulic_axis.model.params import SPECS_BY_NAME
    if preset and params_file:
        raise ProblemError(f'{where}: give preset or params, not both')
    if params_file:
        params = load_params(params_file)
    else:
        try:
            params = load_preset(preset or DEFAULT_PRESET)
        except UserError as exc:   # name where: the command line's --preset, a problem file's
            raise ProblemError(f'{where}: preset: {exc}') from None
    flat = {}
    for name, value in (overrides or {}).items():
        spec = SPECS_BY_NAME.get(name)
        if spec is None:
            raise ProblemError(f'{where}: set: unknown parameter {name!r}')
        flat[name] = spec.parse(value) if isinstance(value, str) and spec.type is not str \
            else value
    try:
        return Params.from_flat(flat, base=params).to_flat()
    except UserError as exc:
        raise ProblemError(f'{where}: set: {exc}') from None


def default_sigma(signal, tolerances):
    """1-sigma noise of a measured trace signal [SI] when none is stated.

    Pressures: the features file's uncertainty of the motion pressure of that chamber (the
    reading precision of the measured curve); other signals: :data:`DEFAULT_SIGMA`.
    """
    from hydraulic_axis.compare.features import BAR
    if signal in ('p_a', 'p_b'):
        feature = tolerances.features.get(f'{signal}_motion_bar')
        if feature is not None and feature.present and feature.uncertainty > 0:
            return feature.uncertainty * BAR
        return 0.5 * BAR
    return DEFAULT_SIGMA[signal]


def make_experiment(name, measurement_path=None, preset=None, params_file=None, overrides=None,
                    program=None, duration=None, dt=1e-3, features=None, signals=None,
                    sigma=None, tolerances=None, use=None,
                    bag_signals=None, where='experiment', align=None) -> Experiment:
    """Load the measurement and the base parameters; check everything a user can get wrong."""
    from hydraulic_axis.compare import extract, load_measurement, load_trace
    from hydraulic_axis.compare.features import FEATURES
    from hydraulic_axis.compare.measurements import is_features_file
    from hydraulic_axis.model import DEFAULT_PRESET
    base_flat = _base_params(preset, params_file, overrides, where)
    source = str(params_file) if params_file else f'preset {preset or DEFAULT_PRESET}'
    is_trace = measurement_path is not None and not is_features_file(measurement_path)
    meas = load_measurement(tolerances if is_trace else measurement_path)
    cond = meas.conditions
    prog = _program(program, cond, where)
    duration = float(cond.get('duration_s', 3.0) if duration is None else duration)
    if not (math.isfinite(duration) and 0 < duration <= 3600):
        raise ProblemError(f'{where}: duration: expected 0 < duration <= 3600 s, got {duration}')
    if not (isinstance(dt, (int, float)) and 1e-6 <= dt <= 0.1 and dt < duration):
        raise ProblemError(f'{where}: dt: expected 1e-6 <= dt <= 0.1 s (< duration), got {dt!r}')
    use = use or ('trace' if is_trace else 'features')
    if use not in USES:
        raise ProblemError(f'{where}: use: expected one of {", ".join(USES)}, got {use!r}')
    if not is_trace and align is not None:
        raise ProblemError(f'{where}: align: {align!r} needs a measured trace (CSV or bag)')
    if not is_trace and use != 'features':
        raise ProblemError(f'{where}: use: {use!r} needs a measured trace (CSV or bag), '
                           f'{measurement_path or "the features file"} has only features')
    exp = Experiment(name, base_flat, source, prog, duration, float(dt), meas, (), use)
    if is_trace:
        trace = load_trace(measurement_path, bag_signals)
        if trace.damage:   # a fit of part of a recording would look like one of all of it
            raise ProblemError(f'{where}: measurement {trace.damage[0]}; not fitted (reindex '
                               f'it if what it holds is what you mean to fit)')
        exp.trace = trace
        exp.edge = 'valve' if trace.has('valve') else 'pressure'
        if align is None:
            align = 'valve' if trace.has('valve') else 'offset'
        if align not in ALIGNS:
            raise ProblemError(f'{where}: align: expected one of {", ".join(ALIGNS)}, '
                               f'got {align!r}')
        if align == 'valve' and not trace.has('valve'):
            raise ProblemError(f'{where}: align: valve needs a valve column in '
                               f'{measurement_path}; it has none (use offset)')
        exp.align = align
        end = 'position' if trace.has('x') else 'pressure'
        feats = extract(trace, edge=exp.edge, end=end, valve_open_s=cond['valve_open_s'],
                        on_time_s=prog.on_time)
        exp.measured_features = dict(feats.values)
        signals = tuple(signals or [s for s in ('p_a', 'p_b') if trace.has(s)])
        for s in signals:
            if s not in TRACE_SIGNALS:
                raise ProblemError(f'{where}: signals: unknown signal {s!r} (known: '
                                   f'{", ".join(TRACE_SIGNALS)})')
            if not trace.has(s):
                raise ProblemError(f'{where}: signals: {measurement_path} has no {s} signal')
        exp.signals = signals
        stated = dict(sigma or {})
        for s, value in stated.items():
            if s not in signals:
                raise ProblemError(f'{where}: sigma: {s!r} is not one of the fitted signals '
                                   f'{", ".join(signals)}')
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not (value > 0 and math.isfinite(value)):
                raise ProblemError(f'{where}: sigma.{s}: expected a number > 0 [SI], '
                                   f'got {value!r}')
        exp.sigma = {s: float(stated.get(s, default_sigma(s, meas))) for s in signals}
        t_open = feats.events.t_open
        exp.reference_edge = exp.edge
        if align == 'pressure' and exp.edge != 'pressure':
            from hydraulic_axis.compare.features import find_opening
            t_open = find_opening(trace, 'pressure', prog.on_time)[0]
            exp.reference_edge = 'pressure'
        exp.reference_time = float(t_open)
        rel = trace.t - t_open
        margin = OFFSET_MARGIN_S if align == 'offset' else 2 * dt
        keep = (rel >= -min(PRE_EDGE_S, prog.start_delay)) & \
            (rel <= duration - prog.start_delay - margin)
        if np.count_nonzero(keep) < 10:
            raise ProblemError(f'{where}: {measurement_path}: fewer than 10 samples overlap '
                               f'the simulated {duration:g} s around the valve opening')
        exp.trace_times = rel[keep]
        exp.trace_values = {s: np.asarray(trace[s], dtype=float)[keep] for s in signals}
        available = [n for n in FEATURES if math.isfinite(exp.measured_features.get(n, math.nan))
                     and meas.features[n].present and meas.features[n].uncertainty > 0]
    else:
        available = [n for n in FEATURES if meas.features[n].present and
                     meas.features[n].uncertainty > 0]
    if features is None:
        chosen = tuple(available)
    else:
        chosen = tuple(features)
        for f in chosen:
            if f not in FEATURES:
                raise ProblemError(f'{where}: features: unknown feature {f!r} (known: '
                                   f'{", ".join(FEATURES)})')
            if f not in available:
                raise ProblemError(f'{where}: features: {f} has no measured value with an '
                                   f'uncertainty > 0 in {measurement_path or meas.path}')
    if exp.uses_features and not chosen:
        raise ProblemError(f'{where}: no feature to fit (none stated with an uncertainty > 0)')
    exp.features = chosen
    return exp


@dataclasses.dataclass
class Problem:
    """Free parameters and the experiments fitted together; options of the method."""

    parameters: list
    experiments: list
    options: dict = dataclasses.field(default_factory=dict)

    @property
    def names(self):
        return [p.name for p in self.parameters]

    def to_unit(self, values):
        return np.array([p.to_unit(v) for p, v in zip(self.parameters, values)])

    def from_unit(self, z):
        return np.array([p.from_unit(zi) for p, zi in zip(self.parameters, z)])

    @property
    def start(self):
        return np.array([p.start for p in self.parameters])

    @property
    def spans(self):
        return np.array([p.span for p in self.parameters])

    def check(self):
        if not self.parameters:
            raise ProblemError('no parameter to fit: give --param NAME[=START:LOWER:UPPER] or '
                               'a problem file with parameters')
        names = self.names
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise ProblemError(f'parameter given twice: {", ".join(sorted(dup))}')
        if not self.experiments:
            raise ProblemError('no experiment to fit')
        return self


def _resolve(path, root):
    if path is None:
        return None
    p = Path(str(path))
    return p if p.is_absolute() or root is None else root / p


def load_problem(path) -> Problem:
    """Read a problem file (see the module docstring); ProblemError names the key at fault."""
    path = Path(path)
    try:
        data = yamlutil.safe_load(path.read_text(encoding='utf-8'))
    except OSError as exc:
        raise ProblemError(f'{path}: cannot read problem file ({exc.strerror})') from None
    except yamlutil.YAMLError as exc:
        raise ProblemError(f'{path}: not valid YAML ({str(exc).splitlines()[0]})') from None
    if not isinstance(data, dict):
        raise ProblemError(f'{path}: expected a mapping with parameters and experiments')
    unknown = set(data) - {'parameters', 'experiments', 'options'}
    if unknown:
        raise ProblemError(f'{path}: unknown key(s) {", ".join(sorted(unknown))} (expected '
                           f'parameters, experiments, options)')
    root = path.parent
    raw_exps = data.get('experiments') or []
    if not isinstance(raw_exps, list):
        raise ProblemError(f'{path}: experiments: expected a list')
    experiments = []
    keys = {'name', 'measurement', 'preset', 'params', 'set', 'program', 'duration', 'dt',
            'features', 'signals', 'sigma', 'tolerances', 'use',
            'bag_signals', 'align'}
    for i, entry in enumerate(raw_exps):
        where = f'{path}: experiments[{i}]'
        if not isinstance(entry, dict):
            raise ProblemError(f'{where}: expected a mapping')
        bad = set(entry) - keys
        if bad:
            raise ProblemError(f'{where}: unknown key(s) {", ".join(sorted(bad))}')
        experiments.append(make_experiment(
            str(entry.get('name', f'experiment{i}')),
            _resolve(entry.get('measurement'), root), entry.get('preset'),
            _resolve(entry.get('params'), root), entry.get('set'), entry.get('program'),
            entry.get('duration'), entry.get('dt', 1e-3), entry.get('features'),
            entry.get('signals'), entry.get('sigma'), _resolve(entry.get('tolerances'), root),
            entry.get('use'), entry.get('bag_signals'),
            where, entry.get('align')))
    raw_params = data.get('parameters') or {}
    if not isinstance(raw_params, dict):
        raise ProblemError(f'{path}: parameters: expected a mapping NAME: {{start, lower, '
                           f'upper}}')
    base = experiments[0].base_flat if experiments else None
    parameters = []
    for name, entry in raw_params.items():
        entry = entry or {}
        if not isinstance(entry, dict) or set(entry) - {'start', 'lower', 'upper',
                                                        'uncertainty'}:
            raise ProblemError(f'{path}: parameters.{name}: expected a mapping with start, '
                               f'lower, upper (and uncertainty)')
        parameters.append(make_parameter(str(name), entry.get('start'), entry.get('lower'),
                                         entry.get('upper'), entry.get('uncertainty'), base,
                                         f'{path}: parameters.{name}'))
    options = data.get('options') or {}
    if not isinstance(options, dict):
        raise ProblemError(f'{path}: options: expected a mapping')
    return Problem(parameters, experiments, dict(options))
