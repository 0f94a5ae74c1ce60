# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Feature extraction on traces whose answer is known: analytic shapes and the model itself,
at several sample rates and time offsets."""

import math

import numpy as np
import pytest

from hydraulic_axis.compare.features import extract, FEATURES
from hydraulic_axis.compare.loaders import from_model, Recording
from hydraulic_axis.errors import UserError

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

BAR = 1e5
LPM = 1e-3 / 60
TAU_END = 0.95          # end stop, after the opening edge [s]
ON_TIME = 1.0
V0 = 0.2 / (TAU_END - 0.005)


def analytic(tau):
    """An extension stroke with known features; tau = time since the opening edge [s]."""
    on = tau >= 0
    moving = (tau >= 0) & (tau < TAU_END)
    rise_a = np.where(on, 1 - np.exp(-np.clip(tau, 0, None) / 0.002), 0.0)
    after = np.clip(tau - TAU_END, 0, None)
    end = tau >= TAU_END
    peak_a = 6.0 * np.exp(-0.5 * ((tau - 0.020) / 0.008) ** 2)
    peak_b = 3.0 * np.exp(-0.5 * ((tau - 0.015) / 0.008) ** 2)
    p_a = (4.0 * rise_a + np.where(on, peak_a, 0.0)
           + np.where(end, 206.0 * (1 - np.exp(-after / 0.003)), 0.0)) * BAR
    p_b = (6.5 * rise_a * np.where(end, np.exp(-after / 0.002), 1.0)
           + np.where(on, peak_b, 0.0)) * BAR
    x = np.clip(V0 * (tau - 0.005), 0.0, 0.2)
    v = np.where((tau >= 0.005) & (x < 0.2), V0, 0.0)
    valve = np.where(on & (tau < ON_TIME), 1.0, 0.0)
    return {'valve': valve, 'x': x, 'v': v, 'p_a': p_a, 'p_b': p_b,
            'q_a': np.where(moving, 15.9 * LPM, 0.0), 'q_b': np.where(moving, 9.9 * LPM, 0.0)}


def expected_analytic():
    dense = np.linspace(0.0, 0.2, 400001)
    shape = analytic(dense)
    return {
        'p_a_peak_bar': shape['p_a'].max() / BAR, 'p_b_peak_bar': shape['p_b'].max() / BAR,
        'p_a_motion_bar': 4.0, 'p_b_motion_bar': 6.5,
        'p_a_end_bar': 4.0 + 206.0, 'p_b_end_bar': 0.0,
        'flow_a_lpm': 15.9, 'flow_b_lpm': 9.9, 'velocity_mps': V0,
        'end_stop_time_s': 1.0 + TAU_END,
    }


# tolerance per feature: the answer is exact up to sampling (peaks, edges) and the 0.2 mm
# position threshold of the end-stop detector (1 ms at 0.2 m/s)
def tolerances(rate):
    period = 1.0 / rate
    return {
        'p_a_peak_bar': 0.02, 'p_b_peak_bar': 0.02, 'p_a_motion_bar': 1e-3,
        'p_b_motion_bar': 1e-3, 'p_a_end_bar': 0.05, 'p_b_end_bar': 0.01,
        'flow_a_lpm': 1e-9, 'flow_b_lpm': 1e-9, 'velocity_mps': 1e-9,
        'end_stop_time_s': period + 1.1e-3,
    }


def sampled(rate, t_open, start=0.0, duration=3.0, drop=()):
    t = start + np.arange(int(round(duration * rate)) + 1) / rate
    signals = analytic(t - t_open)
    for name in drop:
        signals.pop(name)
    return Recording(t=t, signals=signals, source=f'analytic {rate} Hz').check()


@pytest.mark.parametrize('rate', [200.0, 1000.0, 5000.0])
@pytest.mark.parametrize('t_open,start', [(1.0, 0.0), (1.3337, 0.0), (12346.789, 12345.5)])
def test_analytic_stroke(rate, t_open, start):
    features = extract(sampled(rate, t_open, start))
    expected = expected_analytic()
    tol = tolerances(rate)
    for name in FEATURES:
        assert features.values[name] == pytest.approx(expected[name], abs=tol[name]), name
    assert features.events.t_open == pytest.approx(t_open, abs=1.0 / rate + 1e-9)
    assert features.events.edge_method == 'valve'
    assert features.events.end_method == 'position'


@pytest.mark.parametrize('rate', [200.0, 1000.0, 5000.0])
def test_analytic_pressures_only(rate):
    """A logger trace: no command, no position, no flow -> edge and end stop from p_A."""
    trace = sampled(rate, 1.2345, drop=('valve', 'x', 'v', 'q_a', 'q_b'))
    features = extract(trace)
    assert features.events.edge_method == 'pressure'
    assert features.events.end_method == 'pressure'
    # p_A crosses 2 bar (initial level + 2 bar) about 1.4 ms after the true edge
    lag = -0.002 * math.log(1 - 2.0 / 4.0 - 0.0)
    assert features.events.t_open == pytest.approx(1.2345 + lag, abs=1e-3 + 0.5 / rate)
    expected = expected_analytic()
    for name in ('p_a_peak_bar', 'p_b_peak_bar', 'p_a_motion_bar', 'p_b_motion_bar',
                 'p_a_end_bar', 'p_b_end_bar'):
        assert features.values[name] == pytest.approx(expected[name], abs=0.05), name
    for name in ('flow_a_lpm', 'flow_b_lpm', 'velocity_mps'):
        assert math.isnan(features.values[name])
    # end stop from the pressure: 10 % of the 206 bar rise, 0.3 ms after the stop, seen from
    # an edge that is itself ~1.4 ms late
    assert features.values['end_stop_time_s'] == pytest.approx(1.0 + TAU_END - lag, abs=2e-3)


def test_velocity_from_position_without_velocity_signal():
    features = extract(sampled(1000.0, 1.0, drop=('v',)))
    assert features.values['velocity_mps'] == pytest.approx(V0, rel=1e-9)


def test_no_end_stop_leaves_end_features_absent():
    trace = sampled(1000.0, 1.0)
    # the valve closes before the stop: cut the command at 0.5 s after opening
    trace.signals['valve'] = np.where((trace.t >= 1.0) & (trace.t < 1.5), 1.0, 0.0)
    features = extract(trace)
    assert math.isnan(features.events.t_end)
    assert math.isnan(features.values['p_a_end_bar'])
    assert math.isnan(features.values['end_stop_time_s'])
    assert features.values['p_a_motion_bar'] == pytest.approx(4.0, abs=1e-3)


def test_no_edge_is_a_user_error():
    t = np.arange(3000) * 1e-3
    trace = Recording(t=t, signals={'p_a': np.zeros_like(t), 'p_b': np.zeros_like(t)},
                      source='flat.csv')
    with pytest.raises(UserError, match='flat.csv: no valve-opening edge found'):
        extract(trace)
    trace.signals['valve'] = np.ones_like(t)
    with pytest.raises(UserError, match='already open at the first sample'):
        extract(trace)


# ---- the model: answers from its own arrays (end-stop flag, steady flows, pressures) ----

@pytest.fixture(scope='module')
def model_runs():
    from hydraulic_axis.model import load_preset, simulate
    from hydraulic_axis.model.valve_program import ValveProgram
    params = load_preset('paper_simulation')
    program = ValveProgram(start_delay=1.0, on_time=1.0)
    return {dt: simulate(params, program, 3.0, dt=dt) for dt in (1e-3, 2e-4, 5e-5)}


def model_answer(run):
    t = run.t
    i_open = int(np.flatnonzero(run.u > 0.5)[0])
    i_end = int(np.flatnonzero(run.end_stop == 1)[0])
    mid = (t > t[i_open] + 0.4) & (t < t[i_open] + 0.8)
    early = (t >= t[i_open]) & (t < t[i_open] + 0.2)
    after = (t > t[i_end] + 0.03) & (t < 2.0)
    return {
        't_open': t[i_open], 't_end': t[i_end],
        'p_a_peak_bar': run.p_a[early].max() / BAR, 'p_b_peak_bar': run.p_b[early].max() / BAR,
        'p_a_motion_bar': np.mean(run.p_a[mid]) / BAR,
        'p_b_motion_bar': np.mean(run.p_b[mid]) / BAR,
        'p_a_end_bar': np.mean(run.p_a[after]) / BAR, 'p_b_end_bar': np.mean(run.p_b[after]) / BAR,
        'flow_a_lpm': np.mean(run.q_a[mid]) / LPM, 'flow_b_lpm': np.mean(run.q_b[mid]) / LPM,
        'velocity_mps': np.mean(run.v[mid]),
    }


def decimate(trace, step, offset):
    t = trace.t[::step] + offset
    return Recording(t=t, signals={k: v[::step] for k, v in trace.signals.items()},
                     source=f'{trace.source} every {step}')


@pytest.mark.parametrize('dt,step', [(1e-3, 1), (1e-3, 5), (2e-4, 1)])
@pytest.mark.parametrize('offset', [0.0, 7.25, -0.4321])
def test_model_trace(model_runs, dt, step, offset):
    run = model_runs[dt]
    answer = model_answer(run)
    trace = decimate(from_model(run), step, offset)
    rate = 1.0 / (dt * step)
    features = extract(trace)
    ev = features.events
    assert ev.t_open - offset == pytest.approx(answer['t_open'], abs=1e-9)
    assert ev.t_end - offset == pytest.approx(answer['t_end'], abs=1.0 / rate + 1.5e-3)
    assert features.values['end_stop_time_s'] == pytest.approx(
        answer['t_end'] - answer['t_open'] + 1.0, abs=1.0 / rate + 1.5e-3)
    for name in ('p_a_motion_bar', 'p_b_motion_bar', 'flow_a_lpm', 'flow_b_lpm',
                 'velocity_mps'):
        assert features.values[name] == pytest.approx(answer[name], rel=2e-3), name
    for name in ('p_a_end_bar', 'p_b_end_bar'):
        assert features.values[name] == pytest.approx(answer[name], abs=0.5), name
    # The breakaway peak is a spike of about a millisecond (the A-side column ringing): its
    # true height is that of the 20 kHz run. 5 kHz resolves it (the parabola refines the
    # largest sample); at 1 kHz and 200 Hz it is undersampled, and the feature is the largest
    # sample, refined, never more than the true peak.
    truth = model_answer(model_runs[5e-5])
    k = (trace.t >= ev.t_open) & (trace.t <= ev.window('peak')[1])
    for name, channel in (('p_a_peak_bar', 'p_a'), ('p_b_peak_bar', 'p_b')):
        value = features.values[name]
        assert value >= trace[channel][k].max() / BAR - 1e-9, name
        assert value <= truth[name] + 0.3, name
        if rate >= 5000:
            assert value == pytest.approx(truth[name], abs=0.3), name


def test_model_rates_agree(model_runs):
    """The same physics simulated at 1 kHz and 5 kHz gives the same steady features."""
    coarse = extract(from_model(model_runs[1e-3])).values
    fine = extract(from_model(model_runs[2e-4])).values
    for name in ('p_a_motion_bar', 'p_b_motion_bar', 'flow_a_lpm', 'flow_b_lpm', 'velocity_mps',
                 'p_a_end_bar', 'p_b_end_bar'):
        assert fine[name] == pytest.approx(coarse[name], rel=5e-3, abs=0.05), name
    assert fine['end_stop_time_s'] == pytest.approx(coarse['end_stop_time_s'], abs=2e-3)
