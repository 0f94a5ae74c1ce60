# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The transducer + data-logger model of the comparison path (hydraulic_axis/compare/sensor.py)."""

import math

import numpy as np
import pytest

from hydraulic_axis.compare import compare, sense
from hydraulic_axis.compare.features import extract
from hydraulic_axis.compare.loaders import from_model, Recording
from hydraulic_axis.compare.measurements import load_measurement
from hydraulic_axis.compare.sensor import LN9, SensorModel
from hydraulic_axis.errors import UserError
from hydraulic_axis.model import load_preset, simulate
from hydraulic_axis.model.valve_program import ValveProgram

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

BAR = 1e5


def _ramp_response(t, tau, t_ramp):
    """First-order response to u = t / t_ramp for t <= t_ramp, then 1 (analytic)."""
    rising = t - tau * (1.0 - np.exp(-t / tau))
    at_end = t_ramp - tau * (1.0 - math.exp(-t_ramp / tau))
    held = t_ramp + (at_end - t_ramp) * np.exp(-(t - t_ramp) / tau)
    return np.where(t <= t_ramp, rising, held) / t_ramp


@pytest.mark.parametrize('uniform', [True, False])
def test_first_order_is_exact_on_a_ramp(uniform):
    sensor = SensorModel('first_order', rise_time=1.5e-3)
    tau = 1.5e-3 / LN9
    if uniform:
        t = np.arange(0, 201) * 1e-4
    else:
        t = np.sort(np.concatenate([np.arange(0, 41) * 5e-4, [2e-3 + 1.3e-5, 7.7e-3]]))
    t_ramp = 2e-3
    u = np.clip(t / t_ramp, 0.0, 1.0)
    np.testing.assert_allclose(sensor.filter(t, u), _ramp_response(t, tau, t_ramp),
                               rtol=0, atol=1e-9)


@pytest.mark.slow
def test_first_order_rise_time_and_second_order_overshoot():
    t = np.arange(0, 20001) * 1e-6           # a 1 us ramp: a step for both filters
    u = np.clip(t / 1e-6, 0.0, 1.0)
    y = SensorModel('first_order', rise_time=1.5e-3).filter(t, u)
    rise = np.interp(0.9, y, t) - np.interp(0.1, y, t)
    assert rise == pytest.approx(1.5e-3, abs=2e-6)
    y2 = SensorModel('second_order', natural_frequency=500.0, damping=0.5).filter(t, u)
    overshoot = y2.max() - 1.0
    assert overshoot == pytest.approx(math.exp(-math.pi * 0.5 / math.sqrt(0.75)), abs=2e-3)
    assert y2[-1] == pytest.approx(1.0, abs=1e-3)


@pytest.mark.parametrize('model', ['first_order', 'second_order'])
def test_filter_does_not_depend_on_subdividing_straight_segments(model):
    """The trace's own piecewise-linear reading: linear upsampling changes nothing."""
    sensor = SensorModel(model, rise_time=1.0e-3, natural_frequency=800.0, damping=0.6)
    rng = np.random.default_rng(1)
    coarse_t = np.arange(0, 301) * 1e-3
    coarse_u = np.cumsum(rng.normal(size=coarse_t.size)) * 1e5
    fine_t = np.arange(0, 3001) * 1e-4
    fine_u = np.interp(fine_t, coarse_t, coarse_u)
    coarse = sensor.filter(coarse_t, coarse_u)
    fine = sensor.filter(fine_t, fine_u)[::10]
    np.testing.assert_allclose(fine, coarse, rtol=0, atol=1e-6 * np.abs(coarse_u).max())
    # the general (non-uniform) path gives the same as the uniform one
    jitter_t = coarse_t.copy()
    jitter_t[1::2] += 1e-12
    np.testing.assert_allclose(sensor.filter(jitter_t, coarse_u), coarse, rtol=0,
                               atol=1e-6 * np.abs(coarse_u).max())


@pytest.fixture(scope='module')
def paper_traces():
    params = load_preset('paper_simulation')
    program = ValveProgram()
    return {dt: from_model(simulate(params, program, 3.0, dt=dt)) for dt in (1e-3, 1e-4)}


def test_logger_is_anchored_on_the_applied_edge(paper_traces):
    trace = paper_traces[1e-4]
    sensor = SensorModel(sample_rate=1000.0)
    t_open = extract(trace).events.t_open
    logged = sensor.apply(trace, t_edge=t_open)
    assert logged.sample_rate == pytest.approx(1000.0)
    assert np.min(np.abs(logged.t - t_open)) == 0.0
    assert extract(logged).events.t_open == t_open
    # shifting where the record starts does not move the logger's instants off the edge
    cut = Recording(trace.t[37:], {k: v[37:] for k, v in trace.signals.items()}, 'cut')
    again = sensor.apply(cut, t_edge=t_open)
    common = np.intersect1d(again.t, logged.t)
    assert common.size > 2500
    np.testing.assert_allclose(again['p_a'][np.isin(again.t, common)][-2000:],
                               logged['p_a'][np.isin(logged.t, common)][-2000:], rtol=1e-9)


def test_valve_end_sensors_read_the_valve_port_pressures(paper_traces):
    full = paper_traces[1e-3]
    trace = Recording(full.t, {k: v for k, v in full.signals.items()
                               if k not in ('p_a_valve', 'p_b_valve')}, 'chambers only')
    sensor = SensorModel(location='valve', model='none', sample_rate=0.0)
    fallback = sensor.apply(trace)
    assert any('no valve-port pressures' in note for note in fallback.notes)
    np.testing.assert_array_equal(fallback['p_a'], trace['p_a'])
    signals = dict(trace.signals, p_a_valve=trace['p_a'] + 3 * BAR,
                   p_b_valve=trace['p_b'] - 1 * BAR)
    ported = sensor.apply(Recording(trace.t, signals, 'ported'))
    np.testing.assert_allclose(ported['p_a'], trace['p_a'] + 3 * BAR)
    np.testing.assert_allclose(ported['p_b'], trace['p_b'] - 1 * BAR)
    assert not ported.has('p_a_valve')
    cylinder = SensorModel(location='cylinder', model='none', sample_rate=0.0)
    np.testing.assert_array_equal(cylinder.apply(Recording(trace.t, signals, 'c'))['p_a'],
                                  trace['p_a'])


FEATURE_TOLERANCE = {'p_a_peak_bar': 0.3, 'p_b_peak_bar': 0.3, 'p_a_motion_bar': 0.3,
                     'p_b_motion_bar': 0.3, 'p_a_end_bar': 0.3, 'p_b_end_bar': 0.3,
                     'flow_a_lpm': 0.05, 'flow_b_lpm': 0.05, 'velocity_mps': 1e-3,
                     'end_stop_time_s': 1e-3}


def _sensed_features(params, dt, in_model=True):
    measurement = load_measurement()
    if in_model:
        params = measurement.sensor.in_model(params)
    trace = from_model(simulate(params, ValveProgram(), 3.0, dt=dt))
    return extract(sense(trace, measurement)).values


def _with_lag(params, tau):
    from hydraulic_axis.model import Params
    if not tau:
        return params
    return Params.from_flat({'valve.time_constant': tau, 'valve.model': 'lag'}, base=params)


@pytest.mark.parametrize('preset,tau', [
    ('paper_simulation', 0.0), ('paper_simulation', 0.002), ('paper_simulation', 0.02),
    ('paper_simulation+pump', 0.0), ('lab_rig', 0.0)])
def test_features_do_not_depend_on_the_plant_output_rate(preset, tau):
    """Issue 8 item 3: with the transducer in the model, 1 ms and 0.1 ms outputs agree."""
    name, _, mode = preset.partition('+')
    params = _with_lag(load_preset(name), tau)
    if mode:
        params = params.replace(supply__mode=mode)
    coarse, fine = _sensed_features(params, 1e-3), _sensed_features(params, 1e-4)
    for name, tol in FEATURE_TOLERANCE.items():
        assert abs(coarse[name] - fine[name]) <= tol, (name, coarse[name], fine[name])


def test_post_filter_of_1ms_samples_misses_the_peak():
    """Why the transducer is in the model: filtering 1 ms samples afterwards loses the
    ~625 Hz ringing of the ideal valve's opening (p_A peak low by more than 0.3 bar)."""
    params = load_preset('paper_simulation')
    coarse = _sensed_features(params, 1e-3, in_model=False)
    fine = _sensed_features(params, 1e-4, in_model=True)
    assert fine['p_a_peak_bar'] - coarse['p_a_peak_bar'] > 0.3


def test_compare_applies_the_measurement_file_sensor(tmp_path, paper_traces):
    trace = paper_traces[1e-4]
    text = load_measurement().path
    with open(text) as f:
        yaml_text = f.read()
    assert '  model: first_order\n' in yaml_text
    ideal = tmp_path / 'ideal.yaml'
    ideal.write_text(yaml_text.replace('  model: first_order\n', '  model: none\n')
                     .replace('  sample_rate_hz: 1000.0\n', '  sample_rate_hz: 0\n'))
    raw = compare(trace, load_measurement(ideal)).to_dict()['features']['p_a_peak_bar']
    sensed = compare(trace).to_dict()
    assert raw['simulated'] == pytest.approx(16.1, abs=0.1)
    assert sensed['features']['p_a_peak_bar']['simulated'] < raw['simulated'] - 5
    assert sensed['sensor']['rise_time_s'] == 1.5e-3
    assert any('sensor model' in note for note in sensed['notes'])


@pytest.mark.parametrize('section,message', [
    ({'model': 'third_order'}, 'sensor.model: expected one of'),
    ({'location': 'tank'}, 'sensor.location: expected one of'),
    ({'rise_time_s': -1.0}, 'sensor.rise_time_s: expected a finite number >= 0'),
    ({'rise_time_s': 0.0}, 'sensor.rise_time_s: must be > 0'),
    ({'sample_rate': 10.0}, 'sensor.sample_rate: unknown key'),
    ({'model': 'second_order', 'damping': 0.0}, 'must be > 0 for a second-order'),
])
def test_bad_sensor_section(section, message):
    with pytest.raises(UserError, match=message):
        SensorModel.from_dict(section)
