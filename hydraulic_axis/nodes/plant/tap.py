# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""In-process readers of the plant's outputs: the recorder composed into the plant's process.

rosbag2 runs its recorder as a component in the same process as the nodes it records, so that
messages pass in memory instead of through the middleware. Python has no intra-process transport,
and taking a message from Fast DDS costs the recorder more time (middleware and rclpy) than the
plant spends on computing it (figures: doc/ros.md, "Where the time goes"). :class:`OutputTap` is
the in-memory path: the plant's step loop, right after publishing an output through the middleware,
appends the same CDR bytes with their log time to the tap of that topic; a recorder in the same
process (``plant_with_recorder``, :mod:`hydraulic_axis.nodes.plant_with_recorder`) takes them from
there instead of subscribing. Everything else (other publishers, other readers) still goes through
the middleware.

Nothing is lost on this path under the simulated clock: the plant's flow control waits at every
acknowledgement point until the recorder has taken all but ``max_backlog`` steps, as it waits
for the acknowledgements of its DDS readers. In real time the backlog is what the recorder has
not drained yet (milliseconds); a tap holds at most ``limit`` messages (the recorder's
``queue_depth``, like a subscription's queue), and what does not fit is counted in ``dropped``
and reported by the recorder as lost.
"""

import threading
import time


class TopicTap:
    """What the plant published on one topic since the last :meth:`take`.

    ``datas`` (CDR bytes), ``log_times`` (the plant's time at publication: the step's stamp;
    the simulated time under the simulated clock) and ``publish_times`` (system time at
    publication, the middleware's source timestamp) [ns], appended in that order by the step
    loop; :meth:`take` reads as many as the last list holds, so a message being appended
    while it runs is left for the next take (CPython list operations are atomic).
    """

    __slots__ = ('topic', 'type_name', 'datas', 'log_times', 'publish_times', 'taken',
                 'limit', 'dropped', '_event')

    def __init__(self, topic, type_name, event=None, limit=1 << 62):
        self.topic = topic
        self.type_name = type_name
        self.datas = []
        self.log_times = []
        self.publish_times = []
        self.taken = 0
        self.limit = limit      # messages held at most; more are dropped and counted
        self.dropped = 0
        self._event = event   # set after every take (OutputTap.wait_taken waits for it)

    def take(self):
        """(datas, log_times, publish_times) of every message published since the last take."""
        n = len(self.publish_times)
        if not n:
            return [], [], []
        datas, logs, pubs = self.datas[:n], self.log_times[:n], self.publish_times[:n]
        del self.datas[:n], self.log_times[:n], self.publish_times[:n]
        self.taken += n
        if self._event is not None:
            self._event.set()
        return datas, logs, pubs

    def backlog(self):
        """Messages published and not yet taken."""
        return len(self.publish_times)


class OutputTap:
    """The taps of the plant's outputs, keyed by the plant's (relative) topic name.

    Parameters
    ----------
    topics : dict
        Relative topic name -> (full topic name, ``pkg/msg/Type``) of the outputs to tap.
    max_backlog : int
        Flow control: :meth:`wait_taken` returns once no topic has more untaken messages.
    """

    def __init__(self, topics, max_backlog=4000):
        self.taken = threading.Event()  # set by the reader after every take
        self.topics = {name: TopicTap(full, type_name, self.taken)
                       for name, (full, type_name) in topics.items()}
        self.max_backlog = int(max_backlog)

    def set_limit(self, limit):
        """Hold at most ``limit`` untaken messages per topic (call before the loop starts).

        Never less than two flow-control windows: the simulated clock lets the backlog reach
        ``max_backlog`` plus one window of steps, and must never drop.
        """
        for tap in self.topics.values():
            tap.limit = max(int(limit), 2 * self.max_backlog)

    def keep(self, full_names):
        """Tap only the topics in ``full_names`` (what the reader records); call before start."""
        self.topics = {name: tap for name, tap in self.topics.items() if tap.topic in full_names}

    def by_full_name(self):
        """Full topic name -> :class:`TopicTap` (what the recorder looks topics up by)."""
        return {tap.topic: tap for tap in self.topics.values()}

    def backlog(self):
        return max((tap.backlog() for tap in self.topics.values()), default=0)

    def wait_taken(self, timeout, stop=None):
        """Block until the backlog is at most ``max_backlog`` (True) or ``timeout`` [s] passed.

        ``stop`` (a callable) ends the wait early (False).
        """
        deadline = time.monotonic() + timeout
        while self.backlog() > self.max_backlog:
            if (stop is not None and stop()) or time.monotonic() > deadline:
                return False
            self.taken.clear()
            if self.backlog() > self.max_backlog:
                self.taken.wait(0.01)
        return True


def tapped(raw_publish, tap, now):
    """A publish function that publishes ``buf`` raw, then appends it to ``tap``.

    ``now`` is the step loop's [log time, publish time] of the step being published [ns].
    """
    datas, logs, pubs = tap.datas.append, tap.log_times.append, tap.publish_times.append
    held, limit = tap.publish_times, tap.limit

    def publish(buf):
        raw_publish(buf)
        if len(held) < limit:
            datas(bytes(buf))
            logs(now[0])
            pubs(now[1])
        else:
            tap.dropped += 1

    return publish
