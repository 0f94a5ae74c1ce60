# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The plant node itself: construction, parameters, services, the stepping thread, statistics.

:class:`PlantNode` combines the parts of the package: :class:`ParameterCallbacks`
(parameters.py), :class:`CommandInput` (commands.py), :class:`RealtimeLoop` (realtime.py) and
:class:`LockstepLoop` (lockstep.py); :func:`main` is the ``plant_node`` executable.
"""

import contextlib
import gc
import json
import time

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from hydraulic_axis.errors import UserError
from hydraulic_axis.model import PARAM_SPECS, ParamError, Params, Plant
from hydraulic_axis.model.jit import without_blas
from hydraulic_axis.model.warm import loaded_overloads
from hydraulic_axis.nodes.plant.commands import CommandInput
from hydraulic_axis.nodes.plant.constants import STEP, WARM_STEPS
from hydraulic_axis.nodes.plant.frames import OutputFrames, OutputPublishers, step_publisher
from hydraulic_axis.nodes.plant.health import PlantHealth
from hydraulic_axis.nodes.plant.lockstep import LockstepLoop
from hydraulic_axis.nodes.plant.parameters import (ALL_PARAMETERS, NODE_PARAMETERS,
                                                   ParameterCallbacks, PRESSURE_FRAME_PARAMETERS)
from hydraulic_axis.nodes.plant.realtime import RealtimeLoop
from hydraulic_axis.nodes.plant.stats import StepStats
from hydraulic_axis.nodes.plant.tap import tapped
from hydraulic_axis.ros.diagnostics import Status
from hydraulic_axis.ros.interface import (CLOCK, CLOCK_LOCKSTEP, CLOCK_QOS, clock_qos, COMMAND_QOS,
                                          FLOW_A, FLOW_B, JOINT_STATES, OUTPUT_DEPTH, output_qos,
                                          PRESSURE_A, PRESSURE_B, SENSOR_TOPICS, STATISTICS_QOS,
                                          STEP_STATISTICS, SUPPLY_PRESSURE, VALVE_COMMAND,
                                          VALVE_STATE)
from hydraulic_axis.ros.node_main import SteppingNodeMain, SteppingThread
from hydraulic_axis.ros.parameters import declare
from hydraulic_axis.ros.util import (ManualCallbackGroup, set_fifo_priority, set_timer_slack,
                                     SubscriptionWaiter, Throttled)


NO_CONTROLLER = ('', 'none')   # values of the controller parameter that compose none


class PlantNode(ParameterCallbacks, CommandInput, RealtimeLoop, LockstepLoop, SteppingThread,
                Node):
    """The hydraulic axis as a ROS 2 node; see the module docstring for modes and timing."""

    def __init__(self, **kwargs):
        super().__init__('plant', **kwargs)
        self._declaring = True
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        values = declare(self, ALL_PARAMETERS)
        self._declaring = False
        self._flat = {spec.name: values[spec.name] for spec in PARAM_SPECS}
        try:
            params = Params.from_flat(self._flat)
        except ParamError as exc:
            raise UserError(f'parameters of node plant: {exc}') from None
        p = {spec.name: values[spec.name] for spec in NODE_PARAMETERS}
        period = p['sync_period'] / STEP
        if abs(period - round(period)) > 1e-6:
            raise UserError(f'sync_period: expected a multiple of {STEP:g} s, '
                            f'got {p["sync_period"]:g}')
        self.simulated = p['clock_mode'] == 'simulated'
        self.sync_steps = int(round(period))
        # flow control window: the output history depth, in whole sync periods
        self.ack_steps = max(OUTPUT_DEPTH['simulated'] // self.sync_steps, 1) * self.sync_steps
        self.clock_owner = p['clock_owner'] or not self.simulated
        self._followers = p['clock_followers']
        self._rtf = p['real_time_factor']
        self._timeout_ns = int(p['command_timeout'] * 1e9)
        self._frame_id = p['frame_id']
        self._pressure_frames = {topic: p[name] for name, topic in
                                 PRESSURE_FRAME_PARAMETERS.items()}
        self._atmospheric_pressure = p['atmospheric_pressure']
        self._sync_timeout = p['sync_timeout']
        self._sync_min = p['sync_min_publishers']
        self._sync_min_subs = p['sync_min_subscribers']
        self._spin_margin_ns = int(p['spin_margin'] * 1e9)
        self.stats_file = p['stats_file']
        # steps to publish before the loop ends by itself (stop_after; 0: no end)
        self._end_steps = (int(round(p['stop_after'] / STEP)) + 1 if p['stop_after'] > 0
                           else 2 ** 62)
        self._priority = p['thread_priority']
        self._max_catch_up_ns = int(round(p['max_catch_up'] * 1e9))

        Plant(params, STEP).step(0.0)  # load or compile the model kernel before timing starts
        self.plant = Plant(params, STEP)
        self._pending_params = None
        self._reset_requested = False
        self._frames_changed = False
        self._dirty = False  # set after any of the three above: the step loop looks at them
        self._rebase = False
        self._init_stepping('plant_step', 'step loop')

        qos = output_qos(p['clock_mode'])
        self.pub_joint = self.create_publisher(JointState, JOINT_STATES, qos)
        self.pub_pa = self.create_publisher(FluidPressure, PRESSURE_A, qos)
        self.pub_pb = self.create_publisher(FluidPressure, PRESSURE_B, qos)
        self.pub_qa = self.create_publisher(Float64, FLOW_A, qos)
        self.pub_qb = self.create_publisher(Float64, FLOW_B, qos)
        self.pub_valve = self.create_publisher(JointState, VALVE_STATE, qos)
        # the step loop's account, once, as the plant stops (publish_statistics)
        self.pub_statistics = self.create_publisher(DiagnosticStatus, STEP_STATISTICS,
                                                    STATISTICS_QOS)
        self._valve_last = [None, 0, 0.0]
        self.tap = None   # OutputTap of an in-process recorder (attach_tap)
        self._quiet = frozenset()   # outputs without subscribers (_check_subscribers)
        self.pub_sensed = None
        if params.sensor.model != 'none':
            self.pub_sensed = tuple(self.create_publisher(FluidPressure, name, qos)
                                    for name in SENSOR_TOPICS)
        self.pub_ps = None
        if params.supply.mode == 'pump':
            self.pub_ps = self.create_publisher(FluidPressure, SUPPLY_PRESSURE, qos)
        self.pub_clock = self.pub_lockstep = self.sub_lockstep = self.sub_clock = None
        if self.simulated and self.clock_owner:
            # every /clock of a flow-control window stays in the history until acknowledged
            # (one more: the next sync point's goes out before the wait)
            self.pub_clock = self.create_publisher(
                Clock, CLOCK, clock_qos(self.ack_steps // self.sync_steps + 1))
            self.sub_lockstep = self.create_subscription(
                Clock, CLOCK_LOCKSTEP, lambda msg: None, COMMAND_QOS,
                callback_group=ManualCallbackGroup(), raw=True)
        elif self.simulated:
            self.pub_lockstep = self.create_publisher(Clock, CLOCK_LOCKSTEP, COMMAND_QOS)
            self.sub_clock = self.create_subscription(
                Clock, CLOCK, lambda msg: None, CLOCK_QOS,
                callback_group=ManualCallbackGroup(), raw=True)
            self._clock_waiter = SubscriptionWaiter(self.sub_clock, self.context)
        self._clock_seen = -1
        self._command_group = ManualCallbackGroup()
        self.sub_command = self.create_subscription(
            Float64, VALVE_COMMAND, lambda msg: None, COMMAND_QOS,
            callback_group=self._command_group)
        self._take = self.sub_command.handle.take_message
        self._waiter = SubscriptionWaiter((self.sub_command, self.sub_lockstep), self.context)
        self.create_service(Trigger, '~/reset', self._on_reset)

        self._joint_name = p['joint_name']
        self.frames = OutputFrames(self._frame_id, self._joint_name, self.pub_ps is not None,
                                   self._pressure_frames, self._atmospheric_pressure,
                                   self.pub_sensed is not None)
        self.stats = StepStats()
        self.counts = dict(commands=0, ignored=0, clamped=0, watchdog=0, sync_timeouts=0,
                           ack_timeouts=0, resets=0, bad_outputs=0)
        logger = self.get_logger()   # repeated warnings, one Throttled per kind
        self._warn_ignored, self._warn_ack, self._warn_sync = (
            Throttled(logger), Throttled(logger), Throttled(logger))
        self.ack_stats = dict(waits=0, wait_total_ns=0, wait_max_ns=0, sync_wait_total_ns=0)
        self._command = 0.0
        self._last_command_ns = None
        self._start_ns = 0
        self._clamping = False
        self._watchdog_active = False
        self.health = PlantHealth(self)   # /diagnostics, 1 Hz steady clock
        self._ready_overloads = None
        self.composed = None   # ComposedController: a controller node in this process
        if p['controller'] not in NO_CONTROLLER:
            self._compose(p['controller'])

    def _ready(self):
        """In the stepping thread, before its first step: warm the step path, say "plant ready".

        "Ready" means the loop is hot: the model's kernels are compiled or loaded (a scratch
        copy of the plant steps :data:`WARM_STEPS` times, so that no kernel is compiled or
        loaded, and no code or data is touched for the first time, in the first steps; the
        statistics count kernels compiled or loaded afterwards as ``jit_after_ready``) and
        the real-time loop's first deadline is set after this line.
        """
        scratch = Plant(self.plant.params, STEP)
        for k in range(WARM_STEPS):
            scratch.step(1.0 if k % 50 < 25 else -1.0)
        scratch.sample()
        self._ready_overloads = loaded_overloads()
        params = self.plant.params
        role = '' if self.clock_owner else ', following the /clock of another plant'
        mode = (f'simulated clock (sync every {self.sync_steps} steps, real_time_factor '
                f'{self._rtf:g}{role})' if self.simulated else 'real time')
        self.get_logger().info(f'plant ready: 1 kHz, {mode}, supply {params.supply.mode}')

    def _compose(self, spec):
        """Build the controller node ``spec`` in this process (``controller`` parameter).

        The plant takes its commands from it alone, in memory: its ``valve_command``
        subscription is removed (:mod:`hydraulic_axis.nodes.plant.composed_controllers`).
        """
        from hydraulic_axis.nodes.plant.composed_controllers import ComposedController

        self.composed = ComposedController(self, spec)
        self.destroy_subscription(self.sub_command)
        self.sub_command = None
        self._take = lambda msg_type, raw: None
        self._waiter = SubscriptionWaiter(self.sub_lockstep, self.context)
        self.get_logger().info(
            f'controller {spec} composed (node {self.composed.node.get_name()}): joint_states '
            f'and /clock reach it in memory, its valve_command the plant; valve_command from '
            f'other publishers is not taken')

    @property
    def thread_priority(self):
        """The SCHED_FIFO priority the stepping thread asks for (0: none; always 0 under the
        simulated clock, which runs as fast as it can rather than on time)."""
        return 0 if self.simulated else self._priority

    @property
    def composed_nodes(self):
        """Nodes built in this process beside the plant (for the process's executor)."""
        return [self.composed.node] if self.composed is not None else []

    # --- services ---------------------------------------------------------------------

    def _on_reset(self, request, response):
        self._reset_requested = True
        self._dirty = True
        response.success = True
        response.message = 'plant back to its initial state from the next step'
        return response

    # --- messages ---------------------------------------------------------------------

    def _publisher(self):
        """``publish(sample, sec, nanosec) -> bool``: all outputs of one step, raw CDR.

        Returns False (nothing published) for a non-finite output. Call it only while the
        publisher handles are held (see :meth:`_hold_handles`).
        """
        pubs = OutputPublishers(joint_states=self.pub_joint, pressure_a=self.pub_pa,
                                pressure_b=self.pub_pb, flow_a=self.pub_qa, flow_b=self.pub_qb,
                                supply=self.pub_ps, valve_state=self.pub_valve,
                                sensed=self.pub_sensed)
        return step_publisher(self.frames, pubs, self.counts, self._valve_last,
                              _spool_jumps(self.plant.params), self.tap, self._quiet)

    def _check_subscribers(self, t_ns=None):
        """Update the outputs without a subscriber (``_quiet``); True when the set changed.

        ``t_ns``: the plant time of a look while stepping, whose changes are logged (None: the
        first look, before the first step).

        Called by the real-time loop every :data:`SUBSCRIBER_CHECK_STEPS` steps and by the
        simulated-clock loop at the first sync point that many steps after the last: an output
        nobody subscribes to is not handed to the middleware (the lazy publishing of ROS
        drivers), so a subscriber that appears gets its first message at most that many steps
        (or one sync period) after it matched, as if discovery had taken that much longer.
        """
        if self.composed is not None:
            self.composed.check_subscribers()
        quiet = frozenset(pub.topic_name.rsplit('/', 1)[-1] for pub in self._acked_publishers
                          if pub.get_subscription_count() == 0)
        if quiet == self._quiet:
            return False
        gone, back = sorted(quiet - self._quiet), sorted(self._quiet - quiet)
        self._quiet = quiet
        if t_ns is not None:   # a change while stepping (not the first look, before it)
            if gone:
                self.get_logger().info(f'no subscriber on {", ".join(gone)} at '
                                       f'{t_ns * 1e-9:.3f} s: not published until one '
                                       'subscribes')
            if back:
                self.get_logger().info(f'{", ".join(back)} subscribed at {t_ns * 1e-9:.3f} s: '
                                       'published from this step')
        return True

    def attach_tap(self):
        """Create and return the :class:`~hydraulic_axis.nodes.plant.tap.OutputTap` of every
        output (and of ``/clock`` and a composed controller's ``valve_command``) for a recorder
        in this process; call it before :meth:`start`.

        The tapped outputs count as subscribed (``sync_min_subscribers``), and the simulated
        clock's flow control waits for the tap's reader as for a reliable DDS reader.
        """
        from hydraulic_axis.nodes.plant.tap import OutputTap

        if self._thread.is_alive():
            raise RuntimeError('attach_tap: the step loop is running already')
        topics = {pub.topic_name.rsplit('/', 1)[-1]: (pub.topic_name, _type_name(pub.msg_type))
                  for pub in self._acked_publishers}
        if self.composed is not None:   # the composed controller's commands
            topics.update(self.composed.tap_topics())
        if self.pub_clock is not None:
            topics[CLOCK] = (self.pub_clock.topic_name, _type_name(Clock))
        topics[STEP_STATISTICS] = (self.pub_statistics.topic_name, _type_name(DiagnosticStatus))
        self.tap = OutputTap(topics, max_backlog=self.ack_steps)
        return self.tap

    def detach_tap(self):
        """Stop feeding the tap (its reader is gone) from the next step on; idempotent."""
        if self.tap is not None:
            self.tap = None
            self._dirty = True

    def _hold_handles(self):
        """Context holding the publisher and subscription handles for the whole step loop.

        The loop calls the raw rclpy handles directly (no per-call ``with handle``); holding
        them here keeps ``destroy_node`` from freeing them while the loop runs.
        """
        stack = contextlib.ExitStack()
        for entity in (*self.publishers(), self.sub_command, self.sub_clock, self.sub_lockstep):
            if entity is not None:
                stack.enter_context(entity.handle)
        return stack

    @property
    def _acked_publishers(self):
        """The outputs whose reliable readers the simulated clock's flow control waits for."""
        control = (self.pub_clock, self.pub_lockstep)
        return [pub for pub in self.publishers() if pub not in control]

    def publishers(self):
        """The node's output publishers (the optional ones only when they exist)."""
        return [pub for pub in (self.pub_joint, self.pub_pa, self.pub_pb, self.pub_ps,
                                self.pub_qa, self.pub_qb, self.pub_valve, self.pub_clock,
                                self.pub_lockstep, *(self.pub_sensed or ()))
                if pub is not None]

    # --- stepping ---------------------------------------------------------------------

    def _between_steps(self):
        """Apply what the executor thread asked for (``_dirty``): parameters, reset, frames."""
        self._dirty = False
        if self._pending_params is not None:
            params, self._pending_params = self._pending_params, None
            self.plant.set_params(params)
        if self._reset_requested:
            self._reset_requested = False
            self.plant.reset()
            self.counts['resets'] += 1
            self.get_logger().info('reset: plant back to its initial state')
        if self._frames_changed:
            self._frames_changed = False
            self.frames = OutputFrames(self._frame_id, self._joint_name, self.pub_ps is not None,
                                       self._pressure_frames, self._atmospheric_pressure,
                                       self.pub_sensed is not None)

    def _run_loop(self):
        """The stepping thread (:class:`~hydraulic_axis.ros.node_main.SteppingThread`)."""
        set_timer_slack()
        if not self.simulated:
            set_fifo_priority(self._priority, self.get_logger(), 'stepping thread')
        # Everything allocated so far (rclpy, numpy, numba, ...) is moved out of the collector's
        # reach: a full collection would otherwise stall a step for many periods. No collection
        # first: after the start-up there is nothing for it to free, and it would only delay the
        # first step (the figures: doc/ros.md, "Where the time goes").
        gc.freeze()
        with self._hold_handles():
            if self.simulated:
                self._run_simulated()
            else:
                self._run_realtime()

    def _ended(self):
        self.get_logger().info(f'stop_after: the step at {(self._end_steps - 1) * STEP:g} s '
                               f'is published; stopping')

    def _bad_output(self):
        self.get_logger().error('model produced a non-finite output: not published, '
                                'plant reset')
        self.plant.reset()

    def statistics(self) -> dict:
        if self._ready_overloads is not None:
            self.stats.jit_after_ready = loaded_overloads() - self._ready_overloads
        out = self.stats.summary()
        out.update(self.counts)
        out['clock_mode'] = 'simulated' if self.simulated else 'realtime'
        out['simulated_time_s'] = self.stats.steps * STEP
        if self.simulated and out['wall_time_s'] > 0:
            out['real_time_factor'] = out['simulated_time_s'] / out['wall_time_s']
        if self.simulated:
            out['clock_owner'] = self.clock_owner
            out['ack_window_steps'] = self.ack_steps
            out['ack_waits'] = self.ack_stats['waits']
            out['ack_wait_total_s'] = self.ack_stats['wait_total_ns'] * 1e-9
            out['ack_wait_max_ms'] = self.ack_stats['wait_max_ns'] * 1e-6
            out['sync_wait_total_s'] = self.ack_stats['sync_wait_total_ns'] * 1e-9
            cpu = self.ack_stats.get('process_cpu_s')
            if cpu:   # the process's CPU time while stepping: what a quiet machine would take
                out['process_cpu_s'] = cpu
                out['cpu_real_time_factor'] = out['simulated_time_s'] / cpu
        if self.composed is not None:
            out.update(self.composed.statistics())
        return out

    def log_statistics(self):
        s = self.statistics()
        text = (f'{s["steps"]} steps in {s["wall_time_s"]:.3f} s wall '
                f'({s["steps_per_s"]:.1f} steps/s); ')
        if self.simulated:
            text += (f'real-time factor {s.get("real_time_factor", 0.0):.1f}, '
                     f'{s["sync_timeouts"]} sync timeouts, flow control waited '
                     f'{s["ack_wait_total_s"]:.3f} s in {s["ack_waits"]} waits (max '
                     f'{s["ack_wait_max_ms"]:.1f} ms, {s["ack_timeouts"]} timeouts); ')
        else:
            text += (f'lateness p50 {s["lateness_p50_us"]:.0f} us, p99 '
                     f'{s["lateness_p99_us"]:.0f} us, max {s["lateness_max_us"]:.0f} us, '
                     f'{s["overruns"]} overruns; ')
            if s['first_second_late_steps'] is not None:
                text += (f'first second after ready: lateness max '
                         f'{s["first_second_lateness_max_us"]:.0f} us, '
                         f'{s["first_second_late_steps"]} steps >= 5 ms late; ')
        if s['jit_after_ready']:
            text += f'{s["jit_after_ready"]} kernels compiled or loaded after ready; '
        text += (f'commands {s["commands"]} accepted, {s["ignored"]} ignored, '
                 f'{s["clamped"]} clamped, watchdog {s["watchdog"]}x')
        self.get_logger().info('statistics: ' + text)
        if self.composed is not None:
            self.get_logger().info(
                f'composed controller {s["controller"]}: {s["controller_commands"]} commands, '
                f'{s["controller_unanswered_clocks"]} /clock without an answer; '
                f'{s.get("controller_statistics", "")}')
        if self.stats_file:
            with open(self.stats_file, 'w') as f:
                json.dump(s, f, indent=2)
        self.publish_statistics(s)

    def publish_statistics(self, s):
        """Publish the account ``s`` (:meth:`statistics`) once on ``step_statistics``.

        A DiagnosticStatus named like the ``/diagnostics`` task (``plant: step loop``), its
        level from the whole run: WARN for late steps or a lateness p99 above 500 us, ERROR
        for time skipped or outputs refused; every entry of ``s`` as a key/value pair (a
        recorder copies them into the bag's custom_data). A tapped recorder gets it in memory.
        """
        status = Status()
        if not self.simulated:
            status.value('late steps', s['late_steps'], warn_above=0)
            status.value('lateness p99', s['lateness_p99_us'], unit='us', warn_above=500.0)
            status.value('time skipped', s['slipped_s'], unit='s', error_above=0.0)
        status.value('bad outputs', s['bad_outputs'], error_above=0)
        msg = DiagnosticStatus(
            level=bytes([status.level]), name=f'{self.get_name()}: step loop',
            message=status.message(), hardware_id=self.health.diagnostics.hardware_id,
            values=[KeyValue(key=key, value=json.dumps(value)) for key, value in s.items()])
        publish = self.pub_statistics.publish
        tap = self.tap.topics.get(STEP_STATISTICS) if self.tap is not None else None
        if tap is not None:   # the step loop's tapped publish, its log time the last step's
            publish = tapped(publish, tap, [self.stats.last_stamp_ns or 0, time.time_ns()])
        publish(serialize_message(msg))


def main(args=None):
    """Run the plant until SIGINT/SIGTERM; exit status EXIT_OK, EXIT_FAILURE if the step loop
    failed, EXIT_USAGE for bad parameters (:mod:`hydraulic_axis.ros.node_main`).

    The executor spins in its own thread and wakes only for service and parameter requests
    and the once-a-second diagnostics report;
    the main thread sleeps on an event set by the signal handlers (or by a failing step loop),
    so no thread but the stepping thread runs Python periodically (a thread preempted while
    holding the GIL would stall the step loop).
    """
    without_blas()   # the kernel uses none: numba's check would import scipy.linalg
    return SteppingNodeMain(PlantNode, 'plant', _finish).run(args)


def _finish(node):
    node.log_statistics()
    return node.publishers() + [node.pub_statistics] + (
        node.composed.publishers() if node.composed else [])


def _type_name(msg_class):
    """``pkg/msg/Type`` of a message class."""
    return f'{msg_class.__module__.split(".")[0]}/msg/{msg_class.__name__}'


def _spool_jumps(params):
    """True when the spool jumps to the command at the step boundary (ideal switching)."""
    model = getattr(params.valve, 'model', None)
    return model == 'ideal' if model is not None else params.valve.time_constant <= 0.0


if __name__ == '__main__':
    raise SystemExit(main())
