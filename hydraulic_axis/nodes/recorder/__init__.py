# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``recorder_node``: record topics into a rosbag2-compatible MCAP bag (node ``recorder``).

Messages are taken as the serialized CDR bytes that arrived (raw subscriptions) and written
unchanged; log time is the middleware's reception time, publish time the publisher's source time.

Under ``use_sim_time`` the log time is the simulated time at which the message was sent, the
same in every run: the value of the last ``/clock`` published before it (source timestamps
of both, :class:`.clock.PublicationClock`). Under the plant's lockstep a valve command
answering ``/clock`` t is logged at t, the simulated time from which the plant applies it; the
plant's stamped per-step outputs (``grid_topics``) at their header stamp, the time of their
step (as the in-process recorder of ``plant_with_recorder`` logs them); ``/clock`` at the
simulated time it was published (the value before it); anything else (the plant's
``flow_a`` / ``flow_b``, which have no stamp, are published after the ``/clock`` one sync
period ahead and so logged at the end of their sync interval) at the ``/clock`` in force when
it was sent. A message waits until a ``/clock`` published after it has arrived (at most
``clock_hold`` of wall time). Why not the reception time mapped onto sim time: it would differ
from run to run with the machine's scheduling (doc/ros.md, "recorder_node (node recorder)").

Why the subscriptions are drained in batches and not by per-message callbacks: with rclpy's
executor every wake costs a full wait-set rebuild in Python (Jazzy, with the node's ~30
entities), more than the messages themselves at 6 topics x 1 kHz and more (doc/ros.md, "Where
the time goes"). The subscriptions therefore sit in a callback group the executor never waits
on; ``main`` takes
every queued message of every subscription each ``drain_period`` (50 ms by default, steady
clock) through ``Subscription.handle.take_message`` (the call the executor itself uses) and turns
the executor only every ``SPIN_PERIOD`` for services, discovery and message-lost events. A
recorder hosted in another executor drains from a timer instead. The DDS reader queue
(``queue_depth``) absorbs what arrives between two drains.

Loss accounting (:mod:`hydraulic_axis.bag.losses`): per topic the middleware's message-lost
events, gaps in the publisher's sequence numbers and, for the plant's per-step topics
(``grid_topics``), gaps in the ``grid_period`` header-stamp grid. Losses are logged as they are
found and stored in metadata.yaml ``custom_data``; ``hydraulic-axis info`` shows them.

``/diagnostics`` (status ``recorder: recording``, once a second on the steady clock): messages
written, losses found (WARN > 0, ERROR > 100 in a second), bytes on disk, free disk of the
bag's file system (WARN < 1 GB, ERROR < 100 MB).

Modules
-------
``options`` (the parameters and :class:`RecorderOptions`, one frozen record of them),
``discovery`` (the topic filter and the subscription QoS that follows the publishers),
``clock`` (:class:`PublicationClock`: publication time onto sim time; no rclpy), ``node``
(:class:`RecorderNode`), ``main`` (the drain loop and the executable's ``main``). Import
from the modules (``from hydraulic_axis.nodes.recorder.node import RecorderNode``): this package
imports none of them, so that ``clock`` and ``options`` load without rclpy.
"""
