# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Bad input to the node executables and the launch files: one line, the documented status,
nothing run (issue 29, points 1 and 3, "What to build" 1).

The real executables of the venv (each test in its own ROS domain) and, where the ROS 2 tools are
installed, the real ``ros2 launch`` on a colcon workspace: a parameter value outside its choices,
a parameter no node of the process declares, a params file that does not exist or is not YAML,
an argument rcl cannot parse; a preset without its file (or with a typo in it), a controller
that does not exist and an existing bag given to the launch files. No traceback anywhere, no bag
written, no node started by a launch that refuses its arguments.
"""

import os
from pathlib import Path
import re

import pytest

from hydraulic_axis.testing import isolated_domain, NodeProcess
from ros2_tools import skip_reason, Workspace

START = 120   # [s] a cold start of the plant loads (or compiles) the model kernels
LAUNCH_TIMEOUT = 120
NS = '/hydraulic_axis'


@pytest.fixture
def domain():
    with isolated_domain() as env:
        yield env


def refused(name, ros_args, env, tmp_path):
    """Run executable ``name`` with ``ros_args`` to its end: (status, its error lines, output)."""
    node = NodeProcess(name, env=env, log_dir=tmp_path, ros_args=['-r', f'__ns:={NS}',
                                                                  *ros_args])
    status = node.wait(timeout=START)
    out = node.output()
    assert 'Traceback' not in out, out
    errors = [line for line in out.splitlines() if line.startswith('[ERROR]')
              and '[rcl]:' not in line]   # rcl's own "Failed to parse global arguments"
    return status, errors, out


@pytest.mark.parametrize('name, args, words', [
    # point 3: was a traceback (KeyError: 'fast', interface.py) and exit status 1
    ('plant_node', ['-p', 'clock_mode:=fast'], ['clock_mode', "'fast'", 'realtime, simulated']),
    ('valve_command_node', ['-p', 'wait_for_subscribers:=-3'], ['wait_for_subscribers']),
    ('position_controller_node', ['-p', 'state_qos:=fastest'],
     ['state_qos', "'fastest'", 'auto, sensor_data, reliable']),
], ids=['plant_choice', 'valve_range', 'controller_choice'])
def test_a_bad_value_is_one_line_and_status_2(name, args, words, domain, tmp_path):
    status, errors, out = refused(name, args, domain, tmp_path)
    assert status == 2, out
    assert len(errors) == 1 and all(w in errors[0] for w in words), out


@pytest.mark.parametrize('name, typo, meant', [
    # point 3: was ignored without a word, the plant ran on friction.coulomb's default
    ('plant_node', 'friction.colomb:=1.0', 'friction.coulomb'),
    ('valve_command_node', 'wait_for_subscriber:=2', 'wait_for_subscribers'),
    ('position_controller_node', 'velocity_feedfoward:=0.5', 'velocity_feedforward'),
    ('recorder_node', 'queue_dept:=5', 'queue_depth'),
    ('plant_with_recorder', 'friction.colomb:=1.0', 'friction.coulomb'),
], ids=lambda v: v.split(':=')[0] if ':=' in v else v)
def test_an_undeclared_parameter_is_refused_by_name(name, typo, meant, domain, tmp_path):
    bag = tmp_path / 'bag'
    args = ['-p', typo] + (['-p', f'output:={bag}'] if 'recorder' in name else [])
    status, errors, out = refused(name, args, domain, tmp_path)
    assert status == 2, out
    assert len(errors) == 1, out
    assert typo.split(':=')[0] in errors[0] and f'did you mean {meant}?' in errors[0], out
    assert not bag.exists(), 'a bag was created before the parameter was refused'
    assert 'plant ready' not in out and 'program started' not in out, out


def test_a_composed_controllers_parameter_is_accepted_by_the_plants_process(domain, tmp_path):
    """``-p kp:=30.0`` reaches the plant and its composed controller; the controller declares
    it, so the process accepts it (an unscoped ``-p`` reaches every node of the process)."""
    plant = NodeProcess('plant_node', env=domain, log_dir=tmp_path, ros_args=[
        '-r', f'__ns:={NS}', '-p', 'clock_mode:=simulated', '-p', 'stop_after:=0.1',
        '-p', 'controller:=position_controller', '-p', 'kp:=30.0'])
    status = plant.wait(timeout=START)
    out = plant.output()
    assert status == 0, out
    assert 'no such parameter' not in out and 'statistics: 101 steps' in out, out


TYPO_FILES = {
    'plant_node': ('/**/plant:\n  ros__parameters:\n    friction.colomb: 1.0\n',
                   ['friction.colomb', 'did you mean friction.coulomb?']),
    'recorder_node': ('/**:\n  ros__parameters:\n    queue_dept: 5\n',
                      ['queue_dept', 'did you mean queue_depth?'])}


@pytest.mark.parametrize('content, words', [
    (None, ['--params-file', 'no such file']),
    ('a: [\n', ['--params-file', 'not YAML']),
    ('- 1\n', ['--params-file', 'not a ROS 2 parameter file']),
    ('typo', None),
], ids=['missing', 'not_yaml', 'not_a_mapping', 'typo_in_file'])
@pytest.mark.parametrize('name', ['plant_node', 'recorder_node'])
def test_a_bad_params_file_is_one_line_and_status_2(name, content, words, domain, tmp_path):
    path = tmp_path / 'my_params.yaml'
    if content == 'typo':
        content, words = TYPO_FILES[name]
    if content is not None:
        path.write_text(content)
    bag = tmp_path / 'bag'
    args = ['--params-file', str(path)] + (['-p', f'output:={bag}'] if name == 'recorder_node'
                                           else [])
    status, errors, out = refused(name, args, domain, tmp_path)
    assert status == 2, out
    assert len(errors) == 1 and all(w in errors[0] for w in words), out
    assert not bag.exists()


def test_an_argument_rcl_refuses_is_one_line_and_status_2(domain, tmp_path):
    status, errors, out = refused('valve_command_node', ['-p', 'x:=[1,'], domain, tmp_path)
    assert status == 2, out
    assert len(errors) == 1 and '-p x:=[1,' in errors[0], out
    assert '/project/src' not in errors[0], out


# --- launch files (point 1) ------------------------------------------------------------------

SKIP = skip_reason()


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    if SKIP:
        pytest.skip(SKIP)
    return Workspace.build(tmp_path_factory.mktemp('ws'), os.environ)


def launch_refused(ws, line, cwd, env, words):
    result = ws.run(line, cwd, env, LAUNCH_TIMEOUT)
    out = result.output
    assert result.returncode == 1, out
    assert not result.leftover, out
    errors = [line for line in out.splitlines() if '[ERROR]' in line]
    assert len(errors) == 1 and all(w in errors[0] for w in words), out
    assert not re.search(r'process started|\[plant_node|\[recorder_node', out), (
        f'a node was started:\n{out}')
    assert 'Traceback' not in out, out
    assert not [p for p in cwd.iterdir() if p.name.startswith('rosbag2_')], 'a bag was written'
    return out


@pytest.mark.parametrize('line, words', [
    # was: launch_ros's warning "Parameter file path is not a file", the plant on its defaults,
    # a bag, exit status 0
    ('ros2 launch hydraulic_axis lab_bench.launch.py preset:=nope',
     ['preset:=nope', 'nope.yaml', 'lab_rig, lab_rig_proportional, paper_simulation']),
    ('ros2 launch hydraulic_axis two_axes.launch.py preset_2:=nope',
     ['preset_2:=nope', 'paper_simulation']),
    ('ros2 launch hydraulic_axis lab_bench.launch.py preset:=./typo',
     ['typo.yaml', 'friction.colomb', 'did you mean friction.coulomb?']),
    ('ros2 launch hydraulic_axis lab_bench.launch.py preset:=./broken', ['broken.yaml', 'YAML']),
    ('ros2 launch hydraulic_axis lab_bench.launch.py controller:=position',
     ['controller:=position', 'expected position_controller or module:Class']),
    ('ros2 launch hydraulic_axis lab_bench.launch.py bag:=taken', ['bag:=taken', 'exists']),
    ('ros2 launch hydraulic_axis two_axes.launch.py bag:=taken',
     ['taken_axis_1', 'exists']),
], ids=['lab_bench_preset', 'two_axes_preset', 'preset_typo', 'preset_not_yaml',
        'controller', 'lab_bench_bag', 'two_axes_bag'])
def test_a_launch_refuses_bad_arguments_before_any_node_starts(workspace, domain, tmp_path,
                                                               line, words):
    (tmp_path / 'typo.yaml').write_text(
        '/**/plant:\n  ros__parameters:\n    friction.colomb: 1.0\n')
    (tmp_path / 'broken.yaml').write_text('a: [\n')
    (tmp_path / 'taken').mkdir()
    (tmp_path / 'taken_axis_1').mkdir()
    launch_refused(workspace, line, tmp_path, domain, words)


def test_a_preset_path_is_relative_to_the_working_directory(workspace, domain, tmp_path):
    """doc/ros.md: "a path without .yaml (absolute, or relative to the working directory)";
    the launch joined a relative path to the config directory."""
    source = Path(__file__).resolve().parents[1] / 'config' / 'lab_rig.yaml'
    (tmp_path / 'mine').mkdir()
    (tmp_path / 'mine' / 'rig.yaml').write_text(source.read_text())
    result = workspace.run('ros2 launch hydraulic_axis lab_bench.launch.py preset:=mine/rig '
                           'clock_mode:=simulated bag:=rig_bag', tmp_path, domain,
                           LAUNCH_TIMEOUT * 2)
    out = result.output
    assert result.returncode == 0 and 'Traceback' not in out, out
    assert 'not a file' not in out, out
    assert re.search(r'recorder\]: bag closed: .*rig_bag', out), out
    assert '/hydraulic_axis/supply_pressure' in out, 'not the lab_rig preset (pump supply)'
