# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Under the simulated clock a bag is the same in every run, messages and log times (issue 29,
point 13).

plant_node, valve_command_node and recorder_node (and plant_with_recorder with a valve node, as
``hydraulic-axis run --clock simulated`` starts them) as real processes, each run in its own ROS
domain. A valve command answering ``/clock`` t is logged at t, the simulated time from which the
plant applies it (before: the reception time mapped onto simulated time, 4-65 ms after the sync
points and different in every run); the plant's stamped outputs at their stamp; ``/clock`` at
the value before it.
"""

import numpy as np
import pytest

from hydraulic_axis.bag import open_bag
from hydraulic_axis.testing import isolated_domain, NodeProcess

START = 120
NS = '/hydraulic_axis'
SYNC_NS = 20_000_000   # the plant's default sync_period
DETERMINISTIC = ('/clock', f'{NS}/valve_command', f'{NS}/joint_states', f'{NS}/pressure_a',
                 f'{NS}/pressure_b', f'{NS}/valve_state', f'{NS}/flow_a', f'{NS}/flow_b')


def run(tmp_path, name, composed):
    """One simulated-clock run of the valve program into bag ``tmp_path/name``; the bag path."""
    bag = tmp_path / name
    logs = tmp_path / f'{name}_logs'
    logs.mkdir()
    ns = ['-r', f'__ns:={NS}']
    with isolated_domain() as env:
        nodes = []
        try:
            if composed:
                nodes.append(NodeProcess('plant_with_recorder', env=env, log_dir=logs, ros_args=[
                    *ns, '-p', 'clock_mode:=simulated', '-p', 'use_sim_time:=true',
                    '-p', 'sync_min_subscribers:=1', '-p', f'output:={bag}']))
            else:
                nodes.append(NodeProcess('recorder_node', env=env, log_dir=logs, ros_args=[
                    *ns, '-p', f'output:={bag}', '-p', 'use_sim_time:=true']))
                nodes.append(NodeProcess('plant_node', env=env, log_dir=logs, ros_args=[
                    *ns, '-p', 'clock_mode:=simulated', '-p', 'sync_min_subscribers:=1']))
            valve = NodeProcess('valve_command_node', env=env, log_dir=logs, ros_args=[
                *ns, '-p', 'use_sim_time:=true', '-p', 'wait_for_subscribers:=2',
                '-p', 'shutdown_when_done:=true'])
            assert valve.wait(timeout=START * 2) == 0, valve.output()
            # the plant first (it waits for the recorder's acknowledgements), then the recorder
            for node in reversed(nodes):
                assert node.stop(timeout=60) == 0, node.output()
                assert 'Traceback' not in node.output(), node.output()
        finally:
            for node in nodes:
                node.stop()
    assert 'LOST' not in ''.join(n.output() for n in nodes)
    return bag


def messages(bag):
    """Topic -> [(log time, CDR bytes)] of the topics a simulated run determines."""
    out = {}
    for m in open_bag(bag).messages():
        if m.topic in DETERMINISTIC:
            out.setdefault(m.topic, []).append((m.log_time, bytes(m.data)))
    return out


def command_values(entries):
    return np.array([np.frombuffer(data[4:12], '<f8')[0] for _, data in entries])


@pytest.mark.parametrize('composed', [False, True], ids=['recorder_node', 'plant_with_recorder'])
def test_two_simulated_runs_record_the_same_bag(tmp_path, composed):
    first = messages(run(tmp_path, 'first', composed))
    second = messages(run(tmp_path, 'second', composed))
    assert sorted(first) == sorted(DETERMINISTIC)
    for topic in DETERMINISTIC:
        a, b = first[topic], second[topic]
        assert len(a) == len(b), topic
        diff = [k for k, (x, y) in enumerate(zip(a, b)) if x != y]
        assert not diff, (f'{topic}: {len(diff)} of {len(a)} messages differ between two runs, '
                          f'first at {diff[0]}: log times {a[diff[0]][0]} / {b[diff[0]][0]}')
    commands = first[f'{NS}/valve_command']
    logs = np.array([t for t, _ in commands])
    # one command per /clock, logged at the sync point it answered
    assert logs.tolist() == [k * SYNC_NS for k in range(len(logs))]
    values = command_values(commands)
    assert logs[np.argmax(values > 0.5)] == 1_000_000_000   # the program's edge at 1 s
    # the plant applied it at 1.000 s: valve_state (stamped) says so at its log time
    state = first[f'{NS}/joint_states']
    assert [t for t, _ in state[:3]] == [0, 1_000_000, 2_000_000]
    clock = [t for t, _ in first['/clock']]
    assert clock[:3] == [0, 0, SYNC_NS]
