# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""A controller of a user's own, for test/test_launch_testing_example.py: a P position loop.

Reads the piston position from ``joint_states`` and publishes ``valve_command`` =
clip(kp * (target - x), -1, 1). Under the plant's simulated clock (``use_sim_time:=true``) it
answers every ``/clock`` message with exactly one command, the lockstep the plant waits for
(README, plant_node "Simulated clock"); in real time it publishes at ``rate``. Exits 0 on
SIGINT / SIGTERM. Run it as ``python3 example_p_controller.py --ros-args -p target:=0.1``.
"""

import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
CLOCK = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.TRANSIENT_LOCAL)


class PController(Node):

    def __init__(self):
        super().__init__('p_controller')
        self.target = self.declare_parameter('target', 0.1).value     # [m]
        self.kp = self.declare_parameter('kp', 20.0).value            # [1/m]
        rate = self.declare_parameter('rate', 100.0).value            # [Hz], real time only
        self.position = None
        self.command = self.create_publisher(Float64, 'valve_command', RELIABLE)
        self.create_subscription(JointState, 'joint_states', self.on_state, RELIABLE)
        if self.get_parameter('use_sim_time').value:
            self.create_subscription(Clock, '/clock', lambda _: self.publish(), CLOCK)
        else:
            self.create_timer(1.0 / rate, self.publish)

    def on_state(self, msg):
        self.position = msg.position[0]

    def publish(self):
        error = 0.0 if self.position is None else self.target - self.position
        self.command.publish(Float64(data=max(-1.0, min(1.0, self.kp * error))))


def main():
    rclpy.init(args=sys.argv)
    node = PController()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
