# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The simulated clock end to end: flow control against a recorder, several axes in lockstep.

Real processes over DDS in an isolated domain; the bag is read back from disk and its messages
counted; no wall-time assertion.
"""

import json

import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from hydraulic_axis.bag import Bag
from hydraulic_axis.model import PARAM_SPECS, Params, Plant
from hydraulic_axis.model.valve_program import ValveProgram
from hydraulic_axis.testing import (isolated_domain, NodeProcess, Observer, plant_topics,
                                    stamp_ns, start_plant, wait_for)

START = 60.0  # [s] a cold start compiles the model kernel
NS = '/hydraulic_axis'


def _recorder_subscribed(obs, namespace):
    return all(any(i.node_name == 'recorder'
                   for i in obs.node.get_subscriptions_info_by_topic(f'{namespace}/{t}'))
               for t in plant_topics())


def test_recorder_gets_every_message_at_full_speed(tmp_path):
    """real_time_factor 0 + recorder: the bag holds every step of every output, in order."""
    stats_file = tmp_path / 'stats.json'
    with isolated_domain() as env, Observer() as obs:
        recorder = NodeProcess('recorder_node', env=env, ros_args=[
            '-r', f'__ns:={NS}', '-p', 'use_sim_time:=true', '-p', f'output:={tmp_path / "bag"}'])
        plant = None
        try:
            wait_for(lambda: ('recorder', NS) in obs.node.get_node_names_and_namespaces(),
                     START, what='the recorder')
            plant = start_plant(env, NS, 'simulated', parameters={
                'real_time_factor': 0.0, 'stats_file': str(stats_file)})
            wait_for(lambda: _recorder_subscribed(obs, NS), START,
                     what="the recorder to subscribe to the plant's outputs")
            valve = NodeProcess('valve_command_node', env=env, ros_args=[
                '-r', f'__ns:={NS}', '-p', 'use_sim_time:=true', '-p', 'repetitions:=3',
                '-p', 'direction:=alternate', '-p', 'shutdown_when_done:=true',
                '-p', 'hold_time:=0.5', '-p', 'wait_for_subscribers:=2'])
            assert valve.wait(timeout=10 * START) == 0, valve.output()
            assert plant.stop() == 0, plant.output()
        finally:
            if plant is not None and plant.returncode is None:
                plant.stop()
            status = recorder.stop()
        assert status == 0, recorder.output()
    stats = json.loads(stats_file.read_text())
    steps = stats['steps']
    assert steps >= 6500  # the program: 3 pulses, 6.5 s of simulated time
    # the window was used: the plant waited for acknowledgements several times
    assert stats['ack_waits'] >= steps // stats['ack_window_steps'] >= 1, stats
    assert stats['ack_timeouts'] == 0 and stats['sync_timeouts'] == 0, stats
    bag = Bag(tmp_path / 'bag')
    for topic in plant_topics():
        data = bag.read_topic(f'{NS}/{topic}').data
        assert len(data) == steps, (topic, len(data), steps)
    stamps = [stamp_ns(deserialize_message(d, JointState)) // 1_000_000
              for d in bag.read_topic(f'{NS}/joint_states').data]
    assert stamps == list(range(steps))


PROGRAMS = {
    '/axis1': dict(start_delay=0.2, on_time=0.3, direction='extend', amplitude=1.0),
    '/axis2': dict(start_delay=0.1, on_time=0.4, direction='extend', amplitude=0.4),
}
SYNC = 0.02  # [s] the plant's default sync period


def _offline_positions(program, n):
    """x [m] of the first n steps of the default plant under ``program`` on the sync grid."""
    plant = Plant(Params.from_flat({spec.name: spec.default for spec in PARAM_SPECS}), 1e-3)
    ticks = int(round(SYNC / 1e-3))
    out = [plant.sample().x]
    u = 0.0
    for k in range(n - 1):
        if k % ticks == 0:
            u = program(k * 1e-3)
        out.append(plant.step(u).x)
    return out


def test_two_axes_under_one_simulated_clock(tmp_path):
    """Two plants, one clock owner: one /clock publisher, both in lockstep, no cross-talk."""
    n = 700
    with isolated_domain() as env, Observer() as obs:
        subs = {ns: obs.subscribe(f'{ns}/joint_states', JointState, raw=True) for ns in PROGRAMS}
        nodes = []
        try:
            nodes.append(start_plant(env, '/axis2', 'simulated', parameters={
                'clock_owner': False}, log_dir=tmp_path))
            nodes.append(start_plant(env, '/axis1', 'simulated', parameters={
                'clock_followers': 1}, log_dir=tmp_path))
            for sub in subs.values():
                obs.wait_for_matched(sub, timeout=START)
            valves = []
            for ns, program in PROGRAMS.items():
                args = ['-r', f'__ns:={ns}', '-p', 'use_sim_time:=true',
                        '-p', 'shutdown_when_done:=true', '-p', 'hold_time:=0.3',
                        '-p', 'wait_for_subscribers:=1']
                for name, value in program.items():
                    args += ['-p', f'{name}:={value}']
                valves.append(NodeProcess('valve_command_node', env=env, ros_args=args,
                                          log_dir=tmp_path))
                nodes.append(valves[-1])
            for valve in valves:
                assert valve.wait(timeout=10 * START) == 0, valve.output()
            for ns in PROGRAMS:
                wait_for(lambda ns=ns: obs.count(f'{ns}/joint_states') >= n, START,
                         what=f'{n} joint states of {ns}')
            clock_publishers = obs.node.get_publishers_info_by_topic('/clock')
            assert [i.node_namespace for i in clock_publishers] == ['/axis1']
            for plant in nodes[:2]:
                assert plant.stop() == 0, plant.output()
        finally:
            for node in nodes:
                if node.returncode is None:
                    node.stop()
        obs.drain()
        got = {ns: [deserialize_message(r.msg, JointState)
                    for r in obs.messages(f'{ns}/joint_states')][:n] for ns in PROGRAMS}
    for ns, program in PROGRAMS.items():
        states = got[ns]
        assert [stamp_ns(m) // 1_000_000 for m in states] == list(range(n)), ns
        expected = _offline_positions(ValveProgram(**program), n)
        assert [m.position[0] for m in states] == pytest.approx(expected, rel=1e-9, abs=1e-12)
    # each axis moved with its own program: axis2 started first, axis1 went further
    x1 = [m.position[0] for m in got['/axis1']]
    x2 = [m.position[0] for m in got['/axis2']]
    assert x1[150] == 0.0 < x2[150] and x1[n - 1] > x2[n - 1] > 1e-3, (x1[150], x2[150])


def test_time_held_until_every_output_has_a_subscriber(tmp_path):
    """sync_min_subscribers 1: a subscriber that comes late still gets the outputs from t = 0."""
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        plant = start_plant(env, NS, 'simulated', parameters={'sync_min_subscribers': 1},
                            log_dir=tmp_path)
        valve = None
        try:
            valve = NodeProcess('valve_command_node', env=env, ros_args=[
                '-r', f'__ns:={NS}', '-p', 'use_sim_time:=true', '-p', 'start_delay:=0.1',
                '-p', 'on_time:=0.1', '-p', 'hold_time:=0.2'], log_dir=tmp_path)
            wait_for(lambda: 'program started' in valve.output(), START, what='the valve node')
            wait_for(lambda: 'subscriber(s) of every output' in plant.output(), START,
                     what='the plant to hold time for a subscriber')
            # every output: the data topics and the applied valve state
            subs = [obs.subscribe(topic, msg_type, raw=True)
                    for topic, msg_type in {**plant_topics(), 'valve_state': JointState}.items()]
            for topic in plant_topics():
                obs.wait_for_count(topic, 300, timeout=START)
            assert plant.stop() == 0, plant.output()
        finally:
            if valve is not None:
                valve.stop()
            if plant.returncode is None:
                plant.stop()
        assert subs
        states = [deserialize_message(r.msg, JointState) for r in obs.messages('joint_states')]
    assert [stamp_ns(m) // 1_000_000 for m in states[:300]] == list(range(300))
