# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The ROS 2 nodes, one module (or package) per executable: ``plant`` (``plant_node``),
``recorder`` (``recorder_node``), ``valve_command`` (``valve_command_node``),
``position_controller`` (``position_controller_node``), ``plant_with_recorder``, and
``example_controller`` (doc/servo.md's controller of one's own). Thin adapters: the physics is
:mod:`hydraulic_axis.model`, the control law :mod:`hydraulic_axis.controller`, the bag format
:mod:`hydraulic_axis.bag`."""
