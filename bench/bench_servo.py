# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Position loop benchmark: step and trajectory response with the solenoid and the
proportional valve (offline, the model with the controller's control law in-process), one
step over ROS (plant_node + position_controller_node under the simulated clock, lockstep at
1 ms, and in real time), the presets of the rig as built (lab_rig: solenoid valve,
lab_rig_proportional; pump, transmission lines), and the figure doc/servo_step_response.png.

Figures: rise time (10-90 %), overshoot, steady-state error (mean of the last 0.2 s),
settling time into +-2 mm, tracking RMS and max error on a trajectory. ``BENCH_QUICK=1`` (or
``--quick``) skips the over-ROS run and the figure. Writes bench/results/servo.json.
"""

import argparse
import os
from pathlib import Path
import time

import numpy as np

from benchutil import write_results
from hydraulic_axis.controller.position import (closed_loop, full_opening_velocities, Gains,
                                                gains_for_valve, PositionLaw, step_metrics,
                                                tracking_rms, Trajectory, TrajectoryPoint)
from hydraulic_axis.model import load_preset

ROOT = Path(__file__).resolve().parent.parent
FIGURE = ROOT / 'doc' / 'servo_step_response.png'
STEP = 0.1            # [m]
STEP_TIME = 1.5       # [s] simulated after the step
# trajectory: cubic segments through rest points, then a linear (position-only) segment
POINTS = [TrajectoryPoint(1.0, 0.08, 0.0), TrajectoryPoint(2.0, 0.04, 0.0),
          TrajectoryPoint(3.0, 0.12, 0.0), TrajectoryPoint(4.0, 0.16, None)]
TRAJ_TIME = 4.5
# the step as the controller takes a one-point trajectory stamped 0: from the first update after
STEP_REFERENCE = Trajectory(0.0, (0.0, 0.0, 0.0), [TrajectoryPoint(0.0, STEP)])
VALVES = {'ideal (paper)': {'valve.model': 'ideal'},
          'solenoid': {'valve.model': 'solenoid'},
          'proportional': {'valve.model': 'proportional'}}


def offline(params, gains=None):
    gains = gains_for_valve(gains or Gains(), params)
    v = full_opening_velocities(params)
    start = time.perf_counter()
    step = closed_loop(params, PositionLaw(gains, *v), STEP_REFERENCE, STEP_TIME)
    wall = time.perf_counter() - start
    m = step_metrics(step.t, step.x, 0.0, 0.0, STEP)
    traj = closed_loop(params, PositionLaw(gains, *v), Trajectory(0.0, (0, 0, 0), POINTS),
                       TRAJ_TIME)
    err = traj.x_ref - traj.x
    return step, {
        'valve_type': gains.valve_type, 'stop_lead_s': gains.stop_lead, 'kp_per_s': gains.kp,
        'rise_time_s': m.rise_time, 'overshoot_percent': 100 * m.overshoot,
        'steady_state_error_mm': 1e3 * m.steady_state_error,
        'settling_time_2mm_s': m.settling_time,
        'tracking_rms_mm': 1e3 * tracking_rms(traj.x_ref, traj.x),
        'tracking_max_mm': 1e3 * float(np.max(np.abs(err))),
        'final_error_mm': 1e3 * abs(float(err[-1])),
        'offline_step_wall_s': wall}


def over_ros(valve_model):
    """One 100 mm step over ROS under the simulated clock; (t, x, metrics)."""
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    import tempfile

    import yaml

    from hydraulic_axis.model.params import preset_path
    from hydraulic_axis.testing import (isolated_domain, NodeProcess, Observer, stamp_ns,
                                        start_plant)

    # a params file overrides -p values of the same names: put the valve model into the file
    data = yaml.safe_load(preset_path('paper_simulation').read_text())
    data['/**/plant']['ros__parameters']['valve']['model'] = valve_model
    params_file = Path(tempfile.mkdtemp(prefix='bench_servo_')) / 'plant.yaml'
    params_file.write_text(yaml.safe_dump(data))
    ns = '/hydraulic_axis'
    with isolated_domain() as env, Observer(namespace=ns) as obs:
        obs.subscribe('joint_states', JointState)
        obs.subscribe('/clock', Clock)
        pub = obs.publisher('joint_trajectory', JointTrajectory)
        with start_plant(env, clock_mode='simulated', params_file=params_file,
                         parameters={'sync_period': 0.001}), \
                NodeProcess('position_controller_node', env=env, ros_args=[
                    '-r', f'__ns:={ns}', '-p', 'use_sim_time:=true',
                    '-p', f'params_file:={params_file}']) as ctl:
            obs.wait_for_matched(pub, timeout=60.0)
            obs.wait_for_count('joint_states', 200, timeout=60.0)
            t0_sec = obs.messages('/clock')[-1].msg.clock.sec + 2
            msg = JointTrajectory(joint_names=['piston'])
            msg.header.stamp = Time(sec=t0_sec)
            msg.points = [JointTrajectoryPoint(positions=[STEP])]   # a step at t0
            pub.publish(msg)
            end = (t0_sec + STEP_TIME) * 1_000_000_000
            wall0 = time.monotonic()
            obs.wait_for('joint_states', lambda m: stamp_ns(m) >= end, timeout=300.0)
            wall = time.monotonic() - wall0
            ctl.stop()
        states = obs.values('joint_states')
    t = np.array([stamp_ns(m) * 1e-9 for m in states]) - t0_sec
    x = np.array([m.position[0] for m in states])
    keep = (t >= -0.1) & (t <= STEP_TIME)
    t, x = t[keep], x[keep]
    m = step_metrics(t, x, 0.0, 0.0, STEP)
    return t, x, {'rise_time_s': m.rise_time, 'overshoot_percent': 100 * m.overshoot,
                  'steady_state_error_mm': 1e3 * m.steady_state_error,
                  'settling_time_2mm_s': m.settling_time,
                  'wall_s_per_simulated_s': wall / (STEP_TIME + 2.0)}


def over_ros_realtime():
    """A 100 mm step over ROS in real time; step metrics and the controller's diagnostics."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import qos_profile_sensor_data, QoSProfile
    from sensor_msgs.msg import JointState

    from hydraulic_axis.ros.diagnostics import values
    from hydraulic_axis.testing import (isolated_domain, NodeProcess, Observer, stamp_ns,
                                        start_plant)

    ns = '/hydraulic_axis'
    with isolated_domain() as env, Observer(namespace=ns) as obs:
        obs.subscribe('joint_states', JointState, qos=qos_profile_sensor_data)
        obs.subscribe('/diagnostics', DiagnosticArray)
        pub = obs.publisher('joint_commands', JointState, qos=QoSProfile(depth=1))
        with start_plant(env), NodeProcess('position_controller_node', env=env,
                                           ros_args=['-r', f'__ns:={ns}']) as ctl:
            obs.wait_for_count('joint_states', 1000, timeout=60.0)
            obs.wait_for_matched(pub, timeout=60.0)
            obs.wait_for_count('/diagnostics', 2, timeout=60.0)
            obs.clear()
            t0 = obs.node.get_clock().now().nanoseconds
            pub.publish(JointState(name=['piston'], position=[STEP]))
            obs.wait_for_count('/diagnostics', 10, timeout=60.0)   # plant's and controller's
            ctl.stop()
        states = obs.values('joint_states')
        # the first report may cover time before the command (no reference: no updates)
        reports = [values(s) for m in obs.values('/diagnostics') for s in m.status
                   if s.name == 'position_controller: position loop'][1:]
    t = np.array([stamp_ns(m) - t0 for m in states]) * 1e-9
    x = np.array([m.position[0] for m in states])
    m = step_metrics(t, x, 0.0, 0.0, STEP)
    rates = [float(r['control updates per second [Hz]']) for r in reports]
    lat = [float(r['command latency p99 [ms]']) for r in reports]
    return {'rise_time_s': m.rise_time, 'overshoot_percent': 100 * m.overshoot,
            'steady_state_error_mm': 1e3 * m.steady_state_error,
            'settling_time_2mm_s': m.settling_time,
            'control_updates_per_s_min': min(rates),
            'control_updates_per_s_median': float(np.median(rates)),
            'command_latency_p99_ms_max': max(lat),
            'command_latency_p99_ms_median': float(np.median(lat)),
            'overruns': sum(int(r['overruns']) for r in reports)}


def figure(curves, ros):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, (ax, au) = plt.subplots(2, 1, figsize=(7.5, 5.5), sharex=True,
                                 gridspec_kw={'height_ratios': [3, 1.3]})
    for name, trace in curves.items():
        ax.plot(trace.t, 1e3 * trace.x, label=f'{name} (offline)')
        au.plot(trace.t, trace.u, label=name)
    if ros is not None:
        t, x = ros
        ax.plot(t[::20], 1e3 * x[::20], 'k.', ms=3,
                label='proportional over ROS (plant + controller processes)')
    ax.axhline(1e3 * STEP, color='0.6', lw=0.8, ls='--')
    ax.set_ylabel('piston position [mm]')
    ax.set_title('100 mm step, P + velocity feed-forward, kp = 25 1/s')
    ax.legend(fontsize=8, loc='lower right')
    au.set_ylabel('valve command [-]')
    au.set_xlabel('time after the step [s]')
    au.set_xlim(-0.05, 0.8)
    fig.tight_layout()
    FIGURE.parent.mkdir(exist_ok=True)
    fig.savefig(FIGURE, dpi=110)
    plt.close(fig)
    print(f'wrote {FIGURE}')


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true', default=bool(os.environ.get(
        'BENCH_QUICK')), help='offline figures only (also BENCH_QUICK=1)')
    args = parser.parse_args()
    base = load_preset('paper_simulation')
    results, curves = {}, {}
    for name, flat in VALVES.items():
        curves[name], results[name] = offline(base.replace(**flat))
    # the rig as built (pump, transmission lines; lab_rig's solenoid valve with lines costs
    # about 30 s of computing per simulated second, hence not in the quick mode)
    for preset in ('lab_rig_proportional',) + (() if args.quick else ('lab_rig',)):
        _, results[f'{preset} preset'] = offline(load_preset(preset))
    print(f'{"valve":<27}{"rise s":>8}{"overshoot %":>12}{"ss err mm":>10}{"settle s":>9}'
          f'{"track rms mm":>13}{"track max mm":>13}')
    for name, r in results.items():
        print(f'{name:<27}{r["rise_time_s"]:>8.3f}{r["overshoot_percent"]:>12.2f}'
              f'{r["steady_state_error_mm"]:>10.3f}{r["settling_time_2mm_s"]:>9.3f}'
              f'{r["tracking_rms_mm"]:>13.3f}{r["tracking_max_mm"]:>13.2f}')
    out = {'step_m': STEP, 'trajectory': [p._asdict() for p in POINTS], 'offline': results,
           'quick': args.quick, 'load_average_at_start': os.getloadavg()}
    ros = None
    if not args.quick:
        t, x, r = over_ros('proportional')
        ros = (t, x)
        ref = curves['proportional']
        after = t >= -1e-9
        r['max_difference_to_offline_mm'] = 1e3 * float(np.max(np.abs(
            np.interp(t[after], ref.t, ref.x) - x[after])))
        out['over_ros_proportional_simulated_clock'] = r
        print(f'over ROS (proportional, simulated clock, lockstep 1 ms): rise '
              f'{r["rise_time_s"]:.3f} s, overshoot {r["overshoot_percent"]:.2f} %, ss error '
              f'{r["steady_state_error_mm"]:.3f} mm, {r["wall_s_per_simulated_s"]:.2f} s wall '
              f'per simulated s, max difference to the offline loop '
              f'{r["max_difference_to_offline_mm"]:.2g} mm')
        figure(curves, ros)
        r = over_ros_realtime()
        out['over_ros_ideal_realtime'] = r
        print(f'over ROS in real time (ideal valve): rise {r["rise_time_s"]:.3f} s, overshoot '
              f'{r["overshoot_percent"]:.2f} %, ss error {r["steady_state_error_mm"]:.3f} mm, '
              f'control updates {r["control_updates_per_s_median"]:.0f} /s (min '
              f'{r["control_updates_per_s_min"]:.0f}), command latency p99 '
              f'{r["command_latency_p99_ms_median"]:.2f} ms (max '
              f'{r["command_latency_p99_ms_max"]:.2f}), {r["overruns"]} overruns')
    write_results('servo', out)


if __name__ == '__main__':
    main()
