# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Stiff reference solution of the same equations with scipy's solve_ivp (Radau/BDF).

Written independently of the compiled kernel (plain Python right-hand side) so that a test
comparing both checks the equations as well as the fixed-step integrator. The hybrid events
are located by solve_ivp's event detection and the integration restarts after each:
valve switching instants (command edges), end stops, velocity reversal (stick or slip on),
breakaway (|F| > F_c0 + F_s0 while stuck). Spool lag is an ODE state here (exact exponential
in valve.py). Chamber cavitation tracks the void volumes as the kernel does (mass-conserving).

:func:`solve_reference_axes`: several such axes on one pump, one ODE system.

Lumped lines only (``line.model: lumped``): the transmission lines are checked against
analytic results instead (test/test_model_lines.py), and a short transmission line against
this reference. Spool models: ideal and lag.
"""

import math
from typing import NamedTuple, Sequence, Tuple

import numpy as np
from scipy.integrate import solve_ivp

from hydraulic_axis.model.params import Params


class ReferenceResult(NamedTuple):
    """Dense reference solution sampled on ``t`` (SI units), plus the hybrid event times."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    p_a: np.ndarray
    p_b: np.ndarray
    p_s: np.ndarray
    spool: np.ndarray
    void_a: np.ndarray
    void_b: np.ndarray
    end_stop_times: list    # (t [s], -1 | +1) when the piston hits a stop
    stick_times: list       # t [s] when sliding ends by stiction
    slip_times: list        # t [s] of breakaway
    n_rhs: int              # right-hand-side evaluations (all segments)


def _orifice(dp, p_tr):
    a = abs(dp)
    if a >= p_tr:
        return math.copysign(math.sqrt(a), dp)
    z = dp / p_tr
    return dp / math.sqrt(p_tr) * (1.25 - 0.25 * z * z)


def _opening(y, overlap):
    a = (y - overlap) / (1.0 - overlap)
    return min(max(a, 0.0), 1.0)


def _tau(prm):
    return prm.valve.time_constant if prm.valve.model == 'lag' else 0.0


def _relief(p_s, prm):
    s = prm.supply
    g = prm.pump_flow / s.relief_override
    w = 0.1 * s.relief_override
    d = p_s - s.relief_pressure
    if d <= 0.0:
        return 0.0
    return g * d * d / (2 * w) if d < w else g * (d - 0.5 * w)


def _bulk(p_gauge, prm):
    e, eps = prm.fluid.bulk_modulus, prm.fluid.air_fraction
    if eps <= 0.0:
        return e
    p_abs = max(p_gauge + 1e5, 1e3)
    r = eps / (1 - eps) * (1e5 / p_abs) ** (1 / 1.4)
    return e * (1 + r) / (1 + r * e / (1.4 * p_abs))


class _Model:
    """Equations (2)-(11) for solve_ivp; y = (x, v, p_a, p_b, p_s, spool, void_a, void_b)."""

    def __init__(self, prm: Params):
        self.prm = prm
        self.n_rhs = 0

    def liquid(self, y):
        """Chamber pressures that (p, void) stand for: p - void*E'/V (below the floor while a
        void is open; the model then holds p at the floor)."""
        c = self.prm.cylinder
        vol_a, vol_b = self.prm.chamber_volumes(min(max(y[0], 0.0), c.stroke))
        e = _bulk(self.prm.fluid.cavitation_pressure, self.prm)
        return y[2] - y[6] * e / vol_a, y[3] - y[7] * e / vol_b

    def pressures(self, y):
        p_cav = self.prm.fluid.cavitation_pressure
        la, lb = self.liquid(y)
        return max(la, p_cav), max(lb, p_cav)

    def force(self, y):
        c = self.prm.cylinder
        p_a, p_b = self.pressures(y)
        return c.piston_area * (p_a - c.area_ratio * p_b) - self.prm.load.force

    def flows(self, y):
        prm = self.prm
        va = prm.valve
        p_sup = prm.supply.pressure if prm.supply.mode == 'constant' else y[4]
        s = y[5]
        p_tr = va.transition_pressure
        p_a, p_b = self.pressures(y)
        p_t = va.tank_pressure
        q1 = va.cv_pa * _opening(s, va.overlap_pa) * _orifice(p_sup - p_a, p_tr)
        q2 = self.drain(va.cv_at * _opening(-s, va.overlap_at), p_a - p_t)
        q3 = va.cv_pb * _opening(-s, va.overlap_pb) * _orifice(p_sup - p_b, p_tr)
        q4 = self.drain(va.cv_bt * _opening(s, va.overlap_bt), p_b - p_t)
        return q1, q2, q3, q4

    def centre(self, y):
        """P->T flow of a tandem centre [m^3/s]."""
        va = self.prm.valve
        a = 1.0 - abs(y[5]) / va.pt_closing
        if va.cv_pt == 0.0 or a <= 0.0:
            return 0.0
        return self.drain(va.cv_pt * a, y[4] - va.tank_pressure)

    def drain(self, g, dp):
        """Flow of a path to tank of edge coefficient g: the orifice in series with the return
        line's p_T(q) = tank_pressure + tank_resistance*q; the orifice drop d from
        d + R*g*f(d) = dp by bracketing (scipy brentq)."""
        va = self.prm.valve
        r = va.tank_resistance
        if g == 0.0:
            return 0.0
        p_tr = va.transition_pressure
        if r == 0.0 or dp == 0.0:
            return g * _orifice(dp, p_tr)
        from scipy.optimize import brentq
        d = brentq(lambda d: d + r * g * _orifice(d, p_tr) - dp, min(0.0, dp), max(0.0, dp),
                   xtol=1e-9, rtol=1e-14)
        return g * _orifice(d, p_tr)

    def supply_capacity(self, p_s):
        """dV/dp of the supply node [m^3/Pa]: oil (E') and the accumulator's gas above its
        precharge (adiabatic, exponent 1.4)."""
        s = self.prm.supply
        cap = s.volume / _bulk(p_s, self.prm)
        if s.accumulator_volume > 0.0 and p_s > s.accumulator_precharge:
            pa, p0 = p_s + 1e5, s.accumulator_precharge + 1e5
            cap += s.accumulator_volume / 1.4 * (p0 / pa) ** (1.0 / 1.4) / pa
        return cap

    def rhs(self, t, y, u, stuck, direction):
        self.n_rhs += 1
        prm = self.prm
        c, f, lk = prm.cylinder, prm.friction, prm.leakage
        x, v, p_s = y[0], y[1], y[4]
        la, lb = self.liquid(y)
        p_a, p_b = self.pressures(y)
        q1, q2, q3, q4 = self.flows(y)
        if stuck:
            vel = acc = 0.0
        else:
            vel = v
            ff = f.viscous * v + direction * (
                f.coulomb + f.stribeck * math.exp(-abs(v) / f.stribeck_velocity))
            acc = (self.force(y) - ff) / prm.load.mass
        xc = min(max(x, 0.0), c.stroke)
        vol_a, vol_b = prm.chamber_volumes(xc)
        q_li = lk.internal * (p_a - p_b)
        net_a = q1 - q2 - c.piston_area * vel - q_li - lk.external_a * p_a
        net_b = q3 - q4 + c.area_ratio * c.piston_area * vel + q_li - lk.external_b * p_b
        p_cav = prm.fluid.cavitation_pressure
        dva = dvb = 0.0
        if la < p_cav or (la == p_cav and net_a < 0):
            dpa, dva = 0.0, -net_a
        else:
            dpa = _bulk(p_a, prm) / vol_a * net_a
        if lb < p_cav or (lb == p_cav and net_b < 0):
            dpb, dvb = 0.0, -net_b
        else:
            dpb = _bulk(p_b, prm) / vol_b * net_b
        dps = 0.0
        if prm.supply.mode == 'pump':
            dps = 1.0 / self.supply_capacity(p_s) * (
                prm.pump_flow - _relief(p_s, prm) - q1 - q3 - self.centre(y))
            if p_s <= p_cav and dps < 0:
                dps = 0.0
        tau = _tau(prm)
        dsp = (u - y[5]) / tau if tau > 0 else 0.0
        return [vel, acc, dpa, dpb, dps, dsp, dva, dvb]


def solve_reference(params: Params, edges: Sequence[Tuple[float, float]], duration: float,
                    t_eval: np.ndarray, method='Radau', rtol=1e-9) -> ReferenceResult:
    """Integrate the model piecewise over [0, duration] with the command edges (t, u_after).

    The command is 0 before the first edge. Raises RuntimeError if solve_ivp fails.
    """
    prm = params
    if prm.line.model != 'lumped':
        raise ValueError(f'solve_reference: lumped lines only, got line.model '
                         f'{prm.line.model!r}')
    if prm.valve.model not in ('ideal', 'lag'):
        raise ValueError(f'solve_reference: valve.model ideal or lag only, got '
                         f'{prm.valve.model!r}')
    model = _Model(prm)
    stroke = prm.cylinder.stroke
    breakaway = prm.breakaway_force
    p0 = prm.supply.pressure if prm.supply.mode == 'constant' else 0.0
    y = np.array([prm.initial.position, 0.0, 0.0, 0.0, p0, 0.0, 0.0, 0.0])
    stuck, direction = True, 1.0
    atol = np.array([1e-10, 1e-9, 1e-2, 1e-2, 1e-2, 1e-12, 1e-14, 1e-14])
    switch = sorted((float(t), float(u)) for t, u in edges if 0.0 <= t < duration)
    bounds = [0.0] + [t for t, _ in switch] + [duration]
    commands = [0.0] + [u for _, u in switch]
    ts = []
    end_stops, sticks, slips = [], [], []
    tau = _tau(prm)
    for seg in range(len(bounds) - 1):
        t, t_end = bounds[seg], bounds[seg + 1]
        u = min(max(commands[seg], -1.0), 1.0)
        if tau <= 0.0:
            y[5] = u
        while t < t_end - 1e-15:
            if stuck:
                f = model.force(y)
                if f > breakaway and y[0] < stroke:
                    stuck, direction = False, 1.0
                    slips.append(t)
                elif f < -breakaway and y[0] > 0.0:
                    stuck, direction = False, -1.0
                    slips.append(t)
            events = _events(model, stuck, direction, stroke, breakaway)
            sol = solve_ivp(model.rhs, (t, t_end), y, method=method, rtol=rtol, atol=atol,
                            args=(u, stuck, direction), events=events, dense_output=True,
                            first_step=1e-7)
            if not sol.success:
                raise RuntimeError(sol.message)
            t_stop = sol.t[-1]
            ts.append((t, t_stop, sol.sol))
            y = sol.y[:, -1].copy()
            t = t_stop
            if sol.status != 1:
                continue
            which = [i for i, te in enumerate(sol.t_events) if len(te)][0]
            y = sol.y_events[which][0].copy()
            if stuck:
                stuck, direction = False, (1.0 if which == 0 else -1.0)
                slips.append(t)
                continue
            if which == 0:
                y[0], y[1], stuck = 0.0, 0.0, True
                end_stops.append((t, -1))
            elif which == 1:
                y[0], y[1], stuck = stroke, 0.0, True
                end_stops.append((t, 1))
            else:
                y[1] = 0.0
                if abs(model.force(y)) <= breakaway:
                    stuck = True
                    sticks.append(t)
                else:
                    direction = -direction
    t_eval = np.asarray(t_eval, dtype=float)
    out = np.empty((len(t_eval), 8))
    for i, te in enumerate(t_eval):
        for t0, t1, dense in reversed(ts):
            if t0 <= te <= t1 + 1e-12 and t1 > t0:
                out[i] = dense(min(te, t1))
                break
        else:
            out[i] = y
    # normalise (p, void) as the kernel does: a void only at the floor
    p_cav = prm.fluid.cavitation_pressure
    e_cav = _bulk(p_cav, prm)
    liquid = np.array([model.liquid(row) for row in out]).reshape(-1, 2)
    vols = np.array([prm.chamber_volumes(min(max(x, 0.0), stroke)) for x in out[:, 0]])
    vols = vols.reshape(-1, 2)
    pressure = np.maximum(liquid, p_cav)
    void = np.maximum(p_cav - liquid, 0.0) * vols / e_cav
    return ReferenceResult(t_eval, out[:, 0], out[:, 1], pressure[:, 0], pressure[:, 1],
                           out[:, 4], out[:, 5], void[:, 0], void[:, 1],
                           end_stops, sticks, slips, model.n_rhs)


def _events(model, stuck, direction, stroke, breakaway):
    if stuck:
        def up(t, y, *args):
            return model.force(y) - breakaway if y[0] < stroke else -1.0

        def down(t, y, *args):
            return model.force(y) + breakaway if y[0] > 0.0 else 1.0
        up.terminal, up.direction = True, 1
        down.terminal, down.direction = True, -1
        return [up, down]

    def lower(t, y, *args):
        return y[0]

    def upper(t, y, *args):
        return y[0] - stroke

    def reverse(t, y, *args):
        return y[1] * direction
    lower.terminal, lower.direction = True, -1
    upper.terminal, upper.direction = True, 1
    reverse.terminal, reverse.direction = True, -1
    return [lower, upper, reverse]


class AxesReferenceResult(NamedTuple):
    """Reference solution of several axes on one supply, sampled on ``t``: ``axes`` one
    ReferenceResult per axis (its p_s the shared supply's), ``p_s`` the supply pressure."""

    t: np.ndarray
    axes: list
    p_s: np.ndarray
    n_rhs: int


def solve_reference_axes(axes: Sequence[Params], edges: Sequence[Sequence[Tuple[float, float]]],
                         duration: float, t_eval: np.ndarray, supply: Params = None,
                         method='Radau', rtol=1e-9) -> AxesReferenceResult:
    """Several lumped-line axes on one pump (the ``supply.*`` and ``fluid.*`` of ``supply``,
    default the first axis's) as one ODE system: y = (p_s, then per axis x, v, p_a, p_b,
    spool, void_a, void_b); the supply node takes every axis's P-edge and tandem-centre flow.
    edges[i]: the command edges (t, u_after) of axis i (0 before its first). Each axis keeps its
    own hybrid mode; an event of one axis restarts the integration of all.
    """
    unit = supply if supply is not None else axes[0]
    if unit.supply.mode != 'pump':
        raise ValueError(f'solve_reference_axes: a pump supply, got supply.mode '
                         f'{unit.supply.mode!r}')
    names = {n: v for n, v in unit.to_flat().items() if n.startswith('supply.')}
    prms = [Params.from_flat(names, base=a) for a in axes]
    for prm in prms:
        if prm.line.model != 'lumped' or prm.valve.model not in ('ideal', 'lag'):
            raise ValueError('solve_reference_axes: lumped lines and an ideal or lag valve '
                             'only')
    models = [_Model(prm) for prm in prms]
    supply_model = _Model(Params.from_flat(
        {n: v for n, v in unit.to_flat().items() if n.startswith(('supply.', 'fluid.'))},
        base=prms[0]))
    n_ax = len(prms)
    local = [0, 1, 2, 3, 5, 6, 7]          # an axis's slots in _Model's 8-vector, p_s aside

    def axis_y(y, a):
        b = 1 + 7 * a
        return [y[b], y[b + 1], y[b + 2], y[b + 3], y[0], y[b + 4], y[b + 5], y[b + 6]]

    def rhs(t, y, us, stuck, direction):
        dy = np.zeros_like(y)
        taken = 0.0
        for a, model in enumerate(models):
            ya = axis_y(y, a)
            d = model.rhs(t, ya, us[a], stuck[a], direction[a])
            dy[1 + 7 * a:8 + 7 * a] = [d[i] for i in local]
            q1, _, q3, _ = model.flows(ya)
            taken += q1 + q3 + model.centre(ya)
        p_s = y[0]
        dps = (unit.pump_flow - _relief(p_s, unit) - taken) / supply_model.supply_capacity(p_s)
        if p_s <= unit.fluid.cavitation_pressure and dps < 0.0:
            dps = 0.0
        dy[0] = dps
        return dy

    y = np.zeros(1 + 7 * n_ax)
    for a, prm in enumerate(prms):
        y[1 + 7 * a] = prm.initial.position
    stuck = [True] * n_ax
    direction = [1.0] * n_ax
    atol = np.array([1e-2] + [1e-10, 1e-9, 1e-2, 1e-2, 1e-12, 1e-14, 1e-14] * n_ax)
    per_axis = [sorted((float(t), float(u)) for t, u in e if 0.0 <= t < duration)
                for e in edges]
    bounds = sorted({0.0, duration} | {t for e in per_axis for t, _ in e})

    def command(a, t):
        u = 0.0
        for te, ue in per_axis[a]:
            if te <= t:
                u = ue
        return min(max(u, -1.0), 1.0)

    pieces = []
    n_rhs = 0
    for seg in range(len(bounds) - 1):
        t, t_end = bounds[seg], bounds[seg + 1]
        us = [command(a, t) for a in range(n_ax)]
        for a, prm in enumerate(prms):
            if _tau(prm) <= 0.0:
                y[5 + 7 * a] = us[a]
        while t < t_end - 1e-15:
            for a, (model, prm) in enumerate(zip(models, prms)):
                if stuck[a]:
                    f = model.force(axis_y(y, a))
                    if f > prm.breakaway_force and y[1 + 7 * a] < prm.cylinder.stroke:
                        stuck[a], direction[a] = False, 1.0
                    elif f < -prm.breakaway_force and y[1 + 7 * a] > 0.0:
                        stuck[a], direction[a] = False, -1.0
            events, owners = [], []
            for a, (model, prm) in enumerate(zip(models, prms)):
                # a stuck axis's x is constant: its events see the value it stuck at, not
                # the solver's rounding of it (1e-34 below an end stop reads as breakaway)
                frozen = y[1 + 7 * a] if stuck[a] else None
                for j, ev in enumerate(_events(model, stuck[a], direction[a],
                                               prm.cylinder.stroke, prm.breakaway_force)):
                    def wrapped(t, yy, *args, ev=ev, a=a, frozen=frozen):
                        ya = axis_y(yy, a)
                        if frozen is not None:
                            ya[0] = frozen
                        return ev(t, ya)
                    wrapped.terminal, wrapped.direction = ev.terminal, ev.direction
                    events.append(wrapped)
                    owners.append((a, j))
            sol = solve_ivp(rhs, (t, t_end), y, method=method, rtol=rtol, atol=atol,
                            args=(us, list(stuck), list(direction)), events=events,
                            dense_output=True, first_step=1e-7)
            n_rhs += sol.nfev
            if not sol.success:
                raise RuntimeError(sol.message)
            stuck_x = [y[1 + 7 * a] if stuck[a] else None for a in range(n_ax)]
            pieces.append((t, sol.t[-1], sol.sol, stuck_x))
            y = sol.y[:, -1].copy()
            t = sol.t[-1]
            if sol.status != 1:
                continue
            which = [i for i, te in enumerate(sol.t_events) if len(te)][0]
            y = sol.y_events[which][0].copy()
            for c, x in enumerate(pieces[-1][3]):
                if x is not None:
                    y[1 + 7 * c] = x
            a, j = owners[which]
            b = 1 + 7 * a
            prm = prms[a]
            if stuck[a]:
                stuck[a], direction[a] = False, (1.0 if j == 0 else -1.0)
            elif j == 0:
                y[b], y[b + 1], stuck[a] = 0.0, 0.0, True
            elif j == 1:
                y[b], y[b + 1], stuck[a] = prm.cylinder.stroke, 0.0, True
            else:
                y[b + 1] = 0.0
                if abs(models[a].force(axis_y(y, a))) <= prm.breakaway_force:
                    stuck[a] = True
                else:
                    direction[a] = -direction[a]
    t_eval = np.asarray(t_eval, dtype=float)
    out = np.empty((len(t_eval), len(y)))
    for i, te in enumerate(t_eval):
        for t0, t1, dense, frozen in reversed(pieces):
            if t0 <= te <= t1 + 1e-12 and t1 > t0:
                out[i] = dense(min(te, t1))
                for c, x in enumerate(frozen):
                    if x is not None:
                        out[i, 1 + 7 * c] = x
                break
        else:
            out[i] = y
    results = []
    for a, (model, prm) in enumerate(zip(models, prms)):
        rows = np.array([axis_y(row, a) for row in out])
        stroke = prm.cylinder.stroke
        p_cav = prm.fluid.cavitation_pressure
        liquid = np.array([model.liquid(row) for row in rows]).reshape(-1, 2)
        vols = np.array([prm.chamber_volumes(min(max(x, 0.0), stroke))
                         for x in rows[:, 0]]).reshape(-1, 2)
        pressure = np.maximum(liquid, p_cav)
        void = np.maximum(p_cav - liquid, 0.0) * vols / _bulk(p_cav, prm)
        results.append(ReferenceResult(t_eval, rows[:, 0], rows[:, 1], pressure[:, 0],
                                       pressure[:, 1], out[:, 0], rows[:, 5], void[:, 0],
                                       void[:, 1], [], [], [], n_rhs))
    return AxesReferenceResult(t_eval, results, out[:, 0], n_rhs)


def line_chamber_step(t, length, diameter, density, viscosity, speed, end_volume,
                      end_bulk_modulus, friction='zielke', terms=None):
    """Pressure at the closed end of a line after a unit pressure step at its open end [-].

    An independent reference for the transmission lines (written apart from the kernel): the
    line as the exact Laplace-domain two-port, the far end a rigid chamber of ``end_volume``
    [m^3] with ``end_bulk_modulus`` [Pa], the near end held at 1 (a step at t = 0):

        P_end(s) = 1 / (s (cosh(G L) + Z_c sinh(G L) s V/E)),
        G = sqrt(Z Y), Z_c = sqrt(Z/Y), Y = s A / (rho c^2),
        Z = (rho s / A) I_0(b) / I_2(b), b = R sqrt(s/nu)     friction 'zielke' (exact laminar)
        Z = rho s / A + 8 mu / (pi R^4)                         friction 'steady'

    (``speed`` c [m/s] of the lossless line, ``viscosity`` mu [Pa*s]). Inverted numerically
    at the times ``t`` [s] (equally spaced from 0) by the Fourier series of
    Dubner & Abate / Crump (damping a = 10/T over the period 2T = 4 t_max, Lanczos sigma
    factors, ``terms`` frequencies up to the Nyquist frequency of ``t``'s spacing).
    """
    from scipy import special

    t = np.asarray(t, dtype=float)
    dt = t[1] - t[0]
    if not np.allclose(np.diff(t), dt, rtol=1e-9, atol=0.0) or t[0] != 0.0:
        raise ValueError('line_chamber_step: t must be equally spaced from 0')
    half = 2.0 * t[-1]                        # T: the series has period 2T
    m = int(round(2.0 * half / dt)) if terms is None else int(terms)
    a = 10.0 / half
    k = np.arange(m)
    s = a + 1j * np.pi * k / half
    area = 0.25 * math.pi * diameter ** 2
    radius = 0.5 * diameter
    nu = viscosity / density
    if friction == 'zielke':
        b = radius * np.sqrt(s / nu)
        z = density * s / area * special.ive(0, b) / special.ive(2, b)
    elif friction == 'steady':
        z = density * s / area + 8.0 * viscosity / (math.pi * radius ** 4)
    else:
        raise ValueError(f'line_chamber_step: friction zielke or steady, got {friction!r}')
    y = s * area / (density * speed ** 2)
    g = np.sqrt(z * y)
    zc = np.sqrt(z / y)
    e = np.exp(-2.0 * g * length)
    cap = zc * s * end_volume / end_bulk_modulus
    f = 2.0 * np.exp(-g * length) / ((1.0 + e) + cap * (1.0 - e)) / s
    sigma = np.sinc(k / m)                    # Lanczos: tames Gibbs at the wave fronts
    series = f * sigma
    series[0] *= 0.5
    total = np.fft.ifft(series) * m           # sum_k series_k exp(i pi k t_j / T)
    n = len(t)
    return np.exp(a * t) / half * total.real[:n]
