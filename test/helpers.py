# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Helpers the tests share (not part of the package): a sample bag and a PNG check.

The test files import them as ``from helpers import ...`` (pytest puts ``test/`` on the path).
"""

from builtin_interfaces.msg import Time
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Float64, Header

from hydraulic_axis.bag import BagWriter, qos_profiles_to_yaml

T0 = 1_700_000_000_000_000_000
HASH = 'RIHS01_' + 'ab' * 32
TOPICS = {
    '/hydraulic_axis/joint_states': 'sensor_msgs/msg/JointState',
    '/hydraulic_axis/pressure_a': 'sensor_msgs/msg/FluidPressure',
    '/hydraulic_axis/flow_a': 'std_msgs/msg/Float64',
    '/clock': 'rosgraph_msgs/msg/Clock',
}


def stamp(ns):
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def sample_messages(n, t0=T0, dt=1_000_000):
    """(topic, ros message, log_time, publish_time, cdr) for n steps of all four topics.

    The CDR bytes are kept: rclpy leaves alignment padding uninitialised, so serialising the
    same message twice need not give the same bytes.
    """
    out = []
    for k in range(n):
        t = t0 + k * dt
        out.append(('/hydraulic_axis/joint_states', JointState(
            header=Header(stamp=stamp(t), frame_id='base'),
            name=['piston'], position=[0.001 * k], velocity=[-0.5 + k * 1e-3],
            effort=[1e4 + k]), t + 1000, t))
        out.append(('/hydraulic_axis/pressure_a', FluidPressure(
            header=Header(stamp=stamp(t), frame_id=''),
            fluid_pressure=1e5 + 17.25 * k, variance=0.0), t + 2000, t))
        out.append(('/hydraulic_axis/flow_a', Float64(data=1e-5 * k - 3e-4), t + 3000, t + 5))
        out.append(('/clock', Clock(clock=stamp(t)), t + 4000, t))
    return [(topic, msg, log, pub, serialize_message(msg)) for topic, msg, log, pub in out]


def write_bag(path, messages, **kwargs):
    qos = qos_profiles_to_yaml([QoSProfile(depth=100)])
    with BagWriter(path, **kwargs) as writer:
        for topic, type_name in TOPICS.items():
            writer.add_topic(topic, type_name, qos, HASH)
        for topic, _, log_time, pub_time, data in messages:
            writer.write(topic, data, log_time, pub_time)
    return writer


def check_png_figure(path, size=None, min_colours=4, min_ink=0.02):
    """Decode the PNG at ``path`` and check it is a drawn figure; its (height, width).

    Raises AssertionError when the file does not decode as PNG, is not ``size`` =
    (height, width) [px] (when given), has fewer than ``min_colours`` distinct colours, or
    less than ``min_ink`` of its pixels differ from the background (its most common colour).
    """
    import matplotlib.image
    import numpy as np

    with open(path, 'rb') as f:
        assert f.read(8) == b'\x89PNG\r\n\x1a\n', f'{path}: not a PNG file'
    image = matplotlib.image.imread(str(path), format='png')
    assert image.ndim == 3 and image.shape[2] in (3, 4), (path, image.shape)
    shape = image.shape[:2]
    if size is not None:
        assert tuple(shape) == tuple(size), (path, shape, size)
    pixels = (image[..., :3].reshape(-1, 3) * 255).round().astype(np.uint8)
    colours, counts = np.unique(pixels, axis=0, return_counts=True)
    assert len(colours) >= min_colours, (path, len(colours))
    ink = 1.0 - counts.max() / counts.sum()
    assert ink >= min_ink, (path, ink)
    return shape
