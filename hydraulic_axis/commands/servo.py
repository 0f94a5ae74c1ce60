# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``hydraulic-axis servo``: the position loop over ROS 2, composed with the plant, against the
offline closed loop.

Starts ``plant_with_recorder`` with ``controller:=position_controller`` (the controller and the
recorder in the plant's process, :mod:`hydraulic_axis.nodes.plant.composed_controllers`) under the
simulated clock in lockstep at 1 ms, so that the controller acts at 1 kHz of simulated time as in
real time, and sends it one ``joint_trajectory``: a 100 mm step at 0.5 s, held, then cubic segments
through rest points at 0.08, 0.04 and 0.12 m and a linear one to 0.16 m (the trajectory of
bench/bench_servo.py). The bag is read back and compared with
:func:`hydraulic_axis.controller.position.closed_loop` of the same model and control law.

Prints the step's rise time, overshoot, steady-state error and settling time, the tracking
error on the trajectory, the largest difference to the offline loop and the run's real-time
factor; writes ``bag``, ``servo.json`` and ``logs/`` into the output directory.

Exit status: 0 the run equals the offline loop (within 1e-6 m), 1 it does not, 2 bad input,
3 the plant failed (its last log lines are shown).
"""

import json
from pathlib import Path
import sys
import time

from hydraulic_axis.errors import EXIT_NODE_FAILURE, EXIT_OK, EXIT_VERDICT
from hydraulic_axis.ros.interface import JOINT_TRAJECTORY, VALVE_STATE

NAMESPACE = '/hydraulic_axis'
STEP_AT = 0.5          # [s] simulated: the trajectory's header.stamp
STEP = 0.1             # [m]
# (time from STEP_AT [s], position [m], velocity [m/s] or None: linear into this point)
POINTS = ((0.0, STEP, None), (2.0, STEP, 0.0), (3.0, 0.08, 0.0), (4.0, 0.04, 0.0),
          (5.0, 0.12, 0.0), (6.0, 0.16, None))
TRAJECTORY_FROM = 2.0  # [s] from STEP_AT: where the step's metrics end, the tracking begins
END = 7.0              # [s] simulated
TOLERANCE = 1e-6       # [m] largest difference to the offline loop
START_TIMEOUT = 60.0   # [s] a cold start compiles the model kernel


def add_arguments(parser) -> None:
    from hydraulic_axis.commands.run import add_params_arguments

    add_params_arguments(parser)
    parser.add_argument('--out', type=Path, default=None,
                        help='output directory (default: runs/<UTC date-time>/); must not hold '
                             'a bag already')


def _message():
    from builtin_interfaces.msg import Duration, Time
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    msg = JointTrajectory(joint_names=['piston'])
    msg.header.stamp = Time(sec=int(STEP_AT), nanosec=int(round(STEP_AT % 1 * 1e9)))
    for t, x, v in POINTS:
        point = JointTrajectoryPoint(positions=[x], velocities=[] if v is None else [v])
        point.time_from_start = Duration(sec=int(t), nanosec=int(round(t % 1 * 1e9)))
        msg.points.append(point)
    return msg


def offline(params):
    """The same loop without ROS: :class:`~hydraulic_axis.controller.position.LoopTrace`."""
    from hydraulic_axis.controller.position import (closed_loop, full_opening_velocities, Gains,
                                                    gains_for_valve, PositionLaw, Trajectory,
                                                    TrajectoryPoint)
    from hydraulic_axis.model import Plant

    law = PositionLaw(gains_for_valve(Gains(), params), *full_opening_velocities(params))
    x0 = Plant(params).sample().x
    points = [TrajectoryPoint(t, x, v) for t, x, v in POINTS]
    return closed_loop(params, law, Trajectory(STEP_AT, (x0, 0.0, 0.0), points), END)


def _run_plant(params_file, out, log_dir):
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory

    from rclpy.duration import Duration

    from hydraulic_axis.ros.interface import TIME_RUNS
    from hydraulic_axis.testing import (isolated_domain, NodeProcess, Observer, plant_topics,
                                        wait_for)

    with isolated_domain() as env, Observer(namespace=NAMESPACE) as obs:
        pub = obs.publisher(JOINT_TRAJECTORY, JointTrajectory)
        # time is held at 0 until every output has one subscriber besides the recorder: the
        # best-effort ones below, made once the trajectory is out (not waited for after)
        plant = NodeProcess('plant_with_recorder', env=env, log_dir=log_dir, ros_args=[
            '-r', f'__ns:={NAMESPACE}', '--params-file', str(params_file),
            '-p', 'clock_mode:=simulated', '-p', 'sync_period:=0.001',
            '-p', 'controller:=position_controller', '-p', 'sync_min_subscribers:=2',
            '-p', f'stop_after:={END}', '-p', f'output:={out / "bag"}',
            '-p', f'stats_file:={log_dir / "plant_stats.json"}'])
        try:
            try:
                # matched by this writer (the graph alone can show the subscription earlier)
                wait_for(lambda: pub.get_subscription_count() > 0 or
                         plant.returncode is not None or not plant.alive(),
                         START_TIMEOUT, what='the controller')
            except TimeoutError:
                pass
            if not plant.alive():
                return plant.wait(timeout=1.0), plant
            pub.publish(_message())
            # acknowledged: in the controller's queue before time may run (a reader whose side
            # of the match came late would otherwise miss it, and the loop would run without it)
            deadline = time.monotonic() + START_TIMEOUT
            while not pub.wait_for_all_acked(Duration(seconds=0.1)):
                if time.monotonic() > deadline or not plant.alive():
                    break
            outputs = {**plant_topics(), VALVE_STATE: JointState}
            for topic, msg_type in outputs.items():
                obs.subscribe(topic, msg_type, qos=qos_profile_sensor_data, raw=True)
            try:   # once time runs, the plant need not send anything through the middleware
                wait_for(lambda: TIME_RUNS in plant.output() or not plant.alive(),
                         START_TIMEOUT, what='simulated time to run')
            except TimeoutError:
                pass
            for topic in outputs:
                obs.unsubscribe(topic)
            return plant.wait(timeout=100 * END + START_TIMEOUT), plant
        finally:
            if plant.returncode is None:
                plant.stop()


def run(args) -> int:
    import numpy as np

    from hydraulic_axis import model, paths
    from hydraulic_axis.bag import Bag
    from hydraulic_axis.commands.run import _params_file, _prepare_out_dir, _tails
    from hydraulic_axis.controller.position import step_metrics, tracking_rms

    params_file = _params_file(args, paths.config_dir())
    params = model.load_params(params_file, ignore_unknown=True)
    out = _prepare_out_dir(args.out)
    log_dir = out / 'logs'
    log_dir.mkdir(exist_ok=True)
    args._log_dir = log_dir
    print(f'hydraulic-axis servo: the position controller composed with the plant, simulated '
          f'clock in lockstep at 1 ms, parameters {params_file.name}, {END:g} s, output {out}',
          flush=True)
    wall0 = time.monotonic()
    status, plant = _run_plant(params_file, out, log_dir)
    if status != 0:
        print(f'hydraulic-axis servo: error: plant_with_recorder exited with status {status}'
              + _tails({'plant_with_recorder': plant}, {'plant_with_recorder': status}),
              file=sys.stderr)
        return EXIT_NODE_FAILURE
    wall = time.monotonic() - wall0
    stats = json.loads((log_dir / 'plant_stats.json').read_text())
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    bag = Bag(out / 'bag')
    states = [deserialize_message(d, JointState)
              for d in bag.read_topic(f'{NAMESPACE}/joint_states').data]
    x = np.array([m.position[0] for m in states])
    ref = offline(params)
    n = min(len(x), len(ref.x))
    difference = float(np.max(np.abs(x[:n] - ref.x[:n])))
    t = ref.t[:n]
    step = (t >= STEP_AT - 0.1) & (t < STEP_AT + TRAJECTORY_FROM)
    m = step_metrics(t[step] - STEP_AT, x[step], 0.0, ref.x[0], STEP)
    track = t >= STEP_AT + TRAJECTORY_FROM
    result = {
        'parameters': str(params_file), 'steps': stats['steps'], 'bag_states': len(x),
        'bag_losses': bag.losses().total, 'real_time_factor': stats.get('real_time_factor'),
        'wall_time_s': wall, 'rise_time_s': m.rise_time, 'overshoot_percent': 100 * m.overshoot,
        'steady_state_error_mm': 1e3 * m.steady_state_error,
        'settling_time_2mm_s': m.settling_time,
        'tracking_rms_mm': 1e3 * tracking_rms(ref.x_ref[:n][track], x[track]),
        'tracking_max_mm': 1e3 * float(np.max(np.abs(ref.x_ref[:n][track] - x[track]))),
        'max_difference_to_offline_m': difference, 'tolerance_m': TOLERANCE}
    (out / 'servo.json').write_text(json.dumps(result, indent=2) + '\n')
    print(f'step {1e3 * STEP:g} mm: rise (10-90 %) {m.rise_time:.3f} s, overshoot '
          f'{100 * m.overshoot:.2f} %, steady-state error {1e3 * m.steady_state_error:.3f} mm, '
          f'settling into 2 mm {m.settling_time:.3f} s')
    print(f'trajectory: tracking error RMS {result["tracking_rms_mm"]:.3f} mm, max '
          f'{result["tracking_max_mm"]:.3f} mm')
    print(f'{len(x)} of {stats["steps"]} steps in the bag ({result["bag_losses"]} lost); '
          f'simulated {END:g} s at {stats.get("real_time_factor", 0.0):.1f}x real time '
          f'({wall:.1f} s wall with the start-up)')
    equal = difference <= TOLERANCE and len(x) == stats['steps'] and not result['bag_losses']
    print(f'largest difference to the offline closed loop: {difference:.3g} m '
          f'({"within" if equal else "NOT within"} {TOLERANCE:g} m)')
    print(f'wrote {out / "bag"}\nwrote {out / "servo.json"}')
    return EXIT_OK if equal else EXIT_VERDICT
