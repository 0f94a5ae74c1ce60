# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""hydraulic_axis.ros.diagnostics: levels from thresholds, and the array on /diagnostics."""

from diagnostic_msgs.msg import DiagnosticArray
import rclpy
from rclpy.signals import SignalHandlerOptions

from hydraulic_axis.ros.diagnostics import Diagnostics, ERROR, level, OK, Status, values, WARN
from hydraulic_axis.ros.util import rclpy_init
from hydraulic_axis.testing import isolated_domain, Observer


def test_thresholds_set_the_level_and_the_message():
    s = Status()
    s.value('steps per second', 1000.0, unit='Hz', warn_below=990.0, error_below=900.0)
    s.value('name', 'plant')
    assert s.level == OK and s.message() == 'OK'
    s.value('overruns', 3, warn_above=0, error_above=10)
    assert s.level == WARN and s.message() == 'overruns 3 > 0'
    s.value('lateness p99', 1500.0, unit='us', warn_above=500.0, error_above=1000.0)
    assert s.level == ERROR
    assert 'lateness p99 1500 us > 1000' in s.message()
    s.value('free disk', 5e8, unit='B', warn_below=1e9, error_below=1e8)
    assert s.level == ERROR and 'free disk 5e+08 B < 1e+09' in s.message()
    assert [kv.key for kv in s.values] == ['steps per second [Hz]', 'name', 'overruns',
                                           'lateness p99 [us]', 'free disk [B]']
    nan = Status()
    nan.value('cavitation time', float('nan'), unit='s')
    assert nan.level == ERROR


def test_array_on_slash_diagnostics_with_node_name_and_hardware_id():
    with isolated_domain(), Observer(namespace='/hydraulic_axis') as obs:
        obs.subscribe('/diagnostics', DiagnosticArray)
        context = rclpy.Context()
        rclpy_init(context=context, signal_handler_options=SignalHandlerOptions.NO)
        try:
            node = rclpy.create_node('recorder', namespace='/hydraulic_axis', context=context)
            diag = Diagnostics(node, timer=False)
            diag.add('messages', lambda s: s.value('lost', 2, warn_above=0))
            diag.add('disk', lambda s: s.value('free', 1e10, unit='B', warn_below=1e9))
            diag.add('broken', lambda s: 1 / 0)
            obs.wait_for_matched(diag.publisher)
            diag.update()
            msg = obs.wait_for('/diagnostics', lambda m: True)
            node.destroy_node()
        finally:
            rclpy.try_shutdown(context=context)
    names = [s.name for s in msg.status]
    assert names == ['recorder: messages', 'recorder: disk', 'recorder: broken']
    assert {s.hardware_id for s in msg.status} == {'hydraulic_axis'}
    assert [level(s) for s in msg.status] == [WARN, OK, ERROR]
    assert values(msg.status[0]) == {'lost': '2'}
    assert values(msg.status[1]) == {'free [B]': '1e+10'}
    assert 'ZeroDivisionError' in msg.status[2].message
