# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""recorder_node against real publishers over DDS, bags written to disk and read back with mcap."""

import json
from pathlib import Path
import resource
import signal
import subprocess
import sys
import time

from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Message
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
import pytest
import yaml

from hydraulic_axis.bag import message_definition, open_bag, qos_profiles_from_yaml
from hydraulic_axis.bag.losses import header_stamp, LOST_KEY
from hydraulic_axis.testing import executable, isolated_domain, NodeProcess, wait_for
from hydraulic_axis.testing import traffic as load_publisher

ROOT = Path(__file__).resolve().parents[1]
LOAD_PUBLISHER = ['-m', 'hydraulic_axis.testing.traffic']   # the deterministic load publisher
# Not the package's namespace: a stray node of another test in a reused domain cannot mix in.
NS = '/recorder_test'

_started = []


@pytest.fixture(autouse=True)
def _no_orphans():
    """Kill whatever a failed test left running (domain IDs are reused by later tests)."""
    yield
    while _started:
        proc = _started.pop()
        process = getattr(proc, 'process', proc)
        if process.poll() is None:
            process.kill()
            process.wait()


class start_publisher(subprocess.Popen):
    """The load publisher in its own process (stdout: one JSON line with the counts)."""

    def __init__(self, env, *args):
        super().__init__([sys.executable, *LOAD_PUBLISHER, '--namespace', NS,
                          *map(str, args)], env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        _started.append(self)

    def __exit__(self, *exc):
        if self.poll() is None:
            self.kill()
        return super().__exit__(*exc)


def finish_publisher(proc, timeout=60):
    with proc:
        out, err = proc.communicate(timeout=timeout)
    assert proc.returncode == 0, err
    return json.loads(out.strip().splitlines()[-1])['published']


def recorder(env, bag, *params, name='recorder', log_dir=None):
    ros_args = ['-r', f'__ns:={NS}', '-p', f'output:={bag}']
    if name != 'recorder':
        ros_args += ['-r', f'__node:={name}']
    for p in params:
        ros_args += ['-p', p]
    log_dir = log_dir or bag.parent / f'{bag.name}_log'
    log_dir.mkdir(exist_ok=True)
    proc = NodeProcess('recorder_node', ros_args=ros_args, env=env, log_dir=log_dir)
    _started.append(proc)
    return proc


def log_text(proc):
    """A NodeProcess's log so far (also after it has been stopped)."""
    return proc.log_path.read_text(errors='replace')


def wait_started(rec, timeout=20):
    wait_for(lambda: 'recording into' in log_text(rec) or not rec.alive(), timeout,
             what='the recorder to start')
    assert rec.alive(), log_text(rec)


def read_messages(path):
    """(topic, log_time, publish_time, decoded message) of one complete .mcap, in file order."""
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(c.topic, m.log_time, m.publish_time, d)
                for _, c, m, d in reader.iter_decoded_messages(log_time_order=False)]


def as_fields(type_name, msg):
    if type_name == 'std_msgs/msg/Float64':
        return {'data': msg.data}
    stamp = {'sec': msg.header.stamp.sec, 'nanosec': msg.header.stamp.nanosec}
    if type_name == 'sensor_msgs/msg/FluidPressure':
        return {'stamp': stamp, 'frame_id': msg.header.frame_id,
                'fluid_pressure': msg.fluid_pressure, 'variance': msg.variance}
    return {'stamp': stamp, 'frame_id': msg.header.frame_id, 'name': list(msg.name),
            'position': list(msg.position), 'velocity': list(msg.velocity),
            'effort': list(msg.effort)}


def check_fields(messages, profile='plant', topics=1):
    """Every message on topic k is, in order, message 0, 1, 2, ... of the load publisher."""
    names = load_publisher.topic_list(profile, topics)
    index = {f'{NS}/{n}': (k, t) for k, (n, t) in enumerate(names)}
    seen = {}
    for topic, log_time, publish_time, msg in messages:
        k, type_name = index[topic]
        i = seen.get(topic, 0)
        assert as_fields(type_name, msg) == load_publisher.expected_fields(type_name, k, i), \
            (topic, i)
        assert 0 < publish_time <= log_time
        seen[topic] = i + 1
    return seen


def check_metadata(bag, lost=0):
    """metadata.yaml lists every file and agrees with each file's summary; returns the files.

    ``lost``: the loss count the recorder must have stored (None: not checked).
    """
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    if lost is not None:
        assert meta['custom_data'][LOST_KEY] == str(lost), meta['custom_data']
    files = [f['path'] for f in meta['files']]
    assert files == meta['relative_file_paths']
    assert files == [f'{bag.name}_{i}.mcap' for i in range(len(files))]
    assert sorted(p.name for p in bag.glob('*.mcap')) == sorted(files)
    per_topic = {}
    starts = []
    for entry in meta['files']:
        with open(bag / entry['path'], 'rb') as f:
            reader = make_reader(f)
            assert reader.get_header().profile == 'ros2'
            summary = reader.get_summary()
            stats = summary.statistics
            assert stats.message_count == entry['message_count']
            if stats.message_count:
                assert stats.message_start_time == entry['starting_time'][
                    'nanoseconds_since_epoch']
                assert stats.message_end_time - stats.message_start_time == entry[
                    'duration']['nanoseconds']
                starts.append(stats.message_start_time)
            for cid, n in stats.channel_message_counts.items():
                topic = summary.channels[cid].topic
                per_topic[topic] = per_topic.get(topic, 0) + n
            for schema in summary.schemas.values():
                assert schema.encoding == 'ros2msg'
                assert schema.data.decode() == message_definition(schema.name)
            for channel in summary.channels.values():
                assert channel.message_encoding == 'cdr'
                assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
                assert qos_profiles_from_yaml(channel.metadata['offered_qos_profiles'])
    assert meta['message_count'] == sum(f['message_count'] for f in meta['files'])
    assert {t['topic_metadata']['name']: t['message_count']
            for t in meta['topics_with_message_count']} == per_topic
    assert meta['starting_time']['nanoseconds_since_epoch'] == min(starts)
    return [bag / f for f in files]


def test_subscription_qos_is_compatible_with_every_publisher():
    from rclpy.qos import DurabilityPolicy as D, QoSProfile, ReliabilityPolicy as R

    from hydraulic_axis.nodes.recorder.discovery import subscription_qos

    def offer(r, d):
        return QoSProfile(depth=10, reliability=r, durability=d)

    q = subscription_qos([offer(R.RELIABLE, D.TRANSIENT_LOCAL)] * 2, 5000)
    assert (q.reliability, q.durability, q.depth) == (R.RELIABLE, D.TRANSIENT_LOCAL, 5000)
    q = subscription_qos([offer(R.RELIABLE, D.TRANSIENT_LOCAL),
                          offer(R.BEST_EFFORT, D.VOLATILE)], 10)
    assert (q.reliability, q.durability) == (R.BEST_EFFORT, D.VOLATILE)
    q = subscription_qos([offer(R.RELIABLE, D.VOLATILE),
                          offer(R.RELIABLE, D.TRANSIENT_LOCAL)], 10)
    assert (q.reliability, q.durability) == (R.RELIABLE, D.VOLATILE)


def test_records_every_message_and_field_at_1khz(tmp_path):
    bag = tmp_path / 'plant_bag'
    with isolated_domain() as env:
        rec = recorder(env, bag)
        wait_started(rec)
        published = finish_publisher(start_publisher(env, '--count', 3000, '--rate', 1000))
        assert rec.stop() == 0, log_text(rec)
    log = log_text(rec)
    assert 'bag closed' in log and '1 file(s), 18000 messages' in log
    files = check_metadata(bag)
    assert len(files) == 1
    messages = read_messages(files[0])
    assert check_fields(messages) == published
    with open(files[0], 'rb') as f:
        summary = make_reader(f).get_summary()
    assert {s.name for s in summary.schemas.values()} == {
        'sensor_msgs/msg/JointState', 'sensor_msgs/msg/FluidPressure', 'std_msgs/msg/Float64'}
    for channel in summary.channels.values():
        (qos,) = qos_profiles_from_yaml(channel.metadata['offered_qos_profiles'])
        assert qos.reliability.name == 'RELIABLE'


def test_sigkill_loses_at_most_the_last_chunk_and_reindex_recovers(tmp_path):
    bag = tmp_path / 'killed'
    with isolated_domain() as env:
        rec = recorder(env, bag, 'chunk_interval:=0.2', 'compression:=lz4')
        wait_started(rec)
        pub = start_publisher(env, '--count', 3000, '--rate', 1000, '--linger', 0)
        mcap_path = bag / 'killed_0.mcap'
        wait_for(lambda: mcap_path.stat().st_size > 100_000, 30, what='the bag to grow')
        killed_at = time.time_ns()
        rec.stop(signal.SIGKILL)
        assert rec.returncode == -signal.SIGKILL
        with pub:  # its acknowledgement waits would outlast the killed reader's lease
            pub.kill()
    assert not (bag / 'metadata.yaml').exists()
    recovered = []
    with open(mcap_path, 'rb') as f:
        try:
            for record in StreamReader(f, skip_magic=False).records:
                if isinstance(record, Message):
                    recovered.append(record)
        except EndOfFile:
            pass
    assert recovered
    assert killed_at - max(m.log_time for m in recovered) < 1.0e9

    info = subprocess.run([sys.executable, '-m', 'hydraulic_axis.commands', 'info', str(bag)],
                          capture_output=True, text=True, timeout=60)
    assert info.returncode == 0, info.stderr
    assert str(len(recovered)) in info.stdout
    assert 'unfinished' in info.stdout.lower() or 'truncated' in info.stdout.lower()

    fixed = tmp_path / 'recovered'
    reindex = subprocess.run([sys.executable, '-m', 'hydraulic_axis.commands', 'reindex', str(bag),
                              '--out', str(fixed)], capture_output=True, text=True, timeout=60)
    assert reindex.returncode == 0, reindex.stderr
    files = check_metadata(fixed, lost=None)   # no account: the recorder was killed
    messages = [m for f in files for m in read_messages(f)]
    assert len(messages) == len(recovered)
    counts = check_fields(messages)
    assert len(counts) == 6


def test_split_by_size_and_by_duration(tmp_path):
    by_size, by_time = tmp_path / 'by_size', tmp_path / 'by_time'
    with isolated_domain() as env:
        rec_size = recorder(env, by_size, 'max_bag_size:=120000', 'compression:=none')
        rec_time = recorder(env, by_time, 'max_bag_duration:=1.0', 'compression:=lz4',
                            name='recorder_time')
        wait_started(rec_size)
        wait_started(rec_time)
        published = finish_publisher(start_publisher(env, '--count', 3500, '--rate', 1000,
                                                     '--subscribers', 2))
        assert rec_size.stop() == 0, log_text(rec_size)
        assert rec_time.stop() == 0, log_text(rec_time)
    for bag in (by_size, by_time):
        files = check_metadata(bag)
        assert len(files) >= 3, bag
        messages = [m for f in files for m in read_messages(f)]
        assert check_fields(messages) == published
    for f in check_metadata(by_size)[:-1]:
        assert f.stat().st_size < 120000 * 2
    for f in check_metadata(by_time):
        times = [m[1] for m in read_messages(f)]
        assert max(times) - min(times) < 1.0e9


def test_topic_list_exclude_regex_and_sigterm(tmp_path):
    excluding, listing = tmp_path / 'excluding', tmp_path / 'listing'
    with isolated_domain() as env:
        rec_a = recorder(env, excluding, 'exclude:=pressure_[ab]$')
        rec_b = recorder(env, listing, f'topics:=[pressure_a, {NS}/pressure_b]',
                         name='recorder_b')
        wait_started(rec_a)
        wait_started(rec_b)
        published = finish_publisher(start_publisher(env, '--count', 1500, '--rate', 1000))
        assert rec_a.stop(signal.SIGTERM) == 0, log_text(rec_a)
        assert rec_b.stop(signal.SIGINT) == 0, log_text(rec_b)
    got = {}
    for bag in (excluding, listing):
        messages = [m for f in check_metadata(bag) for m in read_messages(f)]
        got[bag.name] = check_fields(messages)
    assert set(got['excluding']) == {f'{NS}/{t}' for t in (
        'joint_states', 'supply_pressure', 'flow_a', 'flow_b')}
    assert set(got['listing']) == {f'{NS}/pressure_a', f'{NS}/pressure_b'}
    assert {**got['excluding'], **got['listing']} == published


def test_topic_seen_before_its_publisher_and_a_best_effort_publisher(tmp_path):
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64

    bag = tmp_path / 'early'
    with isolated_domain() as env:
        ctx = rclpy.Context()
        rclpy.init(context=ctx)
        node = rclpy.create_node('other', namespace=NS, context=ctx)
        try:
            node.create_subscription(Float64, 'early_topic', lambda m: None, 10)
            rec = recorder(env, bag)
            wait_started(rec)

            def recorder_qos(topic):
                infos = [i for i in node.get_subscriptions_info_by_topic(f'{NS}/{topic}')
                         if i.node_name == 'recorder']
                return infos[0].qos_profile if infos else None

            wait_for(lambda: recorder_qos('early_topic') is not None, 20,
                     what='the recorder to subscribe to a topic without publishers')
            latched = node.create_publisher(Float64, 'early_topic', QoSProfile(
                depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL))
            lossy = node.create_publisher(Float64, 'flow_be', QoSProfile(
                depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
            wait_for(lambda: recorder_qos('flow_be') is not None
                     and latched.get_subscription_count() == 2, 20,
                     what='the recorder to subscribe to the new publishers')
            assert recorder_qos('flow_be').reliability == ReliabilityPolicy.BEST_EFFORT
            assert recorder_qos('early_topic').reliability == ReliabilityPolicy.RELIABLE
            for i in range(200):
                latched.publish(Float64(data=float(i)))
                lossy.publish(Float64(data=-float(i)))
                time.sleep(0.001)
            time.sleep(0.5)
            assert rec.stop() == 0, log_text(rec)
        finally:
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)
    (f,) = check_metadata(bag)
    messages = read_messages(f)
    assert [m[3].data for m in messages if m[0] == f'{NS}/early_topic'] == [
        float(i) for i in range(200)]
    lossy_data = [m[3].data for m in messages if m[0] == f'{NS}/flow_be']
    assert len(lossy_data) > 150 and lossy_data == sorted(lossy_data, reverse=True)
    with open(f, 'rb') as stream:
        channels = make_reader(stream).get_summary().channels.values()
    offered = {c.topic: qos_profiles_from_yaml(c.metadata['offered_qos_profiles'])
               for c in channels}
    assert offered[f'{NS}/early_topic'][0].durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert offered[f'{NS}/flow_be'][0].reliability == ReliabilityPolicy.BEST_EFFORT


def test_services_split_pause_and_stop(tmp_path):
    import rclpy
    import rclpy.executors
    from std_srvs.srv import Trigger

    bag = tmp_path / 'serviced'
    with isolated_domain() as env:
        rec = recorder(env, bag)
        wait_started(rec)
        ctx = rclpy.Context()
        rclpy.init(context=ctx)
        node = rclpy.create_node('caller', context=ctx)
        executor = rclpy.executors.SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        try:
            def call(name):
                client = node.create_client(Trigger, f'{NS}/recorder/{name}')
                assert client.wait_for_service(timeout_sec=10.0)
                future = client.call_async(Trigger.Request())
                executor.spin_until_future_complete(future, timeout_sec=10.0)
                assert future.result().success, name
                return future.result().message

            pub = start_publisher(env, '--count', 2000, '--rate', 1000, '--linger', 0.5)
            time.sleep(1.0)
            assert 'serviced_1.mcap' in call('split')
            finish_publisher(pub)
            call('pause')
            finish_publisher(start_publisher(env, '--count', 300, '--rate', 1000))
            call('resume')
            published = finish_publisher(start_publisher(env, '--count', 500, '--rate', 1000))
            call('stop')
            assert rec.wait(timeout=10) == 0, log_text(rec)
        finally:
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)
    files = check_metadata(bag)
    assert len(files) == 2
    messages = [m for f in files for m in read_messages(f)]
    assert len(messages) == 6 * (2000 + 500)
    assert set(check_fields(messages[:6 * 2000]).values()) == {2000}
    assert check_fields(messages[6 * 2000:]) == published


def test_existing_output_is_refused_and_left_alone(tmp_path):
    bag = tmp_path / 'existing'
    bag.mkdir()
    (bag / 'metadata.yaml').write_text('precious\n')
    (bag / 'existing_0.mcap').write_bytes(b'not touched')
    not_a_dir = tmp_path / 'plain_file'
    not_a_dir.write_text('keep me\n')
    with isolated_domain() as env:
        for target in (bag, not_a_dir):
            rec = recorder(env, target)
            assert rec.wait(timeout=30) == 2, log_text(rec)
            assert 'refusing to overwrite' in log_text(rec)
        rec = recorder(env, not_a_dir / 'bag', log_dir=tmp_path / 'log')
        assert rec.wait(timeout=30) == 2, log_text(rec)
        errors = [line for line in log_text(rec).splitlines() if 'ERROR' in line]
        assert len(errors) == 1 and 'cannot create bag directory' in errors[0]
    assert (bag / 'metadata.yaml').read_text() == 'precious\n'
    assert (bag / 'existing_0.mcap').read_bytes() == b'not touched'
    assert not_a_dir.read_text() == 'keep me\n'


def test_full_disk_stops_the_recorder_not_the_publisher(tmp_path):
    bag = tmp_path / 'full'
    limit = 60_000
    with isolated_domain() as env:
        saved_limit = resource.getrlimit(resource.RLIMIT_FSIZE)
        saved_handler = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, saved_limit[1]))
        try:
            rec = recorder(env, bag, 'compression:=none', 'chunk_interval:=0.1')
        finally:
            resource.setrlimit(resource.RLIMIT_FSIZE, saved_limit)
            signal.signal(signal.SIGXFSZ, saved_handler)
        wait_started(rec)
        pub = start_publisher(env, '--count', 3000, '--rate', 1000)
        assert rec.wait(timeout=30) == 1, log_text(rec)
        assert pub.poll() is None
        finish_publisher(pub)
    last = [line for line in log_text(rec).splitlines() if 'ERROR' in line]
    assert last and 'recording stopped' in last[0] and 'File too large' in last[0]
    assert (bag / 'full_0.mcap').stat().st_size <= limit


@pytest.mark.skipif(not (ROOT / 'hydraulic_axis' / 'plant_node').exists(),
                    reason='plant_node not in the tree yet')
def test_records_the_plant(tmp_path):
    bag = tmp_path / 'plant'
    with isolated_domain() as env:
        rec = recorder(env, bag)
        wait_started(rec)
        with NodeProcess('plant_node', ros_args=['-r', f'__ns:={NS}'], env=env,
                         log_dir=tmp_path) as plant:
            _started.append(plant)
            wait_for(lambda: f'recording {NS}/joint_states' in log_text(rec), 30,
                     what='the recorder to subscribe to the plant')
            time.sleep(3.0)
            assert plant.alive(), log_text(plant)
        assert rec.stop() == 0, log_text(rec)
    files = check_metadata(bag)
    messages = [m for f in files for m in read_messages(f)]
    topics = {m[0] for m in messages}
    assert f'{NS}/joint_states' in topics and f'{NS}/pressure_a' in topics
    stamps = [m[3].header.stamp.sec * 10**9 + m[3].header.stamp.nanosec
              for m in messages if m[0] == f'{NS}/joint_states']
    steps = {b - a for a, b in zip(stamps, stamps[1:])}
    assert steps == {1_000_000}


def test_skipped_steps_are_counted_as_grid_gaps(tmp_path):
    bag = tmp_path / 'skips'
    with isolated_domain() as env:
        rec = recorder(env, bag)
        wait_started(rec)
        published = finish_publisher(start_publisher(env, '--count', 1000, '--rate', 1000,
                                                     '--skip', '100-104,500'))
        assert rec.stop() == 0, log_text(rec)
    assert set(published.values()) == {994}
    check_metadata(bag, lost=4 * 6)
    account = open_bag(bag).losses()
    assert account.source == 'recorder' and account.grid_period == 1_000_000
    for name, t in account.topics.items():
        assert t.received == 994 and t.sequence_lost == 0 and t.middleware_lost == 0, name
        if name.rsplit('/', 1)[-1] in ('flow_a', 'flow_b'):
            assert not t.grid and t.lost == 0   # no header: the grid cannot be checked
        else:
            assert t.grid and t.grid_lost == 6
            assert t.gaps == [(99_000_000, 105_000_000, 5), (499_000_000, 501_000_000, 1)]
    assert f'{NS}/joint_states: 5 messages lost so far' in log_text(rec)   # the first gap
    assert 'losses: 24 messages LOST on 4 topic(s)' in log_text(rec)
    info = subprocess.run([executable('hydraulic-axis'), 'info', str(bag)], capture_output=True,
                          text=True, timeout=60)
    assert '24 messages LOST on 4 topic(s)' in info.stdout, info.stdout + info.stderr


def test_an_overflowing_queue_is_counted_by_sequence_numbers_and_stamps(tmp_path):
    bag = tmp_path / 'overflow'
    with isolated_domain() as env:
        rec = recorder(env, bag, 'queue_depth:=5', 'drain_period:=0.1',
                       'grid_topics:=[joint_states_0]')
        wait_started(rec)
        finish_publisher(start_publisher(env, '--profile', 'joint_states', '--topics', 1,
                                         '--count', 20000, '--rate', 10000, '--depth', 5))
        assert rec.stop() == 0, log_text(rec)
    opened = open_bag(bag)
    data = opened.read_topic(f'{NS}/joint_states_0').data
    stamps = [header_stamp(d) // 1_000_000 for d in data]   # message index [ms]
    assert stamps == sorted(stamps) and len(stamps) < 20000
    missing = stamps[-1] - stamps[0] + 1 - len(stamps)
    leading = stamps[0]   # message i is stamped i ms and has sequence number i + 1
    t = opened.losses().topics[f'{NS}/joint_states_0']
    assert missing > 0
    # the grid sees the gaps between messages received, the sequence numbers also the ones
    # lost before the first (the real-time stamps' origin is not known to the recorder)
    assert t.grid_lost == missing and t.sequence_lost == missing + leading
    assert t.leading_sequence == leading and t.lost == missing + leading
    assert t.received == len(stamps)
    check_metadata(bag, lost=missing + leading)
    assert 'messages lost so far' in log_text(rec)


def test_overwrite_replaces_the_old_bag_only_when_the_new_one_is_complete(tmp_path):
    import os

    bag = tmp_path / 'again'
    with isolated_domain() as env:
        rec = recorder(env, bag)
        wait_started(rec)
        finish_publisher(start_publisher(env, '--count', 300, '--rate', 1000))
        assert rec.stop() == 0, log_text(rec)
        (bag / 'notes.txt').write_text('keep me\n')
        old = {p.name: p.read_bytes() for p in bag.iterdir()}

        killed = recorder(env, bag, 'overwrite:=true', name='killed', log_dir=tmp_path / 'l1')
        wait_started(killed)
        finish_publisher(start_publisher(env, '--count', 500, '--rate', 1000))
        killed.process.kill()
        killed.process.wait()
        assert {p.name: p.read_bytes() for p in bag.iterdir()} == old
        (staging,) = [p for p in tmp_path.iterdir() if p.name.startswith('.again.new-')]
        assert (staging / 'again_0.mcap').stat().st_size > 0   # reindex can recover it

        rec = recorder(env, bag, 'overwrite:=true', name='again', log_dir=tmp_path / 'l2')
        wait_started(rec)
        published = finish_publisher(start_publisher(env, '--count', 700, '--rate', 1000))
        assert {p.name: p.read_bytes() for p in bag.iterdir()} == old
        assert rec.stop() == 0, log_text(rec)
    files = check_metadata(bag)
    assert check_fields([m for f in files for m in read_messages(f)]) == published
    assert (bag / 'notes.txt').read_text() == 'keep me\n'
    left = sorted(p.name for p in tmp_path.iterdir() if p.name.startswith('.again'))
    assert left == [staging.name]   # only the killed recorder's unfinished bag
    assert os.listdir(staging) == ['again_0.mcap']


def test_default_bag_names_are_rosbag2_names_unique_per_start(tmp_path):
    import re

    with isolated_domain() as env:
        procs = [subprocess.Popen([executable('recorder_node'), '--ros-args', '-r',
                                   f'__ns:={NS}', '-r', f'__node:=rec{k}'], env=env,
                                  cwd=tmp_path, stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, text=True) for k in range(2)]
        _started.extend(procs)
        wait_for(lambda: len(list(tmp_path.iterdir())) == 2, 30, what='two bag directories')
        time.sleep(1.0)
        outputs = []
        for proc in procs:
            proc.send_signal(signal.SIGINT)
            outputs.append(proc.communicate(timeout=30)[0])
            assert proc.returncode == 0, outputs[-1]
    names = sorted(p.name for p in tmp_path.iterdir())
    assert len(set(names)) == 2
    for name in names:
        assert re.fullmatch(r'rosbag2_\d{4}_\d\d_\d\d-\d\d_\d\d_\d\d(_\d+)?', name), name
        assert (tmp_path / name / 'metadata.yaml').is_file()
        assert (tmp_path / name / f'{name}_0.mcap').is_file()


def test_recorder_hosted_in_another_process_executor(tmp_path):
    """RecorderNode as a component: one rclpy context and executor with the publishing node."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    from hydraulic_axis.nodes.recorder.node import RecorderNode

    bag = tmp_path / 'hosted'
    with isolated_domain():
        ctx = rclpy.Context()
        rclpy.init(context=ctx)
        try:
            rec = RecorderNode(context=ctx, namespace=NS, parameter_overrides=[
                Parameter('output', value=str(bag))])
            host = rclpy.create_node('host', namespace=NS, context=ctx)
            pub = host.create_publisher(JointState, 'joint_states', QoSProfile(depth=1000))
            executor = SingleThreadedExecutor(context=ctx)
            executor.add_node(rec)
            executor.add_node(host)
            wait_for(lambda: executor.spin_once(timeout_sec=0.05)
                     or pub.get_subscription_count() == 1, 20, what='the hosted recorder')
            for i in range(1500):
                if i in range(700, 710):
                    continue   # ten steps never published: a gap of the stamp grid
                sec, nanosec = divmod(i * 1_000_000, 1_000_000_000)
                msg = JointState(name=['piston'], position=[i * 1e-6])
                msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
                pub.publish(serialize_message(msg))
                if i % 100 == 0:
                    executor.spin_once(timeout_sec=0.0)
            deadline = time.monotonic() + 10
            while rec.counts.get(f'{NS}/joint_states', 0) < 1490 and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
            rec.close()
            # a hosted recorder lives on after close (~/stop): its subscriptions go with the bag
            wait_for(lambda: executor.spin_once(timeout_sec=0.05)
                     or pub.get_subscription_count() == 0, 20,
                     what="the closed recorder's subscriptions released")
            executor.shutdown()
            rec.destroy_node()
            host.destroy_node()
        finally:
            rclpy.try_shutdown(context=ctx)
    check_metadata(bag, lost=10)
    stamps = [header_stamp(d) for d in open_bag(bag).read_topic(f'{NS}/joint_states').data]
    assert stamps == [i * 1_000_000 for i in range(1500) if i not in range(700, 710)]
    t = open_bag(bag).losses().topics[f'{NS}/joint_states']
    assert t.gaps == [(699_000_000, 710_000_000, 10)] and t.sequence_lost == 0
