# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""valve_command_node alone (driven by a test /clock) and with plant_node (the paper's run)."""

import re
import signal
import statistics

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64

from hydraulic_axis.model.valve_program import ValveProgram
from hydraulic_axis.testing import (gauge_pressure, isolated_domain, NodeProcess, Observer,
                                    plant_topics, stamp_ns, wait_for)

NS = '/hydraulic_axis'
START = 60.0
STROKE = 0.2


def valve(env, *ros_args):
    return NodeProcess('valve_command_node', ros_args=['-r', f'__ns:={NS}', *ros_args], env=env)


def program_start_ns(log):
    found = re.search(r'program started at t = ([0-9.]+) s', log)
    assert found, log
    return int(round(float(found.group(1)) * 1e9))


# Real time against the valve node's wall clock: a plant that stalls catches up with the command
# it holds then, so a stall across an edge shortens the pulse it applies (the piston 25 mm short
# of the stop once on a loaded machine: some 125 ms; doc/ros.md): alone on the cores (pytest.ini)
@pytest.mark.exclusive
def test_paper_experiment_in_real_time():
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        for topic, msg_type in plant_topics().items():
            obs.subscribe(topic, msg_type)
        obs.subscribe('valve_command', Float64)
        with NodeProcess('plant_node', ros_args=['-r', f'__ns:={NS}'], env=env) as plant:
            obs.wait_for_subscribers('valve_command', 1, timeout=START)
            obs.wait_for_count('joint_states', 100, timeout=START)
            # SCHED_FIFO where permitted: other processes must not delay the edges
            node = valve(env, '-p', 'shutdown_when_done:=true', '-p', 'hold_time:=0.5',
                         '-p', 'wait_for_subscribers:=2', '-p', 'thread_priority:=50')
            assert node.wait(timeout=START) == 0, node.output()
            valve_log = node.output()
            node.stop()
            assert plant.stop(signal.SIGINT) == 0, plant.output()
            plant_log = plant.output()
        obs.drain()
        commands = obs.messages('valve_command')
        states = [r.msg for r in obs.messages('joint_states')]
        p_a = {stamp_ns(m): gauge_pressure(m) for m in obs.values('pressure_a')}
        p_b = {stamp_ns(m): gauge_pressure(m) for m in obs.values('pressure_b')}

    t0 = program_start_ns(valve_log)
    values = [r.msg.data for r in commands]
    assert set(values) == {0.0, 1.0}
    rise = next(i for i, v in enumerate(values) if v == 1.0)
    fall = next(i for i in range(rise, len(values)) if values[i] == 0.0)
    assert all(v == 0.0 for v in values[:rise]) and all(v == 1.0 for v in values[rise:fall])
    assert all(v == 0.0 for v in values[fall:])
    rise_ns, fall_ns = commands[rise].source_ns, commands[fall].source_ns
    # How close to the program the edges come (and the 100 Hz rate) are figures of
    # bench/bench_timing.py. Here what load cannot change: an edge is never published before
    # its time (1 ms for clock granularity), and the pulse comes in the program's order.
    assert rise_ns >= t0 + 999_000_000, ((rise_ns - t0) * 1e-9, valve_log)
    assert fall_ns >= t0 + 1_999_000_000, ((fall_ns - t0) * 1e-9, valve_log)
    assert rise > 10 and len(values) - fall > 10, 'zeros are published too'

    x = [m.position[0] for m in states]
    t = [stamp_ns(m) for m in states]
    assert x[0] == 0.0 and max(x) <= STROKE + 1e-9
    assert x[-1] >= STROKE - 1e-6, ('the piston must reach and stay at the extended stop',
                                    x[-1], plant_log)
    at_stop = next(i for i, xi in enumerate(x) if xi >= STROKE - 1e-6)
    # in plant time, from the first step that moved the piston (the plant applied the rise)
    onset = next(i for i, xi in enumerate(x) if xi > 0.0)
    stop_after = (t[at_stop] - t[onset]) * 1e-9
    assert 0.85 < stop_after < 1.0, stop_after  # paper: 1.95 s - 1.0 s
    moving = [i for i, m in enumerate(states) if m.velocity[0] > 0.1]
    v = statistics.median(states[i].velocity[0] for i in moving)
    assert 0.18 < v < 0.24, v  # paper: 0.2 m/s
    steady = [t[i] for i in moving[len(moving) // 4: 3 * len(moving) // 4]]
    p_b_motion = statistics.median(p_b[s] for s in steady if s in p_b)
    assert abs(p_b_motion - 6.5e5) < 1e5, p_b_motion  # paper: 6.5 bar
    # the model reaches the stop ~0.944 s after the rise; p_A is at the supply ~25 ms later
    # and stays there until the fall (~56 ms after the stop in plant time), trapped after it
    end = [s for s in t if t[at_stop] + 30_000_000 < s < t[at_stop] + 45_000_000]
    assert len(end) > 10, (stop_after, len(end))
    assert min(p_a[s] for s in end if s in p_a) > 200e5  # paper: p_A -> 210 bar at the stop
    assert max(p_b[s] for s in end if s in p_b) < 1e5  # ... and p_B -> 0


def test_simulated_time_one_answer_per_clock():
    program = ValveProgram(start_delay=0.5, on_time=0.5, pause=0.5, repetitions=2,
                           direction='alternate')
    ticks = [round(0.1 * i, 3) for i in range(15)] + [1.55] + \
        [round(1.6 + 0.1 * i, 3) for i in range(8)]
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        obs.subscribe('valve_command', Float64)
        clock = obs.publisher('/clock', Clock, QoSProfile(
            depth=10, reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL))
        node = valve(env, '-p', 'use_sim_time:=true', '-p', 'start_delay:=0.5',
                     '-p', 'on_time:=0.5', '-p', 'pause:=0.5', '-p', 'repetitions:=2',
                     '-p', 'direction:=alternate', '-p', 'shutdown_when_done:=true',
                     '-p', 'hold_time:=0.2')
        try:
            obs.wait_for_matched(clock, timeout=START)
            obs.wait_for_publishers('valve_command', timeout=START)
            for i, t in enumerate(ticks):
                ns = int(round(t * 1e9))
                clock.publish(_clock(ns))
                wait_for(lambda: obs.count('valve_command') >= i + 1 or not node.alive(),
                         10.0, what=f'the answer to /clock {t} s')
                if not node.alive():
                    break
            status = node.wait(timeout=10.0)
            log = node.output()
        finally:
            node.stop()
    answers = obs.values('valve_command')
    assert status == 0, log
    assert [m.data for m in answers] == [program(t) for t in ticks[:len(answers)]]
    assert ticks[len(answers) - 1] >= program.end_time + 0.2 - 1e-9
    assert {m.data for m in answers} == {0.0, 1.0, -1.0}
    assert 'program edge at 1.5 s lies between /clock ticks' in log


def _clock(ns):
    msg = Clock()
    msg.clock.sec = ns // 1_000_000_000
    msg.clock.nanosec = ns % 1_000_000_000
    return msg


def test_invalid_program_exits_2_and_signals_exit_0():
    with isolated_domain() as env:
        bad = valve(env, '-p', 'ramp_time:=0.6')
        status = bad.wait(timeout=START)
        bad.stop()
        assert status == 2, bad.output()
        assert 'ramp_time' in bad.output()
        for sig in (signal.SIGINT, signal.SIGTERM):
            with Observer(namespace=NS) as obs:
                obs.subscribe('valve_command', Float64)
                node = valve(env, '-p', 'wait_for_subscribers:=1', '-p', 'rate:=50.0')
                obs.wait_for_count('valve_command', 5, timeout=START)
                assert node.stop(sig) == 0, node.output()
