# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Spool dynamics of the 4/3 directional valve: where the spool is, given the command history.

The spool position y is dimensionless, -1..1, the fraction of the full opening (+1: P->A and
B->T fully open, -1: P->B and A->T fully open, 0: centre). How y opens the four control edges
(overlaps, flow coefficients) is the kernel's business; this module only moves the spool.
Flow forces on the spool are ignored, so the spool motion does not depend on the hydraulics and
can be computed step by step ahead of the kernel (:class:`SpoolModel`) or for a whole command
series at once (:func:`spool_trajectory`); both run the same compiled step, so they agree
exactly.

Models (``valve.model``):

``ideal``
    y follows the command u at once: ``y_start = y_end = u`` for the step over which u is held.
``lag``
    first-order lag with time constant ``valve.time_constant`` tau, solved exactly (the
    exponential over the step, no integration error): ``y_end = u + (y_start - u) exp(-dt/tau)``.

``solenoid``
    on/off 4/3 valve with two solenoids, spring centred (closed centre: the centre position and
    the edge overlaps are the kernel's). The command is the PLC's: u >= 0.5 energises solenoid
    a (spool towards +1), u <= -0.5 solenoid b (towards -1), anything between de-energises both
    (a solenoid valve has no intermediate position). A solenoid's force acts ``dead_time_on``
    after it is energised and stops ``dead_time_off`` after it is de-energised; a command that
    returns before its dead time has run out is not seen by the spool. The spool then travels
    with the profile of a datasheet-based actuator (half the travel time at constant
    acceleration, half at constant velocity), so that a full travel from rest takes exactly
    ``travel_time_on`` (centre to end, solenoid) or ``travel_time_off`` (end to centre, spring).
    A command arriving during travel changes the target: the spool decelerates at the same
    acceleration and reverses, position and velocity stay continuous (no jump). With both
    forces acting at once (a reversal whose energise dead time is shorter than the other
    solenoid's de-energise dead time) the forces cancel and the springs centre the spool.
``proportional``
    proportional valve with spool position control: y'' = omega^2 (u - y) - 2 zeta omega y'
    (``natural_frequency``, ``damping``; the phase is -90 deg at f_n, which is how datasheets
    state the bandwidth), command u continuous in -1..1, solved exactly per substep; optional
    spool speed limit ``rate_limit`` (the large-signal 0 -> 100 % step time of datasheets), end
    stops at +-1. The deadband of a prop valve is its overlap, applied by the kernel.

All compiled code of the valve is in this file (numba's cache is per defining file).
"""

import math

import numpy as np

from hydraulic_axis.model.jit import njit
from hydraulic_axis.model.params import ParamError, Params

MODELS = ('ideal', 'lag', 'solenoid', 'proportional')
IDEAL, LAG, SOLENOID, PROPORTIONAL = range(4)

# a solenoid is energised by a command of at least this magnitude (PLC output high)
SOLENOID_THRESHOLD = 0.5

# parameter vector of the compiled step
(P_MODEL, P_TAU, P_DEAD_ON, P_TRAVEL_ON, P_DEAD_OFF, P_TRAVEL_OFF,
 P_OMEGA, P_ZETA, P_RATE) = range(9)
N_PARAM = 9

# state vector of the compiled step: spool position y [-], spool velocity [1/s]; solenoid
# model: per coil (a: y -> +1, b: y -> -1) the commanded state, the acting state (force on the
# spool) and the time [s] at which the acting state follows the command (-1: nothing pending);
# k: number of steps taken (the step starts at t = k * dt, so times are not accumulated)
(S_Y, S_V, S_CMD_A, S_ACT_A, S_DUE_A, S_CMD_B, S_ACT_B, S_DUE_B, S_K) = range(9)
N_STATE = 9

# the travel profile of the solenoid model: half the travel time at constant acceleration from
# rest, the other half at the velocity reached (the datasheet-based actuator of Simscape:
# rest, quadratic and linear motion); a full travel from rest then takes exactly the travel time
ACCEL = 8.0 / 3.0     # acceleration [travel / T^2] for a unit travel in time T
V_MAX = 4.0 / 3.0     # velocity [travel / T]


def valve_array(params: Params) -> np.ndarray:
    """Parameter vector of the compiled spool step for ``params.valve``."""
    v = params.valve
    if v.model not in MODELS:
        raise ParamError(f'valve.model: expected one of {", ".join(map(repr, MODELS))}, '
                         f'got {v.model!r}')
    prm = np.zeros(N_PARAM)
    prm[P_MODEL] = float(MODELS.index(v.model))
    prm[P_TAU] = v.time_constant
    prm[P_DEAD_ON] = v.dead_time_on
    prm[P_TRAVEL_ON] = v.travel_time_on
    prm[P_DEAD_OFF] = v.dead_time_off
    prm[P_TRAVEL_OFF] = v.travel_time_off
    prm[P_OMEGA] = 2.0 * math.pi * v.natural_frequency
    prm[P_ZETA] = v.damping
    prm[P_RATE] = v.rate_limit
    return prm


@njit(cache=True)
def _first_hit(y, v, acc, tau, b):
    """Smallest t in (0, tau] with y + v t + acc t^2 / 2 = b, moving onto b; else -1."""
    d = y - b
    if d == 0.0:
        return -1.0
    if acc == 0.0:
        if v == 0.0:
            return -1.0
        t = -d / v
        return t if 0.0 < t <= tau else -1.0
    disc = v * v - 2.0 * acc * d
    if disc < 0.0:
        return -1.0
    s = math.sqrt(disc)
    # roots of acc/2 t^2 + v t + d = 0 in the cancellation-free form
    q = -0.5 * (v + s) if v >= 0.0 else -0.5 * (v - s)
    best = -1.0
    for t in (q / (0.5 * acc), d / q if q != 0.0 else -1.0):
        if 0.0 < t <= tau and (best < 0.0 or t < best):
            best = t
    return best


@njit(cache=True)
def _travel(s, target, acc_max, v_max, h):
    """Move the solenoid spool over h [s] towards target (-1, 0, +1), exactly.

    The spool accelerates with acc_max towards the velocity v_max * sign(target - y), then
    keeps it; it stops dead on reaching the target (end stop or centring spring) or an end
    stop. A reversal mid-travel decelerates through zero velocity: y and v stay continuous.
    """
    y = s[S_Y]
    v = s[S_V]
    left = h
    for _ in range(16):
        if left <= 0.0:
            break
        if y == target:
            v = 0.0
            break
        direction = 1.0 if target > y else -1.0
        v_goal = direction * v_max
        if v == v_goal:
            acc = 0.0
            phase = left
        else:
            acc = acc_max if v_goal > v else -acc_max
            phase = min(left, (v_goal - v) / acc)
        hit = -1.0
        stop = 0.0
        for b in (target, -1.0, 1.0):
            t = _first_hit(y, v, acc, phase, b)
            if t >= 0.0 and (hit < 0.0 or t < hit):
                hit = t
                stop = b
        if hit >= 0.0:
            y = stop
            v = 0.0
            left -= hit
            if stop == target:
                break
            continue
        y = y + v * phase + 0.5 * acc * phase * phase
        v = v_goal if acc != 0.0 and phase < left else v + acc * phase
        y = min(max(y, -1.0), 1.0)
        left -= phase
    s[S_Y] = y
    s[S_V] = v


@njit(cache=True)
def _solenoid_target(s):
    a = s[S_ACT_A] != 0.0
    b = s[S_ACT_B] != 0.0
    if a and not b:
        return 1.0
    if b and not a:
        return -1.0
    return 0.0


@njit(cache=True)
def _command_coil(s, i_cmd, i_act, i_due, on, t0, prm):
    if s[i_cmd] == on:
        return
    s[i_cmd] = on
    if s[i_act] == on:
        s[i_due] = -1.0        # the command returned before the dead time ran out
    else:
        s[i_due] = t0 + (prm[P_DEAD_ON] if on != 0.0 else prm[P_DEAD_OFF])


@njit(cache=True)
def _solenoid_step(s, u, prm, dt):
    t0 = s[S_K] * dt
    t1 = (s[S_K] + 1.0) * dt
    on_a = 1.0 if u >= SOLENOID_THRESHOLD else 0.0
    on_b = 1.0 if u <= -SOLENOID_THRESHOLD else 0.0
    _command_coil(s, S_CMD_A, S_ACT_A, S_DUE_A, on_a, t0, prm)
    _command_coil(s, S_CMD_B, S_ACT_B, S_DUE_B, on_b, t0, prm)
    t = t0
    for _ in range(8):
        # coils whose dead time has run out act from now on
        for i_cmd, i_act, i_due in ((S_CMD_A, S_ACT_A, S_DUE_A), (S_CMD_B, S_ACT_B, S_DUE_B)):
            if s[i_due] >= 0.0 and s[i_due] <= t:
                s[i_act] = s[i_cmd]
                s[i_due] = -1.0
        t_next = t1
        for i_due in (S_DUE_A, S_DUE_B):
            if s[i_due] >= 0.0 and s[i_due] < t_next:
                t_next = s[i_due]
        target = _solenoid_target(s)
        if target == 0.0:
            travel = prm[P_TRAVEL_OFF]
        else:
            travel = prm[P_TRAVEL_ON]
        h = t_next - t
        if h > 0.0:
            if travel <= 0.0:
                s[S_Y] = target
                s[S_V] = 0.0
            else:
                _travel(s, target, ACCEL / (travel * travel), V_MAX / travel, h)
        t = t_next
        if t >= t1:
            break


@njit(cache=True)
def _second_order(s, u, omega, zeta, h):
    """Exact solution over h of y'' + 2 zeta omega y' + omega^2 y = omega^2 u (u constant)."""
    e0 = s[S_Y] - u
    v0 = s[S_V]
    if abs(zeta - 1.0) < 1e-6:
        k = math.exp(-omega * h)
        c = v0 + omega * e0
        e = k * (e0 + c * h)
        v = k * (v0 - omega * c * h)
    elif zeta < 1.0:
        sigma = zeta * omega
        wd = omega * math.sqrt(1.0 - zeta * zeta)
        k = math.exp(-sigma * h)
        co = math.cos(wd * h)
        si = math.sin(wd * h)
        e = k * (e0 * co + (v0 + sigma * e0) / wd * si)
        v = k * (v0 * co - (omega * omega * e0 + sigma * v0) / wd * si)
    else:
        root = omega * math.sqrt(zeta * zeta - 1.0)
        r1 = -zeta * omega + root
        r2 = -zeta * omega - root
        c1 = (v0 - r2 * e0) / (r1 - r2)
        c2 = e0 - c1
        k1 = math.exp(r1 * h)
        k2 = math.exp(r2 * h)
        e = c1 * k1 + c2 * k2
        v = r1 * c1 * k1 + r2 * c2 * k2
    s[S_Y] = u + e
    s[S_V] = v


@njit(cache=True)
def _proportional_step(s, u, prm, dt):
    omega = prm[P_OMEGA]
    zeta = prm[P_ZETA]
    rate = prm[P_RATE]
    n = max(1, int(math.ceil(20.0 * omega * dt)))
    h = dt / n
    for _ in range(n):
        v = s[S_V]
        if rate > 0.0 and abs(v) >= rate:
            acc = omega * omega * (u - s[S_Y]) - 2.0 * zeta * omega * v
            if acc * v > 0.0:
                # saturated: the spool moves at the rate limit as long as it is driven on
                s[S_Y] += v * h
                if (s[S_Y] - u) * v > 0.0:
                    s[S_Y] = u
                    s[S_V] = 0.0
            else:
                _second_order(s, u, omega, zeta, h)
        else:
            _second_order(s, u, omega, zeta, h)
        if rate > 0.0 and abs(s[S_V]) > rate:
            s[S_V] = rate if s[S_V] > 0.0 else -rate
        if s[S_Y] > 1.0:
            s[S_Y] = 1.0
            s[S_V] = 0.0 if s[S_V] > 0.0 else s[S_V]
        elif s[S_Y] < -1.0:
            s[S_Y] = -1.0
            s[S_V] = 0.0 if s[S_V] < 0.0 else s[S_V]


@njit(cache=True)
def _step(s, u, prm, dt):
    """Advance spool state s in place over dt [s] with command u held; return (y0, y1)."""
    u = min(max(u, -1.0), 1.0)
    model = int(prm[P_MODEL])
    y0 = s[S_Y]
    if model == IDEAL or (model == LAG and prm[P_TAU] <= 0.0):
        s[S_Y] = u
        s[S_V] = 0.0
        s[S_K] += 1.0
        return u, u
    if model == LAG:
        tau = prm[P_TAU]
        y1 = u + (y0 - u) * math.exp(-dt / tau)
        s[S_Y] = y1
        s[S_V] = (u - y1) / tau
    elif model == SOLENOID:
        _solenoid_step(s, u, prm, dt)
    else:
        _proportional_step(s, u, prm, dt)
    s[S_K] += 1.0
    return y0, s[S_Y]


@njit(cache=True)
def _trajectory(s, commands, prm, dt, y_start, y_end):
    for k in range(commands.shape[0]):
        a, b = _step(s, commands[k], prm, dt)
        y_start[k] = a
        y_end[k] = b


def flow_coefficient(q_nominal: float, dp_nominal: float, edges: int = 1) -> float:
    """Flow coefficient c_v of one control edge at full opening [m^3/(s*sqrt(Pa))].

    From a datasheet's nominal flow ``q_nominal`` [m^3/s] at the nominal pressure drop
    ``dp_nominal`` [Pa], with the orifice law Q = c_v y sqrt(dp) of each edge (paper eq. 1).
    ``edges`` says over how many equal edges in series the datasheet's drop is taken:
    1 when it is quoted per control edge (the Delta-p/Q curve of one flow path such as P->A,
    or a proportional valve's "Delta-p per control edge"), 2 when it is the total drop over
    P->A and B->T with A and B connected, as the paper's eq. 4, c_v = Q_N / sqrt(dp_N / 2)
    (x_v,max = 1 here: y is already the fraction of the full opening).
    """
    if not (q_nominal > 0.0 and math.isfinite(q_nominal)):
        raise ParamError(f'q_nominal: expected a flow > 0 m^3/s, got {q_nominal!r}')
    if not (dp_nominal > 0.0 and math.isfinite(dp_nominal)):
        raise ParamError(f'dp_nominal: expected a pressure drop > 0 Pa, got {dp_nominal!r}')
    if edges not in (1, 2):
        raise ParamError(f'edges: expected 1 (drop per control edge) or 2 (P->A->B->T total), '
                         f'got {edges!r}')
    return q_nominal / math.sqrt(dp_nominal / edges)


def _rest_state(s):
    """Closed (y = 0), at rest, both solenoids off, nothing pending, t = 0."""
    s[:] = 0.0
    s[S_DUE_A] = -1.0
    s[S_DUE_B] = -1.0


def _check_dt(dt):
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not (
            math.isfinite(dt) and 0.0 < dt <= 1.0):
        raise ValueError(f'dt: expected 0 < dt <= 1 s, got {dt!r}')
    return float(dt)


class SpoolModel:
    """Spool position y in -1..1 (fraction of full opening; +1: P->A and B->T open), driven by
    the valve command history; flow forces ignored (independent of the hydraulics).

    Parameters
    ----------
    params : Params
        ``valve.model`` and the parameters of that model are used.
    dt : float
        Step [s]; each :meth:`step` holds its command over exactly dt.
    """

    def __init__(self, params: Params, dt: float):
        self.dt = _check_dt(dt)
        self.params = params
        self._prm = valve_array(params)
        self._s = np.zeros(N_STATE)
        self.reset()

    def reset(self) -> None:
        """Closed (y = 0), at rest, solenoids off, t = 0."""
        _rest_state(self._s)
        self.t = 0.0
        self._k = 0

    @property
    def position(self) -> float:
        """Spool position y [-] now (end of the last step)."""
        return float(self._s[S_Y])

    def step(self, u: float) -> tuple:
        """Hold command u [-] (clamped to -1..1) over [t, t + dt); return (y_start, y_end).

        y_start is the spool position right after t (for the ideal valve the new command),
        y_end the position at t + dt. A non-finite u raises ValueError, the state unchanged.
        """
        u = float(u)
        if not math.isfinite(u):
            raise ValueError(f'u: expected a finite valve command in -1..1, got {u!r}')
        y0, y1 = _step(self._s, u, self._prm, self.dt)
        self._k += 1
        self.t = self._k * self.dt
        return y0, y1


def spool_trajectory(params: Params, commands, dt: float):
    """Spool positions (y_start, y_end) [-] for a command series, one command per step of dt.

    Identical to stepping a fresh :class:`SpoolModel` over ``commands`` (float64 array).
    """
    dt = _check_dt(dt)
    commands = np.ascontiguousarray(commands, dtype=np.float64)
    if commands.ndim != 1:
        raise ValueError(f'commands: expected a 1-d array, got shape {commands.shape}')
    if not np.all(np.isfinite(commands)):
        raise ValueError('commands: expected finite valve commands in -1..1, got NaN or inf')
    prm = valve_array(params)
    s = np.empty(N_STATE)
    _rest_state(s)
    y_start = np.empty(commands.shape[0])
    y_end = np.empty(commands.shape[0])
    _trajectory(s, commands, prm, dt, y_start, y_end)
    return y_start, y_end
