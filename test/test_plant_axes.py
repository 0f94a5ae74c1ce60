# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Several axes in one plant node on one power unit (``axes``): over DDS, bags read back.

Two axes of the lab rig on its pump, in one ``plant_with_recorder`` process under the simulated
clock, each driven by its own valve_command_node in its namespace: the bag holds every step of
every axis's topics and of the supply's, equal to the offline model (MultiAxisPlant, itself
checked against the coupled reference in test_multi_axis) value for value, and the second axis
moves slower once both move. Bad ``axes`` settings end the node with one line, exit status 2.
"""

import json

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Float64

from hydraulic_axis.bag import Bag
from hydraulic_axis.model import load_preset
from hydraulic_axis.model.multi_axis import axis_arrays, simulate_axes
from hydraulic_axis.model.valve_program import ValveProgram
from hydraulic_axis.paths import config_dir
from hydraulic_axis.ros.conventions import ATMOSPHERIC_PRESSURE
from hydraulic_axis.testing import isolated_domain, NodeProcess, Observer, wait_for

NS = '/hydraulic_axis'
START = 60.0
# axis -> valve program: the first extends from 0.5 s, the second from 1.0 s (both then move)
PROGRAMS = {'boom': dict(start_delay=0.5, on_time=3.0), 'stick': dict(start_delay=1.0,
                                                                      on_time=3.0)}
END = 4.3   # [s] simulated time reached: the boom's valve node ends then (its hold_time)
AXIS_TOPICS = ('joint_states', 'pressure_a', 'pressure_b', 'flow_a', 'flow_b', 'valve_state')
SUPPLY_TOPICS = ('supply_pressure', 'pump_flow', 'relief_flow', 'centre_flow', 'supply_flow')


def _axes_params(tmp_path, **extra):
    lines = ['/**/plant:', '  ros__parameters:', '    axes: [boom, stick]']
    for axis in PROGRAMS:
        lines += [f'    {axis}:', '      preset: lab_rig']
    lines += [f'    {key}: {value}' for key, value in extra.items()]
    path = tmp_path / 'axes.yaml'
    path.write_text('\n'.join(lines) + '\n')
    return path


def _valve(env, axis, log_dir, hold=0.0):
    program = PROGRAMS[axis]
    end = program['start_delay'] + program['on_time'] - hold
    (log_dir / axis).mkdir()
    return NodeProcess('valve_command_node', env=env, log_dir=log_dir / axis, ros_args=[
        '-r', f'__ns:={NS}/{axis}', '-p', 'use_sim_time:=true',
        '-p', f'start_delay:={program["start_delay"]}', '-p', f'on_time:={program["on_time"]}',
        '-p', 'repetitions:=1', '-p', 'shutdown_when_done:=true',
        '-p', f'hold_time:={END - end:g}',
        '-p', 'wait_for_subscribers:=2'])   # the plant and the recorder


def test_two_axes_on_one_pump_in_one_node_record_what_the_model_computes(tmp_path):
    params = _axes_params(tmp_path, clock_mode='simulated', real_time_factor=0.0,
                          stats_file=str(tmp_path / 'stats.json'))
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        obs.subscribe('/diagnostics', DiagnosticArray)
        plant = NodeProcess('plant_with_recorder', env=env, log_dir=tmp_path, ros_args=[
            '-r', f'__ns:={NS}', '--params-file', str(config_dir() / 'lab_rig.yaml'),
            '--params-file', str(params), '-p', f'output:={tmp_path / "bag"}',
            '-p', 'use_sim_time:=true'])
        valves = []
        try:
            valves = [_valve(env, axis, tmp_path, hold) for axis, hold in zip(PROGRAMS,
                                                                              (0.0, 1.0))]
            # the boom's valve node ends at END, and simulated time stops there (the plant
            # waits for a command source of every axis); the others are stopped one by one
            # (two participants destroyed at once can deadlock in Fast DDS 2.14)
            assert valves[0].wait(timeout=10 * START) == 0, valves[0].output()
            wait_for(lambda: any(len(m.status) >= 4 for m in obs.values('/diagnostics')),
                     START, what='/diagnostics of the plant with its axes')
        finally:
            status = plant.stop()
            for valve in valves:
                valve.stop()
        assert status == 0, plant.output()
        diagnostics = obs.values('/diagnostics')
    stats = json.loads((tmp_path / 'stats.json').read_text())
    steps = stats['steps']
    assert steps >= round(END * 1000), stats
    assert stats['sync_timeouts'] == 0 and stats['ack_timeouts'] == 0, stats
    assert stats['axes']['boom']['commands'] > 0 and stats['axes']['stick']['commands'] > 0

    bag = Bag(tmp_path / 'bag')
    assert bag.losses().total == 0
    # nothing lost: every step of every axis's topics and of the supply's
    for axis in PROGRAMS:
        for topic in AXIS_TOPICS:
            expected = steps - 1 if topic == 'valve_state' else steps
            assert len(bag.read_topic(f'{NS}/{axis}/{topic}').data) == expected, (axis, topic)
    for topic in SUPPLY_TOPICS:
        assert len(bag.read_topic(f'{NS}/{topic}').data) == steps, topic
    assert f'{NS}/boom/valve_command' in bag.topics and f'{NS}/supply_pressure' in bag.topics

    # the offline model with the valve programs, step for step
    rig = load_preset('lab_rig')
    programs = [ValveProgram(repetitions=1, **PROGRAMS[axis]) for axis in PROGRAMS]
    rows, supply = simulate_axes([rig, rig], programs, (steps - 1) * 1e-3, supply=rig)
    for axis, samples in zip(PROGRAMS, rows):
        model = axis_arrays(samples)
        joints = [deserialize_message(d, JointState)
                  for d in bag.read_topic(f'{NS}/{axis}/joint_states').data]
        assert {m.name[0] for m in joints} == {axis}
        assert {m.header.frame_id for m in joints} == {f'{axis}/cylinder'}
        x = np.array([m.position[0] for m in joints])
        np.testing.assert_allclose(x, model['x'], rtol=0, atol=1e-12, err_msg=axis)
        p_a = np.array([deserialize_message(d, FluidPressure).fluid_pressure
                        for d in bag.read_topic(f'{NS}/{axis}/pressure_a').data])
        np.testing.assert_allclose(p_a - ATMOSPHERIC_PRESSURE, model['p_a'], rtol=1e-12,
                                   atol=1e-6, err_msg=axis)
    # every joint in one joint_states of the node (what JointStateTopicSystem reads)
    together = [deserialize_message(d, JointState)
                for d in bag.read_topic(f'{NS}/joint_states').data]
    assert len(together) == steps and {tuple(m.name) for m in together} == {('boom', 'stick')}
    for i, samples in enumerate(rows):
        np.testing.assert_allclose([m.position[i] for m in together], axis_arrays(samples)['x'],
                                   rtol=0, atol=1e-12)
    p_s = np.array([deserialize_message(d, FluidPressure).fluid_pressure
                    for d in bag.read_topic(f'{NS}/supply_pressure').data])
    np.testing.assert_allclose(p_s - ATMOSPHERIC_PRESSURE, [s.p_s for s in supply], rtol=1e-12,
                               atol=1e-6)
    drawn = [deserialize_message(d, Float64).data
             for d in bag.read_topic(f'{NS}/supply_flow').data]
    np.testing.assert_allclose(drawn, [s.q_drawn for s in supply], rtol=1e-9, atol=1e-15)

    # the coupling as the bag shows it: the boom alone on the pump (the one-axis model) runs at
    # its full speed until the stick starts at 1.0 s; from then on both share the pump's flow
    # and the boom arrives at the end of its stroke later than it would alone
    boom = np.array([deserialize_message(d, JointState).position[0]
                     for d in bag.read_topic(f'{NS}/boom/joint_states').data])
    alone = axis_arrays(simulate_axes([rig], programs[:1], (steps - 1) * 1e-3)[0][0])['x']
    # (alone: the one-axis pump model; two axes are stepped in coupling intervals, which with
    # the stick closed agree with it to 0.1 mm: test_multi_axis)
    np.testing.assert_allclose(boom[:1001], alone[:1001], rtol=0, atol=1e-4)
    end = 0.99 * rig.cylinder.stroke
    arrived, arrived_alone = np.argmax(boom >= end) * 1e-3, np.argmax(alone >= end) * 1e-3
    assert 0.15 < arrived - arrived_alone < 0.5, (arrived, arrived_alone)

    # /diagnostics: the step loop, one entry per axis (its namespace as hardware_id), the supply
    names = {s.name: s for m in diagnostics for s in m.status}
    assert {'plant: step loop', 'plant: boom', 'plant: stick', 'plant: supply'} <= set(names)
    assert names['plant: boom'].hardware_id == 'hydraulic_axis/boom'
    keys = {v.key.split(' [')[0] for v in names['plant: supply'].values}
    assert {'pressure', 'pump flow', 'flow to the axes'} <= keys


def test_bad_axes_settings_end_the_node_with_one_line(tmp_path):
    cases = [
        (['-p', 'axes:=[boom, boom]'], 'listed twice'),
        (['-p', 'axes:=[boom, 2nd]'], 'not a ROS name token'),
        (['-p', 'axes:=[boom]', '-p', 'boom.preset:=no_such_preset'], 'unknown preset'),
        (['-p', 'axes:=[boom]', '-p', 'joint_name:=other'], 'boom' and '<axis>.joint_name'),
        (['-p', 'axes:=[boom]', '-p', 'stick.preset:=lab_rig'], 'stick.preset'),
        (['-p', 'axes:=[boom, stick]', '-p', 'boom.joint_name:=j', '-p', 'stick.joint_name:=j'],
         'joint of two axes'),
        (['-p', 'axes:=[boom]', '-p', 'boom.cylinder.stroke:=-1.0'], 'boom.'),
    ]
    with isolated_domain() as env:
        for args, expected in cases:
            node = NodeProcess('plant_node', env=env, log_dir=tmp_path, ros_args=args)
            status = node.wait(timeout=START)
            log = node.output()
            assert status == 2, (args, log)
            assert expected in log, (args, log)
            assert 'Traceback' not in log, (args, log)


def test_a_position_controller_composed_for_each_axis(tmp_path):
    """``<axis>.controller: position_controller`` for both axes: each controller is built in its
    axis's namespace, commands its own joint in memory at every step, and brings its axis to its
    own set point while the two share the pump; every command is in the bag."""
    from rclpy.duration import Duration
    from rclpy.qos import qos_profile_sensor_data
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    targets = {'boom': 0.08, 'stick': 0.04}
    stop = 2.0
    params = _axes_params(tmp_path, clock_mode='simulated', sync_period=0.001,
                          stop_after=stop, sync_min_subscribers=2,
                          stats_file=str(tmp_path / 'stats.json'),
                          **{f'{axis}.controller': 'position_controller' for axis in targets})
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        pubs = {axis: obs.publisher(f'{axis}/joint_trajectory', JointTrajectory)
                for axis in targets}
        plant = NodeProcess('plant_with_recorder', env=env, log_dir=tmp_path, ros_args=[
            '-r', f'__ns:={NS}', '--params-file', str(config_dir() / 'lab_rig.yaml'),
            '--params-file', str(params), '-p', f'output:={tmp_path / "bag"}'])
        try:
            for axis, pub in pubs.items():
                # the controller of the axis (not only the recorder) has the trajectory before
                # time runs: time is held at 0 until this observer subscribes to every output
                wait_for(lambda: any(
                    info.node_name == 'position_controller' and
                    info.node_namespace == f'{NS}/{axis}'
                    for info in obs.node.get_subscriptions_info_by_topic(pub.topic_name)),
                    START, what=f'the position controller of {axis}')
                wait_for(lambda: pub.get_subscription_count() >= len(
                    obs.node.get_subscriptions_info_by_topic(pub.topic_name)), START,
                    what=f'{axis}/joint_trajectory matched')
                msg = JointTrajectory(joint_names=[axis])
                msg.points = [JointTrajectoryPoint(positions=[targets[axis]])]
                pub.publish(msg)
                wait_for(lambda: pub.wait_for_all_acked(Duration(seconds=0.1)), START,
                         what=f'the trajectory of {axis} acknowledged')
            for axis in targets:
                for topic in (*AXIS_TOPICS, 'pressure_a_sensor', 'pressure_b_sensor'):
                    obs.subscribe(f'{axis}/{topic}', JointState if topic in (
                        'joint_states', 'valve_state') else Float64 if topic.startswith(
                        'flow') else FluidPressure, qos=qos_profile_sensor_data)
            obs.subscribe('joint_states', JointState, qos=qos_profile_sensor_data)
            for topic in SUPPLY_TOPICS:
                obs.subscribe(topic, FluidPressure if topic == 'supply_pressure' else Float64,
                              qos=qos_profile_sensor_data)
            assert plant.wait(timeout=10 * START) == 0, plant.output()
        finally:
            plant.stop()
        log = plant.output()
    stats = json.loads((tmp_path / 'stats.json').read_text())
    steps = stats['steps']
    assert steps == round(stop * 1000) + 1, stats
    bag = Bag(tmp_path / 'bag')
    assert bag.losses().total == 0
    for axis, target in targets.items():
        assert f'{NS}/{axis}/position_controller' in log, log
        controller = stats['controllers'][axis]
        assert controller['controller_commands'] == steps, controller
        assert controller['controller_unanswered_clocks'] == 0, controller
        assert len(bag.read_topic(f'{NS}/{axis}/valve_command').data) == steps
        joints = bag.read_topic(f'{NS}/{axis}/joint_states').data
        x = deserialize_message(joints[-1], JointState).position[0]
        assert abs(x - target) < 2e-3, (axis, x, target)


def test_parameters_of_an_axis_change_at_run_time_and_mistakes_are_refused(tmp_path):
    """``ros2 param set`` on an axis: taken from the next step; a value the model refuses and
    the node's own model parameters other than the unit's are refused with a reason, and the
    plant steps on."""
    params = _axes_params(tmp_path, stats_file=str(tmp_path / 'stats.json'))
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        obs.subscribe('boom/joint_states', JointState)
        plant = NodeProcess('plant_node', env=env, log_dir=tmp_path, ros_args=[
            '-r', f'__ns:={NS}', '--params-file', str(config_dir() / 'lab_rig.yaml'),
            '--params-file', str(params)])
        try:
            obs.wait_for_count('boom/joint_states', 200, timeout=START)
            assert obs.get_parameters('plant', ['boom.load.mass', 'stick.namespace']) == {
                'boom.load.mass': load_preset('lab_rig').load.mass, 'stick.namespace': 'stick'}
            ok, = obs.set_parameters('plant', {'boom.load.mass': 40.0})
            assert ok.successful, ok.reason
            bad, = obs.set_parameters('plant', {'boom.load.mass': -1.0})
            assert not bad.successful and 'load.mass' in bad.reason, bad.reason
            own, = obs.set_parameters('plant', {'load.mass': 30.0})
            assert not own.successful and '<axis>.load.mass' in own.reason, own.reason
            unit, = obs.set_parameters('plant', {'supply.relief_pressure': 1.5e7})
            assert unit.successful, unit.reason
            before = obs.count('boom/joint_states')
            obs.wait_for_count('boom/joint_states', before + 500, timeout=START)
            assert plant.alive()
        finally:
            status = plant.stop()
        assert status == 0, plant.output()
    log = plant.output()
    assert 'boom.load.mass=40.0' in log and 'Traceback' not in log, log


def test_axes_launch_takes_the_coarsest_sync_grid_of_the_programs_edges():
    from hydraulic_axis.ros.axes_launch import axes_plan, sync_period

    assert axes_plan(config_dir() / 'axes_lab_rig.yaml', config_dir()).plant_values[
        'sync_period'] == 0.1   # edges at 0.5, 1, 3.5, 4 s
    assert sync_period([ValveProgram(start_delay=0.75, on_time=1.5), None]) == 0.05
    assert sync_period([ValveProgram(start_delay=0.5, on_time=1.0, ramp_time=0.1)]) == 0.02
    assert sync_period([ValveProgram(start_delay=0.013, on_time=1.0)]) == 0.02
