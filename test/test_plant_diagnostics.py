# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The plant's /diagnostics from a real plant_node process over DDS (levels, overrun, watchdog)."""

import os
import signal
import time

from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import Float64

from hydraulic_axis.ros.diagnostics import level, OK, values, WARN
from hydraulic_axis.testing import (isolated_domain, NodeProcess, Observer, start_plant,
                                    wait_for)

NS = '/hydraulic_axis'
START = 60.0   # [s] a cold start compiles the model kernel
LIVE = 120.0   # [s] liveness bound on a loaded machine (not a measurement)
NAME = 'plant: step loop'


def _loop(msg):
    found = [s for s in msg.status if s.name == NAME]
    return found[0] if found else None


def _reports(obs):
    return [s for s in map(_loop, obs.values('/diagnostics')) if s is not None]


def test_overrun_and_watchdog_trip_are_reported_in_real_time():
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        obs.subscribe('/diagnostics', DiagnosticArray)
        pub = obs.publisher('valve_command', Float64)
        with start_plant(env, parameters={'command_timeout': 0.2}) as plant:
            obs.wait_for('/diagnostics', lambda m: _loop(m) is not None, timeout=START,
                         what='a plant report')
            obs.wait_for_matched(pub, timeout=START)
            for _ in range(20):
                pub.publish(Float64(data=0.05))
            pub.publish(Float64(data=3.0))   # clamped
            # then silence: the watchdog trips after command_timeout
            tripped = obs.wait_for(
                '/diagnostics', lambda m: _loop(m) is not None
                and int(values(_loop(m))['watchdog trips total']) >= 1,
                timeout=LIVE, what='a report of the watchdog trip')
            before = _reports(obs)
            obs.clear('/diagnostics')
            os.kill(plant.pid, signal.SIGSTOP)
            time.sleep(0.05)
            os.kill(plant.pid, signal.SIGCONT)
            late = obs.wait_for(
                '/diagnostics', lambda m: _loop(m) is not None
                and int(values(_loop(m))['overruns']) > 0,
                timeout=LIVE, what='a report with overruns after SIGSTOP')
            # and the next report: the catch-up may straddle two periods
            n = obs.count('/diagnostics')
            wait_for(lambda: obs.count('/diagnostics') > n, LIVE, what='one more report')
            assert plant.stop() == 0, plant.output()
    status = _loop(late)
    assert status.hardware_id == 'hydraulic_axis'
    assert level(status) >= WARN and 'overruns' in status.message
    v = values(status)
    for key in ('steps per second [Hz]', 'lateness p99 [us]', 'steps', 'watchdog trips',
                'ignored commands', 'bad outputs', 'cavitation time [s]',
                'line nodes cavitating'):
        assert key in v, key
    # stopped for >= 50 ms: about 50 steps start more than one period late
    assert sum(int(values(s)['overruns']) for s in _reports(obs)) >= 10
    trip = _loop(tripped)
    assert int(values(trip)['watchdog trips total']) == 1
    assert values(trip)['valve centred by watchdog'] == 'true'
    assert level(trip) >= WARN and 'valve centred' in trip.message
    assert sum(int(values(s)['clamped commands']) for s in before) == 1
    assert sum(int(values(s)['commands']) for s in before) == 21


def test_normal_running_under_the_simulated_clock_is_ok():
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        obs.subscribe('/diagnostics', DiagnosticArray)
        with start_plant(env, clock_mode='simulated',
                         parameters={'real_time_factor': 0.0}) as plant:
            obs.wait_for('/diagnostics', lambda m: _loop(m) is not None, timeout=START,
                         what='a plant report')
            valve = NodeProcess('valve_command_node', env=env, ros_args=[
                '-r', f'__ns:={NS}', '-p', 'use_sim_time:=true', '-p', 'repetitions:=2',
                '-p', 'hold_time:=0.5', '-p', 'shutdown_when_done:=true',
                '-p', 'wait_for_subscribers:=1'])
            assert valve.wait(timeout=10 * START) == 0, valve.output()
            # a report after the program: its steps are all counted
            n = obs.count('/diagnostics')
            wait_for(lambda: obs.count('/diagnostics') > n, LIVE, what='a report after the run')
            assert plant.stop() == 0, plant.output()
    reports = _reports(obs)
    status = reports[-1]
    v = values(status)
    assert int(v['steps']) >= 4000 and float(v['simulated time [s]']) >= 4.0, v
    assert 'real-time factor' in v and 'steps per second [Hz]' not in v
    assert all(level(s) == OK for s in reports), [(s.message, values(s)) for s in reports]
    assert int(v['sync timeouts']) == 0 and int(v['ack timeouts']) == 0
