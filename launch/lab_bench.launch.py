"""The lab bench of Gregov & Siminiati (2010) on a ROS 2 installation.

plant_node + valve_command_node + recorder_node in the namespace /hydraulic_axis, the model
preset loaded from this package's config/ directory::

    ros2 launch hydraulic_axis lab_bench.launch.py
    ros2 launch hydraulic_axis lab_bench.launch.py preset:=paper_rig_pump clock_mode:=simulated \
        bag:=/tmp/lab_bench_bag
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node

PACKAGE = 'hydraulic_axis'
NAMESPACE = 'hydraulic_axis'


def generate_launch_description():
    config = os.path.join(get_package_share_directory(PACKAGE), 'config')
    preset = LaunchConfiguration('preset')
    clock_mode = LaunchConfiguration('clock_mode')
    use_sim_time = PythonExpression(["'", clock_mode, "' == 'simulated'"])
    preset_file = PathJoinSubstitution([config, [preset, '.yaml']])
    return LaunchDescription([
        DeclareLaunchArgument('preset', default_value='paper_rig',
                              description='model preset: config/<preset>.yaml'),
        DeclareLaunchArgument('clock_mode', default_value='realtime',
                              description='realtime (1 kHz, wall clock) or simulated '
                                          '(the plant owns /clock, deterministic)'),
        DeclareLaunchArgument('bag', default_value='lab_bench_bag',
                              description='bag directory written by the recorder'),
        Node(package=PACKAGE, executable='recorder_node', name='recorder',
             namespace=NAMESPACE, output='screen',
             parameters=[{'output': LaunchConfiguration('bag'),
                          'use_sim_time': use_sim_time}]),
        Node(package=PACKAGE, executable='plant_node', name='plant', namespace=NAMESPACE,
             output='screen',
             parameters=[preset_file, {'clock_mode': clock_mode}]),
        Node(package=PACKAGE, executable='valve_command_node', name='valve_command',
             namespace=NAMESPACE, output='screen',
             parameters=[{'use_sim_time': use_sim_time,
                          # start once the plant and the recorder listen
                          'wait_for_subscribers': 2}]),
    ])
