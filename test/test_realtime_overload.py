# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""An overloaded real-time plant, made for real: its process frozen (SIGSTOP) while it runs.

What doc/ros.md ("Real time and overload") promises of a plant that falls behind the wall clock:
it warns while it runs, with the lag; its statistics, its ``step_statistics`` and the bag's
custom_data count the late steps and the largest lag; a stall is caught up without moving a
valve edge in plant time; a lag beyond ``max_catch_up`` is skipped and said; and a plant asked
to stop while it lags first computes every step due before the request, so the bag covers the
valve program. The freeze is a real stall (every thread of the process stops, its middleware
too); the checks read what the plant reports and what the bag holds, not the wall clock.
"""

import json
import os
import re
import signal
import time

from diagnostic_msgs.msg import DiagnosticArray
import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from hydraulic_axis.bag import open_bag
from hydraulic_axis.ros.conventions import stamp_ns
from hydraulic_axis.ros.diagnostics import ERROR, level, values
from hydraulic_axis.ros.interface import DIAGNOSTICS, STEP_STATISTICS_KEY
from hydraulic_axis.ros.util import fifo_permitted, thread_scheduling
from hydraulic_axis.testing import isolated_domain, NodeProcess, Observer, wait_for

# one controlled stall is judged by what the plant reports of it: alone, after the shared phase,
# so that the load of other tests adds no stalls of its own (pytest.ini, `exclusive`)
pytestmark = pytest.mark.exclusive

NS = '/hydraulic_axis'
START = 60.0
STEP_LOOP = 'plant: step loop'
STEP_NS = 1_000_000


def program_start_ns(log):
    found = re.search(r'program started at t = ([0-9.]+) s', log)
    assert found, log
    return int(round(float(found.group(1)) * 1e9))


def freeze(process, at_ns, length_s, during=None):
    """SIGSTOP ``process`` at system time ``at_ns`` for ``length_s``; ``during()`` meanwhile."""
    time.sleep(max(at_ns - time.time_ns(), 0) * 1e-9)
    os.kill(process.pid, signal.SIGSTOP)
    try:
        frozen = time.time_ns()
        if during is not None:
            during()
        time.sleep(max(frozen + int(length_s * 1e9) - time.time_ns(), 0) * 1e-9)
    finally:
        os.kill(process.pid, signal.SIGCONT)
    return frozen


def run_axis(tmp_path, plant_args=(), stall=None, on_time=1.0, stop_while_frozen=False,
             diagnostics=None, said=None):
    """Recorder, plant and valve node in real time; ``stall(start_ns)`` -> (at_ns, length_s).

    Returns (plant log, plant statistics, bag, valve log, frozen at [ns], stop sent [ns]);
    ``diagnostics``: a list that gets the plant's ``/diagnostics`` statuses; ``said(status)``:
    the plant is stopped only once a status of its step loop satisfies it (its report comes
    once a second, at a phase of its own, so the one after a stall may follow the program's end).
    """
    bag_dir = tmp_path / 'bag'
    stats_file = tmp_path / 'stats.json'
    stop_sent = frozen = None
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        obs.subscribe(DIAGNOSTICS, DiagnosticArray)
        recorder = NodeProcess('recorder_node', env=env, ros_args=[
            '-r', f'__ns:={NS}', '-p', f'output:={bag_dir}'])
        plant = NodeProcess('plant_node', env=env, ros_args=[
            '-r', f'__ns:={NS}', '-p', f'stats_file:={stats_file}', *plant_args])
        valve = None
        try:
            wait_for(lambda: 'plant ready' in plant.output(), START, what='plant ready')
            # the plant's /diagnostics matched before anything is judged from them
            obs.wait_for_publishers(DIAGNOSTICS, timeout=START)
            valve = NodeProcess('valve_command_node', env=env, ros_args=[
                '-r', f'__ns:={NS}', '-p', 'wait_for_subscribers:=2', '-p', 'start_delay:=0.5',
                '-p', f'on_time:={on_time}', '-p', 'shutdown_when_done:=true',
                '-p', 'hold_time:=0.3'])
            wait_for(lambda: 'program started' in valve.output(), START, what='the program')
            start = program_start_ns(valve.output())
            if stall is not None:
                if stop_while_frozen:   # the launch's stop, while the plant cannot run
                    assert valve.wait(timeout=START) == 0, valve.output()
                at_ns, length = stall(start)
                if stop_while_frozen:
                    def send_stop():
                        nonlocal stop_sent
                        stop_sent = time.time_ns()
                        plant.process.send_signal(signal.SIGINT)
                    frozen = freeze(plant, at_ns, length, send_stop)
                else:
                    frozen = freeze(plant, at_ns, length)
            assert valve.wait(timeout=START) == 0, valve.output()
            if said is not None:
                try:
                    obs.wait_for(DIAGNOSTICS, lambda array: any(
                        s.name == STEP_LOOP and said(s) for s in array.status), timeout=START,
                        what='the status awaited on /diagnostics')
                except TimeoutError:
                    seen = [(level(s), s.message) for array in obs.values(DIAGNOSTICS)
                            for s in array.status if s.name == STEP_LOOP]
                    raise AssertionError((seen, plant.output())) from None
            if stop_sent is None:
                stop_sent = time.time_ns()
            assert plant.stop(timeout=30) == 0, plant.output()
            assert recorder.stop(timeout=30) == 0, recorder.output()
            obs.drain()
            if diagnostics is not None:
                diagnostics.extend(status for array in obs.values(DIAGNOSTICS)
                                   for status in array.status if status.name == STEP_LOOP)
        finally:
            for process in (valve, plant, recorder):
                if process is not None:
                    process.stop()
    return (plant.output(), json.loads(stats_file.read_text()), open_bag(bag_dir),
            valve.output(), frozen, stop_sent)


def warned_lags(log):
    """The largest lags [ms] of the plant's "back on schedule" lines (one per episode)."""
    return [float(m) for m in re.findall(r'back on schedule .*largest lag ([0-9.]+) ms', log)]


def valve_states(bag):
    """[(stamp ns, command applied)] of the bag's valve_state."""
    out = []
    for data in bag.read_topic(f'{NS}/valve_state').data:
        msg = deserialize_message(data, JointState)
        out.append((stamp_ns(msg),
                    msg.position[0]))
    return out


def joint_stamps(bag):
    stamps = []
    for data in bag.read_topic(f'{NS}/joint_states').data:
        msg = deserialize_message(data, JointState)
        stamps.append(stamp_ns(msg))
    return stamps


def edges(states):
    """Plant times [ns] at which the applied command rose to 1 and fell back to 0."""
    rise = next(t for t, u in states if u == 1.0)
    fall = next(t for t, u in states if t > rise and u == 0.0)
    return rise, fall


def command_times(valve_log_start_ns, on_time):
    return (valve_log_start_ns + 500_000_000,
            valve_log_start_ns + 500_000_000 + int(on_time * 1e9))


def account_of(bag):
    accounts = json.loads(bag.custom_data[STEP_STATISTICS_KEY])
    assert list(accounts) == [f'{NS}/step_statistics'], accounts
    return accounts[f'{NS}/step_statistics']


def assert_complete(bag, stamps):
    assert bag.losses().total == 0, bag.losses().describe()
    gaps = [(a, b) for a, b in zip(stamps, stamps[1:]) if b - a != STEP_NS]
    assert not gaps, gaps[:5]


def test_a_stall_across_an_edge_is_caught_up_in_plant_time(tmp_path):
    # the process frozen for 0.4 s from 0.15 s before the fall edge: the fall command is sent
    # (and queued) while the plant cannot run
    length = 0.4
    log, stats, bag, valve_log, frozen, stop_sent = run_axis(
        tmp_path, stall=lambda start: (start + 1_350_000_000, length))

    # said while it ran, with the lag, and counted everywhere
    assert warned_lags(log) and max(warned_lags(log)) >= 300.0, log
    assert stats['late_steps'] >= 300, stats
    assert stats['lateness_max_us'] >= 300_000.0, stats
    assert stats['slipped_s'] == 0.0 and stats['slips'] == 0, stats
    account = account_of(bag)
    assert account['level'] == 'WARN' and 'late steps' in account['message'], account
    assert account['late_steps'] == stats['late_steps']
    assert account['lateness_max_us'] == stats['lateness_max_us']

    # caught up: every step in the bag (from the recorder's subscription on), none lost,
    # stamps 1 ms apart
    stamps = joint_stamps(bag)
    assert_complete(bag, stamps)

    # the edges where the valve node sent them, in plant time: a command applies from the step
    # whose deadline follows its sending, stamped at most 1 ms before it (doc/ros.md). The
    # fall was sent during the freeze; taken as the plant caught up, it still lands on its time
    # (applying it from the step that took it would put it ~150 ms early).
    start = program_start_ns(valve_log)
    rise_sent, fall_sent = command_times(start, 1.0)
    rise, fall = edges(valve_states(bag))
    assert frozen < fall_sent < frozen + int(length * 1e9), 'the freeze spans the fall'
    assert -1_500_000 <= fall - fall_sent <= 1_500_000, (fall - fall_sent) * 1e-6
    assert -1_500_000 <= rise - rise_sent <= 20_000_000, (rise - rise_sent) * 1e-6

    # the bag covers the program: the plant ran past the last command the valve node sent
    assert stamps[-1] >= stop_sent - 2 * STEP_NS > fall_sent


def test_a_lag_beyond_max_catch_up_is_skipped_and_said(tmp_path):
    statuses = []

    def skip_said(status):
        return level(status) == ERROR and 'time skipped' in status.message

    log, stats, bag, _, _, _ = run_axis(
        tmp_path, plant_args=['-p', 'max_catch_up:=0.1'],
        stall=lambda start: (start + 300_000_000, 0.5), diagnostics=statuses, said=skip_said)
    # /diagnostics said it in a report that followed: ERROR, the lag and the time skipped
    said = [s for s in statuses if skip_said(s)]
    assert said, [(level(s), s.message) for s in statuses]
    assert float(values(said[0])['largest lag [ms]']) >= 50.0, values(said[0])

    assert 'more than max_catch_up 100 ms: not caught up' in log, log
    assert stats['slips'] >= 1 and stats['slipped_s'] >= 0.35, stats
    account = account_of(bag)
    assert account['level'] == 'ERROR' and 'time skipped' in account['message'], account
    assert account['slipped_s'] == stats['slipped_s']
    # skipped, not torn: the stamps go on 1 ms apart, nothing lost
    stamps = joint_stamps(bag)
    assert_complete(bag, stamps)


def test_a_plant_stopped_while_lagging_first_computes_the_steps_due(tmp_path):
    # SIGINT arrives while the process is frozen (after the valve node has exited): the plant
    # lags 0.4 s when it sees it, and must still publish up to the moment it was asked to stop
    log, stats, bag, valve_log, frozen, stop_sent = run_axis(
        tmp_path, on_time=0.5, stop_while_frozen=True,
        stall=lambda start: (time.time_ns(), 0.4))

    assert stop_sent is not None and frozen <= stop_sent
    stamps = joint_stamps(bag)
    assert_complete(bag, stamps)
    assert stamps[-1] >= stop_sent - 2 * STEP_NS, (stop_sent - stamps[-1]) * 1e-6
    assert stats['stop_catch_up_ms'] > 0.0 and stats['late_steps'] >= 300, stats
    assert account_of(bag)['level'] == 'WARN'


def fifo_threads(pid, middleware=False):
    """(thread id, rt priority) of every SCHED_FIFO thread of process ``pid`` (/proc): the
    node's own threads, or with ``middleware`` Fast DDS's (named dds.*)."""
    return [(tid, priority) for tid, (name, priority) in thread_scheduling(pid).items()
            if priority and name.startswith('dds.') == middleware]


def test_real_time_scheduling_by_default_said_once_and_off_by_parameter():
    permitted = fifo_permitted(50)     # what the nodes ask for
    with isolated_domain() as env:
        for args, expected in (((), 50), (('-p', 'thread_priority:=0'), None)):
            plant = NodeProcess('plant_node', env=env, ros_args=['-r', f'__ns:={NS}', *args])
            valve = NodeProcess('valve_command_node', env=env, ros_args=[
                '-r', f'__ns:={NS}', '-p', 'repetitions:=100', *args])
            try:
                wait_for(lambda: 'plant ready' in plant.output(), START, what='plant ready')
                wait_for(lambda: 'program started' in valve.output(), START,
                         what='the program')
                threads = {'plant': fifo_threads(plant.pid), 'valve': fifo_threads(valve.pid)}
                dds = {'plant': fifo_threads(plant.pid, True),
                       'valve': fifo_threads(valve.pid, True)}
            finally:
                assert valve.stop() == 0, valve.output()
                assert plant.stop() == 0, plant.output()
            for name, process, what in (('plant', plant, 'stepping thread'),
                                        ('valve', valve, 'program thread')):
                log = process.output()
                said = [line for line in log.splitlines() if f'{what}:' in line]
                assert len(said) == 1, (name, log)   # once
                if expected is None:
                    assert 'normal scheduling (thread_priority 0)' in said[0], said
                    assert threads[name] == [] and dds[name] == [], (threads, dds)
                elif permitted:
                    assert 'SCHED_FIFO priority 50' in said[0] and 'WARN' not in said[0], said
                    # the threads that asked, nothing else of the process: the plant's executor
                    # and main threads one below its stepping thread (they share the GIL)
                    asked = ([expected, expected - 1, expected - 1] if name == 'plant'
                             else [expected])
                    assert sorted(prio for _, prio in threads[name]) == sorted(asked), threads
                    if name == 'plant':
                        assert log.count('executor thread: real-time scheduling, SCHED_FIFO '
                                         'priority 49') == 1, log
                    # and Fast DDS's event and reception threads below them, said once
                    assert dds[name] and {prio for _, prio in dds[name]} == {40}, dds
                    assert log.count('middleware threads: SCHED_FIFO priority 40') == 1, log
                else:
                    assert 'not permitted' in said[0] and 'WARN' in said[0], said
                    assert threads[name] == [] and dds[name] == [], (threads, dds)
