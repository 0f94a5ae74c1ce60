"""The plant: fixed-step wrapper around the compiled kernel, and the offline ``simulate``."""

import csv
import math
from typing import Callable, NamedTuple

import numpy as np

from hydraulic_axis.model import kernel as k
from hydraulic_axis.model.params import Params


class Sample(NamedTuple):
    """Plant outputs at time t (SI units).

    q_a is the valve port flow into chamber A, q_b the valve port flow out of chamber B (both
    positive when extending); force is (p_a - alpha*p_b)*A_p [N]; end_stop is -1 at the
    retracted stop, +1 at the extended stop, else 0.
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


def substeps(params: Params, dt: float) -> int:
    """Number of equal RK4 substeps per output step dt [s] for this parameter set."""
    return max(1, int(math.ceil(dt / params.stiffness().substep() - 1e-9)))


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


class Plant:
    """The valve + cylinder axis, advanced in fixed output steps of ``dt`` [s].

    ``step(u)`` integrates exactly ``dt`` with the valve command u held constant (clamped to
    -1..1) using ``n_substeps`` RK4 substeps chosen from the parameters' stiffness, so that
    every validated parameter set is stable.
    """

    def __init__(self, params: Params, dt: float = 1e-3):
        if not (isinstance(dt, (int, float)) and 0.0 < dt <= 1.0 and math.isfinite(dt)):
            raise ValueError(f'dt: expected 0 < dt <= 1 s, got {dt!r}')
        self.dt = float(dt)
        self._out = np.zeros(k.N_OUT)
        self._set(params)
        self.reset()

    def _set(self, params: Params):
        self.params = params
        self._p = params.to_array()
        self.n_substeps = substeps(params, self.dt)

    def reset(self) -> None:
        """Back to the initial state (see :func:`initial_state`), t = 0."""
        self._s = initial_state(self.params)
        self._u = 0.0
        self._k = 0
        self.t = 0.0

    def set_params(self, params: Params) -> None:
        """Use new parameters from the next step on; the state is kept (position clamped)."""
        self._set(params)
        s = self._s
        if s[k.X] >= params.cylinder.stroke:
            s[k.X] = params.cylinder.stroke
            s[k.V] = 0.0
            s[k.STUCK] = 1.0
        if params.supply.mode == 'constant':
            s[k.PSUP] = params.supply.pressure

    @property
    def state(self) -> np.ndarray:
        """Copy of the state vector (layout in kernel.py)."""
        return self._s.copy()

    def step(self, u: float) -> Sample:
        """Advance by dt with valve command u [-]; return the outputs at the new time.

        u is clamped to -1..1; a non-finite u raises ValueError (the state is left unchanged).
        """
        u = float(u)
        if not math.isfinite(u):
            raise ValueError(f'u: expected a finite valve command in -1..1, got {u!r}')
        u = min(max(u, -1.0), 1.0)
        k.step_out(self._s, u, self._p, self.dt, self.n_substeps, self._out)
        self._u = u
        self._k += 1
        self.t = self._k * self.dt
        return self._sample()  # step_out has filled self._out

    def sample(self) -> Sample:
        """Outputs at the current time (no integration)."""
        k.outputs(self._s, self._p, self._out)
        return self._sample()

    def _sample(self) -> Sample:
        s, o = self._s, self._out
        return Sample(self.t, self._u, float(s[k.SPOOL]), float(s[k.X]), float(s[k.V]),
                      float(s[k.PA]), float(s[k.PB]), float(o[k.OUT_QA]), float(o[k.OUT_QB]),
                      float(o[k.OUT_PS]), float(o[k.OUT_FORCE]), int(o[k.OUT_END]))


CSV_COLUMNS = (('t', 't [s]'), ('u', 'valve [-]'), ('x', 'x [m]'), ('v', 'v [m/s]'),
               ('p_a', 'p_a [Pa]'), ('p_b', 'p_b [Pa]'), ('q_a', 'q_a [m^3/s]'),
               ('q_b', 'q_b [m^3/s]'))


class Trace:
    """Result of :func:`simulate`: numpy arrays named like the Sample fields."""

    def __init__(self, params: Params, dt: float, **arrays):
        self.params = params
        self.dt = dt
        for name in Sample._fields:
            setattr(self, name, arrays[name])

    def __len__(self):
        return len(self.t)

    def write_csv(self, path) -> None:
        """One row per sample; header with units; p_s column when the pump is modelled."""
        columns = list(CSV_COLUMNS)
        if self.params.supply.mode == 'pump':
            columns.append(('p_s', 'p_s [Pa]'))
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
    [t_k, t_k + dt); flows are those of the spool right after t_k. Compiled loop, no per-step
    Python.
    """
    if not (duration >= 0.0 and math.isfinite(duration)):
        raise ValueError(f'duration: expected >= 0 s, got {duration!r}')
    m = int(round(duration / dt)) + 1
    t = np.arange(m) * dt
    commands = np.array([float(command(ti)) for ti in t])
    commands = np.clip(np.nan_to_num(commands, nan=0.0), -1.0, 1.0)
    s = initial_state(params)
    states = np.empty((m, k.N_STATE))
    outs = np.empty((m, k.N_OUT))
    k.run(s, commands, params.to_array(), float(dt), substeps(params, dt), states, outs)
    return Trace(params, dt, t=t, u=commands, spool=states[:, k.SPOOL], x=states[:, k.X],
                 v=states[:, k.V], p_a=states[:, k.PA], p_b=states[:, k.PB],
                 q_a=outs[:, k.OUT_QA], q_b=outs[:, k.OUT_QB], p_s=outs[:, k.OUT_PS],
                 force=outs[:, k.OUT_FORCE], end_stop=outs[:, k.OUT_END].astype(int))
