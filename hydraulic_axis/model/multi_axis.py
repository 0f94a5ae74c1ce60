# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Several axes on one power unit: N valve + lines + cylinder axes fed by one supply.

Each axis is a full :class:`~hydraulic_axis.model.plant.Plant` (its own valve, spool model,
lines, cylinder, load and transducers, from its own parameter set). The power unit is the
``supply.*`` section (and the ``fluid.*`` of its oil) of one parameter set, by default the
first axis's: a fixed pump, a relief valve, the supply volume and an optional accumulator.
The other axes' ``supply.*`` sections are not used.

- ``supply.mode: constant`` (a stiff supply): every axis sees the unit's constant pressure and
  steps exactly as a Plant of its own; N axes equal N single-axis runs bit for bit.
- one axis: the axis with the unit's supply as its own, today's single-axis model bit for bit.
- ``supply.mode: pump`` with two or more axes: the supply pressure is one state that every
  axis's P edges draw from (and every tandem centre passes to tank). Each plant step is split
  into coupling intervals (the transmission lines' line step, or the finest RK4 substep of the
  lumped axes); in each, the axes advance with the supply pressure held at a predicted value
  and the supply then advances with the oil they drew (kernel.axes_step says how). The oil is
  conserved: what the supply gives is what the axes' P edges took.

Axes with transmission lines on one pump need the same line step (``line.time_step``); lumped
and transmission axes may be mixed.
"""

import math
from typing import NamedTuple, Optional, Sequence

import numpy as np

from hydraulic_axis.model import kernel as k
from hydraulic_axis.model.param_specs import ParamError
from hydraulic_axis.model.params import Params
from hydraulic_axis.model.plant import Plant, Sample, valve_command

#: the parameters of the power unit (taken from the supply's parameter set)
SUPPLY_NAMES = tuple(name for name in Params().to_flat() if name.startswith('supply.'))


class SupplySample(NamedTuple):
    """The shared supply at time t: pressure [Pa] and the mean flows of the last step
    [m^3/s]: pump delivery, relief valve, tandem centres (P->T), drawn by the axes' P edges."""

    t: float
    p_s: float
    q_pump: float
    q_relief: float
    q_centre: float
    q_drawn: float


class SupplyBalance(NamedTuple):
    """Oil of the shared supply since the last reset [m^3]: pumped, passed by the relief
    valve and by the tandem centres, drawn by the axes (``drawn``: by the supply's account;
    ``axes_drawn``: the sum of what the axes' own integrals say they took), and ``stored``:
    what the supply node holds beyond its start (pumped - relieved - centre - drawn)."""

    pumped: float
    relieved: float
    centre: float
    drawn: float
    axes_drawn: float
    stored: float


class MultiAxisPlant:
    """N axes on one power unit, advanced together in fixed output steps of ``dt`` [s].

    axes: one parameter set per axis; supply: the parameter set whose ``supply.*`` and
    ``fluid.*`` are the power unit's (default: the first axis's). ``step(commands)`` holds
    one valve command per axis over exactly ``dt`` and returns one Sample per axis (p_s: the
    shared supply pressure); ``supply_sample()`` the supply's pressure and flows.
    """

    def __init__(self, axes: Sequence[Params], dt: float = 1e-3,
                 supply: Optional[Params] = None):
        axes = list(axes)
        if not axes:
            raise ValueError('axes: expected at least one parameter set')
        self.supply_params = supply if supply is not None else axes[0]
        self.coupled = self.supply_params.supply.mode == 'pump' and len(axes) > 1
        self._wk = np.zeros((len(axes), k.N_WORK))
        self.plants = [Plant(self._axis_params(p), dt, work=self._wk[i])
                       for i, p in enumerate(axes)]
        self.dt = self.plants[0].dt
        self._pu = self.supply_params.to_array(self.dt)
        self._su = np.zeros(k.N_SU)
        self._last = np.zeros(k.N_SU)
        self._spools = np.zeros((len(axes), 2))
        self._commands = np.zeros(len(axes))
        self._kc, self._ks = self._coupling()
        self.reset()

    def __len__(self):
        return len(self.plants)

    @property
    def t(self) -> float:
        return self.plants[0].t

    @property
    def params(self) -> list:
        """The axes' parameter sets as the plant uses them (``supply.*``: the unit's)."""
        return [plant.params for plant in self.plants]

    def _axis_params(self, params: Params) -> Params:
        unit = self.supply_params.to_flat()
        flat = {name: unit[name] for name in SUPPLY_NAMES}
        if self.coupled:
            # the axis's valve sees the shared pressure, set by the kernel at every interval
            flat['supply.mode'] = 'constant'
            flat['supply.pressure'] = self.supply_params.supply.relief_pressure
        return Params.from_flat(flat, base=params)

    def check_params(self, axis: int, params: Params) -> None:
        """ParamError if ``params`` for axis ``axis`` would be refused by :meth:`set_params`
        (changes nothing: safe beside a thread that steps the plant)."""
        self._candidate(axis, params)

    def _candidate(self, axis, params):
        """(axis's parameter set as stepped, coupling with it) or ParamError; changes nothing."""
        new = self._axis_params(params)
        return new, self._coupling([new if i == axis else plant.params
                                    for i, plant in enumerate(self.plants)])

    def _coupling(self, params=None):
        """(coupling intervals per step, substeps per interval of each axis) for the axes'
        parameter sets ``params`` (default: the plants'); ParamError if transmission axes on
        one pump do not share a line step."""
        params = [plant.params for plant in self.plants] if params is None else params
        steps = {p.line_grid(self.dt).steps for p in params if p.line.model == 'transmission'}
        if self.coupled and len(steps) > 1:
            raise ParamError(f'line.time_step: axes with transmission lines on one pump need the '
                             f'same line step; they have {sorted(steps)} line steps per plant '
                             f'step of {self.dt:g} s (set line.time_step to one value for all)')
        n = [p.substeps(self.dt) for p in params]
        kc = steps.pop() if steps else max(n)
        return kc, np.array([max(1, math.ceil(m / kc)) for m in n], dtype=np.int64)

    def _pack_lines(self) -> None:
        """Every axis's lines as a row of one array (padded to the most nodes), the plants'
        line arrays views of it."""
        counts = [plant.params.line_nodes(self.dt) for plant in self.plants]
        shape = (len(self.plants), 2, k.N_LFIELD, max(counts))
        lines = np.zeros(shape)
        for i, (plant, n) in enumerate(zip(self.plants, counts)):
            lines[i, :, :, :n] = plant._ln[:, :, :n]
            plant._ln = lines[i]
        self._lines = lines

    def _share_supply(self) -> None:
        """The axes' supply pressure is the unit's (coupled mode)."""
        for plant in self.plants:
            plant._p[k.P_SUPPLY] = plant._s[k.PSUP] = self._su[k.SU_P]

    def reset(self) -> None:
        """Every axis and the supply back to their initial state, t = 0 (the pump starts at
        0 Pa and fills the supply, as for one axis)."""
        for plant in self.plants:
            plant.reset()
        self._su[:] = 0.0
        self._last[:] = 0.0
        self._drawn = 0.0
        self._pack_lines()
        if self.coupled:
            self._share_supply()

    def set_params(self, axis: int, params: Params) -> None:
        """New parameters for one axis from the next step on (Plant.set_params; its
        ``supply.*`` is the unit's)."""
        new, (self._kc, self._ks) = self._candidate(axis, params)   # refused: nothing changed
        self.plants[axis].set_params(new)
        self._pack_lines()
        if self.coupled:
            self._share_supply()

    def set_supply(self, params: Params) -> None:
        """A new power unit (its ``supply.*`` and ``fluid.*``) from the next step on; the
        supply's state (pressure, oil account) is kept. ``supply.mode`` cannot change: that
        would make the axes coupled or not (ParamError)."""
        if params.supply.mode != self.supply_params.supply.mode:
            raise ParamError(f'supply.mode: cannot change from {self.supply_params.supply.mode} '
                             f'to {params.supply.mode} while running')
        self.supply_params = params
        self._pu = params.to_array(self.dt)
        for i, plant in enumerate(self.plants):
            self.set_params(i, plant.params)

    def step(self, commands: Sequence[float]) -> list:
        """Advance every axis by dt, axis i with valve command commands[i] [-]; one Sample
        per axis. A wrong count or a non-finite command raises ValueError naming the axis;
        nothing is advanced then."""
        if len(commands) != len(self.plants):
            raise ValueError(f'commands: expected {len(self.plants)} (one per axis), got '
                             f'{len(commands)}')
        us = []
        for i, u in enumerate(commands):
            try:
                us.append(valve_command(u))
            except (TypeError, ValueError) as e:
                raise ValueError(f'axis {i}: {e}') from None
        if not self.coupled:
            self._drawn = self._axes_drawn()    # (coupled: the supply's own account has it)
            return [plant._advance(u) for plant, u in zip(self.plants, us)]   # (checked)
        self._last[:] = self._su
        for i, (plant, u) in enumerate(zip(self.plants, us)):
            self._spools[i] = plant._spool.step(u)
            self._commands[i] = u
        t = (self.plants[0]._k + 1) * self.dt
        k.axes_step(self._wk, self._lines, self._spools, self._commands, t, self._pu, self._su,
                    self._kc, self._ks)
        return [plant._stepped(u) for plant, u in zip(self.plants, us)]

    def samples(self) -> list:
        """Every axis's outputs now (no integration)."""
        return [plant.sample() for plant in self.plants]

    def _axes_drawn(self) -> float:
        return float(sum(plant._s[k.SUP_DRAW] for plant in self.plants))

    def supply_sample(self) -> SupplySample:
        """The supply's pressure now and its mean flows over the last step (the relief and
        centre flows of an uncoupled supply, which the axis's kernel keeps inside: those of
        now; a constant supply delivers what is drawn)."""
        if self.coupled:
            d = (self._su - self._last) / self.dt if self.t > 0.0 else np.zeros(k.N_SU)
            return SupplySample(self.t, float(self._su[k.SU_P]), float(d[k.SU_PUMPED]),
                                float(d[k.SU_RELIEVED]), float(d[k.SU_CENTRE]),
                                float(d[k.SU_DRAWN]))
        q_drawn = (self._axes_drawn() - self._drawn) / self.dt if self.t > 0.0 else 0.0
        samples = self.samples()
        p_s = samples[0].p_s
        centre = sum(k.centre_flow(s.spool, p_s, plant._p)
                     for s, plant in zip(samples, self.plants))
        if self.supply_params.supply.mode == 'pump':
            return SupplySample(self.t, p_s, self.supply_params.pump_flow,
                                k.relief_flow(p_s, self._pu), centre, q_drawn)
        return SupplySample(self.t, p_s, q_drawn + centre, 0.0, centre, q_drawn)

    def supply_balance(self) -> SupplyBalance:
        """The shared supply's oil since the last reset (coupled mode; zeros otherwise)."""
        su = self._su
        return SupplyBalance(float(su[k.SU_PUMPED]), float(su[k.SU_RELIEVED]),
                             float(su[k.SU_CENTRE]), float(su[k.SU_DRAWN]),
                             self._axes_drawn() if self.coupled else 0.0,
                             float(su[k.SU_PUMPED] - su[k.SU_RELIEVED] - su[k.SU_CENTRE]
                                   - su[k.SU_DRAWN]))


def simulate_axes(axes: Sequence[Params], commands: Sequence, duration: float,
                  dt: float = 1e-3, supply: Optional[Params] = None):
    """Run N axes on one power unit offline for ``duration`` [s]; samples at t = 0, dt, ...

    commands: one callable t -> u per axis (held over [t_k, t_k + dt)). Returns (samples,
    supply): samples[i] a list of Sample of axis i (row 0 the initial state), supply a list
    of SupplySample.
    """
    if not (duration >= 0.0 and math.isfinite(duration)):
        raise ValueError(f'duration: expected >= 0 s, got {duration!r}')
    plant = MultiAxisPlant(axes, dt, supply)
    if len(commands) != len(plant):
        raise ValueError(f'commands: expected {len(plant)} (one per axis), got {len(commands)}')
    m = int(round(duration / plant.dt))
    rows = [[s] for s in plant.samples()]
    supply_rows = [plant.supply_sample()]
    for j in range(m):
        t = j * plant.dt
        for i, sample in enumerate(plant.step([c(t) for c in commands])):
            rows[i].append(sample)
        supply_rows.append(plant.supply_sample())
    return rows, supply_rows


def axis_arrays(samples: Sequence[Sample]) -> dict:
    """One axis's samples as numpy arrays named like the Sample fields."""
    data = np.array([tuple(s) for s in samples], dtype=float).reshape(-1, len(Sample._fields))
    return {name: data[:, i] for i, name in enumerate(Sample._fields)}


class AxisSpec(NamedTuple):
    """One axis of an axes file: its name, parameter set and valve program (None: closed)."""

    name: str
    params: Params
    program: object      # valve_program.ValveProgram or None

    def command(self, t: float) -> float:
        """The valve command at time t [s]."""
        return 0.0 if self.program is None else self.program(t)


AXIS_KEYS = ('name', 'preset', 'params', 'set', 'program')
PROGRAM_KEYS = ('start_delay', 'on_time', 'pause', 'repetitions', 'amplitude', 'direction',
                'ramp_time')


def load_axes(path):
    """Read an axes file: ``(supply Params, [AxisSpec, ...])``.

    YAML with ``supply`` (the power unit: ``preset`` or ``params``, optional ``set``; default
    the first axis's parameter set) and ``axes``, a list of ``{name, preset | params, set,
    program}``: ``params`` a ROS params file (relative to the axes file), ``set`` dotted
    parameter names and values, ``program`` the ValveProgram's fields (default: closed). A
    mistake raises ParamError naming the file and the entry.
    """
    from pathlib import Path

    from hydraulic_axis import yamlutil
    from hydraulic_axis.errors import UserError
    from hydraulic_axis.model.params import load_params, load_preset
    from hydraulic_axis.model.valve_program import ValveProgram

    path = Path(path)
    try:
        data = yamlutil.safe_load(path.read_text())
    except OSError as exc:
        raise ParamError(f'{path}: cannot read the axes file ({exc.strerror})') from None
    except yamlutil.YAMLError as exc:
        raise ParamError(f'{path}: not valid YAML ({str(exc).splitlines()[0]})') from None
    if not isinstance(data, dict) or not isinstance(data.get('axes'), list) or not data['axes']:
        raise ParamError(f'{path}: expected a mapping with a non-empty list "axes"')
    unknown = set(data) - {'supply', 'axes'}
    if unknown:
        raise ParamError(f'{path}: unknown key(s) {", ".join(sorted(map(str, unknown)))} '
                         f'(known: supply, axes)')

    def parameter_set(entry, where):
        if not isinstance(entry, dict):
            raise ParamError(f'{path}: {where}: expected a mapping')
        if ('preset' in entry) == ('params' in entry):
            raise ParamError(f'{path}: {where}: expected one of preset or params')
        try:
            if 'preset' in entry:
                params = load_preset(str(entry['preset']))
            else:
                params = load_params(path.parent / str(entry['params']))
            changes = entry.get('set') or {}
            if not isinstance(changes, dict):
                raise ParamError('set: expected a mapping of parameter names to values')
            return Params.from_flat({str(n): v for n, v in changes.items()}, base=params)
        except ParamError as exc:
            raise ParamError(f'{path}: {where}: {exc}') from None

    axes = []
    for i, entry in enumerate(data['axes']):
        where = f'axes[{i}]'
        if isinstance(entry, dict):
            unknown = set(entry) - set(AXIS_KEYS)
            if unknown:
                raise ParamError(f'{path}: {where}: unknown key(s) '
                                 f'{", ".join(sorted(map(str, unknown)))} (known: '
                                 f'{", ".join(AXIS_KEYS)})')
        params = parameter_set(entry, where)
        name = entry.get('name', f'axis_{i + 1}')
        if not (isinstance(name, str) and name[:1].isalpha()
                and name.replace('_', 'a').isalnum() and name.isascii()):
            raise ParamError(f'{path}: {where}.name: expected a ROS name token (a letter, then '
                             f'letters, digits, _), got {name!r}')
        if name in {a.name for a in axes}:
            raise ParamError(f'{path}: {where}.name: {name!r} is used twice')
        program = entry.get('program')
        if program is not None:
            if not isinstance(program, dict) or set(program) - set(PROGRAM_KEYS):
                raise ParamError(f'{path}: {where}.program: expected a mapping of '
                                 f'{", ".join(PROGRAM_KEYS)}')
            try:
                program = ValveProgram(**program)
            except UserError as exc:
                raise ParamError(f'{path}: {where}.program.{exc}') from None
        axes.append(AxisSpec(name, params, program))
    supply = parameter_set(data['supply'], 'supply') if 'supply' in data else axes[0].params
    return supply, axes
