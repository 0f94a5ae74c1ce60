# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``hydraulic-axis compare`` as a user runs it: a subprocess, real files, exit status 0/1/2."""

import json
import subprocess

import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
import yaml

from helpers import check_png_figure
from hydraulic_axis.bag import BagWriter
from hydraulic_axis.compare.measurements import default_path
from hydraulic_axis.ros.processes import executable

EXE = executable('hydraulic-axis')


def compare(*args):
    return subprocess.run([EXE, 'compare', *map(str, args)], capture_output=True, text=True,
                          timeout=120)


@pytest.fixture(scope='module')
def trace_csv(tmp_path_factory):
    from hydraulic_axis.model import load_preset, simulate
    from hydraulic_axis.model.valve_program import ValveProgram
    path = tmp_path_factory.mktemp('sim') / 'trace.csv'
    simulate(load_preset('paper_simulation'), ValveProgram(), 3.0).write_csv(path)
    return path


def test_default_measurement_writes_three_files_and_exit_follows_verdict(tmp_path, trace_csv):
    out = tmp_path / 'out'
    result = compare(trace_csv, '--out', out)
    report = json.loads((out / 'report.json').read_text())
    assert result.returncode == (0 if report['pass'] else 1), result.stderr
    assert set(report) >= {'features', 'traces', 'pass'}
    for name, row in report['features'].items():
        assert set(row) >= {'simulated', 'measured', 'unit', 'error', 'tolerance', 'pass'}
        if row['pass'] is not None:
            assert row['pass'] == (abs(row['error']) <= row['tolerance'] + 1e-12), name
    assert report['pass'] == all(r['pass'] for r in report['features'].values()
                                 if r['pass'] is not None)
    md = (out / 'report.md').read_text()
    assert '| p_a_peak_bar |' in md and '25 %' in md and '20 %' in md
    for name in report['failed']:
        assert f'- **{name}**: simulated' in md
    check_png_figure(out / 'comparison.png', size=(880, 1320))  # 12 x 8 in at 110 dpi
    assert '| feature | simulated | measured |' in result.stdout
    assert f'wrote {out / "report.json"}' in result.stdout


def test_json_to_stdout_and_exit_0_and_1(tmp_path, trace_csv):
    first = json.loads(compare(trace_csv, '--json').stdout)
    # a features file centred on the simulation's own values passes; one moved by 3 tolerances
    # fails, and only that feature
    data = yaml.safe_load(default_path().read_text())
    for name, row in first['features'].items():
        if row['measured'] is not None:
            data['features'][name]['value'] = row['simulated']
    good = tmp_path / 'good.yaml'
    good.write_text(yaml.safe_dump(data))
    result = compare(trace_csv, '--measurement', good, '--json')
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr
    assert json.loads(result.stdout)['pass'] is True
    data['features']['p_b_motion_bar']['value'] += 3.0
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump(data))
    result = compare(trace_csv, '--measurement', bad, '--json', '--plot', tmp_path / 'p.png')
    assert result.returncode == 1
    report = json.loads(result.stdout)
    assert report['failed'] == ['p_b_motion_bar']
    assert report['features']['p_b_motion_bar']['error'] == pytest.approx(-3.0)
    assert (tmp_path / 'p.png').stat().st_size > 10_000


def expect_usage_error(result, *fragments):
    assert result.returncode == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith('hydraulic-axis compare: error: ')
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    assert 'Traceback' not in result.stderr


def test_malformed_csv_exit_2(tmp_path, trace_csv):
    bad = tmp_path / 'logger.csv'
    bad.write_text('time [ms],p_A [bar],p_B [bar]\n0,0,0\n1,0;5,0\n')
    expect_usage_error(compare(bad), str(bad), 'line 3', "'0;5' is not a number")
    expect_usage_error(compare(trace_csv, '--measurement', bad), str(bad), 'line 3')


def test_bag_without_the_topics_exit_2(tmp_path):
    with BagWriter(tmp_path / 'bag') as writer:
        writer.add_topic('/hydraulic_axis/joint_states', 'sensor_msgs/msg/JointState')
        for i in range(20):
            m = JointState(name=['piston'], position=[0.0], velocity=[0.0])
            m.header.stamp.nanosec = i * 1_000_000
            writer.write('/hydraulic_axis/joint_states', serialize_message(m), i * 10**6,
                         i * 10**6)
    expect_usage_error(compare(tmp_path / 'bag'), 'topic /hydraulic_axis/pressure_a',
                       'is not in the bag', '/hydraulic_axis/joint_states')
    expect_usage_error(compare(tmp_path / 'bag', '--signal', 'p_a=/rig/p'), '/rig/p')


def test_measurement_file_with_a_missing_field_exit_2(tmp_path, trace_csv):
    bad = tmp_path / 'm.yaml'
    bad.write_text(default_path().read_text().replace('    uncertainty: 1.0\n', '', 1))
    expect_usage_error(compare(trace_csv, '--measurement', bad), str(bad),
                       'features.p_a_peak_bar.uncertainty: missing')


def test_no_valve_edge_and_missing_file_exit_2(tmp_path):
    flat = tmp_path / 'flat.csv'
    flat.write_text('t [s],p_a [Pa],p_b [Pa]\n'
                    + ''.join(f'{i / 1000},0,0\n' for i in range(100)))
    expect_usage_error(compare(flat), str(flat), 'no valve-opening edge found')
    expect_usage_error(compare(tmp_path / 'nope.csv'), 'nope.csv', 'no such file')


def test_preset_picks_the_labels(trace_csv):
    default = json.loads(compare(trace_csv, '--json').stdout)['features']
    pump = json.loads(compare(trace_csv, '--json', '--preset', 'lab_rig').stdout)
    assert default['flow_a_lpm']['label'] == 'fitted'
    assert pump['features']['flow_a_lpm']['label'] == 'boundary condition'
    assert pump['preset'] == 'lab_rig'
    assert all(row['label'] for row in default.values())


def test_bag_without_valve_state_warns_on_stderr(tmp_path):
    from hydraulic_axis.compare.bag_loader import write_bag
    from hydraulic_axis.compare.loaders import from_model
    from hydraulic_axis.model import load_preset, simulate
    from hydraulic_axis.model.valve_program import ValveProgram
    trace = from_model(simulate(load_preset('paper_simulation'), ValveProgram(), 3.0))
    write_bag(trace, tmp_path / 'old', latency_ns=4_000_000, topics=(
        'joint_states', 'pressure_a', 'pressure_b', 'flow_a', 'flow_b', 'valve_command'))
    result = compare(tmp_path / 'old', '--json')
    assert result.returncode in (0, 1), result.stderr
    assert 'WARNING: the bag has no valve_state topic' in result.stderr
    report = json.loads(result.stdout)
    assert report['notes'][0].startswith('WARNING')
    assert report['events']['simulation']['t_open_s'] == pytest.approx(1.004, abs=1e-9)
    write_bag(trace, tmp_path / 'new', latency_ns=4_000_000)
    result = compare(tmp_path / 'new', '--json')
    assert 'WARNING' not in result.stderr
    assert json.loads(result.stdout)['events']['simulation']['t_open_s'] == 1.0
