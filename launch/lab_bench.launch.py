# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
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
  valve, so the valve node is not started and the launch runs until Ctrl-C, or until
  ``stop_after`` seconds of plant time. Default none.
- ``stop_after``: the plant stops after this much plant time [s] (plant parameter
  ``stop_after``), and the launch ends as when a node exits by itself. Default 0: no limit.
- ``repetitions``, ``direction``: the valve program's pulses (valve_command_node parameters;
  default 1, extend: the paper's experiment). ``repetitions:=30 direction:=alternate`` runs 61 s
  of the piston going out and back.
- ``thread_priority``: SCHED_FIFO priority the plant's stepping thread and the valve node's
  program thread ask for (real time; default 50, each says in its log whether it got it);
  0 = normal scheduling.
- ``bag``: bag directory the recorder creates; default ``rosbag2_YYYY_MM_DD-HH_MM_SS`` (UTC,
  the time of the launch), so that launches one after another in one directory record one
  bag each. An existing bag is refused (the recorder exits, and so does the launch).

Under the simulated clock the plant holds time at 0 until the recorder has subscribed to every
output (``sync_min_subscribers: 1``; in two_axes.launch.py each follower axis holds the owner's
first sync point alike), so the bag holds every step of every output from step 0. In real time
the same parameter holds the plant's first step and its ``valve_command`` subscription, and so
the valve program's start, until the recorder records every output.

The valve program runs once; the valve node then exits, and the nodes stop one after another:
first the plant (SIGINT; a plant that lagged behind real time first computes every step due
before the signal, so it has simulated the program's end in plant time; then it waits until the
recorder has acknowledged every output it sent), then, once the plant has exited, the recorder
(which so has every message the plant published, the last steps included, and closes its bag),
and then the launch ends. A
recorder signalled together with the plant could close its bag while the plant's last messages
were still in flight (a sample lost in transport is resent only on the writer's next heartbeat):
a tail missing without any gap to show it. Any node that exits by itself starts the same
sequence from there; a plant or recorder that fails (non-zero status: a bad parameter, a bag
that exists) ends the whole launch at once. ``end_with_program:=false`` leaves the valve node's
normal exit and the recorder's normal exit to the including file (two_axes.launch.py stops the
plants once every axis's valve node has exited, and ends the launch once every recorder has).

Written for the launch / launch_ros releases of ROS 2 Jazzy (launch 3.4, launch_ros 0.26):
``PathJoinSubstitution`` takes text and substitutions only, no nested lists.
"""

import datetime
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, RegisterEventHandler, Shutdown
from launch.conditions import IfCondition, UnlessCondition
from launch.event_handlers import OnProcessExit
from launch.events import matches_action
from launch.events.process import ShutdownProcess
from launch.substitutions import EqualsSubstitution, LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

from hydraulic_axis.ros.launch_checks import check_action, check_lab_bench

PACKAGE = 'hydraulic_axis'
NAMESPACE = 'hydraulic_axis'
PRESET = 'paper_simulation'


def default_bag_name(now=None):
    """``rosbag2_YYYY_MM_DD-HH_MM_SS`` of ``now`` (UTC), the name rosbag2 gives a new bag."""
    now = now or datetime.datetime.now(datetime.timezone.utc)
    return now.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')


def stop(action):
    """Stop the process of ``action`` (SIGINT, escalated by launch to SIGTERM and SIGKILL)."""
    return EmitEvent(event=ShutdownProcess(process_matcher=matches_action(action)))


def generate_launch_description():
    config = os.path.join(get_package_share_directory(PACKAGE), 'config')
    namespace = LaunchConfiguration('namespace')
    preset = LaunchConfiguration('preset')
    clock_mode = LaunchConfiguration('clock_mode')
    controller = LaunchConfiguration('controller')
    use_sim_time = EqualsSubstitution(clock_mode, 'simulated')
    # os.path.join semantics: an absolute preset replaces the config directory (check_lab_bench
    # makes the preset absolute: a path relative to the working directory, or config/<name>)
    preset_file = [PathJoinSubstitution([config, preset]), '.yaml']
    recorder = Node(package=PACKAGE, executable='recorder_node', name='recorder',
                    namespace=namespace, output='screen',
                    parameters=[{'output': LaunchConfiguration('bag'),
                                 'overwrite': False,
                                 'use_sim_time': use_sim_time}])
    plant = Node(package=PACKAGE, executable='plant_node', name='plant', namespace=namespace,
                 output='screen', parameters=[preset_file, {
                     'clock_mode': clock_mode,
                     # until the recorder subscribes to every output, simulated time is held
                     # at 0 (its bag holds every step from step 0); in real time the first
                     # step and valve_command (so the valve program's start) wait for it
                     'sync_min_subscribers': 1,
                     'clock_owner': LaunchConfiguration('clock_owner'),
                     'clock_followers': LaunchConfiguration('clock_followers'),
                     'controller': controller,
                     'thread_priority': LaunchConfiguration('thread_priority'),
                     'stop_after': ParameterValue(LaunchConfiguration('stop_after'),
                                                  value_type=float)}])
    valve = Node(package=PACKAGE, executable='valve_command_node', name='valve_command',
                 namespace=namespace, output='screen',
                 parameters=[{'use_sim_time': use_sim_time,
                              # start once the plant and the recorder listen
                              'wait_for_subscribers': 2,
                              'shutdown_when_done': True,
                              'repetitions': LaunchConfiguration('repetitions'),
                              'direction': LaunchConfiguration('direction'),
                              'thread_priority': LaunchConfiguration('thread_priority')}],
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
        DeclareLaunchArgument('repetitions', default_value='1',
                              description='valve program: number of pulses'),
        DeclareLaunchArgument('direction', default_value='extend',
                              choices=['extend', 'retract', 'alternate'],
                              description='valve program: pulse sign (alternate: out and back)'),
        DeclareLaunchArgument('thread_priority', default_value='50',
                              description='real time: SCHED_FIFO priority of the plant and '
                                          'valve threads (0: normal scheduling)'),
        DeclareLaunchArgument('stop_after', default_value='0.0',
                              description='the plant stops after this much plant time [s] and '
                                          'the launch ends (0: when the valve program has '
                                          'ended; with a controller, at Ctrl-C)'),
        DeclareLaunchArgument('bag', default_value=default_bag_name(),
                              description='bag directory the recorder creates (must not '
                                          'exist); default: rosbag2_<UTC date-time of the '
                                          'launch>'),
        DeclareLaunchArgument('end_with_program', default_value='true',
                              choices=['true', 'false'],
                              description='the launch ends when the valve program has ended '
                                          '(false: the including launch file ends it, as '
                                          'two_axes.launch.py does once every axis has)'),
        # preset, controller and bag checked before any node starts (one line, status 1)
        check_action(check_lab_bench, config),
        recorder,
        plant,
        valve,
        # the valve program has ended (or the valve node exited): the plant stops first
        RegisterEventHandler(OnProcessExit(target_action=valve, on_exit=[stop(plant)]),
                             condition=IfCondition(LaunchConfiguration('end_with_program'))),
        # the plant has exited, its outputs acknowledged: then the recorder (and a valve node
        # still running); a failed plant ends everything at once
        RegisterEventHandler(OnProcessExit(
            target_action=plant,
            on_exit=lambda event, context: [stop(recorder), stop(valve)] + (
                [Shutdown(reason='the plant failed')] if event.returncode else []))),
        # the recorder has closed its bag (or failed: without it nothing is recorded)
        RegisterEventHandler(OnProcessExit(
            target_action=recorder,
            on_exit=[Shutdown(reason='the recorder has exited')]),
            condition=IfCondition(LaunchConfiguration('end_with_program'))),
        RegisterEventHandler(OnProcessExit(
            target_action=recorder,
            on_exit=lambda event, context: [Shutdown(reason='the recorder failed')]
            if event.returncode else None),
            condition=UnlessCondition(LaunchConfiguration('end_with_program'))),
    ])
