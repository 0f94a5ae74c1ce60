# ros2_control for the simulated axis behind joint_state_topic_hardware_interface/JointStateTopicSystem
# (URDF: config/hydraulic_axis_ros2_control.urdf; how to run it: doc/servo.md, "The axis behind ros2_control").
# The hardware plugin publishes the joint_trajectory_controller's position command on
# /hydraulic_axis/joint_commands and reads /hydraulic_axis/joint_states; position_controller_node
# closes the valve loop at 1 kHz beside it.
controller_manager:
  ros__parameters:
    update_rate: 100  # [Hz] the hydraulic position loop itself runs at 1 kHz in position_controller_node

    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster

    joint_trajectory_controller:
      type: joint_trajectory_controller/JointTrajectoryController

joint_trajectory_controller:
  ros__parameters:
    joints:
      - piston
    command_interfaces:
      - position
    state_interfaces:
      - position
      - velocity
    interpolation_method: splines
    state_publish_rate: 100.0  # [Hz]
    action_monitor_rate: 20.0  # [Hz]
    allow_partial_joints_goal: false
    constraints:
      stopped_velocity_tolerance: 0.01  # [m/s]
      goal_time: 0.5  # [s] the axis may arrive this long after the trajectory's end
      piston:
        trajectory: 0.0  # [m] 0 = no path tolerance (the valve saturates on fast segments)
        goal: 0.002  # [m] as the closed loop is tested to reach
