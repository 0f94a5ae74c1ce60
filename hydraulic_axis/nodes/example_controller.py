# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""A position controller of one's own, in plain rclpy: the example of doc/servo.md.

Runs as a process of its own (``python -m hydraulic_axis.nodes.example_controller --ros-args -r
__ns:=/hydraulic_axis -p use_sim_time:=true``) or composed with the plant (plant parameter
``controller:=hydraulic_axis.nodes.example_controller:ExampleController``); the same code gives the
same trajectory both ways, because it follows the lockstep contract with callbacks only:

- under the simulated clock it answers every ``/clock`` t with exactly one ``valve_command``,
  computed from the joint state stamped t - 1 ms (at t = 0, with no state yet: 0). Across
  processes ``/clock`` t can come before that state, so the answer waits for it; composed, the
  plant delivers the state first and the ``/clock`` callback answers at once;
- in real time (no ``/clock``) it answers every joint state with one command.

The law: valve opening ``kp * (target - x)``, saturated to -1..1 (parameters ``target`` [m],
``kp`` [1/m]).
"""

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
CLOCK = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.TRANSIENT_LOCAL)
STEP_NS = 1_000_000    # the plant's step [ns]


class ExampleController(Node):
    """P position loop on ``joint_states`` -> ``valve_command``, lockstep by callbacks."""

    def __init__(self, **kwargs):
        super().__init__('example_controller', **kwargs)
        self.target = self.declare_parameter('target', 0.1).value
        self.kp = self.declare_parameter('kp', 20.0).value
        self.sim_time = self.get_parameter('use_sim_time').value
        self.pub = self.create_publisher(Float64, 'valve_command', RELIABLE)
        self.create_subscription(JointState, 'joint_states', self.on_state, RELIABLE)
        if self.sim_time:
            self.create_subscription(Clock, '/clock', self.on_clock, CLOCK)
        self.x = None          # position of the newest state [m]
        self.stamp = -1        # its stamp [ns]
        self.waiting = None    # a /clock [ns] not answered yet (its state has not come)

    def on_state(self, msg):
        self.x = msg.position[0]
        self.stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if not self.sim_time:
            self.answer()
        elif self.waiting is not None and self.stamp >= self.waiting - STEP_NS:
            self.answer()

    def on_clock(self, msg):
        self.waiting = msg.clock.sec * 1_000_000_000 + msg.clock.nanosec
        if self.waiting == 0 or self.stamp >= self.waiting - STEP_NS:
            self.answer()

    def answer(self):
        self.waiting = None
        u = 0.0 if self.x is None else self.kp * (self.target - self.x)
        self.pub.publish(Float64(data=min(max(u, -1.0), 1.0)))


def main(args=None):
    rclpy.init(args=args)
    node = ExampleController()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
