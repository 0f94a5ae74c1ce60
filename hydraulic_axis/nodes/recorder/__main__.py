# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``python -m hydraulic_axis.nodes.recorder``: the same as the ``recorder_node`` executable."""

from hydraulic_axis.ros.startup import recorder_node

raise SystemExit(recorder_node())
