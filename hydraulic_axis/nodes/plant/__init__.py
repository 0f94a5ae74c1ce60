# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``plant_node``: the hydraulic axis at 1 kHz over ROS 2 (node ``plant``).

A thin adapter around :class:`hydraulic_axis.model.Plant`: every model parameter is a ROS
parameter (generated from ``PARAM_SPECS``), the valve command comes in on ``valve_command``,
and every 1 ms step publishes ``joint_states``, ``pressure_a``, ``pressure_b``, ``flow_a``,
``flow_b`` (and ``supply_pressure`` in pump mode), all messages of one step stamped with the
simulation time of that step, and ``valve_state`` (``sensor_msgs/JointState``, joints
``valve_command`` and ``valve_spool``, positions dimensionless -1..1): the command applied over
the step that just ended, stamped with the time t_k at which it was applied, and the spool
opening at t_k (sent with the next step's outputs, one step after it was applied).

Threads
-------
A dedicated stepping thread owns the model and the publishers; the main thread runs the rclpy
executor for parameters and services. The ``valve_command`` subscription sits in a callback
group the executor never waits on: the stepping thread takes the queued commands itself at the
start of every step (``Subscription.handle.take_message``), so commands never wait for the
Python executor and the executor thread holds the GIL only for parameter and service calls.

Per-step cost
-------------
The outputs are published as CDR bytes built once (:class:`OutputFrames`) with only the stamp
and the values overwritten in place, through the publishers' raw handles (held for the whole
loop); the loops keep their state and statistics in local variables, take commands raw, and
allocate no container objects, and the garbage collector's view of everything allocated before
the loop is frozen (``gc.freeze``), so no collection stalls a step. Every
``SUBSCRIBER_CHECK_STEPS`` (10) steps in real time (and before the first), at the first sync
point that many steps after the last look under the simulated clock, the loop looks which
outputs have no subscriber and stops handing those to the middleware (lazy publishing) until
one appears.

Start-up: the executable (:mod:`hydraulic_axis.ros.startup`) loads or compiles the model's kernels
before the node exists, saying so; the stepping thread steps a scratch copy of the model and
takes the first sample before it logs ``plant ready`` and sets its first deadline, so the loop
is hot from its first step (``jit_after_ready``, ``first_second_*`` in the statistics).

Real-time mode (``clock_mode: realtime``, default)
--------------------------------------------------
Step k starts at the absolute deadline ``t0 + k * 1 ms`` of the steady clock (no drift). The
thread sleeps until ``spin_margin`` before the deadline and busy-waits the rest. A late step
is caught up, never skipped; a step that starts more than one period late counts as an
overrun (throttled warning). Stamps are ``epoch + k * 1 ms`` with ``epoch`` the ROS time at
the first step, so they are exactly 1 ms apart. A command is applied from the first step that
starts after it arrived.

Simulated-clock mode (``clock_mode: simulated``) and its determinism
-------------------------------------------------------------------
The plant owns time (starting at 0) and publishes ``/clock`` (reliable, transient local) at
every sync point, i.e. every ``sync_period`` (20 ms by default). Lockstep with the command
publishers makes two runs identical regardless of scheduling:

1. ``/clock`` = t_k of sync point t_k is published one sync period ahead, when the plant
   starts stepping the interval before it (at t = 0: published, then waited for).
2. At t_k the plant waits until every publisher matched on ``valve_command`` has delivered one
   message since that ``/clock`` was published (``valve_command_node`` with ``use_sim_time``
   answers every ``/clock`` message with exactly one command, the program's value at t_k).
3. The last command received is applied over [t_k, t_k + sync_period); then ``/clock`` =
   t_k + sync_period goes out and the interval's steps are computed and published while the
   command publishers compute their next answer (the round trip overlaps the stepping).

Subscribers thus see ``/clock`` up to one sync period ahead of the stamps of the messages
being published, as if the data arrived with that latency (a recorder's sim-time log time is
never earlier than a message's stamp).

Simulated time does not advance while fewer than ``sync_min_publishers`` publishers are
matched (default 1: the simulation waits at t = 0 for its command source), and the first sync
point (t = 0) waits without a time limit until every matched publisher has answered. Later, a
publisher that does not answer within ``sync_timeout`` seconds of wall time is not waited for
at that sync point; such timeouts are counted and warned about, because they break the
determinism (a late answer is taken for the next sync point's). The default (5 s) is longer
than the DDS heartbeat period (3 s in Fast DDS, 100 ms with the package's profile, see
:func:`hydraulic_axis.ros.util.use_dds_profile`): an answer lost in transport is repaired by the
reliable protocol only after the writer's next heartbeat, and must not count as missing.
Command edges therefore land on the sync grid: the paper's program (edges at whole seconds)
is exact with any sync period that divides 1 s; ``sync_period: 0.001`` places any edge on
its own step at a lower speed. ``real_time_factor`` paces simulated against wall time
(0 = as fast as possible). The watchdog counts simulated time in this mode.

Flow control: every ``OUTPUT_DEPTH['simulated']`` steps (rounded down to whole sync periods) the
plant waits until every reliable reader of its outputs has acknowledged everything sent, so a
slow reliable subscriber slows simulated time instead of losing messages; ``sync_min_subscribers``
holds time at 0 until every output has that many subscribers (in real time: the first step and
the ``valve_command`` subscription, so a command node waiting for the plant starts only once
the outputs are recorded). Several axes: one plant owns
``/clock``; the others (``clock_owner: false``, each in its own namespace) step an interval once
``/clock`` has reached its end and report every sync point on ``/clock_lockstep``, which the
owner waits for like a command answer (``clock_followers``: how many to wait for at t = 0); see
:mod:`hydraulic_axis.nodes.plant.lockstep`.

Several axes on one power unit (``axes``)
-----------------------------------------
With ``axes: [boom, stick, ...]`` the one stepping thread steps every axis on the node's power
unit (:class:`~hydraulic_axis.model.multi_axis.MultiAxisPlant`); each axis has its parameters
``<axis>.*`` and one plant's topics in its namespace, the node's namespace the joints together
in one ``joint_states`` and the supply's pressure and flows (:mod:`.axes`). Everything above
holds per axis: the commands of each are taken and applied alike, the simulated clock waits for
the publishers of every axis, a composed controller (``<axis>.controller``) commands its axis.

Modules
-------
``node`` (:class:`PlantNode`: construction, services, the stepping thread, statistics;
:func:`main`), ``axes`` (the axes: parameters, topics, command inputs; the supply's and the
joints' topics), ``parameters`` (descriptors, the doc table, set-parameter callbacks),
``frames`` (pre-serialized CDR outputs, the raw publish path; topics and QoS:
:mod:`hydraulic_axis.ros.interface`), ``commands`` (valve
command input and watchdog), ``realtime`` (the real-time loop), ``lockstep`` (the
simulated-clock loop and its sync), ``stats`` (:class:`StepStats`), ``health``
(``/diagnostics``, status ``plant: step loop``, once a second), ``tap`` (in-memory readers of
the outputs, for the recorder composed into the plant's process: ``plant_with_recorder``,
:mod:`hydraulic_axis.nodes.plant_with_recorder`), ``constants``.
"""

from hydraulic_axis.nodes.plant.constants import CLOCK_MODES, HIST_NS, HIST_US, STEP, STEP_NS

# The rest is imported on first use, so that ``hydraulic_axis.nodes.plant.constants`` costs
# nothing to import (``hydraulic-axis run`` reads it; the node modules load rclpy and numba).
_LAZY = {
    'frames': ('command_value', 'OutputFrames', 'step_publisher'),
    'node': ('main', 'PlantNode'),
    'parameters': ('NODE_PARAMETERS', 'parameter_descriptors', 'parameter_table_markdown',
                   'SPECS'),
    'stats': ('StepStats',),
}
_MODULE_OF = {name: module for module, names in _LAZY.items() for name in names}


def __getattr__(name):
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    import importlib
    return getattr(importlib.import_module(f'{__name__}.{module}'), name)


__all__ = [
    'CLOCK_MODES', 'HIST_NS', 'HIST_US', 'NODE_PARAMETERS', 'OutputFrames', 'PlantNode', 'SPECS',
    'STEP', 'STEP_NS', 'StepStats', 'command_value', 'main',
    'parameter_descriptors', 'parameter_table_markdown', 'step_publisher',
]
