# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Two axes side by side in one ROS domain, real-time clock: no cross-talk.

What launch/two_axes.launch.py starts, as separate processes: a plant and a recorder in each of
the namespaces /axis_1 and /axis_2 (different presets), the valve program driving axis 1 only.
Axis 1 moves and its bag holds only /axis_1 topics; axis 2 stays at rest at its own supply
pressure and its bag holds only /axis_2 topics.

How far axis 1 moves depends on how long the valve stood open in plant time, which on a loaded
machine is less than the valve program's 0.5 s of wall time (the real-time plant falls behind):
the test counts the steps the plant itself reports the valve open (``valve_state``) and checks
the distance against the offline model given that pulse.
"""

from pathlib import Path
import signal

import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from hydraulic_axis.bag import open_bag
from hydraulic_axis.model import load_preset, simulate
from hydraulic_axis.testing import (gauge_pressure, isolated_domain, NodeProcess, Observer,
                                    plant_topics, wait_for)

CONFIG = Path(__file__).resolve().parents[1] / 'config'
START = 60.0
AXES = {'/axis_1': 'paper_simulation', '/axis_2': 'lab_rig'}


# every valve_state of a real-time run is judged (the pulse as applied): alone on the cores
@pytest.mark.exclusive
def test_two_axes_in_one_domain_do_not_cross_talk(tmp_path):
    procs = {}
    with isolated_domain() as env, Observer() as obs:
        for ns in AXES:
            for topic, msg_type in plant_topics(pump=True).items():
                obs.subscribe(f'{ns}/{topic}', msg_type)
            obs.subscribe(f'{ns}/valve_command', Float64)
            obs.subscribe(f'{ns}/valve_state', JointState)
        try:
            for ns, preset in AXES.items():
                axis = ns.strip('/')
                bag = tmp_path / f'bag_{axis}'
                procs[f'{axis}_recorder'] = NodeProcess(
                    'recorder_node', env=env, log_dir=tmp_path,
                    ros_args=['-r', f'__ns:={ns}', '-p', f'output:={bag}'])
                procs[f'{axis}_plant'] = NodeProcess(
                    'plant_node', env=env, log_dir=tmp_path,
                    ros_args=['-r', f'__ns:={ns}',
                              '--params-file', str(CONFIG / f'{preset}.yaml')])
            for ns in AXES:
                obs.wait_for_count(f'{ns}/pressure_b', 200, timeout=START)
                axis = ns.strip('/')
                wait_for(lambda: 'recording into' in procs[f'{axis}_recorder'].output()
                         and _recorder_subscribed(obs, ns), START,
                         what=f'the recorder of {ns}')
            valve = NodeProcess('valve_command_node', env=env, log_dir=tmp_path, ros_args=[
                '-r', '__ns:=/axis_1', '-p', 'start_delay:=0.2', '-p', 'on_time:=0.5',
                '-p', 'shutdown_when_done:=true', '-p', 'hold_time:=0.3',
                '-p', 'wait_for_subscribers:=3'])  # plant, recorder and this test's observer
            procs['valve'] = valve
            assert valve.wait(timeout=START) == 0, valve.output()
            for name, proc in procs.items():
                if name != 'valve':
                    assert proc.stop(signal.SIGINT) == 0, (name, proc.output())
        finally:
            for proc in procs.values():
                proc.stop()
        obs.drain()
        moved = {ns: max(m.position[0] for m in obs.values(f'{ns}/joint_states'))
                 for ns in AXES}
        commands = {ns: [m.data for m in obs.values(f'{ns}/valve_command')] for ns in AXES}
        p_a = {ns: [gauge_pressure(m) for m in obs.values(f'{ns}/pressure_a')] for ns in AXES}
        supply = obs.values('/axis_2/supply_pressure')
        no_supply_1 = obs.values('/axis_1/supply_pressure')
        commanded = [m.position[0] for m in obs.values('/axis_1/valve_state')]

    # the pulse as the plant applied it: steps with the command at +1 [1 ms each]
    open_steps = sum(1 for u in commanded if u > 0.5)
    assert open_steps > 0, 'the plant of axis 1 never saw the valve open'
    pulse = open_steps * 1e-3
    offline = simulate(load_preset(AXES['/axis_1']), lambda t: 1.0 if 0.1 <= t < 0.1 + pulse
                       else 0.0, 0.4 + pulse).x.max()

    assert 1.0 in commands['/axis_1'] and commands['/axis_2'] == []
    print(f'axis 1: valve open {pulse:.3f} s of plant time, moved {moved["/axis_1"] * 1e3:.2f} mm,'
          f' offline {offline * 1e3:.2f} mm')
    # the same model for the same pulse (to within a step at either edge: 2 x ~0.2 mm)
    assert abs(moved['/axis_1'] - offline) < 0.01 * offline + 1e-3, (moved, offline, pulse)
    assert moved['/axis_2'] == 0.0, moved
    assert max(p_a['/axis_2']) < 1e5  # port A of the resting axis: closed valve, no load
    assert supply and no_supply_1 == []  # only axis 2 has the pump preset
    for ns in AXES:
        axis = ns.strip('/')
        bag = open_bag(tmp_path / f'bag_{axis}')
        topics = {name for name, info in bag.topics.items() if info.count}
        assert topics and all(t.startswith(f'{ns}/') for t in topics), (ns, topics)
        assert (f'{ns}/valve_command' in topics) == (ns == '/axis_1'), topics
        assert f'{ns}/joint_states' in topics


def _recorder_subscribed(obs, ns):
    return all(any(i.node_name == 'recorder' and i.node_namespace == ns
                   for i in obs.node.get_subscriptions_info_by_topic(f'{ns}/{topic}'))
               for topic in plant_topics())
