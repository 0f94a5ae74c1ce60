# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""plant_with_recorder: the plant and the recorder in one process, outputs recorded in memory.

Real processes over DDS in an isolated domain; bags read back from disk; no wall-time assertion.
"""

import json

from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from hydraulic_axis.bag import Bag
from hydraulic_axis.testing import (isolated_domain, NodeProcess, Observer, plant_topics,
                                    stamp_ns, wait_for)

START = 60.0  # [s] a cold start compiles the model kernel
NS = '/hydraulic_axis'


def _composed(env, tmp_path, *params, params_file=None, log_dir=None):
    ros_args = ['-r', f'__ns:={NS}', '-p', f'output:={tmp_path / "bag"}',
                '-p', f'stats_file:={tmp_path / "stats.json"}']
    if params_file is not None:
        ros_args += ['--params-file', str(params_file)]
    for param in params:
        ros_args += ['-p', param]
    return NodeProcess('plant_with_recorder', env=env, ros_args=ros_args, log_dir=log_dir)


def _valve(env, *params):
    ros_args = ['-r', f'__ns:={NS}', '-p', 'shutdown_when_done:=true', '-p', 'hold_time:=0.3',
                '-p', 'wait_for_subscribers:=2', '-p', 'repetitions:=2',
                '-p', 'direction:=alternate']
    for param in params:
        ros_args += ['-p', param]
    return NodeProcess('valve_command_node', env=env, ros_args=ros_args)


def test_simulated_clock_records_every_step_as_published(tmp_path):
    """Every step of every output in the bag, byte for byte what a DDS subscriber received."""
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        for topic, msg_type in plant_topics().items():
            obs.subscribe(topic, msg_type, raw=True)
        obs.subscribe('valve_state', JointState, raw=True)
        # the recorder node alone under the simulated clock (a parameter file's section)
        params = tmp_path / 'params.yaml'
        params.write_text('/**/recorder:\n  ros__parameters:\n    use_sim_time: true\n')
        plant = _composed(env, tmp_path, 'clock_mode:=simulated', 'real_time_factor:=0.0',
                          'sync_min_subscribers:=2', params_file=params)
        try:
            assert obs.get_parameters('recorder', ['use_sim_time'], timeout=START) == {
                'use_sim_time': True}
            assert obs.get_parameters('plant', ['use_sim_time']) == {'use_sim_time': False}
            valve = _valve(env, 'use_sim_time:=true')
            assert valve.wait(timeout=10 * START) == 0, valve.output()
            steps_seen = obs.count('joint_states')
        finally:
            status = plant.stop()
        assert status == 0, plant.output()
        received = [m.msg for m in obs.messages('joint_states')]
    stats = json.loads((tmp_path / 'stats.json').read_text())
    steps = stats['steps']
    assert steps >= 4000 and steps_seen > 0   # 2 pulses and the hold: 4.3 s simulated
    assert stats['ack_timeouts'] == 0 and stats['sync_timeouts'] == 0, stats
    bag = Bag(tmp_path / 'bag')
    assert bag.losses().total == 0
    for topic in list(plant_topics()) + ['valve_state']:
        read = bag.read_topic(f'{NS}/{topic}')
        expected = steps - 1 if topic == 'valve_state' else steps
        assert len(read.data) == expected, (topic, len(read.data), steps)
    joints = bag.read_topic(f'{NS}/joint_states')
    stamps = [stamp_ns(deserialize_message(d, JointState)) for d in joints.data]
    assert stamps == [k * 1_000_000 for k in range(steps)]
    # log time: the simulated time at publication, i.e. the stamp
    assert list(joints.log_time) == stamps
    # the middleware path carried the same bytes (the subscriber held time with the recorder)
    assert received == list(joints.data)[:len(received)] and len(received) == steps
    # the other topics come through subscriptions, as from recorder_node
    commands = bag.read_topic(f'{NS}/valve_command')
    assert len(commands.data) > 0 and '/clock' in bag.topics


def test_recorder_stop_leaves_the_plant_running(tmp_path):
    """~/stop closes the bag and detaches it; the plant steps on; SIGINT exits 0."""
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        obs.subscribe('joint_states', JointState, raw=True)
        plant = _composed(env, tmp_path, 'clock_mode:=realtime')
        try:
            obs.wait_for_count('joint_states', 500, timeout=START)
            response = obs.call(Trigger, f'{NS}/recorder/stop', timeout=START)
            assert response.success, response.message
            assert (tmp_path / 'bag' / 'metadata.yaml').is_file()
            before = obs.count('joint_states')
            obs.wait_for_count('joint_states', before + 500, timeout=START)
            assert plant.alive()
        finally:
            status = plant.stop()
        assert status == 0, plant.output()
    bag = Bag(tmp_path / 'bag')
    assert bag.losses().total == 0
    joints = bag.read_topic(f'{NS}/joint_states')
    stamps = [stamp_ns(deserialize_message(d, JointState)) for d in joints.data]
    assert len(stamps) >= 400
    assert all(b - a == 1_000_000 for a, b in zip(stamps, stamps[1:]))


def test_topics_not_recorded_are_not_held_in_memory(tmp_path):
    """With ``topics`` naming one output, only that one is recorded and the clock runs freely."""
    with isolated_domain() as env:
        plant = _composed(env, tmp_path, 'clock_mode:=simulated', 'real_time_factor:=0.0',
                          'topics:=[joint_states]')
        try:
            valve = _valve(env, 'use_sim_time:=true', 'wait_for_subscribers:=1')
            assert valve.wait(timeout=10 * START) == 0, valve.output()
        finally:
            status = plant.stop()
        assert status == 0, plant.output()
    stats = json.loads((tmp_path / 'stats.json').read_text())
    assert stats['ack_timeouts'] == 0, stats
    bag = Bag(tmp_path / 'bag')
    assert list(bag.topics) == [f'{NS}/joint_states']
    assert len(bag.read_topic(f'{NS}/joint_states').data) == stats['steps']


def test_an_existing_bag_is_refused_with_status_2(tmp_path):
    (tmp_path / 'bag').mkdir()
    (tmp_path / 'bag' / 'metadata.yaml').write_text('rosbag2_bagfile_information: {}\n')
    with isolated_domain() as env:
        plant = _composed(env, tmp_path, 'clock_mode:=realtime')
        status = plant.wait(timeout=START)
        output = plant.output()
    assert status == 2, output
    assert 'output' in output and 'Traceback' not in output
    assert (tmp_path / 'bag' / 'metadata.yaml').read_text() == \
        'rosbag2_bagfile_information: {}\n'


def test_a_full_tap_drops_and_the_recorder_counts_it(tmp_path):
    """Real time: a tap holds at most its limit; the drops reach the bag's loss account."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile
    from rclpy.serialization import serialize_message

    from hydraulic_axis.nodes.plant.tap import OutputTap, tapped
    from hydraulic_axis.nodes.recorder.node import RecorderNode

    bag = tmp_path / 'bag'
    with isolated_domain():
        ctx = rclpy.Context()
        rclpy.init(context=ctx)
        try:
            host = rclpy.create_node('plant', namespace=NS, context=ctx)
            pub = host.create_publisher(JointState, 'joint_states', QoSProfile(depth=10))
            tap = OutputTap({'joint_states': (f'{NS}/joint_states',
                                              'sensor_msgs/msg/JointState')}, max_backlog=100)
            rec = RecorderNode(context=ctx, namespace=NS, drain_timer=False,
                               taps=tap.by_full_name(), parameter_overrides=[
                                   Parameter('output', value=str(bag)),
                                   Parameter('topics', value=['joint_states'])])
            tap.set_limit(10)           # raised to two flow-control windows: 200 messages
            assert tap.topics['joint_states'].limit == 200
            now = [0, 0]
            publish = tapped(pub.handle.publish_raw, tap.topics['joint_states'], now)
            executor = SingleThreadedExecutor(context=ctx)
            executor.add_node(rec)
            executor.add_node(host)
            wait_for(lambda: executor.spin_once(timeout_sec=0.05) or rec.discover()
                     or f'{NS}/joint_states' in rec._writer.topics, 20, what='the topic')
            with pub.handle:
                for i in range(250):       # the recorder does not drain meanwhile
                    now[0] = now[1] = i * 1_000_000
                    msg = JointState(name=['piston'], position=[i * 1e-6])
                    msg.header.stamp.nanosec = i * 1_000_000
                    publish(bytearray(serialize_message(msg)))
            assert tap.topics['joint_states'].dropped == 50
            rec.drain()
            with pub.handle:
                for i in range(250, 300):
                    now[0] = now[1] = i * 1_000_000
                    msg = JointState(name=['piston'], position=[i * 1e-6])
                    msg.header.stamp.nanosec = i * 1_000_000
                    publish(bytearray(serialize_message(msg)))
            rec.close()
            executor.shutdown()
            rec.destroy_node()
            host.destroy_node()
        finally:
            rclpy.try_shutdown(context=ctx)
    read = Bag(bag)
    joints = read.read_topic(f'{NS}/joint_states')
    assert len(joints.data) == 250           # 0..199 and 250..299
    account = read.losses().topics[f'{NS}/joint_states']
    assert account.lost == 50, account
