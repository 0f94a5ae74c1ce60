# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""position_controller_node with plant_node, both as real processes over DDS."""

import math
import signal
import xml.etree.ElementTree as ET

from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray
import pytest
from rclpy.qos import (DurabilityPolicy, qos_profile_sensor_data, QoSProfile,
                       ReliabilityPolicy)
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from hydraulic_axis.controller.position import (closed_loop, full_opening_velocities, Gains,
                                                gains_for_valve, PositionLaw, Trajectory,
                                                TrajectoryPoint)
from hydraulic_axis.model import load_preset
from hydraulic_axis.model.params import preset_path
from hydraulic_axis.ros.diagnostics import ERROR, level, values, WARN
from hydraulic_axis.testing import (isolated_domain, NodeProcess, Observer, stamp_ns,
                                    start_plant, wait_for)

NS = '/hydraulic_axis'
START = 60.0        # [s] a cold start compiles the model kernel
MOVE = 120.0        # [s] liveness bound of a motion on a loaded machine (not a measurement)
TOLERANCE = 0.002   # [m]
COMMAND_QOS = QoSProfile(depth=1)  # as JointStateTopicSystem: rclcpp::QoS(1), reliable


def controller(env, *ros_args):
    return NodeProcess('position_controller_node',
                       ros_args=['-r', f'__ns:={NS}', *ros_args], env=env)


def position(msg):
    return msg.position[list(msg.name).index('piston')]


def test_step_holds_after_commands_stop_then_watchdog_in_diagnostics():
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        obs.subscribe('joint_states', JointState, qos=qos_profile_sensor_data)
        obs.subscribe('/diagnostics', DiagnosticArray)
        obs.subscribe('robot_description', String, qos=QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL))
        pub = obs.publisher('joint_commands', JointState, qos=COMMAND_QOS)
        # late_threshold 0.1 ms: every update is late (a plant stamp precedes its publication
        # by about one step), so the loop reports overruns. state_timeout 2 s instead of the
        # default 0.1 s: the one trip counted must be the plant's stop, not a stall of the
        # joint_states stream on a loaded 2-core machine (trips at 0.1 s seen in two full runs;
        # the longest stall reported on this machine is a 0.41 s late first step of a cold
        # plant, issue 17), and the test's only cost is waiting 2 s for the trip
        with start_plant(env) as plant, controller(env, '-p', 'late_threshold:=0.0001',
                                                   '-p', 'state_timeout:=2.0') as ctl:
            obs.wait_for_count('joint_states', 100, timeout=START)
            obs.wait_for_matched(pub, timeout=START)
            obs.wait_for_subscribers('valve_command', 1, timeout=START)
            obs.wait_for_count('robot_description', 1, timeout=START)
            pub.publish(JointState(name=['piston'], position=[math.nan]))
            wait_for(lambda: 'joint_commands ignored: non-finite' in ctl.output(), MOVE,
                     what='the NaN command to be refused')
            # other joints are ignored, the piston's position is the command; sent once
            pub.publish(JointState(name=['gripper', 'piston'], position=[0.5, 0.1]))
            obs.wait_for('joint_states', lambda m: abs(position(m) - 0.1) < TOLERANCE,
                         timeout=MOVE, what='the piston within 2 mm of 0.1 m')
            obs.clear('joint_states')
            obs.wait_for_count('joint_states', 1500, timeout=MOVE)
            held = [position(m) for m in obs.values('joint_states')]
            assert max(abs(x - 0.1) for x in held) < TOLERANCE, (min(held), max(held))

            def late(m):   # the controller's reports (the plant publishes on /diagnostics too)
                if m.status[0].name != 'position_controller: position loop':
                    return False
                return level(m.status[0]) >= WARN and int(values(m.status[0])['overruns']) > 0 \
                    and 'overruns' in m.status[0].message

            wait_for(lambda: sum(map(late, obs.values('/diagnostics'))) >= 2, MOVE,
                     what='two reports with overruns')
            reports = [m.status[0] for m in obs.values('/diagnostics') if late(m)]
            # every update is late, so each period's latency p99 is at least 0.1 ms
            assert all(float(values(r)['command latency p99 [ms]']) >= 0.1 for r in reports)
            assert plant.stop(signal.SIGINT) == 0
            status = obs.wait_for(
                '/diagnostics',
                lambda m: any(level(s) == ERROR and 'silent' in s.message for s in m.status),
                timeout=MOVE, what='an ERROR status for silent joint_states')
            assert ctl.stop(signal.SIGINT) == 0
            log = ctl.output()
        assert reports[0].name == 'position_controller: position loop'
        loop = status.status[0]
        assert loop.name == 'position_controller: position loop'
        assert loop.hardware_id == 'hydraulic_axis'
        assert int(values(loop)['watchdog trips total']) == 1
        assert 'watchdog released' not in log and 'no joint_states for' in log
        assert 'ignored 1,' in log and 'commands 1,' in log and 'other_joints 0' in log
        urdf = ET.fromstring(obs.values('robot_description')[0].data)
        joint = urdf.find("joint[@name='piston']")
        assert joint.get('type') == 'prismatic'
        assert float(joint.find('limit').get('upper')) == load_preset().cylinder.stroke


def test_trajectory_under_the_simulated_clock_in_lockstep():
    points = [TrajectoryPoint(1.0, 0.08, 0.0), TrajectoryPoint(2.0, 0.04, 0.0),
              TrajectoryPoint(3.0, 0.12, None)]
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        obs.subscribe('joint_states', JointState)
        obs.subscribe('/clock', Clock)
        pub = obs.publisher('joint_trajectory', JointTrajectory)
        with start_plant(env, clock_mode='simulated', params_file=preset_path('paper_simulation'),
                         parameters={'sync_period': 0.001}), \
                controller(env, '-p', 'use_sim_time:=true') as ctl:
            obs.wait_for_matched(pub, timeout=START)
            obs.wait_for_count('joint_states', 200, timeout=START)
            now = obs.messages('/clock')[-1].msg.clock
            start_ns = (now.sec + 2) * 1_000_000_000
            msg = JointTrajectory(joint_names=['piston'])
            msg.header.stamp = Time(sec=now.sec + 2)
            for p in points:
                pt = JointTrajectoryPoint(positions=[p.position], time_from_start=Duration(
                    sec=int(p.time), nanosec=int(round(p.time % 1 * 1e9))))
                if p.velocity is not None:
                    pt.velocities = [p.velocity]
                msg.points.append(pt)
            pub.publish(msg)
            end_ns = start_ns + 4_000_000_000
            obs.wait_for('joint_states', lambda m: stamp_ns(m) >= end_ns, timeout=MOVE,
                         what='the trajectory to end')
            assert ctl.stop(signal.SIGINT) == 0
            log = ctl.output()
        states = obs.values('joint_states')
        stamps = [stamp_ns(m) for m in states]
        assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
        start_x = position(next(m for m in states if stamp_ns(m) >= start_ns))
        ref = Trajectory(start_ns * 1e-9, (start_x, 0.0, 0.0), points)
        errors = [position(m) - ref.sample(stamp_ns(m) * 1e-9)[0] for m in states
                  if start_ns <= stamp_ns(m) <= end_ns]
        assert len(errors) > 3500
        rms = math.sqrt(sum(e * e for e in errors) / len(errors))
        assert rms < 0.005, rms
        assert abs(errors[-1]) < TOLERANCE
        # lockstep: the command for [t, t + 1 ms) is computed from the state stamped t - 1 ms
        # and the reference at t, exactly as the offline closed loop does
        params = load_preset('paper_simulation')
        offline = closed_loop(params, PositionLaw(gains_for_valve(Gains(), params),
                                                  *full_opening_velocities(params)),
                              Trajectory(start_ns * 1e-9, (0.0, 0.0, 0.0), points),
                              end_ns * 1e-9, delay_steps=1)
        by_stamp = {stamp_ns(m): position(m) for m in states}
        compared = [(by_stamp[k * 1_000_000], offline.x[k]) for k in range(len(offline.x))
                    if k * 1_000_000 in by_stamp]
        assert len(compared) > 3500
        assert max(abs(a - b) for a, b in compared) < 1e-9
        assert 'late_states 0,' in log and 'watchdog 0,' in log, log


@pytest.mark.parametrize('args,text', [
    (('preset:=no_such_rig',), "unknown preset 'no_such_rig'"),
    (('valve_type:=servo',), "valve_type of node /hydraulic_axis/position_controller: 'servo' "
                             'is not one of auto, proportional, switching'),
    (('switch_on:=0.001', 'switch_off:=0.002'), 'switch_off must not exceed switch_on'),
    (('state_qos:=fast',), "state_qos of node /hydraulic_axis/position_controller: 'fast' is "
                           'not one of'),
    (('kp:=-1.0',), 'kp')])
def test_bad_parameters_are_a_one_line_error(args, text):
    with isolated_domain() as env:
        ctl = controller(env, *[x for a in args for x in ('-p', a)])
        status = ctl.wait(timeout=START)
        log = ctl.output()
        ctl.stop()
    assert status == 2, log
    assert text in log and 'Traceback' not in log, log
