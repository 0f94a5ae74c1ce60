# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``python -m hydraulic_axis.nodes.plant``: the same as the ``plant_node`` executable."""

from hydraulic_axis.ros.startup import plant_node

raise SystemExit(plant_node())
