# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The plant: fixed-step wrapper around the compiled kernel, and the offline ``simulate``."""

import csv
import math
from typing import Callable, NamedTuple

import numpy as np

from hydraulic_axis.model import kernel as k
from hydraulic_axis.model.params import Params
from hydraulic_axis.model.valve import spool_trajectory, SpoolModel


class Sample(NamedTuple):
    """Plant outputs at time t (SI units).

    q_a is the valve port flow into line A, q_b the valve port flow out of line B (both
    positive when extending); p_a, p_b are the chamber pressures (cylinder end of the lines),
    p_a_valve, p_b_valve the pressures at the valve ports A, B (equal to p_a, p_b with lumped
    lines); force is (p_a - alpha*p_b)*A_p [N]; end_stop is -1 at the retracted stop, +1 at
    the extended stop, else 0; void_a, void_b are the chambers' cavitation void volumes
    [m^3] (0 unless the chamber pressure sits at fluid.cavitation_pressure); p_a_sensor,
    p_b_sensor are the transducer readings of ``sensor.*`` [Pa] (gauge), integrated inside the
    model, equal to the pressures at ``sensor.location`` when ``sensor.model`` is none.
    """

    t: float
    u: float
    spool: float
    x: float
    v: float
    p_a: float
    p_b: float
    q_a: float
    q_b: float
    p_s: float
    force: float
    end_stop: int
    p_a_valve: float
    p_b_valve: float
    void_a: float
    void_b: float
    p_a_sensor: float
    p_b_sensor: float


def substeps(params: Params, dt: float) -> int:
    """Number of RK4 substeps per output step dt [s] for this parameter set."""
    return params.substeps(dt)


def initial_state(params: Params) -> np.ndarray:
    """At rest (stuck), x = initial.position, p_a = p_b = 0, valve closed.

    The supply starts at p_S in constant mode and at 0 Pa in pump mode (the pump is switched
    on at t = 0 and fills the supply volume up to the relief pressure).
    """
    s = np.zeros(k.N_STATE)
    s[k.X] = params.initial.position
    s[k.PSUP] = params.supply.pressure if params.supply.mode == 'constant' else 0.0
    s[k.STUCK] = 1.0
    s[k.DIRECTION] = 1.0
    return s


def initial_lines(params: Params, dt: float, s=None) -> np.ndarray:
    """Line state (kernel.py layout): oil at rest at the chamber pressures of s (0 Pa)."""
    ln = np.zeros((2, k.N_LFIELD, params.line_nodes(dt)))
    if s is not None:
        ln[0, k.LP, :] = s[k.PA]
        ln[1, k.LP, :] = s[k.PB]
    return ln


class Plant:
    """The valve + lines + cylinder axis, advanced in fixed output steps of ``dt`` [s].

    ``step(u)`` holds the valve command u (clamped to -1..1) over exactly ``dt``; the spool
    follows it as ``valve.model`` says (:class:`hydraulic_axis.model.valve.SpoolModel`), and
    the kernel integrates with ``n_substeps`` RK4 substeps chosen from the parameters'
    stiffness, so that every validated parameter set is stable.
    """

    def __init__(self, params: Params, dt: float = 1e-3, work=None):
        if not (isinstance(dt, (int, float)) and 0.0 < dt <= 1.0 and math.isfinite(dt)):
            raise ValueError(f'dt: expected 0 < dt <= 1 s, got {dt!r}')
        self.dt = float(dt)
        # one work array for the compiled step; state, parameters, outputs and row are views
        # (``work``: a row of the multi-axis plant's array, see multi_axis.MultiAxisPlant)
        if work is None:
            work = np.zeros(k.N_WORK)
        elif work.shape != (k.N_WORK,) or work.dtype != np.float64:
            raise ValueError(f'work: expected a float64 array of {k.N_WORK}, got '
                             f'{work.dtype} {work.shape}')
        work[:] = 0.0
        self._w = work
        self._s = self._w[k.W_S:k.W_P]
        self._p = self._w[k.W_P:k.W_OUT]
        self._out = self._w[k.W_OUT:k.W_ROW]
        self._row = self._w[k.W_ROW:k.W_DT]
        self._w[k.W_DT] = self.dt
        self._set(params)
        self.reset()

    def _set(self, params: Params):
        self.params = params
        self._p[:] = params.to_array(self.dt)
        self.n_substeps = substeps(params, self.dt)
        self._w[k.W_N] = self.n_substeps

    def reset(self) -> None:
        """Back to the initial state (see :func:`initial_state`), t = 0."""
        self._s[:] = initial_state(self.params)
        self._ln = initial_lines(self.params, self.dt)
        self._line0 = (0.0, 0.0)
        self._spool = SpoolModel(self.params, self.dt)
        self._u = 0.0
        self._k = 0
        self.t = 0.0

    def set_params(self, params: Params) -> None:
        """Use new parameters from the next step on; the state is kept (position clamped).

        The spool keeps its position unless the valve parameters change; the waves in the
        lines are kept unless the line grid changes (then the lines restart at rest at the
        chamber pressures).
        """
        old = self.params
        old_shape = (old.line_nodes(self.dt), self._p[k.LINE_STEPS],
                     tuple(self._p[k.LINE0 + j * k.LINE_STRIDE + k.L_NSEG] for j in (0, 1)))
        self._set(params)
        s = self._s
        if s[k.X] >= params.cylinder.stroke:
            s[k.X] = params.cylinder.stroke
            s[k.V] = 0.0
            s[k.STUCK] = 1.0
        if params.supply.mode == 'constant':
            s[k.PSUP] = params.supply.pressure
        new_shape = (params.line_nodes(self.dt), self._p[k.LINE_STEPS],
                     tuple(self._p[k.LINE0 + j * k.LINE_STRIDE + k.L_NSEG] for j in (0, 1)))
        if new_shape != old_shape:
            self._ln = initial_lines(params, self.dt, s)
            s[k.CEND_A] = s[k.PA]
            s[k.CEND_B] = s[k.PB]
            if params.line.model == 'transmission':
                dtl = params.line_grid(self.dt).time_step
                s[k.LOIL_A], s[k.LCAV_A] = k.line_oil(self._ln, 0, self._p, dtl)
                s[k.LOIL_B], s[k.LCAV_B] = k.line_oil(self._ln, 1, self._p, dtl)
            else:
                s[k.LOIL_A] = s[k.LOIL_B] = s[k.LCAV_A] = s[k.LCAV_B] = 0.0
            s[k.PORT_A], s[k.PORT_B] = s[k.QIN_A], s[k.QIN_B]
            s[k.COUPLE_A] = s[k.COUPLE_B] = 0.0
            self._line0 = (s[k.LOIL_A], s[k.LOIL_B])
        if (params.sensor.model, params.sensor.location) != (old.sensor.model,
                                                             old.sensor.location):
            self._sensor_at_rest()     # a new transducer; new time constants keep the reading
        if params.valve != old.valve:
            before = self._spool
            self._spool = SpoolModel(params, self.dt)
            # keep where the spool is (valve.py's state vector; same layout for one model)
            if params.valve.model == old.valve.model:
                self._spool._s[:] = before._s
                self._spool.t, self._spool._k = before.t, before._k

    def _sensor_at_rest(self):
        """Transducers reading the pressures they see now (after a change of sensor.*)."""
        s, ln = self._s, self._ln
        at_port = self.params.sensor.location == 'valve' and self.params.line.model != 'lumped'
        s[k.SEN_A] = ln[0, k.LP, 0] if at_port else s[k.PA]
        s[k.SEN_B] = ln[1, k.LP, 0] if at_port else s[k.PB]
        s[k.SEN_A_RATE] = s[k.SEN_B_RATE] = 0.0

    @property
    def state(self) -> np.ndarray:
        """Copy of the state vector (layout in kernel.py)."""
        return self._s.copy()

    @property
    def lines(self) -> np.ndarray:
        """Copy of the line state (layout in kernel.py)."""
        return self._ln.copy()

    def step(self, u: float) -> Sample:
        """Advance by dt with valve command u [-]; return the outputs at the new time.

        u is clamped to -1..1; a non-finite u raises ValueError (the state is left unchanged).
        """
        return self._advance(valve_command(u))

    def _advance(self, u: float) -> Sample:
        """:meth:`step` with ``u`` already checked (``valve_command``)."""
        y0, y1 = self._spool.step(u)
        k.plant_step(self._w, self._ln, y0, y1, (self._k + 1) * self.dt, u)
        return self._stepped(u)

    def _stepped(self, u: float) -> Sample:
        """Count the step the kernel made with command u; its Sample."""
        self._u = u
        self._k += 1
        self.t = self._k * self.dt
        row = self._row.tolist()      # Python floats in one call (the kernel filled it)
        row[k.R_END] = int(row[k.R_END])
        return Sample._make(row)

    def oil_balance(self) -> 'OilBalance':
        """The oil balance since the last reset (:class:`OilBalance`, scalars [m^3]); after
        a set_params that restarts the lines the balance starts again there."""
        return oil_balance(self._s, self._line0)

    def sample(self) -> Sample:
        """Outputs at the current time (no integration)."""
        k.plant_sample(self._w, self._ln, self.t, self._u)
        row = self._row.tolist()
        row[k.R_END] = int(row[k.R_END])
        return Sample._make(row)


def valve_command(u) -> float:
    """u as a float clamped to -1..1; ValueError naming it if it is not finite."""
    u = float(u)
    if not math.isfinite(u):
        raise ValueError(f'u: expected a finite valve command in -1..1, got {u!r}')
    return min(max(u, -1.0), 1.0)


def sensor_readings(params: Params, sen_a, sen_b, p_a, p_b, p_a_valve, p_b_valve):
    """(p_a_sensor, p_b_sensor): the kernel's transducer states, or with sensor.model none
    the pressures at sensor.location (scalars or arrays) [Pa]."""
    if params.sensor.model != 'none':
        return sen_a, sen_b
    if params.sensor.location == 'valve':
        return p_a_valve, p_b_valve
    return p_a, p_b


CSV_COLUMNS = (('t', 't [s]'), ('u', 'valve [-]'), ('x', 'x [m]'), ('v', 'v [m/s]'),
               ('p_a', 'p_a [Pa]'), ('p_b', 'p_b [Pa]'), ('q_a', 'q_a [m^3/s]'),
               ('q_b', 'q_b [m^3/s]'))


class OilBalance(NamedTuple):
    """Oil balance of sides A and B [m^3] (scalars or arrays over a Trace's samples).

    port_x: oil that entered the side through its valve port since t = 0 (the line's own
    per-step flow at the port; lumped lines: the chamber's port flow), chamber_x: oil that
    entered the chamber through its port (integrated by the chamber's substeps, with the
    correction by which each line step's intake is made the line's trapezoid,
    kernel._chamber_take; the chamber's pressure and void move with it), line_x: the
    oil the transmission line holds as a volume at 0 Pa (kernel.line_oil: compression, its
    cavities taken off; 0 with lumped lines), cavity_x: total volume of the line's cavities,
    balance_x = line_x - line_x(0) + chamber_x - port_x: oil created (> 0) or lost by the
    numerics. coupling_x: the part of balance_x made between a line and its chamber: what the
    chamber's substeps took in through its port beyond the trapezoid of the line's
    chamber-end flow over each line step (a quadrature difference of the two time grids;
    rounding since the chamber takes in that trapezoid; 0 with lumped lines).
    balance_x - coupling_x is what the line itself made (its cavities included): 0 up to
    rounding.
    """

    port_a: object
    port_b: object
    chamber_a: object
    chamber_b: object
    line_a: object
    line_b: object
    cavity_a: object
    cavity_b: object
    balance_a: object
    balance_b: object
    coupling_a: object
    coupling_b: object


def oil_balance(states, line0=(0.0, 0.0)) -> OilBalance:
    """:class:`OilBalance` from kernel state vector(s) (one state, or rows of states);
    line0: the lines' oil at t = 0 (0 for lines that start at rest at 0 Pa)."""
    s = np.asarray(states)
    get = (lambda i: s[..., i])
    port_a, port_b = get(k.PORT_A), get(k.PORT_B)
    ch_a, ch_b = get(k.QIN_A), get(k.QIN_B)
    line_a, line_b = get(k.LOIL_A), get(k.LOIL_B)
    return OilBalance(port_a, port_b, ch_a, ch_b, line_a, line_b, get(k.LCAV_A), get(k.LCAV_B),
                      line_a - line0[0] + ch_a - port_a, line_b - line0[1] + ch_b - port_b,
                      get(k.COUPLE_A), get(k.COUPLE_B))


class Trace:
    """Result of :func:`simulate`: numpy arrays named like the Sample fields, plus ``oil``
    (:class:`OilBalance` arrays) and ``p_line_min`` (lowest pressure of any line node or
    chamber over the step that ends at each sample [Pa]; the first sample: its chambers)."""

    def __init__(self, params: Params, dt: float, oil=None, p_line_min=None, **arrays):
        self.params = params
        self.dt = dt
        self.oil = oil
        self.p_line_min = p_line_min
        for name in Sample._fields:
            setattr(self, name, arrays[name])

    def __len__(self):
        return len(self.t)

    def write_csv(self, path) -> None:
        """One row per sample; header with units; p_s column when the pump is modelled,
        p_a_sensor / p_b_sensor columns when a transducer is (sensor.model not none)."""
        columns = list(CSV_COLUMNS)
        if self.params.supply.mode == 'pump':
            columns.append(('p_s', 'p_s [Pa]'))
        if self.params.sensor.model != 'none':
            columns += [('p_a_sensor', 'p_a_sensor [Pa]'), ('p_b_sensor', 'p_b_sensor [Pa]')]
        data = np.column_stack([getattr(self, name) for name, _ in columns])
        with open(path, 'w', newline='') as f:
            writer = csv.writer(f)
            writer.writerow([head for _, head in columns])
            for row in data:
                writer.writerow([f'{row[0]:.6f}'] + [f'{value:.9g}' for value in row[1:]])


def simulate(params: Params, command: Callable[[float], float], duration: float,
             dt: float = 1e-3) -> Trace:
    """Run the model offline for ``duration`` [s]; samples at t = 0, dt, 2 dt, ...

    Row k holds the state at t_k and ``command(t_k)``, the valve command held over
    [t_k, t_k + dt); the spool trajectory comes from
    :func:`hydraulic_axis.model.valve.spool_trajectory` (identical to stepping the Plant),
    row k's spool and flows are those right after t_k. Compiled loop, no per-step Python.
    """
    if not (duration >= 0.0 and math.isfinite(duration)):
        raise ValueError(f'duration: expected >= 0 s, got {duration!r}')
    m = int(round(duration / dt)) + 1
    t = np.arange(m) * dt
    commands = np.array([float(command(ti)) for ti in t])
    commands = np.clip(np.nan_to_num(commands, nan=0.0), -1.0, 1.0)
    y_start, y_end = spool_trajectory(params, commands, dt)
    s = initial_state(params)
    ln = initial_lines(params, dt)
    states = np.empty((m, k.N_STATE))
    outs = np.empty((m, k.N_OUT))
    k.run(s, ln, y_start, y_end, params.to_array(dt), float(dt), substeps(params, dt), states,
          outs)
    sen_a, sen_b = sensor_readings(params, states[:, k.SEN_A], states[:, k.SEN_B],
                                   states[:, k.PA], states[:, k.PB], outs[:, k.OUT_PVA],
                                   outs[:, k.OUT_PVB])
    p_min = np.empty(m)
    p_min[0] = min(states[0, k.PA], states[0, k.PB])
    p_min[1:] = states[1:, k.LINE_PMIN]
    return Trace(params, dt, oil=oil_balance(states), p_line_min=p_min, t=t, u=commands,
                 spool=states[:, k.SPOOL], x=states[:, k.X],
                 v=states[:, k.V], p_a=states[:, k.PA], p_b=states[:, k.PB],
                 q_a=outs[:, k.OUT_QA], q_b=outs[:, k.OUT_QB], p_s=outs[:, k.OUT_PS],
                 force=outs[:, k.OUT_FORCE], end_stop=outs[:, k.OUT_END].astype(int),
                 p_a_valve=outs[:, k.OUT_PVA], p_b_valve=outs[:, k.OUT_PVB],
                 void_a=states[:, k.VOID_A], void_b=states[:, k.VOID_B],
                 p_a_sensor=np.array(sen_a), p_b_sensor=np.array(sen_b))
