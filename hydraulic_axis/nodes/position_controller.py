# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``position_controller_node``: the axis's position loop (node ``position_controller``).

Closes the position loop on the plant's ``joint_states`` (sensor_msgs/JointState, joint
``piston``) and drives ``valve_command`` (std_msgs/Float64, -1..1, reliable, the QoS of
``valve_command_node``); the control law is :class:`hydraulic_axis.controller.position.PositionLaw`
(P with velocity feed-forward, per-direction gain for the asymmetric cylinder, deadband
jump for an overlapped valve, optional integral with anti-windup), its gains are parameters.

References (relative topics, in the axis namespace):

- ``joint_commands`` (sensor_msgs/JointState): position [m] and optionally velocity [m/s] of
  joint ``piston``, as ros2_control's ``JointStateTopicSystem`` publishes them (QoS depth 1,
  only while |state - command| exceeds its threshold); other joints are ignored. The last
  command is held; a command's velocity is fed forward for ``feedforward_hold`` seconds.
- ``joint_trajectory`` (trajectory_msgs/JointTrajectory): followed as JointTrajectoryController
  does (linear / cubic / quintic between points by the fields given; header.stamp zero = now);
  after the last point its position is held. A new trajectory or command replaces the old.
- Positions outside 0 .. stroke are clamped (counted); non-finite or malformed references
  are ignored (counted, warned).

Timing
------
Real time: a dedicated thread waits on ``joint_states`` (sensor-data QoS) and publishes one
command per state received, i.e. at the plant's 1 kHz. The only watchdog is on a silent
``joint_states``: after ``state_timeout`` without a state the valve is closed (0 published
every ``state_timeout``), the trip logged and counted; commands stopping trip nothing.

Simulated clock (``use_sim_time: true``, the plant in ``clock_mode: simulated``): the node
takes part in the plant's lockstep as ``valve_command_node`` does, answering every ``/clock``
message t_c with exactly one command and nothing else. It first waits for the joint state
stamped t_c - ``state_period`` (the last step the plant published before waiting at t_c; none
at t_c = 0, answered with 0) and computes the command from it with the reference sampled at
t_c, so the run is deterministic: with the plant's ``sync_period: 0.001`` the loop runs at
1 kHz of simulated time, with a longer sync period at one update per sync period. The first
``/clock`` is answered only once ``wait_for_subscribers`` subscribers are matched on
``valve_command``. A state that does not come within ``sync_wait`` seconds of wall time is
counted as late and the answer computed from the newest state there is.

Also: ``robot_description`` (std_msgs/String, reliable, transient local, as
robot_state_publisher) with the URDF of the axis (:mod:`hydraulic_axis.ros.description`), and
``/diagnostics`` once a second (:mod:`hydraulic_axis.ros.diagnostics`).
"""

import math
import threading
import time

from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String
from trajectory_msgs.msg import JointTrajectory

from hydraulic_axis.controller.position import (full_opening_velocities, Gains, gains_for_valve,
                                                Hold, PositionLaw, Trajectory, TrajectoryPoint,
                                                VALVE_TYPE_CHOICES)
from hydraulic_axis.errors import UserError
from hydraulic_axis.ros.conventions import stamp_ns, time_ns
from hydraulic_axis.ros.description import axis_urdf
from hydraulic_axis.ros.diagnostics import Diagnostics, histogram_percentile
from hydraulic_axis.ros.interface import (CLOCK, CLOCK_SUBSCRIPTION_QOS, COMMAND_QOS,
                                          DESCRIPTION_QOS, JOINT_COMMANDS, JOINT_NAME,
                                          JOINT_STATES, JOINT_TRAJECTORY, REFERENCE_QOS,
                                          RELIABLE_STATE_QOS, ROBOT_DESCRIPTION, VALVE_COMMAND)
from hydraulic_axis.ros.node_main import SteppingNodeMain, SteppingThread
from hydraulic_axis.ros.parameters import declare, NodeParam
from hydraulic_axis.ros.util import (ManualCallbackGroup, priority_param, set_fifo_priority,
                                     SubscriptionWaiter, Throttled)

STATE_QOS_CHOICES = ('auto', 'sensor_data', 'reliable')
LATENCY_BIN_US = 100     # latency histogram: 0.1 ms bins up to 100 ms
LATENCY_BINS = 1001


#: the gains and the control law's settings: may be changed at run time
GAIN_PARAMETERS = (
    NodeParam('kp', float, 25.0, min=0.0, max=1000.0, description=(
        'position loop gain: desired velocity per position error [1/s]')),
    NodeParam('ki', float, 0.0, min=0.0, max=1e4, description=(
        'integral gain, valve opening per position error and time; 0 = off [1/(m*s)]')),
    NodeParam('integral_limit', float, 0.1, min=0.0, max=1.0, description=(
        'largest valve opening of the integral term (anti-windup) [-]')),
    NodeParam('velocity_feedforward', float, 1.0, min=0.0, max=2.0, description=(
        'fraction of the reference velocity fed forward [-]')),
    NodeParam('area_compensation', bool, True, description=(
        'gain per direction from the full-opening speed of each direction (asymmetric '
        'cylinder); false: extension gain both ways')),
    NodeParam('deadband', float, 0.0, min=0.0, max=0.5, description=(
        'valve overlap jumped over, fraction of the command range [-]')),
    NodeParam('deadband_ramp', float, 0.005, min=0.0, max=0.1, description=(
        'command below which the deadband jump is ramped in [-]')),
    NodeParam('max_command', float, 1.0, min=0.0, max=1.0, description=(
        'largest valve command magnitude sent [-]')),
    NodeParam('valve_type', str, 'auto', choices=VALVE_TYPE_CHOICES, description=(
        'proportional: continuous command; switching: -1/0/+1 (4/3 solenoid valve); auto: '
        'switching for valve.model solenoid of the preset, else proportional')),
    NodeParam('switch_on', float, 0.002, min=0.0, max=0.1, description=(
        'switching valve: open when the predicted error exceeds this [m]')),
    NodeParam('switch_off', float, 0.0005, min=0.0, max=0.1, description=(
        'switching valve: close when the predicted error is below this [m]')),
    NodeParam('stop_lead', float, -1.0, min=-1.0, max=1.0, description=(
        'switching valve: error predicted this far ahead at the present velocity (valve '
        'closing time); negative = from the valve of the preset (solenoid: dead_time_off + '
        'travel_time_off / 2) [s]')),
)
NODE_PARAMETERS = (
    NodeParam('joint_name', str, JOINT_NAME, read_only=True, description=(
        'joint of the axis in joint_states, joint_commands and joint_trajectory')),
    NodeParam('preset', str, 'paper_simulation', read_only=True, description=(
        'model parameter preset config/NAME.yaml for the cylinder and valve figures (gain '
        'per direction, stroke, URDF limits)')),
    NodeParam('params_file', str, '', read_only=True, description=(
        'model parameters from this ROS params file instead of the preset ("" = use preset)')),
    NodeParam('state_timeout', float, 0.1, min=0.001, max=60.0, description=(
        'watchdog: joint_states silent this long -> valve 0 [s]')),
    priority_param('the loop thread, as the plant does'),
    NodeParam('state_qos', str, 'auto', choices=STATE_QOS_CHOICES, read_only=True, description=(
        'joint_states reader: sensor_data (best effort, depth 5), reliable (depth 100), auto '
        '= reliable under use_sim_time else sensor_data')),
    NodeParam('state_period', float, 0.001, min=1e-6, max=1.0, read_only=True, description=(
        'simulated clock: the answer to /clock t waits for the state stamped t - '
        'state_period (the plant step) [s]')),
    NodeParam('sync_wait', float, 1.0, min=0.001, max=60.0, description=(
        'simulated clock: wall time to wait for that state [s]')),
    NodeParam('wait_for_subscribers', int, 1, min=0, max=1000, read_only=True, description=(
        'simulated clock: answer /clock once this many subscribers are matched on '
        'valve_command [-]')),
    NodeParam('feedforward_hold', float, 0.1, min=0.0, max=10.0, description=(
        'a joint_commands velocity is fed forward this long [s]')),
    NodeParam('late_threshold', float, 0.005, min=1e-4, max=10.0, description=(
        "a command published later than this after its state's stamp counts as an overrun "
        '[s]')),
    NodeParam('publish_robot_description', bool, True, read_only=True, description=(
        'publish the axis URDF on robot_description')),
    NodeParam('diagnostics_period', float, 1.0, min=0.01, max=60.0, read_only=True, description=(
        'period of /diagnostics [s]')),
)
GAIN_NAMES = tuple(spec.name for spec in GAIN_PARAMETERS)


class PositionControllerNode(SteppingThread, Node):
    """Position loop of the axis; see the module docstring for topics and timing.

    ``model_params`` (:class:`hydraulic_axis.model.Params`) replaces ``preset`` /
    ``params_file``: the plant passes its own when it composes the controller
    (:mod:`hydraulic_axis.nodes.plant.composed_controllers`, which then calls the ``joint_states``
    and
    ``/clock`` callbacks in memory instead of the node's thread taking them).
    """

    #: composed with the plant, the node takes the plant's model parameters (``model_params``)
    composed_model_params = True

    def __init__(self, model_params=None, **kwargs):
        super().__init__('position_controller', **kwargs)
        self._declaring = True
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)
        p = declare(self, GAIN_PARAMETERS + NODE_PARAMETERS)
        self._declaring = False
        self.model_params = model_params if model_params is not None else self._load_model(
            p['preset'], p['params_file'])
        self.v_extend, self.v_retract = full_opening_velocities(self.model_params)
        self.stroke = self.model_params.cylinder.stroke
        self.joint_name = p['joint_name']
        self.state_timeout = p['state_timeout']
        self.sync_wait = p['sync_wait']
        self.state_period_ns = int(round(p['state_period'] * 1e9))
        self.wait_for_subscribers = p['wait_for_subscribers']
        self.feedforward_hold = p['feedforward_hold']
        self.late_threshold_ns = int(p['late_threshold'] * 1e9)
        self.sim_time = self.get_parameter('use_sim_time').value
        self._priority = p['thread_priority']
        check = self._validate([])
        if not check.successful:
            raise UserError(f'parameters of node position_controller: {check.reason}')
        self.law = self._make_law(self._gains())

        self._msg = Float64()
        self.pub = self.create_publisher(Float64, VALVE_COMMAND, COMMAND_QOS)
        qos_name = p['state_qos']
        if qos_name == 'auto':
            qos_name = 'reliable' if self.sim_time else 'sensor_data'
        self.state_qos_name = qos_name
        # the thread takes states and /clock itself (never the executor); a plant composing
        # the node calls the callbacks in memory instead
        self.sub_state = self.create_subscription(
            JointState, JOINT_STATES, self._on_state,
            RELIABLE_STATE_QOS if qos_name == 'reliable' else qos_profile_sensor_data,
            callback_group=ManualCallbackGroup())
        self.create_subscription(JointState, JOINT_COMMANDS, self._on_joint_command,
                                 REFERENCE_QOS)
        self.create_subscription(JointTrajectory, JOINT_TRAJECTORY, self._on_trajectory,
                                 REFERENCE_QOS)
        self.sub_clock = None
        if self.sim_time:
            self.sub_clock = self.create_subscription(
                Clock, CLOCK, self._on_clock, CLOCK_SUBSCRIPTION_QOS,
                callback_group=ManualCallbackGroup())
        self.pub_description = None
        self.urdf = axis_urdf(self.model_params)
        if p['publish_robot_description']:
            self.pub_description = self.create_publisher(String, ROBOT_DESCRIPTION,
                                                         DESCRIPTION_QOS)
            self.pub_description.publish(String(data=self.urdf))

        self._reference = None
        self._lock = threading.Lock()
        self.x = math.nan
        self.v = math.nan
        self.x_ref = math.nan
        self.u = 0.0
        self.counts = dict(updates=0, states=0, ignored_states=0, watchdog=0, clamped=0,
                           ignored=0, other_joints=0, commands=0, trajectories=0, overruns=0,
                           late_states=0, saturated=0)
        logger = self.get_logger()
        self._warn_clamped, self._warn_ignored, self._warn_late_state = (
            Throttled(logger), Throttled(logger), Throttled(logger))
        self.watchdog_active = False
        self._latency_hist = [0] * LATENCY_BINS
        self._latency_total = [0] * LATENCY_BINS   # since the start (statistics)
        self._newest = None       # newest usable state (stamp_ns, x, v)
        self._last_stamp = None   # real time: stamp of the last state answered
        self._last_t = None       # simulated clock: the last /clock answered
        self._silent_since = None
        self._last_report = dict(self.counts)
        self._last_report_wall = time.monotonic()
        self._init_stepping('position_loop', 'position loop')
        self.diagnostics = Diagnostics(self, period=p['diagnostics_period'])
        self.diagnostics.add('position loop', self._report)
        mode = 'simulated clock (one command per /clock)' if self.sim_time else \
            'real time (one command per joint state)'
        self.get_logger().info(
            f'position controller ready: {mode}, joint_states QoS {qos_name}, '
            f'full-opening speeds {self.v_extend:.3f} m/s extending, {self.v_retract:.3f} m/s '
            f'retracting, stroke {self.stroke:g} m, {self.law.gains.valve_type} valve')

    # --- parameters -----------------------------------------------------------------------

    @staticmethod
    def _load_model(preset, params_file):
        from hydraulic_axis.model import load_params, load_preset, ParamError
        try:
            if params_file:
                return load_params(params_file, ignore_unknown=True)
            return load_preset(preset)
        except ParamError as exc:
            raise UserError(f'parameters of node position_controller: {exc}') from None

    def _gains(self, changes=None) -> Gains:
        values = {name: self.get_parameter(name).value for name in GAIN_NAMES}
        values.update(changes or {})
        return Gains(**values)

    def _make_law(self, gains):
        return PositionLaw(gains_for_valve(gains, self.model_params), self.v_extend,
                           self.v_retract)

    def _validate(self, parameters):
        """Refuse gains the control law rejects and unknown choices (with the reason)."""
        if self._declaring:
            return SetParametersResult(successful=True)
        if not parameters:
            qos = self.get_parameter('state_qos').value
            if qos not in STATE_QOS_CHOICES:
                return SetParametersResult(successful=False, reason=(
                    f'state_qos: expected one of {", ".join(STATE_QOS_CHOICES)}, got {qos!r}'))
        changes = {p.name: p.value for p in parameters if p.name in GAIN_NAMES}
        if changes or not parameters:
            try:
                gains = self._gains(changes)
                if gains.valve_type not in VALVE_TYPE_CHOICES:
                    raise ValueError(f'valve_type: expected one of '
                                     f'{", ".join(VALVE_TYPE_CHOICES)}, got {gains.valve_type!r}')
                self._make_law(gains)
            except (TypeError, ValueError) as exc:
                return SetParametersResult(successful=False, reason=str(exc))
            if gains.switch_off > gains.switch_on:
                return SetParametersResult(successful=False,
                                           reason='switch_off must not exceed switch_on')
        return SetParametersResult(successful=True)

    def _apply(self, parameters):
        if self._declaring:
            return
        changes = {p.name: p.value for p in parameters if p.name in GAIN_NAMES}
        if changes:
            law = self._make_law(self._gains(changes))
            law.integral = self.law.integral
            self.law = law
            self.get_logger().info('gains changed: ' + ', '.join(
                f'{k}={v!r}' for k, v in changes.items()))
        for p in parameters:
            if p.name == 'state_timeout':
                self.state_timeout = p.value
            elif p.name == 'sync_wait':
                self.sync_wait = p.value
            elif p.name == 'feedforward_hold':
                self.feedforward_hold = p.value
            elif p.name == 'late_threshold':
                self.late_threshold_ns = int(p.value * 1e9)

    # --- references -----------------------------------------------------------------------

    def _now_s(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def _clamp(self, position, where):
        if 0.0 <= position <= self.stroke:
            return position
        self.counts['clamped'] += 1
        clamped = min(max(position, 0.0), self.stroke)
        self._warn_clamped(lambda: f'{where}: position {position:g} m outside the stroke '
                           f'0 .. {self.stroke:g} m, clamped to {clamped:g} m '
                           f'({self.counts["clamped"]} clamped so far)')
        return clamped

    def _ignore(self, where, why):
        self.counts['ignored'] += 1
        self._warn_ignored(
            lambda: f'{where} ignored: {why} ({self.counts["ignored"]} ignored so far)')

    def _current_state(self, t):
        """Reference state (p, v, a) at ``t`` to start a new trajectory from."""
        ref = self._reference
        if ref is not None:
            return ref.sample(t)
        return (self.x if math.isfinite(self.x) else 0.0), 0.0, 0.0

    def _on_joint_command(self, msg):
        try:
            i = list(msg.name).index(self.joint_name)
        except ValueError:
            self.counts['other_joints'] += 1
            return
        if len(msg.position) <= i:
            self._ignore(JOINT_COMMANDS, f'no position for joint {self.joint_name!r}')
            return
        position = msg.position[i]
        velocity = msg.velocity[i] if len(msg.velocity) > i else 0.0
        if not (math.isfinite(position) and math.isfinite(velocity)):
            self._ignore(JOINT_COMMANDS, f'non-finite position/velocity ({position!r}, '
                         f'{velocity!r})')
            return
        position = self._clamp(position, JOINT_COMMANDS)
        now = self._now_s()
        with self._lock:
            self._reference = Hold(position, velocity, now + self.feedforward_hold)
        self.counts['commands'] += 1

    def _on_trajectory(self, msg):
        where = JOINT_TRAJECTORY
        names = list(msg.joint_names)
        if self.joint_name not in names:
            self.counts['other_joints'] += 1
            return
        i = names.index(self.joint_name)
        points = []
        for k, pt in enumerate(msg.points):
            if len(pt.positions) != len(names):
                self._ignore(where, f'point {k}: {len(pt.positions)} positions for '
                             f'{len(names)} joints')
                return
            vel = pt.velocities[i] if len(pt.velocities) == len(names) else None
            acc = pt.accelerations[i] if len(pt.accelerations) == len(names) else None
            values = [pt.positions[i]] + [x for x in (vel, acc) if x is not None]
            if not all(math.isfinite(x) for x in values):
                self._ignore(where, f'point {k}: non-finite value')
                return
            t = pt.time_from_start.sec + pt.time_from_start.nanosec * 1e-9
            points.append(TrajectoryPoint(t, self._clamp(pt.positions[i], where), vel, acc))
        now = self._now_s()
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        start = stamp if stamp > 0.0 else now
        with self._lock:
            initial = self._current_state(now)
            if not points:
                self._reference = Hold(initial[0])
            else:
                try:
                    self._reference = Trajectory(start, initial, points)
                except ValueError as exc:
                    self._ignore(where, str(exc))
                    return
        self.counts['trajectories'] += 1

    # --- the loop -------------------------------------------------------------------------

    @property
    def thread_priority(self):
        """The SCHED_FIFO priority of the loop's thread (0: none; 0 under sim time)."""
        return 0 if self.sim_time else self._priority

    def _run_loop(self):
        """The position loop's thread (:class:`~hydraulic_axis.ros.node_main.SteppingThread`)."""
        if not self.sim_time:   # beside a real-time plant at SCHED_FIFO: the same, or it lags
            set_fifo_priority(self._priority, self.get_logger(), 'control thread')
        if self.sim_time:
            self._run_simulated()
        else:
            self._run_realtime()

    def _take_states(self):
        """Take every queued joint state; the newest usable one as (stamp_ns, x, v) or None."""
        newest = None
        handle = self.sub_state.handle
        with handle:
            while True:
                taken = handle.take_message(JointState, False)
                if taken is None:
                    return newest
                state = self._state_of(taken[0])
                if state is not None:
                    newest = state

    def _state_of(self, msg):
        """(stamp_ns, x, v) of a joint state, or None (counted) when it is not usable."""
        try:
            i = msg.name.index(self.joint_name)
            x = msg.position[i]
            v = msg.velocity[i] if len(msg.velocity) > i else 0.0
        except (ValueError, IndexError):
            self.counts['ignored_states'] += 1
            return None
        if not (math.isfinite(x) and math.isfinite(v)):
            self.counts['ignored_states'] += 1
            return None
        self.counts['states'] += 1
        return stamp_ns(msg), x, v

    def _on_state(self, msg):
        """``joint_states`` callback, called in memory by a plant composing the node: under
        the simulated clock the state is kept for the next ``/clock``, in real time it is
        answered at once."""
        state = self._state_of(msg)
        if state is None:
            return
        if self.sim_time:
            self._newest = state
        else:
            self._answer_state(state)

    def composed_state(self, stamp_ns, x, v, effort):
        """The fast path of :meth:`_on_state` for a composing plant: the values, no message."""
        if not (math.isfinite(x) and math.isfinite(v)):
            self.counts['ignored_states'] += 1
            return
        self.counts['states'] += 1
        if self.sim_time:
            self._newest = (stamp_ns, x, v)
        else:
            self._answer_state((stamp_ns, x, v))

    def composed_clock(self, t_ns):
        """The fast path of :meth:`_on_clock` for a composing plant."""
        self._answer_clock(t_ns, self._newest)

    def _on_clock(self, msg):
        """``/clock`` callback, called in memory by a plant composing the node (which has
        delivered the state stamped t - state_period before): one command."""
        self._answer_clock(time_ns(msg.clock), self._newest)

    def _publish(self, u):
        self._msg.data = float(u)
        self.pub.publish(self._msg)
        self.u = u

    def _control(self, x, v, t, dt):
        """Valve command for state (x, v) at reference time ``t`` [s]."""
        self.x, self.v = x, v
        with self._lock:
            ref = self._reference
        if ref is None:
            self.x_ref = math.nan
            return 0.0
        x_ref, v_ref, _ = ref.sample(t)
        self.x_ref = x_ref
        out = self.law.update(x, v, x_ref, v_ref, dt)
        if out.saturated:
            self.counts['saturated'] += 1
        self.counts['updates'] += 1
        return out.u

    def _trip(self, silent_s):
        self.counts['watchdog'] += 1
        self.watchdog_active = True
        self.law.reset()
        self.get_logger().warning(f'no joint_states for {silent_s:.3g} s (state_timeout): '
                                  f'valve closed ({self.counts["watchdog"]} trips)')

    def _release(self):
        self.watchdog_active = False
        self.get_logger().info('joint_states received again: watchdog released')

    def _run_realtime(self):
        waiter = SubscriptionWaiter(self.sub_state, self.context)
        stop = self._stop.is_set
        clock = time.monotonic
        last_state = None
        last_zero = 0.0
        while not stop():
            waiter.wait(min(self.state_timeout, 0.05))
            state = self._take_states()
            wall = clock()
            if state is None:
                silent = 0.0 if last_state is None else wall - last_state
                if silent > self.state_timeout:
                    if not self.watchdog_active:
                        self._trip(silent)
                    if wall - last_zero >= self.state_timeout:
                        last_zero = wall
                        self._publish(0.0)
                continue
            last_state = wall
            if self.watchdog_active:
                self._release()
            self._answer_state(state)

    def _answer_state(self, state):
        """Real time: the command for joint state (stamp_ns, x, v), published."""
        stamp, x, v = state
        last = self._last_stamp
        dt = 1e-3 if last is None else min(max((stamp - last) * 1e-9, 0.0), 0.1)
        self._last_stamp = stamp
        now_ns = self.get_clock().now
        self._publish(self._control(x, v, now_ns().nanoseconds * 1e-9, dt))
        late = now_ns().nanoseconds - stamp
        if late > self.late_threshold_ns:
            self.counts['overruns'] += 1
        b = min(max(late, 0) // (LATENCY_BIN_US * 1000), LATENCY_BINS - 1)
        self._latency_hist[b] += 1
        self._latency_total[b] += 1

    def _run_simulated(self):
        clock_waiter = SubscriptionWaiter(self.sub_clock, self.context)
        state_waiter = SubscriptionWaiter(self.sub_state, self.context)
        clock_handle = self.sub_clock.handle
        stop = self._stop.is_set
        newest = None
        pending = None
        held = False
        while not stop():
            if pending is None:
                if not clock_waiter.wait(0.05):
                    continue
                with clock_handle:
                    taken = clock_handle.take_message(Clock, False)
                if taken is None:
                    time.sleep(1e-4)
                    continue
                c = taken[0].clock
                pending = time_ns(c)
            if self._last_t is None and \
                    self.pub.get_subscription_count() < self.wait_for_subscribers:
                if not held:
                    held = True
                    self.get_logger().info(
                        f'simulated clock: waiting for {self.wait_for_subscribers} '
                        'valve_command subscriber(s) before answering /clock')
                time.sleep(0.001)
                continue
            t_c, pending = pending, None
            need = t_c - self.state_period_ns
            state = self._take_states()
            if state is not None:
                newest = state
            if need >= 0 and (newest is None or newest[0] < need):
                deadline = time.monotonic() + self.sync_wait
                while not stop() and (newest is None or newest[0] < need):
                    remaining = deadline - time.monotonic()
                    if remaining <= 0.0:
                        self.counts['late_states'] += 1
                        self._warn_late_state(lambda: (
                            f'/clock {t_c * 1e-9:.3f} s: no joint state stamped '
                            f'{need * 1e-9:.3f} s within sync_wait {self.sync_wait:g} s '
                            f'({self.counts["late_states"]} late so far)'))
                        break
                    state_waiter.wait(min(remaining, 0.05))
                    state = self._take_states()
                    if state is not None:
                        newest = state
            self._answer_clock(t_c, newest)

    def _answer_clock(self, t_c, newest):
        """Simulated clock: the one command answering ``/clock`` t_c [ns], from state
        ``newest`` (stamp_ns, x, v; None: none yet), published."""
        last_t = self._last_t
        dt = 1e-3 if last_t is None else max((t_c - last_t) * 1e-9, 0.0)
        self._last_t = t_c
        if newest is None:
            self._publish(0.0)
            return
        stale = (t_c - newest[0]) * 1e-9 - self.state_period_ns * 1e-9
        if stale > self.state_timeout:
            if self._silent_since is None:
                self._silent_since = t_c
                self._trip(stale)
            self._publish(0.0)
            return
        if self._silent_since is not None:
            self._silent_since = None
            self._release()
        self._publish(self._control(newest[1], newest[2], t_c * 1e-9, dt))

    # --- diagnostics ----------------------------------------------------------------------

    def _report(self, status):
        counts = dict(self.counts)
        new = {k: counts[k] - self._last_report.get(k, 0) for k in counts}
        self._last_report = counts
        wall = time.monotonic()
        elapsed = max(wall - self._last_report_wall, 1e-9)
        self._last_report_wall = wall
        hist = list(self._latency_hist)       # the loop increments this list in place
        self._latency_hist[:] = [0] * LATENCY_BINS
        if self.watchdog_active:
            status.error(f'joint_states silent for more than {self.state_timeout:g} s: '
                         'valve closed')
        if not self.sim_time:
            rate = new['updates'] / elapsed
            status.value('control updates per second', rate, unit='Hz',
                         **({'warn_below': 900.0, 'error_below': 500.0}
                            if self._reference is not None and not self.watchdog_active
                            else {}))
            p99_ms = histogram_percentile(hist, 0.99) * LATENCY_BIN_US * 1e-3
            status.value('command latency p99', p99_ms, unit='ms',
                         warn_above=2.0, error_above=10.0)
        else:
            status.value('control updates', new['updates'])
            status.value('late joint states', new['late_states'], warn_above=0)
        status.value('overruns', new['overruns'], warn_above=0, error_above=100)
        status.value('watchdog trips', new['watchdog'], warn_above=0)
        status.value('watchdog trips total', counts['watchdog'])
        status.value('clamped references', new['clamped'], warn_above=0)
        status.value('ignored references', new['ignored'], warn_above=0)
        status.value('ignored joint states', new['ignored_states'], warn_above=0)
        status.value('saturated updates', new['saturated'])
        for key, value in (('position', self.x), ('reference', self.x_ref)):
            status.value(key, value if math.isfinite(value) else 'none', unit='m')
        status.value('valve command', self.u)

    def statistics(self) -> dict:
        """Counts; in real time the command latency, state stamp to publication (upper edge of its
        0.1 ms bin) [ms]."""
        out = dict(self.counts, watchdog_active=self.watchdog_active)
        if not self.sim_time and sum(self._latency_total):
            hist = self._latency_total
            for q, key in ((0.5, 'latency_p50_upper_ms'), (0.99, 'latency_p99_upper_ms')):
                out[key] = (histogram_percentile(hist, q) + 1) * LATENCY_BIN_US * 1e-3
        return out


def main(args=None):
    """Run until SIGINT/SIGTERM; exit status EXIT_OK, EXIT_FAILURE if the loop failed,
    EXIT_USAGE for bad parameters (:mod:`hydraulic_axis.ros.node_main`)."""
    return SteppingNodeMain(PositionControllerNode, 'position_controller', _finish).run(args)


def _finish(node):
    """Valve closed (real time) and the statistics logged; the command publisher to flush."""
    if not node.sim_time and rclpy.ok():
        node._publish(0.0)
    node.get_logger().info('statistics: ' + ', '.join(
        f'{k} {v}' for k, v in node.statistics().items()))
    return [node.pub]


if __name__ == '__main__':
    raise SystemExit(main())
