# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Write a complete parameter set as a ROS params file (``/**/plant: ros__parameters:``).

The file holds every model parameter (the groups of ``Params``, like
``config/paper_simulation.yaml``)
so that ``plant_node --ros-args --params-file FILE`` and ``hydraulic-axis simulate --params
FILE`` read it as it is; fitted parameters carry their estimate and 95 % interval as comments.
"""

from hydraulic_axis.model.params import GROUPS, PARAM_SPECS


def _yaml_value(value) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, str):
        return value
    if isinstance(value, int):
        return str(value)
    text = repr(float(value))
    mantissa, e, exponent = text.partition('e')
    if '.' not in mantissa:
        mantissa += '.0'  # YAML 1.1 (PyYAML, ROS) reads 1e-06 as a string
    return mantissa + e + exponent


def params_yaml(params, header=(), comments=None) -> str:
    """Text of the params file for ``params`` (a Params); ``comments``: {name: text}."""
    comments = comments or {}
    flat = params.to_flat()
    lines = [f'# {line}'.rstrip() for line in header]
    lines += ['/**/plant:', '  ros__parameters:']
    for group in GROUPS:
        lines.append(f'    {group}:')
        for spec in PARAM_SPECS:
            g, field = spec.name.split('.')
            if g != group:
                continue
            entry = f'      {field}: {_yaml_value(flat[spec.name])}'
            note = comments.get(spec.name)
            if note:
                entry = f'{entry}  # {note}'
            lines.append(entry)
    return '\n'.join(lines) + '\n'
