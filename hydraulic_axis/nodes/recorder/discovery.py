# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Which topics the recorder takes, and with what subscription QoS.

The topic filter (as rosbag2's ``TopicFilter``): explicit ``topics``, else every topic in the
node's namespace plus ``/clock``, hidden topics left out, ``exclude`` applied last. The QoS
adaptation: a subscription compatible with every offered (publisher) profile, weakened when a
later publisher offers less.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from hydraulic_axis.ros.interface import CLOCK


def subscription_qos(offered, depth):
    """A subscription QoS compatible with every offered (publisher) QoS profile.

    Reliable only if every publisher is reliable, transient-local only if every publisher is,
    keep-last ``depth`` (large, so that bursts wait in the queue between two drains).
    """
    reliable = bool(offered) and all(
        q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    transient = bool(offered) and all(
        q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE)


def weaker(old, new):
    """True if subscription QoS ``new`` accepts publishers that ``old`` does not match."""
    return (old.reliability == ReliabilityPolicy.RELIABLE
            and new.reliability == ReliabilityPolicy.BEST_EFFORT) or (
            old.durability == DurabilityPolicy.TRANSIENT_LOCAL
            and new.durability == DurabilityPolicy.VOLATILE)


def hidden(topic):
    """A hidden topic: a name part starting with ``_``."""
    return any(part.startswith('_') for part in topic.split('/'))


def wanted(topic, namespace, explicit, exclude):
    """True if the recorder records ``topic`` (full name).

    ``explicit``: the resolved ``topics`` (empty: every topic in ``namespace`` plus ``/clock``);
    ``exclude``: a compiled expression or None.
    """
    if exclude is not None and exclude.search(topic):
        return False
    if explicit:
        return topic in explicit
    if topic == CLOCK:
        return True
    ns = namespace.rstrip('/')
    return topic.startswith(ns + '/') and not hidden(topic)


def header_first(msg_class):
    """True if the message's first field is a ``std_msgs/Header``."""
    fields = msg_class.get_fields_and_field_types()
    return bool(fields) and next(iter(fields.values())) == 'std_msgs/Header'
