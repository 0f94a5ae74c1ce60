# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Several axes on one power unit: one plant process stepping every axis of an axes file.

The axes file is the one ``hydraulic-axis simulate --axes`` reads (default
config/axes_lab_rig.yaml: two axes of the lab rig on its pump, the second starting while the
first still moves)::

    ros2 launch hydraulic_axis axes.launch.py
    ros2 launch hydraulic_axis axes.launch.py axes_file:=my_axes.yaml clock_mode:=simulated \
        bag:=/tmp/axes_bag

It starts ``plant_with_recorder`` (node ``plant`` with ``axes`` and every axis's parameters from
the file, the recorder composed: every axis's outputs and the supply's reach the bag in memory)
and one ``valve_command_node`` per axis in the axis's namespace with the axis's program (an
axis without a program: its valve stays closed). The valve node of the program that ends last
ends the run ``hold_time`` (0.5 s) after that end: the plant stops (it then has every axis's
last step recorded), then the other valve nodes one after another (two DDS participants
destroyed at the same moment can deadlock in Fast DDS 2.14), then the launch ends.

Arguments: ``axes_file``, ``namespace`` (default hydraulic_axis; axis ``a``'s topics are
``/<namespace>/a/...``, the supply's ``/<namespace>/supply_pressure``, ``pump_flow``, ...),
``clock_mode`` (realtime or simulated: the plant owns /clock and waits for every axis's valve
node at every sync point, deterministic; the sync period is the coarsest of 0.1, 0.05 and
0.02 s on whose grid every program edge lies: ``hydraulic_axis.ros.axes_launch.sync_period``),
``thread_priority`` (real time: SCHED_FIFO of the stepping thread and the valve threads;
default 50), ``bag`` (default
``rosbag2_YYYY_MM_DD-HH_MM_SS``, UTC; an existing bag is refused before anything starts). A
mistake in the axes file is one line and exit status 1, before any node starts.
"""

import datetime
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import (DeclareLaunchArgument, EmitEvent, OpaqueFunction,
                            RegisterEventHandler, Shutdown)
from launch.event_handlers import OnProcessExit
from launch.events import matches_action
from launch.events.process import ShutdownProcess
from launch_ros.actions import Node

from hydraulic_axis.ros.axes_launch import axes_plan, launch_file_check, params_file
from hydraulic_axis.ros.launch_checks import check_bag

PACKAGE = 'hydraulic_axis'


def _stop(action):
    return EmitEvent(event=ShutdownProcess(process_matcher=matches_action(action)))


def _nodes(context, config):
    conf = context.launch_configurations
    plan = axes_plan(launch_file_check(conf['axes_file']), config)
    check_bag(conf['bag'])
    namespace = conf['namespace']
    simulated = conf['clock_mode'] == 'simulated'
    priority = int(conf['thread_priority'])
    values = {**plan.plant_values, 'clock_mode': conf['clock_mode'],
              'thread_priority': priority}
    recorder = {'output': conf['bag'], 'use_sim_time': simulated}
    # (no name: a launch's name is a __node:= remapping that would rename the recorder too)
    plant = Node(package=PACKAGE, executable='plant_with_recorder', namespace=namespace,
                 output='screen',
                 parameters=[*plan.plant_files, params_file(values, recorder)])
    valves = []
    for index, (axis, program) in enumerate(plan.valves):
        valves.append(Node(
            package=PACKAGE, executable='valve_command_node', name='valve_command',
            namespace=f'{namespace}/{axis}', output='screen', parameters=[{
                **program,
                'use_sim_time': simulated,
                # start once the plant and the recorder listen
                'wait_for_subscribers': 2,
                'shutdown_when_done': index == plan.last,
                'thread_priority': priority}]))
    # the stop sequence: the last program's valve node ends -> the plant -> the other valve
    # nodes, one after another -> the launch ends; a plant that fails ends everything at once
    others = [valve for index, valve in enumerate(valves) if index != plan.last]

    def stop_next(event, context, queue=list(others)):
        if queue:
            return [_stop(queue.pop(0))]
        return [Shutdown(reason='every axis has stopped')]

    handlers = [
        RegisterEventHandler(OnProcessExit(target_action=valves[plan.last],
                                           on_exit=[_stop(plant)])),
        RegisterEventHandler(OnProcessExit(
            target_action=plant,
            on_exit=lambda event, context: [Shutdown(reason='the plant failed')]
            if event.returncode else stop_next(event, context))),
        *(RegisterEventHandler(OnProcessExit(target_action=valve, on_exit=stop_next))
          for valve in others),
    ]
    return [plant, *valves, *handlers]


def generate_launch_description():
    share = get_package_share_directory(PACKAGE)
    config = os.path.join(share, 'config')
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime('rosbag2_%Y_%m_%d-%H_%M_%S')
    return LaunchDescription([
        DeclareLaunchArgument('axes_file', default_value=os.path.join(config,
                                                                      'axes_lab_rig.yaml'),
                              description='the axes file (hydraulic-axis simulate --axes)'),
        DeclareLaunchArgument('namespace', default_value='hydraulic_axis',
                              description='namespace of the plant; each axis in a namespace '
                                          'below it'),
        DeclareLaunchArgument('clock_mode', default_value='realtime',
                              choices=['realtime', 'simulated'],
                              description='realtime (1 kHz, wall clock) or simulated (the '
                                          'plant owns /clock, deterministic)'),
        DeclareLaunchArgument('thread_priority', default_value='50',
                              description='real time: SCHED_FIFO priority of the plant and '
                                          'valve threads (0: normal scheduling)'),
        DeclareLaunchArgument('bag', default_value=stamp,
                              description='bag directory the recorder creates (must not '
                                          'exist)'),
        OpaqueFunction(function=_nodes, args=[config]),
    ])
