"""The lab bench of Gregov & Siminiati (2010) on a ROS 2 Jazzy installation.

plant_node + valve_command_node + recorder_node in one namespace (default /hydraulic_axis),
the model preset loaded from this package's config/ directory::

    ros2 launch hydraulic_axis lab_bench.launch.py
    ros2 launch hydraulic_axis lab_bench.launch.py preset:=lab_rig clock_mode:=simulated \
        bag:=/tmp/lab_bench_bag namespace:=rig_2

Arguments (``ros2 launch hydraulic_axis lab_bench.launch.py -s`` lists them):

- ``namespace``: namespace of the three nodes and their topics (default hydraulic_axis).
- ``preset``: model preset, the file config/<preset>.yaml of this package; a path without the
  ``.yaml`` suffix (absolute, or relative to the working directory) names a file of one's own.
- ``clock_mode``: realtime (1 kHz against the wall clock) or simulated (the plant owns /clock).
- ``controller``: a controller composed into the plant's process (plant parameter
  ``controller``: ``position_controller`` or ``module:Class``, doc/servo.md); it commands the
  valve, so the valve node is not started and the launch runs until stopped. Default none.
- ``bag``: bag directory the recorder creates; default ``rosbag2_YYYY_MM_DD-HH_MM_SS`` (UTC,
  the time of the launch), so that launches one after another in one directory record one
  bag each. An existing bag is refused (the recorder exits, and so does the launch).

Under the simulated clock the plant holds time at 0 until the recorder has subscribed to every
output (``sync_min_subscribers: 1``; in two_axes.launch.py each follower axis holds the owner's
first sync point alike), so the bag holds every step of every output from step 0.

The valve program runs once; the valve node then exits, and the launch ends (the recorder
closes its bag on the shutdown's SIGINT). Any node that exits, with any status, ends the whole
launch: none of the three is of use without the others. ``end_with_program:=false`` leaves the
valve node's normal exit to the including file (two_axes.launch.py ends the launch once every
axis's valve node has exited, or at once when one fails).

Written for the launch / launch_ros releases of ROS 2 Jazzy (launch 3.4, launch_ros 0.26):
``PathJoinSubstitution`` takes text and substitutions only, no nested lists.
"""

import datetime
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, RegisterEventHandler, Shutdown
from launch.conditions import IfCondition
from launch.event_handlers import OnProcessExit
from launch.substitutions import EqualsSubstitution, LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node

PACKAGE = 'hydraulic_axis'
NAMESPACE = 'hydraulic_axis'
PRESET = 'paper_simulation'


def default_bag_name(now=None):
    """``rosbag2_YYYY_MM_DD-HH_MM_SS`` of ``now`` (UTC), the name rosbag2 gives a new bag."""
    now = now or datetime.datetime.now(datetime.timezone.utc)
    return now.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')


def generate_launch_description():
    config = os.path.join(get_package_share_directory(PACKAGE), 'config')
    namespace = LaunchConfiguration('namespace')
    preset = LaunchConfiguration('preset')
    clock_mode = LaunchConfiguration('clock_mode')
    controller = LaunchConfiguration('controller')
    use_sim_time = EqualsSubstitution(clock_mode, 'simulated')
    # os.path.join semantics: an absolute preset replaces the config directory
    preset_file = [PathJoinSubstitution([config, preset]), '.yaml']
    recorder = Node(package=PACKAGE, executable='recorder_node', name='recorder',
                    namespace=namespace, output='screen',
                    parameters=[{'output': LaunchConfiguration('bag'),
                                 'overwrite': False,
                                 'use_sim_time': use_sim_time}])
    plant = Node(package=PACKAGE, executable='plant_node', name='plant', namespace=namespace,
                 output='screen', parameters=[preset_file, {
                     'clock_mode': clock_mode,
                     # simulated clock: time is held at 0 until the recorder subscribes to
                     # every output, so its bag holds every step from step 0
                     'sync_min_subscribers': 1,
                     'clock_owner': LaunchConfiguration('clock_owner'),
                     'clock_followers': LaunchConfiguration('clock_followers'),
                     'controller': controller}])
    valve = Node(package=PACKAGE, executable='valve_command_node', name='valve_command',
                 namespace=namespace, output='screen',
                 parameters=[{'use_sim_time': use_sim_time,
                              # start once the plant and the recorder listen
                              'wait_for_subscribers': 2,
                              'shutdown_when_done': True}],
                 # a composed controller commands the valve instead
                 condition=IfCondition(EqualsSubstitution(controller, 'none')))
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value=NAMESPACE,
                              description='namespace of the nodes and their topics'),
        DeclareLaunchArgument('preset', default_value=PRESET,
                              description='model preset: config/<preset>.yaml of the package, '
                                          'or a path to a .yaml file without its suffix'),
        DeclareLaunchArgument('clock_mode', default_value='realtime',
                              choices=['realtime', 'simulated'],
                              description='realtime (1 kHz, wall clock) or simulated '
                                          '(the plant owns /clock, deterministic)'),
        DeclareLaunchArgument('clock_owner', default_value='true', choices=['true', 'false'],
                              description='simulated clock: this plant publishes /clock (true) '
                                          'or follows the /clock of another axis (false)'),
        DeclareLaunchArgument('clock_followers', default_value='0',
                              description='simulated clock, clock owner: number of follower '
                                          'plants (other axes) to wait for before time runs'),
        DeclareLaunchArgument('controller', default_value='none',
                              description='controller composed into the plant process '
                                          '(position_controller or module:Class) instead of '
                                          'the valve program; none: the valve program'),
        DeclareLaunchArgument('bag', default_value=default_bag_name(),
                              description='bag directory the recorder creates (must not '
                                          'exist); default: rosbag2_<UTC date-time of the '
                                          'launch>'),
        DeclareLaunchArgument('end_with_program', default_value='true',
                              choices=['true', 'false'],
                              description='the launch ends when the valve program has ended '
                                          '(false: the including launch file ends it, as '
                                          'two_axes.launch.py does once every axis has)'),
        recorder,
        plant,
        valve,
        RegisterEventHandler(OnProcessExit(
            target_action=recorder,
            on_exit=[Shutdown(reason='the recorder exited; without it nothing is recorded')])),
        RegisterEventHandler(OnProcessExit(
            target_action=plant,
            on_exit=[Shutdown(reason='the plant exited')])),
        RegisterEventHandler(OnProcessExit(
            target_action=valve,
            on_exit=[Shutdown(reason='the valve program has ended (or the valve node exited)')]),
            condition=IfCondition(LaunchConfiguration('end_with_program'))),
    ])
