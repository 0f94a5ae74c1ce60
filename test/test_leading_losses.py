# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Leading losses for real: a recorder started late against a running plant.

The plant publishes every output from its first step on because a subscriber of each is there
(this test's observer); the recorder, started later, receives first publication sequence numbers
far above 1. Its log, ``hydraulic-axis info`` and ``hydraulic-axis compare`` must report the
messages it missed before its first one like any other loss (compare refuses the bag, status 2).
"""

import subprocess
import sys


from hydraulic_axis.bag import open_bag
from hydraulic_axis.testing import (isolated_domain, NodeProcess, Observer, plant_topics,
                                    start_plant, wait_for)

NS = '/hydraulic_axis'
START = 60.0


def test_a_recorder_started_late_reports_what_it_missed(tmp_path):
    bag_dir = tmp_path / 'late_bag'
    with isolated_domain() as env, Observer() as obs:
        for topic, msg_type in plant_topics().items():
            obs.subscribe(f'{NS}/{topic}', msg_type)
        with start_plant(env, NS, log_dir=tmp_path) as plant:
            obs.wait_for_count(f'{NS}/pressure_a', 300, timeout=START)
            with NodeProcess('recorder_node', env=env, log_dir=tmp_path, ros_args=[
                    '-r', f'__ns:={NS}', '-p', f'output:={bag_dir}']) as recorder:
                # its first pressure_a message, not only its subscription: matching the
                # plant's writer can take longer than the 200 steps below on a loaded machine
                wait_for(lambda: any(line.find(f'{NS}/pressure_a: ') >= 0
                                     and 'before the first received' in line
                                     for line in recorder.output().splitlines()), START,
                         what='the recorder receiving pressure_a (its leading loss logged)')
                obs.clear()
                obs.wait_for_count(f'{NS}/pressure_a', 200, timeout=START)
                assert recorder.stop() == 0, recorder.output()
            log = recorder.output()
            assert plant.stop() == 0, plant.output()
    assert 'messages lost so far' in log and 'before the first received' in log, log
    closing = [line for line in log.splitlines() if 'losses:' in line]
    assert closing and 'LOST' in closing[0] and 'the first' in closing[0], log
    account = open_bag(bag_dir).losses()
    lead = account.topics[f'{NS}/pressure_a']
    assert lead.first_sequence > 300 and lead.leading_sequence == lead.first_sequence - 1
    assert lead.lost >= lead.leading_sequence
    assert account.topics[f'{NS}/flow_a'].leading_sequence > 300   # no header: sequence only

    info = subprocess.run([sys.executable, '-m', 'hydraulic_axis.commands', 'info', str(bag_dir)],
                          capture_output=True, text=True, timeout=120)
    assert info.returncode == 0, info.stderr
    assert 'messages LOST' in info.stdout and f'{NS}/pressure_a:' in info.stdout
    assert f'(first sequence number {lead.first_sequence})' in info.stdout, info.stdout
    compare = subprocess.run([sys.executable, '-m', 'hydraulic_axis.commands', 'compare',
                              str(bag_dir), '--out', str(tmp_path / 'report')],
                             capture_output=True, text=True, timeout=120)
    assert compare.returncode == 2, compare.stdout + compare.stderr
    assert 'refusing to judge a recording with gaps' in compare.stderr
    assert 'the first' in compare.stderr and 'Traceback' not in compare.stderr
