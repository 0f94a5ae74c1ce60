# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The Python class of a ROS message type named ``pkg/msg/Type`` (the recorder, replay, compare).

The one place that turns a type name from the graph or a bag into the generated class: the
interface package ``pkg`` is imported (``pkg.msg``), nothing of rclpy is needed.
"""

import importlib

from hydraulic_axis.errors import UserError


def _parts(type_name):
    parts = str(type_name).split('/')
    return (parts[0], parts[2]) if len(parts) == 3 and parts[1] == 'msg' else None


def import_message_class(type_name):
    """Python class of ``pkg/msg/Type``, or None when the name is malformed or not installed."""
    parts = _parts(type_name)
    if parts is None:
        return None
    try:
        return getattr(importlib.import_module(f'{parts[0]}.msg'), parts[1])
    except (ImportError, AttributeError):
        return None


def message_class(type_name):
    """Python class of ``pkg/msg/Type``; UserError naming the type when it cannot be had."""
    if _parts(type_name) is None:
        raise UserError(f'message type {type_name!r}: expected pkg/msg/Type')
    cls = import_message_class(type_name)
    if cls is None:
        raise UserError(f'message type {type_name!r} is not installed; cannot decode it')
    return cls
