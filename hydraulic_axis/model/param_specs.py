# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The model's parameters described: one :class:`ParamSpec` per parameter (name, type, default,
unit, range, meaning), the table :data:`PARAM_SPECS` of them all.

Every parameter has a dotted name (``group.field``) that is also its ROS parameter name; the
groups (:data:`GROUPS`) are the fields of :class:`~hydraulic_axis.model.params.Params`. All
values are SI (Pa, m, m^3, m^3/s, N, s). The node's parameter descriptors, the docs' parameter
table, ``--set`` and the params files are all checked against these specs.
"""

import dataclasses
import math
from typing import Any, Optional

import numpy as np

from hydraulic_axis.errors import UserError


class ParamError(UserError, ValueError):
    """A parameter value, name or file is invalid; the message names which and why."""


@dataclasses.dataclass(frozen=True)
class ParamSpec:
    """Description of one model parameter (name, type, default, unit, range, meaning)."""

    name: str
    type: type
    default: Any
    unit: str
    min: Optional[float]
    max: Optional[float]
    description: str
    choices: Optional[tuple] = None
    read_only: bool = False

    def range_text(self) -> str:
        if self.choices is not None:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        if self.type is bool:
            return 'true or false'
        lo = '-inf' if self.min is None else f'{self.min:g}'
        hi = 'inf' if self.max is None else f'{self.max:g}'
        return f'{lo} <= value <= {hi} {self.unit}'.rstrip()

    def check(self, value) -> Any:
        """Return ``value`` converted to this spec's type, or raise ParamError."""
        def fail(why=''):
            raise ParamError(f'{self.name}: expected {self.range_text()}, got {value!r}{why}')

        if self.type is float:
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating,
                                                                 np.integer)):
                fail(' (not a number)')
            value = float(value)
            if not math.isfinite(value):
                fail()
        elif self.type is int:
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                fail(' (not an integer)')
            value = int(value)
        elif self.type is bool:
            if not isinstance(value, bool):
                fail()
            return value
        elif self.type is str:
            if not isinstance(value, str):
                fail()
        if self.choices is not None:
            if value not in self.choices:
                fail()
            return value
        if (self.min is not None and value < self.min) or (
                self.max is not None and value > self.max):
            fail()
        return value

    def parse(self, text: str) -> Any:
        """Convert command-line text (``--set name=text``) to a checked value."""
        text = text.strip()
        if self.type is float:
            try:
                value = float(text)
            except ValueError:
                raise ParamError(f'{self.name}: expected a number ({self.range_text()}), '
                                 f'got {text!r}') from None
        elif self.type is int:
            try:
                value = int(text)
            except ValueError:
                raise ParamError(f'{self.name}: expected an integer ({self.range_text()}), '
                                 f'got {text!r}') from None
        elif self.type is bool:
            if text.lower() not in ('true', 'false'):
                raise ParamError(f'{self.name}: expected true or false, got {text!r}')
            value = text.lower() == 'true'
        else:
            value = text
        return self.check(value)


SENSOR_MODELS = ('none', 'first_order', 'second_order')
SENSOR_LOCATIONS = ('cylinder', 'valve')


def _f(name, default, unit, lo, hi, description, read_only=False):
    return ParamSpec(name, float, default, unit, lo, hi, description, None, read_only)


# Defaults are the paper rig (config/paper_simulation.yaml gives the source of every value).
PARAM_SPECS = (
    ParamSpec('supply.mode', str, 'constant', '', None, None,
              'supply model: constant pressure (paper) or pump + relief valve (rig)',
              ('constant', 'pump'), True),
    _f('supply.pressure', 210e5, 'Pa', 1e5, 1e8,
       'constant supply pressure p_S (constant mode) [Pa]'),
    _f('supply.relief_pressure', 210e5, 'Pa', 1e5, 1e8,
       'relief valve cracking pressure (pump mode) [Pa]'),
    _f('supply.relief_override', 5e5, 'Pa', 1e4, 1e7,
       'pressure rise above cracking at which the relief passes the full pump flow [Pa]'),
    _f('supply.pump_displacement', 10.8e-6, 'm^3/rev', 1e-7, 1e-3,
       'pump displacement (pump mode) [m^3/rev]'),
    _f('supply.pump_speed', 1460.0 / 60.0, 'rev/s', 0.0, 100.0,
       'pump shaft speed (pump mode) [rev/s]'),
    _f('supply.volume', 2e-4, 'm^3', 1e-6, 1.0,
       'oil volume between pump, relief valve and valve port P (pump mode) [m^3]', True),
    _f('supply.accumulator_volume', 0.0, 'm^3', 0.0, 0.1,
       'gas volume at precharge of an accumulator on the supply (pump mode; adiabatic gas, '
       'holds oil above supply.accumulator_precharge); 0 = none [m^3]'),
    _f('supply.accumulator_precharge', 100e5, 'Pa', 0.0, 1e8,
       'gas precharge pressure of the supply accumulator (gauge) [Pa]'),
    _f('valve.cv_pa', 5.8677e-8, 'm^3/(s*sqrt(Pa))', 0.0, 1e-5,
       'flow coefficient of edge P->A at full opening, c_v1 [m^3/(s*sqrt(Pa))]'),
    _f('valve.cv_at', 2.0543e-7, 'm^3/(s*sqrt(Pa))', 0.0, 1e-5,
       'flow coefficient of edge A->T at full opening, c_v2 [m^3/(s*sqrt(Pa))]'),
    _f('valve.cv_pb', 5.8677e-8, 'm^3/(s*sqrt(Pa))', 0.0, 1e-5,
       'flow coefficient of edge P->B at full opening, c_v3 [m^3/(s*sqrt(Pa))]'),
    _f('valve.cv_bt', 2.0543e-7, 'm^3/(s*sqrt(Pa))', 0.0, 1e-5,
       'flow coefficient of edge B->T at full opening, c_v4 [m^3/(s*sqrt(Pa))]'),
    _f('valve.transition_pressure', 5e4, 'Pa', 1e3, 1e6,
       'pressure drop below which the orifice law blends into laminar flow [Pa]'),
    _f('valve.overlap_pa', 0.0, '', -0.5, 0.5,
       'land overlap of edge P->A, fraction of full spool travel (> 0 overlap, < 0 underlap) [-]'),
    _f('valve.overlap_at', 0.0, '', -0.5, 0.5,
       'land overlap of edge A->T, fraction of full spool travel (> 0 overlap, < 0 underlap) [-]'),
    _f('valve.overlap_pb', 0.0, '', -0.5, 0.5,
       'land overlap of edge P->B, fraction of full spool travel (> 0 overlap, < 0 underlap) [-]'),
    _f('valve.overlap_bt', 0.0, '', -0.5, 0.5,
       'land overlap of edge B->T, fraction of full spool travel (> 0 overlap, < 0 underlap) [-]'),
    _f('valve.tank_pressure', 0.0, 'Pa', 0.0, 2e6,
       'back-pressure at the valve tank port T (return line, filter, check valve; gauge), '
       "at zero flow (a check valve's cracking pressure); 0 = the paper's tank at 0 Pa [Pa]"),
    _f('valve.tank_resistance', 0.0, 'Pa*s/m^3', 0.0, 1e10,
       'flow-dependent part of the return line back-pressure: p_T = valve.tank_pressure + '
       'this * q for the flow q of a path to tank (A->T, B->T, tandem P->T; each path on its '
       'own: return filter element, check valve spring); 0 = constant p_T [Pa*s/m^3]'),
    _f('valve.cv_pt', 0.0, 'm^3/(s*sqrt(Pa))', 0.0, 1e-5,
       'flow coefficient of a tandem centre P->T at the centre position; 0 = closed centre '
       '(with the overlaps: open or float centres) [m^3/(s*sqrt(Pa))]'),
    _f('valve.pt_closing', 0.1, '', 0.01, 1.0,
       'spool travel (fraction of full) at which the tandem centre P->T is shut; it opens '
       'linearly towards the centre [-]'),
    ParamSpec('valve.model', str, 'ideal', '', None, None,
              'spool dynamics: ideal switching (paper), first-order lag, solenoid valve with '
              'dead and travel times, proportional valve (2nd order)',
              ('ideal', 'lag', 'solenoid', 'proportional'), True),
    _f('valve.time_constant', 0.0, 's', 0.0, 1.0,
       'first-order spool lag time constant (valve.model lag) [s]'),
    _f('valve.dead_time_on', 0.010, 's', 0.0, 0.5,
       'solenoid valve: delay from energising a solenoid to the spool starting to move [s]'),
    _f('valve.travel_time_on', 0.020, 's', 0.0, 0.5,
       'solenoid valve: spool travel time from centre to full opening when energised [s]'),
    _f('valve.dead_time_off', 0.005, 's', 0.0, 0.5,
       'solenoid valve: delay from de-energising to the spool starting to return [s]'),
    _f('valve.travel_time_off', 0.010, 's', 0.0, 0.5,
       'solenoid valve: spring-return travel time from full opening to centre [s]'),
    _f('valve.natural_frequency', 50.0, 'Hz', 1.0, 2000.0,
       'proportional valve: spool natural frequency f_n (phase -90 deg) [Hz]'),
    _f('valve.damping', 0.7, '', 0.05, 5.0,
       'proportional valve: spool damping ratio zeta [-]'),
    _f('valve.rate_limit', 0.0, '1/s', 0.0, 1e4,
       'proportional valve: largest spool speed in full openings per second, 0 = none [1/s]'),
    _f('cylinder.piston_area', 1.25e-3, 'm^2', 1e-5, 0.1,
       'piston area A_p [m^2]', True),
    _f('cylinder.area_ratio', 0.625, '', 0.05, 1.0,
       'annulus area / piston area, alpha [-]', True),
    _f('cylinder.stroke', 0.2, 'm', 1e-3, 10.0, 'stroke [m]', True),
    _f('cylinder.dead_volume_a', 1e-6, 'm^3', 0.0, 1.0,
       'chamber A volume at x = 0 (ports, cushion) [m^3]', True),
    _f('cylinder.dead_volume_b', 1e-6, 'm^3', 0.0, 1.0,
       'chamber B volume at x = stroke (ports, cushion) [m^3]', True),
    ParamSpec('line.model', str, 'lumped', '', None, None,
              'lines between valve ports and chambers: lumped volumes (paper) or transmission '
              'lines (method of characteristics: wave delay, inertia, friction)',
              ('lumped', 'transmission'), True),
    _f('line.length_a', 2.0, 'm', 0.01, 100.0,
       'length of the line from valve port A to chamber A [m]', True),
    _f('line.length_b', 2.0, 'm', 0.01, 100.0,
       'length of the line from valve port B to chamber B [m]', True),
    _f('line.diameter_a', 0.008, 'm', 1e-3, 0.2, 'inner diameter of line A [m]', True),
    _f('line.diameter_b', 0.008, 'm', 1e-3, 0.2, 'inner diameter of line B [m]', True),
    _f('line.bulk_modulus', 1.8e9, 'Pa', 1e8, 1e10,
       'effective bulk modulus of the oil in the lines, pipe or hose wall included [Pa]', True),
    _f('line.time_step', 0.0, 's', 0.0, 1e-3,
       'time step of the transmission-line grid; 0 = chosen per plant step (fewest line steps), '
       '> 0 = this fixed step, so every plant/output step that is a multiple of it computes the '
       'same model [s]', True),
    ParamSpec('line.friction', str, 'unsteady', '', None, None,
              'line friction (transmission): steady laminar, or laminar plus '
              "frequency-dependent after Zielke ('unsteady': his weighting function fitted "
              "with up to 10 exponentials for the line grid; 'trikha': Trikha's 3, ~20 % "
              'too much damping of the ringing)',
              ('steady', 'unsteady', 'trikha'), True),
    _f('fluid.bulk_modulus', 1.8e9, 'Pa', 1e8, 1e10,
       "effective bulk modulus E' in the chambers [Pa]"),
    _f('fluid.density', 870.0, 'kg/m^3', 500.0, 2000.0, 'oil density rho [kg/m^3]', True),
    _f('fluid.viscosity', 0.04, 'Pa*s', 1e-4, 2.0, 'dynamic viscosity mu of the oil [Pa*s]'),
    _f('fluid.air_fraction', 0.0, '', 0.0, 0.1,
       "entrained free air volume fraction at 1 bar abs., 0 = constant E' [-]"),
    _f('fluid.cavitation_pressure', -0.9e5, 'Pa', -1e5, 0.0,
       'gauge pressure floor of every volume (vapour/air release) [Pa]'),
    _f('leakage.internal', 0.0, 'm^3/(s*Pa)', 0.0, 1e-9,
       'internal leakage coefficient A->B, C_Li [m^3/(s*Pa)]'),
    _f('leakage.external_a', 0.0, 'm^3/(s*Pa)', 0.0, 1e-9,
       'external leakage coefficient of chamber A to drain [m^3/(s*Pa)]'),
    _f('leakage.external_b', 0.0, 'm^3/(s*Pa)', 0.0, 1e-9,
       'external leakage coefficient of chamber B to drain [m^3/(s*Pa)]'),
    _f('friction.viscous', 220.0, 'N*s/m', 0.0, 1e5, 'viscous friction coefficient sigma [N*s/m]'),
    _f('friction.coulomb', 200.0, 'N', 0.0, 1e5, 'Coulomb friction force F_c0 [N]'),
    _f('friction.stribeck', 600.0, 'N', 0.0, 1e5,
       'static friction excess F_s0 (breakaway = F_c0 + F_s0) [N]'),
    _f('friction.stribeck_velocity', 0.015, 'm/s', 1e-4, 10.0,
       'Stribeck velocity c_s [m/s]'),
    _f('load.mass', 2.0, 'kg', 0.1, 1e4, 'moving mass m_t (piston, rod, load) [kg]'),
    _f('load.force', 0.0, 'N', -1e6, 1e6, 'external force F_ext against extension [N]'),
    _f('initial.position', 0.0, 'm', 0.0, 10.0,
       'piston position at reset (0 = retracted) [m]'),
    ParamSpec('sensor.model', str, 'none', '', None, None,
              'pressure transducers integrated in the model (outputs p_a_sensor, p_b_sensor): '
              'none (ideal, the location pressures themselves), first_order (10-90 % rise '
              'time sensor.rise_time) or second_order (sensor.natural_frequency, '
              'sensor.damping)', SENSOR_MODELS, True),
    _f('sensor.rise_time', 1.5e-3, 's', 1e-6, 1.0,
       'first-order transducer: 10-90 % step rise time; time constant = rise_time / ln 9 [s]'),
    _f('sensor.natural_frequency', 1000.0, 'Hz', 1.0, 1e5,
       'second-order transducer: undamped natural frequency [Hz]'),
    _f('sensor.damping', 0.7, '', 0.01, 100.0, 'second-order transducer: damping ratio [-]'),
    ParamSpec('sensor.location', str, 'cylinder', '', None, None,
              'where the transducers sit: cylinder (chamber pressures p_a, p_b) or valve '
              '(valve-port pressures p_a_valve, p_b_valve, the valve end of the lines)',
              SENSOR_LOCATIONS, True),
)

SPECS_BY_NAME = {spec.name: spec for spec in PARAM_SPECS}
GROUPS = tuple(dict.fromkeys(spec.name.split('.')[0] for spec in PARAM_SPECS))
