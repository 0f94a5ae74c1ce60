# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""rosbag2-compatible MCAP bags: write (crash-safe, split), read (also truncated), summarise.

rclpy is imported only by the QoS helpers (:mod:`hydraulic_axis.bag.qos`), loaded on first use.
"""

from hydraulic_axis.bag.errors import BagError
from hydraulic_axis.bag.msgdef import message_definition
from hydraulic_axis.bag.writer import BagWriter

_LAZY = {
    'qos_profiles_to_yaml': 'hydraulic_axis.bag.qos',
    'qos_profiles_from_yaml': 'hydraulic_axis.bag.qos',
    'qos_to_yaml_list': 'hydraulic_axis.bag.qos',
    'qos_to_dict': 'hydraulic_axis.bag.qos',
    'dict_to_qos': 'hydraulic_axis.bag.qos',
    'open_bag': 'hydraulic_axis.bag.reader',
    'Bag': 'hydraulic_axis.bag.reader',
    'BagMessage': 'hydraulic_axis.bag.reader',
    'TopicInfo': 'hydraulic_axis.bag.reader',
    'losses': 'hydraulic_axis.bag.losses',
    'Losses': 'hydraulic_axis.bag.losses',
}

__all__ = ['BagError', 'BagWriter', 'message_definition', *_LAZY]


def __getattr__(name):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    import importlib
    return getattr(importlib.import_module(module), name)
