# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Two lab-bench axes side by side in one ROS domain, each in its own namespace.

Each axis is lab_bench.launch.py (plant, valve command, recorder) in its own namespace with its
own bag; the axes share nothing but the domain::

    ros2 launch hydraulic_axis two_axes.launch.py
    ros2 launch hydraulic_axis two_axes.launch.py axis_1:=left axis_2:=right \
        preset_2:=lab_rig bag:=/tmp/two_axes

Arguments: ``axis_1``, ``axis_2`` (namespaces, default axis_1 / axis_2), ``preset_1``,
``preset_2`` (as lab_bench's ``preset``) and ``bag`` (prefix of the two bag directories
``<bag>_<axis>``; default ``rosbag2_YYYY_MM_DD-HH_MM_SS``, UTC time of the launch).

``repetitions``, ``direction``, ``thread_priority``: as in lab_bench.launch.py, for both axes.
``clock_mode``: realtime (default) or simulated. Under the simulated clock there is one
/clock for the whole domain: the plant of axis 1 owns it (``clock_followers:=1``) and the plant of
axis 2 follows it in lockstep (``clock_owner:=false``); both run on the same 1 ms grid, each
with its own valve program. When both valve programs have ended, the axes stop one after
another: the plant of one, then, once it has exited, its recorder (which then has every
message the plant sent), then the next axis's plant; the launch ends once both recorders have
closed their bags. A plant, recorder or valve node that fails ends it at once.

Every axis's preset and bag are checked before any node of either axis starts, as in
lab_bench.launch.py (one line, exit status 1; :mod:`hydraulic_axis.ros.launch_checks`), and the
axes' namespaces must differ.
"""

import datetime
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import (DeclareLaunchArgument, EmitEvent, GroupAction,
                            IncludeLaunchDescription, RegisterEventHandler, Shutdown)
from launch.event_handlers import OnProcessExit, OnProcessStart
from launch.events import matches_action
from launch.events.process import ShutdownProcess
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, ThisLaunchFileDir

from hydraulic_axis.ros.launch_checks import check_action, check_two_axes

AXES = ('axis_1', 'axis_2')
PRESET = 'paper_simulation'


def generate_launch_description():
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime('rosbag2_%Y_%m_%d-%H_%M_%S')
    lab_bench = PathJoinSubstitution([ThisLaunchFileDir(), 'lab_bench.launch.py'])
    bag = LaunchConfiguration('bag')
    entities = [
        DeclareLaunchArgument('bag', default_value=stamp,
                              description='prefix of the bag directories <bag>_<axis>'),
        DeclareLaunchArgument('repetitions', default_value='1',
                              description="each axis's valve program: number of pulses"),
        DeclareLaunchArgument('direction', default_value='extend',
                              choices=['extend', 'retract', 'alternate'],
                              description="each axis's valve program: pulse sign"),
        DeclareLaunchArgument('thread_priority', default_value='50',
                              description='real time: SCHED_FIFO priority of the plant and '
                                          'valve threads (0: normal scheduling)'),
        DeclareLaunchArgument('clock_mode', default_value='realtime',
                              choices=['realtime', 'simulated'],
                              description='realtime, or simulated: one /clock for both axes, '
                                          'owned by axis 1, axis 2 in lockstep'),
    ]
    groups = []   # after every argument's declaration and the check
    for index, axis in enumerate(AXES, start=1):
        namespace = LaunchConfiguration(f'axis_{index}')
        entities += [
            DeclareLaunchArgument(f'axis_{index}', default_value=axis,
                                  description=f'namespace of axis {index}'),
            DeclareLaunchArgument(f'preset_{index}', default_value=PRESET,
                                  description=f'model preset of axis {index}'),
        ]
        # scoped: the included file's launch configurations stay inside this axis
        groups.append(GroupAction([
            IncludeLaunchDescription(
                PythonLaunchDescriptionSource(lab_bench),
                launch_arguments=[
                    ('namespace', namespace),
                    ('preset', LaunchConfiguration(f'preset_{index}')),
                    ('clock_mode', LaunchConfiguration('clock_mode')),
                    ('repetitions', LaunchConfiguration('repetitions')),
                    ('direction', LaunchConfiguration('direction')),
                    ('thread_priority', LaunchConfiguration('thread_priority')),
                    ('clock_owner', 'true' if index == 1 else 'false'),
                    ('clock_followers', str(len(AXES) - 1) if index == 1 else '0'),
                    ('bag', [bag, '_', namespace]),
                    # the launch ends when every axis's program has ended (below), not when
                    # the first has: in real time the axes start their programs at different
                    # moments, and the first to end would cut the others short
                    ('end_with_program', 'false'),
                ]),
        ]))
    # every axis's arguments checked before any node of either axis starts (lab_bench.launch.py)
    entities += [check_action(check_two_axes, config_dir(), len(AXES)), *groups]
    # The axes stop one after another: one plant, then (lab_bench.launch.py) its recorder,
    # then the next plant. A process that destroys its DDS participant while it handles the
    # removal of another's can deadlock in Fast DDS 2.14 (hydraulic_axis.ros.util); two plants
    # stopped together once did (the owner hung in its teardown until ros2 launch killed it).
    plants, stopped, programs_ended, bags_closed = [], [], [], []

    def stop_next_plant():
        if len(stopped) == len(plants):
            return None
        plant = plants[len(stopped)]
        stopped.append(plant)
        return [EmitEvent(event=ShutdownProcess(process_matcher=matches_action(plant)))]

    def valve_exited(event, context):
        programs_ended.append(event.returncode)
        if event.returncode != 0:
            return [Shutdown(reason='a valve node failed')]
        if len(programs_ended) == len(AXES) and not stopped:
            return stop_next_plant()
        return None

    def recorder_exited(event, context):
        bags_closed.append(event.returncode)   # a failed one has ended the launch already
        if len(bags_closed) == len(AXES):
            return [Shutdown(reason='the recorders of all axes have closed their bags')]
        return stop_next_plant() if stopped else None   # not before the programs ended

    entities += [
        RegisterEventHandler(OnProcessStart(
            target_action=executable('plant_node'),
            on_start=lambda event, context: plants.append(event.action))),
        RegisterEventHandler(OnProcessExit(target_action=executable('valve_command_node'),
                                           on_exit=valve_exited)),
        RegisterEventHandler(OnProcessExit(target_action=executable('recorder_node'),
                                           on_exit=recorder_exited)),
    ]
    return LaunchDescription(entities)


def config_dir():
    """The installed package's config/ directory (where lab_bench.launch.py finds presets)."""
    return os.path.join(get_package_share_directory('hydraulic_axis'), 'config')


def executable(name):
    """Matches the launch_ros Node actions (of every axis) that run executable ``name``."""
    return lambda action: getattr(action, 'node_executable', None) == name
