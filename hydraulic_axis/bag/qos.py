# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Conversion between rclpy QoS profiles and rosbag2's ``offered_qos_profiles`` YAML.

The only module of :mod:`hydraulic_axis.bag` that imports rclpy.
"""

from rclpy.duration import Duration
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)

from hydraulic_axis.bag.errors import BagError
from hydraulic_axis.bag.qosyaml import (dump_profiles, DURATION_KEYS, duration_to_ns,
                                        load_profiles, ns_to_duration)

_ENUMS = {
    'history': HistoryPolicy,
    'reliability': ReliabilityPolicy,
    'durability': DurabilityPolicy,
    'liveliness': LivelinessPolicy,
}


def qos_to_dict(profile):
    """Profile dict (rosbag2 version 9 keys, enum names as strings) of an rclpy QoSProfile."""
    out = {
        'history': HistoryPolicy(profile.history).name.lower(),
        'depth': int(profile.depth),
        'reliability': ReliabilityPolicy(profile.reliability).name.lower(),
        'durability': DurabilityPolicy(profile.durability).name.lower(),
        'deadline': ns_to_duration(profile.deadline.nanoseconds),
        'lifespan': ns_to_duration(profile.lifespan.nanoseconds),
        'liveliness': LivelinessPolicy(profile.liveliness).name.lower(),
        'liveliness_lease_duration': ns_to_duration(
            profile.liveliness_lease_duration.nanoseconds),
        'avoid_ros_namespace_conventions': bool(profile.avoid_ros_namespace_conventions),
    }
    return out


def dict_to_qos(data):
    """rclpy QoSProfile of a profile dict (as parsed from ``offered_qos_profiles``)."""
    kwargs = {}
    for key, enum in _ENUMS.items():
        value = data[key]
        try:
            kwargs[key] = enum(value) if isinstance(value, int) else enum[str(value).upper()]
        except (KeyError, ValueError):
            raise BagError(f'QoS {key} {value!r} is not one of '
                           f'{", ".join(e.name.lower() for e in enum)}') from None
    depth = int(data['depth'])
    for key in DURATION_KEYS:
        kwargs[key] = Duration(nanoseconds=duration_to_ns(data[key]))
    kwargs['avoid_ros_namespace_conventions'] = bool(data['avoid_ros_namespace_conventions'])
    if kwargs['history'] == HistoryPolicy.KEEP_LAST and depth <= 0:
        depth = 1
    return QoSProfile(depth=depth, **kwargs)


def qos_profiles_to_yaml(profiles):
    """``offered_qos_profiles`` YAML (version 9: list of maps) of rclpy QoS profiles.

    Parameters
    ----------
    profiles : iterable of rclpy.qos.QoSProfile
        One per publisher, e.g. ``[i.qos_profile for i in node.get_publishers_info_by_topic(t)]``.
    """
    return dump_profiles([qos_to_dict(p) for p in profiles])


def qos_profiles_from_yaml(text):
    """rclpy QoS profiles of an ``offered_qos_profiles`` YAML string (``[]`` when empty)."""
    return [dict_to_qos(p) for p in load_profiles(text)]


qos_to_yaml_list = qos_profiles_to_yaml
