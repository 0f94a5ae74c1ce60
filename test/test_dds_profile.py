# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The package's Fast DDS profile: used only when the user has none, and accepted by Fast DDS."""

import os
import subprocess
import sys
import xml.etree.ElementTree as ET

from hydraulic_axis.ros.util import PROFILE_VARIABLES, use_dds_profile
from hydraulic_axis.testing import isolated_domain

NS = '{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}'


def _clear(monkeypatch):
    """Unset both variables; monkeypatch restores them, also after use_dds_profile set one."""
    for name in PROFILE_VARIABLES:
        monkeypatch.setenv(name, '')
        monkeypatch.delenv(name)


def test_profile_sets_short_heartbeat_and_announcement_periods(monkeypatch):
    _clear(monkeypatch)
    monkeypatch.delenv('RMW_IMPLEMENTATION', raising=False)
    path = use_dds_profile()
    assert path is not None and os.environ[PROFILE_VARIABLES[0]] == str(path)
    writer = ET.parse(path).getroot().find(f'{NS}data_writer')
    assert writer.get('is_default_profile') == 'true'
    period = writer.find(f'{NS}times/{NS}heartbeatPeriod')
    assert (period.find(f'{NS}sec').text, period.find(f'{NS}nanosec').text) == ('0', '100000000')
    participant = ET.parse(path).getroot().find(f'{NS}participant')
    assert participant.get('is_default_profile') == 'true'
    period = participant.find(f'{NS}rtps/{NS}builtin/{NS}discovery_config/{NS}leaseAnnouncement')
    assert (period.find(f'{NS}sec').text, period.find(f'{NS}nanosec').text) == ('0', '500000000')


def test_a_profile_of_the_users_or_another_middleware_is_left_alone(monkeypatch, tmp_path):
    for name in PROFILE_VARIABLES:
        _clear(monkeypatch)
        monkeypatch.setenv(name, str(tmp_path / 'mine.xml'))
        assert use_dds_profile() is None
        assert os.environ[name] == str(tmp_path / 'mine.xml')
    _clear(monkeypatch)
    monkeypatch.setenv('RMW_IMPLEMENTATION', 'rmw_cyclonedds_cpp')
    assert use_dds_profile() is None
    assert not any(os.environ.get(name) for name in PROFILE_VARIABLES)


def test_fast_dds_loads_the_profile_without_complaint():
    script = ('from hydraulic_axis.ros.util import rclpy_init\n'
              'import rclpy\n'
              'from std_msgs.msg import Float64\n'
              'rclpy_init()\n'
              'node = rclpy.create_node("profile_check")\n'
              'node.create_publisher(Float64, "x", 10)\n'
              'import os; print(os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"])\n')
    with isolated_domain() as env:
        env = {k: v for k, v in env.items() if k not in PROFILE_VARIABLES}
        proc = subprocess.run([sys.executable, '-c', script], env=env, capture_output=True,
                              text=True, timeout=60)
    output = proc.stdout + proc.stderr  # Fast DDS logs its errors on stdout
    assert proc.returncode == 0, output
    assert proc.stdout.strip().endswith('fastdds_profile.xml'), output
    assert 'XMLPARSER' not in output and 'Error' not in output, output
