# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The axis's ROS interface in one place: topic names, QoS profiles, frame and joint names.

Every node of the package takes its topics, QoS and frame ids from here, so that publisher and
subscriber of one topic cannot drift apart. Topic names are relative (resolved in the node's
namespace) unless they start with ``/``.

The names import nothing; the QoS profiles (:data:`COMMAND_QOS`, ...) are built on first use,
so that offline code (bag, compare) may use the names without loading rclpy.
"""

# --- topics ---------------------------------------------------------------------------------
VALVE_COMMAND = 'valve_command'        # std_msgs/Float64, valve opening -1..1 (plant input)
JOINT_STATES = 'joint_states'          # sensor_msgs/JointState: piston position, velocity, force
PRESSURE_A = 'pressure_a'              # sensor_msgs/FluidPressure, absolute [Pa]
PRESSURE_B = 'pressure_b'
SUPPLY_PRESSURE = 'supply_pressure'    # pump mode only
# several axes on a pump: the unit's mean flows over the step, std_msgs/Float64 [m^3/s]
# (delivered by the pump, passed by the relief valve, by tandem centres, taken by the axes)
SUPPLY_FLOWS = ('pump_flow', 'relief_flow', 'centre_flow', 'supply_flow')
FLOW_A = 'flow_a'                      # std_msgs/Float64 [m^3/s]
FLOW_B = 'flow_b'
VALVE_STATE = 'valve_state'            # sensor_msgs/JointState: command applied, spool opening
PRESSURE_A_SENSOR = 'pressure_a_sensor'   # transducer readings (sensor.model not none)
PRESSURE_B_SENSOR = 'pressure_b_sensor'
CLOCK = '/clock'                       # rosgraph_msgs/Clock (the plant in simulated mode)
CLOCK_LOCKSTEP = '/clock_lockstep'     # follower plants report their sync points
DIAGNOSTICS = '/diagnostics'
JOINT_COMMANDS = 'joint_commands'      # position controller: set point (JointState)
JOINT_TRAJECTORY = 'joint_trajectory'  # position controller: trajectory_msgs/JointTrajectory
ROBOT_DESCRIPTION = 'robot_description'
#: diagnostic_msgs/DiagnosticStatus, latched: the plant's step-loop account (lateness, late
#: steps, time skipped), published once as the plant stops; a recorder copies it into the bag's
#: custom_data (STEP_STATISTICS_KEY)
STEP_STATISTICS = 'step_statistics'
STEP_STATISTICS_KEY = 'hydraulic_axis.step_statistics'
# in the simulated-clock plant's log line once its time starts to advance (at the first sync
# point; ``hydraulic-axis run`` and ``servo`` wait for it)
TIME_RUNS = 'simulated time runs from'

PRESSURE_TOPICS = (PRESSURE_A, PRESSURE_B, SUPPLY_PRESSURE)
#: transducer reading topic -> the pressure topic whose frame id it carries
SENSOR_TOPICS = {PRESSURE_A_SENSOR: PRESSURE_A, PRESSURE_B_SENSOR: PRESSURE_B}
#: the plant's stamped per-step outputs (header stamps on the step grid)
GRID_TOPICS = (JOINT_STATES, PRESSURE_A, PRESSURE_B, SUPPLY_PRESSURE, VALVE_STATE)

# --- frames and joints ----------------------------------------------------------------------
JOINT_STATES_FRAME = 'cylinder'        # default header.frame_id of joint_states
#: default header.frame_id of each pressure topic: where the transducer sits
PRESSURE_FRAMES = {PRESSURE_A: 'port_a', PRESSURE_B: 'port_b', SUPPLY_PRESSURE: 'supply'}
JOINT_NAME = 'piston'                  # the JointState joint name of the piston
#: joint names of ``valve_state`` (positions dimensionless -1..1)
VALVE_STATE_NAMES = ('valve_command', 'valve_spool')

# --- QoS ------------------------------------------------------------------------------------
# Publisher history of the plant's outputs [messages]: what a reliable subscriber can still have
# repaired after a loss (a starved reader's shared-memory port overflows). Real time: 1 s at
# 1 kHz, since a plant that stalled publishes the steps it owes in one burst, and the history
# must still hold a lost sample of that burst when the reader asks for it again (doc/ros.md,
# "Tests": a shorter history lost steps; the deeper one costs the loop nothing measurable).
# Simulated mode: also the flow-control window (nodes/plant/lockstep.py): the plant waits for
# every reliable reader's acknowledgements once per this many steps, so no unacknowledged
# sample is dropped.
OUTPUT_DEPTH = {'realtime': 1000, 'simulated': 4000}
COMMAND_DEPTH = 100

# name: (depth, reliable, transient_local)
_PROFILES = {
    'COMMAND_QOS': (COMMAND_DEPTH, True, False),       # valve_command, /clock_lockstep
    'CLOCK_QOS': (1, True, True),                      # /clock as published by the plant
    'CLOCK_SUBSCRIPTION_QOS': (100, True, True),       # /clock as the command nodes take it
    'REFERENCE_QOS': (10, True, False),                # joint_commands, joint_trajectory
    'RELIABLE_STATE_QOS': (100, True, False),          # joint_states, state_qos: reliable
    'DESCRIPTION_QOS': (1, True, True),                # robot_description (a latched state)
    'STATISTICS_QOS': (1, True, True),                 # step_statistics (latched)
}
_built = {}


def _profile(depth, reliable, transient_local):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if transient_local
                    else DurabilityPolicy.VOLATILE))


def clock_qos(depth=1):
    """QoS of the clock owner's ``/clock`` publisher: CLOCK_QOS with history ``depth``.

    Under the simulated clock the owner keeps every ``/clock`` of one flow-control window
    (:mod:`hydraulic_axis.nodes.plant.lockstep`) and waits for its reliable readers'
    acknowledgements with the outputs'; with a history of 1 there, a ``/clock`` not yet
    acknowledged would be pushed out by the next one whenever no command round trip paces the
    plant (a composed controller), and a recorder would lose it.
    """
    return _profile(depth, True, True)


def output_qos(clock_mode='realtime'):
    """QoS of the plant's outputs: reliable, volatile, keep last OUTPUT_DEPTH[clock_mode]."""
    return _profile(OUTPUT_DEPTH[clock_mode], True, False)


def __getattr__(name):
    if name not in _PROFILES:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    if name not in _built:
        _built[name] = _profile(*_PROFILES[name])
    return _built[name]


__all__ = [name for name in globals() if name.isupper() and not name.startswith('_')] + [
    *_PROFILES, 'clock_qos', 'output_qos']
