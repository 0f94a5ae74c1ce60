# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""ROS message conventions of the plant's outputs, shared by the node, the bag reader and tests.

``sensor_msgs/FluidPressure.fluid_pressure`` is an *absolute* pressure in pascals and its
``header.frame_id`` the location of the sensor. The model, the presets, the comparison and the
reports work in gauge pressure (bar where engineers read them); the plant node adds the
atmospheric pressure (its parameter ``atmospheric_pressure``, default
:data:`ATMOSPHERIC_PRESSURE`) when it publishes, and whoever reads the messages back into
gauge pressure subtracts it (:func:`to_gauge`). The header.frame_id of each pressure topic
(where the transducer sits) is :data:`hydraulic_axis.ros.interface.PRESSURE_FRAMES`.
"""

from hydraulic_axis.ros.interface import PRESSURE_FRAMES  # noqa: F401 - re-exported

ATMOSPHERIC_PRESSURE = 101325.0  # [Pa] standard atmosphere (ISO 2533)


def time_ns(t) -> int:
    """A ``builtin_interfaces/Time`` (a header stamp, a ``/clock`` value) in nanoseconds."""
    return t.sec * 1_000_000_000 + t.nanosec


def stamp_ns(msg) -> int:
    """The ``header.stamp`` of a message in nanoseconds."""
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def to_absolute(gauge, atmospheric_pressure=ATMOSPHERIC_PRESSURE):
    """Absolute pressure [Pa] of a gauge pressure [Pa] (float or ndarray)."""
    return gauge + atmospheric_pressure


def to_gauge(absolute, atmospheric_pressure=ATMOSPHERIC_PRESSURE):
    """Gauge pressure [Pa] of an absolute pressure [Pa], e.g. a FluidPressure reading."""
    return absolute - atmospheric_pressure
