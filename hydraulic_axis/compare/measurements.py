# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Measured features (``config/measurements/*.yaml``): loading and validation.

A features file holds, per feature of :data:`hydraulic_axis.compare.features.FEATURES`, its
``basis`` (``measured``, ``derived`` or ``absent``) and, unless absent, ``value``, ``unit``,
``uncertainty`` (the tolerance, same unit), ``source`` and ``uncertainty_basis``; optionally
``label`` ({preset: ``predicted`` | ``fitted`` | ``boundary condition``}, key ``default`` for
any other preset) with ``label_basis`` (why); plus the experiment ``conditions`` and the
``sensor`` (transducer + data logger, :class:`~hydraulic_axis.compare.sensor.SensorModel`).
See ``config/measurements/gregov2010.yaml``.
"""

import dataclasses
import math
from pathlib import Path

from hydraulic_axis import yamlutil
from hydraulic_axis.compare.features import FEATURES
from hydraulic_axis.compare.sensor import SensorModel
from hydraulic_axis.errors import UserError
from hydraulic_axis.paths import config_dir

BASES = ('measured', 'derived', 'absent')
#: what a simulated value is, per preset: an output of the model, a number the model was fitted
#: to, or a value the model is given (supply, tank, pump delivery)
LABELS = ('predicted', 'fitted', 'boundary condition')
REQUIRED_KEYS = ('value', 'unit', 'uncertainty', 'source', 'uncertainty_basis')
CONDITIONS = {
    'supply_pressure_bar': 210.0,
    'valve_open_s': 1.0,
    'valve_close_s': 2.0,
    'duration_s': 3.0,
}

#: convertible units: unit -> (canonical unit, factor to it)
_CONVERSIONS = {
    'bar': ('bar', 1.0), 'pa': ('bar', 1e-5), 'kpa': ('bar', 1e-2), 'mpa': ('bar', 10.0),
    'l/min': ('l/min', 1.0), 'lpm': ('l/min', 1.0), 'm^3/s': ('l/min', 6e4),
    'm/s': ('m/s', 1.0), 'mm/s': ('m/s', 1e-3),
    's': ('s', 1.0), 'ms': ('s', 1e-3),
}


def default_path() -> Path:
    return config_dir() / 'measurements' / 'gregov2010.yaml'


@dataclasses.dataclass(frozen=True)
class MeasuredFeature:
    """One feature of the measurement, in the unit of FEATURES (value NaN when absent)."""

    name: str
    basis: str
    value: float
    unit: str
    uncertainty: float
    source: str = ''
    uncertainty_basis: str = ''
    paper_simulated: float = math.nan
    explanation: str = ''
    labels: dict = dataclasses.field(default_factory=dict)
    label_basis: str = ''

    @property
    def present(self) -> bool:
        return self.basis != 'absent'

    def label(self, preset) -> str:
        """``predicted``, ``fitted``, ``boundary condition`` for ``preset``; '' if unknown."""
        return self.labels.get(preset, self.labels.get('default', ''))


@dataclasses.dataclass
class Measurement:
    """A features file: features by name, experiment conditions, the paper's own comparison."""

    name: str
    path: str
    features: dict
    conditions: dict
    reported_discrepancies: list
    reference: str = ''
    sensor: SensorModel = dataclasses.field(default_factory=SensorModel)


def _number(value, where):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(
            value):
        raise UserError(f'{where}: expected a finite number, got {value!r}')
    return float(value)


def load_measurement(path=None) -> Measurement:
    """Load and validate a features file (default: the shipped ``gregov2010.yaml``).

    Raises
    ------
    UserError
        Unreadable YAML, an unknown feature, a basis other than measured/derived/absent, a
        missing key, a unit that does not fit the feature, a negative uncertainty; the message
        names the file and the key (``features.p_a_peak_bar.uncertainty``).
    """
    path = Path(path) if path is not None else default_path()
    try:
        data = yamlutil.safe_load(path.read_text(encoding='utf-8'))
    except OSError as exc:
        raise UserError(f'{path}: cannot read measurement file: {exc.strerror}') from None
    except yamlutil.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' line {mark.line + 1}' if mark else ''
        raise UserError(f'{path}:{where} not valid YAML: '
                        f'{getattr(exc, "problem", None) or exc}') from None
    if not isinstance(data, dict) or not isinstance(data.get('features'), dict):
        raise UserError(f'{path}: not a features file (no "features:" mapping)')
    features = {}
    for name, entry in data['features'].items():
        where = f'{path}: features.{name}'
        if name not in FEATURES:
            raise UserError(f'{where}: unknown feature; known: {", ".join(FEATURES)}')
        if not isinstance(entry, dict):
            raise UserError(f'{where}: expected a mapping with basis, value, unit, uncertainty')
        basis = entry.get('basis')
        if basis not in BASES:
            raise UserError(f'{where}.basis: expected one of {", ".join(BASES)}, got {basis!r}')
        labels = _labels(entry.get('label'), f'{where}.label')
        label_basis = str(entry.get('label_basis', '')).strip()
        if basis == 'absent':
            features[name] = MeasuredFeature(name, basis, math.nan, FEATURES[name], math.nan,
                                             str(entry.get('source', '')), labels=labels,
                                             label_basis=label_basis)
            continue
        for key in REQUIRED_KEYS:
            if key not in entry or entry[key] in (None, ''):
                raise UserError(f'{where}.{key}: missing (required for a {basis} feature)')
        unit = str(entry['unit']).strip()
        canonical, factor = _CONVERSIONS.get(unit.lower(), (None, None))
        if canonical != FEATURES[name]:
            raise UserError(f'{where}.unit: {unit!r} does not fit this feature (expected '
                            f'{FEATURES[name]!r} or a unit convertible to it)')
        value = _number(entry['value'], f'{where}.value') * factor
        uncertainty = _number(entry['uncertainty'], f'{where}.uncertainty') * factor
        if uncertainty < 0:
            raise UserError(f'{where}.uncertainty: must be >= 0, got {entry["uncertainty"]}')
        paper = entry.get('paper_simulated')
        features[name] = MeasuredFeature(
            name, basis, value, FEATURES[name], uncertainty, str(entry['source']).strip(),
            str(entry['uncertainty_basis']).strip(),
            _number(paper, f'{where}.paper_simulated') * factor if paper is not None
            else math.nan, str(entry.get('explanation', '')).strip(), labels, label_basis)
    for name in FEATURES:
        features.setdefault(name, MeasuredFeature(name, 'absent', math.nan, FEATURES[name],
                                                  math.nan, 'not in the file'))
    conditions = dict(CONDITIONS)
    raw = data.get('conditions') or {}
    if not isinstance(raw, dict):
        raise UserError(f'{path}: conditions: expected a mapping')
    for key, value in raw.items():
        if key in CONDITIONS:
            conditions[key] = _number(value, f'{path}: conditions.{key}')
        else:
            conditions[key] = value
    if conditions['valve_close_s'] <= conditions['valve_open_s']:
        raise UserError(f'{path}: conditions.valve_close_s must be after valve_open_s')
    discrepancies = data.get('reported_discrepancies') or []
    if not isinstance(discrepancies, list):
        raise UserError(f'{path}: reported_discrepancies: expected a list')
    sensor = SensorModel.from_dict(data.get('sensor'), f'{path}: sensor')
    return Measurement(str(data.get('name', path.stem)), str(path), features, conditions,
                       [d for d in discrepancies if isinstance(d, dict)],
                       str(data.get('reference', '')).strip(), sensor)


def _labels(raw, where):
    if raw is None:
        return {}
    if isinstance(raw, str):
        raw = {'default': raw}
    if not isinstance(raw, dict):
        raise UserError(f'{where}: expected a mapping preset -> label')
    for preset, label in raw.items():
        if label not in LABELS:
            raise UserError(f'{where}.{preset}: expected one of {", ".join(LABELS)}, '
                            f'got {label!r}')
    return {str(k): v for k, v in raw.items()}


def is_features_file(path) -> bool:
    return Path(path).suffix.lower() in ('.yaml', '.yml')
