# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The package's Fast DDS profile: used only when the user has none, and accepted by Fast DDS."""

import os
import subprocess
import sys
import xml.etree.ElementTree as ET

from hydraulic_axis.ros.util import (fifo_permitted, middleware_threads, PROFILE_VARIABLES,
                                     use_dds_profile)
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


def test_a_profile_of_the_users_keeps_its_own_thread_settings(tmp_path):
    """The package's profile puts the middleware threads at SCHED_FIFO 40 where permitted
    (test_realtime_overload checks that); a profile of the user's (here ours at 30) is Fast
    DDS's to apply, also with thread_priority:=0, and the plant says what they run with."""
    import shutil
    import time

    from hydraulic_axis.paths import config_dir
    from hydraulic_axis.testing import NodeProcess

    mine = tmp_path / 'mine.xml'
    shutil.copy(config_dir() / 'fastdds_profile.xml', mine)
    mine.write_text(mine.read_text().replace('<priority>40</priority>', '<priority>30</priority>'))
    permitted = fifo_permitted(30)
    with isolated_domain() as env:
        env = {k: v for k, v in env.items() if k not in PROFILE_VARIABLES}
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(mine)
        plant = NodeProcess('plant_node', env=env, ros_args=['-p', 'thread_priority:=0'])
        try:
            deadline = time.monotonic() + 60.0
            while 'plant ready' not in plant.output() and time.monotonic() < deadline:
                time.sleep(0.1)
            assert 'plant ready' in plant.output(), plant.output()
            threads = middleware_threads(plant.pid)
        finally:
            assert plant.stop() == 0, plant.output()
    assert threads and set(threads.values()) == ({30} if permitted else {0}), threads
    if permitted:
        assert 'middleware threads: SCHED_FIFO priority 30' in plant.output(), plant.output()


def test_without_real_time_permission_the_profile_has_no_thread_settings(tmp_path):
    """Where SCHED_FIFO is not permitted Fast DDS gets a copy of the profile without its thread
    settings (it would log an error for every thread it cannot set): the same profile
    otherwise, and accepted without complaint."""
    from hydraulic_axis.paths import config_dir
    from hydraulic_axis.ros.util import profile_without_thread_settings, THREAD_SETTINGS

    path = profile_without_thread_settings(config_dir() / 'fastdds_profile.xml')
    assert path == profile_without_thread_settings(config_dir() / 'fastdds_profile.xml')
    full = ET.parse(config_dir() / 'fastdds_profile.xml').getroot()
    copy = ET.parse(path).getroot()

    settings = [e for name in THREAD_SETTINGS for e in full.iter(NS + name)]
    assert settings
    # every element but the thread settings (and what they hold), unchanged
    assert len(list(copy.iter())) == len(list(full.iter())) - sum(len(list(e.iter()))
                                                                  for e in settings)
    for name in THREAD_SETTINGS:
        assert full.find(f'.//{NS}{name}') is not None and copy.find(f'.//{NS}{name}') is None
    assert copy.find(f'.//{NS}heartbeatPeriod') is not None
    assert copy.find(f'.//{NS}useBuiltinTransports').text == 'false'
