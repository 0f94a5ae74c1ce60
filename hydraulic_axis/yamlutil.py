# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``safe_load`` through libyaml where PyYAML has it (faster than its Python parser).

Same YAML, same Python values (the constructor and the tag resolution are PyYAML's either
way); the recorder parses every topic's QoS profiles back and the run parses two files
before its nodes can start, so the parser shows in start-up times.
"""

import yaml

YAMLError = yaml.YAMLError
_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)


def safe_load(stream):
    """:func:`yaml.safe_load`, with libyaml's parser when available."""
    return yaml.load(stream, Loader=_LOADER)  # noqa: S506 - a safe loader
