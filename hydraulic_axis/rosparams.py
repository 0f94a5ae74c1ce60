# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The nodes' ROS parameters: one record per parameter and one descriptor builder.

Every node declares its parameters from a table of :class:`NodeParam` records, the fields of
the model's :class:`~hydraulic_axis.model.params.ParamSpec` (name, type, default, unit, range,
choices, read-only, description), so that one record is the source of the
``ParameterDescriptor`` (:func:`descriptor`, which takes a model ``ParamSpec`` alike), of the
declaration and its errors (:func:`declare`) and of the generated docs. Importing this module
loads no rclpy.
"""

import dataclasses
import sys
from typing import Any, Optional

from hydraulic_axis.errors import UserError

#: Python type of a record -> name in the docs
TYPE_NAMES = {float: 'double', int: 'integer', str: 'string', bool: 'bool', list: 'string array'}


@dataclasses.dataclass(frozen=True)
class NodeParam:
    """One parameter of a node (the fields of the model's ``ParamSpec``).

    ``type`` is float, int, str, bool or list (an array of strings); a list parameter with
    ``default`` None is declared without a value (``get`` gives an empty list). ``unit`` is
    appended to the description as ``[unit]`` unless it is there already; ``min`` / ``max``
    (either may be None) bound numbers, ``choices`` strings.
    """

    name: str
    type: type
    default: Any
    unit: str = ''
    min: Optional[float] = None
    max: Optional[float] = None
    description: str = ''
    choices: Optional[tuple] = None
    read_only: bool = False


def _parameter_type(ptype):
    from rcl_interfaces.msg import ParameterType

    return {float: ParameterType.PARAMETER_DOUBLE, int: ParameterType.PARAMETER_INTEGER,
            str: ParameterType.PARAMETER_STRING, bool: ParameterType.PARAMETER_BOOL,
            list: ParameterType.PARAMETER_STRING_ARRAY}[ptype]


def descriptor(spec):
    """The ``ParameterDescriptor`` of a :class:`NodeParam` or of a model ``ParamSpec``."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    description = spec.description
    if spec.unit and f'[{spec.unit}]' not in description:
        description = f'{description} [{spec.unit}]'
    d = ParameterDescriptor(name=spec.name, type=_parameter_type(spec.type),
                            description=description, read_only=spec.read_only)
    lo, hi = spec.min, spec.max
    if spec.choices:
        d.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    elif spec.type is float and (lo is not None or hi is not None):
        d.floating_point_range = [FloatingPointRange(
            from_value=-sys.float_info.max if lo is None else float(lo),
            to_value=sys.float_info.max if hi is None else float(hi), step=0.0)]
    elif spec.type is int and (lo is not None or hi is not None):
        d.integer_range = [IntegerRange(from_value=-2 ** 63 if lo is None else int(lo),
                                        to_value=2 ** 63 - 1 if hi is None else int(hi),
                                        step=1)]
    return d


def declare(node, specs):
    """Declare ``specs`` on ``node``; ``{name: value}``. A value rclpy refuses is a UserError."""
    import rclpy.exceptions
    from rclpy.parameter import Parameter

    for spec in specs:
        default = spec.default
        if default is None and spec.type is list:
            default = Parameter.Type.STRING_ARRAY
        try:
            node.declare_parameter(spec.name, default, descriptor(spec))
        except rclpy.exceptions.InvalidParameterTypeException as exc:
            raise UserError(f'parameter {spec.name}: expected a {TYPE_NAMES[spec.type]} '
                            f'value ({exc})') from None
        except rclpy.exceptions.InvalidParameterValueException as exc:
            raise UserError(f'parameter {spec.name}: {exc}') from None
    values = {}
    for spec in specs:
        try:
            values[spec.name] = node.get_parameter(spec.name).value
        except rclpy.exceptions.ParameterUninitializedException:
            values[spec.name] = []
    return values
