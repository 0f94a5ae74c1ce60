# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""`hydraulic-axis run` end to end: three node processes over DDS, a bag, the comparison."""

import json
import subprocess

import pytest

from helpers import check_png_figure
from hydraulic_axis.bag import open_bag
from hydraulic_axis.ros.processes import executable

CLI = executable('hydraulic-axis')
AXIS = '/hydraulic_axis/'
FEATURES = ('flow_a_lpm', 'flow_b_lpm', 'velocity_mps', 'end_stop_time_s', 'p_a_motion_bar',
            'p_b_motion_bar', 'p_a_peak_bar', 'p_b_peak_bar', 'p_a_end_bar', 'p_b_end_bar')


def run_cli(*args, env=None, timeout=240):
    return subprocess.run([CLI, 'run', *args], capture_output=True, text=True, timeout=timeout,
                          env=env, stdin=subprocess.DEVNULL)


@pytest.fixture(scope='module')
def simulated_run(tmp_path_factory):
    out = tmp_path_factory.mktemp('run') / 'sim'
    result = run_cli('--clock', 'simulated', '--out', str(out))
    return out, result


def test_simulated_run_writes_bag_and_complete_report(simulated_run):
    out, result = simulated_run
    report = json.loads((out / 'report.json').read_text())
    assert result.returncode == (0 if report['pass'] else 1), result.stdout + result.stderr
    assert set(FEATURES) <= set(report['features'])
    for name, row in report['features'].items():
        assert {'simulated', 'measured', 'unit', 'error', 'tolerance', 'pass'} <= set(row), name
    assert report['pass'] == all(row['pass'] is not False for row in report['features'].values())
    assert (out / 'report.md').read_text().count('| p_a_motion_bar |') == 1
    check_png_figure(out / 'comparison.png', size=(880, 1320))  # 12 x 8 in at 110 dpi
    for name in ('report.md', 'report.json', 'comparison.png'):
        assert f'wrote {out / name}' in result.stdout
    assert '| feature |' in result.stdout
    assert 'offline simulations: lab_rig' in result.stdout


def test_simulated_run_records_the_whole_experiment(simulated_run):
    out, result = simulated_run
    bag = open_bag(out / 'bag')
    assert bag.complete
    counts = {name: info.count for name, info in bag.topics.items()}
    for topic in ('joint_states', 'pressure_a', 'pressure_b', 'flow_a', 'flow_b',
                  'pressure_a_sensor', 'pressure_b_sensor'):   # the measurement's transducers
        assert counts[AXIS + topic] >= 3000, (topic, counts)
    report = json.loads((out / 'report.json').read_text())
    assert any('integrated inside the model' in note for note in report['notes'])
    assert counts[AXIS + 'valve_command'] > 0
    assert counts['/clock'] > 0
    commands = [m for m in bag.messages([AXIS + 'valve_command'])]
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Float64
    values = [deserialize_message(m.data, Float64).data for m in commands]
    assert values[0] == 0.0 and 1.0 in values and values[-1] == 0.0
    stopped = next(line for line in result.stdout.splitlines() if 'nodes stopped' in line)
    assert 'valve_command exit 0' in stopped and 'plant_with_recorder exit 0' in stopped


def test_run_refuses_an_existing_bag(simulated_run):
    out, _ = simulated_run
    before = sorted(p.name for p in (out / 'bag').iterdir())
    result = run_cli('--clock', 'simulated', '--out', str(out))
    assert result.returncode == 2
    assert 'already holds bag from an earlier run' in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert sorted(p.name for p in (out / 'bag').iterdir()) == before


@pytest.mark.parametrize('args, message', [
    (['--preset', 'no_such_rig'], "unknown preset 'no_such_rig'"),
    (['--params', '/nonexistent/rig.yaml'], 'no such file'),
    (['--duration', '1.5'], '--duration'),
])
def test_bad_arguments_exit_2_with_one_line(tmp_path, args, message):
    result = run_cli(*args, '--out', str(tmp_path / 'out'))
    assert result.returncode == 2
    assert message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert 'Traceback' not in result.stderr


def test_a_node_that_dies_is_named_and_the_run_fails(tmp_path):
    """The plant refuses its parameters and exits: run names it, quotes its log, exits 3."""
    params = tmp_path / 'rig.yaml'
    params.write_text('/**/plant:\n  ros__parameters:\n    sync_period: -1.0\n')
    result = run_cli('--clock', 'simulated', '--params', str(params),
                     '--out', str(tmp_path / 'out'), timeout=120)
    assert result.returncode == 3, result.stdout + result.stderr
    assert 'plant_with_recorder died (exit status 2)' in result.stderr
    assert 'last lines of plant_with_recorder' in result.stderr
    assert 'sync_period' in result.stderr
    assert 'Traceback' not in result.stderr
