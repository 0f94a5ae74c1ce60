# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""What the nodes share of ROS 2: ``interface`` (topic names, QoS, frames: the one home of the
axis's ROS interface), ``parameters`` (one record per node parameter), ``node_main`` (the
skeleton of every node executable), ``startup`` (the executables' entry points), ``util``
(small rclpy pieces: hand-taken subscriptions, throttled warnings, real-time scheduling),
``msgtypes``, ``diagnostics``, ``description`` (URDF), ``conventions`` (message conventions of
the outputs), ``launch_checks`` (the launch files' arguments), ``processes`` (the executables
as child processes in a private ROS domain). The nodes themselves: :mod:`hydraulic_axis.nodes`.
"""
