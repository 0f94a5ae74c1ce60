# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Controllers composed with the plant (plant parameter ``controller``): the same trajectory as
across processes, lossless in the bag, and in real time the command of a state applied to the
very next step.

Real processes over DDS in an isolated domain; bags read back from disk; no wall-time assertion.
"""

import json

from builtin_interfaces.msg import Time
import numpy as np
from rclpy.qos import qos_profile_sensor_data
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from hydraulic_axis.bag import Bag
from hydraulic_axis.controller.position import (closed_loop, full_opening_velocities, Gains,
                                                gains_for_valve, PositionLaw, Trajectory,
                                                TrajectoryPoint)
from hydraulic_axis.model import load_preset
from hydraulic_axis.testing import (isolated_domain, NodeProcess, Observer, plant_topics,
                                    stamp_ns, wait_for)

START = 60.0     # [s] a cold start compiles the model kernel
NS = '/hydraulic_axis'
STOP = 1.2       # [s] simulated
STEP_AT = 0.2    # [s] simulated: the 100 mm step of the trajectory test
EXAMPLE = 'hydraulic_axis.nodes.example_controller:ExampleController'
OUTPUTS = {**plant_topics(), 'valve_state': JointState}


def _plant(env, out, *params):
    """plant_with_recorder under the simulated clock, lockstep 1 ms, ending at STOP."""
    ros_args = ['-r', f'__ns:={NS}', '-p', f'output:={out / "bag"}',
                '-p', f'stats_file:={out / "stats.json"}', '-p', 'clock_mode:=simulated',
                '-p', 'sync_period:=0.001', '-p', f'stop_after:={STOP}']
    for param in params:
        ros_args += ['-p', param]
    return NodeProcess('plant_with_recorder', env=env, ros_args=ros_args, log_dir=out)


def _step_trajectory():
    msg = JointTrajectory(joint_names=['piston'])
    msg.header.stamp = Time(nanosec=int(STEP_AT * 1e9))
    msg.points = [JointTrajectoryPoint(positions=[0.1])]
    return msg


def _traces(out):
    """(joint_states CDR list, valve_command CDR list, stats) of a run's bag."""
    bag = Bag(out / 'bag')
    assert bag.losses().total == 0
    data = bag.read_topics([f'{NS}/joint_states', f'{NS}/valve_command'])
    stats = json.loads((out / 'stats.json').read_text())
    return (data[f'{NS}/joint_states'].data, data[f'{NS}/valve_command'].data, stats)


def _publish_acknowledged(obs, pub, msg, reader='position_controller'):
    """Publish once the controller (node ``reader``) matched, and wait until it acknowledged: in
    its queue before simulated time may run (a reader whose side of the match came late would
    miss it). Matched means the controller's subscription is in the graph and this publisher
    has matched every subscription there: the recorder records the topic too, and a count of
    one could be the recorder alone (the trajectory acknowledged by the recorder, then lost
    for a controller matched after it; seen under load)."""
    from rclpy.duration import Duration

    topic = pub.topic_name

    def controller_matched():
        infos = obs.node.get_subscriptions_info_by_topic(topic)
        return (any(info.node_name == reader for info in infos)
                and pub.get_subscription_count() >= len(infos))

    wait_for(controller_matched, START, what=f'{reader} matched on {topic}')
    pub.publish(msg)
    wait_for(lambda: pub.wait_for_all_acked(Duration(seconds=0.1)), START,
             what='the trajectory acknowledged by the controller')


def _run_separate(tmp_path, controller):
    out = tmp_path / 'separate'
    out.mkdir()
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        pub = obs.publisher('joint_trajectory', JointTrajectory)
        plant = _plant(env, out)
        try:
            if controller == 'position_controller':
                # time runs once the controller answers /clock 0: after the trajectory is out
                # (subscribers of valve_command: the plant, its recorder, this observer)
                ctl = NodeProcess('position_controller_node', env=env, log_dir=out, ros_args=[
                    '-r', f'__ns:={NS}', '-p', 'use_sim_time:=true',
                    '-p', 'wait_for_subscribers:=3'])
                _publish_acknowledged(obs, pub, _step_trajectory())
                obs.subscribe('valve_command', Float64)
            else:
                ctl = NodeProcess('python', env=env, log_dir=out, args=[
                    '-m', controller.split(':')[0]], ros_args=[
                    '-r', f'__ns:={NS}', '-p', 'use_sim_time:=true'])
            assert plant.wait(timeout=10 * START) == 0, plant.output()
        finally:
            plant.stop()
            ctl.stop()
    return _traces(out)


def _run_composed(tmp_path, controller):
    out = tmp_path / 'composed'
    out.mkdir()
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        pub = obs.publisher('joint_trajectory', JointTrajectory)
        # time is held at 0 until every output has a subscriber besides the recorder: this
        # observer's, made once the trajectory is out (best effort: not waited for)
        # a reliable reader of the commands in another process: flow-controlled, loses none
        obs.subscribe('valve_command', Float64)
        plant = _plant(env, out, f'controller:={controller}', 'sync_min_subscribers:=2')
        try:
            if controller == 'position_controller':
                _publish_acknowledged(obs, pub, _step_trajectory())
            for topic, msg_type in OUTPUTS.items():
                obs.subscribe(topic, msg_type, qos=qos_profile_sensor_data)
            assert plant.wait(timeout=10 * START) == 0, plant.output()
            wait_for(lambda: obs.count('valve_command') >= STOP * 1000 + 1, START,
                     what='every command through DDS')
        finally:
            plant.stop()
        over_dds = [m.msg.data for m in obs.messages('valve_command')]
    states, commands, stats = _traces(out)
    assert over_dds == [deserialize_message(d, Float64).data for d in commands]
    assert stats['controller_ack_timeouts'] == 0
    return states, commands, stats


def _positions(states):
    return np.array([deserialize_message(d, JointState).position[0] for d in states])


def test_position_controller_composed_equals_separate_processes_and_offline(tmp_path):
    """A 100 mm step at 0.2 s: the same bytes in both bags, 1e-9 m from the offline loop."""
    states_s, commands_s, stats_s = _run_separate(tmp_path, 'position_controller')
    states_c, commands_c, stats_c = _run_composed(tmp_path, 'position_controller')
    steps = stats_c['steps']
    assert steps == stats_s['steps'] == round(STOP * 1000) + 1
    assert stats_c['controller'] == 'position_controller'
    assert stats_c['controller_commands'] == steps and stats_c['sync_timeouts'] == 0
    assert stats_c['controller_unanswered_clocks'] == 0
    # lossless: every step and every command in the composed bag
    assert len(states_c) == steps and len(commands_c) == steps
    assert states_c == states_s
    n = min(len(commands_s), steps) - 1   # across processes the last answer may come late
    assert n >= steps - 2 and commands_c[:n] == commands_s[:n]
    x = _positions(states_c)
    assert x[-1] > 0.09    # the step happened
    params = load_preset('paper_simulation')
    law = PositionLaw(gains_for_valve(Gains(), params), *full_opening_velocities(params))
    ref = Trajectory(STEP_AT, (0.0, 0.0, 0.0), [TrajectoryPoint(0.0, 0.1)])
    offline = closed_loop(params, law, ref, STOP)
    assert np.max(np.abs(offline.x - x)) < 1e-9


def test_own_controller_composed_equals_separate_process(tmp_path):
    """``module:Class`` of plain rclpy callbacks: the same bag composed as run on its own."""
    states_s, commands_s, stats_s = _run_separate(tmp_path, EXAMPLE)
    states_c, commands_c, stats_c = _run_composed(tmp_path, EXAMPLE)
    steps = stats_c['steps']
    assert len(states_c) == len(states_s) == steps
    assert stats_c['controller_commands'] == steps == len(commands_c)
    assert states_c == states_s
    assert commands_c[:steps - 1] == commands_s[:steps - 1]
    x = _positions(states_c)
    assert abs(x[-1] - 0.1) < 0.01   # kp 20/m: moves to the 0.1 m target


def test_realtime_composed_command_applied_at_the_next_step(tmp_path):
    """Real time: the command applied from the step stamped t (valve_state) is the one the
    controller computed from the state stamped t (joint_states): no middleware round trip."""
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        obs.subscribe('joint_states', JointState)
        obs.subscribe('valve_state', JointState)
        plant = NodeProcess('plant_node', env=env, log_dir=tmp_path, ros_args=[
            '-r', f'__ns:={NS}', '-p', f'controller:={EXAMPLE}',
            '-p', f'stats_file:={tmp_path / "stats.json"}'])
        try:
            obs.wait_for_count('valve_state', 1000, timeout=START)
        finally:
            assert plant.stop() == 0, plant.output()
        x = {stamp_ns(m): m.position[0] for m in obs.values('joint_states')}
        u = {stamp_ns(m): m.position[0] for m in obs.values('valve_state')}
    both = sorted(set(x) & set(u))
    assert len(both) >= 500
    for t in both:
        assert u[t] == min(max(20.0 * (0.1 - x[t]), -1.0), 1.0), t
    stats = json.loads((tmp_path / 'stats.json').read_text())
    assert stats['controller_commands'] >= stats['steps'] - 1


def test_bad_controller_is_one_line_and_status_2(tmp_path):
    with isolated_domain() as env:
        for spec, text in (('no_such_module_here:Ctl', 'cannot import no_such_module_here'),
                           ('hydraulic_axis.controller.position:Gains',
                            'is not an rclpy Node subclass'),
                           ('position', 'expected position_controller or module:Class'),
                           ('rclpy.node:Node', 'rclpy.node:Node: construction failed')):
            plant = NodeProcess('plant_node', env=env, log_dir=tmp_path, ros_args=[
                '-r', f'__ns:={NS}', '-p', 'clock_mode:=simulated',
                '-p', f'controller:={spec}'])
            status = plant.wait(timeout=START)
            output = plant.output()
            assert status == 2, output
            assert text in output and 'Traceback' not in output, output


def test_servo_experiment_equals_the_offline_loop(tmp_path):
    """``hydraulic-axis servo``: step and trajectory composed, the bag equal to the offline
    loop; a bad preset is one line and status 2."""
    import subprocess

    from hydraulic_axis.testing import executable

    done = subprocess.run([executable('hydraulic-axis'), 'servo', '--out', str(tmp_path / 'run')],
                          capture_output=True, text=True, timeout=20 * START)
    assert done.returncode == 0, done.stdout + done.stderr
    result = json.loads((tmp_path / 'run' / 'servo.json').read_text())
    assert result['max_difference_to_offline_m'] < 1e-9
    assert result['bag_states'] == result['steps'] == 7001 and result['bag_losses'] == 0
    assert 0.3 < result['rise_time_s'] < 0.5 and result['tracking_rms_mm'] < 1.0
    bad = subprocess.run([executable('hydraulic-axis'), 'servo', '--preset', 'no_such',
                          '--out', str(tmp_path / 'bad')], capture_output=True, text=True,
                         timeout=START)
    assert bad.returncode == 2 and 'no_such' in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1 and not (tmp_path / 'bad' / 'bag').exists()
