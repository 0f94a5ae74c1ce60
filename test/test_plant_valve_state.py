# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""plant_node's valve_state over DDS: the command it applied, stamped on the plant's clock."""

from rclpy.serialization import deserialize_message
from sensor_msgs.msg import FluidPressure, JointState

from hydraulic_axis.nodes.plant import OutputFrames
from hydraulic_axis.testing import (gauge_pressure, isolated_domain, NodeProcess, Observer,
                                    stamp_ns, wait_for)

NS = '/hydraulic_axis'
START = 60.0  # [s] a cold start compiles the model kernel
MS = 1_000_000


def test_frame_layout_matches_the_middleware():
    frames = OutputFrames('hydraulic_axis', 'piston', pump=False)
    frames.set_valve(12, 345, 1.0, -0.5)
    msg = frames.messages()['valve_state']
    assert list(msg.name) == ['valve_command', 'valve_spool']
    assert list(msg.position) == [1.0, -0.5]
    assert list(msg.velocity) == [] and list(msg.effort) == []
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 345)
    assert msg.header.frame_id == 'hydraulic_axis'


def test_valve_state_is_the_applied_command_on_the_plant_clock():
    """Simulated clock, the paper's programme: the edge is stamped where p_A starts to rise."""
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        sub_valve = obs.subscribe('valve_state', JointState, raw=True)
        sub_pa = obs.subscribe('pressure_a', FluidPressure, raw=True)
        with NodeProcess('plant_node', ros_args=['-r', f'__ns:={NS}', '-p',
                                                 'clock_mode:=simulated'], env=env) as plant:
            obs.wait_for_matched(sub_valve, timeout=START)
            obs.wait_for_matched(sub_pa, timeout=START)
            valve = NodeProcess('valve_command_node', ros_args=[
                '-r', f'__ns:={NS}', '-p', 'use_sim_time:=true', '-p', 'shutdown_when_done:=true',
                '-p', 'hold_time:=0.5', '-p', 'wait_for_subscribers:=1'], env=env)
            assert valve.wait(timeout=START) == 0, valve.output()
            wait_for(lambda: obs.count('valve_state') >= 2400, 20.0, what='2.4 s of valve_state')
            assert plant.stop() == 0, plant.output()
        obs.drain()
        states = [deserialize_message(r.msg, JointState) for r in obs.messages('valve_state')]
        pressures = {stamp_ns(m): gauge_pressure(m) for m in (
            deserialize_message(r.msg, FluidPressure) for r in obs.messages('pressure_a'))}
    stamps = [stamp_ns(m) for m in states]
    assert stamps[0] == 0 and all(b - a == MS for a, b in zip(stamps, stamps[1:]))
    assert set(stamps) <= set(pressures)
    for m in states:
        assert list(m.name) == ['valve_command', 'valve_spool']
        assert len(m.position) == 2 and not m.velocity and not m.effort
        assert all(-1.0 <= v <= 1.0 for v in m.position)
    u = {stamp_ns(m): m.position[0] for m in states}
    spool = {stamp_ns(m): m.position[1] for m in states}
    opened = [s for s in stamps if u[s] == 1.0]
    # the programme opens the valve from 1 s to 2 s of plant time, exactly on the steps
    assert opened[0] == 1000 * MS and opened[-1] == 1999 * MS
    assert len(opened) == 1000 and u[2000 * MS] == 0.0
    # the step applied at t_k acts from t_k on: p_A is still at rest at the edge's stamp and
    # moves within that step (the ideal opening rings the chamber; 1 ms later p_A is far up)
    assert pressures[1000 * MS] == pressures[999 * MS] == 0.0
    assert pressures[1001 * MS] != 0.0 and pressures[1002 * MS] > 5e5
    # ideal valve: the spool jumps to the command at the step boundary, as in the offline trace
    assert spool[999 * MS] == 0.0 and spool[1000 * MS] == 1.0 and spool[2000 * MS] == 0.0
