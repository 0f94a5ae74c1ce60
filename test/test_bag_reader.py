# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""open_bag: complete, split and truncated bags read back message for message."""

import os
import shutil

from mcap.records import Message
from mcap.stream_reader import StreamReader
import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Float64

from helpers import HASH, sample_messages, TOPICS, write_bag
from hydraulic_axis.bag import BagError, BagWriter, open_bag

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

CLASSES = {'sensor_msgs/msg/JointState': JointState,
           'sensor_msgs/msg/FluidPressure': FluidPressure,
           'std_msgs/msg/Float64': Float64, 'rosgraph_msgs/msg/Clock': Clock}


def stored(messages):
    return [(topic, data, log, pub) for topic, _, log, pub, data in messages]


def got(bag, **kwargs):
    return [(m.topic, m.data, m.log_time, m.publish_time) for m in bag.messages(**kwargs)]


def test_read_back_every_field(tmp_path):
    messages = sample_messages(250)
    write_bag(tmp_path / 'bag', messages, chunk_size=5000)
    bag = open_bag(tmp_path / 'bag')
    assert bag.complete and not bag.notes
    assert bag.message_count == len(messages)
    assert bag.files == [str(tmp_path / 'bag' / 'bag_0.mcap')]
    assert bag.start_time == messages[0][2] and bag.end_time == messages[-1][2]
    assert bag.chunk_count > 5 and bag.compression == ['zstd']
    assert {t.name: t.type for t in bag.topics.values()} == TOPICS
    for t in bag.topics.values():
        assert t.count == 250 and t.type_hash == HASH and 'depth: 100' in t.offered_qos_yaml
    assert got(bag) == stored(messages)
    for m, (topic, msg, log, pub, data) in zip(bag.messages(), messages):
        assert m.type == TOPICS[topic]
        assert deserialize_message(m.data, CLASSES[m.type]) == msg
    for path in (tmp_path / 'bag' / 'bag_0.mcap', tmp_path / 'bag' / 'metadata.yaml'):
        assert got(open_bag(path)) == stored(messages)


def test_topic_selection_and_fast_path(tmp_path):
    messages = sample_messages(300)
    write_bag(tmp_path / 'bag', messages, chunk_size=3000)
    bag = open_bag(tmp_path / 'bag')
    want = [m for m in stored(messages) if m[0] == '/hydraulic_axis/pressure_a']
    assert got(bag, topics=['/hydraulic_axis/pressure_a']) == want
    assert got(bag, topics='/hydraulic_axis/pressure_a') == want
    data = bag.read_topic('/hydraulic_axis/pressure_a')
    assert data.data == [m[1] for m in want] == bag.raw('/hydraulic_axis/pressure_a')
    assert data.log_time.tolist() == [m[2] for m in want]
    assert data.publish_time.tolist() == [m[3] for m in want]
    with pytest.raises(BagError, match='no topic /nope'):
        bag.read_topic('/nope')
    assert_read_topics_match(bag)


def assert_read_topics_match(bag):
    """read_topics (indexed or walked) gives what messages() gives, topic by topic."""
    every = bag.read_topics(list(bag.topics))
    for topic in bag.topics:
        want = [(m.data, m.log_time, m.publish_time) for m in bag.messages(topics=[topic])]
        data = every[topic]
        assert list(zip(data.data, data.log_time.tolist(), data.publish_time.tolist())) == want
        assert data.log_time.dtype == np.int64


def test_messages_come_in_log_time_order(tmp_path):
    # receive times out of order inside a chunk and across overlapping chunks
    writer = BagWriter(tmp_path / 'b', chunk_size=200)
    writer.add_topic('/a', 'std_msgs/msg/Float64', '')
    writer.add_topic('/b', 'std_msgs/msg/Float64', '')
    order = [5, 3, 9, 1, 1, 7, 2, 8, 0, 6, 4, 4]
    written = []
    for i, t in enumerate(order):
        topic = '/a' if i % 2 else '/b'
        data = bytes([0, 1, 0, 0]) + i.to_bytes(8, 'little')
        writer.write(topic, data, 1000 + t, t)
        written.append((topic, data, 1000 + t, t))
    writer.close()
    result = got(open_bag(tmp_path / 'b'))
    assert result == sorted(written, key=lambda m: m[2])   # stable: ties keep file order
    assert_read_topics_match(open_bag(tmp_path / 'b'))


def test_split_bag_reads_as_one(tmp_path):
    messages = sample_messages(2000)
    writer = write_bag(tmp_path / 'parts', messages, max_bag_size=30_000)
    bag = open_bag(tmp_path / 'parts')
    assert len(bag.files) == len(writer.files) > 3
    assert bag.complete and bag.message_count == len(messages)
    assert got(bag) == stored(messages)
    assert sum(bf.message_count for bf in bag.bag_files) == len(messages)
    assert_read_topics_match(bag)
    assert got(bag, file_index=1) == stored(messages)[
        bag.bag_files[0].message_count:
        bag.bag_files[0].message_count + bag.bag_files[1].message_count]


def complete_chunk_messages(path):
    """Messages mcap's StreamReader yields from a (cut) file before it stops."""
    out = []
    with open(path, 'rb') as f:
        try:
            for record in StreamReader(f).records:
                if isinstance(record, Message):
                    out.append((record.data, record.log_time))
        except Exception:  # noqa: BLE001 - the cut
            pass
    return out


@pytest.mark.parametrize('fraction', [0.02, 0.37, 0.5, 0.81, 0.995])
def test_truncated_file_recovers_every_complete_chunk(tmp_path, fraction):
    messages = sample_messages(1500)
    write_bag(tmp_path / 'bag', messages, chunk_size=6000)
    data = (tmp_path / 'bag' / 'bag_0.mcap').read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:int(len(data) * fraction)])
    bag = open_bag(cut)
    assert not bag.complete
    expected = complete_chunk_messages(cut)
    assert bag.message_count == len(expected) > 0
    result = got(bag)
    assert result == stored(messages)[:len(expected)]
    assert [(d, t) for _, d, t, _ in result] == expected
    assert bag.topics['/clock'].count == sum(1 for m in result if m[0] == '/clock')
    assert_read_topics_match(bag)
    assert len(bag.notes) == 1 and 'unfinished' in bag.notes[0]
    assert f'recovered {len(expected)} messages' in bag.notes[0]
    if fraction < 0.9:
        assert len(expected) < len(messages)


def test_directory_without_metadata(tmp_path):
    messages = sample_messages(100)
    write_bag(tmp_path / 'bag', messages, max_bag_size=8000)
    os.remove(tmp_path / 'bag' / 'metadata.yaml')
    bag = open_bag(tmp_path / 'bag')
    assert not bag.complete
    assert any('metadata.yaml is missing' in n for n in bag.notes)
    assert got(bag) == stored(messages)


def test_bad_paths_are_one_line_bag_errors(tmp_path):
    (tmp_path / 'text.mcap').write_text('hello, not a bag\n')
    (tmp_path / 'empty.mcap').write_bytes(b'')
    (tmp_path / 'dir').mkdir()
    (tmp_path / 'dir' / 'notes.txt').write_text('x')
    cases = {tmp_path / 'missing': 'no such file',
             tmp_path / 'text.mcap': 'not an MCAP file',
             tmp_path / 'empty.mcap': 'not an MCAP file',
             tmp_path / 'dir': 'not a bag'}
    for path, text in cases.items():
        with pytest.raises(BagError) as info:
            open_bag(path)
        message = str(info.value)
        assert text in message and str(path) in message and '\n' not in message


def test_metadata_listing_a_missing_file(tmp_path):
    write_bag(tmp_path / 'bag', sample_messages(10))
    shutil.copy(tmp_path / 'bag' / 'metadata.yaml', tmp_path / 'meta')
    os.remove(tmp_path / 'bag' / 'bag_0.mcap')
    with pytest.raises(BagError, match='missing file'):
        open_bag(tmp_path / 'bag')


def test_unchunked_mcap_complete_and_truncated(tmp_path):
    # rosbag2's "fastwrite" preset writes messages outside chunks
    from mcap.writer import Writer
    from hydraulic_axis.bag import message_definition
    messages = sample_messages(200)
    path = tmp_path / 'flat.mcap'
    with open(path, 'wb') as f:
        writer = Writer(f, use_chunking=False)
        writer.start(profile='ros2', library='test')
        ids = {}
        for topic, type_name in TOPICS.items():
            sid = writer.register_schema(type_name, 'ros2msg',
                                         message_definition(type_name).encode())
            ids[topic] = writer.register_channel(topic, 'cdr', sid,
                                                 {'offered_qos_profiles': ''})
        for topic, _, log, pub, data in messages:
            writer.add_message(ids[topic], log, data, pub)
        writer.finish()
    bag = open_bag(path)
    assert bag.complete and bag.message_count == len(messages)
    assert got(bag) == stored(messages)
    assert_read_topics_match(bag)
    data = path.read_bytes()
    cut = tmp_path / 'flat_cut.mcap'
    cut.write_bytes(data[:len(data) // 2])
    bag = open_bag(cut)
    assert not bag.complete
    n = len(complete_chunk_messages(cut))
    assert 0 < bag.message_count == n < len(messages)
    assert got(bag) == stored(messages)[:n]
