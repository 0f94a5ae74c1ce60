# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``offered_qos_profiles`` YAML (rosbag2 version 9 form) without rclpy.

A profile is a dict with the keys of :data:`QOS_KEYS`; enum policies are strings
(``keep_last``, ``reliable``, ...), durations are ``{'sec': int, 'nsec': int}``.
"""

from hydraulic_axis import yamlutil
from hydraulic_axis.bag.errors import BagError

QOS_KEYS = ('history', 'depth', 'reliability', 'durability', 'deadline', 'lifespan',
            'liveliness', 'liveliness_lease_duration', 'avoid_ros_namespace_conventions')
DURATION_KEYS = ('deadline', 'lifespan', 'liveliness_lease_duration')
INFINITE_NS = 9223372036854775807
INFINITE = {'sec': 9223372036, 'nsec': 854775807}


def _dump_duration(value):
    return f'sec: {int(value["sec"])}\n    nsec: {int(value["nsec"])}'


def dump_profiles(profiles):
    """Serialise a list of profile dicts as rosbag2 does (yaml-cpp block style).

    Returns
    -------
    str
        ``''`` for an empty list, else a YAML sequence of maps.
    """
    lines = []
    for p in profiles:
        missing = [k for k in QOS_KEYS if k not in p]
        if missing:
            raise BagError(f'QoS profile lacks {", ".join(missing)}')
        lines.append(f'- history: {p["history"]}')
        lines.append(f'  depth: {int(p["depth"])}')
        lines.append(f'  reliability: {p["reliability"]}')
        lines.append(f'  durability: {p["durability"]}')
        for key in ('deadline', 'lifespan'):
            lines.append(f'  {key}:\n    {_dump_duration(p[key])}')
        lines.append(f'  liveliness: {p["liveliness"]}')
        lines.append(f'  liveliness_lease_duration:\n    '
                     f'{_dump_duration(p["liveliness_lease_duration"])}')
        lines.append('  avoid_ros_namespace_conventions: '
                     f'{"true" if p["avoid_ros_namespace_conventions"] else "false"}')
    return '\n'.join(lines)


def load_profiles(text):
    """Parse ``offered_qos_profiles`` YAML into a list of profile dicts.

    Raises
    ------
    BagError
        If the text is not a YAML list of maps with the rosbag2 keys.
    """
    if not text or not text.strip():
        return []
    try:
        data = yamlutil.safe_load(text)
    except yamlutil.YAMLError as exc:
        raise BagError(f'offered_qos_profiles is not YAML: {exc}'.splitlines()[0]) from None
    if data is None:
        return []
    if not isinstance(data, list) or not all(isinstance(p, dict) for p in data):
        raise BagError('offered_qos_profiles is not a YAML list of maps')
    for p in data:
        missing = [k for k in QOS_KEYS if k not in p]
        if missing:
            raise BagError(f'offered_qos_profiles entry lacks {", ".join(missing)}')
    return data


def ns_to_duration(ns):
    """``{'sec', 'nsec'}`` of a duration in ns (the infinite duration maps to rosbag2's)."""
    ns = int(ns)
    if ns >= INFINITE_NS:
        return dict(INFINITE)
    return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}


def duration_to_ns(value):
    """Duration in ns of a ``{'sec', 'nsec'}`` map."""
    ns = int(value['sec']) * 1_000_000_000 + int(value['nsec'])
    return min(ns, INFINITE_NS)
