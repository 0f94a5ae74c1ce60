# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The position loop without ROS: control law, trajectory interpolation, closed loop, metrics."""

import math

import numpy as np
import pytest

from hydraulic_axis.controller.position import (closed_loop, full_opening_velocities, Gains,
                                                gains_for_valve, Hold, PositionLaw, step_metrics,
                                                tracking_rms, Trajectory, TrajectoryPoint)
from hydraulic_axis.model import load_preset, simulate

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat


def P(**kwargs):
    return Gains(valve_type='proportional', stop_lead=0.0, **kwargs)


def test_full_opening_velocities_match_the_model_at_full_opening():
    params = load_preset().replace(**{'friction.viscous': 0.0, 'friction.coulomb': 0.0,
                                      'friction.stribeck': 0.0})
    v_ext, v_ret = full_opening_velocities(params)
    out = simulate(params, lambda t: 1.0 if t < 0.3 else -1.0, 0.6)
    np.testing.assert_allclose(out.v[200], v_ext, rtol=0.01)
    np.testing.assert_allclose(-out.v[500], v_ret, rtol=0.01)
    # the paper's operating point: 0.212 m/s extending at full opening
    assert v_ext == pytest.approx(0.213, abs=0.002)


def test_gain_per_direction_and_saturation():
    law = PositionLaw(P(kp=10.0), 0.2, 0.3)
    assert law.update(0.0, 0.0, 0.01, 0.0, 1e-3).u == pytest.approx(0.1 / 0.2)
    assert law.update(0.0, 0.0, -0.01, 0.0, 1e-3).u == pytest.approx(-0.1 / 0.3)
    out = law.update(0.0, 0.0, 1.0, 0.0, 1e-3)
    assert out.u == 1.0 and out.saturated
    same = PositionLaw(P(kp=10.0, area_compensation=False), 0.2, 0.3)
    assert same.update(0.0, 0.0, -0.01, 0.0, 1e-3).u == pytest.approx(-0.5)
    ff = PositionLaw(P(kp=0.0, velocity_feedforward=1.0), 0.2, 0.3)
    assert ff.update(0.0, 0.0, 0.0, 0.1, 1e-3).u == pytest.approx(0.5)


def test_deadband_jump_is_ramped_in_and_zero_stays_zero():
    law = PositionLaw(P(kp=1.0, deadband=0.1, deadband_ramp=0.01), 1.0, 1.0)
    assert law.update(0.0, 0.0, 0.0, 0.0, 1e-3).u == 0.0
    assert law.update(0.0, 0.0, 0.005, 0.0, 1e-3).u == pytest.approx(0.005 + 0.05)
    assert law.update(0.0, 0.0, -0.2, 0.0, 1e-3).u == pytest.approx(-0.3)


def test_integral_is_limited_and_does_not_wind_up_in_saturation():
    law = PositionLaw(P(kp=1.0, ki=100.0, integral_limit=0.05), 1.0, 1.0)
    for _ in range(1000):
        law.update(0.0, 0.0, 0.001, 0.0, 1e-3)
    assert law.integral == pytest.approx(0.05)
    law.reset()
    for _ in range(1000):                        # saturated towards the error: no integration
        assert law.update(0.0, 0.0, 5.0, 0.0, 1e-3).saturated
    assert law.integral == 0.0


def test_switching_valve_has_three_levels_with_hysteresis():
    law = PositionLaw(Gains(valve_type='switching', switch_on=0.002, switch_off=0.0005,
                            stop_lead=0.01), 0.2, 0.3)
    assert law.update(0.0, 0.0, 0.001, 0.0, 1e-3).u == 0.0
    assert law.update(0.0, 0.0, 0.003, 0.0, 1e-3).u == 1.0
    assert law.update(0.0, 0.0, 0.001, 0.0, 1e-3).u == 1.0      # still above switch_off
    assert law.update(0.0, 0.1, 0.001, 0.0, 1e-3).u == 0.0      # predicted past the target
    assert law.update(0.0, 0.0, -0.01, 0.0, 1e-3).u == -1.0
    with pytest.raises(ValueError, match='valve_type'):
        PositionLaw(Gains(valve_type='servo', stop_lead=0.0), 0.2, 0.3)
    with pytest.raises(ValueError, match='gains_for_valve'):
        PositionLaw(Gains(), 0.2, 0.3)


def test_auto_gains_follow_the_preset_valve():
    params = load_preset()
    ideal = gains_for_valve(Gains(), params)
    assert (ideal.valve_type, ideal.stop_lead) == ('proportional', 0.0)
    solenoid = gains_for_valve(Gains(), params.replace(**{'valve.model': 'solenoid'}))
    v = params.valve
    assert solenoid.valve_type == 'switching'
    assert solenoid.stop_lead == pytest.approx(v.dead_time_off + v.travel_time_off / 2)
    kept = gains_for_valve(Gains(valve_type='proportional', stop_lead=0.02),
                           params.replace(**{'valve.model': 'solenoid'}))
    assert (kept.valve_type, kept.stop_lead) == ('proportional', 0.02)


@pytest.mark.parametrize('velocity,acceleration,degree', [
    (None, None, 1), (0.05, None, 3), (0.05, 0.2, 5)])
def test_segments_meet_their_boundary_conditions(velocity, acceleration, degree):
    traj = Trajectory(1.0, (0.02, 0.01, 0.1), [
        TrajectoryPoint(0.5, 0.1, velocity, acceleration), TrajectoryPoint(1.5, 0.05)])
    assert traj.sample(0.5) == (0.02, 0.0, 0.0)               # before the start: held
    p, v, a = traj.sample(1.5 - 1e-9)              # end of the first segment
    assert p == pytest.approx(0.1)
    if degree >= 3:
        assert v == pytest.approx(0.05, abs=1e-6)
        p0, v0, _ = traj.sample(1.0 + 1e-9)
        assert (p0, v0) == (pytest.approx(0.02), pytest.approx(0.01, abs=1e-6))
    if degree == 5:
        assert a == pytest.approx(0.2, abs=1e-5)
        assert traj.sample(1.0 + 1e-9)[2] == pytest.approx(0.1, abs=1e-5)
    # velocity is the derivative of position inside a segment
    h = 1e-6
    for t in (1.1, 1.3, 1.45):
        d = (traj.sample(t + h)[0] - traj.sample(t - h)[0]) / (2 * h)
        assert d == pytest.approx(traj.sample(t)[1], rel=1e-4, abs=1e-7)
    assert traj.sample(2.0)[0] == pytest.approx(0.075)        # last segment: linear
    assert traj.sample(10.0) == (0.05, 0.0, 0.0)              # after the end: held at rest


def test_trajectory_rejects_bad_times():
    with pytest.raises(ValueError):
        Trajectory(0.0, (0, 0, 0), [TrajectoryPoint(1.0, 0.1), TrajectoryPoint(1.0, 0.2)])
    with pytest.raises(ValueError):
        Trajectory(0.0, (0, 0, 0), [])


def test_hold_feeds_the_velocity_forward_only_until_it_lapses():
    hold = Hold(0.1, 0.05, velocity_until=2.0)
    assert hold.sample(1.0) == (0.1, 0.05, 0.0)
    assert hold.sample(2.0) == (0.1, 0.0, 0.0)


def test_closed_loop_step_reaches_the_target_for_both_valve_types():
    params = load_preset()
    v_ext, v_ret = full_opening_velocities(params)
    for model in ('ideal', 'solenoid', 'proportional'):
        p = params.replace(**{'valve.model': model})
        gains = gains_for_valve(Gains(), p)
        trace = closed_loop(p, PositionLaw(gains, v_ext, v_ret), Hold(0.1), 1.5)
        m = step_metrics(trace.t, trace.x, 0.0, 0.0, 0.1)
        assert m.steady_state_error < 0.002
        assert m.overshoot < 0.02
        # saturated most of the way: 10 % -> 90 % at about full speed
        assert m.rise_time == pytest.approx(0.08 / v_ext, rel=0.1)


def test_step_metrics_of_a_known_response():
    t = np.arange(0, 2.0, 1e-3)
    x = np.where(t < 0.5, 0.0, 0.1 * (1 - np.exp(-(t - 0.5) / 0.1)))
    m = step_metrics(t, x, 0.5, 0.0, 0.1)
    assert m.rise_time == pytest.approx(0.1 * math.log(9), abs=2e-3)
    assert m.overshoot == 0.0
    assert m.steady_state_error < 1e-5
    assert m.settling_time == pytest.approx(0.1 * math.log(50), abs=2e-3)
    assert tracking_rms([1.0, 1.0], [1.0, 0.0]) == pytest.approx(math.sqrt(0.5))
