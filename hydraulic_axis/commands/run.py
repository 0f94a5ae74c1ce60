# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``hydraulic-axis run``: the paper's laboratory experiment over ROS 2, recorded and compared.

Starts ``plant_with_recorder`` (the plant node and the recorder node composed into one process,
as rosbag2 composes its recorder: the plant's outputs reach the bag in memory,
:mod:`hydraulic_axis.nodes.plant_with_recorder`) and ``valve_command_node`` in the namespace
``/hydraulic_axis`` of a private ROS domain and lets the valve program run. Under the simulated
clock the plant ends the experiment itself (``stop_after``) and the valve node is stopped after
it; in real time the valve node exits after its program and the plant is stopped (SIGINT). Each
must exit with status 0. The recorded bag is then compared with the measurement data, beside
offline simulations of the other presets (cached, :mod:`hydraulic_axis.compare.cache`).

Exit status: 0 every measured feature within tolerance, 1 some outside (the comparison's verdict),
2 bad input, 3 a node failed to start or died (the others are stopped, the bag is kept), 70 an
internal error (a bug; its traceback is in the run's logs/ directory). Each run without ``--out``
gets a directory of its own, ``runs/<UTC date-time>`` or, for a second run in the same second,
``runs/<UTC date-time>-2`` (``-3``, ...).
"""

import json
import os
from pathlib import Path
import subprocess
import sys
import threading
import time

from hydraulic_axis.errors import EXIT_NODE_FAILURE, EXIT_OK, EXIT_VERDICT, UserError
from hydraulic_axis.outputs import new_run_dir, prepare_out_dir
from hydraulic_axis.ros.conventions import time_ns
from hydraulic_axis.ros.interface import JOINT_STATES

NAMESPACE = '/hydraulic_axis'
#: the processes: the plant with its recorder (``plant_with_recorder``), the valve program
NODES = ('plant_with_recorder', 'valve_command')
START_TIMEOUT = 60.0  # [s] wall time for a node to come up (includes the model's JIT compile)
LOG_TAIL = 15  # lines of a failed node's log shown to the user
VALVE_EXIT_TIMEOUT = 10.0  # [s] for the valve node to exit once its program has ended
# Simulated clock: as fast as possible; the plant's flow control waits for the recorder (in its
# process) and for every reliable subscriber, so nothing can be lost (plant_node.lockstep).
SIMULATED_SPEED = 0.0
# Simulated clock: lockstep every 100 ms (the plant's default is 20 ms). The valve program's
# edges (whole seconds) stay exact; the plant waits for the valve node's answer 5x less often,
# which under load was most of its wall time (bench_plant: sync_wait_total_s).
SIMULATED_SYNC_PERIOD = 0.1
# nice value of the thread that prepares the comparison while the nodes start and run
BACKGROUND_NICE = 10
# SCHED_FIFO, where permitted (else a warning only), for the plant's 1 kHz step loop and the
# valve node's edges in real time
RT_PRIORITY = 50


class NodeFailure(Exception):
    """A node died or did not come up; the message names it and quotes its last log lines."""


def add_params_arguments(parser) -> None:
    """``--preset NAME | --params FILE`` (read by :func:`_params_file`)."""
    source = parser.add_mutually_exclusive_group()
    source.add_argument('--preset', default=None,
                        help='model preset in config/ (default: paper_simulation)')
    source.add_argument('--params', type=Path, default=None,
                        help='model parameter file (ROS params-file YAML)')


def add_arguments(parser) -> None:
    add_params_arguments(parser)
    parser.add_argument('--clock', choices=('realtime', 'simulated'), default='realtime',
                        help='realtime: 1 kHz against the wall clock (default); simulated: the '
                             'plant owns /clock, faster than real time and deterministic')
    parser.add_argument('--duration', type=float, default=None,
                        help='experiment length [s] from the program start (default: the valve '
                             'program plus its closing pause, 3 s for the paper)')
    parser.add_argument('--out', type=Path, default=None,
                        help='output directory (default: runs/<UTC date-time>/, with runs/latest '
                             'pointing at it); must not hold a bag already')
    parser.add_argument('--no-cache', action='store_true',
                        help='simulate the offline columns of the report even if they are in '
                             'the cache (~/.cache/hydraulic_axis, $HYDRAULIC_AXIS_CACHE_DIR)')
    parser.add_argument('--measurement', type=Path, default=None,
                        help="measurement data for the comparison (default: the paper's, "
                             'config/measurements/gregov2010.yaml)')


def run(args) -> int:
    from hydraulic_axis import model, paths
    from hydraulic_axis.model.valve_program import ValveProgram

    params_file = _params_file(args, paths.config_dir())
    # Refuse a bad model file before any process starts; node parameters are the node's to check.
    own = model.load_params(params_file, ignore_unknown=True)
    from hydraulic_axis.compare.measurements import load_measurement
    from hydraulic_axis.compare.loaders import sensor_of
    # the plant integrates the measurement's transducers, so the bag carries sensed pressures
    sensor = load_measurement(args.measurement).sensor
    run_sensor = sensor_of(sensor.in_model(own))
    sensor_args = [arg for name, value in sensor.params().items()
                   for arg in ('-p', f'{name}:={value!r}' if isinstance(value, float)
                               else f'{name}:={value}')]
    program = ValveProgram()
    duration = program.end_time + program.pause if args.duration is None else args.duration
    if not duration > program.end_time:
        raise UserError(f"--duration: expected more than the valve program's end "
                        f'({program.end_time:g} s), got {duration:g}')
    out = _prepare_out_dir(args.out)
    bag_dir = out / 'bag'
    log_dir = out / 'logs'
    log_dir.mkdir(exist_ok=True)
    args._log_dir = log_dir  # where the dispatcher writes an internal error's traceback
    print(f'hydraulic-axis run: {args.clock} clock, parameters {params_file.name}, '
          f'{duration:g} s, output {out}', flush=True)

    started = time.monotonic()
    # the offline columns and the plotting library do not depend on the run: prepared meanwhile
    # (a pump's supply pressure is the one channel of the run's that the comparison filters)
    prepared = _Background(_prepare_comparison, params_file, args.measurement,
                           own.supply.mode == 'pump', not args.no_cache)
    try:
        codes = _run_nodes(args.clock, params_file, bag_dir, log_dir, duration - program.end_time,
                           sensor_args, duration)
    except NodeFailure as exc:
        print(f'hydraulic-axis run: error: {exc}', file=sys.stderr)
        if bag_dir.exists():
            print(f'hydraulic-axis run: what was recorded is kept in {bag_dir}', file=sys.stderr)
        return EXIT_NODE_FAILURE
    wall = time.monotonic() - started
    print(f'nodes stopped after {wall:.1f} s wall time: ' +
          ', '.join(f'{name} exit {code}' for name, code in codes.items()), flush=True)

    from hydraulic_axis.bag import open_bag
    from hydraulic_axis.compare import compare_run
    print('recording losses: ' + '; '.join(open_bag(bag_dir).losses().describe()), flush=True)
    offline, cached = prepared.result()
    if offline:
        from hydraulic_axis.compare.cache import cache_dir
        print(f'offline simulations: {", ".join(column.preset for column in offline)} '
              + (f'(cached in {cache_dir()}; --no-cache simulates them again)' if cached
                 else '(simulated now)'), flush=True)
    report = compare_run(bag_dir, params_file, args.measurement, out, run_sensor=run_sensor,
                         offline=offline)
    print(report.table())
    print(report.summary_line())
    for name in ('bag', 'report.md', 'report.json', 'comparison.png'):
        print(f'wrote {out / name}')
    return EXIT_OK if report.passed else EXIT_VERDICT


class _Background:
    """``fn(*args)`` in a daemon thread; :meth:`result` waits and returns (or raises) it."""

    def __init__(self, fn, *args):
        self._result = self._error = self._tid = None
        self._thread = threading.Thread(target=self._run, args=(fn, args), daemon=True,
                                        name='prepare')
        self._thread.start()

    def _run(self, fn, args):
        self._tid = threading.get_native_id()
        _set_nice(self._tid, BACKGROUND_NICE)  # after the nodes' start-up, which the run waits for
        try:
            self._result = fn(*args)
        except BaseException as exc:  # noqa: B902 - re-raised in the caller's thread
            self._error = exc

    def result(self):
        if self._thread.is_alive() and self._tid is not None:
            _set_nice(self._tid, 0)  # now the run waits for it (permitted as root or with
            #                          CAP_SYS_NICE; otherwise it finishes at its nice value)
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self._result


def _set_nice(tid, value):
    """Nice value of one thread (Linux; ignored where not permitted or not supported)."""
    try:
        os.setpriority(os.PRIO_PROCESS, tid, value)
    except (OSError, AttributeError):
        pass


def _prepare_comparison(params_file, measurement, filtered, use_cache):
    """What the comparison needs whatever the run records: the offline columns (and whether
    they came from the cache), the plotting library with its fonts loaded and, for a run whose
    channels are filtered, the transducer filter."""
    from hydraulic_axis.compare import plot, sensor
    from hydraulic_axis.compare.cache import cached_offline_columns

    plot.warm_up()
    if filtered:
        sensor.preload()
    return cached_offline_columns(params_file, measurement, use=use_cache)


def _params_file(args, config_dir: Path) -> Path:
    if args.params is not None:
        if not args.params.is_file():
            raise UserError(f'--params: no such file: {args.params}')
        return args.params.resolve()
    from hydraulic_axis.model.params import list_presets
    preset = args.preset or 'paper_simulation'
    path = config_dir / f'{preset}.yaml'
    known = list_presets(config_dir)
    if preset not in known or not path.is_file():
        raise UserError(f'--preset: unknown preset {preset!r} (in {config_dir}); known: '
                        f'{", ".join(known)}')
    return path


def _prepare_out_dir(out):
    if out is not None:
        return prepare_out_dir(out, earlier=('bag',))
    runs = Path('runs')
    try:
        out = new_run_dir(runs)
    except OSError as exc:
        raise UserError(f'cannot create a run directory in {runs}: {exc.strerror}') from None
    latest = runs / 'latest'
    if latest.is_symlink() or not latest.exists():
        tmp = runs / f'.latest-{os.getpid()}-{out.name}'
        tmp.symlink_to(out.name)
        os.replace(tmp, latest)
    return out


def _run_nodes(clock, params_file, bag_dir, log_dir, hold_time, plant_args=(), end_s=None):
    from hydraulic_axis.ros.processes import isolated_domain, NodeProcess

    simulated = clock == 'simulated'
    sim_time = ['-p', f'use_sim_time:={"true" if simulated else "false"}']
    common = ['-r', f'__ns:={NAMESPACE}']
    processes = {}
    with isolated_domain() as env:
        try:
            def start(name, executable, ros_args):
                processes[name] = NodeProcess(executable, ros_args=common + ros_args, env=env,
                                              log_dir=log_dir)

            # The processes start first and together (their imports overlap). Nothing can be
            # missed: the recorder takes the plant's outputs in memory from its first step on;
            # under the simulated clock the plant holds time at 0 until the valve node answers
            # /clock, which it does once the plant and the recorder subscribe to valve_command
            # (in real time the valve node waits for the same two subscribers before its program
            # starts). The run's parameters come first, so that a parameter file of the user's
            # wins.
            defaults = log_dir / 'run_parameters.yaml'
            defaults.write_text(
                '/**/plant:\n  ros__parameters:\n'
                f'    sync_period: {SIMULATED_SYNC_PERIOD}\n'
                '/**/recorder:\n  ros__parameters:\n'
                f'    use_sim_time: {"true" if simulated else "false"}\n'
                f'    output: {json.dumps(str(bag_dir))}\n    overwrite: false\n')
            start('plant_with_recorder', 'plant_with_recorder', [
                '--params-file', str(defaults),
                '--params-file', str(params_file), '-p', f'clock_mode:={clock}',
                '-p', f'real_time_factor:={SIMULATED_SPEED}',
                '-p', f'sync_min_subscribers:={1 if simulated else 0}',
                # simulated: the plant ends the experiment itself, at its last step
                '-p', f'stop_after:={end_s if simulated and end_s else 0.0}',
                '-p', f'thread_priority:={RT_PRIORITY}', *plant_args])
            # One process ends at a time: Fast DDS 2.14 can deadlock deleting a participant while
            # it handles the removal of a remote one (ros.util.exit_if_teardown_hangs).
            # Simulated clock: the plant ends itself at stop_after, then the valve node (which
            # holds the valve closed after its program) is stopped. Real time: the valve node
            # exits once its program and hold time are over, then the plant is stopped.
            start('valve_command', 'valve_command_node', sim_time + [
                '-p', f'shutdown_when_done:={"false" if simulated else "true"}',
                '-p', f'hold_time:={hold_time}', '-p', f'thread_priority:={RT_PRIORITY}',
                '-p', 'wait_for_subscribers:=2'])  # the plant and the recorder
            plant = processes['plant_with_recorder']
            valve = processes['valve_command']
            if simulated:
                _wait_simulated(plant, processes)
                codes = {'plant_with_recorder': plant.stop(), 'valve_command': valve.stop()}
            else:
                _follow_realtime(processes)
                try:
                    valve.wait(timeout=VALVE_EXIT_TIMEOUT)
                except subprocess.TimeoutExpired:
                    pass
                codes = {'valve_command': valve.stop(), 'plant_with_recorder': plant.stop()}
        finally:
            for process in processes.values():
                if process.returncode is None:
                    process.stop()
    bad = {name: code for name, code in codes.items() if code != 0}
    if bad:
        raise NodeFailure('; '.join(f'{name} exited with status {code}'
                                    for name, code in bad.items()) + _tails(processes, bad))
    return codes


def _wait_simulated(plant, processes):
    """Simulated clock: wait until the plant has stepped to its ``stop_after`` and exited.

    Nothing in this process joins the ROS graph (the plant's outputs go to the recorder in its
    own process and to no subscriber). The plant's log says when its time starts to run; a plant
    that has not started within :data:`START_TIMEOUT` (its command source never matched) ends
    the run with a node failure.
    """
    from hydraulic_axis.ros.interface import TIME_RUNS

    deadline = time.monotonic() + START_TIMEOUT
    started = False
    while True:
        code = plant.wait_exit(0.02)
        if code is not None:
            if code != 0:
                raise NodeFailure(f'plant_with_recorder died (exit status {code})'
                                  + _tails(processes, {'plant_with_recorder': code}))
            return
        _check_alive(processes, expected_exit={'plant_with_recorder'})
        if not started:
            started = TIME_RUNS in plant.output()
            if not started and time.monotonic() > deadline:
                raise NodeFailure(f'timed out after {START_TIMEOUT:g} s waiting for the '
                                  "plant's simulated time to start" + _tails(processes))


def _follow_realtime(processes):
    """Real time: wait until the valve node has ended its program; show a progress line meanwhile.

    The progress subscription keeps only the newest joint state and is read by hand every
    20 ms, so watching costs nothing at 1 kHz (no executor callback per message).
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from hydraulic_axis.ros.util import rclpy_init

    context = rclpy.Context()
    rclpy_init(context=context)
    observer = executor = None
    try:
        observer = rclpy.create_node('run_observer', namespace=NAMESPACE, context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(observer)
        _show_progress(observer, executor, processes)
    finally:
        if executor is not None:
            executor.shutdown()
        if observer is not None:
            observer.destroy_node()
        rclpy.try_shutdown(context=context)


def _show_progress(observer, executor, processes):
    """The loop of :func:`_follow_realtime`."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    from hydraulic_axis.ros.util import ManualCallbackGroup

    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.BEST_EFFORT)
    sub = observer.create_subscription(JointState, JOINT_STATES, lambda msg: None, qos,
                                       callback_group=ManualCallbackGroup())
    valve = processes['valve_command']
    tty = sys.stdout.isatty()
    t0 = None
    next_line = 0.0
    deadline = time.monotonic() + START_TIMEOUT
    try:
        while valve.alive():
            _check_alive(processes, expected_exit={'valve_command'})
            executor.spin_once(timeout_sec=0.02)  # the valve node exits: stop at once
            with sub.handle:
                taken = sub.handle.take_message(JointState, False)
            if taken is None:
                if t0 is None and time.monotonic() > deadline:
                    raise NodeFailure(f'timed out after {START_TIMEOUT:g} s waiting for the '
                                      "plant's first joint_states" + _tails(processes))
                continue
            stamp = taken[0].header.stamp
            stamp_ns = time_ns(stamp)
            t0 = stamp_ns if t0 is None else t0
            if not tty and time.monotonic() < next_line:
                continue
            next_line = time.monotonic() + 1.0  # a line a second into a log file
            line = (f'  plant time {(stamp_ns - t0) * 1e-9:7.3f} s   '
                    f'x = {taken[0].position[0] * 1e3:6.1f} mm   '
                    f'v = {taken[0].velocity[0]:+.3f} m/s')
            print('\r' + line if tty else line, end='' if tty else '\n', flush=True)
    finally:
        observer.destroy_subscription(sub)
        if tty:
            print()


def _check_alive(processes, expected_exit=()):
    for name, process in processes.items():
        if name not in expected_exit and not process.alive():
            raise NodeFailure(f'{name} died (exit status {process.process.returncode})'
                              + _tails(processes, {name: process.process.returncode}))


def _tails(processes, which=None):
    lines = []
    for name in (which or processes):
        process = processes.get(name)
        if process is None:
            continue
        tail = process.output().splitlines()[-LOG_TAIL:]
        lines.append(f'\n--- last lines of {name} ({process.log_path}):')
        lines.extend('    ' + line for line in tail)
    return ''.join('\n' + line if not line.startswith('\n') else line for line in lines)
