# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Model parameters: frozen dataclasses, validation, YAML presets (the specs: ``param_specs``).

Every parameter has a dotted name (``group.field``) that is also its ROS parameter name; the
groups are the fields of :class:`Params`. All values are SI (Pa, m, m^3, m^3/s, N, s).
"""

import dataclasses
import math
from pathlib import Path
from typing import Any, Mapping, NamedTuple, Optional

import numpy as np

from hydraulic_axis.model.param_specs import (GROUPS, PARAM_SPECS, ParamError,
                                              SENSOR_LOCATIONS, SENSOR_MODELS, SPECS_BY_NAME)


# The smallest RK4 substep the integrator accepts [s]: parameter sets stiffer than this are
# rejected by validation (a cross-parameter check), which keeps every accepted set stable.
MIN_SUBSTEP = 2e-7


def _group_class(group):
    fields = [(spec.name.split('.')[1], spec.type, dataclasses.field(default=spec.default))
              for spec in PARAM_SPECS if spec.name.startswith(group + '.')]
    cls = dataclasses.make_dataclass(group.capitalize() + 'Params', fields, frozen=True)
    cls.__doc__ = f'``{group}.*`` parameters (see PARAM_SPECS for units and ranges).'
    return cls


SupplyParams = _group_class('supply')
ValveParams = _group_class('valve')
CylinderParams = _group_class('cylinder')
LineParams = _group_class('line')
FluidParams = _group_class('fluid')
LeakageParams = _group_class('leakage')
FrictionParams = _group_class('friction')
LoadParams = _group_class('load')
InitialParams = _group_class('initial')
SensorParams = _group_class('sensor')
_CLASSES = dict(supply=SupplyParams, valve=ValveParams, cylinder=CylinderParams,
                line=LineParams, fluid=FluidParams, leakage=LeakageParams,
                friction=FrictionParams, load=LoadParams, initial=InitialParams,
                sensor=SensorParams)
assert tuple(_CLASSES) == GROUPS


class Stiffness(NamedTuple):
    """Characteristic times of a parameter set [s] (the integrator's substep follows them).

    With transmission lines the chamber nodes hold the dead volume plus half a line reach, and
    orifice_a/orifice_b are their time constants against the line's impedance instead.
    """

    hydraulic_period: float   # 1/omega_h, hydraulic natural frequency with the smallest volumes
    orifice_a: float          # C_A/G_A: chamber A capacitance over its largest conductance
    orifice_b: float
    supply: float             # pump mode: C_s over the conductances at the supply node
    viscous: float            # m/sigma
    stribeck: float           # m*c_s/F_s0: growth time of the Stribeck anti-damping
    line_end: float = math.inf  # transmission: 1/|lambda| of the damped piston/line-end mode

    def substep(self) -> float:
        """Largest RK4 substep [s] that is stable and accurate for these time constants.

        Lumped lines: a quarter of the undamped hydraulic period. Transmission lines: the
        line's impedance damps the piston against the small end volume (damping ratio
        ~0.3-0.5), so h*|lambda| <= 1 of that mode, well inside RK4's stability region.
        """
        return min(0.25 * self.hydraulic_period, 0.8 * self.orifice_a, 0.8 * self.orifice_b,
                   0.5 * self.supply, 0.5 * self.viscous, 1.0 * self.stribeck, self.line_end)


LINE_MIN_SEGMENTS = 4       # fewest MOC reaches per line
LINE_SPEED_TOLERANCE = 0.02  # largest relative change of the wave speed to fit the grid
LINE_MAX_STEPS = 200        # most line time steps per plant step


class LineGrid(NamedTuple):
    """Method-of-characteristics grid of the two lines for a plant step dt.

    Each line is ``segments`` reaches of dx = c*dt_line plus a half reach lumped into its
    chamber, (segments + 1/2) * dx = length; ``speed`` is the wave speed adjusted to that grid
    (within LINE_SPEED_TOLERANCE of ``speed_nominal`` = sqrt(line.bulk_modulus/fluid.density)).
    """

    steps: int                # line time steps per plant step
    time_step: float          # dt_line [s]
    segments: tuple           # (N_A, N_B)
    speed: tuple              # (c_A, c_B) [m/s] used
    speed_nominal: float      # [m/s]
    dx: tuple                 # (dx_A, dx_B) [m]
    impedance: tuple          # (Z_A, Z_B) = rho*c/A_line [Pa*s/m^3]
    resistance: tuple         # (R_A, R_B) = 128 mu L/(pi d^4) [Pa*s/m^3], whole line


@dataclasses.dataclass(frozen=True)
class Params:
    """All model parameters, grouped; build with :meth:`from_flat`, :func:`load_params`."""

    supply: SupplyParams = SupplyParams()
    valve: ValveParams = ValveParams()
    cylinder: CylinderParams = CylinderParams()
    line: LineParams = LineParams()
    fluid: FluidParams = FluidParams()
    leakage: LeakageParams = LeakageParams()
    friction: FrictionParams = FrictionParams()
    load: LoadParams = LoadParams()
    initial: InitialParams = InitialParams()
    sensor: SensorParams = SensorParams()

    @classmethod
    def from_flat(cls, mapping: Mapping[str, Any], base: 'Optional[Params]' = None) -> 'Params':
        """Return ``base`` (default: built-in defaults) with the dotted names of ``mapping`` set.

        Raises ParamError for an unknown name, a wrong type, a value out of range, or a
        combination that violates a cross-parameter rule.
        """
        flat = (base or cls()).to_flat()
        for name, value in mapping.items():
            spec = SPECS_BY_NAME.get(name)
            if spec is None:
                raise ParamError(f'unknown parameter {name!r} (known: {", ".join(SPECS_BY_NAME)})')
            flat[name] = spec.check(value)
        groups = {g: {} for g in GROUPS}
        for name, value in flat.items():
            group, field = name.split('.')
            groups[group][field] = value
        params = cls(**{g: _CLASSES[g](**v) for g, v in groups.items()})
        params.check_consistency()
        return params

    def to_flat(self) -> dict:
        """All parameters keyed by their dotted ParamSpec name."""
        return {spec.name: getattr(getattr(self, spec.name.split('.')[0]),
                                   spec.name.split('.')[1]) for spec in PARAM_SPECS}

    def replace(self, **flat) -> 'Params':
        """Copy with parameters changed; keys use '__' for '.' (``friction__coulomb=100``)."""
        return Params.from_flat({k.replace('__', '.'): v for k, v in flat.items()}, base=self)

    @property
    def breakaway_force(self) -> float:
        """F_c0 + F_s0 [N]."""
        return self.friction.coulomb + self.friction.stribeck

    @property
    def pump_flow(self) -> float:
        """Pump delivery [m^3/s] (displacement times speed)."""
        return self.supply.pump_displacement * self.supply.pump_speed

    def line_volumes(self):
        """Oil volumes of lines A and B, pi/4 d^2 L [m^3]."""
        ln = self.line
        return (0.25 * math.pi * ln.diameter_a ** 2 * ln.length_a,
                0.25 * math.pi * ln.diameter_b ** 2 * ln.length_b)

    def chamber_volumes(self, x: float):
        """Chamber volumes (V_A, V_B) [m^3] at piston position x [m], equations (7)-(8), with
        the lumped line volume (counted with the line's compressibility, V_line*E'/B_line)."""
        c = self.cylinder
        la, lb = self.line_volumes()
        scale = self.fluid.bulk_modulus / self.line.bulk_modulus
        return (la * scale + c.dead_volume_a + c.piston_area * x,
                lb * scale + c.dead_volume_b + c.area_ratio * c.piston_area * (c.stroke - x))

    def line_grid(self, dt: float = 1e-3) -> LineGrid:
        """MOC grid of the transmission lines for plant step dt [s] (see :class:`LineGrid`).

        The fewest line steps per plant step such that both lines get at least
        LINE_MIN_SEGMENTS reaches and the wave speed moves by at most LINE_SPEED_TOLERANCE;
        with ``line.time_step`` > 0 that step exactly (it must divide dt), so that the model
        is the same at every output step that is a multiple of it. Raises ParamError if no
        such grid exists.
        """
        ln, fl = self.line, self.fluid
        c0 = math.sqrt(ln.bulk_modulus / fl.density)
        lengths = (ln.length_a, ln.length_b)
        if ln.time_step > 0.0:
            steps = int(round(dt / ln.time_step))
            if steps < 1 or abs(steps * ln.time_step - dt) > 1e-9 * dt:
                raise ParamError(f'line.time_step: expected a step that divides the plant step '
                                 f'{dt:g} s, got {ln.time_step:g}')
            if steps > LINE_MAX_STEPS:   # reaches grow with it, the work per step with its square
                raise ParamError(f'line.time_step: {ln.time_step:g} s is {steps} line steps per '
                                 f'plant step of {dt:g} s, at most {LINE_MAX_STEPS} (a step of '
                                 f'{dt / LINE_MAX_STEPS:g} s or longer; 0: automatic)')
            candidates = (steps,)
        else:
            candidates = range(1, LINE_MAX_STEPS + 1)
        for steps in candidates:
            dtl = dt / steps
            segs = [int(round(length / (c0 * dtl) - 0.5)) for length in lengths]
            if min(segs) < LINE_MIN_SEGMENTS:
                continue
            speeds = [length / ((n + 0.5) * dtl) for length, n in zip(lengths, segs)]
            if max(abs(c / c0 - 1.0) for c in speeds) <= LINE_SPEED_TOLERANCE:
                break
        else:
            if ln.time_step > 0.0:
                raise ParamError(
                    f'line.time_step: {ln.time_step:g} s gives no transmission-line grid (lines '
                    f'{lengths[0]:g} m and {lengths[1]:g} m, wave speed {c0:.0f} m/s need at '
                    f'least {LINE_MIN_SEGMENTS} reaches with the wave speed moved by at most '
                    f'{LINE_SPEED_TOLERANCE:.0%}); choose another step or 0 (automatic)')
            raise ParamError(
                f'line.length_a, line.length_b: no transmission-line grid for a plant step of '
                f'{dt:g} s (lines {lengths[0]:g} m and {lengths[1]:g} m, wave speed {c0:.0f} m/s '
                f'need at least {LINE_MIN_SEGMENTS} reaches within {LINE_MAX_STEPS} line steps); '
                f'use line.model: lumped for lines this short')
        areas = [0.25 * math.pi * d ** 2 for d in (ln.diameter_a, ln.diameter_b)]
        return LineGrid(steps, dtl, tuple(segs), tuple(speeds), c0,
                        tuple(c * dtl for c in speeds),
                        tuple(fl.density * c / a for c, a in zip(speeds, areas)),
                        tuple(128.0 * fl.viscosity * length / (math.pi * d ** 4)
                              for length, d in zip(lengths, (ln.diameter_a, ln.diameter_b))))

    def _end_volumes(self, grid: LineGrid):
        """Dead volume plus the half reach lumped into each chamber, as chamber volume [m^3]."""
        c, ln, e = self.cylinder, self.line, self.fluid.bulk_modulus
        out = []
        for dead, d, cc, dx in zip((c.dead_volume_a, c.dead_volume_b),
                                   (ln.diameter_a, ln.diameter_b), grid.speed, grid.dx):
            area = 0.25 * math.pi * d ** 2
            out.append(dead + area * 0.5 * dx * e / (self.fluid.density * cc ** 2))
        return tuple(out)

    def stiffness(self, dt: float = 1e-3) -> Stiffness:
        """Characteristic times [s] of this parameter set, see :class:`Stiffness`."""
        c, v, f = self.cylinder, self.valve, self.friction
        e = self.fluid.bulk_modulus
        if self.fluid.air_fraction > 0.0:
            e = max(e, 1.4 * (self.supply.pressure + self.supply.relief_pressure + 2e5))
        leak = self.leakage
        inf = math.inf
        if self.line.model == 'transmission':
            grid = self.line_grid(dt)
            va_min, vb_min = self._end_volumes(grid)
            g_a = 1.0 / (grid.impedance[0] + 0.5 * grid.resistance[0] / grid.segments[0])
            g_b = 1.0 / (grid.impedance[1] + 0.5 * grid.resistance[1] / grid.segments[1])
            g_a += leak.internal + leak.external_a
            g_b += leak.internal + leak.external_b
        else:
            va_min, _ = self.chamber_volumes(0.0)
            _, vb_min = self.chamber_volumes(c.stroke)
            g_lam = 1.25 / math.sqrt(v.transition_pressure)
            g_a = g_lam * max(v.cv_pa, v.cv_at) + leak.internal + leak.external_a
            g_b = g_lam * max(v.cv_pb, v.cv_bt) + leak.internal + leak.external_b
        k_h = e * c.piston_area ** 2 * (1.0 / va_min + c.area_ratio ** 2 / vb_min)
        omega = math.sqrt(k_h / self.load.mass)
        t_a = va_min / e / g_a if g_a > 0 else inf
        t_b = vb_min / e / g_b if g_b > 0 else inf
        t_end = inf
        if self.line.model == 'transmission':
            # eigenvalues of (v, p) for each chamber at its smallest volume, both at once
            m, sigma = self.load.mass, f.viscous
            lam = 0.0
            for area, vol, tau in ((c.piston_area, va_min, t_a),
                                   (c.area_ratio * c.piston_area, vb_min, t_b)):
                mat = np.array([[-sigma / m, area / m], [-e * area / vol, -1.0 / tau]])
                lam = max(lam, float(np.max(np.abs(np.linalg.eigvals(mat)))))
            t_end = 1.0 / lam
            omega = 0.0
        t_s = inf
        if self.supply.mode == 'pump' and self.line.model == 'lumped':
            g_lam = 1.25 / math.sqrt(v.transition_pressure)
            g_s = (g_lam * (v.cv_pa + v.cv_pb + v.cv_pt)
                   + self.pump_flow / self.supply.relief_override)
            t_s = self.supply.volume / e / g_s if g_s > 0 else inf
        t_visc = self.load.mass / f.viscous if f.viscous > 0 else inf
        t_str = (self.load.mass * f.stribeck_velocity / f.stribeck if f.stribeck > 0 else inf)
        period = 1.0 / omega if omega > 0.0 else inf
        return Stiffness(period, t_a, t_b, t_s, t_visc, t_str, t_end)

    def substeps(self, dt: float = 1e-3) -> int:
        """RK4 substeps per plant step dt [s] (transmission: a multiple of the line steps)."""
        h = self.stiffness(dt).substep()
        if self.line.model == 'transmission':
            grid = self.line_grid(dt)
            per_line_step = max(1, int(math.ceil(grid.time_step / h - 1e-9)))
            return grid.steps * per_line_step
        return max(1, int(math.ceil(dt / h - 1e-9)))

    def check_consistency(self) -> None:
        """Cross-parameter rules; raise ParamError naming the parameters involved."""
        c = self.cylinder
        va_min, _ = self.chamber_volumes(0.0)
        _, vb_min = self.chamber_volumes(c.stroke)
        for name, vol in (('line.length_a, line.diameter_a, cylinder.dead_volume_a', va_min),
                          ('line.length_b, line.diameter_b, cylinder.dead_volume_b', vb_min)):
            if vol < 1e-7:
                raise ParamError(f'{name}: expected >= 1e-07 m^3 (smallest chamber volume with '
                                 f'the line), got {vol:g}')
        if self.initial.position > c.stroke:
            raise ParamError(f'initial.position: expected 0 <= value <= cylinder.stroke = '
                             f'{c.stroke:g} m, got {self.initial.position:g}')
        self._check_valve()
        p_ref = (self.supply.pressure if self.supply.mode == 'constant'
                 else self.supply.relief_pressure)
        if self.valve.transition_pressure > 0.1 * p_ref:
            raise ParamError(f'valve.transition_pressure: expected <= 10 % of the supply '
                             f'pressure ({0.1 * p_ref:g} Pa), got '
                             f'{self.valve.transition_pressure:g}')
        h = self.stiffness().substep()   # transmission: raises if the lines have no grid
        if h < MIN_SUBSTEP:
            raise ParamError(f'parameter set too stiff for the integrator: it needs a substep of '
                             f'{h:.3g} s, the smallest supported is {MIN_SUBSTEP:g} s (raise '
                             f'volumes, mass, valve.transition_pressure or lower '
                             f'fluid.bulk_modulus, valve coefficients)')

    def _check_valve(self) -> None:
        v = self.valve
        if v.model != 'lag' and v.time_constant != 0.0:
            raise ParamError(f"valve.time_constant: used only with valve.model 'lag' "
                             f'(valve.model is {v.model!r}), got {v.time_constant:g} s; set '
                             f'valve.model: lag or valve.time_constant: 0')

    def to_array(self, dt: float = 1e-3) -> np.ndarray:
        """Parameter vector of the compiled kernel for plant step dt [s] (layout: kernel.py)."""
        from hydraulic_axis.model import kernel as k, zielke
        p = np.zeros(k.N_PARAM)
        s, v, c, f = self.supply, self.valve, self.cylinder, self.friction
        p[k.MODE] = 0.0 if s.mode == 'constant' else 1.0
        p[k.P_SUPPLY] = s.pressure
        p[k.P_RELIEF] = s.relief_pressure
        p[k.RELIEF_OVERRIDE] = s.relief_override
        p[k.Q_PUMP] = self.pump_flow
        p[k.V_SUPPLY] = s.volume
        p[k.CV_PA] = v.cv_pa
        p[k.CV_AT] = v.cv_at
        p[k.CV_PB] = v.cv_pb
        p[k.CV_BT] = v.cv_bt
        p[k.OV_PA] = v.overlap_pa
        p[k.OV_AT] = v.overlap_at
        p[k.OV_PB] = v.overlap_pb
        p[k.OV_BT] = v.overlap_bt
        p[k.P_TRANSITION] = v.transition_pressure
        p[k.P_TANK] = v.tank_pressure
        p[k.CV_PT] = v.cv_pt
        p[k.PT_CLOSE] = v.pt_closing
        p[k.R_TANK] = v.tank_resistance
        p[k.ACC_V] = s.accumulator_volume if s.mode == 'pump' else 0.0
        p[k.ACC_P] = s.accumulator_precharge
        p[k.AREA] = c.piston_area
        p[k.ALPHA] = c.area_ratio
        p[k.STROKE] = c.stroke
        p[k.BULK] = self.fluid.bulk_modulus
        p[k.P_CAV] = self.fluid.cavitation_pressure
        p[k.C_LI] = self.leakage.internal
        p[k.C_LEA] = self.leakage.external_a
        p[k.C_LEB] = self.leakage.external_b
        p[k.SIGMA] = f.viscous
        p[k.F_C] = f.coulomb
        p[k.F_S] = f.stribeck
        p[k.C_S] = f.stribeck_velocity
        p[k.MASS] = self.load.mass
        p[k.F_EXT] = self.load.force
        p[k.AIR] = self.fluid.air_fraction
        self._sensor_array(p, dt)
        if self.line.model == 'lumped':
            va, _ = self.chamber_volumes(0.0)
            _, vb = self.chamber_volumes(c.stroke)
            p[k.V_A0] = va
            p[k.V_B0] = vb
            p[k.LINE_MODEL] = 0.0
            p[k.LINE_STEPS] = 1.0
            return p
        grid = self.line_grid(dt)
        p[k.V_A0], p[k.V_B0] = self._end_volumes(grid)
        p[k.LINE_MODEL] = 1.0
        p[k.LINE_STEPS] = float(grid.steps)
        nu = self.fluid.viscosity / self.fluid.density
        friction = self.line.friction
        for j, d in enumerate((self.line.diameter_a, self.line.diameter_b)):
            b = k.LINE0 + j * k.LINE_STRIDE
            n = grid.segments[j]
            # the whole line's laminar resistance over the N reaches (the half reach lumped
            # into the chamber holds oil, no resistance: the chamber-end node is the chamber)
            r_seg = grid.resistance[j] / n
            z = grid.impedance[j]
            p[b + k.L_NSEG] = float(n)
            p[b + k.L_BP] = z + 0.5 * r_seg
            p[b + k.L_BM] = z - 0.5 * r_seg
            p[b + k.L_RU] = 0.5 * r_seg if friction != 'steady' else 0.0
            dtau = nu * grid.time_step / (0.5 * d) ** 2
            decay, weights = (zielke.trikha_weights(dtau) if friction == 'trikha'
                              else zielke.fitted_weights(dtau))
            p[b + k.L_NEXP] = float(len(decay))
            for i, (e_i, w_i) in enumerate(zip(decay, weights)):
                p[b + k.L_EXP + i] = e_i
                p[b + k.L_EXP + k.N_EXP_MAX + i] = w_i
        return p

    def sensor_state_space(self):
        """(A, B) of the transducer on the state (reading, rate), or None (sensor.model none).

        First order: tau = rise_time / ln 9 (10-90 % step rise time = rise_time); second
        order: omega_n = 2 pi natural_frequency with the damping ratio. Unit DC gain.
        """
        sn = self.sensor
        if sn.model == 'first_order':
            tau = sn.rise_time / math.log(9.0)
            return np.array([[-1.0 / tau, 0.0], [0.0, 0.0]]), np.array([1.0 / tau, 0.0])
        if sn.model == 'second_order':
            w = 2.0 * math.pi * sn.natural_frequency
            return (np.array([[0.0, 1.0], [-w * w, -2.0 * sn.damping * w]]),
                    np.array([0.0, w * w]))
        return None

    def sensor_matrices(self, h: float):
        """Exact update of the transducer over h [s] for an input linear over [t, t + h].

        Returns (Phi, D): with e = x - (u, 0) the deviation from the static reading,
        x(t + h) = (u(t + h), 0) + Phi e(t) + D (u(t + h) - u(t)) (ramp-invariant; a sensor at
        rest on a constant input stays there exactly).
        """
        if self.sensor.model == 'first_order':
            ratio = h * math.log(9.0) / self.sensor.rise_time       # h / tau
            phi = math.exp(-ratio)
            return (np.array([[phi, 0.0], [0.0, 0.0]]),
                    np.array([-(-math.expm1(-ratio)) / ratio, 0.0]))
        a, b = self.sensor_state_space()
        scale = np.array([1.0, 2.0 * math.pi * self.sensor.natural_frequency])
        m = np.zeros((4, 4))       # on (reading, rate / omega_n): entries of order omega_n h
        m[:2, :2] = a * scale[None, :] / scale[:, None] * h
        m[:2, 2] = b / scale * h
        m[2, 3] = 1.0
        e = _expm(m)
        phi = e[:2, :2] * scale[:, None] / scale[None, :]
        return phi, e[:2, 3] * scale - np.array([1.0, 0.0])

    def _sensor_array(self, p, dt):
        from hydraulic_axis.model import kernel as k
        model = self.sensor.model
        p[k.SEN_MODEL] = float(SENSOR_MODELS.index(model))
        p[k.SEN_LOCATION] = float(SENSOR_LOCATIONS.index(self.sensor.location))
        if model == 'none':
            return
        n = self.substeps(dt)
        if self.line.model == 'lumped':
            h_sub, h_line = dt / n, dt
        else:
            grid = self.line_grid(dt)
            h_line = grid.time_step
            h_sub = h_line / max(1, n // grid.steps)
        for base, h in ((k.SEN_SUB, h_sub), (k.SEN_LINE, h_line)):
            phi, d = self.sensor_matrices(h)
            p[base:base + 4] = phi.ravel()
            p[base + 4:base + 6] = d
        p[k.SEN_H] = h_sub

    def line_nodes(self, dt: float = 1e-3) -> int:
        """Nodes per line in the kernel's line array (1 for lumped lines)."""
        if self.line.model == 'lumped':
            return 1
        return max(self.line_grid(dt).segments) + 1


def _expm(m):
    """Matrix exponential of a small matrix: scaling and squaring of the Taylor series.

    The scaled matrix has norm <= 1/2, where 18 terms leave a remainder below 1e-19.
    (scipy.linalg.expm's start-up costs milliseconds; this runs in tens of microseconds.)
    """
    norm = float(np.max(np.sum(np.abs(m), axis=1)))
    squarings = max(0, int(math.ceil(math.log2(norm / 0.5)))) if norm > 0.5 else 0
    x = m / 2.0 ** squarings
    term = np.eye(m.shape[0])
    e = term.copy()
    for i in range(1, 19):
        term = term @ x / i
        e = e + term
    for _ in range(squarings):
        e = e @ e
    return e


def _flatten(tree, prefix=''):
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            yield from _flatten(value, name + '.')
        else:
            yield name, value


def params_from_ros_yaml(data, source='parameters', node='plant') -> dict:
    """Flat {dotted name: value} from a ROS params-file tree (``/**/plant: ros__parameters``).

    The section of ``node`` is taken (keys ``plant``, ``/**/plant``, ``/ns/plant``, ``/**``);
    a plain nested mapping without the node/ros__parameters levels is accepted as well.
    """
    if not isinstance(data, dict):
        raise ParamError(f'{source}: expected a YAML mapping at the top level')
    sections = {key: value for key, value in data.items()
                if isinstance(value, dict) and 'ros__parameters' in value}
    if not sections:
        return dict(_flatten(data))
    chosen = [key for key in sections if str(key).rstrip('/').split('/')[-1] == node]
    if not chosen:
        chosen = [key for key in sections if key in ('/**', '**')]
    if not chosen:
        raise ParamError(f'{source}: no ros__parameters section for node {node!r} '
                         f'(found: {", ".join(map(str, sections))})')
    flat = {}
    for key in chosen:
        tree = sections[key]['ros__parameters']
        if not isinstance(tree, dict):
            raise ParamError(f'{source}: {key}.ros__parameters must be a mapping')
        flat.update(_flatten(tree))
    return flat


def load_params(path, base: Optional[Params] = None, ignore_unknown: bool = False) -> Params:
    """Read a ROS params-file YAML and return validated Params (defaults for missing names).

    ``ignore_unknown``: skip names that are not model parameters (e.g. the plant node's own
    parameters in the same section) instead of raising ParamError.
    """
    from hydraulic_axis import yamlutil
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ParamError(f'{path}: cannot read parameter file ({exc.strerror})') from None
    try:
        data = yamlutil.safe_load(text)
    except yamlutil.YAMLError as exc:
        raise ParamError(f'{path}: not valid YAML ({str(exc).splitlines()[0]})') from None
    flat = params_from_ros_yaml(data, str(path))
    if ignore_unknown:
        flat = {name: value for name, value in flat.items() if name in SPECS_BY_NAME}
    try:
        return Params.from_flat(flat, base)
    except ParamError as exc:
        raise ParamError(f'{path}: {exc}') from None


DEFAULT_PRESET = 'paper_simulation'


def list_presets(directory=None) -> list:
    """Names of the presets in ``directory`` (default config/): the files holding a
    ``/**/plant`` parameter section (not ros2_controllers.yaml, a controller_manager file)."""
    from hydraulic_axis.paths import config_dir
    names = []
    for path in sorted(Path(directory or config_dir()).glob('*.yaml')):
        try:
            head = path.read_text()
        except OSError:
            continue
        if 'plant:' in head and 'ros__parameters' in head:
            names.append(path.stem)
    return names


def preset_path(name: str) -> Path:
    from hydraulic_axis.paths import config_dir
    path = config_dir() / f'{name}.yaml'
    if name not in list_presets():
        raise ParamError(f'unknown preset {name!r} (available: {", ".join(list_presets())})')
    return path


def load_preset(name: str = DEFAULT_PRESET) -> Params:
    """Params of ``config/<name>.yaml``."""
    return load_params(preset_path(name))
