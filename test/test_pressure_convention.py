# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Absolute pressures on the wire, gauge pressures in the model and the comparison.

A bag holds sensor_msgs/FluidPressure as the plant publishes it (absolute [Pa]); reading it
back gives the model's gauge pressure, for the default atmospheric pressure and for one given
with ``compare --atmospheric-pressure``.
"""

import json
import subprocess

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import FluidPressure

from hydraulic_axis.bag import BagWriter
from hydraulic_axis.compare.bag_loader import read_bag, write_bag
from hydraulic_axis.compare.loaders import from_model
from hydraulic_axis.errors import EXIT_USAGE
from hydraulic_axis.ros.conventions import ATMOSPHERIC_PRESSURE, PRESSURE_FRAMES, to_gauge
from hydraulic_axis.ros.processes import executable

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

CLI = executable('hydraulic-axis')


@pytest.fixture(scope='module')
def model_trace():
    from hydraulic_axis.model import load_preset, simulate
    from hydraulic_axis.model.valve_program import ValveProgram
    return from_model(simulate(load_preset('paper_simulation'), ValveProgram(), 3.0))


def test_conventions():
    assert ATMOSPHERIC_PRESSURE == 101325.0
    assert PRESSURE_FRAMES == {'pressure_a': 'port_a', 'pressure_b': 'port_b',
                               'supply_pressure': 'supply'}
    assert to_gauge(2.1e7 + 101325.0) == 2.1e7


def test_a_bag_of_absolute_pressures_reads_back_as_gauge(tmp_path):
    """Messages written by hand, as another tool would: 5 bar gauge at 0.9 bar ambient."""
    with BagWriter(tmp_path / 'rig') as writer:
        for topic in ('/hydraulic_axis/pressure_a', '/hydraulic_axis/pressure_b'):
            writer.add_topic(topic, 'sensor_msgs/msg/FluidPressure')
        for i in range(100):
            stamp = 1_000_000_000 + i * 1_000_000
            for topic, gauge in (('/hydraulic_axis/pressure_a', 5e5),
                                 ('/hydraulic_axis/pressure_b', 1e5 * i)):
                m = FluidPressure(fluid_pressure=gauge + 90000.0)
                m.header.stamp.sec, m.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
                m.header.frame_id = topic.rsplit('_', 1)[-1]
                writer.write(topic, serialize_message(m), stamp, stamp)
    trace = read_bag(tmp_path / 'rig', atmospheric_pressure=90000.0)
    np.testing.assert_allclose(trace['p_a'], 5e5, rtol=0, atol=1e-6)
    np.testing.assert_allclose(trace['p_b'], 1e5 * np.arange(100), rtol=0, atol=1e-6)
    default = read_bag(tmp_path / 'rig')
    np.testing.assert_allclose(default['p_a'], 5e5 + 90000.0 - 101325.0, rtol=0, atol=1e-6)


@pytest.mark.slow
def test_compare_atmospheric_pressure_option(tmp_path, model_trace):
    write_bag(model_trace, tmp_path / 'bag')  # absolute with the default 101325 Pa

    def features(*args):
        result = subprocess.run([CLI, 'compare', str(tmp_path / 'bag'), '--json', *args],
                                capture_output=True, text=True, timeout=120)
        assert result.returncode in (0, 1), result.stderr
        return json.loads(result.stdout)['features']

    default = features()
    same = features('--atmospheric-pressure', '101325')
    vacuum = features('--atmospheric-pressure', '0')
    for name in ('p_a_motion_bar', 'p_b_motion_bar', 'p_a_end_bar'):
        assert same[name]['simulated'] == default[name]['simulated']
        # nothing subtracted: the readings stay absolute, 1.01325 bar above the gauge values
        assert vacuum[name]['simulated'] == pytest.approx(default[name]['simulated'] + 1.01325,
                                                          abs=0.02), name
    bad = subprocess.run([CLI, 'compare', str(tmp_path / 'bag'), '--atmospheric-pressure',
                          '-5'], capture_output=True, text=True, timeout=60)
    assert bad.returncode == EXIT_USAGE and '--atmospheric-pressure' in bad.stderr
