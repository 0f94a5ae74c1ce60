# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""doc/servo.md's composed controller with ``ros2 launch`` under the simulated clock (issue 29,
points 2 and 8).

``ros2 launch hydraulic_axis lab_bench.launch.py clock_mode:=simulated
controller:=position_controller`` as doc/servo.md shows it runs until Ctrl-C (the doc says so):
it is started, interrupted once it records, and ends with status 0 and a closed bag. The recorder
gets every ``/clock`` (it reported ``/clock: 6286 LOST``: the plant's ``/clock`` history of one
was overwritten before the recorder acknowledged it whenever no command round trip paced the
plant), and the composed controller is a node of its own, ``position_controller`` (the launch's
``__node:=plant`` renamed it ``plant`` too: rcl warned "Publisher already registered for node
name: 'plant'"). With ``stop_after:=2.0`` the same launch ends by itself after 2 s of plant time.
"""

import os
from pathlib import Path
import re
import time

import pytest

from hydraulic_axis.bag import open_bag
from hydraulic_axis.testing import isolated_domain
from ros2_tools import skip_reason, Workspace

SKIP = skip_reason()
pytestmark = pytest.mark.skipif(bool(SKIP), reason=SKIP or 'tools installed')

ROOT = Path(__file__).resolve().parents[1]
LINE = ('ros2 launch hydraulic_axis lab_bench.launch.py clock_mode:=simulated '
        'controller:=position_controller')
UP = 240   # [s] the launch up and recording (a cold start compiles the kernels)
NS = '/hydraulic_axis'


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    return Workspace.build(tmp_path_factory.mktemp('ws'), os.environ)


@pytest.fixture
def domain():
    with isolated_domain() as env:
        yield env


def check_bag(out, run_dir):
    """The bag of one launch: closed, nothing lost, every /clock of the steps recorded."""
    assert 'LOST' not in out and 'messages lost' not in out, out
    assert 'Publisher already registered' not in out, out
    assert 'Traceback' not in out, out
    bags = re.findall(r'recorder\]: bag closed: (\S+),', out)
    assert len(bags) == 1 and Path(bags[0]).parent == run_dir, out
    bag = open_bag(bags[0])
    steps = bag.topics[f'{NS}/joint_states'].count
    clocks = bag.topics['/clock'].count
    # /clock at every sync point (20 ms) the plant reached, and the one sent ahead
    assert steps > 0 and clocks >= (steps - 1) // 20 + 1, (steps, clocks)
    assert bag.losses().total == 0
    return bag


def test_servo_md_launch_runs_until_ctrl_c_and_records_every_clock(workspace, domain,
                                                                   tmp_path):
    servo = (ROOT / 'doc' / 'servo.md').read_text()
    assert LINE in servo
    after = servo[servo.index(LINE):]
    assert re.search(r'run until Ctrl-C', after[:1500]), 'doc/servo.md does not say it runs ' \
                                                         'until Ctrl-C'
    command = workspace.start(LINE, tmp_path, domain)
    try:
        command.wait_for_output(r'simulated time runs from', UP)
        command.wait_for_output(r'recording /hydraulic_axis/joint_states', UP)
        # the nodes of one process share one participant and reach the graph with its
        # ros_discovery_info: a fresh CLI process may list them before it has all of them
        # (once it listed only the recorder); asked again until it lists the three
        deadline = time.monotonic() + UP
        while True:
            names = workspace.run('ros2 node list', tmp_path, domain, 60)
            nodes = names.output.split()
            wanted = (f'{NS}/plant', f'{NS}/position_controller', f'{NS}/recorder')
            if all(n in nodes for n in wanted) or time.monotonic() > deadline:
                break
            time.sleep(1.0)
        assert f'{NS}/position_controller' in nodes, names.output
        assert nodes.count(f'{NS}/plant') == 1, names.output
    finally:
        result = command.interrupt(timeout=60)
    out = result.output
    assert result.returncode == 0, out
    assert not result.leftover, out
    assert re.search(r'\[hydraulic_axis\.position_controller\]', out), out
    check_bag(out, tmp_path)


def test_the_composed_launch_with_stop_after_ends_by_itself(workspace, domain, tmp_path):
    result = workspace.run(f'{LINE} stop_after:=2.0', tmp_path, domain, UP * 2)
    out = result.output
    assert result.returncode == 0, out
    assert not result.leftover, out
    bag = check_bag(out, tmp_path)
    assert bag.topics[f'{NS}/joint_states'].count == 2001   # steps 0 .. 2.000 s
    assert bag.topics['/clock'].count == 101                 # sync points 0 .. 2.000 s
