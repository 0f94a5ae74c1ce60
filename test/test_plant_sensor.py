# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""plant_node's transducer readings over DDS: pressure_a_sensor / pressure_b_sensor."""

from sensor_msgs.msg import FluidPressure
from std_msgs.msg import Float64

from hydraulic_axis.nodes.plant import OutputFrames
from hydraulic_axis.testing import gauge_pressure, isolated_domain, Observer, stamp_ns, start_plant

NS = '/hydraulic_axis'
START = 60.0  # [s] a cold start compiles the model kernel
SENSOR = {'sensor.model': 'first_order', 'sensor.rise_time': 0.0015,
          'command_timeout': 0.0, 'pressure_a_frame_id': 'port_a_test'}


def test_sensor_frames_match_the_middleware_and_the_pressure_frames():
    frames = OutputFrames('cylinder', 'piston', False, {'pressure_a': 'pa', 'pressure_b': 'pb'},
                          101325.0, sensor=True)
    frames.set_pressure('pressure_a_sensor', 3, 4, 2.5e6)
    got = frames.messages()
    assert got['pressure_a_sensor'].header.frame_id == 'pa'
    assert got['pressure_b_sensor'].header.frame_id == 'pb'
    assert got['pressure_a_sensor'].fluid_pressure == 2.5e6
    assert got['pressure_b_sensor'].fluid_pressure == 101325.0
    assert 'pressure_a_sensor' not in OutputFrames('cylinder', 'piston', False).messages()


def test_plant_publishes_sensed_pressures_with_a_sensor():
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        for topic in ('pressure_a', 'pressure_a_sensor', 'pressure_b_sensor'):
            obs.subscribe(topic, FluidPressure)
        pub = obs.publisher('valve_command', Float64)
        with start_plant(env, parameters=SENSOR) as node:
            obs.wait_for_matched(pub, timeout=START)
            obs.wait_for_count('pressure_a_sensor', 10, timeout=START)
            pub.publish(Float64(data=1.0))
            obs.wait_for('pressure_a_sensor', lambda m: gauge_pressure(m) > 5e5, timeout=START,
                         what='the sensed p_A rising after the opening')
            assert node.stop() == 0, node.output()
        obs.drain()
        chamber = {stamp_ns(m): m for m in obs.values('pressure_a')}
        sensed_a = obs.values('pressure_a_sensor')
        sensed_b = {stamp_ns(m): m for m in obs.values('pressure_b_sensor')}
    assert {stamp_ns(m) for m in sensed_a} <= set(chamber)   # one per step, same stamps
    assert set(sensed_b) == {stamp_ns(m) for m in sensed_a}
    assert all(m.header.frame_id == 'port_a_test' for m in sensed_a)
    assert all(m.header.frame_id == chamber[stamp_ns(m)].header.frame_id for m in sensed_a)
    assert {m.header.frame_id for m in sensed_b.values()} == {'port_b'}
    # absolute like pressure_a; at rest the reading is the pressure, in the transient it lags
    rest = [m for m in sensed_a if chamber[stamp_ns(m)].fluid_pressure == 101325.0]
    assert rest and all(m.fluid_pressure == 101325.0 for m in rest)
    rising = [m for m in sensed_a if gauge_pressure(chamber[stamp_ns(m)]) > 5e5]
    assert rising and any(m.fluid_pressure < chamber[stamp_ns(m)].fluid_pressure
                          for m in rising)


def test_plant_without_sensor_has_no_sensor_topics():
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        obs.subscribe('pressure_a', FluidPressure)
        with start_plant(env) as node:
            obs.wait_for_count('pressure_a', 50, timeout=START)
            names = {name for name, _ in obs.node.get_topic_names_and_types()}
            assert f'{NS}/pressure_a' in names and f'{NS}/valve_state' in names
            assert f'{NS}/pressure_a_sensor' not in names
            assert f'{NS}/pressure_b_sensor' not in names
            assert obs.node.count_publishers('pressure_a_sensor') == 0
            assert node.stop() == 0, node.output()
