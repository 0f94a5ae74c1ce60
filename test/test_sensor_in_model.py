# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The pressure transducers integrated in the model (sensor.*): exact whatever the output step."""

import subprocess

import numpy as np
import pytest

from hydraulic_axis.compare import compare, sense
from hydraulic_axis.compare.features import extract
from hydraulic_axis.compare.loaders import from_model, load_trace
from hydraulic_axis.compare.measurements import load_measurement
from hydraulic_axis.compare.sensor import SensorModel
from hydraulic_axis.model import kernel as k
from hydraulic_axis.model import load_preset, ParamError, Params, Plant, simulate
from hydraulic_axis.model.valve_program import ValveProgram
from hydraulic_axis.ros.processes import executable

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

BAR = 1e5


def _first_order(base=None, **extra):
    flat = {'sensor.model': 'first_order', 'sensor.rise_time': 1.5e-3}
    flat.update(extra)
    return Params.from_flat(flat, base=base or load_preset('paper_simulation'))


def test_defaults_and_presets_without_a_transducer_read_the_location_pressures():
    params = load_preset('paper_simulation')
    assert params.sensor.model == 'none' and Params().sensor.model == 'none'
    tr = simulate(params, ValveProgram(), 1.2)
    np.testing.assert_array_equal(tr.p_a_sensor, tr.p_a)
    np.testing.assert_array_equal(tr.p_b_sensor, tr.p_b)
    lab = Params.from_flat({'sensor.model': 'none', 'sensor.location': 'valve'},
                           base=load_preset('lab_rig'))
    tr = simulate(lab, ValveProgram(), 1.1)
    np.testing.assert_array_equal(tr.p_a_sensor, tr.p_a_valve)
    assert load_preset('lab_rig').sensor.model == 'first_order'


@pytest.mark.parametrize('flat, message', [
    ({'sensor.model': 'third_order'}, 'sensor.model: expected one of'),
    ({'sensor.location': 'tank'}, 'sensor.location: expected one of'),
    ({'sensor.rise_time': 0.0}, 'sensor.rise_time: expected 1e-06 <= value'),
    ({'sensor.damping': -1.0}, 'sensor.damping: expected'),
])
def test_bad_sensor_parameters(flat, message):
    with pytest.raises(ParamError, match=message):
        Params.from_flat(flat)


@pytest.mark.parametrize('sensor', [
    SensorModel('first_order', rise_time=1.5e-3, sample_rate=0.0),
    SensorModel('first_order', rise_time=0.2e-3, sample_rate=0.0),
    SensorModel('second_order', natural_frequency=1000.0, damping=0.7, sample_rate=0.0),
    SensorModel('second_order', natural_frequency=3000.0, damping=0.2, sample_rate=0.0)])
def test_in_model_reading_is_the_exact_filter_of_the_continuous_pressure(sensor):
    """The kernel's reading (1 ms outputs) against compare/sensor.py's exact filter of the
    chamber pressure sampled every 10 us (the ringing resolved): the same transducer.

    The kernel takes the pressure linear over each RK4 substep (38 us here); on the ~625 Hz
    ringing that costs up to (omega h)^2 / 8 of its amplitude, 0.014 bar for the 0.2 ms
    transducer, less for slower ones: 0.02 bar is that bound with a margin."""
    params = sensor.in_model(load_preset('paper_simulation'))
    coarse = simulate(params, ValveProgram(), 1.1, dt=1e-3)
    fine = simulate(params, ValveProgram(), 1.1, dt=1e-5)
    for pressure in ('p_a', 'p_b'):
        filtered = sensor.filter(fine.t, getattr(fine, pressure))[::100]
        reading = getattr(coarse, pressure + '_sensor')
        assert np.max(np.abs(reading - filtered)) < 0.02 * BAR, pressure
        assert np.max(np.abs(getattr(fine, pressure + '_sensor')[::100] - reading)) < 0.02 * BAR
    # and the transducer does filter: the 16 bar spike of the ideal opening reads far lower
    assert coarse.p_a_sensor.max() < fine.p_a.max() - 2 * BAR


def test_same_discretisation_gives_the_same_reading_at_any_output_step():
    """lab_rig with an ideal valve: 1 ms and 0.5 ms outputs share the line grid (6 and 3 line
    steps of 1/6 ms), so the model is the same and the readings agree to round-off."""
    params = Params.from_flat({'valve.model': 'ideal'}, base=load_preset('lab_rig'))
    a, b = params.line_grid(1e-3), params.line_grid(5e-4)
    assert (a.time_step, a.segments, a.speed) == (b.time_step, b.segments, b.speed)
    for location in ('cylinder', 'valve'):
        p = params.replace(sensor__location=location)
        a = simulate(p, ValveProgram(), 1.3, dt=1e-3)
        b = simulate(p, ValveProgram(), 1.3, dt=5e-4)
        assert np.max(np.abs(a.p_a_sensor - b.p_a_sensor[::2])) < 1e-4 * BAR
        assert np.max(np.abs(a.p_b_sensor - b.p_b_sensor[::2])) < 1e-4 * BAR
        assert np.ptp(a.p_a_sensor) > 20 * BAR   # a real transient was compared


def test_valve_end_sensor_reads_the_port_pressure():
    """Transmission lines: the valve-end transducer reads the port node of the line. (Constant
    supply: in pump mode the published p_a_valve is solved with the supply pressure of the
    line step after, so it is not quite the line's own port node.)"""
    lab = Params.from_flat({'supply.mode': 'constant'}, base=load_preset('lab_rig'))
    params = _first_order(lab, **{'sensor.location': 'valve'})
    tr = simulate(params, ValveProgram(), 3.0, dt=1e-4)
    chamber = _first_order(lab)
    tc = simulate(chamber, ValveProgram(), 3.0, dt=1e-4)
    sensor = SensorModel('first_order', rise_time=1.5e-3, sample_rate=0.0)
    np.testing.assert_allclose(tr.p_a_sensor, sensor.filter(tr.t, tr.p_a_valve), rtol=0,
                               atol=1e-3 * BAR)
    np.testing.assert_allclose(tr.p_b_sensor, sensor.filter(tr.t, tr.p_b_valve), rtol=0,
                               atol=1e-3 * BAR)
    assert np.max(np.abs(tr.p_a_sensor - tc.p_a_sensor)) > 1 * BAR


def test_rest_shortcut_holds_with_the_sensor():
    """At rest the sensor is exactly at its input, so the lumped rest shortcut still applies."""
    plant = Plant(_first_order(), 1e-3)
    for _ in range(5):
        plant.step(0.0)
    s = plant.state
    assert s[k.SEN_A] == s[k.PA] and s[k.SEN_A_RATE] == 0.0 and s[k.SEN_B] == s[k.PB]
    w, ctx = np.empty((6, k.N_ODE)), np.zeros(k.N_CTX)
    ctx[k.CX_DT] = 1e-3
    assert k._shortcut(plant._s, ctx, plant._p, w)
    for _ in range(3):
        sample = plant.step(1.0)
    assert abs(sample.p_a_sensor - sample.p_a) > 1e4    # it lags the opening transient
    for _ in range(2000):           # to the end stop; the sensor settles onto the pressure
        sample = plant.step(1.0)
    s = plant.state
    assert s[k.STUCK] == 1.0 and s[k.SEN_A] == s[k.PA] and s[k.SEN_B] == s[k.PB]
    assert k._shortcut(plant._s, ctx, plant._p, w)
    assert plant.step(1.0) == sample._replace(t=plant.t)


def test_set_params_starts_a_new_sensor_at_its_input():
    plant = Plant(load_preset('paper_simulation'), 1e-3)
    for _ in range(1050):
        plant.step(1.0 if plant.t >= 1.0 else 0.0)
    plant.set_params(_first_order())
    sample = plant.sample()
    assert sample.p_a_sensor == sample.p_a and sample.p_b_sensor == sample.p_b
    moved = plant.step(1.0)
    assert moved.p_a_sensor != moved.p_a


def test_compare_reads_the_in_model_sensor_without_a_second_filter(tmp_path):
    measurement = load_measurement()
    params = measurement.sensor.in_model(load_preset('paper_simulation'))
    trace = from_model(simulate(params, ValveProgram(), 3.0))
    assert trace.sensor['model'] == 'first_order' and trace.has('p_a_sensor')
    sensed = sense(trace, measurement)
    assert any('integrated inside the model' in note for note in sensed.notes)
    # the logger at 1 kHz on the edge: the trace's own samples of the reading
    on = np.searchsorted(trace.t, sensed.t)
    np.testing.assert_array_equal(sensed['p_a'], trace['p_a_sensor'][on])
    # the CSV keeps the readings, but not the sensor's parameters: filtered again, said so
    path = tmp_path / 'trace.csv'
    simulate(params, ValveProgram(), 3.0).write_csv(path)
    header = path.read_text().splitlines()[0]
    assert 'p_a_sensor [Pa]' in header and 'p_b_sensor [Pa]' in header
    loaded = load_trace(path)
    np.testing.assert_allclose(loaded['p_a_sensor'], trace['p_a_sensor'], rtol=1e-8)
    report = compare(loaded, measurement)
    assert any('not made with this sensor model' in note for note in report.notes)
    # no sensor: no columns
    simulate(load_preset('paper_simulation'), ValveProgram(), 1.0).write_csv(path)
    assert 'sensor' not in path.read_text().splitlines()[0]


def test_in_model_sensor_beats_the_post_filter_on_1ms_outputs():
    measurement = load_measurement()
    params = measurement.sensor.in_model(load_preset('paper_simulation'))
    fine = extract(sense(from_model(simulate(params, ValveProgram(), 3.0, dt=1e-5)),
                         measurement)).values
    inside = extract(sense(from_model(simulate(params, ValveProgram(), 3.0)),
                           measurement)).values
    plain = simulate(load_preset('paper_simulation'), ValveProgram(), 3.0)
    after = extract(sense(from_model(plain), measurement)).values
    assert abs(inside['p_a_peak_bar'] - fine['p_a_peak_bar']) < 0.05
    assert fine['p_a_peak_bar'] - after['p_a_peak_bar'] > 0.3


@pytest.mark.slow
def test_simulate_cli_writes_the_sensor_columns(tmp_path):
    cli = executable('hydraulic-axis')
    out = tmp_path / 'sim'
    result = subprocess.run([cli, 'simulate', '--preset', 'paper_simulation', '--set',
                             'sensor.model=second_order', '--duration', '1.2', '--out',
                             str(out)], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    trace = load_trace(out / 'trace.csv')
    assert trace.has('p_a_sensor') and trace.has('p_b_sensor')
    assert np.max(np.abs(trace['p_a_sensor'] - trace['p_a'])) > 1 * BAR
    bad = subprocess.run([cli, 'simulate', '--set', 'sensor.model=fifth', '--out',
                          str(tmp_path / 'bad')], capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and bad.stderr.count('\n') == 1
    assert 'sensor.model: expected one of' in bad.stderr


@pytest.mark.parametrize('flat', [
    {'sensor.model': 'first_order', 'sensor.rise_time': 1.5e-3},
    {'sensor.model': 'first_order', 'sensor.rise_time': 1e-6},
    {'sensor.model': 'second_order', 'sensor.natural_frequency': 1000.0, 'sensor.damping': 0.7},
    {'sensor.model': 'second_order', 'sensor.natural_frequency': 1e5, 'sensor.damping': 0.01},
    {'sensor.model': 'second_order', 'sensor.natural_frequency': 1.0, 'sensor.damping': 100.0}])
@pytest.mark.parametrize('h', [1e-7, 4e-5, 1e-3])
def test_sensor_matrices_are_the_ramp_invariant_discretisation(flat, h):
    """(Phi, D) against scipy's expm of the system augmented with the input and its slope."""
    from scipy.linalg import expm
    params = Params.from_flat(flat)
    a, b = params.sensor_state_space()
    m = np.zeros((4, 4))
    m[:2, :2] = a * h
    m[:2, 2] = b * h
    m[2, 3] = 1.0
    e = expm(m)
    phi, d = params.sensor_matrices(h)
    n = 1 if flat['sensor.model'] == 'first_order' else 2
    np.testing.assert_allclose(phi[:n, :n], e[:n, :n], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(d[:n], e[:n, 3] - np.array([1.0, 0.0])[:n], rtol=1e-7,
                               atol=1e-12)
