# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""plant_node as a real process over DDS, observed by an rclpy node in the test."""

import math
from pathlib import Path
import re
import signal
import textwrap
import time

import pytest
from rcl_interfaces.msg import ParameterType
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from hydraulic_axis.model import PARAM_SPECS
from hydraulic_axis.nodes.plant import parameter_descriptors, parameter_table_markdown
from hydraulic_axis.ros.conventions import time_ns
from hydraulic_axis.testing import (gauge_pressure, isolated_domain, NodeProcess, Observer,
                                    plant_topics, stamp_ns, wait_for)

NS = '/hydraulic_axis'
START = 60.0  # [s] a cold start compiles the model kernel
STAMPED = ('joint_states', 'pressure_a', 'pressure_b')


def assert_on_step_grid(stamps, topic):
    """Stamps increase in whole steps of 1 ms. The plant never skips a step; a gap here is a
    message the transport lost to this test's starved subscriber (a loaded machine), counted
    and shown, not failed: losses are the recorder's to account for."""
    gaps = [b - a for a, b in zip(stamps, stamps[1:])]
    assert all(g > 0 and g % 1_000_000 == 0 for g in gaps), (topic, sorted(set(gaps))[:5])
    lost = sum(g // 1_000_000 - 1 for g in gaps)
    if lost:
        print(f'{topic}: {lost} messages not received of {len(stamps) + lost}')


def plant(env, *ros_args, log_dir=None):
    return NodeProcess('plant_node', ros_args=['-r', f'__ns:={NS}', *ros_args], env=env,
                       log_dir=log_dir)


def test_descriptors_cover_every_model_parameter():
    names = [name for name, _, _ in parameter_descriptors()]
    assert len(names) == len(set(names))
    for spec in PARAM_SPECS:
        d = dict((n, d) for n, _, d in parameter_descriptors())[spec.name]
        assert d.description and d.read_only == spec.read_only
        if spec.unit:
            assert f'[{spec.unit}]' in d.description
        if spec.type is float:
            assert d.type == ParameterType.PARAMETER_DOUBLE
            assert d.floating_point_range[0].from_value == spec.min
            assert d.floating_point_range[0].to_value == spec.max
    table = parameter_table_markdown()
    assert all(f'`{name}`' in table for name in names)


def test_realtime_rate_and_stamps_then_sigint():
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        topics = plant_topics()
        for topic, msg_type in topics.items():
            obs.subscribe(topic, msg_type)
        with plant(env) as node:
            for topic in topics:
                obs.wait_for_publishers(topic, timeout=START)
            obs.wait_for_count('joint_states', 500, timeout=START)
            obs.clear()
            wait_for(lambda: obs.count('flow_b') >= 3000, 20.0, what='3 s of outputs')
            status = node.stop(signal.SIGINT)
            log = node.output()
        assert status == 0, log
        assert 'statistics:' in log
        obs.drain()
        for topic in topics:
            got = obs.messages(topic)
            assert len(got) >= 3000, topic
            # the step rate against the wall clock is a figure of bench/bench_plant.py; here:
            # published in order, one message per step
            assert all(a.source_ns <= b.source_ns for a, b in zip(got, got[1:])), topic
        stamps = {}
        for topic in STAMPED:
            s = [stamp_ns(r.msg) for r in obs.messages(topic)]
            assert_on_step_grid(s, topic)
            stamps[topic] = set(s)
        common = stamps['joint_states'] & stamps['pressure_a'] & stamps['pressure_b']
        assert len(common) >= 2900
        for r in obs.messages('joint_states'):
            js = r.msg
            assert list(js.name) == ['piston']
            assert js.position[0] == 0.0 and js.velocity[0] == 0.0  # no command: at rest


def test_bad_commands_and_watchdog():
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        for topic, msg_type in plant_topics().items():
            obs.subscribe(topic, msg_type)
        obs.subscribe('valve_state', JointState)
        pub = obs.publisher('valve_command', Float64)
        # the watchdog must not fire during the 0.2 s of non-finite commands below, however
        # slowly a loaded machine sends them: 2 s, 10x that
        with plant(env, '-p', 'command_timeout:=2.0') as node:
            obs.wait_for_matched(pub, timeout=START)
            obs.wait_for_count('flow_a', 10, timeout=START)

            def send(value, n=10, period=0.01):
                for _ in range(n):
                    pub.publish(Float64(data=value))
                    time.sleep(period)

            send(0.5, 20)
            obs.wait_for('flow_a', lambda m: m.data > 1e-5, what='flow with the valve open')
            obs.clear()
            send(float('nan'), 10)
            send(float('inf'), 5)
            send(float('-inf'), 5)
            obs.drain()
            flows = [m.data for m in obs.values('flow_a')]
            assert flows and all(q > 1e-5 for q in flows), 'NaN/Inf must leave the valve as is'
            send(5.0, 20)
            q_full = obs.wait_for('flow_a', lambda m: m.data > 2e-4, what='clamped to 1')
            send(0.0, 5)
            obs.wait_for('flow_a', lambda m: m.data == 0.0, what='valve closed')
            send(-7.0, 20)
            obs.wait_for('flow_a', lambda m: m.data < -1e-4, what='clamped to -1 (retract)')
            send(0.0, 5)
            obs.wait_for('flow_a', lambda m: m.data == 0.0, what='valve closed')
            send(1.0, 5)
            # silent command topic: the watchdog centres the valve after command_timeout; the
            # applied command (valve_state) shows it, whatever the piston does meanwhile (it
            # may reach its end stop and stop the flow before the watchdog acts)
            obs.wait_for('valve_state', lambda m: m.position[0] == 1.0, what='valve open')
            obs.clear()  # one publisher, in order: from here on 1.0 until the watchdog acts
            obs.wait_for('valve_state', lambda m: m.position[0] == 0.0, timeout=START,
                         what='the watchdog closing the valve')
            status = node.stop()
            log = node.output()
        assert status == 0, log
        assert 'ignored non-finite valve command' in log
        assert log.count('out of range -1..1, clamped') == 2, log
        assert 'valve centred' in log
        assert q_full.data < 3e-4
        for topic in plant_topics():
            for m in obs.values(topic):
                values = ([*m.position, *m.velocity, *m.effort] if topic == 'joint_states'
                          else [m.fluid_pressure] if topic.startswith('pressure') else [m.data])
                assert all(math.isfinite(v) for v in values), topic


def test_parameters_preset_file_reset_and_sigterm(tmp_path):
    params_file = tmp_path / 'rig.yaml'
    params_file.write_text(textwrap.dedent("""\
        /**/plant:
          ros__parameters:
            load:
              mass: 7.5
            friction:
              coulomb: 150.0
        """))
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        for topic, msg_type in plant_topics().items():
            obs.subscribe(topic, msg_type)
        pub = obs.publisher('valve_command', Float64)
        with plant(env, '--params-file', str(params_file), '-p', 'command_timeout:=0.0') \
                as node:
            obs.wait_for_node('plant', timeout=START)
            values = obs.get_parameters('plant', ['load.mass', 'friction.coulomb',
                                                  'cylinder.stroke', 'clock_mode'])
            assert values == {'load.mass': 7.5, 'friction.coulomb': 150.0,
                              'cylinder.stroke': 0.2, 'clock_mode': 'realtime'}
            # within every descriptor range, refused by the model's cross-parameter check
            # (valve.transition_pressure 5e4 Pa must stay <= 10 % of the supply pressure)
            refused = obs.set_parameters('plant', {'supply.pressure': 3e5})[0]
            assert not refused.successful
            assert 'valve.transition_pressure' in refused.reason, refused.reason
            assert '10 % of the supply' in refused.reason, refused.reason
            assert obs.get_parameters('plant', ['supply.pressure']) == {'supply.pressure': 210e5}
            out_of_range = obs.set_parameters('plant', {'valve.transition_pressure': 5e6})[0]
            assert not out_of_range.successful
            assert 'valve.transition_pressure' in out_of_range.reason
            assert not obs.set_parameters('plant', {'load.mass': -1.0})[0].successful
            assert not obs.set_parameters('plant', {'cylinder.stroke': 0.1})[0].successful
            assert not obs.set_parameters('plant', {'load.mass': 3})[0].successful
            assert obs.get_parameters('plant', ['valve.transition_pressure']) == {
                'valve.transition_pressure': 5e4}

            obs.wait_for_matched(pub, timeout=START)
            pub.publish(Float64(data=1.0))
            obs.wait_for('joint_states', lambda m: m.position[0] >= 0.2 - 1e-9, timeout=START,
                         what='the extended end stop')
            obs.wait_for('pressure_a', lambda m: gauge_pressure(m) > 200e5, timeout=START,
                         what='p_A at the supply pressure')
            accepted = obs.set_parameters('plant', {'supply.pressure': 100e5})[0]
            assert accepted.successful, accepted.reason
            assert obs.get_parameters('plant', ['supply.pressure']) == {
                'supply.pressure': 100e5}
            obs.wait_for('pressure_a', lambda m: abs(gauge_pressure(m) - 100e5) < 1e5,
                         timeout=START, what='p_A following the new supply pressure')
            pub.publish(Float64(data=0.0))
            response = obs.call(Trigger, 'plant/reset')
            assert response.success
            obs.clear()
            obs.wait_for('joint_states', lambda m: m.position[0] == 0.0, timeout=START,
                         what='the piston back at 0 after ~/reset')
            status = node.stop(signal.SIGTERM)
            log = node.output()
        assert status == 0, log


def test_bad_parameter_file_exits_2(tmp_path):
    params_file = tmp_path / 'bad.yaml'
    params_file.write_text('/**/plant:\n  ros__parameters:\n    initial:\n'
                           '      position: 0.5\n')
    with isolated_domain() as env:
        node = plant(env, '--params-file', str(params_file))
        status = node.wait(timeout=START)
        log = node.output()
        node.stop()
    assert status == 2, log
    assert 'initial.position' in log and 'cylinder.stroke' in log


@pytest.mark.parametrize('sync_period', [0.02])
def test_simulated_clock_is_deterministic_and_fast(sync_period):
    runs = [_simulated_run(sync_period) for _ in range(2)]
    (first, speed_a), (second, speed_b) = runs
    for topic in first:
        assert len(first[topic]) == len(second[topic]) > 0, topic
        assert first[topic] == second[topic], f'{topic} differs between two runs'
    # how much faster than real time is a figure of bench/bench_plant.py, not asserted here
    print(f'simulated clock: {speed_a:.1f}x and {speed_b:.1f}x real time')


def _simulated_run(sync_period):
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    topics = dict(plant_topics())
    topics['valve_command'] = Float64
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        subs = [obs.subscribe(topic, msg_type, raw=True) for topic, msg_type in topics.items()]
        # 2x real time, not as fast as possible: this test's subscriber, in a Python executor
        # on a loaded machine, must keep up with the plant's 1000-message history (a message
        # lost in transport would end the run short of 3.5 s); the speed is bench_plant's
        with plant(env, '-p', 'clock_mode:=simulated', '-p', f'sync_period:={sync_period}',
                   '-p', 'real_time_factor:=2.0') as node:
            for sub in subs[:-1]:
                obs.wait_for_matched(sub, timeout=START)
            valve = NodeProcess('valve_command_node', ros_args=[
                '-r', f'__ns:={NS}', '-p', 'use_sim_time:=true', '-p', 'shutdown_when_done:=true',
                '-p', 'hold_time:=1.5',
                '-p', 'wait_for_subscribers:=2'], env=env)
            assert valve.wait(timeout=START) == 0, valve.output()
            valve.stop()
            published = int(re.search(r'done: (\d+) commands published', valve.output())[1])
            # the valve node exits right after its last command; it must have waited for
            # every reliable subscriber's acknowledgement, or the last commands are lost
            assert published == round(3.5 / sync_period) + 1, valve.output()
            wait_for(lambda: obs.count('valve_command') >= published, START,
                     what=f'the {published} commands the valve node published')
            n = 3500
            wait_for(lambda: obs.count('flow_b') >= n, START, what='3.5 s of simulated outputs')
            assert node.stop() == 0, node.output()
        obs.drain()
        got = {topic: [r.msg for r in obs.messages(topic)] for topic in topics}
        states = obs.messages('joint_states')
    first = deserialize_message(states[0].msg, JointState)
    last = deserialize_message(states[n - 1].msg, JointState)
    assert stamp_ns(first) == 0 and stamp_ns(last) == (n - 1) * 1_000_000
    speed = (n - 1) * 1e-3 / ((states[n - 1].source_ns - states[0].source_ns) * 1e-9)
    for topic in plant_topics():
        got[topic] = got[topic][:n]
    commands = [deserialize_message(b, Float64).data for b in got['valve_command']]
    ticks = int(round(sync_period / 1e-3))
    assert commands[:1000 // ticks] == [0.0] * (1000 // ticks)
    assert commands[1000 // ticks:2000 // ticks] == [1.0] * (1000 // ticks)
    assert set(commands[2000 // ticks:]) == {0.0}
    flows = [deserialize_message(b, Float64).data for b in got['flow_a']]
    assert flows[1001] > 1e-4 and flows[1000] == 0.0, [
        (i, flows[i]) for i in range(990, 1030) if flows[i]][:5]
    _assert_every_output_finite(got, topics)
    return got, speed


def _output_values(msg):
    """Every number a plant output carries (JointState: position, velocity, effort)."""
    if hasattr(msg, 'position'):
        return [*msg.position, *msg.velocity, *msg.effort]
    return [msg.fluid_pressure] if hasattr(msg, 'fluid_pressure') else [msg.data]


def _assert_every_output_finite(got, topics):
    """Every value of the run, through motion, end stop and peaks, is a finite number."""
    from rclpy.serialization import deserialize_message
    bad = []
    for topic in plant_topics():
        values = [v for b in got[topic] for v in _output_values(
            deserialize_message(b, topics[topic]))]
        assert len(values) >= len(got[topic]) > 0, topic
        bad += [(topic, i, v) for i, v in enumerate(values) if not math.isfinite(v)]
    assert not bad, bad[:5]


def test_the_finite_check_finds_a_nan():
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import FluidPressure, JointState
    topics = plant_topics()
    got = {topic: [serialize_message(msg_type())] for topic, msg_type in topics.items()}
    got['joint_states'] = [serialize_message(JointState(position=[0.1], velocity=[0.0],
                                                        effort=[5.0]))]
    _assert_every_output_finite(got, topics)
    got['pressure_b'].append(serialize_message(FluidPressure(fluid_pressure=math.nan)))
    with pytest.raises(AssertionError, match='pressure_b'):
        _assert_every_output_finite(got, topics)


def test_pump_preset_file_publishes_supply_pressure():
    """lab_rig: supply_pressure from the plant's first step on (the simulated clock holds time
    at 0 until every output has a subscriber: in real time the pump may have filled the supply
    before this test's subscriptions are matched)."""
    preset = Path(__file__).resolve().parents[1] / 'config' / 'lab_rig.yaml'
    topics = plant_topics(pump=True)
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        from sensor_msgs.msg import FluidPressure
        for topic, msg_type in {**topics, 'valve_state': JointState,   # every output
                                'pressure_a_sensor': FluidPressure,
                                'pressure_b_sensor': FluidPressure}.items():
            obs.subscribe(topic, msg_type)
        valve = NodeProcess('valve_command_node', env=env, ros_args=[
            '-r', f'__ns:={NS}', '-p', 'use_sim_time:=true'])
        try:
            with plant(env, '--params-file', str(preset), '-p', 'clock_mode:=simulated',
                       '-p', 'sync_min_subscribers:=1', '-p', 'real_time_factor:=1.0') as node:
                obs.wait_for_count('supply_pressure', 300, timeout=START)
                assert obs.get_parameters('plant', ['supply.mode']) == {'supply.mode': 'pump'}
                status = node.stop()
        finally:
            valve.stop()
        assert status == 0, node.output()
        obs.drain()
        supply = obs.values('supply_pressure')
        states = {stamp_ns(m) for m in obs.values('joint_states')}
    assert {stamp_ns(m) for m in supply} <= states | {stamp_ns(supply[-1])}
    p = [gauge_pressure(m) for m in supply]
    assert all(math.isfinite(v) for v in p)
    assert p[0] < 1e5 and max(p) > 150e5  # the pump fills the supply volume up to the relief
    assert {m.header.frame_id for m in supply} == {'supply'}


@pytest.mark.parametrize('frame_id, joint_name, pump', [
    ('cylinder', 'piston', False), ('', 'p', True), ('bâti_1', 'piston_rod_2', True)])
def test_output_frames_match_the_middleware_serialization(frame_id, joint_name, pump):
    from rclpy.serialization import serialize_message

    from hydraulic_axis.nodes.plant import OutputFrames

    located = {'pressure_a': 'port_a', 'pressure_b': 'transducer_b_long_name',
               'supply_pressure': 's'}
    frames = OutputFrames(frame_id, joint_name, pump, located, 101325.0)
    frames.set_joint(12, 345_000_000, 0.1, -0.2, 3000.5)
    frames.set_pressure('pressure_b', 12, 345_000_000, 6.5e5)
    frames.set_flow(frames.q_b, 1.25e-4)
    frames.set_clock(7, 8)
    got = frames.messages()
    assert ('supply_pressure' in got) == pump
    js = got['joint_states']
    assert (js.header.stamp.sec, js.header.stamp.nanosec) == (12, 345_000_000)
    assert js.header.frame_id == frame_id and list(js.name) == [joint_name]
    assert (list(js.position), list(js.velocity), list(js.effort)) == ([0.1], [-0.2], [3000.5])
    assert got['pressure_b'].fluid_pressure == 6.5e5 and got['pressure_b'].variance == 0.0
    assert got['pressure_b'].header.frame_id == 'transducer_b_long_name'
    assert got['pressure_a'].header.frame_id == 'port_a'
    assert got['pressure_a'].fluid_pressure == 101325.0 and got['flow_a'].data == 0.0
    if pump:
        assert got['supply_pressure'].header.frame_id == 's'
    assert got['flow_b'].data == 1.25e-4
    assert (got['/clock'].clock.sec, got['/clock'].clock.nanosec) == (7, 8)
    # same length as rmw's own serialization, so the layout (alignment) is the same
    assert len(frames.joint) == len(serialize_message(js))
    assert len(frames.p_b) == len(serialize_message(got['pressure_b']))
    # zero padding: two builds give identical bytes (simulated-mode determinism)
    again = OutputFrames(frame_id, joint_name, pump, located, 101325.0)
    again.set_joint(12, 345_000_000, 0.1, -0.2, 3000.5)
    assert bytes(again.joint) == bytes(frames.joint)
    assert bytes(again.p_a) == bytes(frames.p_a)


def test_step_stats_percentiles_and_period_jitter():
    from hydraulic_axis.nodes.plant import HIST_US, StepStats

    stats = StepStats()
    start = 5_000_000_000
    for k in range(1000):
        late = 250_000 if k % 100 == 0 else 3_000 if k % 10 == 0 else 0
        stats.add(late, start + k * 1_000_000 + late)
    stats.add(2_000_000, start + 1000 * 1_000_000 + 2_000_000)
    stats.add(10 ** 12, start + 10 ** 13)
    s = stats.summary()
    assert s['steps'] == 1002 and s['overruns'] == 2
    assert s['lateness_p50_us'] == 0.0 and s['lateness_p99_us'] == 250.0
    assert s['lateness_max_us'] == 1e9
    assert s['period_jitter_p50_us'] == 0.0
    assert s['period_jitter_max_us'] > HIST_US
    assert stats.hist[HIST_US] == 1 and stats.period_hist[HIST_US] == 1
    assert StepStats().summary()['lateness_p99_us'] == 0.0


def test_frame_id_change_applies_to_every_stamped_output():
    """joint_states has frame_id, each pressure the frame of its sensor location."""
    new_frames = {'joint_states': 'a_much_longer_frame_name', 'pressure_b': 'transducer_b_2',
                  'pressure_a': 'port_a'}
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        topics = plant_topics()
        for topic, msg_type in topics.items():
            obs.subscribe(topic, msg_type)
        with plant(env, '-p', 'frame_id:=rig_a') as node:
            obs.wait_for_count('pressure_b', 200, timeout=START)
            assert obs.values('joint_states')[-1].header.frame_id == 'rig_a'
            assert obs.values('pressure_a')[-1].header.frame_id == 'port_a'
            assert obs.values('pressure_b')[-1].header.frame_id == 'port_b'
            assert obs.get_parameters('plant', ['supply_pressure_frame_id']) == {
                'supply_pressure_frame_id': 'supply'}
            for name, value in (('frame_id', new_frames['joint_states']),
                                ('pressure_b_frame_id', new_frames['pressure_b'])):
                result = obs.set_parameters('plant', {name: value})[0]
                assert result.successful, result.reason
            for topic in ('joint_states', 'pressure_b'):
                obs.wait_for(topic, lambda m, t=topic: m.header.frame_id == new_frames[t],
                             what=f'the new frame of {topic}')
            obs.wait_for_count('pressure_b', 1500, timeout=START)
            status = node.stop()
        assert status == 0, node.output()
        obs.drain()
        old_frames = {'joint_states': 'rig_a', 'pressure_b': 'port_b', 'pressure_a': 'port_a'}
        for topic in STAMPED:
            msgs = obs.values(topic)
            frames = [m.header.frame_id for m in msgs]
            change = frames.index(new_frames[topic])
            assert set(frames[:change]) <= {old_frames[topic]}, topic
            assert set(frames[change:]) == {new_frames[topic]}, topic
            assert_on_step_grid([stamp_ns(m) for m in msgs], topic)
        assert [m.name for m in obs.values('joint_states')][-1] == ['piston']


@pytest.mark.parametrize('atmospheric', [None, 95000.0])
def test_pressures_are_absolute_pascals_at_their_sensor_frames(atmospheric):
    """FluidPressure.fluid_pressure = the model's gauge pressure + atmospheric_pressure."""
    from hydraulic_axis.model import load_preset, Plant
    from hydraulic_axis.ros.conventions import ATMOSPHERIC_PRESSURE

    rest = Plant(load_preset('paper_simulation')).step(0.0)  # the closed valve holds this state
    atm = ATMOSPHERIC_PRESSURE if atmospheric is None else atmospheric
    args = [] if atmospheric is None else ['-p', f'atmospheric_pressure:={atmospheric}']
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        for topic, msg_type in plant_topics().items():
            obs.subscribe(topic, msg_type)
        with plant(env, *args) as node:
            obs.wait_for_count('pressure_b', 100, timeout=START)
            assert obs.get_parameters('plant', ['atmospheric_pressure']) == {
                'atmospheric_pressure': atm}
            refused = obs.set_parameters('plant', {'atmospheric_pressure': 1e5})[0]
            assert not refused.successful  # read-only: a bag's pressures share one reference
            status = node.stop()
        assert status == 0, node.output()
        obs.drain()
        for topic, gauge, frame in (('pressure_a', rest.p_a, 'port_a'),
                                    ('pressure_b', rest.p_b, 'port_b')):
            msgs = obs.values(topic)
            assert {m.header.frame_id for m in msgs} == {frame}
            assert all(m.fluid_pressure == pytest.approx(gauge + atm, abs=1e-6) for m in msgs)
            assert all(gauge_pressure(m, atm) == pytest.approx(gauge, abs=1e-6) for m in msgs)
            assert min(m.fluid_pressure for m in msgs) > 0.0  # absolute: never below vacuum


def test_outputs_without_subscribers_are_not_sent_and_a_late_subscriber_gets_every_step():
    """Lazy publishing: the writer's sequence numbers stand still while nobody subscribes; a
    subscriber that appears gets every step from its first message on."""
    import rclpy
    from rclpy.qos import QoSProfile

    with isolated_domain() as env:
        proc = plant(env)
        ctx = rclpy.Context()
        rclpy.init(context=ctx)
        try:
            wait_for(lambda: 'plant ready' in proc.output(), START, what='the plant')
            time.sleep(1.5)   # > 1000 steps published to nobody
            node = rclpy.create_node('late', namespace=NS, context=ctx)
            sub = node.create_subscription(JointState, 'joint_states', lambda msg: None,
                                           QoSProfile(depth=5000), raw=True)
            taken = []
            deadline = time.monotonic() + START
            while len(taken) < 300 and time.monotonic() < deadline:
                with sub.handle:
                    got = sub.handle.take_message(JointState, True)
                if got is None:
                    time.sleep(0.01)
                    continue
                taken.append(got)
            node.destroy_node()
            # the plant says when an output gains and loses its subscriber (not at its start)
            wait_for(lambda: 'no subscriber on joint_states at' in proc.output(), START,
                     what='the plant logging that joint_states lost its subscriber')
        finally:
            rclpy.try_shutdown(context=ctx)
            assert proc.stop() == 0, proc.output()
    log = proc.output()
    assert 'no subscriber on' not in log.split('plant ready')[0], log
    assert re.search(r'joint_states subscribed at \d+\.\d{3} s: published from this step',
                     log), log
    assert len(taken) == 300
    from rclpy.serialization import deserialize_message
    stamps = [stamp_ns(deserialize_message(data, JointState)) for data, _ in taken]
    seqs = [info['publication_sequence_number'] for _, info in taken]
    assert all(b - a == 1_000_000 for a, b in zip(stamps, stamps[1:]))
    assert all(b - a == 1 for a, b in zip(seqs, seqs[1:]))
    # 1500 steps ran before this subscriber appeared; the writer had sent only the first
    # step's messages and, once it saw the subscriber, those the subscriber missed while its
    # side of the match completed (tens of ms), far fewer than 1500
    assert seqs[0] < 500, seqs[0]


@pytest.mark.parametrize('clock_mode', ['simulated', 'realtime'])
def test_stop_after_publishes_up_to_its_step_and_exits_0(tmp_path, clock_mode):
    """stop_after 0.25 s: steps 0 ... 250 ms are published (251), then the process exits 0;
    under the simulated clock no /clock announces a time past 0.25 s (its answers would come or
    not as the shutdown raced them)."""
    import json
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock

    stats_file = tmp_path / 'stats.json'
    simulated = clock_mode == 'simulated'
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        subs = [obs.subscribe(topic, msg_type, raw=True)   # every output (sync_min_subscribers)
                for topic, msg_type in {**plant_topics(), 'valve_state': JointState}.items()]
        obs.subscribe('/clock', Clock)
        args = ['-p', f'clock_mode:={clock_mode}', '-p', 'stop_after:=0.25',
                '-p', f'stats_file:={stats_file}']
        valve = None
        if simulated:   # time held at 0 until the observer is matched: it gets every step
            args += ['-p', 'sync_min_subscribers:=1']
            valve = NodeProcess('valve_command_node', env=env, ros_args=[
                '-r', f'__ns:={NS}', '-p', 'use_sim_time:=true'])
        node = plant(env, *args, log_dir=tmp_path)
        try:
            if simulated:
                for sub in subs:
                    obs.wait_for_matched(sub, timeout=START)
            assert node.wait(timeout=2 * START) == 0, node.output()
            assert 'stop_after: the step at 0.25 s is published' in node.output()
            if valve is not None:   # still answering /clock: it is stopped, not ended
                assert valve.alive()
                assert valve.stop() == 0, valve.output()
        finally:
            for process in (node, valve):
                if process is not None and process.returncode is None:
                    process.stop()
        obs.drain()
        stamps = [stamp_ns(deserialize_message(r.msg, JointState))
                  for r in obs.messages('joint_states')]
        clocks = [time_ns(m.clock) for m in obs.values('/clock')]
    assert json.loads(stats_file.read_text())['steps'] == 251
    if simulated:
        assert stamps == [k * 1_000_000 for k in range(251)]
        # sync points every 20 ms (sync_period): the last announced is 0.24 s, not 0.26 s
        assert clocks and max(clocks) == clocks[-1] == 240_000_000, clocks
    else:   # real time: the steps may be over before the observer is matched
        assert all(b - a == 1_000_000 for a, b in zip(stamps, stamps[1:]))
