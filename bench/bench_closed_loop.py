# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The 1 kHz position loop closed over ROS: composed with the plant against across processes.

Every run measures, one after the other on the same machine:

Simulated clock (lockstep ``sync_period`` 1 ms: the controller acts at 1 kHz of simulated time,
``stop_after`` ``--sim-duration`` s, a 100 mm step stamped 0.5 s sent on ``joint_trajectory``),
the real-time factor from the plant's own statistics (simulated time / wall time of its loop),
and simulated time per CPU second of the plant's process over the same loop (every thread of
it: what the process would reach with a core to itself; on this shared machine the wall-time
figure depends on the other agents' load):

* ``composed_recorder``: ``plant_with_recorder`` with ``controller:=position_controller`` (the
  controller and the recorder in the plant's process, everything recorded in memory; the bag is
  read back and must hold every step and every command);
* ``composed``: ``plant_node`` with ``controller:=position_controller`` (no recorder);
* ``separate``: ``plant_node`` + ``position_controller_node`` (``use_sim_time``), two processes
  (one DDS round trip per step);
* ``plant_alone``: ``plant_node`` with no command source (``sync_min_publishers:=0``), the same
  1 ms sync: the ceiling of the plant's process;
* ``ping_pong``: the limit of any two-process lockstep here: std_msgs/Float64 to an echo process
  and back (reliable, depth 10, both sides taking by hand without an executor, as the plant and
  the controller do), ``--pings`` round trips: median and p99 round trip, round trips per second
  (one per simulated millisecond: that figure / 1000 is the best real-time factor possible).

Real time (``--rt-duration`` s), the position controller with ``kp`` 1/s holding 0.1 m from
``joint_commands`` (its command is never saturated and the axis moves all the run): composed
with ``plant_node`` and as a process of its own. The CPU of the plant's process (and of the
controller's, across processes; % of one core, /proc/<pid>/stat), the floor loop of the same
run (bench_plant's ``floor``: a bare 1 kHz thread, sleep + ``Plant.step``, no ROS) and the loop
delay: for every step, how many steps after the state (``joint_states``) its command was
computed from the command was applied (``valve_state``), found exactly from the controller's law
(0: the command of the state stamped t is applied from t, as composed; across processes it
reaches the plant at one of its next step starts).

Load averages are recorded before each case: run when ``uptime`` is quiet (other agents share
the 2 cores). Prints the figures and writes bench/results/closed_loop.json.
"""

import argparse
import json
import os
from pathlib import Path
import sys
import tempfile
import time

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bench_plant import cpu_seconds, floor, load  # noqa: E402

from benchutil import write_results  # noqa: E402

NS = '/hydraulic_axis'
START = 60.0
STEP = 0.1


def _trajectory():
    from builtin_interfaces.msg import Time
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    msg = JointTrajectory(joint_names=['piston'])
    msg.header.stamp = Time(nanosec=500_000_000)
    msg.points = [JointTrajectoryPoint(positions=[STEP])]
    return msg


def simulated(case, sim_duration):
    """One simulated-clock case; the plant's statistics (and the bag's counts)."""
    from trajectory_msgs.msg import JointTrajectory

    from rclpy.duration import Duration
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState

    from hydraulic_axis.ros.interface import TIME_RUNS
    from hydraulic_axis.testing import (isolated_domain, NodeProcess, Observer, plant_topics,
                                        wait_for)

    work = Path(tempfile.mkdtemp(prefix=f'bench_closed_loop_{case}_'))
    ros_args = ['-r', f'__ns:={NS}', '-p', 'clock_mode:=simulated', '-p', 'sync_period:=0.001',
                '-p', f'stop_after:={sim_duration}', '-p', f'stats_file:={work / "stats.json"}']
    exe = 'plant_node'
    if case == 'composed_recorder':
        exe = 'plant_with_recorder'
        ros_args += ['-p', f'output:={work / "bag"}']
    if case.startswith('composed'):
        # time held at 0 until every output has a subscriber besides an in-process recorder:
        # this observer's, made once the trajectory is acknowledged (a quiet machine's composed
        # plant ran its 5 s before the trajectory had even matched)
        ros_args += ['-p', 'controller:=position_controller', '-p',
                     f'sync_min_subscribers:={2 if case == "composed_recorder" else 1}']
    if case == 'plant_alone':
        ros_args += ['-p', 'sync_min_publishers:=0']
    load_before = load()
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        pub = obs.publisher('joint_trajectory', JointTrajectory)
        plant = NodeProcess(exe, env=env, ros_args=ros_args, log_dir=work)
        ctl = None
        try:
            if case == 'separate':
                ctl = NodeProcess('position_controller_node', env=env, log_dir=work, ros_args=[
                    '-r', f'__ns:={NS}', '-p', 'use_sim_time:=true'])
            if case != 'plant_alone':
                obs.wait_for_matched(pub, timeout=START)
                pub.publish(_trajectory())
                wait_for(lambda: pub.wait_for_all_acked(Duration(seconds=0.1)), START,
                         what='the trajectory acknowledged')
            if case.startswith('composed'):
                outputs = {**plant_topics(), 'valve_state': JointState}
                for topic, msg_type in outputs.items():
                    obs.subscribe(topic, msg_type, qos=qos_profile_sensor_data, raw=True)
                wait_for(lambda: TIME_RUNS in plant.output() or not plant.alive(), START,
                         what='simulated time to run')
                for topic in outputs:   # lazy publishing: nothing through the middleware now
                    obs.unsubscribe(topic)
            status = plant.wait(timeout=20 * START)
        finally:
            plant.stop()
            if ctl is not None:
                ctl.stop()
    if status != 0:
        raise RuntimeError(f'{case}: plant exited with {status}:\n{plant.output()}')
    stats = json.loads((work / 'stats.json').read_text())
    out = {k: stats.get(k) for k in ('steps', 'wall_time_s', 'real_time_factor',
                                     'process_cpu_s', 'cpu_real_time_factor',
                                     'sync_wait_total_s', 'ack_wait_total_s', 'sync_timeouts',
                                     'controller_commands')}
    out['load_average_before'] = load_before
    if case == 'composed_recorder':
        from hydraulic_axis.bag import Bag
        bag = Bag(work / 'bag')
        out['bag_losses'] = bag.losses().total
        out['bag_joint_states'] = len(bag.read_topic(f'{NS}/joint_states').data)
        out['bag_valve_command'] = len(bag.read_topic(f'{NS}/valve_command').data)
    return out


def pong():
    """The echo side of the ping-pong (``--pong``): every ``ping`` back on ``pong``, raw."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64

    from hydraulic_axis.ros.util import (init_with_stop_event, ManualCallbackGroup,
                                         SubscriptionWaiter)

    stop = init_with_stop_event()
    import rclpy
    node = rclpy.create_node('pong')
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(Float64, 'pong', qos)
    sub = node.create_subscription(Float64, 'ping', lambda m: None, qos,
                                   callback_group=ManualCallbackGroup(), raw=True)
    waiter = SubscriptionWaiter(sub, node.context)
    with sub.handle, pub.handle:
        take, send = sub.handle.take_message, pub.handle.publish_raw
        while not stop.is_set():
            if waiter.wait(0.05):
                taken = take(Float64, True)
                while taken is not None:
                    send(taken[0])
                    taken = take(Float64, True)
    node.destroy_node()
    rclpy.try_shutdown()


def ping_pong(pings):
    """Round trips to an echo process (see the module docstring)."""
    import numpy as np
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64

    from hydraulic_axis.ros.util import ManualCallbackGroup, SubscriptionWaiter
    from hydraulic_axis.testing import isolated_domain, NodeProcess, Observer

    load_before = load()
    with isolated_domain() as env, Observer() as obs:
        node = obs.node
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        pub = node.create_publisher(Float64, 'ping', qos)
        sub = node.create_subscription(Float64, 'pong', lambda m: None, qos,
                                       callback_group=ManualCallbackGroup(), raw=True)
        echo = NodeProcess('python', env=env, args=[str(Path(__file__).resolve()), '--pong'])
        try:
            obs.wait_for_matched(pub, timeout=START)
            obs.wait_for_publishers('/pong', timeout=START)
            waiter = SubscriptionWaiter(sub, node.context)
            rtt = np.empty(pings)
            data = serialize_message(Float64(data=1.0))
            with sub.handle, pub.handle:
                take, send = sub.handle.take_message, pub.handle.publish_raw
                for warm in range(2):
                    n = 200 if warm == 0 else pings
                    wall0 = time.perf_counter()
                    for k in range(n):
                        t0 = time.perf_counter()
                        send(data)
                        while take(Float64, True) is None:
                            waiter.wait(1.0)
                        if warm:
                            rtt[k] = time.perf_counter() - t0
                    wall = time.perf_counter() - wall0
        finally:
            echo.stop()
        node.destroy_subscription(sub)
        node.destroy_publisher(pub)
    return {'round_trips': pings, 'rtt_median_us': float(np.median(rtt)) * 1e6,
            'rtt_p99_us': float(np.percentile(rtt, 99)) * 1e6,
            'round_trips_per_s': pings / wall, 'limit_real_time_factor': pings / wall / 1000.0,
            'load_average_before': load_before}


RT_KP = 1.0   # [1/s]: the position controller's command is never saturated on the 100 mm step


def _law():
    """u(x, v) of the position controller with ``kp`` RT_KP holding 0.1 m (the same law)."""
    from hydraulic_axis.controller.position import (full_opening_velocities, Gains,
                                                    gains_for_valve, PositionLaw)
    from hydraulic_axis.model import load_preset

    params = load_preset('paper_simulation')
    law = PositionLaw(gains_for_valve(Gains(kp=RT_KP), params), *full_opening_velocities(params))
    return lambda x, v: law.update(x, v, STEP, 0.0, 1e-3).u


def _delays(states, applied):
    """Loop delay [steps] of each applied command: how many steps after the state it was
    computed from (found exactly by the controller's law, where one state alone gives it) it
    was applied."""
    import numpy as np

    law = _law()
    x = {stamp: (m.position[0], m.velocity[0]) for stamp, m in states}
    stamps = sorted(x)
    index = {t: k for k, t in enumerate(stamps)}
    expected = [law(*x[t]) for t in stamps]
    out = []
    for t, m in applied:
        u = m.position[0]
        k = index.get(t)
        if k is None or u == 0.0:
            continue
        matches = [j for j in range(k, max(k - 200, -1), -1) if expected[j] == u]
        if len(matches) == 1:   # unambiguous (consecutive equal states match twice)
            out.append(k - matches[0])
    return np.array(out)


def realtime(case, duration):
    """Real time, the position controller holding 0.1 m: CPU and the loop delay."""
    import numpy as np
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState

    from hydraulic_axis.testing import (isolated_domain, NodeProcess, Observer, stamp_ns,
                                        wait_for)

    work = Path(tempfile.mkdtemp(prefix=f'bench_closed_loop_rt_{case}_'))
    ros_args = ['-r', f'__ns:={NS}', '-p', f'stats_file:={work / "stats.json"}',
                '-p', f'kp:={RT_KP}']
    if case == 'composed':
        ros_args += ['-p', 'controller:=position_controller']
    load_before = load()
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        obs.subscribe('joint_states', JointState)
        obs.subscribe('valve_state', JointState)
        pub = obs.publisher('joint_commands', JointState, qos=QoSProfile(depth=1))
        plant = NodeProcess('plant_node', env=env, ros_args=ros_args, log_dir=work)
        ctl = None
        try:
            if case == 'separate':
                ctl = NodeProcess('position_controller_node', env=env, log_dir=work,
                                  ros_args=['-r', f'__ns:={NS}', '-p', f'kp:={RT_KP}'])
            wait_for(lambda: 'plant ready' in plant.output(), START, what='the plant')
            obs.wait_for_matched(pub, timeout=START)
            obs.wait_for_count('valve_state', 500, timeout=START)
            pub.publish(JointState(name=['piston'], position=[STEP]))
            obs.clear()
            cpu0, wall0 = cpu_seconds(plant.pid), time.monotonic()
            ccpu0 = cpu_seconds(ctl.pid) if ctl is not None else 0.0
            time.sleep(duration)
            cpu1, wall1 = cpu_seconds(plant.pid), time.monotonic()
            ccpu1 = cpu_seconds(ctl.pid) if ctl is not None else 0.0
        finally:
            status = plant.stop()
            if ctl is not None:
                ctl.stop()
        states = [(stamp_ns(m), m) for m in obs.values('joint_states')]
        applied = [(stamp_ns(m), m) for m in obs.values('valve_state')]
    if status != 0:
        raise RuntimeError(f'{case}: plant exited with {status}:\n{plant.output()}')
    stats = json.loads((work / 'stats.json').read_text())
    span = wall1 - wall0
    delays = _delays(states, applied)
    out = {'plant_cpu_percent': 100.0 * (cpu1 - cpu0) / span,
           'lateness_p99_us': stats.get('lateness_p99_us'), 'overruns': stats.get('overruns'),
           'delay_steps_p50': float(np.percentile(delays, 50)) if len(delays) else None,
           'delay_steps_p99': float(np.percentile(delays, 99)) if len(delays) else None,
           'delay_steps_max': int(delays.max()) if len(delays) else None,
           'delays_measured': int(len(delays)), 'load_average_before': load_before}
    if ctl is not None:
        out['controller_cpu_percent'] = 100.0 * (ccpu1 - ccpu0) / span
    return out


def _range(runs, key):
    values = [r[key] for r in runs if r.get(key) is not None]
    return [min(values), max(values)] if values else None


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=3)
    parser.add_argument('--sim-duration', type=float, default=5.0)
    parser.add_argument('--rt-duration', type=float, default=5.0)
    parser.add_argument('--pings', type=int, default=3000)
    parser.add_argument('--quick', action='store_true', default=bool(os.environ.get(
        'BENCH_QUICK')), help='one short run (also BENCH_QUICK=1)')
    parser.add_argument('--pong', action='store_true', help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.pong:
        return pong()
    if args.quick:
        args.runs, args.sim_duration, args.rt_duration, args.pings = 1, 2.0, 2.0, 500
    sim_cases = ('composed_recorder', 'composed', 'separate', 'plant_alone')
    runs = []
    for k in range(args.runs):
        run = {'load_average_at_start': load()}
        for case in sim_cases:
            run[case] = simulated(case, args.sim_duration)
        run['ping_pong'] = ping_pong(args.pings)
        for case in ('composed', 'separate'):
            run[f'realtime_{case}'] = realtime(case, args.rt_duration)
        run['floor'] = floor(args.rt_duration, 1e-4, True)
        limit = run['ping_pong']['limit_real_time_factor']
        ratios = {case: run[case]['real_time_factor'] for case in sim_cases}
        run['ratios'] = {**{f'{c}_vs_separate': ratios[c] / ratios['separate']
                            for c in sim_cases}, 'separate_vs_ping_pong_limit':
                         ratios['separate'] / limit, 'composed_recorder_vs_ping_pong_limit':
                         ratios['composed_recorder'] / limit,
                         'composed_recorder_vs_plant_alone':
                         ratios['composed_recorder'] / ratios['plant_alone']}
        runs.append(run)
        rc, rs = run['realtime_composed'], run['realtime_separate']
        print(f'run {k + 1}/{args.runs} (load {run["load_average_at_start"]}): 1 kHz lockstep '
              f'real-time factor composed+recorder {ratios["composed_recorder"]:.1f}x, '
              f'composed {ratios["composed"]:.1f}x, across processes {ratios["separate"]:.2f}x, '
              f'ping-pong limit {limit:.2f}x (rtt median '
              f'{run["ping_pong"]["rtt_median_us"]:.0f} us, p99 '
              f'{run["ping_pong"]["rtt_p99_us"]:.0f} us), plant alone '
              f'{ratios["plant_alone"]:.1f}x; bag {run["composed_recorder"]["bag_joint_states"]}'
              f' states, {run["composed_recorder"]["bag_valve_command"]} commands, '
              f'{run["composed_recorder"]["bag_losses"]} lost', flush=True)
        cpu = {case: run[case].get('cpu_real_time_factor') or 0.0 for case in sim_cases}
        print(f'  simulated time per CPU second of the plant process (what a quiet machine '
              f'allows): composed+recorder {cpu["composed_recorder"]:.1f}x, composed '
              f'{cpu["composed"]:.1f}x, plant alone {cpu["plant_alone"]:.1f}x (across processes '
              f'the plant alone {cpu["separate"]:.1f}x, without the controller process)',
              flush=True)
        print(f'  real time: plant CPU composed {rc["plant_cpu_percent"]:.1f} %, across '
              f'processes plant {rs["plant_cpu_percent"]:.1f} % + controller '
              f'{rs.get("controller_cpu_percent", 0):.1f} %, floor (sleep + step) '
              f'{run["floor"]["cpu_percent"]:.1f} %; loop delay (state to the step applying '
              f'its command) p50/p99/max composed {rc["delay_steps_p50"]}/'
              f'{rc["delay_steps_p99"]}/{rc["delay_steps_max"]} steps, across processes '
              f'{rs["delay_steps_p50"]}/{rs["delay_steps_p99"]}/{rs["delay_steps_max"]} steps',
              flush=True)
    summary = {
        'real_time_factor': {c: _range([r[c] for r in runs], 'real_time_factor')
                             for c in sim_cases},
        'cpu_real_time_factor': {c: _range([r[c] for r in runs], 'cpu_real_time_factor')
                                 for c in sim_cases},
        'ping_pong_limit_real_time_factor': _range([r['ping_pong'] for r in runs],
                                                   'limit_real_time_factor'),
        'ping_pong_rtt_median_us': _range([r['ping_pong'] for r in runs], 'rtt_median_us'),
        'ratios': {key: _range([r['ratios'] for r in runs], key) for key in runs[0]['ratios']},
        'realtime_plant_cpu_percent': {c: _range([r[f'realtime_{c}'] for r in runs],
                                                 'plant_cpu_percent')
                                       for c in ('composed', 'separate')},
        'realtime_controller_cpu_percent_separate': _range(
            [r['realtime_separate'] for r in runs], 'controller_cpu_percent'),
        'floor_cpu_percent': _range([r['floor'] for r in runs], 'cpu_percent'),
        'loop_delay_steps_p99': {c: _range([r[f'realtime_{c}'] for r in runs],
                                           'delay_steps_p99')
                                 for c in ('composed', 'separate')},
        'loop_delay_steps_max': {c: _range([r[f'realtime_{c}'] for r in runs],
                                           'delay_steps_max')
                                 for c in ('composed', 'separate')},
        'load_averages_at_start': [r['load_average_at_start'] for r in runs],
    }
    print(json.dumps(summary, indent=1))
    write_results('closed_loop', {'runs': runs, 'summary': summary, 'quick': args.quick,
                                  'sim_duration_s': args.sim_duration,
                                  'rt_duration_s': args.rt_duration})
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
