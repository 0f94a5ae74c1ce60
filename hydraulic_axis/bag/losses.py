# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Loss accounting of a recording: what the recorder counted, stored in the bag, read back.

Three independent detectors, per topic:

- ``middleware``: the middleware's message-lost events (rmw ``RMW_EVENT_MESSAGE_LOST``, rclpy
  ``QoSMessageLostInfo.total_count_change``): samples the DDS reader knows it will never get.
- ``sequence``: gaps in the publisher's sequence numbers (rmw ``publication_sequence_number``),
  checked while the topic has exactly one publisher; this covers topics without a header.
- ``grid``: gaps in the header stamps of topics published once per plant step: two
  consecutive stamps more than one grid period apart mean ``round(gap / period) - 1`` steps
  missing. A stamp that goes backwards (plant reset) starts a new segment.

The detectors see the same loss from different sides, so a topic's ``lost`` is the largest of
the three, not their sum.

Leading losses (messages missed before the first one received) are counted too, where the first
message that should have come is known: a volatile writer's sequence numbers start at 1, so a
first received sequence number n > 1 means n - 1 missed (``sequence``; not for transient-local
topics such as ``/clock``, whose late subscribers get the last values by design, nor after a
pause); and where the plant's first stamp is known (``origin``: 0 under the simulated clock,
where the plant starts at t = 0), a grid topic whose first stamp lies m periods after it missed
m (``grid``). Both are part of the detectors' counts and are shown as ``leading``. Messages
lost after the last one received are invisible to ``sequence`` and ``grid``.

The account is stored in ``metadata.yaml`` under ``custom_data`` (rosbag2 Jazzy: a map of
strings) as JSON text under :data:`LOSSES_KEY`, and :data:`LOST_KEY` holds the total alone. A bag
without it (an unfinished bag, another recorder) is checked by :func:`losses` from the header
stamps it holds.
"""

import json
import struct

import numpy as np

from hydraulic_axis.ros.interface import GRID_TOPICS

LOSSES_KEY = 'hydraulic_axis.losses'
LOST_KEY = 'hydraulic_axis.lost_messages'
MAX_GAPS = 100  # gap intervals listed per topic (all are counted)
SMALL_BATCH = 64  # below this many messages the checks loop in Python
_STAMP_LE = struct.Struct('<iI')
_STAMP_BE = struct.Struct('>iI')
SEQUENCE_UNSUPPORTED = (0, (1 << 64) - 1)
OTHER_CLOCK_NS = 10**15  # stamps this far from the origin are on another clock (~11.6 days)


def header_stamp(data):
    """Header stamp [ns] of a CDR message whose first field is ``std_msgs/Header``."""
    if len(data) < 12:
        return None
    sec, nanosec = (_STAMP_LE if data[1] == 1 else _STAMP_BE).unpack_from(data, 4)
    return sec * 1_000_000_000 + nanosec


def header_stamps(datas):
    """Header stamps [ns] of many CDR messages with a leading ``std_msgs/Header`` (int64 array).

    Messages too short to hold a stamp are left out. Small batches are read with ``struct``
    (numpy's fixed cost per call would dominate), large ones with numpy.
    """
    if len(datas) < SMALL_BATCH:
        stamps = [header_stamp(d) for d in datas]
        return np.array([t for t in stamps if t is not None], dtype=np.int64)
    heads = [d[:12] for d in datas]
    if any(len(h) < 12 for h in heads):
        heads = [h for h in heads if len(h) == 12]
    if not heads:
        return np.zeros(0, dtype=np.int64)
    raw = np.frombuffer(b''.join(heads), dtype=np.uint8).reshape(-1, 12)
    little = raw[:, 1] == 1
    sec = raw[:, 4:8].copy().view('<i4')[:, 0].astype(np.int64)
    nsec = raw[:, 8:12].copy().view('<u4')[:, 0].astype(np.int64)
    if not np.all(little):
        sec = np.where(little, sec, raw[:, 4:8].copy().view('>i4')[:, 0])
        nsec = np.where(little, nsec, raw[:, 8:12].copy().view('>u4')[:, 0])
    return sec * 1_000_000_000 + nsec


class TopicLosses:
    """The loss account of one topic (see the module docstring)."""

    __slots__ = ('received', 'middleware_lost', 'sequence_lost', 'grid_lost', 'gaps',
                 'grid', 'sequence', 'restarts', 'origin', 'leading_sequence', 'leading_grid',
                 'first_stamp', 'first_sequence', '_leading', '_stamp', '_seq')

    def __init__(self, grid=False, sequence=True, origin=None):
        self.received = 0
        self.middleware_lost = 0
        self.sequence_lost = 0
        self.grid_lost = 0
        self.gaps = []        # (last stamp before, first stamp after, missing) [ns, ns, -]
        self.grid = grid      # header stamps checked against the grid
        self.sequence = sequence  # publisher sequence numbers checked
        self.restarts = 0     # stamps that went backwards (new segment)
        self.origin = origin  # the publisher's first stamp when known [ns] (leading grid loss)
        self.leading_sequence = 0  # of sequence_lost: before the first received (n - 1)
        self.leading_grid = 0      # of grid_lost: between origin and the first stamp
        self.first_stamp = None    # first header stamp received [ns]
        self.first_sequence = None  # first sequence number received
        self._leading = True  # leading losses are counted (joined_late)
        self._stamp = None
        self._seq = None

    @property
    def leading(self):
        """Messages missed before the first one received (the larger of the two counts)."""
        return max(self.leading_sequence, self.leading_grid)

    @property
    def lost(self):
        """Messages lost by the best of the three counts."""
        return max(self.middleware_lost, self.sequence_lost, self.grid_lost)

    def interrupt(self):
        """Forget the last stamp and sequence number (pause: what follows is no gap, and a
        topic with nothing received yet counts no leading loss)."""
        self._stamp = self._seq = None
        self.joined_late()

    def observe_stamps(self, stamps, period):
        """Check header stamps [ns] (in arrival order) against a grid of ``period`` [ns]."""
        if self.first_stamp is None and len(stamps):
            self._first_stamp(int(stamps[0]), period)
        if len(stamps) < SMALL_BATCH:
            self._observe_few(stamps, period)
            return
        stamps = np.asarray(stamps, dtype=np.int64)
        chain = stamps if self._stamp is None else np.concatenate(([self._stamp], stamps))
        self._stamp = int(stamps[-1])
        if chain.size < 2:
            return
        steps = np.diff(chain)
        half = period // 2
        self.restarts += int(np.count_nonzero(steps < 0))
        for k in np.flatnonzero(steps > period + half).tolist():
            missing = (int(steps[k]) + half) // period - 1
            self.grid_lost += missing
            if len(self.gaps) < MAX_GAPS:
                self.gaps.append((int(chain[k]), int(chain[k + 1]), missing))

    def _first_stamp(self, stamp, period):
        """The first stamp ever received: steps missing since ``origin`` (leading loss)."""
        self.first_stamp = stamp
        if (not self._leading or self.origin is None or period <= 0
                or abs(stamp - self.origin) > OTHER_CLOCK_NS):
            return   # unknown, or stamps on another clock (a replayed real-time recording)
        half = period // 2
        missing = (stamp - self.origin + half) // period
        if missing > 0:
            self.leading_grid = missing
            self.grid_lost += missing

    def _observe_few(self, stamps, period):
        last = self._stamp
        half = period // 2
        for stamp in stamps:
            stamp = int(stamp)
            if last is not None:
                step = stamp - last
                if step < 0:
                    self.restarts += 1
                elif step > period + half:
                    missing = (step + half) // period - 1
                    self.grid_lost += missing
                    if len(self.gaps) < MAX_GAPS:
                        self.gaps.append((last, stamp, missing))
            last = stamp
        self._stamp = last

    def observe_sequence(self, seqs):
        """Check publication sequence numbers (one publisher, arrival order).

        The first number ever received counts the ``n - 1`` before it as lost (a volatile
        writer's first is 1); call :meth:`joined_late` first where that does not hold.
        """
        if not seqs:
            return
        if self.first_sequence is None:
            self.first_sequence = int(seqs[0])
            if self._leading and self.first_sequence > 1:
                self.leading_sequence = self.first_sequence - 1
                self.sequence_lost += self.leading_sequence
        chain = seqs if self._seq is None else [self._seq, *seqs]
        self._seq = seqs[-1]
        if chain[-1] - chain[0] == len(chain) - 1:
            return   # no gap (the usual case: one comparison)
        steps = np.diff(np.asarray(chain, dtype=np.uint64).astype(np.int64))
        self.sequence_lost += int(steps[steps > 1].sum() - np.count_nonzero(steps > 1))

    def joined_late(self):
        """What was sent before the first message received is none of this account's business
        (a transient-local topic, a subscription after a pause): no leading loss from here on."""
        if self.first_sequence is None and self.first_stamp is None:
            self._leading = False

    def to_dict(self):
        return {'received': self.received, 'lost': self.lost,
                'middleware_lost': self.middleware_lost,
                'sequence_lost': self.sequence_lost if self.sequence else None,
                'grid_lost': self.grid_lost if self.grid else None,
                'leading_sequence': self.leading_sequence, 'leading_grid': self.leading_grid,
                'first_stamp': self.first_stamp, 'first_sequence': self.first_sequence,
                'origin': self.origin,
                'gaps': [list(g) for g in self.gaps], 'restarts': self.restarts}

    @classmethod
    def from_dict(cls, d):
        t = cls(grid=d.get('grid_lost') is not None, sequence=d.get('sequence_lost') is not None)
        t.received = int(d.get('received', 0))
        t.middleware_lost = int(d.get('middleware_lost') or 0)
        t.sequence_lost = int(d.get('sequence_lost') or 0)
        t.grid_lost = int(d.get('grid_lost') or 0)
        t.gaps = [tuple(int(v) for v in g) for g in d.get('gaps') or []]
        t.restarts = int(d.get('restarts') or 0)
        t.leading_sequence = int(d.get('leading_sequence') or 0)
        t.leading_grid = int(d.get('leading_grid') or 0)
        for name in ('first_stamp', 'first_sequence', 'origin'):
            if d.get(name) is not None:
                setattr(t, name, int(d[name]))
        return t


class Losses:
    """Loss account of a bag: per topic :class:`TopicLosses`.

    Attributes
    ----------
    source : str
        ``'recorder'`` (counted while recording, stored in the bag), ``'stamps'`` (checked now
        from the header stamps in the bag) or ``'none'`` (nothing could be checked).
    grid_period : int
        Grid period [ns] (``'stamps'``: 0, each topic's median step is used).
    origin : int or None
        The plant's first stamp [ns] where known (0 under the simulated clock): grid topics
        whose first stamp comes later lost the steps in between (leading loss).
    """

    def __init__(self, grid_period=1_000_000, source='recorder', origin=None):
        self.grid_period = int(grid_period)
        self.source = source
        self.origin = origin
        self.topics = {}

    def topic(self, name, grid=False, sequence=True):
        t = self.topics.get(name)
        if t is None:
            t = self.topics[name] = TopicLosses(grid, sequence, self.origin if grid else None)
        return t

    @property
    def total(self):
        """Messages lost over all topics."""
        return sum(t.lost for t in self.topics.values())

    def subset(self, names):
        """The account of some topics only (e.g. the ones a comparison reads)."""
        out = Losses(self.grid_period, self.source, self.origin)
        out.topics = {n: t for n, t in self.topics.items() if n in set(names)}
        return out

    def gap_intervals(self):
        """topic -> [(last stamp before, first stamp after, missing)] [ns] (grid gaps)."""
        return {n: list(t.gaps) for n, t in self.topics.items() if t.gaps}

    def interrupt(self):
        for t in self.topics.values():
            t.interrupt()

    def checks(self):
        """The detectors that ran, as words."""
        words = []
        if self.source == 'recorder':
            words.append('middleware message-lost events')
        if any(t.sequence for t in self.topics.values()) and self.source == 'recorder':
            words.append('publisher sequence numbers')
        if any(t.grid for t in self.topics.values()):
            words.append(f'{self.grid_period / 1e6:g} ms stamp grid' if self.grid_period
                         else 'stamp grid')
        return words

    def describe(self, origin=0):
        """Lines for humans: the total, then one line per topic that lost messages.

        ``origin`` [ns] is subtracted from the gap stamps (e.g. the bag's first stamp).
        """
        checks = ', '.join(self.checks()) or 'nothing checked'
        if not self.total:
            return [f'none detected ({checks})']
        lossy = {n: t for n, t in sorted(self.topics.items()) if t.lost}
        lines = [f'{self.total} messages LOST on {len(lossy)} topic(s) ({checks})']
        for name, t in lossy.items():
            parts = [f'middleware {t.middleware_lost}'] if self.source == 'recorder' else []
            if t.sequence and self.source == 'recorder':
                parts.append(f'sequence {t.sequence_lost}')
            if t.grid:
                parts.append(f'grid {t.grid_lost} in {len(t.gaps)}'
                             f'{"+" if len(t.gaps) >= MAX_GAPS else ""} gap(s)')
            text = f'{name}: {t.lost} lost ({", ".join(parts)})'
            if t.leading:
                text += f'; the first {t.leading} missing'
                if t.leading_grid and t.first_stamp is not None and t.origin is not None:
                    text += (f' (first stamp {(t.first_stamp - t.origin) * 1e-9:.3f} s after '
                             "the plant's first)")
                elif t.leading_sequence:
                    text += f' (first sequence number {t.first_sequence})'
            if t.gaps:
                if abs(t.gaps[0][0] - origin) > OTHER_CLOCK_NS:   # stamps on another clock
                    origin = 0
                shown = ', '.join(f'{(a - origin) * 1e-9:.3f}-{(b - origin) * 1e-9:.3f} s'
                                  for a, b, _ in t.gaps[:3])
                text += f'; gaps {shown}{", ..." if len(t.gaps) > 3 else ""}'
            lines.append(text)
        return lines

    def to_json(self):
        return json.dumps({'version': 1, 'grid_period_ns': self.grid_period,
                           'origin_ns': self.origin, 'total_lost': self.total,
                           'topics': {n: t.to_dict() for n, t in sorted(self.topics.items())}},
                          separators=(',', ':'))

    def custom_data(self):
        """The ``custom_data`` entries of metadata.yaml (str -> str)."""
        return {LOSSES_KEY: self.to_json(), LOST_KEY: str(self.total)}

    @classmethod
    def from_json(cls, text):
        d = json.loads(text)
        origin = d.get('origin_ns')
        out = cls(int(d.get('grid_period_ns', 0)), 'recorder',
                  None if origin is None else int(origin))
        out.topics = {n: TopicLosses.from_dict(t) for n, t in (d.get('topics') or {}).items()}
        return out


def _stamped(definition):
    """True if a ros2msg definition's first field is ``std_msgs/Header``."""
    for line in definition.splitlines():
        line = line.split('#', 1)[0].strip()
        if line:
            return line.split()[0] in ('std_msgs/Header', 'Header')
    return False


def losses(bag, grid_topics=GRID_TOPICS):
    """The loss account of an open bag (:class:`hydraulic_axis.bag.reader.Bag`).

    The recorder's own account if the bag holds one (metadata.yaml ``custom_data``, or the
    ``rosbag2`` metadata record of an MCAP file); otherwise the header stamps of the grid topics
    (the plant's per-step outputs, by their last name part) are checked now, each against its
    median step.

    Returns
    -------
    Losses
        ``.total``, ``.topics`` (name -> counts and ``gaps`` [(before, after, missing)] [ns]).
    """
    text = (bag.custom_data or {}).get(LOSSES_KEY)
    if text:
        try:
            return Losses.from_json(text)
        except (ValueError, TypeError, AttributeError, KeyError):
            pass
    out = Losses(0, 'stamps')
    definitions = bag.definitions
    names = [name for name, info in sorted(bag.topics.items())
             if name.rsplit('/', 1)[-1] in grid_topics and info.count > 1
             and _stamped(definitions.get(info.type, ''))]
    if not names:
        out.source = 'none'
        return out
    for name, data in bag.read_topics(names).items():
        stamps = [s for s in map(header_stamp, data.data) if s is not None]
        t = out.topic(name, grid=True, sequence=False)
        t.received = len(data.data)
        if len(stamps) < 2:
            continue
        steps = np.diff(np.asarray(stamps, dtype=np.int64))
        positive = steps[steps > 0]
        if not positive.size:
            continue
        period = int(np.median(positive))
        if period > 0:
            t.observe_stamps(stamps, period)
    return out
