# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The node ``recorder`` (:class:`RecorderNode`); see :mod:`hydraulic_axis.nodes.recorder`."""

import json
import os
import shutil
import time

from diagnostic_msgs.msg import DiagnosticStatus
import numpy as np
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import (EventHandler, QoSSubscriptionEventType,
                                 UnsupportedEventTypeError)
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from std_srvs.srv import Trigger

from hydraulic_axis.bag import BagError, BagWriter, message_definition, qos_profiles_to_yaml
from hydraulic_axis.bag.losses import header_stamps, Losses, SEQUENCE_UNSUPPORTED
from hydraulic_axis.bag.writer import unique_directory
from hydraulic_axis.errors import UserError
from hydraulic_axis.nodes.recorder import options
from hydraulic_axis.nodes.recorder.clock import PublicationClock
from hydraulic_axis.nodes.recorder.discovery import header_first, subscription_qos, wanted, weaker
from hydraulic_axis.ros.conventions import time_ns
from hydraulic_axis.ros.diagnostics import Diagnostics, LEVEL_NAMES
from hydraulic_axis.ros.interface import CLOCK, STEP_STATISTICS, STEP_STATISTICS_KEY
from hydraulic_axis.ros.msgtypes import import_message_class
from hydraulic_axis.ros.parameters import check_overrides
from hydraulic_axis.ros.util import ManualCallbackGroup

LOSS_LOG_PERIOD_NS = 1_000_000_000  # at most one loss warning per topic and second
STATISTICS_TYPE = 'diagnostic_msgs/msg/DiagnosticStatus'   # a plant's step_statistics


class RecorderFailure(RuntimeError):
    """The bag cannot be written any more (full disk, unwritable directory, ...)."""


class RecorderNode(Node):
    """Records the selected topics into one bag until stopped (service, SIGINT or SIGTERM).

    Parameters
    ----------
    drain_timer : bool
        Drain the subscriptions from a ``drain_period`` timer of the node's executor (for a
        recorder hosted in another process's executor). The executable
        (:func:`hydraulic_axis.nodes.recorder.main.main`) passes False and calls :meth:`drain` from
        its own loop, which spins the executor only every
        :data:`hydraulic_axis.nodes.recorder.main.SPIN_PERIOD` for services, discovery and events.
    siblings : sequence of Node
        The other nodes of the process (the plant in ``plant_with_recorder``): a parameter
        override one of them declares is not refused as unknown
        (:func:`hydraulic_axis.ros.parameters.check_overrides`).
    taps : dict, optional
        Full topic name -> :class:`hydraulic_axis.nodes.plant.tap.TopicTap`: topics published by
        a node in this process (the plant in ``plant_with_recorder``), taken from the tap in
        memory instead of through a subscription. Their log time is the publisher's time at
        publication (the step's stamp); nothing can be lost between publisher and recorder.
    """

    def __init__(self, drain_timer=True, taps=None, siblings=(), **kwargs):
        super().__init__('recorder', **kwargs)
        self._taps = {}
        self.options = o = options.declare(self)
        # before the bag exists: a parameter that no node of the process declares is refused
        check_overrides([self], others=siblings)
        self._exclude = o.exclude_pattern
        self._explicit = [self.resolve_topic_name(t) for t in o.topics if t]
        self._taps = {t: tap for t, tap in (taps or {}).items() if self._wanted(t)}
        self._dropped_taps = set()
        self._tap_dropped = {}
        self._depth = self.queue_depth = o.queue_depth
        self._paused = o.start_paused
        self._grid_topics = {self.resolve_topic_name(t) for t in o.grid_topics if t}
        self._grid_period = o.grid_period_ns
        # under the simulated clock the plant's first step is stamped 0: a grid topic that
        # starts later lost its first steps (bag.losses, leading losses)
        self.losses = Losses(self._grid_period,
                             origin=0 if self.get_parameter('use_sim_time').value else None)
        self._reported = {}
        self._lost_events = {}
        self._events = MutuallyExclusiveCallbackGroup()
        if o.output:
            self.output = os.path.abspath(o.output)
        else:
            try:
                self.output = unique_directory(options.default_bag_name())
            except BagError as exc:
                raise UserError(f'output: {exc}') from None
        try:
            self._writer = BagWriter(
                self.output, compression=o.compression, chunk_size=o.chunk_size,
                chunk_interval=o.chunk_interval, max_bag_size=o.max_bag_size,
                max_bag_duration=o.max_bag_duration, overwrite=o.overwrite)
        except OSError as exc:
            raise UserError(f'output: cannot create bag {self.output}: '
                            f'{exc.strerror or exc}') from None

        self.done = False
        self._closed = False
        self._subs = {}
        self._types = {}
        self._step_statistics = {}   # topic -> a plant's step-loop account (_note_statistics)
        self._offered = {}
        self._registered = set()
        self._last_log = {}
        self.counts = {}
        self._skipped = set()
        self._group = ManualCallbackGroup()
        self._use_sim_time = self.get_parameter('use_sim_time').value
        self._pending = {}
        self._clock_hold_ns = o.clock_hold_ns
        self._publication_clock = PublicationClock()
        # use_sim_time: the /clock reader of the log times (_follow_clock), created once /clock
        # has a publisher, with that publisher's QoS
        self._clock_sub = self._clock_qos = None
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.drain_period = o.drain_period
        if drain_timer:
            self.create_timer(o.drain_period, self.drain, clock=steady)
        self.create_timer(o.discovery_period, self.discover, clock=steady)
        self._diag_last = (0, 0)
        self.diagnostics = Diagnostics(self, timer=False)
        self.diagnostics.add('recording', self._diagnose)
        self.create_timer(1.0, self.diagnostics.update, clock=steady)
        self.create_service(Trigger, '~/stop', self._on_stop)
        self.create_service(Trigger, '~/split', self._on_split)
        self.create_service(Trigger, '~/pause', self._on_pause)
        self.create_service(Trigger, '~/resume', self._on_resume)
        self.get_logger().info(
            f'recording into {self.output} ({o.compression}, '
            + (f'topics {", ".join(self._explicit)}' if self._explicit
               else f'all topics in {self.get_namespace()} and /clock')
            + (', paused' if self._paused else '') + ')')
        self.discover()

    def _wanted(self, topic):
        return wanted(topic, self.get_namespace(), self._explicit, self._exclude)

    def _warn_once(self, key, text):
        if key not in self._skipped:
            self._skipped.add(key)
            self.get_logger().warning(text)

    def discover(self):
        """Subscribe to wanted topics not yet recorded; register those with publishers.

        A topic is subscribed as soon as it shows in the graph, also with subscribers only (as
        rosbag2 does), then reliable and volatile: being there before the first publisher, the
        subscription misses nothing a transient-local one would get. The topic goes into the
        bag, with its publishers' offered QoS, once it has a publisher.
        """
        if self._closed:
            return
        if self._use_sim_time:
            self._follow_clock()
        for topic, types in self.get_topic_names_and_types():
            if not self._wanted(topic):
                continue
            if len(types) != 1:
                self._warn_once((topic, 'types'), f'not recording {topic}: several types '
                                f'{", ".join(types)}')
                continue
            type_name = types[0]
            if topic not in self._subs:
                if topic in self._taps and topic not in self._dropped_taps:
                    self._subscribe_tap(topic, type_name)
                elif (topic, type_name) not in self._skipped:
                    self._subscribe(topic, type_name)
                continue
            if self._types[topic] != type_name:
                continue
            if topic in self._registered and topic in self._taps:
                # taken in memory: only a second publisher to say; a count, not the graph's
                # endpoint infos (37 topics: 0.3 ms a pass against 1.5 ms, the GIL held)
                count = self.count_publishers(topic)
                if count > 1:
                    self._warn_once((topic, 'tap'), f'{topic}: {count} publishers; only '
                                    "the plant's own messages are recorded (taken in memory)")
                continue
            infos = self._publisher_infos(topic)
            if not infos:
                continue
            if topic not in self._registered:
                self._register(topic, infos)
            elif topic in self._taps:
                if len(infos) > 1:
                    self._warn_once((topic, 'tap'), f'{topic}: {len(infos)} publishers; only '
                                    "the plant's own messages are recorded (taken in memory)")
            else:
                self._adapt_qos(topic, [i.qos_profile for i in infos])

    def _follow_clock(self):
        """The reader of /clock for the sim-time log times, with its publishers' QoS.

        Every ``/clock`` in order: a message is logged at the value of the last one published
        before it. The plant's ``/clock`` is reliable and transient local, so the reader gets
        the ``/clock`` sent before it matched (t = 0) and the plant's flow control waits for
        it; another publisher's (a replay's: volatile) is followed as it is offered, and a
        later one that offers less gets a reader anew.
        """
        from rosgraph_msgs.msg import Clock as ClockMsg

        infos = [i for i in self.get_publishers_info_by_topic(CLOCK)
                 if i.topic_type == 'rosgraph_msgs/msg/Clock']
        if not infos:
            return
        qos = subscription_qos([i.qos_profile for i in infos], max(self._depth, 1000))
        if self._clock_sub is not None and not weaker(self._clock_qos, qos):
            return
        if self._clock_sub is not None:
            self._take_clock()
            self.destroy_subscription(self._clock_sub)
        self._clock_sub = self.create_subscription(ClockMsg, CLOCK, _unused, qos,
                                                   callback_group=self._group)
        self._clock_qos = qos

    def _publisher_infos(self, topic):
        type_name = self._types[topic]
        return [i for i in self.get_publishers_info_by_topic(topic) if i.topic_type == type_name]

    def _subscribe(self, topic, type_name):
        msg_class = import_message_class(type_name)
        if msg_class is None:
            self._warn_once((topic, type_name), f'not recording {topic}: message type '
                            f'{type_name} is not installed (no Python module)')
            return
        try:
            message_definition(type_name)
        except (BagError, UserError) as exc:
            self._warn_once((topic, type_name), f'not recording {topic}: {exc}')
            return
        self._types[topic] = type_name
        infos = self._publisher_infos(topic)
        if infos:
            qos = subscription_qos([i.qos_profile for i in infos], self._depth)
        elif topic == CLOCK:
            # seen before its publisher (our own /clock reader under use_sim_time): ask for the
            # plant's transient-local history, or the /clock sent before the publisher matched
            # (t = 0) is missing from the bag; a volatile publisher re-subscribes us weaker
            qos = QoSProfile(depth=self._depth, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        else:
            qos = QoSProfile(depth=self._depth)
        self._make_subscription(topic, msg_class, qos)
        self.counts.setdefault(topic, 0)
        self.losses.topic(topic, grid=bool(self._grid_period) and topic in self._grid_topics
                          and header_first(msg_class))
        if infos:
            self._register(topic, infos)

    def _subscribe_tap(self, topic, type_name):
        """Record ``topic`` from its in-process tap (see ``taps``), not from a subscription."""
        tap = self._taps[topic]
        if tap.type_name != type_name:
            self._warn_once((topic, type_name), f'not recording {topic}: published as '
                            f'{type_name} in the graph but tapped as {tap.type_name}')
            return
        msg_class = import_message_class(type_name)
        self._types[topic] = type_name
        self._subs[topic] = tap
        self._offered[topic] = QoSProfile(depth=self._depth)
        self.counts.setdefault(topic, 0)
        self.losses.topic(topic, grid=bool(self._grid_period) and topic in self._grid_topics
                          and msg_class is not None and header_first(msg_class),
                          sequence=False)
        infos = self._publisher_infos(topic)
        if infos:
            self._register(topic, infos)

    def _make_subscription(self, topic, msg_class, qos):
        """A raw subscription drained by hand, and a message-lost event handler for it.

        The handler is a rclpy :class:`EventHandler` (what ``SubscriptionEventCallbacks(
        message_lost=...)`` creates) in a callback group the executor does wait on: it wakes
        only when the middleware reports lost samples.
        """
        sub = self.create_subscription(msg_class, topic, _unused, qos,
                                       callback_group=self._group, raw=True)
        self._subs[topic] = sub
        self._offered[topic] = qos
        try:
            handler = EventHandler(
                callback_group=self._events,
                callback=lambda info, topic=topic: self._on_message_lost(topic, info),
                event_type=QoSSubscriptionEventType.RCL_SUBSCRIPTION_MESSAGE_LOST,
                parent_impl=sub.handle)
        except UnsupportedEventTypeError:
            self._warn_once(('lost events',), 'the middleware does not report lost messages; '
                            'counting gaps in sequence numbers and stamps only')
            return
        self.add_waitable(handler)
        self._lost_events[topic] = handler

    @property
    def tapped_topics(self):
        """The topics of ``taps`` this recorder records (the others are none of its business)."""
        return set(self._taps)

    def _destroy_subscription(self, topic):
        if topic in self._taps:
            self._dropped_taps.add(topic)   # its messages are taken and dropped from now on
            return
        handler = self._lost_events.pop(topic, None)
        if handler is not None:
            self.remove_waitable(handler)
            handler.destroy()
        self.destroy_subscription(self._subs.pop(topic))

    def _on_message_lost(self, topic, info):
        """Middleware message-lost event (rclpy ``QoSMessageLostInfo``)."""
        account = self.losses.topics.get(topic)
        if account is not None and not self._closed:
            account.middleware_lost += info.total_count_change
            self._report_losses(topic)

    def _report_losses(self, topic, force=False):
        """Log a topic's losses when they grew (at most once per second unless ``force``)."""
        t = self.losses.topics[topic]
        lost = t.lost
        last_lost, last_time = self._reported.get(topic, (0, 0))
        if lost <= last_lost:
            return
        now = time.monotonic_ns()
        if not force and now - last_time < LOSS_LOG_PERIOD_NS:
            return
        self._reported[topic] = (lost, now)
        detail = [f'middleware {t.middleware_lost}']
        if t.sequence:
            detail.append(f'sequence {t.sequence_lost}')
        if t.grid:
            detail.append(f'stamp grid {t.grid_lost} in {len(t.gaps)} gap(s)')
        if t.leading:
            detail.append(f'the first {t.leading} before the first received')
        self.get_logger().warning(f'{topic}: {lost} messages lost so far ({", ".join(detail)})')

    def _register(self, topic, infos):
        """Put the topic into the bag with its publishers' offered QoS."""
        type_name = self._types[topic]
        try:
            self._writer.add_topic(topic, type_name,
                                   qos_profiles_to_yaml([i.qos_profile for i in infos]),
                                   str(infos[0].topic_type_hash) if infos else '')
        except BagError as exc:
            if getattr(exc, 'errno', None) is not None or self._writer.closed:
                self._fail(exc)
            self._warn_once((topic, type_name), f'not recording {topic}: {exc}')
            self._destroy_subscription(topic)
            return
        self._registered.add(topic)
        if any(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos):
            # a state (/clock, robot_description): a late subscriber gets the last values by
            # design, so what was sent before is not counted as a leading loss
            self.losses.topic(topic).joined_late()
        qos = self._offered[topic]
        how = ('in memory from the publisher in this process' if topic in self._taps else
               f'{qos.reliability.name.lower()}, {qos.durability.name.lower()}')
        self.get_logger().info(f'recording {topic} [{type_name}] ({how})')

    def _adapt_qos(self, topic, offered):
        """Re-subscribe best effort / volatile when a later publisher offers less."""
        qos = subscription_qos(offered, self._depth)
        if not weaker(self._offered[topic], qos):
            return
        self._drain_one(topic, self._subs[topic])
        msg_class = self._subs[topic].msg_type
        self._destroy_subscription(topic)
        self._make_subscription(topic, msg_class, qos)
        self.losses.topics[topic].interrupt()
        self.get_logger().info(f'{topic}: a new publisher offers less; now '
                               f'{qos.reliability.name.lower()}, {qos.durability.name.lower()}')

    def drain(self, final=False):
        """Take every queued message of every subscription and write it.

        Under ``use_sim_time`` messages are placed in sim time first (see the module docstring);
        ``final`` writes the ones still waiting for a ``/clock``.
        """
        if self._closed:
            return
        if self._clock_sub is not None:
            self._take_clock()
        for topic, sub in list(self._subs.items()):
            self._drain_one(topic, sub)
        if self._use_sim_time:
            self._write_pending(final)
        try:
            self._writer.flush_if_due()
        except (BagError, OSError) as exc:
            self._fail(exc)

    def _take_clock(self):
        handle = self._clock_sub.handle
        add = self._publication_clock.add
        with handle:
            while True:
                taken = handle.take_message(self._clock_sub.msg_type, False)
                if taken is None:
                    break
                msg, info = taken
                add(info['source_timestamp'], time_ns(msg.clock))

    def _drain_one(self, topic, sub):
        if topic in self._taps:
            self._drain_tap(topic, sub)
            return
        if topic not in self._registered:
            if not sub.get_publisher_count():
                return
            self._register(topic, self._publisher_infos(topic))
            if topic not in self._registered:
                return
        account = self.losses.topics[topic]
        if account.sequence and sub.get_publisher_count() > 1:
            account.sequence = False  # sequence numbers of several publishers interleave
        datas, infos = _take_all(sub)
        if not datas or self._paused:
            return
        self._note_statistics(topic, datas)
        if self._use_sim_time:
            pending = self._pending.get(topic)
            if pending is None:
                pending = self._pending[topic] = ([], [], [])
            pending[0].extend([i['received_timestamp'] for i in infos])
            pending[1].extend(datas)
            pending[2].extend([i['source_timestamp'] for i in infos])
        else:
            try:
                self._writer.write_many(topic, datas, [i['received_timestamp'] for i in infos],
                                        [i['source_timestamp'] for i in infos])
            except (BagError, OSError) as exc:
                self._fail(exc)
            self.counts[topic] += len(datas)
        self._account(topic, account, infos, datas)

    def _drain_tap(self, topic, tap):
        """Write what the in-process publisher put into the tap (log time: its stamp time)."""
        if topic in self._dropped_taps:
            tap.take()
            return
        if topic not in self._registered:
            infos = self._publisher_infos(topic)
            if not infos:
                return
            self._register(topic, infos)
            if topic not in self._registered:
                return
        account = self.losses.topics[topic]
        dropped = tap.dropped - self._tap_dropped.get(topic, 0)
        if dropped:   # the in-memory queue was full (queue_depth): lost like a full reader queue
            self._tap_dropped[topic] = tap.dropped
            account.middleware_lost += dropped
            self._report_losses(topic)
        datas, logs, pubs = tap.take()
        self._note_statistics(topic, datas)
        if not datas or self._paused:
            return
        try:
            self._writer.write_many(topic, datas, logs, pubs)
        except (BagError, OSError) as exc:
            self._fail(exc)
        self.counts[topic] += len(datas)
        account.received += len(datas)
        if account.grid:
            before = account.lost
            account.observe_stamps(header_stamps(datas), self._grid_period)
            if account.lost > before:
                self._report_losses(topic)

    def _account(self, topic, account, infos, datas):
        account.received += len(datas)
        before = account.lost
        if account.sequence:
            seqs = [i['publication_sequence_number'] for i in infos]
            if seqs[0] in SEQUENCE_UNSUPPORTED:
                account.sequence = False
            else:
                account.observe_sequence(seqs)
        if account.grid:
            account.observe_stamps(header_stamps(datas), self._grid_period)
        if account.lost > before:
            self._report_losses(topic)

    def _write_pending(self, final=False):
        """Write the messages whose sim-time log time is known (the module docstring of
        :mod:`hydraulic_axis.nodes.recorder`): every ``/clock`` published before a message has been
        received once one published after it has (or ``clock_hold`` has passed, or ``final``)."""
        clock = self._publication_clock
        horizon = max(clock.last_source, time.time_ns() - self._clock_hold_ns)
        for topic, (recvs, datas, pubs) in self._pending.items():
            if not recvs:
                continue
            if final:
                n = len(pubs)
            else:
                late = np.flatnonzero(np.asarray(pubs, dtype=np.int64) > horizon)
                n = int(late[0]) if late.size else len(pubs)
            if not n:
                continue
            last = self._last_log.get(topic, 0)
            account = self.losses.topics.get(topic)
            logs = clock.sim_at(pubs[:n], strict=topic == CLOCK)
            if account is not None and account.grid:
                # the plant's stamped per-step outputs: the step's time, as the in-process
                # tap logs them (published after the /clock one sync period ahead), where the
                # stamp is a simulated time of the last second before that /clock (a replayed
                # bag's stamps may be anything)
                stamps = header_stamps(datas[:n])
                if stamps.size == n:
                    near = (stamps <= logs) & (stamps >= logs - STAMP_WINDOW_NS)
                    logs = np.where(near, stamps, logs)
            logs = np.maximum.accumulate(np.maximum(logs, last))
            try:
                self._writer.write_many(topic, datas[:n], logs.tolist(), pubs[:n])
            except (BagError, OSError) as exc:
                self._fail(exc)
            del recvs[:n], datas[:n], pubs[:n]
            self.counts[topic] += n
            self._last_log[topic] = int(logs[-1])

    def _fail(self, exc):
        self._closed = True
        try:
            self._writer.close()
        except Exception:  # noqa: B902 - the disk is already failing; report the first error
            pass
        if isinstance(exc, BagError):
            raise RecorderFailure(f'{exc}; recording stopped') from None
        raise RecorderFailure(f'cannot write bag {self.output}: {exc.strerror or exc}; '
                              'recording stopped') from None

    def close(self, release=True):
        """Close the bag (summary and metadata.yaml) and log the counts; idempotent.

        ``release``: then :meth:`release_subscriptions` (``~/stop``: the node lives on). The
        executables (:mod:`hydraulic_axis.nodes.recorder.main`) pass False and release them once
        the teardown watchdog is armed (:meth:`hydraulic_axis.ros.node_main.NodeMain.release`).
        """
        if self._closed:
            return
        try:
            self.drain(final=True)
        except Exception:  # noqa: B902 - the context may be gone at shutdown; still close
            pass
        self._closed = True
        try:
            self._store_losses()
            self._writer.close()
        except (BagError, OSError) as exc:
            raise RecorderFailure(f'cannot finish bag {self.output}: {exc}') from None
        finally:
            if release:
                self.release_subscriptions()
        counts = {t: n for t, n in self.counts.items() if t in self._registered}
        total = sum(counts.values())
        per_topic = ', '.join(f'{t}: {n}' for t, n in sorted(counts.items()))
        files = len(self._writer.files)
        self.get_logger().info(f'bag closed: {self.output}, {files} file(s), {total} messages'
                               + (f' ({per_topic})' if per_topic else ''))
        account = self.losses.subset(self._registered)
        lines = account.describe()
        log = self.get_logger().warning if account.total else self.get_logger().info
        log('losses: ' + '; '.join(lines))

    def release_subscriptions(self):
        """Destroy the subscriptions of a closed recorder (idempotent).

        Before the process ends, not with it: each publisher then learns at once that the
        reader is gone (a reliable one stops waiting for its acknowledgements, e.g. the valve
        node's flush at exit). After the bag is closed: destroying a Fast DDS reader while its
        writer goes away can block.
        """
        for topic in list(self._subs):
            self._destroy_subscription(topic)

    def _diagnose(self, status):
        """``/diagnostics`` task ``recording``: messages, losses, bytes, free disk."""
        written = sum(n for t, n in self.counts.items() if t in self._registered)
        topics = [t for n, t in self.losses.topics.items() if n in self._registered]
        lost = sum(t.lost for t in topics)
        last_written, last_lost = self._diag_last
        self._diag_last = (written, lost)
        if self._closed:
            status.warn('bag closed')
        status.value('messages written', written - last_written)
        status.value('messages written total', written)
        status.value('messages lost', lost - last_lost, warn_above=0, error_above=100)
        status.value('messages lost total', lost)
        status.value('lost: middleware', sum(t.middleware_lost for t in topics))
        status.value('lost: sequence numbers', sum(t.sequence_lost for t in topics))
        status.value('lost: stamp grid', sum(t.grid_lost for t in topics))
        status.value('topics', len(self._registered))
        status.value('paused', bool(self._paused))
        status.value('bytes written', sum(os.path.getsize(f) for f in self._writer.files
                                          if os.path.exists(f)), unit='B')
        free = shutil.disk_usage(os.path.dirname(self._writer.files[-1]) if
                                 self._writer.files else os.path.dirname(self.output)).free
        status.value('free disk', free, unit='B', warn_below=1e9, error_below=1e8)
        status.value('bag', self.output)

    def _store_losses(self):
        """Put the loss account into the bag's custom_data (only the recorded topics), and
        the step-loop accounts of the plants recorded (:meth:`_note_statistics`)."""
        account = self.losses.subset(self._registered)
        for key, value in account.custom_data().items():
            self._writer.set_custom_data(key, value)
        if self._step_statistics:
            self._writer.set_custom_data(STEP_STATISTICS_KEY, json.dumps(
                self._step_statistics, sort_keys=True))

    def _note_statistics(self, topic, datas):
        """Keep the newest step-loop account a plant published on ``topic`` (its
        ``step_statistics``: the key/value pairs, JSON values) for the bag's custom_data."""
        if not datas or topic.rsplit('/', 1)[-1] != STEP_STATISTICS or \
                self._types.get(topic) != STATISTICS_TYPE:
            return
        try:
            msg = deserialize_message(datas[-1], DiagnosticStatus)
            account = {kv.key: json.loads(kv.value) for kv in msg.values}
        except (ValueError, TypeError) as exc:   # a foreign publisher of the name
            self.get_logger().warning(f'{topic}: not a step-loop account ({exc}); not in '
                                      'custom_data')
            return
        account['level'] = LEVEL_NAMES.get(msg.level[0], str(msg.level[0]))
        account['message'] = msg.message
        self._step_statistics[topic] = account

    def _on_stop(self, request, response):
        try:
            self.close()
        except RecorderFailure as exc:
            response.success, response.message = False, str(exc)
            self.done = True
            return response
        self.done = True
        response.success = True
        response.message = f'bag closed: {self.output}'
        return response

    def _on_split(self, request, response):
        if self._closed:
            response.success, response.message = False, 'bag is closed'
            return response
        self.drain(final=True)
        try:
            self._store_losses()
            self._writer.split()
        except (BagError, OSError) as exc:
            self._fail(exc)
        response.success = True
        response.message = f'now writing {self._writer.files[-1]}'
        return response

    def _on_pause(self, request, response):
        self.drain()
        self._paused = True
        response.success, response.message = True, 'paused'
        return response

    def _on_resume(self, request, response):
        self.drain()
        self._paused = False
        self.losses.interrupt()
        response.success, response.message = True, 'recording'
        return response


#: a stamped per-step output is logged at its stamp when that lies this far before the /clock in
#: force at its publication [ns] (the plant's: at most one sync period, 1 s at the longest)
STAMP_WINDOW_NS = 1_000_000_000


def _take_all(sub):
    """Every queued message of a raw subscription: (list of CDR bytes, list of info dicts)."""
    datas, infos = [], []
    handle, msg_type = sub.handle, sub.msg_type
    take = handle.take_message
    add_data, add_info = datas.append, infos.append
    with handle:
        while True:
            taken = take(msg_type, True)
            if taken is None:
                return datas, infos
            add_data(taken[0])
            add_info(taken[1])


def _unused(msg):
    """Never called: the subscriptions are drained by :meth:`RecorderNode.drain`."""
