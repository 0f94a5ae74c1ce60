# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``python -m hydraulic_axis.commands``: the ``hydraulic-axis`` command."""

import sys

from hydraulic_axis.commands.dispatch import console

sys.exit(console())
