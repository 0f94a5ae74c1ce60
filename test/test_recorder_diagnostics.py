# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The recorder's /diagnostics against a real recorder_node and publisher over DDS."""

import json
import subprocess
import sys

from diagnostic_msgs.msg import DiagnosticArray
import yaml

from hydraulic_axis.bag import open_bag
from hydraulic_axis.ros.diagnostics import level, OK, values, WARN
from hydraulic_axis.testing import isolated_domain, NodeProcess, Observer

LOAD_PUBLISHER = ['-m', 'hydraulic_axis.testing.traffic']   # the deterministic load publisher
NS = '/recorder_diag_test'
START = 60.0
LIVE = 120.0   # [s] liveness bound on a loaded machine (not a measurement)
NAME = 'recorder: recording'


def _status(msg):
    found = [s for s in msg.status if s.name == NAME]
    return found[0] if found else None


def _reports(obs):
    return [s for s in map(_status, obs.values('/diagnostics')) if s is not None]


def test_counts_match_the_bag_and_a_grid_gap_is_a_loss(tmp_path):
    bag = tmp_path / 'bag'
    with isolated_domain() as env, Observer(namespace=NS) as obs:
        obs.subscribe('/diagnostics', DiagnosticArray)
        rec = NodeProcess('recorder_node', env=env, log_dir=tmp_path, ros_args=[
            '-r', f'__ns:={NS}', '-p', f'output:={bag}'])
        with rec:
            first = obs.wait_for('/diagnostics', lambda m: _status(m) is not None,
                                 timeout=START, what='a recorder report')
            publisher = subprocess.run(
                [sys.executable, *LOAD_PUBLISHER, '--namespace', NS, '--count', '1000',
                 '--rate', '1000', '--skip', '100-104,500'],
                env=env, capture_output=True, text=True, timeout=LIVE)
            assert publisher.returncode == 0, publisher.stderr
            published = json.loads(publisher.stdout.strip().splitlines()[-1])['published']
            total = sum(published.values())
            final = obs.wait_for(
                '/diagnostics', lambda m: _status(m) is not None
                and int(values(_status(m))['messages written total']) == total
                and int(values(_status(m))['messages lost total']) == 24,
                timeout=LIVE, what='a report of every message and the losses')
            assert rec.stop() == 0, rec.output()
    start = values(_status(first))
    assert level(_status(first)) == OK and int(start['messages written total']) == 0
    assert float(start['free disk [B]']) > 0
    status = _status(final)
    assert status.hardware_id == NS.strip('/')
    v = values(status)
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['message_count'] == total == int(v['messages written total'])
    assert open_bag(bag).losses().total == 24
    assert int(v['lost: stamp grid']) == 24 and int(v['lost: middleware']) == 0
    assert int(v['topics']) == len(published)
    assert int(v['bytes written [B]']) > 0
    reports = _reports(obs)
    assert sum(int(values(s)['messages lost']) for s in reports) == 24
    assert sum(int(values(s)['messages written']) for s in reports) == total
    lossy = [s for s in reports if int(values(s)['messages lost'])]
    assert lossy and all(level(s) >= WARN and 'messages lost' in s.message for s in lossy)
