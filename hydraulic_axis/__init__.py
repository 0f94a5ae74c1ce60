# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Simulated laboratory hydraulic servo axis (Gregov and Siminiati 2010) for ROS 2."""

import os
import sys

__version__ = '0.1.0'

# The ROS 2 wheels from PyPI do not set AMENT_PREFIX_PATH; ament_index_python (message
# definitions, package share directory) needs it. A sourced ROS installation sets it already.
if not os.environ.get('AMENT_PREFIX_PATH') and os.path.isdir(
        os.path.join(sys.prefix, 'share', 'ament_index')):
    os.environ['AMENT_PREFIX_PATH'] = sys.prefix
