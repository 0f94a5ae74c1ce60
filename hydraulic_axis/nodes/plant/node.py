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
from std_srvs.srv import Trigger

from hydraulic_axis.errors import UserError
from hydraulic_axis.model import PARAM_SPECS, ParamError, Params
from hydraulic_axis.model.jit import without_blas
from hydraulic_axis.model.multi_axis import MultiAxisPlant
from hydraulic_axis.model.warm import loaded_overloads
from hydraulic_axis.nodes.plant.axes import (AllJoints, Axis, AxisConfig, configure_axes,
                                             PER_AXIS, SupplyOutputs)
from hydraulic_axis.nodes.plant.constants import STEP, SUBSCRIBER_POLL, WARM_STEPS
from hydraulic_axis.nodes.plant.health import PlantHealth
from hydraulic_axis.nodes.plant.lockstep import LockstepLoop
from hydraulic_axis.nodes.plant.parameters import (ALL_PARAMETERS, NODE_PARAMETERS,
                                                   ParameterCallbacks, PRESSURE_FRAME_PARAMETERS)
from hydraulic_axis.nodes.plant.realtime import RealtimeLoop
from hydraulic_axis.nodes.plant.stats import StepStats
from hydraulic_axis.nodes.plant.tap import tapped
from hydraulic_axis.ros.diagnostics import Status
from hydraulic_axis.ros.interface import (CLOCK, CLOCK_LOCKSTEP, CLOCK_QOS, clock_qos, COMMAND_QOS,
                                          OUTPUT_DEPTH, output_qos, STATISTICS_QOS,
                                          STEP_STATISTICS, SUPPLY_PRESSURE)
from hydraulic_axis.ros.node_main import SteppingNodeMain, SteppingThread
from hydraulic_axis.ros.parameters import declare
from hydraulic_axis.ros.util import (ManualCallbackGroup, set_fifo_priority, set_timer_slack,
                                     SubscriptionWaiter, Throttled)


NO_CONTROLLER = ('', 'none')   # values of the controller parameter that compose none


class PlantNode(ParameterCallbacks, RealtimeLoop, LockstepLoop, SteppingThread, Node):
    """The hydraulic axis as a ROS 2 node; see the module docstring for modes and timing."""

    def __init__(self, **kwargs):
        super().__init__('plant', **kwargs)
        self._declaring = True
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        values = declare(self, ALL_PARAMETERS)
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

        # the axes: the node's one (no ``axes``) or the listed ones on the node's power unit
        self.several = bool(p['axes'])
        if self.several:
            defaults = {spec.name: spec.default for spec in NODE_PARAMETERS}
            given = [name for name in PER_AXIS if p[name] != defaults[name]]
            if given:
                raise UserError(f'parameter {given[0]}: with axes, every axis has its own '
                                f'(<axis>.{given[0]}); that of the node is not used')
            configs = configure_axes(self, p['axes'], params)
        else:
            configs = [AxisConfig('', '', p['joint_name'], p['frame_id'],
                                  {}, p['controller'], params, self._flat)]
        self._declaring = False
        self._axis_flat = [dict(c.flat) for c in configs]
        self._axis_index = {c.name: i for i, c in enumerate(configs) if c.name}
        try:
            self.model = MultiAxisPlant([c.params for c in configs], STEP, supply=params)
        except ParamError as exc:
            raise UserError(f'parameters of node plant: {exc}') from None
        self._scratch_model().step([0.0] * len(configs))   # load or compile the kernels now
        self._pending_params = {}   # axis index (or 'supply') -> Params for the step loop
        self._reset_requested = False
        self._frames_changed = False
        self._dirty = False  # set after any of the three above: the step loop looks at them
        self._rebase = False
        self._init_stepping('plant_step', 'step loop')

        qos = output_qos(p['clock_mode'])
        pump = params.supply.mode == 'pump'
        self._command_group = ManualCallbackGroup()
        self.axes = [Axis(self, i, config, qos, pump and not self.several, self._command_group)
                     for i, config in enumerate(configs)]
        # the serialized /clock of the simulated clock (the first axis's frames have one)
        self.clock_frames = self.axes[0].frames
        self.joints = None   # every axis's joint in one joint_states (several axes)
        if self.several:
            self.joints = AllJoints(self, qos, self.axes, p['frame_id'])
        self.supply = None   # the power unit's topics (several axes on a pump)
        if pump and self.several:
            self.supply = SupplyOutputs(self, qos, self._pressure_frames[SUPPLY_PRESSURE],
                                        self._atmospheric_pressure)
        # the step loop's account, once, as the plant stops (publish_statistics)
        self.pub_statistics = self.create_publisher(DiagnosticStatus, STEP_STATISTICS,
                                                    STATISTICS_QOS)
        self.tap = None   # OutputTap of an in-process recorder (attach_tap)
        self._quiet = frozenset()   # outputs without subscribers (_check_subscribers)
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
        self._make_waiter()
        self.create_service(Trigger, '~/reset', self._on_reset)

        self.stats = StepStats()
        self.counts = dict(sync_timeouts=0, ack_timeouts=0, resets=0, bad_outputs=0)
        logger = self.get_logger()   # repeated warnings, one Throttled per kind
        self._warn_ack, self._warn_sync = Throttled(logger), Throttled(logger)
        self.ack_stats = dict(waits=0, wait_total_ns=0, wait_max_ns=0, sync_wait_total_ns=0)
        self._start_ns = 0
        self.health = PlantHealth(self)   # /diagnostics, 1 Hz steady clock
        self._ready_overloads = None
        for axis in self.axes:
            if axis.config.controller not in NO_CONTROLLER:
                self._compose(axis, axis.config.controller)
        if self.simulated or not self._sync_min_subs:
            self._listen()

    @property
    def composed(self):
        """The composed controllers: (controller, axis index) of every axis that has one."""
        return [(axis.composed, axis.index) for axis in self.axes if axis.composed is not None]

    def _listen(self):
        """Subscribe every axis without a composed controller to its ``valve_command``."""
        for axis in self.axes:
            axis.listen()
        self._make_waiter()

    def _subscribed(self):
        """Every output has at least ``sync_min_subscribers`` subscribers (a tap counts as
        one)."""
        n = self._sync_min_subs
        local = 1 if self.tap is not None else 0
        return n <= 0 or all(pub.get_subscription_count() + local >= n
                             for pub in self._acked_publishers)

    def _await_subscribers(self):
        """Real time: wait until every output has ``sync_min_subscribers`` subscribers, then
        listen on ``valve_command``; False if asked to stop first.

        A command node that waits for its subscribers (``valve_command_node``'s
        ``wait_for_subscribers``) thus starts only once a recorder started beside the plant
        records every output, as the loop's first step comes (a command sent before it
        applies from step 0): the bag has the outputs from before the program's first edge.
        """
        if not self._subscribed():
            n = self._sync_min_subs
            self.get_logger().info(
                f'real time: waiting for {n} subscriber(s) of every output '
                f'(sync_min_subscribers) before the first step; valve_command is not '
                f'listened to until then')
            begin = time.monotonic()
            while not self._subscribed():
                if self._stop.wait(SUBSCRIBER_POLL):
                    return False
            self.get_logger().info(
                f'every output has {n} subscriber(s) after {time.monotonic() - begin:.3f} s: '
                f'stepping')
        self._listen()
        return True

    def _make_waiter(self):
        subs = [axis.sub_command for axis in self.axes if axis.sub_command is not None]
        self._waiter = SubscriptionWaiter((*subs, self.sub_lockstep), self.context)

    def all_counts(self):
        """The node's counts and the sums of its axes' (commands, ignored, clamped, watchdog)."""
        out = dict(self.counts)
        for axis in self.axes:
            for key, value in axis.counts.items():
                out[key] = out.get(key, 0) + value
        return out

    def _scratch_model(self):
        """A copy of the model at its initial state (for compiling and warming the kernels)."""
        model = self.model
        return MultiAxisPlant(model.params, STEP, supply=model.supply_params)

    def _ready(self):
        """In the stepping thread, before its first step: warm the step path, say "plant ready".

        "Ready" means the loop is hot: the model's kernels are compiled or loaded (a scratch
        copy of the plant steps :data:`WARM_STEPS` times, so that no kernel is compiled or
        loaded, and no code or data is touched for the first time, in the first steps; the
        statistics count kernels compiled or loaded afterwards as ``jit_after_ready``) and
        the real-time loop's first deadline is set after this line.
        """
        scratch = self._scratch_model()
        n = len(self.axes)
        for k in range(WARM_STEPS):
            scratch.step([1.0 if k % 50 < 25 else -1.0] * n)
        scratch.samples()
        scratch.supply_sample()
        self._ready_overloads = loaded_overloads()
        supply = self.model.supply_params.supply.mode
        role = '' if self.clock_owner else ', following the /clock of another plant'
        mode = (f'simulated clock (sync every {self.sync_steps} steps, real_time_factor '
                f'{self._rtf:g}{role})' if self.simulated else 'real time')
        axes = (f', {n} axes ({", ".join(a.name for a in self.axes)}) on one '
                f'{"pump" if supply == "pump" else "constant supply"}' if self.several
                else f', supply {supply}')
        self.get_logger().info(f'plant ready: 1 kHz, {mode}{axes}')

    def _compose(self, axis, spec):
        """Build the controller node ``spec`` for ``axis`` in this process (``controller``).

        The axis takes its commands from it alone, in memory: its ``valve_command``
        subscription is removed (:mod:`hydraulic_axis.nodes.plant.composed_controllers`).
        """
        from hydraulic_axis.nodes.plant.composed_controllers import ComposedController

        axis.composed = ComposedController(axis, spec)
        self.get_logger().info(
            f'{axis.label}controller {spec} composed (node '
            f'{axis.composed.node.get_fully_qualified_name()}): joint_states and /clock reach '
            f'it in memory, its valve_command the plant; valve_command from other publishers is '
            f'not taken')

    @property
    def thread_priority(self):
        """The SCHED_FIFO priority the stepping thread asks for (0: none; always 0 under the
        simulated clock, which runs as fast as it can rather than on time)."""
        return 0 if self.simulated else self._priority

    @property
    def composed_nodes(self):
        """Nodes built in this process beside the plant (for the process's executor)."""
        return [controller.node for controller, _ in self.composed]

    # --- services ---------------------------------------------------------------------

    def _on_reset(self, request, response):
        self._reset_requested = True
        self._dirty = True
        response.success = True
        response.message = 'plant back to its initial state from the next step'
        return response

    # --- messages ---------------------------------------------------------------------

    def _publisher(self):
        """``publish(samples, sec, nanosec) -> bool``: all outputs of one step, raw CDR.

        ``samples``: one per axis. Returns False for a non-finite output (that axis's outputs,
        or the supply's, not published). Call it only while the publisher handles are held
        (see :meth:`_hold_handles`).
        """
        fns = [axis.publisher(self.counts, self.tap, self._quiet) for axis in self.axes]
        if not self.several:
            one = fns[0]
            return lambda samples, sec, nanosec: one(samples[0], sec, nanosec)
        supply = (self.supply.publisher(self.model, self.counts, self.tap, self._quiet)
                  if self.supply is not None else None)
        joints = self.joints.publisher(self.tap, self._quiet)

        def publish(samples, sec, nanosec):
            ok = True
            for fn, sample in zip(fns, samples):
                if not fn(sample, sec, nanosec):
                    ok = False
            if ok:   # (every axis's outputs finite)
                joints(samples, sec, nanosec)
            if supply is not None and not supply(sec, nanosec):
                ok = False
            return ok

        return publish

    def outputs(self):
        """(key, publisher) of every output: the axes', then the supply's. ``key``: the topic
        relative to the node (the tap's and the quiet set's names)."""
        out = [item for axis in self.axes for item in axis.outputs()]
        if self.joints is not None:
            out += self.joints.outputs()
        return out + (self.supply.outputs() if self.supply is not None else [])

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
        for controller, _ in self.composed:
            controller.check_subscribers()
        quiet = frozenset(key for key, pub in self.outputs() if pub.get_subscription_count() == 0)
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
        topics = {key: (pub.topic_name, _type_name(pub.msg_type)) for key, pub in self.outputs()}
        for controller, _ in self.composed:   # the composed controllers' commands
            topics.update(controller.tap_topics())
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
        for entity in (*self.publishers(), *(axis.sub_command for axis in self.axes),
                       self.sub_clock, self.sub_lockstep):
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
        return [pub for _, pub in self.outputs()] + [
            pub for pub in (self.pub_clock, self.pub_lockstep) if pub is not None]

    # --- stepping ---------------------------------------------------------------------

    def _between_steps(self):
        """Apply what the executor thread asked for (``_dirty``): parameters, reset, frames."""
        self._dirty = False
        pending, self._pending_params = self._pending_params, {}
        for target, params in pending.items():
            if target == 'supply':
                self.model.set_supply(params)
            else:
                self.model.set_params(target, params)
        if self._reset_requested:
            self._reset_requested = False
            self.model.reset()
            self.counts['resets'] += 1
            self.get_logger().info('reset: plant back to its initial state')
        if self._frames_changed:
            self._frames_changed = False
            for axis in self.axes:
                axis.make_frames()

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
        if not self.simulated:
            self._ready()
            if not self._await_subscribers():
                return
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
        self.model.reset()

    def statistics(self) -> dict:
        if self._ready_overloads is not None:
            self.stats.jit_after_ready = loaded_overloads() - self._ready_overloads
        out = self.stats.summary()
        out.update(self.all_counts())
        if self.several:
            out['axes'] = {axis.name: dict(axis.counts, cavitation_time_s=axis.cavitating * STEP)
                           for axis in self.axes}
            if self.supply is not None:
                out['supply_balance_m3'] = self.model.supply_balance()._asdict()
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
        for controller, index in self.composed:
            stats = controller.statistics()
            if self.several:   # the controllers' accounts side by side, per axis
                out.setdefault('controllers', {})[self.axes[index].name] = stats
            else:
                out.update(stats)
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
        controllers = (s.get('controllers', {}).items() if self.several else
                       [('', s)] if self.composed else [])
        for name, c in controllers:
            self.get_logger().info(
                f'{"axis " + name + ": " if name else ""}composed controller '
                f'{c["controller"]}: {c["controller_commands"]} commands, '
                f'{c["controller_unanswered_clocks"]} /clock without an answer; '
                f'{c.get("controller_statistics", "")}')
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
    return node.publishers() + [node.pub_statistics] + [
        pub for controller, _ in node.composed for pub in controller.publishers()]


def _type_name(msg_class):
    """``pkg/msg/Type`` of a message class."""
    return f'{msg_class.__module__.split(".")[0]}/msg/{msg_class.__name__}'


if __name__ == '__main__':
    raise SystemExit(main())
