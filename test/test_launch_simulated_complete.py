# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The launch files under the simulated clock lose nothing: every bag is complete from step 0.

What launch/lab_bench.launch.py and launch/two_axes.launch.py start with ``clock_mode:=
simulated``, as separate processes with the parameters the launch files give them (the
constant ones read from the launch file itself), in the order that lost data before the plant
held time for its recorder: the recorder and the valve node up first (the valve node starts
once the plant and the recorder subscribe to valve_command), the plant last, as on a first
start after install where the plant is the slowest to come up. The recorder then sees the
plant's outputs only at its next topic discovery (every 0.25 s), while the valve node answers
/clock at once. Each bag must hold every step of every output from t = 0 (valve_state: every
step but the last) and its loss account none. The real ``ros2 launch`` runs of the same files
are in the tests of the ROS tools, where they are installed.

In real time the same order, with a recorder that looks for new topics only every few seconds:
the valve program must not start before the bag records every output (the plant's
``sync_min_subscribers`` holds its first step and its ``valve_command`` subscription).
"""

import ast
from pathlib import Path
import re
import signal

import numpy as np

from hydraulic_axis.bag import open_bag
from hydraulic_axis.bag.losses import header_stamp
from hydraulic_axis.testing import isolated_domain, NodeProcess, wait_for

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config'
LAB_BENCH = ROOT / 'launch' / 'lab_bench.launch.py'
START = 90.0
STEPPED = ('joint_states', 'pressure_a', 'pressure_b')
STEP_NS = 1_000_000


def launch_constants(executable):
    """The constant parameters lab_bench.launch.py gives ``executable`` (its dict literals)."""
    tree = ast.parse(LAB_BENCH.read_text())
    for call in ast.walk(tree):
        if not (isinstance(call, ast.Call) and getattr(call.func, 'id', None) == 'Node'):
            continue
        keywords = {k.arg: k.value for k in call.keywords}
        if ast.literal_eval(keywords['executable']) != executable:
            continue
        out = {}
        for item in keywords['parameters'].elts:
            if isinstance(item, ast.Dict):
                for key, value in zip(item.keys, item.values):
                    if isinstance(value, ast.Constant):
                        out[ast.literal_eval(key)] = value.value
        return out
    raise AssertionError(f'{executable} not in {LAB_BENCH}')


def ros_args(namespace, parameters, params_file=None):
    args = ['-r', f'__ns:={namespace}']
    if params_file is not None:
        args += ['--params-file', str(params_file)]
    for name, value in parameters.items():
        text = ('true' if value else 'false') if isinstance(value, bool) else str(value)
        args += ['-p', f'{name}:={text}']
    return args


def start_axis_without_plant(procs, env, tmp_path, ns, simulated=True, recorder=None):
    axis = ns.strip('/')
    procs[f'{axis}_recorder'] = NodeProcess('recorder_node', env=env, log_dir=tmp_path / axis,
                                            ros_args=ros_args(ns, {
                                                **launch_constants('recorder_node'),
                                                'output': str(tmp_path / f'bag_{axis}'),
                                                'use_sim_time': simulated,
                                                **(recorder or {})}))
    procs[f'{axis}_valve'] = NodeProcess('valve_command_node', env=env, log_dir=tmp_path / axis,
                                         ros_args=ros_args(ns, {
                                             **launch_constants('valve_command_node'),
                                             'use_sim_time': simulated}))
    wait_for(lambda: f'recording {ns}/valve_command' in procs[f'{axis}_recorder'].output(),
             START, what=f'the recorder of {ns} recording valve_command')


def start_plant(procs, env, tmp_path, ns, owner, followers, clock_mode='simulated'):
    axis = ns.strip('/')
    (tmp_path / axis).mkdir(exist_ok=True)
    procs[f'{axis}_plant'] = NodeProcess('plant_node', env=env, log_dir=tmp_path / axis,
                                         ros_args=ros_args(ns, {
                                             **launch_constants('plant_node'),
                                             'clock_mode': clock_mode, 'clock_owner': owner,
                                             'clock_followers': followers},
                                             CONFIG / 'paper_simulation.yaml'))


def finish(procs):
    """As the launch ends: the valve programs end, then SIGINT to each axis's plant and, once it
    has exited, its recorder, one process at a time as two_axes.launch.py stops them (two
    participants torn down at the same moment can deadlock in Fast DDS 2.14: a plant signalled
    together with the others once hung in its teardown here)."""
    for name, proc in procs.items():
        if name.endswith('_valve'):
            assert proc.wait(timeout=START) == 0, proc.output()
    order = sorted((name for name in procs if not name.endswith('_valve')),
                   key=lambda name: (name.rsplit('_', 1)[0], name.endswith('_recorder')))
    for name in order:
        procs[name].process.send_signal(signal.SIGINT)
        assert procs[name].wait(timeout=30) == 0, (name, procs[name].output())


def check_complete(bag_dir, ns, recorder_log):
    bag = open_bag(bag_dir)
    names = [f'{ns}/{topic}' for topic in (*STEPPED, 'valve_state')]
    data = bag.read_topics(names)
    stamps = {name: np.array([header_stamp(d) for d in data[name].data]) for name in names}
    n = stamps[f'{ns}/joint_states'].size
    assert n > 3000, (ns, n)   # the valve program: 3 s of simulated time and its hold time
    for name in names:
        expected = n - 1 if name.endswith('valve_state') else n
        assert stamps[name].size == expected, (name, stamps[name][:3], expected)
        assert np.array_equal(stamps[name], np.arange(expected) * STEP_NS), (
            name, stamps[name][:5])
    for topic in ('flow_a', 'flow_b'):
        assert bag.topics[f'{ns}/{topic}'].count == n, topic
    # /clock (transient local, depth 1) may lose one at full speed by design (doc/ros.md, "The
    # simulated clock without loss"); every other topic must be whole
    account = bag.losses()
    others = account.subset([name for name in bag.topics if name != '/clock'])
    assert account.source == 'recorder' and others.total == 0, account.describe()
    assert 'losses: ' in recorder_log


def test_lab_bench_simulated_bag_is_complete_from_step_0(tmp_path):
    procs = {}
    (tmp_path / 'hydraulic_axis').mkdir()
    with isolated_domain() as env:
        try:
            start_axis_without_plant(procs, env, tmp_path, '/hydraulic_axis')
            start_plant(procs, env, tmp_path, '/hydraulic_axis', True, 0)
            finish(procs)
        finally:
            for proc in procs.values():
                proc.stop()
    check_complete(tmp_path / 'bag_hydraulic_axis', '/hydraulic_axis',
                   procs['hydraulic_axis_recorder'].output())


def test_two_axes_simulated_bags_are_complete_from_step_0(tmp_path):
    """two_axes.launch.py: axis 1 owns /clock (clock_followers 1), axis 2 follows."""
    procs = {}
    with isolated_domain() as env:
        try:
            for ns in ('/axis_1', '/axis_2'):
                (tmp_path / ns.strip('/')).mkdir()
                start_axis_without_plant(procs, env, tmp_path, ns)
            start_plant(procs, env, tmp_path, '/axis_1', True, 1)
            wait_for(lambda: 'simulated time held' in procs['axis_1_plant'].output(), START,
                     what='the clock owner holding time')
            start_plant(procs, env, tmp_path, '/axis_2', False, 0)
            finish(procs)
        finally:
            for proc in procs.values():
                proc.stop()
    for ns in ('/axis_1', '/axis_2'):
        axis = ns.strip('/')
        check_complete(tmp_path / f'bag_{axis}', ns, procs[f'{axis}_recorder'].output())


def test_lab_bench_realtime_program_starts_once_every_output_is_recorded(tmp_path):
    """Real time, the plant last and a recorder that looks for topics every 4 s: the recorder
    has ``valve_command`` long before the plant's outputs. The plant waits for it before its
    first step and before it subscribes to ``valve_command``; the valve node, waiting for the
    plant and the recorder there, starts its program only then, so every output is in the bag
    from before the program's first edge. (Before, the program started as soon as the plant
    subscribed, and the bag began up to 4 s later: after the first edge.)"""
    procs = {}
    ns = '/hydraulic_axis'
    (tmp_path / 'hydraulic_axis').mkdir()
    with isolated_domain() as env:
        try:
            start_axis_without_plant(procs, env, tmp_path, ns, simulated=False,
                                     recorder={'discovery_period': 4.0})
            start_plant(procs, env, tmp_path, ns, True, 0, clock_mode='realtime')
            finish(procs)
        finally:
            for proc in procs.values():
                proc.stop()
    plant_log = procs['hydraulic_axis_plant'].output()
    assert 'waiting for 1 subscriber(s) of every output' in plant_log, plant_log
    assert re.search(r'every output has 1 subscriber\(s\) after [\d.]+ s: stepping', plant_log)
    valve_log = procs['hydraulic_axis_valve'].output()
    start = float(re.search(r'program started at t = ([\d.]+) s', valve_log).group(1))
    edge = float(re.search(r'ValveProgram\(.*; edges ([\d.e+-]+) s', valve_log).group(1))
    bag = open_bag(tmp_path / 'bag_hydraulic_axis')
    names = [f'{ns}/{topic}' for topic in (*STEPPED, 'valve_state')]
    data = bag.read_topics(names)
    for name in names:
        stamps = np.array([header_stamp(d) for d in data[name].data])
        assert stamps.size > 3000, (name, stamps.size)
        # the first edge comes 1 s (start_delay) after the start: the bag holds what came
        # before it (the plant's first step may follow the start by a fraction of a step)
        assert stamps[0] * 1e-9 < start + edge, (name, stamps[0] * 1e-9, start, edge)
        assert np.all(np.diff(stamps) > 0), name
