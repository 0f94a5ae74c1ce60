# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""hydraulic-axis replay: a bag published again over DDS into real subscribers."""

import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from hydraulic_axis.bag import BagWriter, open_bag, qos_profiles_to_yaml
from hydraulic_axis.testing import isolated_domain, NodeProcess, wait_for
from hydraulic_axis.testing import traffic as load_publisher

NS = '/replay_test'  # not the package's: stray nodes in a reused domain cannot mix in

TOPICS = [(f'{NS}/{name}', type_name) for name, type_name in load_publisher.PLANT_TOPICS[:3]]
TOPICS.append((f'{NS}/{load_publisher.PLANT_TOPICS[4][0]}', 'std_msgs/msg/Float64'))
STEPS = 1200
T0 = 1_700_000_000_000_000_000


def log_time(i):
    """Bag time of step i [ns]: 1 kHz with a 60 ms pause after step 600."""
    return T0 + i * 1_000_000 + (60_000_000 if i > 600 else 0)


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message

    path = tmp_path_factory.mktemp('replay') / 'source'
    reliable = qos_profiles_to_yaml([QoSProfile(depth=10)])
    best_effort = qos_profiles_to_yaml([QoSProfile(
        depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)])
    with BagWriter(path, chunk_interval=0.2) as writer:
        for k, (topic, type_name) in enumerate(TOPICS):
            writer.add_topic(topic, type_name, best_effort if k == 3 else reliable)
        for i in range(STEPS):
            for k, (topic, type_name) in enumerate(TOPICS):
                data = serialize_message(load_publisher.make_message(type_name, k, i))
                t = log_time(i) + k * 20_000
                writer.write(topic, data, t, t - 5_000)
    return path


def replay(env, bag_path, *args, sigint_ignored=False):
    """``hydraulic-axis replay``; ``sigint_ignored``: started as a background job of a
    non-interactive shell is (SIGINT inherited ignored)."""
    def ignore_sigint():
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    return subprocess.Popen([sys.executable, '-m', 'hydraulic_axis.commands', 'replay',
                             str(bag_path), *map(str, args)], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=ignore_sigint if sigint_ignored else None)


class Listener:
    """Raw subscriptions in this process; keeps (topic, data, received_timestamp)."""

    def __init__(self, topics, clock=False):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node('listener', context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.received = []
        self.clock = []
        qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.BEST_EFFORT)
        reliable = QoSProfile(depth=5000)
        for topic, type_name in topics:
            msg_class = getattr(__import__(type_name.split('/')[0] + '.msg',
                                           fromlist=['msg']), type_name.split('/')[2])
            self.node.create_subscription(
                msg_class, topic,
                lambda data, info, topic=topic: self.received.append(
                    (topic, data, info['received_timestamp'])),
                qos if topic == TOPICS[3][0] else reliable, raw=True)
        if clock:
            from rosgraph_msgs.msg import Clock
            self.node.create_subscription(
                Clock, '/clock', lambda m: self.clock.append(
                    m.clock.sec * 10**9 + m.clock.nanosec), qos)

    def spin_for(self, seconds):
        """Handle every callback that comes within ``seconds`` [s]."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.005)

    def spin_while(self, proc, timeout=60):
        deadline = time.monotonic() + timeout
        while proc.poll() is None and time.monotonic() < deadline:
            self.spin_for(0.05)
        self.spin_for(0.3)
        out, err = proc.communicate(timeout=10)
        return proc.returncode, out, err

    def close(self):
        import rclpy
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def test_same_messages_same_order_recorded_timing(bag):
    source = list(open_bag(bag).messages())
    with isolated_domain() as env:
        listener = Listener(TOPICS)
        try:
            proc = replay(env, bag, '--wait-subscribers', 15)
            code, out, err = listener.spin_while(proc)
        finally:
            listener.close()
    assert code == 0, err
    assert f'replayed {len(source)} messages' in out
    got = listener.received
    for topic, _ in TOPICS:
        sent = [m.data for m in source if m.topic == topic]
        received = [d for t, d, _ in got if t == topic]
        if topic != TOPICS[3][0]:
            assert received == sent
        else:  # recorded best effort, so replayed best effort: in order, nearly all
            position = {d: i for i, d in enumerate(sent)}
            assert np.all(np.diff([position[d] for d in received]) > 0)
            assert len(received) >= 0.9 * len(sent)
    index = {(m.topic, m.data): m.log_time for m in source}
    got.sort(key=lambda r: r[2])
    bag_times = np.array([index[(t, d)] for t, d, _ in got], dtype=np.int64)
    arrival = np.array([r for _, _, r in got], dtype=np.int64)
    lag = (arrival - arrival[0]) - (bag_times - bag_times[0])
    error = np.abs(lag - np.median(lag)) * 1e-9
    print(f'replay timing error: median {np.median(error):.2e} s, '
          f'95th percentile {np.percentile(error, 95):.2e} s, max {error.max():.2e} s')
    # The timing error's figures are bench/bench_timing.py's. Asserted here only what a loaded
    # machine cannot undo: the replay is paced by the bag (its 1.26 s, the 60 ms pause
    # included, are not sent in a burst), so the messages arrive spread over most of it.
    bag_span = (bag_times.max() - bag_times.min()) * 1e-9
    arrival_span = (arrival.max() - arrival.min()) * 1e-9
    assert arrival_span >= 0.8 * bag_span, (arrival_span, bag_span)


# the arrivals' span is judged against the rate in wall time: alone on the cores (pytest.ini);
# beside the parallel suite the replay fell behind (0.96 s for 0.63 s) once
@pytest.mark.exclusive
def test_rate_topics_remap_clock_and_qos(bag):
    from rclpy.qos import ReliabilityPolicy

    joint, pressure, flow = TOPICS[0][0], TOPICS[1][0], TOPICS[3][0]
    renamed = '/elsewhere/pressure'
    with isolated_domain() as env:
        listener = Listener([(renamed, TOPICS[1][1]), TOPICS[0], TOPICS[3]], clock=True)
        try:
            proc = replay(env, bag, '--rate', 2, '--topics', pressure, flow, '--remap',
                          f'{pressure}:={renamed}', '--clock', 200, '--wait-subscribers', 15)
            wait_for(lambda: (listener.spin_for(0.02) or
                              listener.node.count_publishers(flow) > 0), 30,
                     what='the replay publishers')
            offered = {t: listener.node.get_publishers_info_by_topic(t)[0].qos_profile
                       for t in (renamed, flow)}
            assert listener.node.count_publishers(joint) == 0
            code, out, err = listener.spin_while(proc)
        finally:
            listener.close()
    assert code == 0, err
    assert offered[renamed].reliability == ReliabilityPolicy.RELIABLE
    assert offered[flow].reliability == ReliabilityPolicy.BEST_EFFORT
    got = listener.received
    assert {t for t, _, _ in got} == {renamed, flow}
    assert sum(t == renamed for t, _, _ in got) == STEPS
    arrivals = [r for t, _, r in got if t == renamed]
    span = (log_time(STEPS - 1) - log_time(0)) * 1e-9
    assert (max(arrivals) - min(arrivals)) * 1e-9 == pytest.approx(span / 2, rel=0.2)
    clock = np.array(listener.clock)
    assert len(clock) > 0.5 * 200 * span / 2
    assert np.all(np.diff(clock) >= 0)
    assert clock[0] >= T0 and clock[-1] <= log_time(STEPS - 1) + 50_000_000


def test_start_offset_skips_the_beginning(bag):
    with isolated_domain() as env:
        listener = Listener(TOPICS[:1])
        try:
            proc = replay(env, bag, '--start-offset', 0.7, '--rate', 2, '--topics',
                          TOPICS[0][0], '--wait-subscribers', 15)
            code, out, err = listener.spin_while(proc)
        finally:
            listener.close()
    assert code == 0, err
    first = min(i for i in range(STEPS) if log_time(i) - T0 >= 700_000_000)
    source = [m.data for m in open_bag(bag).messages([TOPICS[0][0]])]
    assert [d for _, d, _ in listener.received] == source[first:]


def test_ctrl_c_stops_a_looping_replay_with_status_0(bag):
    """Also when SIGINT was inherited ignored (the replay installs its own handler)."""
    with isolated_domain() as env:
        listener = Listener(TOPICS[:1])
        try:
            proc = replay(env, bag, '--loop', '--rate', 4, '--topics', TOPICS[0][0],
                          '--wait-subscribers', 15, sigint_ignored=True)
            wait_for(lambda: (listener.spin_for(0.05) or
                              len(listener.received) > STEPS * 1.5), 60,
                     what='the second pass of the loop')
            proc.send_signal(signal.SIGINT)
            code, out, err = listener.spin_while(proc, timeout=15)
        finally:
            listener.close()
    assert code == 0, err
    assert 'stopped' in out
    assert 'Traceback' not in err


@pytest.mark.parametrize('signum, ignored', [(signal.SIGINT, False), (signal.SIGTERM, False),
                                             (signal.SIGINT, True)])
def test_interrupted_while_waiting_for_subscribers_status_0(bag, signum, ignored):
    with isolated_domain() as env:
        proc = replay(env, bag, '--wait-subscribers', 60, sigint_ignored=ignored)
        lines = []
        for line in proc.stdout:
            lines.append(line)
            if 'waiting up to 60 s' in line:
                break
        proc.send_signal(signum)
        out, err = proc.communicate(timeout=15)
    assert proc.returncode == 0, err
    assert 'replay stopped (interrupted)' in out, ''.join(lines) + out
    assert 'Traceback' not in err


# every message's log time is judged against the replay's /clock: alone on the cores
# (pytest.ini); beside the parallel suite the recorder once logged its first messages before
# the first /clock reached it
@pytest.mark.exclusive
@pytest.mark.parametrize('rate', [1, 3])
def test_replay_into_a_sim_time_recorder_follows_the_bag_clock(bag, tmp_path, rate):
    """Log times in sim time equal the source's, also when sim time runs 3x faster."""
    out_bag = tmp_path / 'again'
    with isolated_domain() as env:
        with NodeProcess('recorder_node', env=env, log_dir=tmp_path, ros_args=[
                '-r', f'__ns:={NS}', '-p', f'output:={out_bag}', '-p', 'use_sim_time:=true',
                '-p', f'topics:=[{TOPICS[0][0]}]']) as rec:
            wait_for(lambda: 'recording into' in rec.log_path.read_text(), 20,
                     what='the recorder')
            proc = replay(env, bag, '--clock', 500, '--topics', TOPICS[0][0],
                          '--wait-subscribers', 15, '--rate', rate)
            out, err = proc.communicate(timeout=60)
            assert proc.returncode == 0, err
            time.sleep(0.5)
            assert rec.stop() == 0, rec.output()
    source = list(open_bag(bag).messages([TOPICS[0][0]]))
    again = list(open_bag(out_bag).messages())
    assert [m.data for m in again] == [m.data for m in source]
    shift = np.array([a.log_time - s.log_time for a, s in zip(again, source)]) * 1e-9
    print(f'rate {rate}: |log time - source log time| median {np.median(np.abs(shift)):.2e} s, '
          f'95th percentile {np.percentile(np.abs(shift), 95):.2e} s')
    # the shift's figures are bench/bench_timing.py's; that the recorder's clock is the bag's
    # (T0 is in 2023, the wall clock years away) shows in every message, loaded or not
    assert np.all(np.abs(shift) < 1.0), (shift.min(), shift.max())
    assert np.all(np.diff([a.log_time for a in again]) >= 0)


def test_publisher_qos_and_remap_parsing():
    from rclpy.qos import DurabilityPolicy as D, QoSProfile, ReliabilityPolicy as R

    from hydraulic_axis.ros.player import parse_remaps, publisher_qos
    from hydraulic_axis.errors import UserError

    q = publisher_qos([QoSProfile(depth=1, durability=D.TRANSIENT_LOCAL)])
    assert (q.reliability, q.durability, q.depth) == (R.RELIABLE, D.TRANSIENT_LOCAL, 1)
    q = publisher_qos([QoSProfile(depth=1, reliability=R.BEST_EFFORT)])
    assert (q.reliability, q.durability, q.depth) == (R.BEST_EFFORT, D.VOLATILE, 1000)
    q = publisher_qos([])
    assert q.reliability == R.RELIABLE
    assert parse_remaps(['/a:=/b', 'c:=d']) == {'/a': '/b', 'c': 'd'}
    with pytest.raises(UserError, match='OLD:=NEW'):
        parse_remaps(['/a=/b'])


@pytest.mark.parametrize('argv, bag, clock', [
    (['replay', '--clock', 'run/bag'], 'run/bag', 40.0),
    (['replay', 'run/bag', '--clock'], 'run/bag', 40.0),
    (['replay', '--clock', '250', 'run/bag'], 'run/bag', 250.0),
    (['replay', '--clock', '--loop', '7'], '7', 40.0),
    (['replay', 'run/bag'], 'run/bag', None),
])
def test_clock_with_or_without_a_rate_anywhere(argv, bag, clock):
    from hydraulic_axis.commands.dispatch import parse_args

    args = parse_args(argv)
    assert (args.bag, args.clock) == (bag, clock)


@pytest.mark.parametrize('make, message', [
    (lambda d: d / 'missing', 'missing'),
    (lambda d: (d / 'notes.mcap').write_text('hello') and d / 'notes.mcap', 'notes.mcap'),
])
def test_bad_input_is_one_line_and_status_2(tmp_path, make, message):
    path = make(tmp_path)
    proc = subprocess.run([sys.executable, '-m', 'hydraulic_axis.commands', 'replay', str(path)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and 'error' in lines[0]


@pytest.mark.parametrize('args, message', [
    (['--remap', 'nonsense'], 'OLD:=NEW'),
    (['--topics', '/not/there'], '/not/there'),
    (['--rate', '0'], '--rate'),
    (['--start-offset', '100'], '--start-offset'),
])
def test_bad_options_are_one_line_and_status_2(bag, args, message):
    with isolated_domain() as env:
        proc = subprocess.run([sys.executable, '-m', 'hydraulic_axis.commands', 'replay', str(bag),
                               '--wait-subscribers', '0', *args],
                              env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0]
