# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""BagWriter: real CDR messages into real MCAP files, read back with mcap + mcap_ros2."""

import os
import signal
import subprocess
import sys

from mcap.reader import make_reader
from mcap.records import Message
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
import pytest
from rclpy.qos import qos_profile_sensor_data, QoSProfile
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64
import yaml

from helpers import HASH, sample_messages, T0, TOPICS, write_bag
from hydraulic_axis.bag import BagError, BagWriter, message_definition, qos_profiles_to_yaml

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

SHARE = os.path.join(sys.prefix, 'share')


def msg_text(pkg, name):
    with open(os.path.join(SHARE, pkg, 'msg', name + '.msg'), encoding='utf-8') as f:
        return f.read()


def section(dep):
    pkg, name = dep.split('/')
    return '\n' + '=' * 80 + '\n' + f'MSG: {dep}\n' + msg_text(pkg, name)


def assert_same(decoded, msg):
    """Every field of an mcap_ros2-decoded message equals the rclpy message's."""
    for field in msg.get_fields_and_field_types():
        want = getattr(msg, field)
        got = getattr(decoded, field)
        if hasattr(want, 'get_fields_and_field_types'):
            assert_same(got, want)
        elif hasattr(want, '__len__') and not isinstance(want, str):
            assert list(got) == list(want), field
        else:
            assert got == want, field


def test_schema_text_joint_state_by_hand():
    expected = (msg_text('sensor_msgs', 'JointState') + section('std_msgs/Header')
                + section('builtin_interfaces/Time'))
    assert message_definition('sensor_msgs/msg/JointState') == expected
    assert expected.count('MSG: ') == 2


def test_schema_text_fluid_pressure_and_others_by_hand():
    assert message_definition('sensor_msgs/msg/FluidPressure') == (
        msg_text('sensor_msgs', 'FluidPressure') + section('std_msgs/Header')
        + section('builtin_interfaces/Time'))
    assert message_definition('std_msgs/msg/Float64') == msg_text('std_msgs', 'Float64')
    assert message_definition('rosgraph_msgs/msg/Clock') == (
        msg_text('rosgraph_msgs', 'Clock') + section('builtin_interfaces/Time'))


def test_schema_text_sorted_depth_first_once():
    # MultiDOFJointState: Header, Transform (-> Vector3, Quaternion), Twist and Wrench (-> Vector3)
    text = message_definition('sensor_msgs/msg/MultiDOFJointState')
    heads = [line[5:] for line in text.splitlines() if line.startswith('MSG: ')]
    assert heads == ['geometry_msgs/Transform', 'geometry_msgs/Quaternion',
                     'geometry_msgs/Vector3', 'geometry_msgs/Twist', 'geometry_msgs/Wrench',
                     'std_msgs/Header',
                     'builtin_interfaces/Time']


@pytest.mark.parametrize('type_name', [
    'sensor_msgs/msg/JoyFeedback', 'rcl_interfaces/msg/ParameterDescriptor',
    'sensor_msgs/msg/BatteryState', 'type_description_interfaces/msg/IndividualTypeDescription',
])
def test_schema_text_parses_with_mcap_ros2(type_name):
    from mcap_ros2._dynamic import generate_dynamic
    assert type_name in generate_dynamic(type_name, message_definition(type_name))


def test_unknown_type_is_bag_error():
    with pytest.raises(BagError, match='not found'):
        message_definition('no_such_pkg/msg/Thing')
    with pytest.raises(BagError, match='pkg/msg/Type'):
        message_definition('JointState')


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_round_trip_with_mcap_and_mcap_ros2(tmp_path, compression):
    messages = sample_messages(300)
    bag = tmp_path / 'run'
    writer = write_bag(bag, messages, compression=compression, chunk_size=4096)
    assert writer.message_count == len(messages)
    assert sorted(os.listdir(bag)) == ['metadata.yaml', 'run_0.mcap']
    with open(bag / 'run_0.mcap', 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        assert summary.statistics.message_count == len(messages)
        assert len(summary.chunk_indexes) > 3
        for ci in summary.chunk_indexes:
            assert ci.compression == ('' if compression == 'none' else compression)
        for schema in summary.schemas.values():
            assert schema.encoding == 'ros2msg'
            assert schema.data.decode() == message_definition(schema.name)
        assert {c.topic: summary.schemas[c.schema_id].name
                for c in summary.channels.values()} == TOPICS
        for channel in summary.channels.values():
            assert channel.message_encoding == 'cdr'
            assert channel.metadata['topic_type_hash'] == HASH
            profiles = yaml.safe_load(channel.metadata['offered_qos_profiles'])
            assert profiles[0]['depth'] == 100 and profiles[0]['reliability'] == 'reliable'
        got = list(reader.iter_decoded_messages(log_time_order=True))
    assert len(got) == len(messages)
    for (schema, channel, record, decoded), (topic, msg, log_time, pub_time, data) in zip(
            got, messages):
        assert channel.topic == topic
        assert record.log_time == log_time and record.publish_time == pub_time
        assert record.sequence == 0
        assert record.data == data
        assert_same(decoded, msg)


def test_metadata_matches_file(tmp_path):
    messages = sample_messages(200)
    write_bag(tmp_path / 'bag', messages)
    with open(tmp_path / 'bag' / 'metadata.yaml') as f:
        info = yaml.safe_load(f)['rosbag2_bagfile_information']
    with open(tmp_path / 'bag' / 'bag_0.mcap', 'rb') as f:
        summary = make_reader(f).get_summary()
    stats = summary.statistics
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['ros_distro'] == 'jazzy' and info['compression_format'] == ''
    assert info['compression_mode'] == '' and info['custom_data'] is None
    assert info['message_count'] == stats.message_count == len(messages)
    assert info['starting_time']['nanoseconds_since_epoch'] == stats.message_start_time
    assert info['duration']['nanoseconds'] == stats.message_end_time - stats.message_start_time
    assert info['relative_file_paths'] == ['bag_0.mcap']
    assert info['files'] == [{
        'path': 'bag_0.mcap',
        'starting_time': {'nanoseconds_since_epoch': stats.message_start_time},
        'duration': {'nanoseconds': stats.message_end_time - stats.message_start_time},
        'message_count': stats.message_count}]
    by_id = {c.topic: cid for cid, c in summary.channels.items()}
    for entry in info['topics_with_message_count']:
        meta = entry['topic_metadata']
        cid = by_id[meta['name']]
        assert entry['message_count'] == stats.channel_message_counts[cid] == 200
        assert meta['type'] == TOPICS[meta['name']]
        assert meta['serialization_format'] == 'cdr'
        assert meta['type_description_hash'] == HASH
        assert meta['offered_qos_profiles'] == yaml.safe_load(
            summary.channels[cid].metadata['offered_qos_profiles'])
        assert meta['offered_qos_profiles'][0]['deadline'] == {'sec': 0, 'nsec': 0}


def test_rosbag2_metadata_record_is_complete(tmp_path):
    messages = sample_messages(600)
    write_bag(tmp_path / 'rec', messages, max_bag_size=30_000)
    with open(tmp_path / 'rec' / 'metadata.yaml') as f:
        final = yaml.safe_load(f)['rosbag2_bagfile_information']
    assert len(final['files']) >= 2
    for i, entry in enumerate(final['files']):
        with open(tmp_path / 'rec' / entry['path'], 'rb') as f:
            reader = make_reader(f)
            records = [m for m in reader.iter_metadata() if m.name == 'rosbag2']
            stats = reader.get_summary().statistics
        assert len(records) == 1 and list(records[0].metadata) == ['serialized_metadata']
        info = yaml.safe_load(records[0].metadata['serialized_metadata'])[
            'rosbag2_bagfile_information']
        assert list(info) == ['version', 'storage_identifier', 'duration', 'starting_time',
                              'message_count', 'topics_with_message_count',
                              'compression_format', 'compression_mode', 'relative_file_paths',
                              'files', 'custom_data', 'ros_distro']
        assert info['version'] == 9 and info['ros_distro'] == 'jazzy'
        assert info['files'] == final['files'][:i + 1]
        assert info['files'][-1]['message_count'] == stats.message_count
        assert [t['topic_metadata'] for t in info['topics_with_message_count']] == [
            t['topic_metadata'] for t in final['topics_with_message_count']]
    assert info == final


def test_qos_yaml_round_trip_and_infinite_durations():
    from rclpy.duration import Duration
    from hydraulic_axis.bag import qos_profiles_from_yaml
    infinite = Duration(nanoseconds=9223372036854775807)
    offered = [QoSProfile(depth=7, deadline=infinite, lifespan=infinite,
                          liveliness_lease_duration=infinite), qos_profile_sensor_data]
    text = qos_profiles_to_yaml(offered)
    data = yaml.safe_load(text)
    assert data[0]['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
    assert data[0]['history'] == 'keep_last' and data[1]['reliability'] == 'best_effort'
    assert data[0]['durability'] == 'volatile'
    assert list(data[0]) == ['history', 'depth', 'reliability', 'durability', 'deadline',
                             'lifespan', 'liveliness', 'liveliness_lease_duration',
                             'avoid_ros_namespace_conventions']
    assert qos_profiles_from_yaml(text) == offered
    assert qos_profiles_from_yaml('') == []


def test_chunks_bounded_by_log_time(tmp_path):
    messages = sample_messages(1000)   # 1 s of log time, tiny messages
    write_bag(tmp_path / 'b', messages, chunk_size=10 ** 9, chunk_interval=0.1)
    with open(tmp_path / 'b' / 'b_0.mcap', 'rb') as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    assert 9 <= len(chunks) <= 11
    for ci in chunks:
        assert ci.message_end_time - ci.message_start_time < 100_000_000


def test_chunks_bounded_by_size(tmp_path):
    write_bag(tmp_path / 'b', sample_messages(1000), chunk_size=8192, chunk_interval=100.0)
    with open(tmp_path / 'b' / 'b_0.mcap', 'rb') as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    assert len(chunks) > 10
    for ci in chunks:
        assert ci.uncompressed_size < 8192 + 400


def test_flush_if_due_closes_a_quiet_chunk(tmp_path):
    import time
    qos = qos_profiles_to_yaml([QoSProfile(depth=10)])
    writer = BagWriter(tmp_path / 'b', chunk_interval=0.2)
    writer.add_topic('/x', 'std_msgs/msg/Float64', qos)
    writer.write('/x', serialize_message(Float64(data=1.0)), T0, T0)
    path = writer.files[0]
    with open(path, 'rb') as f:
        assert not any(isinstance(r, Message) for r in _records_until_eof(f))
    time.sleep(0.25)
    assert writer.flush_if_due()
    assert not writer.flush_if_due()    # nothing open any more
    with open(path, 'rb') as f:
        records = list(_records_until_eof(f))
    assert sum(isinstance(r, Message) for r in records) == 1
    writer.close()


def _records_until_eof(f):
    try:
        for record in StreamReader(f, emit_chunks=False).records:
            yield record
    except Exception:  # noqa: BLE001 - end of an unfinished file
        return


CRASH_SCRIPT = r"""
import os, sys
import hydraulic_axis
from hydraulic_axis.bag import BagWriter
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64
w = BagWriter(sys.argv[1], chunk_size=2000, chunk_interval=100.0)
w.add_topic('/x', 'std_msgs/msg/Float64', '')
for k in range(int(sys.argv[2])):
    w.write('/x', serialize_message(Float64(data=float(k))), 10**18 + k * 10**6, 10**18)
print(w.message_count, flush=True)
os.kill(os.getpid(), 9)
"""


def test_sigkill_loses_at_most_the_open_chunk(tmp_path):
    proc = subprocess.run([sys.executable, '-c', CRASH_SCRIPT, str(tmp_path / 'k'), '1000'],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == -signal.SIGKILL
    assert proc.stdout.strip() == '1000'
    assert os.listdir(tmp_path / 'k') == ['k_0.mcap']
    with open(tmp_path / 'k' / 'k_0.mcap', 'rb') as f:
        with pytest.raises(Exception):
            make_reader(f).get_summary().statistics.message_count  # noqa: B018
    with open(tmp_path / 'k' / 'k_0.mcap', 'rb') as f:
        records = list(_records_until_eof(f))
    values = [r.log_time for r in records if isinstance(r, Message)]
    per_chunk = 2000 // (8 + 31) + 1
    assert 1000 - per_chunk <= len(values) < 1000
    assert values == [10**18 + k * 10**6 for k in range(len(values))]


def test_split_by_size(tmp_path):
    messages = sample_messages(3000)
    writer = write_bag(tmp_path / 'big', messages, max_bag_size=40_000)
    names = sorted(os.listdir(tmp_path / 'big'), key=lambda n: (len(n), n))
    assert len(names) >= 4
    assert names[-1] == 'metadata.yaml'
    with open(tmp_path / 'big' / 'metadata.yaml') as f:
        info = yaml.safe_load(f)['rosbag2_bagfile_information']
    assert info['relative_file_paths'] == [f'big_{i}.mcap' for i in range(len(names) - 1)]
    assert [os.path.basename(p) for p in writer.files] == info['relative_file_paths']
    total = 0
    for entry in info['files']:
        path = tmp_path / 'big' / entry['path']
        with open(path, 'rb') as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            stats = summary.statistics
            assert sum(1 for _ in reader.iter_messages()) == stats.message_count
        assert entry['message_count'] == stats.message_count
        assert entry['starting_time']['nanoseconds_since_epoch'] == stats.message_start_time
        assert entry['duration']['nanoseconds'] == (stats.message_end_time
                                                    - stats.message_start_time)
        assert len(summary.channels) == 4 and len(summary.schemas) == 4
        # split at the first chunk boundary past max_bag_size (chunks <= max_bag_size / 4);
        # the summary and the rosbag2 metadata record come on top
        last = max(ci.chunk_start_offset + ci.chunk_length for ci in summary.chunk_indexes)
        assert last < 40_000 + 10_000
        total += stats.message_count
    assert total == info['message_count'] == len(messages)
    assert sum(t['message_count'] for t in info['topics_with_message_count']) == total


def test_split_by_duration_and_on_demand(tmp_path):
    messages = sample_messages(2500)   # 2.5 s
    qos = qos_profiles_to_yaml([QoSProfile(depth=10)])
    writer = BagWriter(tmp_path / 'dur', max_bag_duration=1.0)
    for topic, type_name in TOPICS.items():
        writer.add_topic(topic, type_name, qos)
    for i, (topic, _, log_time, pub_time, data) in enumerate(messages):
        if i == 4 * 2200:
            writer.split()
        writer.write(topic, data, log_time, pub_time)
    writer.close()
    with open(tmp_path / 'dur' / 'metadata.yaml') as f:
        info = yaml.safe_load(f)['rosbag2_bagfile_information']
    counts = [f['message_count'] for f in info['files']]
    assert info['relative_file_paths'] == ['dur_0.mcap', 'dur_1.mcap', 'dur_2.mcap',
                                           'dur_3.mcap']
    assert sum(counts) == len(messages)
    for entry in info['files']:
        assert entry['duration']['nanoseconds'] < 1_000_000_000
        with open(tmp_path / 'dur' / entry['path'], 'rb') as f:
            assert make_reader(f).get_summary().statistics.message_count == entry[
                'message_count']
    assert counts[0] == 4000 and counts[2] == 4 * 200 and counts[3] == 4 * 300


def test_refuses_to_overwrite(tmp_path):
    write_bag(tmp_path / 'bag', sample_messages(10))
    before = {n: (tmp_path / 'bag' / n).read_bytes() for n in os.listdir(tmp_path / 'bag')}
    with pytest.raises(BagError, match='refusing to overwrite'):
        BagWriter(tmp_path / 'bag')
    assert {n: (tmp_path / 'bag' / n).read_bytes() for n in os.listdir(tmp_path / 'bag')} == before
    other = tmp_path / 'other'
    other.mkdir()
    (other / 'notes.txt').write_text('keep me')
    with pytest.raises(BagError, match='non-empty directory'):
        BagWriter(other)
    (tmp_path / 'file').write_text('x')
    with pytest.raises(BagError, match='not a directory'):
        BagWriter(tmp_path / 'file')
    assert (tmp_path / 'file').read_text() == 'x'
    # asked to overwrite: only the bag's own files are replaced
    (tmp_path / 'bag' / 'notes.txt').write_text('keep me')
    write_bag(tmp_path / 'bag', sample_messages(3), overwrite=True)
    assert (tmp_path / 'bag' / 'notes.txt').read_text() == 'keep me'
    with open(tmp_path / 'bag' / 'bag_0.mcap', 'rb') as f:
        assert make_reader(f).get_summary().statistics.message_count == 12


def test_unwritable_directory_is_bag_error(tmp_path):
    (tmp_path / 'plain').write_text('x')
    with pytest.raises(BagError, match='cannot create bag directory'):
        BagWriter(tmp_path / 'plain' / 'bag')


def test_write_errors(tmp_path):
    writer = BagWriter(tmp_path / 'b')
    with pytest.raises(BagError, match='not added'):
        writer.write('/nope', b'\0\1\0\0', T0, T0)
    writer.add_topic('/x', 'std_msgs/msg/Float64', '')
    writer.add_topic('/x', 'std_msgs/msg/Float64', '')
    with pytest.raises(BagError, match='recorded as'):
        writer.add_topic('/x', 'std_msgs/msg/String', '')
    with pytest.raises(BagError, match='compression'):
        BagWriter(tmp_path / 'c', compression='gzip')
    writer.close()
    writer.close()
    with pytest.raises(BagError, match='closed'):
        writer.write('/x', b'', T0, T0)


FULL_DISK_SCRIPT = r"""
import resource, signal, sys
import hydraulic_axis
from hydraulic_axis.bag import BagError, BagWriter
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)     # exceeding the limit: EFBIG, no signal
w = BagWriter(sys.argv[1], chunk_size=4096, compression='none')
w.add_topic('/x', 'std_msgs/msg/Float64', '')
resource.setrlimit(resource.RLIMIT_FSIZE, (60000, 60000))
k = 0
try:
    while k < 10**6:
        w.write('/x', b'\0\1\0\0' + bytes(8), 10**18 + k, 10**18 + k)
        k += 1
except BagError as exc:
    print('write', exc.errno, exc)
try:
    w.write('/x', b'\0\1\0\0' + bytes(8), 0, 0)
except BagError as exc:
    print('again', exc.errno, exc)
try:
    w.close()
except BagError as exc:
    print('close', exc)
print('done', k)
"""


def test_file_size_limit_is_a_clear_bag_error(tmp_path):
    # RLIMIT_FSIZE makes the kernel refuse the writes (EFBIG), as a full disk would (ENOSPC)
    proc = subprocess.run([sys.executable, '-c', FULL_DISK_SCRIPT, str(tmp_path / 'full')],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    path = str(tmp_path / 'full' / 'full_0.mcap')
    assert lines[0].startswith('write 27 cannot write ' + path)
    assert lines[1].startswith('again 27 cannot write ' + path)
    assert lines[2].startswith('close cannot write ' + path)
    assert lines[3].startswith('done ') and 1000 < int(lines[3].split()[1]) < 10**6
    assert os.listdir(tmp_path / 'full') == ['full_0.mcap']   # unfinished: no metadata.yaml
    from hydraulic_axis.bag import open_bag
    bag = open_bag(tmp_path / 'full')
    written = int(lines[3].split()[1])
    assert not bag.complete and written - 200 <= bag.message_count <= written


THING_MSG = """# A made-up message using every .msg feature rosbag2's scan has to cope with.
# Other fields mentioned in a comment: Point p  (not a dependency)
uint8 MODE_A=1
uint8 MODE_B = 2          # constant with a comment
string GREETING="hi # not a comment"

Other[2] pair             # same-package type, fixed array
Other[] many
Other[<=3] few
geometry_msgs/Point p
int32[<=5] small
string<=10 short_name
string<=8[<=2] names
float64 gain 1.5          # default value
string label "x y"
bool[3] flags
"""
OTHER_MSG = """# nested, with a dependency of its own
builtin_interfaces/Time stamp
float32 value
"""


def test_schema_text_with_bounds_constants_defaults(tmp_path, monkeypatch):
    prefix = tmp_path / 'prefix'
    msg_dir = prefix / 'share' / 'hax_test_msgs' / 'msg'
    msg_dir.mkdir(parents=True)
    (msg_dir / 'Thing.msg').write_text(THING_MSG)
    (msg_dir / 'Other.msg').write_text(OTHER_MSG)
    index = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages'
    index.mkdir(parents=True)
    (index / 'hax_test_msgs').write_text('')
    monkeypatch.setenv('AMENT_PREFIX_PATH',
                       f'{prefix}{os.pathsep}{os.environ["AMENT_PREFIX_PATH"]}')
    text = message_definition('hax_test_msgs/msg/Thing')
    assert text == (THING_MSG + section('geometry_msgs/Point')
                    + '\n' + '=' * 80 + '\nMSG: hax_test_msgs/Other\n' + OTHER_MSG
                    + section('builtin_interfaces/Time'))
    from mcap_ros2._dynamic import generate_dynamic, serialize_dynamic
    encode = serialize_dynamic('hax_test_msgs/msg/Thing', text)['hax_test_msgs/msg/Thing']
    decode = generate_dynamic('hax_test_msgs/msg/Thing', text)['hax_test_msgs/msg/Thing']
    other = {'stamp': {'sec': 3, 'nanosec': 4}, 'value': 2.5}
    value = {'pair': [other, other], 'many': [other], 'few': [], 'p': {'x': 1.0, 'y': 2.0,
             'z': 3.0}, 'small': [1, 2], 'short_name': 'abc', 'names': ['a', 'b'],
             'gain': 0.25, 'label': 'q', 'flags': [False, True, False]}
    decoded = decode(encode(value))
    assert decoded.pair[1].stamp.nanosec == 4 and decoded.p.z == 3.0
    assert list(decoded.small) == [1, 2] and decoded.names == ['a', 'b']
    assert decoded.short_name == 'abc' and list(decoded.flags) == [False, True, False]


def test_split_into_an_existing_file_stops_cleanly(tmp_path):
    writer = BagWriter(tmp_path / 's')
    writer.add_topic('/x', 'std_msgs/msg/Float64', '')
    writer.write('/x', b'\0\1\0\0' + bytes(8), T0, T0)
    (tmp_path / 's' / 's_1.mcap').write_bytes(b'not mine to replace')
    with pytest.raises(BagError, match='s_1.mcap already exists'):
        writer.split()
    with pytest.raises(BagError, match='already exists'):
        writer.write('/x', b'\0\1\0\0' + bytes(8), T0 + 1, T0 + 1)
    assert (tmp_path / 's' / 's_1.mcap').read_bytes() == b'not mine to replace'
    with pytest.raises(BagError):
        writer.close()
    with open(tmp_path / 's' / 's_0.mcap', 'rb') as f:
        assert make_reader(f).get_summary().statistics.message_count == 1


def test_crcs_summary_and_indexes_validate_with_mcap(tmp_path):
    """Chunk, data-section and summary CRCs, statistics, chunk and message indexes all agree."""
    from mcap.records import ChunkIndex, DataEnd, Footer, MessageIndex, Statistics

    messages = sample_messages(3000)
    write_bag(tmp_path / 'crc', messages, chunk_size=20000)
    path = tmp_path / 'crc' / 'crc_0.mcap'
    with open(path, 'rb') as f:
        records = list(StreamReader(f, validate_crcs=True, emit_chunks=False).records)
    kinds = {type(r).__name__ for r in records}
    assert {'Message', 'MessageIndex', 'DataEnd', 'ChunkIndex', 'Statistics', 'Footer'} <= kinds
    assert next(r for r in records if isinstance(r, DataEnd)).data_section_crc != 0
    stats = next(r for r in records if isinstance(r, Statistics))
    assert stats.message_count == len(messages) and stats.channel_count == 4
    chunk_indexes = [r for r in records if isinstance(r, ChunkIndex)]
    assert stats.chunk_count == len(chunk_indexes) > 5
    assert sum(len(r.records) for r in records if isinstance(r, MessageIndex)) == len(messages)
    assert next(r for r in records if isinstance(r, Footer)).summary_crc != 0
    with open(path, 'rb') as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert len(summary.chunk_indexes) == len(chunk_indexes)
        assert sum(1 for _ in reader.iter_messages(log_time_order=True)) == len(messages)
        assert [m.name for m in reader.iter_metadata()] == ['rosbag2']
