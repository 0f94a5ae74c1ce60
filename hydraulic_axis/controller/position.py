# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The position loop of the axis without ROS: control law, trajectory interpolation, metrics.

:class:`PositionLaw` is the control law of ``position_controller_node`` and of the offline
closed loop (:func:`closed_loop`, used by ``bench/bench_servo.py``), so that both compute the
same valve commands from the same states. :class:`Trajectory` interpolates a joint trajectory
as ros2_control's JointTrajectoryController does with its default ``splines`` method: linear
between points that give positions only, cubic when they give velocities, quintic when they
give velocities and accelerations.
"""

import bisect
import math
from typing import NamedTuple, Optional, Sequence

import numpy as np

VALVE_TYPES = ('proportional', 'switching')
VALVE_TYPE_CHOICES = ('auto',) + VALVE_TYPES


class Gains(NamedTuple):
    """Parameters of :class:`PositionLaw` (the node's parameters of the same names).

    kp : float
        position loop gain: desired velocity per position error [1/s]
    ki : float
        integral gain: valve opening per (position error * time), 0 = off [1/(m*s)]
    integral_limit : float
        largest valve opening the integral term may contribute (anti-windup) [-]
    velocity_feedforward : float
        fraction of the reference velocity fed forward [-]
    area_compensation : bool
        scale the opening per direction by the full-opening velocity of that direction
        (asymmetric cylinder); False: one gain, that of extension
    deadband : float
        valve overlap to jump over, as a fraction of the command range [-]
    deadband_ramp : float
        command below which the deadband jump is ramped in linearly (no chatter at zero) [-]
    max_command : float
        largest valve command magnitude sent [-]
    valve_type : str
        'proportional': continuous command -1..1; 'switching': -1, 0 or +1 (4/3 solenoid);
        'auto': from the model's ``valve.model`` (:func:`gains_for_valve`)
    switch_on : float
        switching valve: open when the predicted position error exceeds this [m]
    switch_off : float
        switching valve: close when the predicted position error falls below this [m]
    stop_lead : float
        switching valve: the error is predicted this far ahead at the present velocity
        (the valve's closing time); negative: from the model's valve [s]
    """

    kp: float = 25.0
    ki: float = 0.0
    integral_limit: float = 0.1
    velocity_feedforward: float = 1.0
    area_compensation: bool = True
    deadband: float = 0.0
    deadband_ramp: float = 0.005
    max_command: float = 1.0
    valve_type: str = 'auto'
    switch_on: float = 0.002
    switch_off: float = 0.0005
    stop_lead: float = -1.0


def gains_for_valve(gains: Gains, params) -> Gains:
    """``gains`` with ``valve_type`` 'auto' and a negative ``stop_lead`` resolved from the
    model's valve: a ``solenoid`` valve is switched (-1/0/+1) with the error predicted over its
    closing time (``dead_time_off + travel_time_off / 2``), any other is proportional; a
    ``lag`` valve's closing time is its time constant."""
    v = params.valve
    model = getattr(v, 'model', 'lag' if v.time_constant > 0.0 else 'ideal')
    valve_type = gains.valve_type
    if valve_type == 'auto':
        valve_type = 'switching' if model == 'solenoid' else 'proportional'
    stop_lead = gains.stop_lead
    if stop_lead < 0.0:
        stop_lead = v.dead_time_off + v.travel_time_off / 2 if model == 'solenoid' else \
            v.time_constant if model == 'lag' else 0.0
    return gains._replace(valve_type=valve_type, stop_lead=stop_lead)


def full_opening_velocities(params) -> tuple:
    """Steady piston speeds at full valve opening ``(v_extend, v_retract)`` [m/s].

    From the orifice law on the two active edges (P->A with B->T extending, P->B with A->T
    retracting), the chamber force balance with ``load.force`` and no friction, and the
    supply pressure (the relief pressure in pump mode); they set the valve opening per desired
    velocity in each direction (the small-signal gain, which the pump does not limit).
    """
    a_p = params.cylinder.piston_area
    alpha = params.cylinder.area_ratio
    p_s = params.supply.pressure if params.supply.mode == 'constant' else \
        params.supply.relief_pressure
    f = params.load.force
    v = params.valve
    ext = (p_s - f / a_p) / (a_p ** 2 * (1.0 / v.cv_pa ** 2 + alpha ** 3 / v.cv_bt ** 2))
    ret = (p_s + f / (alpha * a_p)) / (a_p ** 2 * (alpha ** 2 / v.cv_pb ** 2
                                                   + 1.0 / (alpha * v.cv_at ** 2)))
    return math.sqrt(max(ext, 0.0)), math.sqrt(max(ret, 0.0))


def max_velocities(params) -> tuple:
    """Largest steady piston speeds ``(v_extend, v_retract)`` [m/s]: the full-opening speeds,
    limited in pump mode by the pump delivery into chamber A (extending) or B (retracting)."""
    v_ext, v_ret = full_opening_velocities(params)
    if params.supply.mode == 'pump':
        a_p = params.cylinder.piston_area
        q = params.supply.pump_displacement * params.supply.pump_speed
        v_ext = min(v_ext, q / a_p)
        v_ret = min(v_ret, q / (params.cylinder.area_ratio * a_p))
    return v_ext, v_ret


class LawOutput(NamedTuple):
    u: float          # valve command [-]
    saturated: bool   # the unsaturated command exceeded max_command


class PositionLaw:
    """P position control with velocity feed-forward for a valve-driven asymmetric cylinder.

    ``v_d = velocity_feedforward * v_ref + kp * e`` (e = x_ref - x [m]) is turned into a
    valve opening by the full-opening speed of its direction, plus an optional integral
    term (conditional integration, clamped to ``integral_limit``), plus the jump over the
    valve's overlap (``deadband``), saturated to ``max_command``. A switching valve is
    opened fully towards the target while the error predicted ``stop_lead`` ahead exceeds
    ``switch_on`` and closed when it is below ``switch_off`` (hysteresis).
    """

    def __init__(self, gains: Gains, v_extend: float, v_retract: float):
        if gains.valve_type not in VALVE_TYPES or gains.stop_lead < 0.0:
            raise ValueError(f'valve_type: expected one of {", ".join(VALVE_TYPES)} and '
                             f'stop_lead >= 0 (resolve auto values with gains_for_valve), got '
                             f'{gains.valve_type!r}, {gains.stop_lead!r}')
        if not (v_extend > 0.0 and v_retract > 0.0):
            raise ValueError('full-opening velocities must be > 0 m/s')
        self.gains = gains
        self.v_extend = float(v_extend)
        self.v_retract = float(v_retract) if gains.area_compensation else float(v_extend)
        self.reset()

    def reset(self) -> None:
        self.integral = 0.0
        self._open = 0

    def update(self, x: float, v: float, x_ref: float, v_ref: float, dt: float) -> LawOutput:
        """Valve command for state (x [m], v [m/s]) and reference (x_ref [m], v_ref [m/s]).

        ``dt`` [s] is the time since the previous update (for the integral term).
        """
        g = self.gains
        e = x_ref - x
        if g.valve_type == 'switching':
            predicted = e - v * g.stop_lead
            if self._open == 0:
                if abs(predicted) > g.switch_on:
                    self._open = 1 if predicted > 0 else -1
            elif predicted * self._open < g.switch_off:
                self._open = 0
            return LawOutput(float(self._open) * g.max_command, False)
        v_d = g.velocity_feedforward * v_ref + g.kp * e
        u = v_d / (self.v_extend if v_d >= 0.0 else self.v_retract)
        if g.ki > 0.0:
            trial = u + self.integral
            pushing_out = abs(trial) >= g.max_command and trial * e > 0.0
            if not pushing_out:
                self.integral += g.ki * e * dt
                lim = g.integral_limit
                self.integral = lim if self.integral > lim else \
                    -lim if self.integral < -lim else self.integral
            u += self.integral
        if g.deadband > 0.0 and u != 0.0:
            ramp = min(abs(u) / g.deadband_ramp, 1.0) if g.deadband_ramp > 0.0 else 1.0
            u += math.copysign(g.deadband * ramp, u)
        saturated = abs(u) > g.max_command
        if saturated:
            u = math.copysign(g.max_command, u)
        return LawOutput(u, saturated)


# --- trajectories ------------------------------------------------------------------------

class TrajectoryPoint(NamedTuple):
    """One point of a single-joint trajectory; velocity/acceleration None when not given."""

    time: float                 # time from the trajectory's start [s]
    position: float             # [m]
    velocity: Optional[float] = None        # [m/s]
    acceleration: Optional[float] = None    # [m/s^2]


def _spline(p0, v0, a0, p1, v1, a1, duration, tau, degree):
    """Position, velocity, acceleration at ``tau`` in [0, duration] of one segment."""
    if duration <= 0.0:
        return p1, v1 or 0.0, a1 or 0.0
    if degree == 1:
        vel = (p1 - p0) / duration
        return p0 + vel * tau, vel, 0.0
    T = duration
    if degree == 3:
        c2 = (3.0 * (p1 - p0) - (2.0 * v0 + v1) * T) / T ** 2
        c3 = (2.0 * (p0 - p1) + (v0 + v1) * T) / T ** 3
        return (p0 + v0 * tau + c2 * tau ** 2 + c3 * tau ** 3,
                v0 + 2.0 * c2 * tau + 3.0 * c3 * tau ** 2, 2.0 * c2 + 6.0 * c3 * tau)
    h = p1 - p0
    c3 = (20.0 * h - (8.0 * v1 + 12.0 * v0) * T - (3.0 * a0 - a1) * T ** 2) / (2.0 * T ** 3)
    c4 = (-30.0 * h + (14.0 * v1 + 16.0 * v0) * T + (3.0 * a0 - 2.0 * a1) * T ** 2) / \
        (2.0 * T ** 4)
    c5 = (12.0 * h - 6.0 * (v1 + v0) * T + (a1 - a0) * T ** 2) / (2.0 * T ** 5)
    c2 = a0 / 2.0
    return (p0 + v0 * tau + c2 * tau ** 2 + c3 * tau ** 3 + c4 * tau ** 4 + c5 * tau ** 5,
            v0 + 2 * c2 * tau + 3 * c3 * tau ** 2 + 4 * c4 * tau ** 3 + 5 * c5 * tau ** 4,
            2 * c2 + 6 * c3 * tau + 12 * c4 * tau ** 2 + 20 * c5 * tau ** 3)


class Trajectory:
    """A single-joint trajectory starting at ``start`` [s] from a given state.

    Before ``start`` it holds ``initial`` (position [m], velocity [m/s], acceleration
    [m/s^2]); from ``start`` to the first point and between points it interpolates with the
    degree the end point's fields allow (1, 3 or 5); after the last point it holds that
    point's position at rest. Points must have strictly increasing times >= 0.
    """

    def __init__(self, start: float, initial: Sequence[float],
                 points: Sequence[TrajectoryPoint]):
        if not points:
            raise ValueError('a trajectory needs at least one point')
        times = [p.time for p in points]
        if times[0] < 0.0 or any(b <= a for a, b in zip(times, times[1:])):
            raise ValueError('time_from_start must be >= 0 and strictly increasing')
        self.start = float(start)
        p0, v0, a0 = (float(x) for x in initial)
        self._points = [TrajectoryPoint(0.0, p0, v0, a0)] + list(points)
        self._times = [0.0] + times
        self.end = self.start + times[-1]

    def sample(self, t: float) -> tuple:
        """``(position [m], velocity [m/s], acceleration [m/s^2])`` at time ``t`` [s]."""
        tau = t - self.start
        first = self._points[0]
        if tau <= 0.0:
            return first.position, 0.0, 0.0
        last = self._points[-1]
        if tau >= self._times[-1]:
            return last.position, 0.0, 0.0
        i = bisect.bisect_right(self._times, tau) - 1
        a, b = self._points[i], self._points[i + 1]
        degree = 5 if b.acceleration is not None and b.velocity is not None else \
            3 if b.velocity is not None else 1
        return _spline(a.position, a.velocity or 0.0, a.acceleration or 0.0, b.position,
                       b.velocity or 0.0, b.acceleration or 0.0, b.time - a.time,
                       tau - a.time, degree)


class Hold:
    """A constant reference (position [m]) with a velocity feed-forward that lapses.

    ``velocity`` [m/s] is fed forward until ``velocity_until`` [s] (a command's velocity is
    valid around its arrival, not forever after the commands stop).
    """

    def __init__(self, position: float, velocity: float = 0.0, velocity_until: float = -math.inf):
        self.position = float(position)
        self.velocity = float(velocity)
        self.velocity_until = velocity_until

    def sample(self, t: float) -> tuple:
        return self.position, (self.velocity if t < self.velocity_until else 0.0), 0.0


# --- offline closed loop and metrics -------------------------------------------------------

class LoopTrace(NamedTuple):
    """Closed-loop run: time [s], reference [m], position [m], velocity [m/s], command [-]."""

    t: np.ndarray
    x_ref: np.ndarray
    x: np.ndarray
    v: np.ndarray
    u: np.ndarray


def closed_loop(params, law: PositionLaw, reference, duration: float, dt: float = 1e-3,
                delay_steps: int = 1) -> LoopTrace:
    """Run the plant model under ``law`` following ``reference.sample(t)`` for ``duration``.

    The command applied over [t_k, t_k + dt) is computed from the state published
    ``delay_steps`` steps earlier (1: the controller node's lockstep under the simulated
    clock, which answers /clock t_k from the joint state stamped t_k - dt).
    """
    from hydraulic_axis.model import Plant

    plant = Plant(params, dt)
    n = int(round(duration / dt))
    t = np.arange(n + 1) * dt
    x = np.empty(n + 1)
    v = np.empty(n + 1)
    u = np.zeros(n + 1)
    x_ref = np.empty(n + 1)
    s = plant.sample()
    x[0], v[0] = s.x, s.v
    law.reset()
    for k in range(n + 1):
        x_ref[k] = reference.sample(t[k])[0]
        if k == n:
            break
        j = max(k - delay_steps, 0)
        r = reference.sample(t[k])
        u[k] = law.update(x[j], v[j], r[0], r[1], dt).u
        s = plant.step(u[k])
        x[k + 1], v[k + 1] = s.x, s.v
    return LoopTrace(t, x_ref, x, v, u)


class StepMetrics(NamedTuple):
    rise_time: float          # 10 % to 90 % of the step [s] (nan if never reached)
    overshoot: float          # largest excursion past the target, fraction of the step [-]
    steady_state_error: float  # |target - mean position| over the last ``window`` [m]
    settling_time: float      # last time outside the +-band around the target, from the step [s]


def step_metrics(t, x, t_step: float, x0: float, target: float, window: float = 0.2,
                 band: float = 0.002) -> StepMetrics:
    """Metrics of a step from ``x0`` to ``target`` [m] commanded at ``t_step`` [s]."""
    t = np.asarray(t)
    x = np.asarray(x)
    after = t >= t_step
    h = target - x0
    if h == 0.0:
        raise ValueError('step height is zero')
    frac = (x[after] - x0) / h
    ta = t[after]

    def crossing(level):
        idx = np.nonzero(frac >= level)[0]
        return ta[idx[0]] if idx.size else math.nan

    rise = crossing(0.9) - crossing(0.1)
    overshoot = max(float(np.max(frac)) - 1.0, 0.0)
    tail = t >= t[-1] - window
    sse = abs(target - float(np.mean(x[tail])))
    outside = np.nonzero(np.abs(x[after] - target) > band)[0]
    settling = (ta[outside[-1]] - t_step) if outside.size else 0.0
    return StepMetrics(float(rise), overshoot, sse, float(settling))


def tracking_rms(x_ref, x) -> float:
    """RMS of the tracking error x_ref - x [m]."""
    e = np.asarray(x_ref) - np.asarray(x)
    return float(np.sqrt(np.mean(e ** 2)))
