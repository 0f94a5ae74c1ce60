# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Message definitions (``ros2msg`` schema text) built the way rosbag2 builds them.

rosbag2 (``LocalMessageDefinitionSource``) stores the root ``.msg`` file as installed, followed by
every dependency, depth-first, in sorted order, each type once, each introduced by a line of 80
``=`` and ``MSG: <pkg>/<Type>``. A field type without a package takes the package of the file that
uses it.
"""

import functools
import os
import re
import sys

from hydraulic_axis.bag.errors import BagError

PRIMITIVE_TYPES = frozenset((
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16', 'int32',
    'uint32', 'int64', 'uint64', 'string', 'wstring', 'time', 'duration'))

# Same expression as rosbag2's MSG field-type scan: a type at the start of a line, an optional
# array suffix ([], [N], [<=N]), then whitespace.
_FIELD_TYPE_RE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')

SEPARATOR = '=' * 80


def split_type_name(type_name):
    """Split ``pkg/msg/Type`` or ``pkg/Type`` into ``(pkg, Type)``.

    Raises
    ------
    BagError
        If the name has another form.
    """
    parts = type_name.split('/')
    if len(parts) == 3 and parts[1] == 'msg' and parts[0] and parts[2]:
        return parts[0], parts[2]
    if len(parts) == 2 and all(parts):
        return parts[0], parts[1]
    raise BagError(f'message type {type_name!r} is not of the form pkg/msg/Type')


def _share_candidates(pkg):
    """Share directories that may hold ``pkg``: ament index first, then each prefix."""
    try:
        from ament_index_python.packages import get_package_share_directory
        yield get_package_share_directory(pkg)
    except Exception:  # noqa: BLE001 - not indexed / no AMENT_PREFIX_PATH: try the prefixes
        pass
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    for prefix in prefixes + [sys.prefix]:
        yield os.path.join(prefix, 'share', pkg)


def msg_file(type_name):
    """Path of the installed ``.msg`` file of ``type_name`` (``pkg/msg/Type`` or ``pkg/Type``).

    Raises
    ------
    BagError
        If no such file is installed.
    """
    pkg, name = split_type_name(type_name)
    for share in _share_candidates(pkg):
        path = os.path.join(share, 'msg', name + '.msg')
        if os.path.isfile(path):
            return path
    raise BagError(
        f'message definition of {pkg}/msg/{name} not found: is the package {pkg!r} installed '
        f'(looked for share/{pkg}/msg/{name}.msg under AMENT_PREFIX_PATH)?')


@functools.lru_cache(maxsize=None)
def _msg_text(pkg, name):
    with open(msg_file(f'{pkg}/{name}'), encoding='utf-8') as f:
        return f.read()


def dependencies(text, package):
    """Sorted dependency types (``pkg/Type``, as written in the fields) of one ``.msg`` text."""
    deps = set()
    for match in _FIELD_TYPE_RE.finditer(text):
        field_type = match.group(1)
        if field_type in PRIMITIVE_TYPES:
            continue
        if '/' not in field_type:
            field_type = f'{package}/{field_type}'
        deps.add(field_type)
    return sorted(deps)


@functools.lru_cache(maxsize=None)
def message_definition(type_name):
    r"""Concatenated ``ros2msg`` definition of ``type_name`` as rosbag2 writes it.

    Parameters
    ----------
    type_name : str
        Full type, e.g. ``'sensor_msgs/msg/JointState'``.

    Returns
    -------
    str
        Root ``.msg`` text followed by each dependency (depth-first, sorted, once each) as
        ``'\n' + '=' * 80 + '\nMSG: pkg/Type\n' + text``.

    Raises
    ------
    BagError
        If the type or one of its dependencies is not installed.
    """
    seen = set()

    def append(pkg, name, depth):
        if depth <= 0:
            raise BagError(f'message definition of {type_name} nests too deep (cycle?)')
        text = _msg_text(pkg, name)
        out = [text]
        for dep in dependencies(text, pkg):
            if dep in seen:
                continue
            seen.add(dep)
            dep_pkg, dep_name = split_type_name(dep)
            out.append(f'\n{SEPARATOR}\nMSG: {dep}\n')
            out.append(append(dep_pkg, dep_name, depth - 1))
        return ''.join(out)

    pkg, name = split_type_name(type_name)
    return append(pkg, name, 50)
