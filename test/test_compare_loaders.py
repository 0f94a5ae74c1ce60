# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Trace loaders: trace.csv, data-logger CSV in any unit, bags (real CDR, real MCAP files),
the vectorised CDR decoder against rclpy, and the features file."""

import math

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Float64

from hydraulic_axis.bag import BagWriter
from hydraulic_axis.compare import compare, load_measurement
from hydraulic_axis.compare.bag_loader import read_bag, write_bag
from hydraulic_axis.compare.cdr import decode_field
from hydraulic_axis.compare.loaders import from_model, load_trace, read_csv
from hydraulic_axis.compare.measurements import default_path
from hydraulic_axis.errors import UserError

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

BAR = 1e5


@pytest.fixture(scope='module')
def model_trace():
    from hydraulic_axis.model import load_preset, simulate
    from hydraulic_axis.model.valve_program import ValveProgram
    return from_model(simulate(load_preset('paper_simulation'), ValveProgram(), 3.0))


def write_logger_csv(path, trace, time_unit, pressure_unit, step=1, sep=',', decimal='.',
                     header=None, offset=0.0):
    t_scale = {'s': 1.0, 'ms': 1e3}[time_unit]
    p_scale = {'Pa': 1.0, 'bar': 1e-5}[pressure_unit]
    head = header or [f'time [{time_unit}]', f'p_A [{pressure_unit}]', f'p_B [{pressure_unit}]']
    lines = [sep.join(head)]
    for t, pa, pb in zip(trace.t[::step], trace['p_a'][::step], trace['p_b'][::step]):
        cells = [f'{(t + offset) * t_scale:.6f}', f'{pa * p_scale:.10g}', f'{pb * p_scale:.10g}']
        lines.append(sep.join(c.replace('.', decimal) for c in cells))
    path.write_text('\n'.join(lines) + '\n')
    return path


def test_trace_csv_round_trip(tmp_path, model_trace):
    from hydraulic_axis.model import load_preset, simulate
    from hydraulic_axis.model.valve_program import ValveProgram
    run = simulate(load_preset('paper_simulation'), ValveProgram(), 3.0)
    run.write_csv(tmp_path / 'trace.csv')
    trace = read_csv(tmp_path / 'trace.csv')
    assert set(trace.signals) == {'valve', 'x', 'v', 'p_a', 'p_b', 'q_a', 'q_b'}
    for name in trace.signals:
        np.testing.assert_allclose(trace[name], model_trace[name], rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(trace.t, model_trace.t, atol=1e-9)


@pytest.mark.parametrize('header', [
    ['t [s]', 'p_a [Pa]', 'p_b [Pa]'],
    ['Time (s)', 'pA (Pa)', 'pB (Pa)'],
    ['time_s', 'p_a_pa', 'p_b_pa'],
    ['"TIME [s]"', ' P_A [Pa] ', 'Pressure_B [Pa]'],
])
def test_header_names_matched_tolerantly(tmp_path, model_trace, header):
    path = write_logger_csv(tmp_path / 'log.csv', model_trace, 's', 'Pa', header=header)
    trace = read_csv(path)
    np.testing.assert_allclose(trace['p_a'], model_trace['p_a'], rtol=1e-9)


def test_bar_ms_and_pa_s_give_the_same_report(tmp_path, model_trace):
    a = write_logger_csv(tmp_path / 'pa_s.csv', model_trace, 's', 'Pa')
    b = write_logger_csv(tmp_path / 'bar_ms.csv', model_trace, 'ms', 'bar', sep=';',
                         decimal=',', offset=3.21)
    ra = compare(model_trace, load_measurement(), load_trace(a)).to_dict()
    rb = compare(model_trace, load_measurement(), load_trace(b)).to_dict()
    for name, row in ra['features'].items():
        for key in ('simulated', 'measured', 'error', 'tolerance'):
            if row[key] is None:
                assert rb['features'][name][key] is None
            else:
                assert rb['features'][name][key] == pytest.approx(row[key], abs=1e-6), name
        assert rb['features'][name]['pass'] == row['pass']
    for name in ('p_a', 'p_b'):
        assert rb['traces'][name]['rmse_bar'] == pytest.approx(ra['traces'][name]['rmse_bar'],
                                                               abs=1e-6)
    assert ra['pass'] == rb['pass']


def test_logger_at_other_rate_compares_to_itself(tmp_path, model_trace):
    """A 200 Hz logger of the same run: pressure features agree, flows are simulated-only."""
    path = write_logger_csv(tmp_path / 'slow.csv', model_trace, 'ms', 'bar', step=5)
    report = compare(model_trace, load_measurement(), load_trace(path))
    rows = report.features
    for name in ('p_a_motion_bar', 'p_b_motion_bar', 'p_a_end_bar', 'p_b_end_bar'):
        assert rows[name].passed and abs(rows[name].error) < 0.05, name
    for name in ('flow_a_lpm', 'flow_b_lpm', 'velocity_mps'):
        assert rows[name].passed is None and rows[name].basis == 'absent'
    assert rows['end_stop_time_s'].passed
    assert report.traces['p_a']['detail']['rmse_bar'] < 2.0


@pytest.mark.parametrize('text,message', [
    ('', 'empty CSV file'),
    ('time [s],p_A [bar]\n0,1\n', 'no p_b column'),
    ('p_A [bar],p_B [bar]\n1,1\n', 'no time column'),
    ('time [s],p_A [bar],p_B [furlong]\n0,1,1\n', "line 1, column 3 ('p_B [furlong]'): unit "
                                                  "'furlong' is not a pressure unit"),
    ('time [s],p_A,p_B [bar]\n0,1,1\n', "line 1, column 2 ('p_A'): no unit"),
    ('time [s],p_A [bar],p_B [bar]\n0,1,1\n0.001,1\n', 'line 3: 2 fields, the header has 3'),
    ('time [s],p_A [bar],p_B [bar]\n0,1,1\n0.001,x1,1\n',
     "line 3, column 2 ('p_A [bar]'): 'x1' is not a number"),
    ('time [s],p_A [bar],p_B [bar]\n0,1,1\n0,1,1\n', 'line 3, column 1'),
    ('time [s],p_A [bar],p_B [bar]\n0,1,1\n', 'only 1 samples'),
])
def test_malformed_csv(tmp_path, text, message):
    path = tmp_path / 'bad.csv'
    path.write_text(text)
    with pytest.raises(UserError) as info:
        read_csv(path)
    assert str(path) in str(info.value)
    assert message in str(info.value)


# ---- bags ----

def test_bag_round_trip_dir_and_mcap(tmp_path, model_trace):
    write_bag(model_trace, tmp_path / 'bag', latency_ns=150_000)
    for source in (tmp_path / 'bag', tmp_path / 'bag' / 'bag_0.mcap'):
        trace = load_trace(source)
        # the plant node publishes the chamber pressures, not those at the valve ports
        assert set(trace.signals) == set(model_trace.signals) - {'p_a_valve', 'p_b_valve'}
        for name in ('x', 'v'):
            np.testing.assert_array_equal(trace[name], model_trace[name])
        for name in ('p_a', 'p_b'):  # absolute in the bag, gauge again: rounding only
            np.testing.assert_allclose(trace[name], model_trace[name], rtol=0, atol=1e-7)
        # the flows (Float64, no stamp) take the stamps of the joint states of the same step,
        # not their log times (150 us late here)
        for name in ('q_a', 'q_b'):
            np.testing.assert_array_equal(trace[name], model_trace[name])
        assert any('supply_pressure' in note for note in trace.notes)


def test_flows_keep_their_step_when_the_first_messages_are_missing(tmp_path, model_trace):
    """A recorder that subscribed to flow_a late lost its first messages: the ends align."""
    from hydraulic_axis.bag import BagWriter, open_bag
    write_bag(model_trace, tmp_path / 'full', latency_ns=3_000_000)
    full = open_bag(tmp_path / 'full')
    with BagWriter(tmp_path / 'late') as writer:
        for name, info in full.topics.items():
            writer.add_topic(name, info.type, info.offered_qos_yaml, info.type_hash)
        skipped = 0
        for m in full.messages():
            if m.topic.endswith('/flow_a') and skipped < 7:
                skipped += 1
                continue
            writer.write(m.topic, m.data, m.log_time, m.publish_time)
    trace = load_trace(tmp_path / 'late')
    late = trace.t >= model_trace.t[7]
    np.testing.assert_array_equal(trace['q_a'][late], model_trace['q_a'][late])


OLD_TOPICS = ('joint_states', 'pressure_a', 'pressure_b', 'flow_a', 'flow_b', 'valve_command')


def test_log_times_on_another_clock_are_shifted(tmp_path, model_trace):
    """Recorder on wall time, plant stamps on simulated time: Float64 topics are re-based."""
    write_bag(model_trace, tmp_path / 'bag', latency_ns=1_700_000_000_000_000_000,
              topics=OLD_TOPICS)
    trace = load_trace(tmp_path / 'bag')
    np.testing.assert_array_equal(trace['valve'], model_trace['valve'])
    np.testing.assert_allclose(trace['q_a'], model_trace['q_a'], rtol=0, atol=1e-15)
    assert any('another clock' in note for note in trace.notes)


def test_bag_report_equals_csv_report(tmp_path, model_trace):
    write_bag(model_trace, tmp_path / 'bag')
    from_bag = compare(load_trace(tmp_path / 'bag')).to_dict()
    direct = compare(model_trace).to_dict()
    for name, row in direct['features'].items():
        assert from_bag['features'][name]['simulated'] == pytest.approx(row['simulated'],
                                                                        abs=1e-9), name


def test_bag_topic_mapping_and_units(tmp_path, model_trace):
    """A rig's bag: other topic names, pressures as Float64 in bar, no header stamps."""
    with BagWriter(tmp_path / 'rig') as writer:
        writer.add_topic('/rig/p1', 'std_msgs/msg/Float64')
        writer.add_topic('/rig/p2', 'std_msgs/msg/Float64')
        for t, pa, pb in zip(model_trace.t, model_trace['p_a'], model_trace['p_b']):
            stamp = 5_000_000_000 + int(round(t * 1e9))
            writer.write('/rig/p1', serialize_message(Float64(data=pa / BAR)), stamp, stamp)
            writer.write('/rig/p2', serialize_message(Float64(data=pb / BAR)), stamp, stamp)
    trace = read_bag(tmp_path / 'rig', {'p_a': '/rig/p1:data:bar', 'p_b': '/rig/p2:data:bar'})
    np.testing.assert_allclose(trace['p_a'], model_trace['p_a'], rtol=1e-12)
    assert not trace.has('valve')
    with pytest.raises(UserError, match=r'topic /hydraulic_axis/pressure_a \(p_a'):
        read_bag(tmp_path / 'rig')
    with pytest.raises(UserError, match="unit 'psig' is not a pressure unit"):
        read_bag(tmp_path / 'rig', {'p_a': '/rig/p1:data:psig'})
    with pytest.raises(UserError, match='has no field'):
        read_bag(tmp_path / 'rig', {'p_a': '/rig/p1:fluid_pressure', 'p_b': '/rig/p2:data'})


def test_cdr_fast_path_matches_rclpy():
    """Mixed layouts (frame_id lengths, joint counts and names): every row decodes exactly."""
    rng = np.random.default_rng(1)
    datas, expect_pos, expect_stamp = [], [], []
    for i in range(300):
        m = JointState()
        m.header.stamp.sec, m.header.stamp.nanosec = i, int(rng.integers(0, 999_999_999))
        m.header.frame_id = 'base' * int(rng.integers(0, 3))
        if i % 7 == 0:
            m.name = ['rod', 'piston']
            m.position = [float(rng.normal()), float(rng.normal())]
        else:
            m.name = ['piston'] if i % 5 else ['pistox']
            m.position = [float(rng.normal())]
        m.velocity = [float(rng.normal())] * len(m.name)
        datas.append(serialize_message(m))
        k = m.name.index('piston') if 'piston' in m.name else None
        expect_pos.append(m.position[k] if k is not None else math.nan)
        expect_stamp.append(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)
    keep = [i for i, v in enumerate(expect_pos) if not math.isnan(v)]
    stamps, values, fast = decode_field([datas[i] for i in keep], 'sensor_msgs/msg/JointState',
                                        'position[piston]')
    np.testing.assert_array_equal(values, [expect_pos[i] for i in keep])
    np.testing.assert_array_equal(stamps, [expect_stamp[i] for i in keep])
    assert fast == len(keep)             # two joints, the joint picked by name: still fast
    with pytest.raises(UserError, match=r'position\[piston\] does not exist'):
        decode_field(datas, 'sensor_msgs/msg/JointState', 'position[piston]', '/js')
    from sensor_msgs.msg import Temperature
    temps = [serialize_message(Temperature(temperature=float(i))) for i in range(5)]
    stamps, values, fast = decode_field(temps, 'sensor_msgs/msg/Temperature', 'temperature')
    np.testing.assert_array_equal(values, np.arange(5.0))
    assert fast == 0 and stamps is not None  # unknown layout: rclpy, header stamps kept
    fp = []
    for i in range(50):
        m = FluidPressure(fluid_pressure=float(i) * 1e5, variance=0.5)
        m.header.frame_id = 'x' * (i % 9)
        fp.append(serialize_message(m))
    _, values, fast = decode_field(fp, 'sensor_msgs/msg/FluidPressure', 'fluid_pressure')
    np.testing.assert_array_equal(values, np.arange(50) * 1e5)
    assert fast == 50
    with pytest.raises(UserError, match='does not exist'):
        decode_field(datas[:3], 'sensor_msgs/msg/JointState', 'effort[0]', '/js')


def test_cdr_fast_path_with_empty_sequences():
    """valve_state's layout (two joints, positions only): empty sequences have no padding."""
    datas, expect = [], []
    for i in range(200):
        m = JointState(name=['valve_command', 'valve_spool'],
                       position=[float(i % 3) - 1.0, i * 0.004 - 0.4])
        m.header.stamp.sec, m.header.stamp.nanosec = i // 1000, (i % 1000) * 1_000_000
        m.header.frame_id = 'port_a' if i % 2 else 'base'
        if i % 4 == 0:
            m.effort = [1.5, -2.5]   # a second layout in the same batch
        datas.append(serialize_message(m))
        expect.append(m.position[1])
    stamps, values, fast = decode_field(datas, 'sensor_msgs/msg/JointState',
                                        'position[valve_spool]')
    np.testing.assert_array_equal(values, expect)
    np.testing.assert_array_equal(stamps, np.arange(200) * 1_000_000)
    assert fast == 200


# ---- the features file ----

def test_shipped_measurement_file_is_complete():
    m = load_measurement()
    assert m.conditions['supply_pressure_bar'] == 210.0
    assert (m.conditions['valve_open_s'], m.conditions['valve_close_s']) == (1.0, 2.0)
    assert m.conditions['moving_mass_kg'] == 2.0
    for name, f in m.features.items():
        assert f.basis in ('measured', 'derived', 'absent')
        if f.present:
            assert f.source and f.uncertainty_basis and f.uncertainty > 0, name
    assert m.features['p_a_peak_bar'].value == 10.0
    assert m.features['p_a_motion_bar'].value == 4.0
    assert m.features['p_b_motion_bar'].value == 6.5


def test_absent_feature_is_simulated_only(tmp_path, model_trace):
    text = default_path().read_text()
    start = text.index('  flow_a_lpm:\n')
    text = text[:start] + text[start:].replace('basis: derived', 'basis: absent', 1)
    path = tmp_path / 'm.yaml'
    path.write_text(text)
    report = compare(model_trace, load_measurement(path))
    row = report.to_dict()['features']['flow_a_lpm']
    assert row['pass'] is None and row['measured'] is None and row['simulated'] > 15


@pytest.mark.parametrize('old,new,message', [
    ('    uncertainty: 1.0\n', '', 'features.p_a_peak_bar.uncertainty: missing'),
    ('basis: measured', 'basis: guessed', 'features.p_a_peak_bar.basis: expected one of'),
    ('    unit: bar\n', '    unit: l/min\n', "features.p_a_peak_bar.unit: 'l/min' does not fit"),
    ('  p_a_peak_bar:', '  p_c_peak_bar:', 'features.p_c_peak_bar: unknown feature'),
    ('    value: 10.0\n', '    value: ten\n', 'features.p_a_peak_bar.value: expected a finite'),
    ('features:', 'features: [', 'not valid YAML'),
])
def test_bad_measurement_file(tmp_path, old, new, message):
    text = default_path().read_text()
    assert old in text
    path = tmp_path / 'm.yaml'
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(UserError) as info:
        load_measurement(path)
    assert str(path) in str(info.value) and message in str(info.value)


def test_measurement_in_pa_is_converted(tmp_path):
    text = default_path().read_text().replace(
        '    value: 10.0\n    unit: bar\n    uncertainty: 1.0\n',
        '    value: 1.0e+6\n    unit: Pa\n    uncertainty: 1.0e+5\n', 1)
    path = tmp_path / 'm.yaml'
    path.write_text(text)
    f = load_measurement(path).features['p_a_peak_bar']
    assert (f.value, f.uncertainty, f.unit) == (10.0, 1.0, 'bar')


@pytest.mark.slow
def test_compare_paths_api_writes_the_three_files(tmp_path, model_trace):
    from hydraulic_axis.compare import compare_paths
    write_bag(model_trace, tmp_path / 'bag')
    report = compare_paths(tmp_path / 'bag', out_dir=tmp_path / 'run')
    assert sorted(p.name for p in report.written) == ['comparison.png', 'report.json',
                                                      'report.md']
    assert report.exit_code == (0 if report.passed else 1)
    assert report.to_dict()['events']['simulation']['edge_from'] == 'valve'
    assert report.table().startswith('| feature | simulated |')
