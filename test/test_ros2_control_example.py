# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The ros2_control example in config/ and its topic contract, with a stand-in plugin.

ros2_control is not installable here, so the stand-in below does on the wire what
joint_state_topic_hardware_interface/JointStateTopicSystem does (its write() and read()):
publishes sensor_msgs/JointState commands (name and position of each joint, header.stamp =
now) with ``rclcpp::QoS(1)`` (reliable, volatile, depth 1) on ``joint_commands_topic``, only
while the summed |state - command| of the joints exceeds ``trigger_joint_command_threshold``,
and reads ``joint_states_topic`` with the sensor-data QoS. Its topics and threshold are read
from the example URDF, its update rate from the controllers YAML; the command it sends is
what a JointTrajectoryController would give for a one-point position-only goal: a linear ramp
from the start position to the target, then the target held.
"""

import signal
import threading
import time
import xml.etree.ElementTree as ET

from rclpy.qos import qos_profile_sensor_data, QoSProfile
from sensor_msgs.msg import JointState
import yaml

from hydraulic_axis.model import load_preset
from hydraulic_axis.paths import config_dir
from hydraulic_axis.ros.description import axis_urdf, TOPIC_SYSTEM
from hydraulic_axis.testing import isolated_domain, NodeProcess, Observer, start_plant, wait_for

NS = '/hydraulic_axis'
START = 60.0
MOVE = 120.0
URDF = config_dir() / 'hydraulic_axis_ros2_control.urdf'
CONTROLLERS = config_dir() / 'ros2_controllers.yaml'
PLUGIN_PARAMETERS = {'joint_commands_topic', 'joint_states_topic',
                     'trigger_joint_command_threshold', 'sum_wrapped_joint_states'}


def hardware_parameters():
    block = ET.parse(URDF).getroot().find('ros2_control')
    return {p.get('name'): p.text for p in block.find('hardware').findall('param')}


def test_urdf_block_uses_the_plugin_on_the_axis_topics():
    assert URDF.read_text() == axis_urdf(load_preset(), ros2_control=True)
    block = ET.parse(URDF).getroot().find('ros2_control')
    assert block.get('type') == 'system'
    assert block.find('hardware/plugin').text == TOPIC_SYSTEM
    params = hardware_parameters()
    assert set(params) == PLUGIN_PARAMETERS
    assert params['joint_commands_topic'] == f'{NS}/joint_commands'
    assert params['joint_states_topic'] == f'{NS}/joint_states'
    assert params['sum_wrapped_joint_states'] == 'false'
    assert 0.0 < float(params['trigger_joint_command_threshold']) < 0.002
    joint = block.find('joint')
    assert joint.get('name') == 'piston'
    assert [c.get('name') for c in joint.findall('command_interface')] == ['position']
    assert [s.get('name') for s in joint.findall('state_interface')] == \
        ['position', 'velocity', 'effort']


def test_controllers_yaml_puts_a_trajectory_controller_on_the_piston_position():
    data = yaml.safe_load(CONTROLLERS.read_text())
    cm = data['controller_manager']['ros__parameters']
    assert cm['joint_trajectory_controller']['type'] == \
        'joint_trajectory_controller/JointTrajectoryController'
    assert cm['joint_state_broadcaster']['type'] == \
        'joint_state_broadcaster/JointStateBroadcaster'
    jtc = data['joint_trajectory_controller']['ros__parameters']
    assert jtc['joints'] == ['piston'] and jtc['command_interfaces'] == ['position']
    assert set(jtc['state_interfaces']) <= {'position', 'velocity', 'effort'}


class TopicSystemStandIn:
    """JointStateTopicSystem's topic behaviour for one joint, in its own rclpy context."""

    def __init__(self, target, ramp_time, joint='piston'):
        params = hardware_parameters()
        self.commands_topic = params['joint_commands_topic']
        self.states_topic = params['joint_states_topic']
        self.threshold = float(params['trigger_joint_command_threshold'])
        rate = yaml.safe_load(CONTROLLERS.read_text())[
            'controller_manager']['ros__parameters']['update_rate']
        self.period = 1.0 / rate
        self.target = target
        self.ramp_time = ramp_time
        self.joint = joint
        self.published = 0
        self.state = None
        self.converged_at = None   # number of commands published when it first converged
        self._stop = threading.Event()

    def __enter__(self):
        import rclpy
        from rclpy.signals import SignalHandlerOptions

        from hydraulic_axis.ros.util import rclpy_init

        self.context = rclpy.Context()
        rclpy_init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node('topic_based_system', context=self.context)
        self.pub = self.node.create_publisher(JointState, self.commands_topic, QoSProfile(depth=1))
        self.sub = self.node.create_subscription(JointState, self.states_topic, self._on_state,
                                                 qos_profile_sensor_data)
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()
        return self

    def __exit__(self, *exc):
        import rclpy
        self._stop.set()
        self.thread.join(timeout=5.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def _on_state(self, msg):
        if self.joint in msg.name:
            self.state = msg.position[list(msg.name).index(self.joint)]

    def _loop(self):
        from rclpy.executors import SingleThreadedExecutor
        executor = SingleThreadedExecutor(context=self.context)
        executor.add_node(self.node)
        start = start_position = None
        next_update = time.monotonic()
        while not self._stop.is_set():
            executor.spin_once(timeout_sec=max(next_update - time.monotonic(), 0.0))
            if time.monotonic() < next_update:
                continue
            next_update += self.period
            if self.state is None or self.pub.get_subscription_count() == 0:
                continue
            if start is None:
                start, start_position = time.monotonic(), self.state
            s = min((time.monotonic() - start) / self.ramp_time, 1.0)
            command = start_position + s * (self.target - start_position)
            if abs(self.state - command) <= self.threshold:      # write(): nothing to send
                if s >= 1.0 and self.converged_at is None:
                    self.converged_at = self.published
                continue
            msg = JointState(name=[self.joint], position=[command])
            msg.header.stamp = self.node.get_clock().now().to_msg()
            self.pub.publish(msg)
            self.published += 1


def test_stand_in_drives_the_axis_to_a_target_and_it_stays_when_commands_stop():
    target = 0.15
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        obs.subscribe('joint_states', JointState, qos=qos_profile_sensor_data)
        with start_plant(env) as plant, \
                NodeProcess('position_controller_node',
                            ros_args=['-r', f'__ns:={NS}'], env=env) as ctl:
            obs.wait_for_count('joint_states', 100, timeout=START)
            obs.wait_for_publishers('valve_command', timeout=START)
            obs.wait_for_subscribers('joint_commands', timeout=START)
            with TopicSystemStandIn(target, ramp_time=1.0) as system:
                wait_for(lambda: system.converged_at is not None, MOVE,
                         what='the stand-in to stop sending (converged)')
                sent = system.published
                obs.clear('joint_states')
                obs.wait_for_count('joint_states', 1500, timeout=MOVE)
                held = [m.position[0] for m in obs.values('joint_states')]
                resent = system.published - sent
            assert ctl.stop(signal.SIGINT) == 0
            assert plant.stop(signal.SIGINT) == 0
        assert sent > 50        # it drove the ramp by commands ...
        assert resent == 0      # ... and none were needed to hold the target
        assert max(abs(x - target) for x in held) < 0.002, (min(held), max(held))
