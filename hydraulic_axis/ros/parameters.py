# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The nodes' ROS parameters: one record per parameter and one descriptor builder.

Every node declares its parameters from a table of :class:`NodeParam` records, the model's
:class:`~hydraulic_axis.model.param_specs.ParamSpec` with defaults for what a node parameter
often lacks (unit, range, description), so that one record type is the source of the
``ParameterDescriptor`` (:func:`descriptor`, for the node's own and the model's parameters
alike), of the declaration and its errors (:func:`declare`) and of the generated docs.
Importing this module loads no rclpy.

What a node executable is given is checked before it does anything
(:mod:`hydraulic_axis.ros.node_main`), each mistake one line and exit status 2:

- :func:`check_params_files`: every ``--params-file`` of the ROS arguments exists and is a
  YAML mapping (before ``rclpy.init``, whose own parse error is a traceback-shaped rcl message);
- :func:`declare`: a value outside a parameter's ``choices`` is refused like one outside its
  range (rclpy enforces ranges, but ``choices`` only as descriptor text);
- :func:`check_overrides`: a parameter given on the command line or in a params file that no
  node of the process declares is refused, naming it and the closest declared name. Refused
  rather than warned about: rclpy ignores such an override without a word, so a typo
  (``friction.colomb``) would run the model on the default of the parameter meant, a run of
  the wrong model that looks like a good one; ``hydraulic-axis simulate --set`` refuses the
  same typo. A process with several nodes (a composed controller, ``plant_with_recorder``)
  accepts a name that any of its nodes declares: an unscoped ``-p`` reaches every node.
"""

import dataclasses
import difflib
import os
import sys
from typing import Optional

from hydraulic_axis.errors import UserError
from hydraulic_axis.model.param_specs import ParamSpec

#: Python type of a record -> name in the docs
TYPE_NAMES = {float: 'double', int: 'integer', str: 'string', bool: 'bool', list: 'string array'}


@dataclasses.dataclass(frozen=True)
class NodeParam(ParamSpec):
    """One parameter of a node: a :class:`ParamSpec` whose unit, range and description default
    to none.

    ``type`` is float, int, str, bool or list (an array of strings); a list parameter with
    ``default`` None is declared without a value (``get`` gives an empty list). ``unit`` is
    appended to the description as ``[unit]`` unless it is there already; ``min`` / ``max``
    (either may be None) bound numbers, ``choices`` strings.
    """

    unit: str = ''
    min: Optional[float] = None
    max: Optional[float] = None
    description: str = ''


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
        if spec.choices and values[spec.name] not in spec.choices:
            raise UserError(f'parameter {spec.name} of node {node.get_fully_qualified_name()}: '
                            f'{values[spec.name]!r} is not one of {", ".join(spec.choices)}')
    return values


def declared_names(node):
    """The names of the parameters ``node`` has declared."""
    return set(node.list_parameters([], 0).names)


def check_overrides(nodes, others=()):
    """Refuse a parameter override that no node of the process declares (module docstring).

    ``nodes``: the nodes whose overrides are checked; ``others``: further nodes of the process
    whose declared names count as known. A :class:`UserError` naming the first unknown
    parameter, the node it was given to and the closest declared name.
    """
    everyone = (*nodes, *others)
    known = set()
    for node in everyone:
        known |= declared_names(node)
    for node in nodes:
        overrides = getattr(node, '_parameter_overrides', None) or {}
        for name in sorted(overrides):
            if name in known:
                continue
            close = difflib.get_close_matches(name, sorted(known), n=1)
            hint = f'; did you mean {close[0]}?' if close else ''
            names = ', '.join(n.get_fully_qualified_name() for n in everyone)
            raise UserError(f'parameter {name}: no such parameter of node'
                            f'{"s" if len(everyone) > 1 else ""} {names} (given on the command '
                            f'line or in a params file){hint}')


def ros_arguments(argv):
    """The arguments of ``argv`` between ``--ros-args`` and ``--`` (or the end), in order."""
    out, inside = [], False
    for arg in argv:
        if arg == '--ros-args':
            inside = True
        elif arg == '--' and inside:
            inside = False
        elif inside:
            out.append(arg)
    return out


def check_params_files(argv):
    """Every ``--params-file`` of the ROS arguments of ``argv`` exists and is a YAML mapping."""
    from hydraulic_axis.yamlutil import safe_load, YAMLError

    args = ros_arguments(argv)
    for flag, path in zip(args, args[1:]):
        if flag != '--params-file':
            continue
        if not os.path.isfile(path):
            raise UserError(f'--params-file {path}: no such file' if not os.path.exists(path)
                            else f'--params-file {path}: not a file')
        try:
            with open(path, encoding='utf-8') as f:
                content = safe_load(f)
        except OSError as exc:
            raise UserError(f'--params-file {path}: cannot read it ({exc.strerror})') from None
        except (YAMLError, UnicodeDecodeError) as exc:
            where = getattr(exc, 'problem_mark', None)
            at = f' at line {where.line + 1}' if where is not None else ''
            raise UserError(f'--params-file {path}: not YAML{at}') from None
        if not isinstance(content, dict):
            raise UserError(f'--params-file {path}: not a ROS 2 parameter file (expected '
                            f'sections "node name: {{ros__parameters: {{name: value}}}}")')
