# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Cost of one plant step's publishing, with and without the valve_state frame.

In process: a PlantNode-like set of publishers (joint_states, pressure_a/b, flow_a/b and
valve_state, the plant's QoS) in an isolated ROS domain without subscribers (the writer side
only: serialization is already done, this is rmw's publish path), and
``hydraulic_axis.nodes.plant.frames.step_publisher`` called on a fixed sample; best of 5
batches of N calls (N = 20000, BENCH_QUICK=1: 2000). A matched reader adds its transport cost
per message; bench_plant measures the whole node. Writes bench/results/step_publish.json.
"""

import os
import time

from benchutil import write_results

N = 2000 if os.environ.get('BENCH_QUICK') == '1' else 20000


def main():
    import rclpy
    from sensor_msgs.msg import FluidPressure, JointState
    from std_msgs.msg import Float64

    from hydraulic_axis.model import load_preset, Plant
    from hydraulic_axis.nodes.plant.frames import OutputFrames, OutputPublishers, step_publisher
    from hydraulic_axis.ros.interface import output_qos
    from hydraulic_axis.ros.util import rclpy_init
    from hydraulic_axis.testing import isolated_domain

    with isolated_domain():
        context = rclpy.Context()
        rclpy_init(context=context)
        node = rclpy.create_node('bench_step_publish', namespace='/bench', context=context)
        qos = output_qos('realtime')
        types = {'joint_states': JointState, 'pressure_a': FluidPressure,
                 'pressure_b': FluidPressure, 'flow_a': Float64, 'flow_b': Float64,
                 'valve_state': JointState}
        pubs = {name: node.create_publisher(t, name, qos) for name, t in types.items()}
        subs = []
        frames = OutputFrames('hydraulic_axis', 'piston', pump=False)
        sample = Plant(load_preset('paper_simulation')).step(1.0)
        counts = {'bad_outputs': 0}
        result = {'calls': N}
        try:
            for handle in (*pubs.values(), *subs):
                handle.handle.__enter__()
            for case, pub_valve in (('without valve_state', None),
                                    ('with valve_state', pubs['valve_state'])):
                publish = step_publisher(frames, OutputPublishers(
                    joint_states=pubs['joint_states'], pressure_a=pubs['pressure_a'],
                    pressure_b=pubs['pressure_b'], flow_a=pubs['flow_a'], flow_b=pubs['flow_b'],
                    valve_state=pub_valve), counts)
                best = float('inf')
                for _ in range(5):
                    start = time.perf_counter()
                    for k in range(N):
                        publish(sample, k // 1000, (k % 1000) * 1_000_000)
                    best = min(best, (time.perf_counter() - start) / N)
                result[case] = {'us_per_step': best * 1e6}
                print(f'{case:22s}: {best * 1e6:6.2f} us per step ({N} steps, best of 5)')
            extra = result['with valve_state']['us_per_step'] - \
                result['without valve_state']['us_per_step']
            result['valve_state_us_per_step'] = extra
            print(f'valve_state adds {extra:.2f} us per step; load {os.getloadavg()[0]:.2f}')
        finally:
            for handle in (*pubs.values(), *subs):
                handle.handle.__exit__(None, None, None)
            node.destroy_node()
            rclpy.try_shutdown(context=context)
    write_results('step_publish', result)


if __name__ == '__main__':
    main()
