# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Publish a bag's messages again with their recorded timing (:class:`Player`; the command is
``hydraulic-axis replay BAG``, :mod:`hydraulic_axis.commands.replay`).

Messages go out as the CDR bytes stored in the bag (never deserialised), paced on their log time
(as ``ros2 bag play`` does), on publishers with the QoS the original publishers offered. With
``--clock`` the bag's time is published on ``/clock`` so nodes with ``use_sim_time`` follow it.
Ctrl-C (or SIGTERM) stops the replay cleanly with exit status 0 within a second, in every phase
(opening the bag, waiting for subscribers, playing, flushing): ending a replay by hand is the
normal way to end it (always so with ``--loop``), not a failure.

Nothing is lost at the start. A publisher that counts a subscription has matched it on its own
side only; the subscriber's side of the match may come later (a loaded machine: hundreds of
ms), and what the writer sent meanwhile reaches the reader only while it is still in the
writer's history. So the first message of every reliable topic is published and then held until
every subscriber has acknowledged it, which a reader can only do once it has matched the
writer; the bag's time stands still meanwhile (and ``/clock`` with it).
"""

import time

from hydraulic_axis.errors import UserError
from hydraulic_axis.ros import msgtypes
from hydraulic_axis.ros.interface import CLOCK

DEFAULT_CLOCK_HZ = 40.0
DEFAULT_DEPTH = 1000
ACK_POLL = 0.05        # [s] a wait for acknowledgements is cut into these, so Ctrl-C gets through
INTERRUPTED_FLUSH = 0.5  # [s] the flush after Ctrl-C, with the teardown below: exit within 1 s
INTERRUPTED_TEARDOWN = 0.4  # [s]


def parse_remaps(items):
    """``['OLD:=NEW', ...]`` -> ``{OLD: NEW}``; UserError naming a malformed item."""
    remap = {}
    for item in items or ():
        old, sep, new = item.partition(':=')
        if not sep or not old or not new:
            raise UserError(f'--remap: expected OLD:=NEW, got {item!r}')
        remap[old] = new
    return remap


def publisher_qos(profiles):
    """A publisher QoS reproducing the recorded publishers' offer.

    Reliable if any recorded publisher was (a reliable writer serves best-effort readers too),
    transient-local only if all were (then with their depth, so late joiners get what they
    would have got), keep-last with a deep history otherwise.
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    reliable = not profiles or any(
        p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
    transient = bool(profiles) and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles)
    depth = DEFAULT_DEPTH
    if transient:
        depth = max([p.depth for p in profiles if p.history == HistoryPolicy.KEEP_LAST] + [1])
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE)


def check_options(bag, rate, start_offset, clock_hz, topics, remap):
    """Validate replay options against ``bag``; returns the bag topics to replay.

    Raises
    ------
    UserError
        Naming the option, what was expected and what was given.
    """
    if not rate > 0.0:
        raise UserError(f'--rate: expected a factor > 0, got {rate}')
    if not start_offset >= 0.0:
        raise UserError(f'--start-offset: expected >= 0 s, got {start_offset}')
    if clock_hz is not None and not clock_hz > 0.0:
        raise UserError(f'--clock: expected a rate > 0 Hz, got {clock_hz}')
    known = bag.topics
    wanted = list(topics) if topics else sorted(known)
    unknown = [t for t in list(wanted) + list(remap or ()) if t not in known]
    if unknown:
        raise UserError(f'{bag.path}: no topic {", ".join(unknown)} in the bag '
                        f'(topics: {", ".join(sorted(known)) or "none"})')
    span = (bag.end_time - bag.start_time) * 1e-9 if bag.message_count else 0.0
    if start_offset > span:
        raise UserError(f"--start-offset: {start_offset} s is beyond the bag's {span:.3f} s")
    return wanted


_message_class = msgtypes.import_message_class  # one importer for the package


class Player:
    """Replays one bag on the publishers of ``node``.

    Parameters
    ----------
    bag : str or path or hydraulic_axis.bag.Bag
        Bag directory or ``.mcap`` file (a truncated file plays what it holds).
    node : rclpy.node.Node
        Node to create the publishers on (names are resolved in its namespace).
    rate : float
        Playback speed factor (2.0: twice as fast) [-].
    loop : bool
        Start again from ``start_offset`` after the last message.
    topics : iterable of str, optional
        Bag topics to replay (default: all).
    start_offset : float
        Skip this much of the bag's beginning [s].
    clock_hz : float, optional
        Publish ``/clock`` from the bag's time at this rate [Hz]; None: no clock.
    remap : dict, optional
        Bag topic -> topic to publish it on.
    wait_subscribers : float
        Wait up to this long [s] for every publisher to have a subscriber before starting.
    log : callable
        Gets one line of progress text at start and end.
    """

    def __init__(self, bag, node, rate=1.0, loop=False, topics=None, start_offset=0.0,
                 clock_hz=None, remap=None, wait_subscribers=2.0, log=print):
        from hydraulic_axis.bag import open_bag, qos_profiles_from_yaml

        self.bag = open_bag(bag) if isinstance(bag, (str, bytes)) or hasattr(
            bag, '__fspath__') else bag
        self.node = node
        self.rate = float(rate)
        self.loop = loop
        self.clock_hz = clock_hz
        self.wait_subscribers = wait_subscribers
        self.log = log
        remap = dict(remap or {})
        known = self.bag.topics
        wanted = check_options(self.bag, rate, start_offset, clock_hz, topics, remap)
        if clock_hz is not None and CLOCK in wanted and CLOCK not in remap:
            wanted.remove(CLOCK)
            log('not replaying the recorded /clock: --clock publishes it from the bag time')
        self.start_ns = self.bag.start_time + int(round(start_offset * 1e9))
        self.publishers = {}
        for topic in wanted:
            info = known[topic]
            msg_class = _message_class(info.type)
            if msg_class is None:
                log(f'not replaying {topic}: message type {info.type} is not installed')
                continue
            qos = publisher_qos(qos_profiles_from_yaml(info.offered_qos_yaml))
            self.publishers[topic] = node.create_publisher(
                msg_class, remap.get(topic, topic), qos)
        self.clock_publisher = None
        if clock_hz is not None:
            from rclpy.qos import QoSProfile, ReliabilityPolicy
            from rosgraph_msgs.msg import Clock
            self._clock_msg = Clock()
            self.clock_publisher = node.create_publisher(
                Clock, CLOCK, QoSProfile(depth=1,
                                         reliability=ReliabilityPolicy.BEST_EFFORT))
        self.counts = {topic: 0 for topic in self.publishers}

    def _wait_for_subscribers(self):
        deadline = time.monotonic() + self.wait_subscribers
        pubs = list(self.publishers.values())
        if self.clock_publisher is not None:
            pubs.append(self.clock_publisher)
        self.log(f'waiting up to {self.wait_subscribers:g} s for a subscriber on every topic')
        while time.monotonic() < deadline:
            if all(p.get_subscription_count() > 0 for p in pubs):
                return
            time.sleep(0.01)

    def _confirm(self, publisher):
        """Wait (up to ``wait_subscribers``) until every subscriber acknowledged what was sent.

        Returns the time waited [ns].
        """
        from rclpy.duration import Duration

        started = time.monotonic_ns()
        deadline = started + int(self.wait_subscribers * 1e9)
        poll = Duration(nanoseconds=int(ACK_POLL * 1e9))
        while not publisher.wait_for_all_acked(poll):
            if time.monotonic_ns() >= deadline:
                self.log(f'{publisher.topic_name}: the first message was not acknowledged by '
                         f'every subscriber within {self.wait_subscribers:g} s; going on')
                break
        return time.monotonic_ns() - started

    def _publish_clock(self, bag_ns):
        stamp = self._clock_msg.clock
        stamp.sec, stamp.nanosec = divmod(int(bag_ns), 1_000_000_000)
        self.clock_publisher.publish(self._clock_msg)

    def play(self):
        """Replay (all loops); returns the message count per bag topic.

        A KeyboardInterrupt (Ctrl-C) propagates after a flush of at most ``INTERRUPTED_FLUSH``.
        """
        from rclpy.qos import ReliabilityPolicy

        self._unconfirmed = set()
        if self.wait_subscribers > 0:
            self._wait_for_subscribers()
            self._unconfirmed = {
                topic for topic, pub in self.publishers.items()
                if pub.qos_profile.reliability == ReliabilityPolicy.RELIABLE}
        span = max(0, self.bag.end_time - self.start_ns) * 1e-9 if self.bag.message_count else 0
        self.log(f'replaying {self.bag.path}: {len(self.publishers)} topics, {span:.3f} s '
                 f'at rate {self.rate:g}' + (' (looping)' if self.loop else '')
                 + (f', /clock at {self.clock_hz:g} Hz' if self.clock_publisher else ''))
        from hydraulic_axis.ros.util import FLUSH_TIMEOUT, flush_publishers

        started = time.monotonic()
        flush = INTERRUPTED_FLUSH
        try:
            while True:
                self._play_once()
                if not self.loop:
                    break
            flush = FLUSH_TIMEOUT
        finally:
            flush_publishers(self.publishers.values(), warn=self.log, timeout=flush)
            total = sum(self.counts.values())
            self.log(f'replayed {total} messages in {time.monotonic() - started:.3f} s')
        return dict(self.counts)

    def _play_once(self):
        publishers = self.publishers
        counts = self.counts
        scale = 1.0 / self.rate
        start = self.start_ns
        clock = self.clock_publisher is not None
        clock_period = int(1e9 / self.clock_hz) if clock else 0
        wall0 = time.monotonic_ns()
        next_clock = wall0
        monotonic_ns = time.monotonic_ns
        sleep = time.sleep
        for msg in self.bag.messages(list(publishers)):
            if msg.log_time < start:
                continue
            target = wall0 + int((msg.log_time - start) * scale)
            while True:
                now = monotonic_ns()
                if clock and now >= next_clock:
                    self._publish_clock(start + (now - wall0) * self.rate)
                    next_clock += clock_period
                    if next_clock < now:
                        next_clock = now + clock_period
                wake = min(target, next_clock) if clock else target
                if target <= now:
                    break
                if wake > now:
                    sleep((wake - now) * 1e-9)
            publishers[msg.topic].publish(msg.data)
            counts[msg.topic] += 1
            if msg.topic in self._unconfirmed:
                self._unconfirmed.discard(msg.topic)
                waited = self._confirm(publishers[msg.topic])
                wall0 += waited
                next_clock += waited
        if clock:
            self._publish_clock(start + (monotonic_ns() - wall0) * self.rate)
