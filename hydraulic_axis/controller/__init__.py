# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Control laws of the axis without ROS (``position``: the position loop, trajectories,
metrics); the nodes that run them are in :mod:`hydraulic_axis.nodes`."""
