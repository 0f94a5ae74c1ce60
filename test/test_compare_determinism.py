# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Issue 8 item 5: three simulated-clock runs of the experiment give identical report.json."""

import json
import subprocess

import pytest

from hydraulic_axis.bag import open_bag
from hydraulic_axis.ros.processes import executable

pytestmark = pytest.mark.compat   # make test-compat (with the quick modules)

CLI = executable('hydraulic-axis')
RUNS = 3


def _run(out):
    result = subprocess.run([CLI, 'run', '--clock', 'simulated', '--out', str(out)],
                            capture_output=True, text=True, timeout=300,
                            stdin=subprocess.DEVNULL)
    assert result.returncode in (0, 1), result.stdout + result.stderr
    # every node ends without waiting: the recorder's readers are gone before its process is,
    # so the valve node's flush at exit is not left waiting for their acknowledgements
    valve_log = (out / 'logs' / 'valve_command_node.log').read_text()
    assert 'not acknowledged' not in valve_log, valve_log
    return json.loads((out / 'report.json').read_text())


def _numbers(report):
    """Everything in report.json that is a result (not a path): features, events, traces."""
    return {'columns': [{'features': {name: {k: v for k, v in row.items()}
                                      for name, row in col['features'].items()},
                         'events': col['events'], 'pass': col['pass']}
                        for col in report['columns']]}


def test_three_simulated_runs_give_identical_reports(tmp_path):
    reports = [_run(tmp_path / f'run{i}') for i in range(RUNS)]
    first = reports[0]
    assert first['events']['simulation']['edge_from'] == 'valve'
    # the applied edge on the plant's clock: the valve programme opens at 1 s of plant time
    assert first['events']['simulation']['t_open_s'] == 1.0
    assert not any('RECEPTION' in note for note in first['notes'])
    for i, report in enumerate(reports[1:], start=1):
        assert _numbers(report) == _numbers(first), f'run {i} differs from run 0'
    # nothing lost by the recorder either: every run holds every plant step of every topic
    counts = []
    for i in range(RUNS):
        bag = open_bag(tmp_path / f'run{i}' / 'bag')
        counts.append({name: info.count for name, info in bag.topics.items()
                       if name != '/clock'})
    assert counts[1] == counts[0] and counts[2] == counts[0], counts
