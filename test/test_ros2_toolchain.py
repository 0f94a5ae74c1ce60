# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""What a ROS 2 Jazzy user does, with the real tools: ``colcon build`` in a fresh workspace,
``source install/setup.bash``, then the ``ros2 launch`` / ``ros2 run`` commands of the README and
doc/ros.md, ``ros2 param``, ``ros2 topic``, ``ros2 service``, ``ros2 pkg``.

Each launch file in both clock modes, twice in a row in the same directory; every bag is read
back with the package's reader and checked complete and lossless (under the simulated clock:
each output from step 0, one message per step). Every command runs in bash in an isolated ROS
domain. Where the tools are not installed (``make ros-tools`` installs them where
../shared/ros-tools exists) the tests skip. Wall times are in bench/bench_launch.py, not here.
"""

import os
from pathlib import Path
import re
import sys

import pytest

from hydraulic_axis.testing import isolated_domain
from ros2_tools import (bags_closed, check_bag, commands_published, plant_steps, programs,
                        skip_reason, snapshot, Workspace)

SKIP = skip_reason()
pytestmark = pytest.mark.skipif(bool(SKIP), reason=SKIP or 'tools installed')

LAUNCH_TIMEOUT = 240   # a cold first start compiles numba kernels (issue 17: 41 s when quiet)
BAG_NAME = re.compile(r'rosbag2_\d{4}_\d\d_\d\d-\d\d_\d\d_\d\d')


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    return Workspace.build(tmp_path_factory.mktemp('ws'), os.environ)


@pytest.fixture
def fresh_workspace(workspace, tmp_path_factory):
    """The module's workspace if nothing has run in it yet, else one built anew."""
    if workspace.launches == 0:
        return workspace
    return Workspace.build(tmp_path_factory.mktemp('fresh_ws'), os.environ)


@pytest.fixture
def domain():
    with isolated_domain() as env:
        yield env


def launched(result):
    """Assert that a ``ros2 launch`` ended cleanly by itself; its output."""
    out = result.output
    assert result.returncode == 0, out
    assert not result.leftover, f'a process outlived the launch:\n{out}'
    assert 'process has died' not in out, out
    assert 'Traceback' not in out, out
    assert re.search(r'\.recorder\]: bag closed:', out), out
    return out


def check_stop_order(out):
    """The plants and recorders were stopped one at a time, each axis's recorder right after
    its plant had exited (having waited for the recorder's acknowledgement of every output).

    A recorder signalled together with its plant may close its bag while the plant's last
    messages are still in flight: a lost tail without a gap to show it. Two processes tearing
    down their DDS participants at once can deadlock in Fast DDS.
    """
    roles = {}   # launch process name -> (namespace, 'plant' or 'recorder')
    for process, namespace, node in re.findall(
            r'^\[(\w+-\d+)\] \[\w+\] \[[\d.]+\] \[([\w.]+)\.(plant|recorder)\]', out, re.M):
        roles[process] = (namespace, node)
    sequence = []
    for line in out.splitlines():
        m = re.match(r"\[INFO\] \[(\w+-\d+)\]: (sending signal 'SIGINT'|process has finished "
                     r'cleanly)', line)
        if m and m.group(1) in roles:
            sequence.append(('stop' if m.group(2).startswith('sending') else 'exit',
                             *roles[m.group(1)]))
    namespaces = sorted({ns for ns, _ in roles.values()})
    assert namespaces and len(roles) == 2 * len(namespaces), out
    expected = {ns: [('stop', ns, 'plant'), ('exit', ns, 'plant'), ('stop', ns, 'recorder'),
                     ('exit', ns, 'recorder')] for ns in namespaces}
    order = [sequence[k][1] for k in range(0, len(sequence), 4)]
    assert sorted(order) == namespaces and sequence == [
        step for ns in order for step in expected[ns]], (
        f'plants and recorders not stopped one at a time, plant before recorder: {sequence}\n'
        f'{out}')


def check_launch_bags(result, run_dir, simulated):
    """Every bag of one launch complete and lossless, each recorder stopped after its plant;
    namespace -> bag path."""
    out = launched(result)
    check_stop_order(out)
    bags = bags_closed(out)
    steps, commands, program = plant_steps(out), commands_published(out), programs(out)
    assert bags and set(bags) == set(steps), out
    ended = set(re.findall(r'\[([\w.]+)\.valve_command\]: program ended at t', out))
    cut = sorted(set(bags) - ended)
    assert not cut, (f'the valve program of {", ".join(cut)} did not end: the launch ended '
                     f'before it (another node exited first)\n{out}')
    for namespace, path in bags.items():
        assert Path(path).parent == run_dir, path
        # (an axis whose valve node was still holding the valve closed after its program when
        # another axis ended the launch has no count of its commands)
        check_bag(path, namespace, steps=steps[namespace] if simulated else None,
                  commands=commands.get(namespace),
                  program=None if simulated else program[namespace])
    return bags


def launch_twice(ws, line, run_dir, env, simulated, check=check_launch_bags):
    """``line`` twice in a row in ``run_dir``: two sets of bags, the first left as it was.

    ``check(result, run_dir, simulated)`` judges one launch; namespace -> bag path.
    """
    first = check(ws.run(line, run_dir, env, LAUNCH_TIMEOUT), run_dir, simulated)
    before = {ns: snapshot(path) for ns, path in first.items()}
    second = check(ws.run(line, run_dir, env, LAUNCH_TIMEOUT), run_dir, simulated)
    assert set(first.values()).isdisjoint(second.values()), (first, second)
    assert {ns: snapshot(path) for ns, path in first.items()} == before
    assert sorted(p.name for p in run_dir.iterdir()) == sorted(
        Path(p).name for p in [*first.values(), *second.values()])
    return first, second


@pytest.mark.exclusive   # real time, lossless: alone on the cores (pytest.ini)
def test_first_launch_after_colcon_build_then_again_in_the_same_directory(
        fresh_workspace, domain, tmp_path):
    """README: ``ros2 launch hydraulic_axis lab_bench.launch.py``, right after the build."""
    assert fresh_workspace.launches == 0
    first, second = launch_twice(fresh_workspace, 'ros2 launch hydraulic_axis lab_bench.launch.py',
                                 tmp_path, domain, simulated=False)
    for bags in (first, second):
        assert list(bags) == ['hydraulic_axis']
        assert BAG_NAME.fullmatch(Path(bags['hydraulic_axis']).name)


def test_lab_bench_simulated_twice_every_step_from_step_0(workspace, domain, tmp_path):
    launch_twice(workspace, 'ros2 launch hydraulic_axis lab_bench.launch.py clock_mode:=simulated',
                 tmp_path, domain, simulated=True)


def test_readme_lab_rig_command_refuses_its_existing_bag(workspace, domain, tmp_path):
    """README: ``... preset:=lab_rig clock_mode:=simulated bag:=/tmp/run``; run twice, the
    second launch's recorder refuses the existing bag and the launch ends, the bag untouched.
    Then doc/ros.md's variant in namespace rig_2."""
    bag = tmp_path / 'run'
    line = (f'ros2 launch hydraulic_axis lab_bench.launch.py preset:=lab_rig '
            f'clock_mode:=simulated bag:={bag}')
    first = check_launch_bags(workspace.run(line, tmp_path, domain, LAUNCH_TIMEOUT), tmp_path,
                              simulated=True)
    assert first == {'hydraulic_axis': str(bag)}
    assert 'supply_pressure' in check_bag(bag, 'hydraulic_axis')   # lab_rig: pump supply
    before = snapshot(bag)
    again = workspace.run(line, tmp_path, domain, LAUNCH_TIMEOUT)
    assert not again.leftover, again.output
    # refused by the launch file before any node starts (hydraulic_axis.ros.launch_checks)
    assert again.returncode == 1, again.output
    refusals = [line for line in again.output.splitlines() if str(bag) in line
                and 'exists' in line and '[ERROR] [launch]' in line]
    assert len(refusals) == 1, again.output
    assert 'process started' not in again.output, again.output
    assert 'Traceback' not in again.output, again.output
    assert snapshot(bag) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ['run']

    rig = tmp_path / 'lab_rig_run'
    result = workspace.run(
        'ros2 launch hydraulic_axis lab_bench.launch.py preset:=lab_rig clock_mode:=simulated '
        f'namespace:=rig_2 bag:={rig}', tmp_path, domain, LAUNCH_TIMEOUT)
    assert check_launch_bags(result, tmp_path, simulated=True) == {'rig_2': str(rig)}


@pytest.mark.exclusive   # real time, lossless: alone on the cores (pytest.ini)
def test_two_axes_realtime_twice(workspace, domain, tmp_path):
    first, second = launch_twice(workspace, 'ros2 launch hydraulic_axis two_axes.launch.py',
                                 tmp_path, domain, simulated=False)
    for bags in (first, second):
        assert sorted(bags) == ['axis_1', 'axis_2']
        stamp = Path(bags['axis_1']).name[:-len('_axis_1')]
        assert BAG_NAME.fullmatch(stamp) and Path(bags['axis_2']).name == f'{stamp}_axis_2'


def test_two_axes_simulated_twice_every_step_from_step_0(workspace, domain, tmp_path):
    first, second = launch_twice(
        workspace, 'ros2 launch hydraulic_axis two_axes.launch.py clock_mode:=simulated',
        tmp_path, domain, simulated=True)
    for bags in (first, second):
        assert sorted(bags) == ['axis_1', 'axis_2']


@pytest.mark.exclusive   # real time, lossless: alone on the cores (pytest.ini)
def test_two_axes_named_axes_and_presets(workspace, domain, tmp_path):
    """doc/ros.md: ``two_axes.launch.py axis_1:=left axis_2:=right preset_2:=lab_rig bag:=...``"""
    prefix = tmp_path / 'two_axes'
    result = workspace.run(
        f'ros2 launch hydraulic_axis two_axes.launch.py axis_1:=left axis_2:=right '
        f'preset_2:=lab_rig bag:={prefix}', tmp_path, domain, LAUNCH_TIMEOUT)
    bags = check_launch_bags(result, tmp_path, simulated=False)
    assert bags == {'left': f'{prefix}_left', 'right': f'{prefix}_right'}
    assert 'supply_pressure' not in check_bag(bags['left'], 'left')
    assert 'supply_pressure' in check_bag(bags['right'], 'right')


def test_launch_arguments_listed(workspace, domain, tmp_path):
    """doc/ros.md: ``ros2 launch hydraulic_axis lab_bench.launch.py -s``."""
    result = workspace.run('ros2 launch hydraulic_axis lab_bench.launch.py -s', tmp_path,
                           domain, 60)
    assert result.returncode == 0, result.output
    listed = re.findall(r"^\s+'(\w+)':", result.output, re.M)
    assert listed == ['namespace', 'preset', 'clock_mode', 'clock_owner', 'clock_followers',
                      'controller', 'repetitions', 'direction', 'thread_priority', 'stop_after',
                      'bag', 'end_with_program'], result.output
    assert "(default: 'realtime')" in result.output
    result = workspace.run('ros2 launch hydraulic_axis two_axes.launch.py -s', tmp_path,
                           domain, 60)
    assert result.returncode == 0, result.output
    assert set(re.findall(r"^\s+'(\w+)':", result.output, re.M)) == {
        'bag', 'clock_mode', 'axis_1', 'preset_1', 'axis_2', 'preset_2', 'repetitions',
        'direction', 'thread_priority'}, result.output


def test_installed_launch_files_with_the_real_launch_api(workspace, monkeypatch):
    """Both installed launch files build their launch descriptions with launch / launch_ros."""
    import launch
    from launch.launch_description_sources import get_launch_description_from_python_launch_file

    monkeypatch.setenv('AMENT_PREFIX_PATH',
                       f'{workspace.install / "hydraulic_axis"}{os.pathsep}{sys.prefix}')
    lab_bench = get_launch_description_from_python_launch_file(
        str(workspace.share / 'launch' / 'lab_bench.launch.py'))
    assert isinstance(lab_bench, launch.LaunchDescription)
    assert {a.name for a in lab_bench.get_launch_arguments()} == {
        'namespace', 'preset', 'clock_mode', 'clock_owner', 'clock_followers', 'controller',
        'stop_after', 'bag', 'end_with_program', 'repetitions', 'direction', 'thread_priority'}
    two_axes = get_launch_description_from_python_launch_file(
        str(workspace.share / 'launch' / 'two_axes.launch.py'))
    assert {a.name for a in two_axes.get_launch_arguments()} >= {
        'bag', 'clock_mode', 'axis_1', 'axis_2', 'preset_1', 'preset_2'}


def test_ros2_pkg_finds_the_installed_package(workspace, domain, tmp_path):
    result = workspace.run('ros2 pkg prefix hydraulic_axis', tmp_path, domain, 60)
    assert (result.returncode, result.output.strip()) == (
        0, str(workspace.install / 'hydraulic_axis'))
    result = workspace.run('ros2 pkg executables hydraulic_axis', tmp_path, domain, 60)
    assert result.returncode == 0, result.output
    assert set(result.output.split()) >= {'hydraulic_axis', 'plant_node', 'valve_command_node',
                                          'recorder_node', 'position_controller_node'}
    # doc/ros.md names every executable `ros2 pkg executables` lists (issue 29, point 10)
    listed = set(result.output.split()) - {'hydraulic_axis'}
    page = (Path(__file__).resolve().parents[1] / 'doc' / 'ros.md').read_text()
    named = page[page.index('Executables ('):].split('\n\n')[0]
    assert all(f'`{name}`' in named for name in listed), (listed, named)
    assert 'these six' in named and len(listed) == 6, (listed, named)


def test_ros2_run_the_nodes_and_talk_to_them_with_the_cli(workspace, domain):
    """doc/ros.md's ``ros2 run`` commands (plant with the installed preset, valve program,
    recorder), then ``ros2 param describe/set/get``, ``ros2 topic hz`` and ``ros2 topic echo
    --once`` on the plant's outputs, ``ros2 service call`` on the plant and the recorder, and
    Ctrl-C in each terminal."""
    ws, cwd = workspace, workspace.root
    ns = '--ros-args -r __ns:=/hydraulic_axis'
    recorder = ws.start(f'ros2 run hydraulic_axis recorder_node {ns} -p output:=my_bag', cwd,
                        domain)
    plant = ws.start(
        f'ros2 run hydraulic_axis plant_node {ns} --params-file '
        'install/hydraulic_axis/share/hydraulic_axis/config/paper_simulation.yaml', cwd, domain)
    valve = None
    try:
        recorder.wait_for_output(r'recording into', LAUNCH_TIMEOUT)
        plant.wait_for_output(r'plant ready', LAUNCH_TIMEOUT)
        valve = ws.start(f'ros2 run hydraulic_axis valve_command_node {ns}', cwd, domain)
        valve.wait_for_output(r'program started', 60)

        def cli(line, timeout=60):
            result = ws.run(line, cwd, domain, timeout)
            assert result.returncode == 0 and not result.leftover, (line, result.output)
            return result.output

        param = 'ros2 param {} --no-daemon --timeout 20 /hydraulic_axis/plant'.format
        out = cli(f'{param("describe")} supply.pressure supply.mode')
        assert 'Parameter name: supply.pressure\n  Type: double\n  Description: constant ' \
               'supply pressure p_S (constant mode) [Pa]' in out, out
        assert 'Min value: 100000.0\n    Max value: 100000000.0' in out, out
        assert re.search(r'Parameter name: supply.mode\n  Type: string\n.*\n  Constraints:\n'
                         r'    Read only: true', out), out
        out = cli(f'{param("set")} supply.pressure 15000000.0')
        assert out.strip() == 'Set parameter successful', out
        out = cli(f'{param("get")} supply.pressure')
        assert out.strip() == 'Double value is: 15000000.0', out
        for value, reason in (('supply.mode pump', 'read-only'),
                              ('supply.pressure 1.0', 'range')):
            out = cli(f'{param("set")} {value}')
            assert out.startswith('Setting parameter failed') and reason in out, out
        out = cli(f'{param("get")} supply.pressure')
        assert out.strip() == 'Double value is: 15000000.0', out

        import yaml
        out = cli('ros2 topic echo --once --no-daemon /hydraulic_axis/pressure_a '
                  'sensor_msgs/msg/FluidPressure')
        msg = yaml.safe_load(out.split('---')[0])
        assert msg['header']['frame_id'] == 'port_a', out
        assert msg['fluid_pressure'] > 101325.0 * 0.5, out   # absolute [Pa]
        out = cli('ros2 topic echo --once --no-daemon /hydraulic_axis/joint_states '
                  'sensor_msgs/msg/JointState')
        msg = yaml.safe_load(out.split('---')[0])
        assert msg['name'] == ['piston'] and len(msg['position']) == 1, out

        hz = ws.start('ros2 topic hz /hydraulic_axis/joint_states', cwd, domain)
        hz.wait_for_output(r'average rate: [\d.]+', 60)
        found = hz.wait_for_output(r'average rate: ([\d.]+)\n?', 60)
        hz_result = hz.interrupt()
        rates = [float(r) for r in re.findall(r'average rate: ([\d.]+)', hz_result.output)]
        assert rates and all(r > 0 for r in rates), (found, hz_result.output)

        out = cli('ros2 service call /hydraulic_axis/plant/reset std_srvs/srv/Trigger')
        assert 'std_srvs.srv.Trigger_Response(success=True' in out, out
        plant.wait_for_output(r'reset: plant back to its initial state', 30)
        out = cli('ros2 service call /hydraulic_axis/recorder/split std_srvs/srv/Trigger')
        assert 'std_srvs.srv.Trigger_Response(success=True' in out, out
    finally:
        stopped = {name: proc.interrupt() for name, proc in
                   (('valve', valve), ('plant', plant), ('recorder', recorder)) if proc}
    for name, result in stopped.items():
        assert result.returncode == 0 and not result.leftover, (name, result.output)
        assert 'Traceback' not in result.output, (name, result.output)
    bag = cwd / 'my_bag'
    from hydraulic_axis.bag import open_bag
    assert len(open_bag(bag).files) == 2   # split once
    try:
        # started by hand in real time: the plant's first steps may precede the recorder's
        # subscription, and a loaded machine may lose samples in transport; the bag must say
        # exactly what is missing
        counts = check_bag(bag, 'hydraulic_axis', said=True)
    except AssertionError as exc:
        raise AssertionError(f'{exc}\n' + '\n'.join(r.output for r in stopped.values())) from None
    assert counts['joint_states'] > 0


def test_readme_position_control_commands(workspace, domain):
    """README: ``ros2 run`` the plant and position_controller_node, then ``ros2 topic pub --once
    .../joint_commands ... position: [0.1]`` takes the piston to 100 mm and holds it there."""
    from sensor_msgs.msg import JointState

    from hydraulic_axis.testing import Observer, stamp_ns

    ws, cwd = workspace, workspace.root
    ns = '--ros-args -r __ns:=/hydraulic_axis'
    with Observer(namespace='/hydraulic_axis') as obs:
        obs.subscribe('joint_states', JointState)
        plant = ws.start(f'ros2 run hydraulic_axis plant_node {ns}', cwd, domain)
        controller = ws.start(f'ros2 run hydraulic_axis position_controller_node {ns}', cwd,
                              domain)
        try:
            plant.wait_for_output(r'plant ready', LAUNCH_TIMEOUT)
            obs.wait_for_publishers('joint_states', timeout=60)
            obs.wait_for_subscribers('joint_commands', timeout=60)
            result = ws.run('ros2 topic pub --once /hydraulic_axis/joint_commands '
                            'sensor_msgs/msg/JointState "{name: [piston], position: [0.1]}"',
                            cwd, domain, 60)
            assert result.returncode == 0 and not result.leftover, result.output
            sent = max(stamp_ns(m) for m in obs.values('joint_states'))
            # wall-clock limit against a hang only; the judgement below is in plant time
            there = obs.wait_for('joint_states', lambda m: abs(m.position[0] - 0.1) < 0.003,
                                 timeout=120)
            reached = stamp_ns(there)
            obs.wait_for('joint_states', lambda m: stamp_ns(m) >= reached + 500 * 1_000_000,
                         timeout=120)
        finally:
            stopped = {'controller': controller.interrupt(), 'plant': plant.interrupt()}
    for name, result in stopped.items():
        assert result.returncode == 0 and not result.leftover, (name, result.output)
    assert (reached - sent) * 1e-9 < 2.0, 'not at 100 mm within 2 s of plant time'
    held = [m.position[0] for m in obs.values('joint_states')
            if reached <= stamp_ns(m) <= reached + 500 * 1_000_000]
    assert len(held) >= 500 and max(abs(x - 0.1) for x in held) < 0.003, (min(held), max(held))


def test_two_plants_by_hand_under_one_simulated_clock(workspace, domain):
    """doc/ros.md "Several axes under one simulated clock", by hand: the follower plant, the
    owner told to wait for it, one valve program per axis; Ctrl-C ends each with status 0."""
    ws, cwd = workspace, workspace.root
    procs = {}
    try:
        procs['plant2'] = ws.start('ros2 run hydraulic_axis plant_node --ros-args -r '
                                   '__ns:=/axis2 -p clock_mode:=simulated -p clock_owner:=false',
                                   cwd, domain)
        procs['plant1'] = ws.start('ros2 run hydraulic_axis plant_node --ros-args -r '
                                   '__ns:=/axis1 -p clock_mode:=simulated -p clock_followers:=1',
                                   cwd, domain)
        for axis in ('axis1', 'axis2'):
            procs[f'valve_{axis}'] = ws.start(
                f'ros2 run hydraulic_axis valve_command_node --ros-args -r __ns:=/{axis} '
                '-p use_sim_time:=true', cwd, domain)
        procs['plant1'].wait_for_output(
            r'1 valve_command publisher\(s\), 1 follower plant\(s\): simulated time runs',
            LAUNCH_TIMEOUT)
        for axis in ('axis1', 'axis2'):
            procs[f'valve_{axis}'].wait_for_output(r'program ended at t = 2.000 s', 120)
    finally:
        stopped = {name: proc.interrupt() for name, proc in reversed(procs.items())}
    for name, result in stopped.items():
        assert result.returncode == 0 and not result.leftover, (name, result.output)
        assert 'Traceback' not in result.output, (name, result.output)
    steps = {name: plant_steps(stopped[name].output) for name in ('plant1', 'plant2')}
    assert set(steps['plant1']) == {'axis1'} and set(steps['plant2']) == {'axis2'}, steps
    # in lockstep: the follower never more than one sync period (20 steps) from the owner
    assert abs(steps['plant1']['axis1'] - steps['plant2']['axis2']) <= 20, steps


def check_axes_launch(result, run_dir, simulated):
    """One ``axes.launch.py`` under the simulated clock: its one bag (the two axes of
    config/axes_lab_rig.yaml and the supply) complete from step 0; namespace -> bag path."""
    from hydraulic_axis.bag import open_bag

    assert simulated
    out = launched(result)
    closed = bags_closed(out)
    assert list(closed) == ['hydraulic_axis'], out
    bag = Path(closed['hydraulic_axis'])
    assert bag.parent == run_dir and BAG_NAME.fullmatch(bag.name), bag
    steps = plant_steps(out)['hydraulic_axis']
    assert steps >= 4500, out   # the last program ends at 4.0 s, the run 0.5 s later
    opened = open_bag(bag)
    counts = {name: info.count for name, info in opened.topics.items()}
    for axis in ('axis_1', 'axis_2'):
        for topic in ('joint_states', 'pressure_a', 'pressure_b', 'flow_a', 'flow_b'):
            assert counts[f'/hydraulic_axis/{axis}/{topic}'] == steps, (axis, topic, counts)
        assert counts[f'/hydraulic_axis/{axis}/valve_command'] > 0
    for topic in ('supply_pressure', 'pump_flow', 'relief_flow', 'centre_flow', 'supply_flow'):
        assert counts[f'/hydraulic_axis/{topic}'] == steps, (topic, counts)
    assert opened.complete and opened.losses().total == 0, opened.losses().describe()
    # the axis whose program ends last ended the run; the other valve node was stopped after
    # the plant had exited, one process at a time
    assert re.search(r'axis_2\.valve_command\]: done: \d+ commands published', out), out
    return closed


def test_axes_launch_simulated_twice_every_axis_and_the_supply_from_step_0(
        workspace, domain, tmp_path):
    """README: ``ros2 launch hydraulic_axis axes.launch.py clock_mode:=simulated`` as written,
    twice in a row in one directory: one plant process with the two axes of
    config/axes_lab_rig.yaml on one pump, a valve node per axis; each launch records its own
    bag under the default name (``rosbag2_<UTC time>``), complete from step 0, and the second
    leaves the first as it was."""
    launch_twice(workspace, 'ros2 launch hydraulic_axis axes.launch.py clock_mode:=simulated',
                 tmp_path, domain, simulated=True, check=check_axes_launch)


def test_axes_launch_refuses_a_bad_axes_file(workspace, domain, tmp_path):
    bad = tmp_path / 'axes.yaml'
    bad.write_text('axes:\n  - {name: boom, preset: no_such_preset}\n')
    result = workspace.run(f'ros2 launch hydraulic_axis axes.launch.py axes_file:={bad}',
                           tmp_path, domain, LAUNCH_TIMEOUT)
    assert result.returncode == 1, result.output
    assert 'no_such_preset' in result.output and 'Traceback' not in result.output
    assert 'plant_with_recorder' not in result.output.replace('axes.launch.py', '')


@pytest.mark.exclusive   # real time, lossless: alone on the cores (pytest.ini)
def test_axes_launch_realtime_every_axis_on_the_grid(workspace, domain, tmp_path):
    """``ros2 launch hydraulic_axis axes.launch.py`` as its docstring gives it (real time): every
    axis's and the supply's per-step topics on an unbroken 1 ms grid, nothing lost, each axis's
    stamps reaching its program's end (the plant stops after the last program has ended)."""
    import numpy as np

    from hydraulic_axis.bag import open_bag
    from hydraulic_axis.bag.losses import header_stamps

    bag = tmp_path / 'axes_bag'
    out = launched(workspace.run(f'ros2 launch hydraulic_axis axes.launch.py bag:={bag}',
                                 tmp_path, domain, LAUNCH_TIMEOUT))
    opened = open_bag(bag)
    assert opened.complete and opened.losses().total == 0, opened.losses().describe()
    starts = programs(out)
    assert sorted(starts) == ['hydraulic_axis.axis_1', 'hydraulic_axis.axis_2'], out
    for topic in ('axis_1/joint_states', 'axis_2/joint_states', 'joint_states',
                  'supply_pressure'):
        stamps = header_stamps(opened.read_topic(f'/hydraulic_axis/{topic}').data)
        assert len(stamps) > 1000 and np.all(np.diff(stamps) == 1_000_000), topic
    for namespace, (start, _, end) in starts.items():
        axis = namespace.split('.')[-1]
        stamps = header_stamps(opened.read_topic(f'/hydraulic_axis/{axis}/joint_states').data)
        assert stamps[-1] * 1e-9 >= start + end, (axis, stamps[-1] * 1e-9, start, end)
