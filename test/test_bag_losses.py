# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Loss accounts: counting, stored in metadata.yaml custom_data, read back, shown, acted on."""

import os
import subprocess
import sys

from mcap.reader import make_reader
import pytest
import yaml

from helpers import sample_messages, T0, TOPICS, write_bag
from hydraulic_axis.bag import BagError, BagWriter, open_bag
from hydraulic_axis.bag.losses import (header_stamp, header_stamps, Losses, LOSSES_KEY,
                                       LOST_KEY, TopicLosses)
from hydraulic_axis.commands.info import format_info
from hydraulic_axis.errors import UserError

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

MS = 1_000_000


def test_stamp_grid_gaps_are_counted_with_their_intervals():
    t = TopicLosses(grid=True)
    stamps = [k * MS for k in range(10)] + [k * MS for k in range(15, 20)] + [21 * MS + 1]
    t.observe_stamps(stamps[:7], MS)
    t.observe_stamps(stamps[7:], MS)   # across two drains
    assert t.grid_lost == 5 + 1
    assert t.gaps == [(9 * MS, 15 * MS, 5), (19 * MS, 21 * MS + 1, 1)]
    t.observe_stamps([3 * MS, 4 * MS], MS)   # plant reset: a new segment, not a loss
    assert (t.grid_lost, t.restarts) == (6, 1)
    t.interrupt()
    t.observe_stamps([40 * MS], MS)          # after a pause: no gap
    assert t.grid_lost == 6


def test_small_and_large_batches_count_alike():
    stamps = [k * MS for k in range(1000) if k not in (5, 6, 70, 300, 301, 302)]
    stamps += [k * MS for k in range(0, 400) if k != 100]   # plant reset, then one step lost
    counts = []
    for size in (1, 7, 63, 64, 200, 1000):
        t = TopicLosses(grid=True)
        for k in range(0, len(stamps), size):
            t.observe_stamps(stamps[k:k + size], MS)
        counts.append((t.grid_lost, t.restarts, t.gaps))
    assert all(c == counts[0] for c in counts)
    assert counts[0][:2] == (7, 1)
    messages = sample_messages(150)
    datas = [m[4] for m in messages if m[0].endswith('pressure_a')]
    for part in (datas[:10], datas):
        assert header_stamps(part).tolist() == [header_stamp(d) for d in part]


def test_sequence_gaps_and_the_largest_count_wins():
    t = TopicLosses(grid=True)
    t.observe_sequence([1, 2, 3])
    t.observe_sequence([7, 8, 10])
    assert t.sequence_lost == 3 + 1
    t.middleware_lost = 2
    assert t.lost == 4
    t.grid_lost = 9
    assert t.lost == 9


def test_account_round_trips_through_json():
    account = Losses(MS)
    a = account.topic('/ns/joint_states', grid=True)
    a.received, a.sequence_lost, a.middleware_lost = 100, 3, 1
    a.observe_stamps([0, MS, 5 * MS], MS)
    b = account.topic('/ns/flow_a')
    b.received = 103
    back = Losses.from_json(account.to_json())
    assert back.total == account.total == 3   # the largest count, not the sum
    assert back.topics['/ns/joint_states'].gaps == [(MS, 5 * MS, 3)]
    assert back.topics['/ns/flow_a'].grid is False
    assert back.topics['/ns/joint_states'].grid is True
    assert 'LOST' in back.describe()[0] and '/ns/joint_states: 3 lost' in back.describe()[1]
    assert account.subset(['/ns/flow_a']).total == 0


def test_header_stamp_of_real_cdr():
    messages = sample_messages(3)
    joint = [m for m in messages if m[0].endswith('joint_states')]
    assert [header_stamp(m[4]) for m in joint] == [T0, T0 + MS, T0 + 2 * MS]


def test_custom_data_in_metadata_yaml_and_in_the_mcap_record(tmp_path):
    messages = sample_messages(20)
    account = Losses(MS)
    account.topic('/hydraulic_axis/pressure_a', grid=True).grid_lost = 4
    writer = BagWriter(tmp_path / 'bag')
    for topic, type_name in TOPICS.items():
        writer.add_topic(topic, type_name)
    for topic, _, log_time, pub_time, data in messages:
        writer.write(topic, data, log_time, pub_time)
    for key, value in account.custom_data().items():
        writer.set_custom_data(key, value)
    with pytest.raises(BagError, match='must be strings'):
        writer.set_custom_data('k', 3)
    writer.close()
    meta = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text())
    custom = meta['rosbag2_bagfile_information']['custom_data']
    assert set(custom) == {LOSSES_KEY, LOST_KEY}
    assert all(isinstance(v, str) for v in custom.values())   # rosbag2: map<string, string>
    assert custom[LOST_KEY] == '4'
    with open(tmp_path / 'bag' / 'bag_0.mcap', 'rb') as f:
        records = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    inner = yaml.safe_load(records['rosbag2']['serialized_metadata'])
    assert inner['rosbag2_bagfile_information']['custom_data'] == custom
    for path in (tmp_path / 'bag', tmp_path / 'bag' / 'bag_0.mcap'):
        bag = open_bag(path)
        assert bag.custom_data == custom
        lost = bag.losses()
        assert (lost.source, lost.total) == ('recorder', 4)
    text = '\n'.join(format_info(open_bag(tmp_path / 'bag')))
    assert '4 messages LOST' in text and '/hydraulic_axis/pressure_a: 4 lost' in text


def test_a_bag_without_an_account_is_checked_from_its_stamps(tmp_path):
    messages = sample_messages(300)
    # steps 100..104 of every topic never arrived, step 200 of pressure_a neither
    gone = {T0 + k * MS for k in range(100, 105)}
    kept = [m for m in messages if m[3] not in gone and not (
        m[0].endswith('pressure_a') and m[3] == T0 + 200 * MS)]
    write_bag(tmp_path / 'gappy', kept)
    write_bag(tmp_path / 'whole', messages)
    lost = open_bag(tmp_path / 'gappy').losses()
    assert lost.source == 'stamps'
    assert {n: t.grid_lost for n, t in lost.topics.items()} == {
        '/hydraulic_axis/joint_states': 5, '/hydraulic_axis/pressure_a': 6}
    assert lost.topics['/hydraulic_axis/pressure_a'].gaps == [
        (T0 + 99 * MS, T0 + 105 * MS, 5), (T0 + 199 * MS, T0 + 201 * MS, 1)]
    assert open_bag(tmp_path / 'whole').losses().total == 0
    info = subprocess.run([sys.executable, '-m', 'hydraulic_axis.commands', 'info',
                           str(tmp_path / 'gappy')], capture_output=True, text=True, timeout=60)
    assert info.returncode == 0, info.stderr
    assert '11 messages LOST on 2 topic(s)' in info.stdout
    assert 'checked the stamps now' in info.stdout
    assert 'gaps 0.099-0.105 s' in info.stdout
    whole = subprocess.run([sys.executable, '-m', 'hydraulic_axis.commands', 'info',
                            str(tmp_path / 'whole')], capture_output=True, text=True, timeout=60)
    assert 'Losses:            none detected' in whole.stdout


def test_compare_refuses_a_bag_with_gaps(tmp_path):
    from hydraulic_axis.compare.bag_loader import read_bag, write_bag as trace_to_bag
    from hydraulic_axis.compare.loaders import Recording
    import numpy as np

    t = np.arange(0.0, 0.5, 0.001)
    signals = {'p_a': 10.0 + t, 'p_b': 5.0 - t, 'x': 0.1 * t}
    trace_to_bag(Recording(t=t, signals=signals, source='made'), tmp_path / 'whole')
    assert read_bag(tmp_path / 'whole').t.size == t.size
    keep = np.ones(t.size, dtype=bool)
    keep[250:253] = False
    gappy = Recording(t=t[keep], signals={k: v[keep] for k, v in signals.items()}, source='made')
    trace_to_bag(gappy, tmp_path / 'gappy')
    with pytest.raises(UserError, match='refusing to judge a recording with gaps: 9 messages '
                       'LOST'):
        read_bag(tmp_path / 'gappy')
    out = subprocess.run([sys.executable, '-m', 'hydraulic_axis.commands', 'compare',
                          str(tmp_path / 'gappy')], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2, out.stderr
    assert 'refusing to judge' in out.stderr and 'Traceback' not in out.stderr
    assert os.path.isdir(tmp_path / 'gappy')


def test_a_first_sequence_number_above_one_counts_the_ones_before_as_lost():
    t = TopicLosses()
    t.observe_sequence([41, 42, 43])      # a volatile writer's first is 1: 40 missed
    t.observe_sequence([44, 46])
    assert (t.leading_sequence, t.sequence_lost, t.lost, t.first_sequence) == (40, 41, 41, 41)
    whole = TopicLosses()
    whole.observe_sequence([1, 2, 3])
    assert (whole.leading, whole.lost) == (0, 0)
    paused = TopicLosses()
    paused.interrupt()                    # started paused: what came before is not missing
    paused.observe_sequence([500, 501])
    state = TopicLosses()
    state.joined_late()                   # transient local (/clock): by design
    state.observe_sequence([7])
    assert paused.lost == state.lost == 0


def test_a_first_stamp_after_the_plants_first_counts_the_steps_before_as_lost():
    account = Losses(MS, origin=0)        # simulated clock: the plant's first step is at 0
    late = account.topic('/ns/pressure_a', grid=True)
    late.observe_stamps([k * MS for k in range(40, 300)], MS)
    whole = account.topic('/ns/joint_states', grid=True)
    whole.observe_stamps([k * MS for k in range(0, 300)], MS)
    flows = account.topic('/ns/flow_a')   # no header: the grid does not apply
    flows.observe_sequence([1, 2])
    assert (late.leading_grid, late.grid_lost, late.lost) == (40, 40, 40)
    assert (whole.lost, flows.lost, account.total) == (0, 0, 40)
    lines = account.describe()
    assert lines[0].startswith('40 messages LOST on 1 topic(s)')
    assert "the first 40 missing (first stamp 0.040 s after the plant's first)" in lines[1]
    back = Losses.from_json(account.to_json())
    assert back.origin == 0 and back.total == 40 and back.describe() == lines
    replayed = account.topic('/ns/pressure_b', grid=True)   # stamps on another clock
    replayed.observe_stamps([T0 + k * MS for k in range(40, 50)], MS)
    assert replayed.lost == 0 and account.total == 40
    realtime = Losses(MS)                 # real time: the plant's first stamp is not known
    t = realtime.topic('/ns/pressure_a', grid=True)
    t.observe_stamps([T0 + k * MS for k in range(40, 50)], MS)
    assert realtime.total == 0
