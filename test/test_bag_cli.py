# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``hydraulic-axis info`` and ``hydraulic-axis reindex`` as a user runs them (subprocesses)."""

import hashlib
import os
from pathlib import Path
import subprocess
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import pytest
from rclpy.serialization import deserialize_message
from std_msgs.msg import Float64
import yaml

from helpers import sample_messages, write_bag
from hydraulic_axis.bag import open_bag
from hydraulic_axis.ros.processes import executable

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

CLI = executable('hydraulic-axis')

KILLED_WRITER = r"""
import os, sys
import hydraulic_axis
from hydraulic_axis.bag import BagWriter
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64
w = BagWriter(sys.argv[1], chunk_size=3000, chunk_interval=100.0, max_bag_size=20000)
w.add_topic('/x', 'std_msgs/msg/Float64', '', 'RIHS01_' + '1' * 64)
w.add_topic('/y', 'std_msgs/msg/Float64', '')
for k in range(int(sys.argv[2])):
    w.write('/x' if k % 3 else '/y', serialize_message(Float64(data=k * 0.5)),
            10**18 + k * 10**6, 10**18 + k * 10**6 - 10)
print(w.message_count, len(w.files), flush=True)
os.kill(os.getpid(), 9)
"""


def cli(*args):
    return subprocess.run([CLI, *map(str, args)], capture_output=True, text=True, timeout=120)


def digest(directory):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(Path(directory).iterdir())}


def killed_bag(tmp_path, n=3000):
    bag = tmp_path / 'killed'
    proc = subprocess.run([sys.executable, '-c', KILLED_WRITER, str(bag), str(n)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == -9, proc.stderr
    written, nfiles = map(int, proc.stdout.split())
    assert written == n and nfiles >= (2 if n >= 3000 else 1)
    assert not (bag / 'metadata.yaml').exists()
    return bag


def test_info_on_a_bag_directory_and_file(tmp_path):
    write_bag(tmp_path / 'bag', sample_messages(500))
    for target in (tmp_path / 'bag', tmp_path / 'bag' / 'bag_0.mcap'):
        proc = cli('info', target)
        assert proc.returncode == 0, proc.stderr
        out = proc.stdout
        assert 'Files:             bag_0.mcap' in out
        assert 'Status:            complete' in out
        assert 'Messages:          2000' in out
        assert 'Compression:       zstd' in out
        assert 'Duration:          0.499003000s' in out
        assert '(1700000000000001000 ns)' in out and '(1700000000499004000 ns)' in out
        for line in out.splitlines():
            if '/hydraulic_axis/joint_states' in line:
                assert 'sensor_msgs/msg/JointState' in line and 'Count: 500' in line
                assert 'Rate:   1000.00 Hz' in line and 'cdr' in line


def test_info_on_unfinished_bag_says_what_it_recovered(tmp_path):
    bag = killed_bag(tmp_path)
    recovered = open_bag(bag)
    assert not recovered.complete and 0 < recovered.message_count < 3000
    proc = cli('info', bag)
    assert proc.returncode == 0, proc.stderr
    assert 'UNFINISHED' in proc.stdout
    assert 'metadata.yaml is missing' in proc.stdout
    last = os.path.basename(recovered.files[-1])
    chunks = recovered.bag_files[-1].recovered_chunks
    n_last = recovered.bag_files[-1].message_count
    assert (f'{last} is unfinished (no summary): recovered {n_last} messages in {chunks} '
            'complete chunks') in proc.stdout
    assert f'Messages:          {recovered.message_count}' in proc.stdout
    assert 'hydraulic-axis reindex' in proc.stdout


def test_info_rejects_non_mcap_and_missing_paths(tmp_path):
    (tmp_path / 'notes.mcap').write_text('not a bag at all\n')
    for path, text in ((tmp_path / 'notes.mcap', 'not an MCAP file'),
                       (tmp_path / 'missing', 'no such file or directory')):
        proc = cli('info', path)
        assert proc.returncode == 2
        assert proc.stdout == ''
        lines = proc.stderr.splitlines()
        assert len(lines) == 1 and text in lines[0] and str(path) in lines[0]


def test_reindex_killed_bag_into_complete_bag(tmp_path):
    bag = killed_bag(tmp_path)
    before = digest(bag)
    recovered = open_bag(bag)
    expected = [(m.topic, m.data, m.log_time, m.publish_time) for m in recovered.messages()]
    proc = cli('reindex', bag)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / 'killed_reindexed'
    assert f'wrote {len(expected)} messages to {out}' in proc.stdout
    assert digest(bag) == before
    with open(out / 'metadata.yaml') as f:
        info = yaml.safe_load(f)['rosbag2_bagfile_information']
    assert info['message_count'] == len(expected)
    assert len(info['files']) == len(recovered.files)
    got = []
    for entry in info['files']:
        with open(out / entry['path'], 'rb') as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            summary = reader.get_summary()
            assert summary.statistics.message_count == entry['message_count']
            for schema, channel, message, decoded in reader.iter_decoded_messages():
                assert decoded.data == deserialize_message(message.data, Float64).data
                got.append((channel.topic, message.data, message.log_time,
                            message.publish_time))
            hashes = {c.topic: c.metadata['topic_type_hash'] for c in summary.channels.values()}
            assert hashes == {'/x': 'RIHS01_' + '1' * 64, '/y': ''}
    assert got == expected
    assert [m[2] for m in got] == [10**18 + k * 10**6 for k in range(len(got))]
    assert open_bag(out).complete


@pytest.mark.slow
def test_reindex_refuses_to_overwrite(tmp_path):
    bag = killed_bag(tmp_path, 500)
    (tmp_path / 'taken').mkdir()
    (tmp_path / 'taken' / 'keep.txt').write_text('mine')
    before = digest(bag)
    for args in (('--out', tmp_path / 'taken'), ('--out', bag)):
        proc = cli('reindex', bag, *args)
        assert proc.returncode == 2
        assert len(proc.stderr.splitlines()) == 1
    assert 'refusing to overwrite' in cli('reindex', bag, '--out', tmp_path / 'taken').stderr
    assert (tmp_path / 'taken' / 'keep.txt').read_text() == 'mine'
    assert sorted(os.listdir(tmp_path / 'taken')) == ['keep.txt']
    assert digest(bag) == before
    proc = cli('reindex', bag, '--out', tmp_path / 'fresh')
    assert proc.returncode == 0
    proc = cli('reindex', bag, '--out', tmp_path / 'fresh')
    assert proc.returncode == 2 and 'refusing to overwrite' in proc.stderr
    proc = cli('reindex', bag, '--out', tmp_path / 'fresh', '--overwrite')
    assert proc.returncode == 0, proc.stderr


def test_reindex_single_truncated_file(tmp_path):
    write_bag(tmp_path / 'bag', sample_messages(800), chunk_size=4000)
    data = (tmp_path / 'bag' / 'bag_0.mcap').read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:len(data) * 2 // 3])
    n = open_bag(cut).message_count
    proc = cli('reindex', cut, '--compression', 'lz4')
    assert proc.returncode == 0, proc.stderr
    fixed = open_bag(tmp_path / 'cut_reindexed')
    assert fixed.complete and fixed.message_count == n and fixed.compression == ['lz4']
    assert fixed.definitions == open_bag(tmp_path / 'bag').definitions


@pytest.mark.slow
def test_reindex_in_place_when_asked(tmp_path):
    bag = killed_bag(tmp_path)
    recovered = open_bag(bag)
    expected = [(m.topic, m.data, m.log_time, m.publish_time) for m in recovered.messages()]
    names = sorted(os.listdir(bag))
    proc = cli('reindex', bag, '--in-place')
    assert proc.returncode == 0, proc.stderr
    assert sorted(os.listdir(tmp_path)) == ['killed']
    assert sorted(os.listdir(bag)) == sorted(names + ['metadata.yaml'])
    fixed = open_bag(bag)
    assert fixed.complete and not fixed.notes
    assert [(m.topic, m.data, m.log_time, m.publish_time) for m in fixed.messages()] == expected
    # a single truncated file is replaced by its complete version
    write_bag(tmp_path / 'one', sample_messages(300), chunk_size=3000)
    data = (tmp_path / 'one' / 'one_0.mcap').read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:len(data) // 2])
    n = open_bag(cut).message_count
    proc = cli('reindex', cut, '--in-place')
    assert proc.returncode == 0, proc.stderr
    with open(cut, 'rb') as f:
        assert make_reader(f).get_summary().statistics.message_count == n
    assert sorted(os.listdir(tmp_path)) == ['cut.mcap', 'killed', 'one']
