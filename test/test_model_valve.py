# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Spool models of hydraulic_axis.model.valve against their exact (analytic) trajectories."""

import math

import numpy as np
import pytest

from hydraulic_axis.model import ParamError, Params
from hydraulic_axis.model.valve import spool_trajectory, SpoolModel

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

DT = 1e-3


def lag(tau):
    return Params.from_flat({'valve.model': 'lag', 'valve.time_constant': tau})


def step_through(params, commands, dt=DT):
    model = SpoolModel(params, dt)
    pairs = np.array([model.step(u) for u in commands])
    return pairs[:, 0], pairs[:, 1], model


def square_wave(n=400):
    t = np.arange(n) * DT
    u = np.where(t < 0.1, 0.0, 1.0)
    u = np.where(t >= 0.25, -1.0, u)
    return np.where(t >= 0.33, 0.37, u)


def test_ideal_valve_jumps_exactly_at_the_step_boundary():
    params = Params()
    assert params.valve.model == 'ideal'
    u = square_wave()
    y0, y1, model = step_through(params, u)
    assert np.array_equal(y0, u) and np.array_equal(y1, u)
    assert model.position == u[-1]
    y0, y1 = spool_trajectory(params, np.array([0.0, 2.0, -5.0]), DT)
    assert list(y0) == [0.0, 1.0, -1.0] and list(y1) == [0.0, 1.0, -1.0]


@pytest.mark.parametrize('tau', [2e-3, 0.02])
def test_lag_is_the_exact_exponential(tau):
    u = np.zeros(300)
    u[10:] = 1.0
    y0, y1, _ = step_through(lag(tau), u)
    t_end = (np.arange(300) + 1) * DT
    exact = np.where(t_end > 10 * DT, 1.0 - np.exp(-(t_end - 10 * DT) / tau), 0.0)
    assert np.max(np.abs(y1 - exact)) < 1e-14
    assert np.array_equal(y0[1:], y1[:-1])
    # time to 63.2 % of the step is tau (exactly, on the analytic curve)
    k = int(round(tau / DT))
    assert y1[9 + k] == pytest.approx(1.0 - math.exp(-1.0), abs=1e-14)


def test_lag_with_zero_time_constant_is_ideal():
    u = square_wave()
    y0, y1, _ = step_through(lag(0.0), u)
    assert np.array_equal(y0, u) and np.array_equal(y1, u)


@pytest.mark.parametrize('params', [Params(), lag(0.013)])
def test_trajectory_equals_stepping_the_model(params):
    u = square_wave()
    y0, y1, _ = step_through(params, u)
    t0, t1 = spool_trajectory(params, u, DT)
    assert np.array_equal(y0, t0) and np.array_equal(y1, t1)


def test_reset_closes_the_spool():
    model = SpoolModel(lag(0.01), DT)
    for _ in range(50):
        model.step(1.0)
    assert model.position > 0.99 and model.t == pytest.approx(0.05)
    model.reset()
    assert model.position == 0.0 and model.t == 0.0
    assert model.step(0.0) == (0.0, 0.0)


def test_bad_input_is_rejected_clearly():
    model = SpoolModel(lag(0.01), DT)
    with pytest.raises(ValueError, match='u: expected a finite'):
        model.step(math.nan)
    assert model.position == 0.0
    with pytest.raises(ValueError, match='dt'):
        SpoolModel(Params(), 0.0)
    with pytest.raises(ValueError, match='commands'):
        spool_trajectory(Params(), np.array([0.0, math.inf]), DT)
    with pytest.raises(ParamError, match="valve.time_constant: used only with valve.model 'lag'"):
        Params.from_flat({'valve.time_constant': 0.01})
    with pytest.raises(ParamError, match='valve.model'):
        Params.from_flat({'valve.model': 'servo'})
    with pytest.raises(ParamError, match='valve.time_constant'):
        lag(-0.01)


# --- solenoid valve -------------------------------------------------------------------------

def solenoid(**times):
    flat = {'valve.model': 'solenoid', 'valve.dead_time_on': 0.0125,
            'valve.travel_time_on': 0.020, 'valve.dead_time_off': 0.0043,
            'valve.travel_time_off': 0.0137}
    flat.update({f'valve.{k}': v for k, v in times.items()})
    return Params.from_flat(flat)


def profile(t, start, travel):
    """Analytic travel from rest over a unit distance: half the time at constant acceleration,
    half at constant velocity (the datasheet actuator profile of valve.py)."""
    s = np.clip((np.asarray(t) - start) / travel, 0.0, 1.0)
    return np.where(s < 0.5, 4.0 / 3.0 * s ** 2, 1.0 / 3.0 + 4.0 / 3.0 * (s - 0.5))


def test_solenoid_opening_and_closing_follow_dead_and_travel_times_exactly():
    params = solenoid()
    v = params.valve
    u = np.zeros(200)
    u[10:100] = 1.0                    # energised at t = 10 ms, de-energised at t = 100 ms
    y0, y1 = spool_trajectory(params, u, DT)
    t_end = (np.arange(200) + 1) * DT
    t_on, t_off = 0.010, 0.100
    expected = np.where(t_end <= t_off + v.dead_time_off,
                        profile(t_end, t_on + v.dead_time_on, v.travel_time_on),
                        1.0 - profile(t_end, t_off + v.dead_time_off, v.travel_time_off))
    assert np.max(np.abs(y1 - expected)) < 1e-12
    # nothing moves before the dead time is over; the spool is fully open exactly at
    # dead time + travel time after the command (first 1 ms sample at or after it)
    start = t_on + v.dead_time_on
    assert np.all(y1[t_end <= start + 1e-12] == 0.0)
    assert np.all(y1[t_end < start + v.travel_time_on - 1e-9] < 1.0)
    assert np.all(y1[(t_end >= start + v.travel_time_on - 1e-12) & (t_end <= t_off)] == 1.0)
    back = t_off + v.dead_time_off
    assert np.all(y1[(t_end >= start + v.travel_time_on) & (t_end <= back + 1e-12)] == 1.0)
    assert np.all(y1[t_end >= back + v.travel_time_off - 1e-12] == 0.0)
    # y_start of a step is y_end of the one before (no jump at step boundaries)
    assert y0[0] == 0.0 and np.array_equal(y0[1:], y1[:-1])


def test_solenoid_b_side_mirrors_a_side():
    params = solenoid()
    u = np.zeros(150)
    u[5:80] = 1.0
    ya = spool_trajectory(params, u, DT)[1]
    yb = spool_trajectory(params, -u, DT)[1]
    assert np.array_equal(ya, -yb)


def test_solenoid_dead_time_zero_and_travel_zero():
    params = solenoid(dead_time_on=0.0, travel_time_on=0.0, dead_time_off=0.0,
                      travel_time_off=0.0)
    u = np.zeros(20)
    u[3:8] = 1.0
    u[8:12] = -1.0
    y0, y1 = spool_trajectory(params, u, DT)
    assert np.array_equal(y1, u)


def test_solenoid_command_reversal_during_travel_is_continuous():
    params = solenoid()
    v = params.valve
    u = np.zeros(200)
    u[10:30] = 1.0                     # reversed to -1 mid-travel (spool about half open)
    u[30:120] = -1.0
    y0, y1 = spool_trajectory(params, u, DT)
    assert np.array_equal(y0[1:], y1[:-1])
    assert np.all(np.abs(y1) <= 1.0)
    v_max = 4.0 / 3.0 / min(v.travel_time_on, v.travel_time_off)
    steps = np.diff(np.concatenate(([0.0], y1)))
    assert np.max(np.abs(steps)) <= v_max * DT * (1 + 1e-12)
    # it reached about half the opening, turned round without a jump, then opened fully to -1
    k_turn = int(np.argmax(y1))
    assert 0.2 < y1[k_turn] < 0.8 and k_turn > 30
    # the spool keeps moving (accelerating the other way) in every step after the turn
    assert np.all(np.diff(y1[k_turn + 1:k_turn + 10]) < 0.0)
    assert y1[119] == -1.0
    assert y1[-1] == 0.0


def test_solenoid_pulse_shorter_than_the_dead_time_does_not_move_the_spool():
    params = solenoid()
    u = np.zeros(100)
    u[10:20] = 1.0                     # 10 ms < 12.5 ms dead time
    y0, y1 = spool_trajectory(params, u, DT)
    assert np.all(y1 == 0.0)


@pytest.mark.parametrize('level, expected_end', [(0.3, 0.0), (-0.49, 0.0), (0.5, 1.0),
                                                 (0.7, 1.0), (-0.8, -1.0)])
def test_solenoid_intermediate_commands_switch_at_half(level, expected_end):
    u = np.zeros(100)
    u[5:] = level
    y1 = spool_trajectory(solenoid(), u, DT)[1]
    assert y1[-1] == expected_end
    full = spool_trajectory(solenoid(), np.sign(u) * (np.abs(u) >= 0.5), DT)[1]
    assert np.array_equal(y1, full)


def test_solenoid_direct_reversal_centres_while_both_forces_act():
    # +1 -> -1 directly: solenoid a releases 30 ms later, b pulls after 5 ms: in between both
    # forces act, cancel, and the springs move the spool back towards the centre
    params = solenoid(dead_time_on=0.005, dead_time_off=0.030)
    u = np.zeros(300)
    u[0:100] = 1.0
    u[100:] = -1.0
    y1 = spool_trajectory(params, u, DT)[1]
    assert y1[104] == 1.0                                  # nothing within 5 ms
    assert 0.0 <= y1[129] < 1.0                            # springs act from 105 ms on
    assert y1[-1] == -1.0


# --- proportional valve ---------------------------------------------------------------------

def proportional(f_n=40.0, zeta=0.5, rate=0.0):
    return Params.from_flat({'valve.model': 'proportional', 'valve.natural_frequency': f_n,
                             'valve.damping': zeta, 'valve.rate_limit': rate})


def second_order_step(t, amplitude, omega, zeta):
    t = np.asarray(t, dtype=float)
    if zeta < 1.0:
        wd = omega * math.sqrt(1.0 - zeta ** 2)
        return amplitude * (1.0 - np.exp(-zeta * omega * t) * (
            np.cos(wd * t) + zeta / math.sqrt(1.0 - zeta ** 2) * np.sin(wd * t)))
    if zeta == 1.0:
        return amplitude * (1.0 - np.exp(-omega * t) * (1.0 + omega * t))
    r = omega * math.sqrt(zeta ** 2 - 1.0)
    r1, r2 = -zeta * omega + r, -zeta * omega - r
    return amplitude * (1.0 + (r2 * np.exp(r1 * t) - r1 * np.exp(r2 * t)) / (r1 - r2))


@pytest.mark.parametrize('zeta', [0.3, 0.7, 1.0, 2.0])
def test_proportional_step_response_is_the_analytic_second_order_response(zeta):
    dt = 1e-4
    n = 1000
    u = np.full(n, 0.6)
    y0, y1 = spool_trajectory(proportional(40.0, zeta), u, dt)
    t_end = (np.arange(n) + 1) * dt
    omega = 2 * math.pi * 40.0
    assert np.max(np.abs(y1 - second_order_step(t_end, 0.6, omega, zeta))) < 1e-10


def test_proportional_rise_time_and_overshoot():
    zeta, f_n, dt = 0.5, 40.0, 1e-4
    omega = 2 * math.pi * f_n
    u = np.full(2000, 0.5)
    y1 = spool_trajectory(proportional(f_n, zeta), u, dt)[1]
    t_end = (np.arange(2000) + 1) * dt
    # overshoot exp(-pi zeta / sqrt(1 - zeta^2)) = 16.3 % at the peak time pi / omega_d
    overshoot = y1.max() / 0.5 - 1.0
    assert overshoot == pytest.approx(math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2)),
                                      abs=1e-4)
    t_peak = math.pi / (omega * math.sqrt(1 - zeta ** 2))
    assert abs(t_end[np.argmax(y1)] - t_peak) <= dt
    # 10-90 % rise time from the samples against the analytic curve on a fine grid
    fine = np.linspace(0.0, 0.05, 500001)
    ref = second_order_step(fine, 0.5, omega, zeta)
    rise_ref = fine[np.argmax(ref >= 0.45)] - fine[np.argmax(ref >= 0.05)]
    rise = t_end[np.argmax(y1 >= 0.45)] - t_end[np.argmax(y1 >= 0.05)]
    assert abs(rise - rise_ref) <= 2 * dt


def test_proportional_rate_limit_bounds_the_spool_speed():
    rate = 25.0                               # full opening in 40 ms at most
    u = np.zeros(300)
    u[10:] = 1.0
    u[120:] = -1.0                            # 2 full openings: 80 ms at the limit
    y1 = spool_trajectory(proportional(80.0, 0.7, rate), u, DT)[1]
    steps = np.diff(np.concatenate(([0.0], y1)))
    assert np.max(np.abs(steps)) <= rate * DT * (1 + 1e-9)
    assert np.max(np.abs(steps)) >= 0.99 * rate * DT           # the limit is reached
    assert y1[110] == pytest.approx(1.0, abs=1e-3)
    assert y1[-1] == pytest.approx(-1.0, abs=1e-3)
    assert np.all(np.abs(y1) <= 1.0)


def test_proportional_follows_a_slow_ramp_and_stays_within_the_end_stops():
    t = np.arange(2000) * DT
    u = np.clip(np.sin(2 * math.pi * 1.0 * t) * 1.5, -1.0, 1.0)
    y1 = spool_trajectory(proportional(60.0, 0.3), u, DT)[1]
    assert np.all(np.abs(y1) <= 1.0)
    assert np.max(np.abs(y1[100:] - u[100:])) < 0.1


@pytest.mark.parametrize('params', [Params(), lag(0.004), solenoid(), proportional(),
                                    proportional(30.0, 0.4, 20.0)])
def test_every_model_trajectory_equals_stepping_the_model(params):
    rng = np.random.default_rng(7)
    levels = np.array([-1.0, -0.6, -0.2, 0.0, 0.3, 0.55, 1.0])
    u = np.repeat(levels[rng.integers(0, len(levels), 40)], rng.integers(1, 30, 40))
    y0, y1, model = step_through(params, u)
    t0, t1 = spool_trajectory(params, u, DT)
    assert np.array_equal(y0, t0) and np.array_equal(y1, t1)
    model.reset()
    r0, r1, _ = step_through(params, u)
    assert np.array_equal(r1, t1)


@pytest.mark.parametrize('name, value', [
    ('valve.dead_time_on', -0.001), ('valve.travel_time_off', 2.0),
    ('valve.natural_frequency', 0.0), ('valve.damping', 0.0), ('valve.rate_limit', -1.0),
    ('valve.model', 'servo')])
def test_bad_valve_parameters_raise_param_error_naming_them(name, value):
    with pytest.raises(ParamError) as info:
        Params.from_flat({'valve.model': 'solenoid', name: value})
    assert name in str(info.value) and repr(value) in str(info.value)


def test_flow_coefficient_per_edge_and_per_path():
    from hydraulic_axis.model.valve import flow_coefficient
    q = 20.0 / 60000.0
    assert flow_coefficient(q, 5e5) == pytest.approx(q / math.sqrt(5e5), rel=1e-15)
    # paper eq. 4: the drop P->A->B->T is shared by two equal edges in series
    assert flow_coefficient(q, 10e5, edges=2) == pytest.approx(flow_coefficient(q, 5e5))
    for bad in [dict(q_nominal=0.0, dp_nominal=1e5), dict(q_nominal=q, dp_nominal=-1.0),
                dict(q_nominal=q, dp_nominal=1e5, edges=3)]:
        with pytest.raises(ParamError):
            flow_coefficient(**bad)


def test_plant_flows_start_when_the_solenoid_spool_passes_the_overlap():
    from hydraulic_axis.model import load_preset, simulate
    params = load_preset('lab_rig')
    v = params.valve
    trace = simulate(params, lambda t: 1.0 if t >= 0.1 else 0.0, 0.16)
    # the spool reaches the overlap at t_on + dead time + s * travel, 4/3 s^2 = overlap
    t_open = 0.1 + v.dead_time_on + math.sqrt(0.75 * v.overlap_pa) * v.travel_time_on
    assert np.all(trace.q_a[trace.t < t_open - 1e-9] == 0.0)
    assert np.all(trace.spool[trace.t <= 0.1 + v.dead_time_on + 1e-9] == 0.0)
    assert np.all(trace.q_a[trace.t > t_open + 1e-3] > 0.0)
    assert trace.spool[-1] == 1.0
